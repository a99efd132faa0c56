"""Sweeps from YAML (``seatopt sweep``) and collecting run folders (``seatopt collect``).

A sweep file (``configs/sweeps/*.yaml``, schema :class:`~seatopt.studies.sweep_spec.Sweep`)
names base experiments and axes over dotted config fields. Every point (one base
experiment, one value per axis) is an ordinary run folder,
``<out>/<sweep>/<experiment>__<field>_<value>/<run-id>/``, run through an executor
(:mod:`seatopt.run.executors`) with the work spread over points and seeds, and resumable
like any run. The sweep then writes, in ``<out>/<sweep>/``:

* ``sweep.parquet``: one row per point and base experiment: one column per swept field
  (its dotted path), ``experiment``, ``point``, ``model``, best, median and worst objective
  over seeds, the best seed and its variables, every term, report entry and constraint of
  the experiment at it, and ``run_dir`` (relative to the sweep folder); units in the
  Parquet metadata.
* ``sweep.md``: the same as text, with the optimal designs.
* ``sweep.png``: the best objective and the objective's terms at the optimum against the
  first swept field, for every base experiment.

:func:`run_sweep` returns a :class:`SweepResult` built from the points' run results.
"""

from __future__ import annotations

import copy
import itertools
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from seatopt.config import extends, paths
from seatopt.config.base import validate
from seatopt.config.overrides import WEIGHTS, matches, point_name, with_weights
from seatopt.config.yamlio import Lines, locate, tag_lines
from seatopt.design.experiment import Resolved, load_experiment, read_experiment, term_text
from seatopt.errors import ConfigError, SeatoptError
from seatopt.io import provenance, write_parquet, write_text
from seatopt.plots import sweep_figure
from seatopt.run.executors import Executor
from seatopt.run.result import RunResult
from seatopt.run.runner import (
    assembled,
    check_seeds_per_unit,
    check_workers,
    check_writable,
    finished_seeds,
    run_resolved,
)
from seatopt.run.stored import find_folders, read_record, read_table
from seatopt.studies.sweep_spec import SWEEP_FORBIDDEN_FIELDS, Sweep

__all__ = ["Point", "SweepResult", "collect", "expand", "load_sweep", "point_name", "run_sweep"]


# ----------------------------------------------------------------------------- reading

def _merge(base: dict, patch: dict, file: Path, lines: Lines) -> dict:
    out = copy.deepcopy(base)
    for k, v in patch.items():
        # axes and set merge by field (the extending file wins); everything else is replaced
        out[k] = {**out[k], **v} if k in ("axes", "set") and isinstance(v, dict) and \
            isinstance(out.get(k), dict) else v
    return out


def load_sweep(source: str | Path) -> tuple[Sweep, Path, dict]:
    """Read and validate a sweep file (a name in ``configs/sweeps`` or a path).

    A sweep file may ``extends:`` another; ``axes`` and ``set`` merge field by field.

    Returns
    -------
    sweep, file, lines : the validated sweep, its path, and ``(file, line)`` per field.
    """
    file = paths.resolve(source, "sweeps")
    merged, chain = extends.resolve(file, "sweeps", ConfigError, "sweep", _merge)
    lines: dict = {}
    for f, _, ln in chain:
        lines.update(tag_lines(ln, f))
    return validate(Sweep, merged, file=file, lines=lines), Path(file), lines


@dataclass
class Point:
    """One point of a sweep on one base experiment."""

    base_file: Path
    base_name: str
    values: dict[str, Any]  # swept field -> value (with a weight that follows the other)
    swept: tuple[str, ...]  # the fields that are axes (values also holds derived weights)
    name: str
    overrides: dict[str, Any]


def _where(lines: dict, loc: tuple) -> dict:
    hit = locate(lines, loc)
    return {"file": hit[0] if hit else None, "line": hit[1] if hit else None}


def _combos(sweep: Sweep) -> list[dict[str, Any]]:
    fields = list(sweep.axes)
    values = [sweep.values(f) for f in fields]
    rows = itertools.product(*values) if sweep.mode == "product" else zip(*values, strict=True)
    return [dict(zip(fields, r, strict=True)) for r in rows]


def expand(sweep: Sweep, file: Path, lines: dict, *, overrides: dict[str, Any] | None = None,
           out: Path) -> list[Point]:
    """Every point of ``sweep``, base experiment by base experiment (not validated yet)."""
    overrides = dict(overrides or {})
    for key in overrides:
        if key in SWEEP_FORBIDDEN_FIELDS or key.startswith("optimizer.seeds."):
            # ignored before: each point is named by the sweep (its folder), under the sweep's
            # folder, with the sweep's seeds; refused as the sweep file's `set:` refuses them
            raise ConfigError("the sweep sets this field itself: each point is named by its folder "
                              "<experiment>__<field>_<value>, under <out>/<sweep name>/, and runs "
                              "the sweep's seeds", field=f"--set {key}", expected="the sweep file's "
                              "name: for its folder, --out for where it goes, --seeds for its seeds")
        if key in sweep.axes:
            raise ConfigError(f"--set {key}: this field is an axis of the sweep", field="--set",
                              **_where(lines, ("axes", key)))
    fixed = set(sweep.set) | set(overrides)
    points = []
    names: dict[str, dict] = {}  # folder name -> point, over all base experiments
    for i, base in enumerate(sweep.experiments):
        where = _where(lines, ("experiments", i))
        try:
            if paths.looks_like_path(base):
                base_file = (file.parent / base).resolve()
                if not base_file.is_file():
                    raise ConfigError(f"the experiment file does not exist: {base_file}")
            else:
                base_file = paths.resolve(base, "experiments").resolve()
        except SeatoptError as exc:
            raise ConfigError(exc.message, field=f"experiments.{i}", expected=exc.expected or
                              "an experiment name or a path relative to this file", **where) from None
        base_name = load_experiment(base_file).config.name
        written, _ = read_experiment(base_file)  # the fields as the file writes them
        paths_of = {k: _concrete(k, written, lines) for k in [*sweep.set, *sweep.axes]}
        for combo in _combos(sweep):
            # the weight that follows a swept one, as the run will set it (a column of the table)
            values = {**combo, **{k: v for k, v in with_weights(combo).items()
                                  if k not in combo and k not in fixed}}
            name = point_name(base_name, combo)
            if name in names:
                raise ConfigError(f"two points get the folder name {name!r} ({names[name]} and {combo})",
                                  field="axes", expected="values that differ in letters or digits, and "
                                  "base experiments of different names", **_where(lines, ("axes",)))
            names[name] = combo
            ov = {**_spread(sweep.set, paths_of), **overrides, **_spread(values, paths_of),
                  "name": name, "output": str(out)}
            points.append(Point(base_file, base_name, values, tuple(combo), name, ov))
    return points


def _concrete(key: str, cfg: dict, lines: dict) -> list[str]:
    """Expand a (possibly wildcard) path into the fields it names in a base experiment's config.

    ``variables.*.scale`` -> ``variables.k1v.scale``, ``variables.k1h.scale``, ...
    """
    if "*" not in key:
        return [key]
    found = [""]
    node_of = {"": cfg}
    for part in key.split("."):
        nxt = []
        for prefix in found:
            node = node_of[prefix]
            keys = list(node) if part == "*" and isinstance(node, dict) else [part]
            for k in keys:
                path = f"{prefix}.{k}" if prefix else k
                nxt.append(path)
                node_of[path] = node.get(k, {}) if isinstance(node, dict) else {}
        found = nxt
    if not found:
        section = "axes" if ("axes", key) in lines else "set"
        raise ConfigError(f"{key!r} matches no field of the base experiment", field=f"{section}.{key}",
                          **_where(lines, (section, key)))
    return found


def _spread(values: dict[str, Any], paths_of: dict[str, list[str]]) -> dict[str, Any]:
    """Dotted field -> value, with every wildcard path replaced by the fields it names."""
    return {p: v for k, v in values.items() for p in paths_of.get(k, [k])}


def _resolve_point(p: Point, seeds: Sequence[int] | None, sweep: Sweep, lines: dict,
                   cli: dict[str, Any]) -> Resolved:
    """Resolve one point.

    An error caused by a swept or set value is reported against the sweep file (or
    ``--set``), naming the point.
    """
    try:
        exp = load_experiment(p.base_file, overrides=p.overrides)
        exp = exp.with_seeds(seeds) if seeds else exp
        check_writable(exp)
        return exp
    except SeatoptError as exc:
        field = getattr(exc, "override", None) or exc.field or ""

        def hits(key: str) -> bool:
            return bool(field) and matches(key, field)

        point = ", ".join(f"{k}={v}" for k, v in p.values.items())
        for key in p.values:
            if hits(key):
                axis = key if key in sweep.axes else next(k for k in p.swept if k in WEIGHTS)
                raise ConfigError(f"at the point {point} of {p.base_name}: {exc.message}",
                                  field=f"axes.{axis}", expected=exc.expected, found=exc.found,
                                  **_where(lines, ("axes", axis))) from None
        for key in cli:
            if hits(key):
                raise ConfigError(f"{p.base_name}: {exc.message}", field=f"--set {key}",
                                  expected=exc.expected, found=exc.found) from None
        for key in sweep.set:
            if hits(key):
                raise ConfigError(f"{p.base_name}: {exc.message}", field=f"set.{key}",
                                  expected=exc.expected, found=exc.found, **_where(lines, ("set", key))
                                  ) from None
        raise


# ----------------------------------------------------------------------------- running

@dataclass(frozen=True)
class SweepResult:
    """A finished sweep: its folder, its table (``sweep.parquet``) and every point's run.

    Attributes
    ----------
    folder : Path
        ``<out>/<sweep>/``.
    table : DataFrame
        One row per point and base experiment; ``attrs["units"]`` the columns' units.
    points : list of Point
    runs : list of RunResult
        The points' runs, in the order of ``points``.
    figure : Path
        ``sweep.png``.
    report : str
        ``sweep.md``.
    """

    folder: Path
    table: pd.DataFrame
    points: list[Point]
    runs: list[RunResult]
    figure: Path
    report: str


def run_sweep(source: str | Path, *, seeds: Sequence[int] | None = None,
              overrides: dict[str, Any] | None = None, out: str | Path | None = None,
              executor: Executor | None = None, workers: int = 1, seeds_per_unit: int | None = None,
              progress: Callable[[str], None] | None = print, live: bool | None = None) -> SweepResult:
    """Run a sweep file's points (resuming finished ones), then write its tables and figure.

    Parameters
    ----------
    source : str or Path
        Sweep name in ``configs/sweeps`` or a path.
    seeds : sequence of int, optional
        Seeds of every point (default: the sweep's ``seeds``, else each experiment's).
    overrides : dict, optional
        Dotted field -> value for every point (``--set``), e.g. a smaller budget.
    out : path, optional
        Parent of the sweep's folder (default: the sweep's ``output``).
    executor : Executor, optional
        Where the work runs; default a process pool of ``workers`` (serial for 1).
    seeds_per_unit : int, optional
        Seeds per unit of work (see :func:`seatopt.run.runner.run_jobs`).

    Returns
    -------
    SweepResult
    """
    check_seeds_per_unit(seeds_per_unit)  # before any folder is made
    if executor is None:
        check_workers(workers)
    sweep, file, lines = load_sweep(source)
    folder = Path(out if out is not None else sweep.output) / sweep.name
    seeds = list(seeds) if seeds else sweep.seeds
    cli = dict(overrides or {})
    points = expand(sweep, file, lines, overrides=cli, out=folder)
    exps = [_resolve_point(p, seeds, sweep, lines, cli) for p in points]  # all, before any runs
    complete = sum(assembled(e) for e in exps)
    n_total = sum(len(e.config.optimizer.seeds) for e in exps)
    n_done = sum(len(finished_seeds(e)) for e in exps)
    if progress:
        progress(f"sweep {sweep.name}: {len(points)} point(s) ({len(sweep.experiments)} experiment(s) x "
                 f"{len(points) // len(sweep.experiments)}), {n_total} seed(s); reused {complete} complete "
                 f"point(s) and {n_done} finished seed(s); {n_total - n_done} seed(s) to run -> {folder}")
    runs = run_resolved(exps, workers=workers, executor=executor, progress=progress,
                        seeds_per_unit=seeds_per_unit, live=live, label="point")
    rows = []
    for p, r in zip(points, runs, strict=True):
        rows.append({**{k: _cell(v) for k, v in p.values.items()}, "experiment": p.base_name,
                     "point": p.name, **optimum_row(r.optima, r.info),
                     "run_dir": str(r.folder.relative_to(folder))})
    table = pd.DataFrame(rows)
    table.attrs["units"] = units = {**_point_units(exps, list(points[0].values)), **_row_units(runs)}
    meta = {"sweep": sweep.name, "sweep_file": str(file), "axes": list(sweep.axes), "mode": sweep.mode,
            "set": sweep.set, "overrides": cli, "seeds": seeds,
            "run_ids": {p.name: e.hash for p, e in zip(points, exps, strict=True)},
            **provenance.record()}
    write_parquet(table, folder / "sweep.parquet", units=units, metadata=meta)
    terms = [n for n in dict.fromkeys(n for e in exps for n in e.terms) if n in table]
    title = sweep.description.strip().splitlines()[0] if sweep.description.strip() else ""
    weights = pd.DataFrame([{n: e.terms[n].weight if n in e.terms else np.nan for n in terms}
                            for e in exps], index=table.index)
    fig = sweep_figure(folder / "sweep.png", table, list(sweep.axes), terms, units=units,
                       title=f"Sweep {sweep.name}: {title}", labels=term_labels(exps, terms),
                       weights=weights)
    idle = [set((r.info.get("decomposition") or {}).get("idle") or {}) for r in runs]
    md = report(sweep, table, {p.base_name: list(e.names) for p, e in zip(points, exps, strict=True)},
                fig, _metric_columns(table, exps), unweighted=[
                    {n for n, w in row.items() if w == 0} for _, row in weights.iterrows()], idle=idle)
    write_text(folder / "sweep.md", md)
    if progress:
        progress(f"wrote {folder}/sweep.parquet, sweep.md, {fig.name}")
    return SweepResult(folder, table, points, runs, fig, md)


def term_labels(exps: Sequence[Resolved], names: Sequence[str]) -> dict[str, str]:
    """Label each term's quantity for an axis: ``RMS(sth_x, 1–2 Hz)`` and the output's description.

    As the (first) experiment that has the term defines them.
    """
    out = {}
    for n in names:
        e = next(e for e in exps if n in e.terms)
        t = e.terms[n]
        spec = e.model.spec.outputs.get(t.output)
        text = spec.description if spec is not None and spec.description else ""
        out[n] = term_text(t) + (f"\n{text}" if text else "")
    return out


def _metric_columns(table: pd.DataFrame, exps: Sequence[Resolved]) -> list[str]:
    """List the stored metrics (terms, report entries, constraints) that are columns of ``table``."""
    return [n for n in dict.fromkeys(n for e in exps for n in e.metrics) if n in table]


def _cell(v: Any) -> Any:
    """Write a swept value as a table cell: numbers and text as they are, others as JSON."""
    return v if isinstance(v, (int, float, str, bool)) or v is None else json.dumps(v)


def field_unit(exp: Resolved, field: str) -> str | None:
    """Return the SI unit of a dotted config field, where the schema or the model says it."""
    parts = field.split(".")
    m = exp.model
    if field in WEIGHTS:
        return "1"
    if len(parts) == 3 and parts[:2] == ["model", "parameters"] and parts[2] in m.param_index:
        return m.parameter_unit(parts[2])
    if len(parts) == 3 and parts[0] == "variables" and parts[2] in ("lower", "upper") \
            and parts[1] in m.param_index:
        return m.parameter_unit(parts[1])
    if parts[:2] in (["objective", "grid"], ["objective", "bands"]) and parts[-1] in ("fmin", "fmax", "df"):
        return "Hz"
    return None


def _point_units(exps: Sequence[Resolved], fields: list[str]) -> dict[str, str]:
    return {f: u for f in fields if (u := field_unit(exps[0], f)) is not None}


def _row_units(runs: Sequence[RunResult]) -> dict[str, str]:
    units: dict[str, str] = {}
    for r in runs:
        units.update(r.optima.attrs.get("units", {}))
    objective = {r.experiment.objective_unit for r in runs}
    best = objective.pop() if len(objective) == 1 else "mixed"
    for k in ("objective", "wall_s", "grid_rel_change"):
        units.pop(k, None)
    return {"best": best, "median": best, "worst": best, **units}


# ----------------------------------------------------------------------------- one row per run

def stored_metrics(config: dict) -> list[str]:
    """List the metrics a run of the experiment ``config`` (as in ``run.json``) stores per design.

    Its terms, report entries and constraints (``run.json`` holds the config with the
    objective's shorthand translated into terms).
    """
    obj = config.get("objective", {})
    return [*obj.get("terms", {}), *obj.get("report", {}), *config.get("constraints", {})]


def optimum_row(optima: pd.DataFrame, info: dict) -> dict[str, Any]:
    """Summarise the optimum of a finished run (its ``optima`` and ``run.json`` mapping ``info``).

    Best, median and worst objective over seeds, the best seed, its variables and its
    stored metrics.
    """
    y = optima["objective"]
    best = optima.loc[y.idxmin()]
    stored = set(stored_metrics(info["config"]))
    metrics = [c for c in optima.columns if c in stored]  # in the run's own order
    variables = sorted(info["config"]["variables"])
    return {"model": best["model"], "run_id": info.get("run_id", info["config_hash"]),
            "n_seeds": len(optima),
            "best": float(y.min()), "median": float(y.median()), "worst": float(y.max()),
            "best_seed": int(best["seed"]), **{m: float(best[m]) for m in metrics},
            **{v: float(best[v]) for v in variables}}


def _flatten(obj: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(obj, dict):
        out = {}
        for k, v in obj.items():
            out.update(_flatten(v, f"{prefix}{k}."))
        return out or {prefix[:-1]: {}}
    return {prefix[:-1]: obj}


def _overridden(rj: dict) -> dict[str, Any]:
    """Return a run's overridden fields.

    Recorded in run.json, or else found by comparing its config with the config file's
    (for runs made before overrides were recorded).
    """
    if "overrides" in rj:
        return {k: v for k, v in rj["overrides"].items() if k not in ("name", "output")}
    file = rj.get("config_file")
    if not file or not Path(file).is_file():
        return {}
    try:
        plain = load_experiment(file).config.model_dump(mode="json")
    except SeatoptError:
        return {}
    a, b = _flatten(plain), _flatten(rj["config"])
    skip = ("name", "output", "optimizer.seeds", "description")
    return {k: b[k] for k in b if k not in skip and a.get(k, object()) != b[k]}


def _read_finished(d: Path) -> tuple[dict, pd.DataFrame]:
    """Read a found run folder's ``run.json`` and ``optima.parquet``; ConfigError if damaged."""
    rj = read_record(d / "run.json")
    cfg = rj["config"]
    if (not isinstance(rj.get("experiment"), str) or not isinstance(cfg.get("variables"), dict)
            or not isinstance(rj.get("overrides", {}), dict)):
        raise ConfigError("no experiment name, variables or overrides", file=d / "run.json",
                          expected="the run record seatopt wrote")
    optima = read_table(d / "optima.parquet", ["model", "seed", "objective", *cfg["variables"]])
    return rj, optima


def collect(dirs: Sequence[str | Path], skip: Callable[[str], None] | None = None) -> pd.DataFrame:
    """Tabulate the optima of every finished run folder under ``dirs``, one row per run.

    The fields each run overrode (one column per dotted path) come first.

    Parameters
    ----------
    dirs : sequence of str or Path
        Folders searched (at any depth) for run folders.
    skip : callable, optional
        Called with one line for each damaged run folder (its ``run.json`` or
        ``optima.parquet`` unreadable, a FIFO or device, incomplete or too long), which
        is then left out; by default the first one raises its ConfigError.
    """
    rows, fields = [], []
    for d in find_folders(dirs):  # walked without recursion and without following links
        try:
            rj, optima = _read_finished(d)
        except ConfigError as err:
            if skip is None:
                raise
            skip(f"skipped {d}: {err}")
            continue
        ov = {k: _cell(v) for k, v in _overridden(rj).items()}
        fields += [k for k in ov if k not in fields]
        rows.append({**ov, "experiment": rj["experiment"], **optimum_row(optima, rj), "run_dir": str(d)})
    table = pd.DataFrame(rows)
    if table.empty:
        return table
    return table[fields + [c for c in table.columns if c not in fields]]


# ----------------------------------------------------------------------------- report

def _num(v: Any, nd: int = 4) -> str:
    if isinstance(v, (float, np.floating)):
        return "—" if not np.isfinite(v) else f"{v:.{nd}g}"
    return str(v)


def report(sweep: Sweep, table: pd.DataFrame, variables: dict[str, list[str]], figure: Path,
           metrics: list[str], *, unweighted: Sequence[set[str]], idle: Sequence[set[str]]) -> str:
    """Write the Markdown summary of a sweep: ``metrics`` and optimal designs per point.

    ``variables`` maps a base experiment to its design variables.

    ``unweighted`` and ``idle``, one set per row of ``table``: the terms of weight 0 at that
    point and the variables it did not optimise (``run.json``'s ``decomposition.idle``);
    their values are marked ``*`` (not optimised there), and the spread of a variable over
    the points counts only the points that optimised it.
    """
    pos = {i: n for n, i in enumerate(table.index)}
    fields = [c for c in table.columns if c in sweep.axes or c in WEIGHTS]

    def cell(c: str, text: str, skip: set[str]) -> str:
        return text + ("\\*" if c in skip else "")

    L = [f"# Sweep {sweep.name}", "", sweep.description.strip(), "",
         f"Axes: {', '.join(sweep.axes)} ({sweep.mode}); {len(table)} points; "
         f"seeds per point: {int(table['n_seeds'].iloc[0])}. Best and median objective over "
         "seeds; metrics and variables at the best seed. Every point is an optimisation of its "
         "own. Figure: "
         f"[{figure.name}]({figure.name}).", ""]
    marked = False
    for name, g in table.groupby("experiment", sort=False):
        model = g["model"].iloc[0]
        cols = [m for m in metrics if g[m].notna().any()]
        L += [f"## {name} ({model})", "",
              "| " + " | ".join(fields + ["best", "median"] + cols) + " |",
              "|" + "---|" * (len(fields) + 2 + len(cols))]
        for i, r in g.iterrows():
            skip = unweighted[pos[i]]
            marked |= bool(skip & set(cols))
            L.append("| " + " | ".join([_num(r[c]) for c in fields + ["best", "median"]] +
                                       [cell(c, _num(r[c]), skip) for c in cols]) + " |")
        names = variables[name]
        L += ["", "Optimal design (best seed):", "",
              "| " + " | ".join(fields + names) + " |", "|" + "---|" * (len(fields) + len(names))]
        for i, r in g.iterrows():
            skip = idle[pos[i]]
            marked |= bool(skip & set(names))
            L.append("| " + " | ".join([_num(r[c]) for c in fields] +
                                       [cell(v, f"{r[v]:g}", skip) for v in names]) + " |")
        spread = {}
        for v in names:
            vals = [float(r[v]) for i, r in g.iterrows() if v not in idle[pos[i]]]
            if not vals:
                spread[v] = np.nan  # optimised at no point
            else:
                spread[v] = max(vals) / min(vals) if min(vals) > 0 else np.inf
        L += ["", "Largest / smallest value of each variable over the points that optimise it: " +
              ", ".join(f"{v} {s:.3g}" for v, s in spread.items()) + ".", ""]
    if marked:
        L += ["\\* not optimised at this point: a term of weight 0 there, or a variable no "
              "weighted term depends on (held at its nominal value: `decomposition.idle` in the "
              "point's `run.json`).", ""]
    return "\n".join(L) + "\n"
