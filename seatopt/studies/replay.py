"""Agreement with the paper (``seatopt replay``): its optima under every reading.

The paper does not print its equations of motion, so our models are a reading of it. This
module evaluates the nominal seats and the paper's published optima (Tables 7–10) under
every combination of the readings listed in ``configs/studies/replay.yaml``:

* the model (every combination of the shipped variant files, composed as data by
  :func:`seatopt.model.core.compose_model`),
* how the paper computed its values (the frequency range of the RMS and of the max, and
  the frequency step of Eq. 6), as experiment overrides,
* which reported number is which metric (the text's word order),

and compares them with the values section 3 reports. It ranks the readings, checks the
paper's qualitative claims about Figures 3–8 under each, lists the values no reading
reproduces, and compares our committed optima with the paper's on the same model and
reading, including whether the paper's optimum is a local optimum.

The default reading (the first entry of every dimension) is evaluated by
:func:`evaluate`, the very function the Table 11 report's replay uses
(:func:`paper_optima_rows`), so its numbers equal that report's by construction.

Outputs (``runs/replay/`` by default): ``replay.parquet`` (one row per reading × table ×
metric), ``ranking.parquet``, ``claims.parquet``, ``disagreements.parquet``,
``local.parquet`` and ``replay.md``.
"""

from __future__ import annotations

import dataclasses
import itertools
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from pydantic import Field

from seatopt.config import paths
from seatopt.config.base import Strict, validate
from seatopt.config.registry import POLISHERS
from seatopt.config.yamlio import load_yaml
from seatopt.design.experiment import Resolved, load_experiment
from seatopt.design.problem import Problem
from seatopt.errors import ConfigError, SeatoptError
from seatopt.io import check_output_folder, provenance, write_parquet, write_text
from seatopt.model.core import Model, compose_model
from seatopt.optimize.common import Encoding
from seatopt.run.stored import read_table
from seatopt.studies.study_spec import Study, load_study

METRICS = ("rms_sth_x", "max_sth_x", "rms_sth", "max_sth")
SWAP = {"rms_sth_x": "rms_sth", "rms_sth": "rms_sth_x", "max_sth_x": "max_sth",
        "max_sth": "max_sth_x", "objective": "objective"}
_PREDICATE = re.compile(r"^\s*(\w+)\.(\w+)\s*([<>])\s*(\w+)\.(\w+)\s*$")


def _predicate(text: str) -> tuple[str, str, str, str, str]:
    """Split a claim's predicate ``A.metric < B.metric`` (the schema checked its form)."""
    m = _PREDICATE.match(text)
    if m is None:
        raise ValueError(f"not a predicate 'A.metric < B.metric': {text!r}")
    a, ma, op, b, mb = m.groups()
    return a, ma, op, b, mb


# --------------------------------------------------------------------------- config

class MetricRange(Strict):
    """Experiment overrides (dotted paths) for the RMS and for the max."""

    rms: dict[str, Any] = Field(default_factory=dict)
    max: dict[str, Any] = Field(default_factory=dict)


class Claim(Strict):
    """A qualitative claim of the paper as a predicate ``A.metric < B.metric``."""

    figure: int
    text: str
    predicate: str = Field(pattern=_PREDICATE.pattern)


class LocalSearch(Strict):
    """Single-variable moves and the integer compass search from the paper's optimum.

    The search is the polishers' compass with steps in design units:
    ``max(1, round(step * x))``, halved down to ``min_step``, a move improving by more than
    1e-12 of the value.
    """

    move: float = Field(default=0.10, gt=0, lt=1)
    step: float = Field(default=0.10, gt=0, lt=1)
    min_step: float = Field(default=0.005, gt=0, lt=1)
    max_evaluations: int = Field(default=4000, ge=1)


class ReplayConfig(Strict):
    """``configs/studies/replay.yaml``: the reading dimensions and what to check."""

    name: str
    study: str = "table11"
    our_optima: str = "runs/reference/optima.parquet"
    variants: dict[str, dict[str, str]]
    metric_ranges: dict[str, MetricRange] = Field(min_length=1)
    grids: dict[str, dict[str, Any]] = Field(min_length=1)
    value_orders: dict[str, list[str]] = Field(min_length=1)
    within: float = Field(default=0.10, gt=0)
    claims: list[Claim] = Field(default_factory=list)
    local_search: LocalSearch = Field(default_factory=LocalSearch)


@dataclasses.dataclass(frozen=True)
class Reading:
    """One reading: model flags, metric range, grid and value order (names in the config)."""

    flags: tuple[str, ...]
    metric_range: str
    grid: str
    value_order: str

    @property
    def model_reading(self) -> str:
        """The model flags joined by ``+`` (``default`` for none)."""
        return "+".join(self.flags) or "default"

    @property
    def name(self) -> str:
        """The reading's name: its four dimensions joined by ``|``."""
        return f"{self.model_reading} | {self.metric_range} | {self.grid} | {self.value_order}"


def _error(path: Path, lines: dict, loc: tuple, message: str, **kw: Any) -> ConfigError:
    """Return the error of the field ``loc`` of the file ``path``, at its line."""
    return ConfigError(message, file=path, field=".".join(map(str, loc)), line=lines.get(loc), **kw)


def load_config(name_or_path: str | Path = "replay") -> tuple[ReplayConfig, Path]:
    """Read and validate a replay file (a name in ``configs/studies`` or a path)."""
    path = paths.resolve(name_or_path, "studies")
    data, lines = load_yaml(path)
    cfg = validate(ReplayConfig, data, file=path, lines=lines)
    for i, c in enumerate(cfg.claims):
        _, m1, _, _, m2 = _predicate(c.predicate)
        for m in (m1, m2):
            if m not in METRICS:
                raise _error(path, lines, ("claims", i, "predicate"),
                             f"unknown metric {m!r} in the predicate",
                             expected=f"one of {', '.join(METRICS)}")
    for flag, files in cfg.variants.items():
        for base, name in files.items():
            for what, value in (("base model", base), ("variant", name)):
                try:
                    paths.resolve(value, "models")
                except SeatoptError as exc:
                    raise _error(path, lines, ("variants", flag, base), f"{what} {value!r}: {exc.message}",
                                 expected=exc.expected) from None
    return cfg, path


def check_paper_optima(study: Study, path: Path) -> None:
    """Refuse a published optimum whose values its model does not admit (a stiffness < 0).

    The values are checked as ``seatopt curves --set`` checks one (``Model.params``).
    """
    lines = load_yaml(path)[1]
    for i, po in enumerate(study.paper_optima):
        model = load_experiment(po.experiment).model
        for name, value in po.values.items():
            try:
                model.params({name: value})
            except SeatoptError as exc:
                raise _error(path, lines, ("paper_optima", i, "values", name), exc.message,
                             expected=exc.expected, found=exc.found) from None


def check_against_study(cfg: ReplayConfig, path: Path, study: Study) -> None:
    """Claims name known designs and value orders name the study's optima."""
    lines = load_yaml(path)[1]
    exps = [po.experiment for po in study.paper_optima]
    designs = [f"T{po.table}" for po in study.paper_optima]
    designs += list(dict.fromkeys(load_experiment(e).model.name for e in exps))
    for i, c in enumerate(cfg.claims):
        a, _, _, b, _ = _predicate(c.predicate)
        for d in (a, b):
            if d not in designs:
                raise _error(path, lines, ("claims", i, "predicate"),
                             f"unknown design {d!r} in the predicate",
                             expected=f"one of {', '.join(designs)}")
    for order, names in cfg.value_orders.items():
        for j, n in enumerate(names):
            if n not in exps:
                raise _error(path, lines, ("value_orders", order, j),
                             f"{n!r} is not an experiment with a published optimum",
                             expected=f"one of {', '.join(exps)}")


def readings(cfg: ReplayConfig) -> list[Reading]:
    """Every combination of the config's dimensions; the default reading first.

    Model flags come in every subset (fewest flags first, config order within).
    """
    flags = list(cfg.variants)
    subsets = [c for r in range(len(flags) + 1) for c in itertools.combinations(flags, r)]
    return [Reading(s, m, g, o) for s in subsets for m in cfg.metric_ranges
            for g in cfg.grids for o in cfg.value_orders]


# --------------------------------------------------------------------------- evaluation

def evaluate(exp: Resolved, X: np.ndarray, max_exp: Resolved | None = None) -> dict[str, np.ndarray]:
    """RMS and max of STH, STH_x and the experiment's objective for designs ``X``.

    Parameters
    ----------
    exp : Resolved
        The experiment (model, bands, grid, weights); its bands give the RMS, and the max
        unless ``max_exp`` is given.
    X : ndarray, shape (B, n_var)
        Designs in ``exp.names`` order [N/m, N*s/m].
    max_exp : Resolved, optional
        The same experiment with the frequency range of the max (a metric-range reading).

    Returns
    -------
    dict
        ``rms_sth_x, max_sth_x, rms_sth, max_sth`` (dimensionless) and ``objective``
        (Eq. 7 or 8 with the experiment's weights), each of shape (B,).
    """
    X = np.atleast_2d(np.asarray(X, float))
    prob = Problem(exp)
    metrics = prob.metrics(X)
    if max_exp is not None and max_exp is not exp:
        other = Problem(max_exp).metrics(X)
        metrics = {k: (other[k] if k.startswith("max_") else v) for k, v in metrics.items()}
    metrics["objective"] = prob.combine(metrics)
    return {k: metrics[k] for k in (*METRICS, "objective")}  # the paper's order


def paper_optima_rows(study: Study, exps: dict[str, Resolved]) -> pd.DataFrame:
    """Evaluate the paper's published optima through the given experiments (the default reading).

    Beside section 3's reported values: the Table 11 report's replay.
    """
    rows = []
    for po in study.paper_optima:
        if po.experiment not in exps:
            continue
        exp = exps[po.experiment]
        ours = {k: float(v[0]) for k, v in evaluate(exp, _design(exp, po.values)).items()}
        reported = study.paper_reported.get(po.experiment, {})
        for k, v in ours.items():
            rep = reported.get(k, np.nan)
            rows.append({"experiment": po.experiment, "table": po.table, "metric": k,
                         "ours_at_paper_optimum": v, "paper_reported": rep,
                         "rel_diff": (v - rep) / rep if np.isfinite(rep) else np.nan})
    return pd.DataFrame(rows)


def _design(exp: Resolved, values: dict[str, float]) -> np.ndarray:
    missing = [n for n in exp.names if n not in values]
    if missing:
        raise ConfigError(f"the published optimum lacks variable(s) {missing} of {exp.config.name}")
    return np.array([[values[n] for n in exp.names]], float)


class _Cache:
    """Experiments and composed models, each built once."""

    def __init__(self, cfg: ReplayConfig) -> None:
        self.cfg = cfg
        self._exps: dict[tuple, Resolved] = {}
        self._models: dict[tuple, Model] = {}
        self._chains: dict = {}  # model files read once

    def files(self, base: str, flags: tuple[str, ...]) -> tuple[str, ...]:
        return tuple(self.cfg.variants[f][base] for f in flags if base in self.cfg.variants[f])

    def model(self, base: str, files: tuple[str, ...]) -> Model:
        if (base, files) not in self._models:
            self._models[(base, files)] = compose_model(base, list(files), chains=self._chains)
        return self._models[(base, files)]

    def experiment(self, name: str, files: tuple[str, ...], overrides: dict) -> Resolved:
        key = (name, files, tuple(sorted(overrides.items())))
        if key in self._exps:
            return self._exps[key]
        if files:  # the same experiment on the composed model
            exp = self.experiment(name, (), overrides)
            m = self.model(exp.model.name, files)
            exp = dataclasses.replace(exp, model=m, base=m.params(exp.config.model.parameters)[0])
        else:
            exp = load_experiment(name, overrides=dict(overrides) or None)
        self._exps[key] = exp
        return exp

    def pair(self, name: str, base: str, r: Reading) -> tuple[Resolved, Resolved]:
        """Return the experiment for the RMS (and the objective) and the one for the max."""
        files = self.files(base, r.flags)
        grid = self.cfg.grids[r.grid]
        mr = self.cfg.metric_ranges[r.metric_range]
        return (self.experiment(name, files, {**mr.rms, **grid}),
                self.experiment(name, files, {**mr.max, **grid}))

    def objective_problem(self, name: str, base: str, r: Reading) -> Problem:
        """Return the cell's objective as a problem, on the reading's RMS or max experiment."""
        rms_exp, max_exp = self.pair(name, base, r)
        aggregates = {t.aggregate for t in rms_exp.terms.values()}
        return Problem(rms_exp if aggregates == {"rms"} else max_exp)


    def base_model(self, name: str) -> str:
        """Return the model an experiment names (``harsha9``, ``headrest10``)."""
        return self.experiment(name, (), {}).model.name


def replay_rows(cfg: ReplayConfig, study: Study, cache: _Cache,
                rs: list[Reading]) -> tuple[pd.DataFrame, dict]:
    """One row per reading × table × metric; and the metrics per (reading, design)."""
    cells = [(po.table, po.experiment, po.values) for po in study.paper_optima]
    bases = {e: cache.base_model(e) for _, e, _ in cells}
    nominal_exp: dict[str, str] = {}  # one experiment per base model gives its nominal seat
    for _, e, _ in cells:
        nominal_exp.setdefault(bases[e], e)
    rows, by_design = [], {}
    computed: dict[tuple, dict] = {}
    for r in rs:
        key = (r.flags, r.metric_range, r.grid)
        if key not in computed:
            designs = {}
            for table, e, values in cells:
                rms_exp, max_exp = cache.pair(e, bases[e], r)
                X = [_design(rms_exp, values)[0]]
                with_nominal = nominal_exp[bases[e]] == e
                if with_nominal:
                    X.append(rms_exp.base[[rms_exp.model.param_index[n] for n in rms_exp.names]])
                values_at = evaluate(rms_exp, np.array(X), max_exp)
                designs[f"T{table}"] = (table, e, {k: float(v[0]) for k, v in values_at.items()})
                if with_nominal:
                    designs[bases[e]] = ("nominal", e, {k: float(v[1]) for k, v in values_at.items()})
            computed[key] = designs
        designs = computed[key]
        by_design[r] = {d: v[2] for d, v in designs.items()}
        swapped = set(cfg.value_orders[r.value_order])
        for design, (table, e, m) in designs.items():
            reported = study.paper_reported.get(e, {}) if table != "nominal" else {}
            for metric, v in m.items():
                label = SWAP[metric] if e in swapped else metric
                rep = float(reported.get(label, np.nan))
                rows.append({"reading": r.name, "model_reading": r.model_reading,
                             "metric_range": r.metric_range, "grid": r.grid,
                             "value_order": r.value_order, "design": design,
                             "experiment": e, "model": bases[e], "table": table,
                             "metric": metric, "reported_as": label if np.isfinite(rep) else None,
                             "paper": rep, "ours": v,
                             "rel_diff": (v - rep) / rep if np.isfinite(rep) else np.nan})
    return pd.DataFrame(rows), by_design


def _claims(cfg: ReplayConfig, study: Study, by_design: dict, rs: list[Reading]) -> pd.DataFrame:
    tables = {f"T{po.table}": study.paper_reported.get(po.experiment, {}) for po in study.paper_optima}
    rows = []
    for r in rs:
        if r.value_order != next(iter(cfg.value_orders)):
            continue  # the value order does not change our curves
        m = by_design[r]
        for c in cfg.claims:
            a, ma, op, b, mb = _predicate(c.predicate)
            lhs, rhs = m[a][ma], m[b][mb]
            pa, pb = tables.get(a, {}).get(ma, np.nan), tables.get(b, {}).get(mb, np.nan)
            rows.append({"reading": f"{r.model_reading} | {r.metric_range} | {r.grid}",
                         "model_reading": r.model_reading, "metric_range": r.metric_range,
                         "grid": r.grid, "figure": c.figure, "claim": c.text,
                         "predicate": c.predicate, "lhs": lhs, "rhs": rhs,
                         "holds": bool(lhs < rhs if op == "<" else lhs > rhs),
                         "paper_lhs": pa, "paper_rhs": pb,
                         "paper_holds": (bool(pa < pb if op == "<" else pa > pb)
                                         if np.isfinite(pa) and np.isfinite(pb) else None)})
    return pd.DataFrame(rows)


def rank(replay: pd.DataFrame, claims: pd.DataFrame, within: float) -> pd.DataFrame:
    """Rank the readings by the median absolute relative difference over the reported values.

    Then by the count within ``within``, then by the maximum.
    """
    rep = replay[replay["paper"].notna()].assign(abs_rel=lambda d: d["rel_diff"].abs())
    g = rep.groupby("reading", sort=False)
    out = pd.DataFrame({
        "median_abs_rel": g["abs_rel"].median(), "max_abs_rel": g["abs_rel"].max(),
        "n_within": g["abs_rel"].apply(lambda s: int((s <= within).sum())),
        "n_values": g["abs_rel"].size(),
    })
    first = rep.drop_duplicates("reading").set_index("reading")
    for col in ("model_reading", "metric_range", "grid", "value_order"):
        out[col] = first[col]
    if len(claims):
        held = claims.groupby("reading")["holds"].agg(["sum", "size"])
        key = out["model_reading"] + " | " + out["metric_range"] + " | " + out["grid"]
        out["claims_held"] = held["sum"].reindex(key).to_numpy().astype(int)
        out["claims_total"] = held["size"].reindex(key).to_numpy().astype(int)
    out = out.reset_index()
    out["order"] = np.arange(len(out))  # the config's order: the default reading is 0
    out = out.sort_values(["median_abs_rel", "n_within", "max_abs_rel", "order"],
                          ascending=[True, False, True, True], kind="stable")
    out["rank"] = np.arange(1, len(out) + 1)
    return out.drop(columns="order").reset_index(drop=True)


def disagreements(replay: pd.DataFrame, within: float) -> pd.DataFrame:
    """Find for every reported value the range of ours, the closest reading and whether one reproduces it.

    A reading reproduces a value within ``within`` (relative).
    """
    rep = replay[replay["paper"].notna()].assign(abs_rel=lambda d: d["rel_diff"].abs())
    rows = []
    for (table, label), g in rep.groupby(["table", "reported_as"], sort=False):
        best = g.loc[g["abs_rel"].idxmin()]
        same = g[g["metric"] == label]  # readings that pair the value with the metric it names
        best_same = same.loc[same["abs_rel"].idxmin()]
        default = g.iloc[0]
        rows.append({"table": table, "experiment": best.experiment, "reported_as": label,
                     "paper": best.paper, "ours_default": default.ours,
                     "rel_default": default.rel_diff, "ours_min": g["ours"].min(),
                     "ours_max": g["ours"].max(), "closest": best.ours,
                     "closest_rel": best.rel_diff, "closest_reading": best.reading,
                     "n_readings_within": int(g.loc[g["abs_rel"] <= within, "reading"].nunique()),
                     "reproduced": bool(best.abs_rel <= within),
                     "closest_same_metric": best_same.ours, "closest_same_metric_rel": best_same.rel_diff,
                     "reproduced_same_metric": bool(best_same.abs_rel <= within)})
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- local search

def single_moves(prob: Problem, x: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                 move: float) -> pd.DataFrame:
    """Objective after moving one variable by ±``move`` (rounded, clipped to the bounds)."""
    X, rows = [], []
    for i in range(x.size):
        for s in (-1, 1):
            xi = x.copy()
            xi[i] = np.clip(np.round(x[i] * (1 + s * move)), lower[i], upper[i])
            X.append(xi)
            rows.append({"variable": prob.exp.names[i], "move": s * move, "value": xi[i]})
    return pd.DataFrame(rows).assign(objective=prob(np.array(X)))


def search_readings(rs: list[Reading], ranking: pd.DataFrame) -> list[Reading]:
    """Choose the readings where ours and the paper's optimum are compared.

    The default reading, the best model reading with the default metric range, grid and
    value order (the paper's own band objective, Eq. 7-8), and the best reading overall.
    """
    by_name = {r.name: r for r in rs}
    d = rs[0]
    same = ranking[(ranking["metric_range"] == d.metric_range) & (ranking["grid"] == d.grid)
                   & (ranking["value_order"] == d.value_order)]
    chosen = [d, by_name[same["reading"].iloc[0]], by_name[ranking["reading"].iloc[0]]]
    return list(dict.fromkeys(chosen))


def ours_against_theirs(cfg: ReplayConfig, study: Study, cache: _Cache, our_optima: pd.DataFrame,
                        rs: list[Reading]) -> pd.DataFrame:
    """Compare ours and the paper's optimum per reading: objectives, single moves, a compass search.

    For each published optimum and reading: ours vs the paper's objective, the paper's
    single-variable moves and a compass search from it.
    """
    ls = cfg.local_search
    rows = []
    for r in rs:
        for po in study.paper_optima:
            base = cache.base_model(po.experiment)
            prob = cache.objective_problem(po.experiment, base, r)
            exp = prob.exp
            xp = _design(exp, po.values)[0]
            mine = our_optima[our_optima["experiment"] == po.experiment].set_index("variable")["ours"]
            if mine.empty:
                raise ConfigError(f"no committed optimum of {po.experiment}", field="our_optima")
            xo = mine.reindex(exp.names).to_numpy(float)
            yp, yo = (float(v) for v in prob(np.array([xp, xo])))
            mv = single_moves(prob, xp, exp.lower, exp.upper, ls.move)
            better = mv[mv["objective"] < yp * (1 - 1e-12)]
            best = mv.loc[mv["objective"].idxmin()]
            # The polishers' compass search in design units, from the paper's optimum (its
            # start evaluated alone, and counted): polls while fewer than max_evaluations
            # designs are evaluated, so the last poll may pass it by up to 2 n - 1.
            y0 = float(prob(xp[None, :])[0])
            s = POLISHERS["compass"].search(prob, Encoding(exp.lower, exp.upper, exp.integer, False),
                                            np.array(xp, float), y0, ls.max_evaluations - 2 + 2 * xp.size,
                                            step=ls.step, scale="value", min_step=ls.min_step, rtol=1e-12)
            xs, ys, ev = s.x, s.f, s.n_eval + 1
            at_lower = [n for n, v, lo in zip(exp.names, xs, exp.lower, strict=True) if v == lo]
            rows.append({
                "reading": r.name, "table": po.table, "experiment": po.experiment,
                "objective_paper": yp, "objective_ours": yo, "ours_better_pct": 100 * (yp - yo) / yp,
                "n_moves": len(mv), "n_improving_moves": len(better),
                "best_move": f"{best.variable} {best.move:+.0%}",
                "best_move_objective": float(best.objective),
                "local_optimum_pm10": bool(better.empty),
                "search_objective": ys, "search_evaluations": ev,
                "search_improvement_pct": 100 * (yp - ys) / yp,
                "search_at_lower_bound": ", ".join(at_lower),
                "search_design": ", ".join(f"{n}={v:g}" for n, v in zip(exp.names, xs, strict=True)),
            })
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- driver

def run_replay(config: str | Path = "replay", *, out: str | Path = "runs/replay",
               our_optima: str | Path | None = None,
               progress: Callable[[str], None] | None = print) -> Path:
    """Evaluate every reading and write the replay tables and report to ``out``.

    Parameters
    ----------
    config : str or Path
        Replay config (name in ``configs/studies`` or a path).
    out : path
        Output folder.
    our_optima : path, optional
        Our optima (``optima.parquet`` of a Table 11 study); default: the config's.
    """
    cfg, cfg_file = load_config(config)
    study, study_file = load_study(cfg.study)
    check_paper_optima(study, study_file)
    check_against_study(cfg, cfg_file, study)
    opt_path = Path(our_optima or cfg.our_optima)
    if not opt_path.is_file():
        raise ConfigError("our optima file does not exist (run `make table11` or give --optima)",
                          file=opt_path, field="our_optima", expected="an optima.parquet")
    check_output_folder(out)  # a dangling symlink or a file in its place: before any work
    mine = read_table(opt_path)  # one located line if damaged, its pages' CRCs verified
    cache = _Cache(cfg)
    rs = readings(cfg)
    if progress:
        progress(f"replay: {len(rs)} readings of {len(study.paper_optima)} published optima")
    replay, by_design = replay_rows(cfg, study, cache, rs)
    claims = _claims(cfg, study, by_design, rs)
    ranking = rank(replay, claims, cfg.within)
    dis = disagreements(replay, cfg.within)
    local = ours_against_theirs(cfg, study, cache, mine, search_readings(rs, ranking))
    out = Path(out)
    meta = {"replay_config": str(cfg_file), "study_file": str(study_file),
            "our_optima": str(opt_path), **provenance.record()}
    write_parquet(replay, out / "replay.parquet", units={"paper": "1", "ours": "1", "rel_diff": "1"},
                  metadata=meta)
    for name, frame in (("ranking", ranking), ("claims", claims), ("disagreements", dis), ("local", local)):
        write_parquet(frame, out / f"{name}.parquet", metadata=meta)
    md = report(cfg, study, replay, ranking, claims, dis, local, rs)
    write_text(out / "replay.md", md)
    if progress:
        progress(md)
    return out


# --------------------------------------------------------------------------- report

def fixed(v: float | None, nd: int = 3) -> str:
    """Write ``v`` with ``nd`` decimals; a dash for None or a non-finite float."""
    return "—" if v is None or (isinstance(v, float) and not np.isfinite(v)) else f"{v:.{nd}f}"


def _pct(v: float | None) -> str:
    return "—" if v is None or not np.isfinite(v) else f"{100 * v:+.1f}%"


def report(cfg: ReplayConfig, study: Study, replay: pd.DataFrame, ranking: pd.DataFrame,
           claims: pd.DataFrame, dis: pd.DataFrame, local: pd.DataFrame,
           rs: list[Reading]) -> str:
    """Write the replay as Markdown.

    Parameters
    ----------
    cfg : ReplayConfig
        The replay's config.
    study : Study
        The study whose published optima are replayed.
    replay, ranking, claims, dis, local : DataFrame
        The tables of :func:`replay_rows`, :func:`rank`, the claims, :func:`disagreements`
        and :func:`ours_against_theirs`.
    rs : list of Reading
        The readings, the default first.

    Returns
    -------
    str
        The report: the ranking, each dimension, the reported values, the values no
        reading reproduces, the paper against itself, its claims, ours against theirs.
    """
    default = rs[0].name
    best = ranking.iloc[0]
    drow = ranking[ranking["reading"] == default].iloc[0]
    w = f"{cfg.within:.0%}"
    L = ["# Agreement with the paper: its optima under every reading", "",
         f"{len(rs)} readings = {2 ** len(cfg.variants)} model readings (every combination of "
         f"{', '.join(cfg.variants)}) × metric ranges ({', '.join(cfg.metric_ranges)}) × grids "
         f"({', '.join(cfg.grids)}) × value orders ({', '.join(cfg.value_orders)}). Each is scored "
         f"on the {int(drow.n_values)} transmissibility values section 3 reports at the paper's "
         "optima (Tables 7–10): median and maximum |relative difference|, and how many are "
         f"within {w}. Claims: how many of the {len(cfg.claims)} qualitative claims about "
         "Figures 3–8 hold.", "",
         f"**Default reading** (`{default}`): median {fixed(100 * drow.median_abs_rel, 1)}%, max "
         f"{fixed(100 * drow.max_abs_rel, 1)}%, {int(drow.n_within)}/{int(drow.n_values)} within {w}, "
         f"rank {int(drow['rank'])} of {len(ranking)}.", "",
         f"**Best reading** (`{best.reading}`): median {fixed(100 * best.median_abs_rel, 1)}%, max "
         f"{fixed(100 * best.max_abs_rel, 1)}%, {int(best.n_within)}/{int(best.n_values)} within {w}.", "",
         "## Ranking (top 15 and the default)", "",
         "| rank | model reading | metric range | grid | value order | median | max | within "
         f"{w} | claims held |", "|---|---|---|---|---|---|---|---|---|"]
    show = pd.concat([ranking.head(15), ranking[ranking["reading"] == default]]).drop_duplicates("reading")
    for r in show.itertuples():
        L.append(f"| {r.rank} | {r.model_reading} | {r.metric_range} | {r.grid} | {r.value_order} | "
                 f"{100 * r.median_abs_rel:.1f}% | {100 * r.max_abs_rel:.1f}% | {r.n_within} | "
                 f"{getattr(r, 'claims_held', 0)}/{getattr(r, 'claims_total', 0)} |")
    L += _dimensions_section(cfg, replay, ranking)
    L += _values_section(replay, default, best.reading)
    L += _disagreements_section(dis, w)
    L += _paper_section(study, replay)
    L += _claims_section(claims, best, rs[0])
    L += _local_section(cfg, local)
    return "\n".join(L) + "\n"


def _dimensions_section(cfg: ReplayConfig, replay: pd.DataFrame, ranking: pd.DataFrame) -> list[str]:
    """Report each dimension on its own: the readings with each of its values."""
    L = ["", "## Each dimension on its own", "",
         "Best and median over all readings of the ranking's median |rel. diff.|, by the value "
         "of one dimension (a model flag: readings with it against those without).", "",
         "The last column: the largest relative change a model flag makes to any value at a "
         "published optimum (flags that change nothing there tie in the ranking).", "",
         "| dimension | value | readings | best median | median of medians | best within | "
         "largest change |", "|---|---|---|---|---|---|---|"]
    groups = [(col, v, ranking[ranking[col] == v], "—") for col, values in (
        ("metric_range", cfg.metric_ranges), ("grid", cfg.grids), ("value_order", cfg.value_orders))
        for v in values]  # (dimension, value, its readings, the largest change)
    for flag in cfg.variants:
        has = ranking["model_reading"].str.split("+").apply(lambda s, f=flag: f in s)
        eff = _flag_effect(replay, flag)
        groups += [(flag, "with", ranking[has], "—" if eff is None else f"{eff:.1e}"),
                   (flag, "without", ranking[~has], "—")]
    for dim, v, g, change in groups:
        L.append(f"| {dim} | {v} | {len(g)} | {100 * g.median_abs_rel.min():.1f}% | "
                 f"{100 * g.median_abs_rel.median():.1f}% | {g.n_within.max()} | {change} |")
    return L


def _values_section(replay: pd.DataFrame, default: str, best: str) -> list[str]:
    """Report the reported values in the default and the best reading."""
    rep = replay[replay["paper"].notna()]
    L = ["", "## The reported values: default and best reading", "",
         "| table | experiment | value | paper | ours (default) | rel. | ours (best) | rel. |",
         "|---|---|---|---|---|---|---|---|"]
    d = rep[rep["reading"] == default].set_index(["table", "reported_as"])
    b = rep[rep["reading"] == best].set_index(["table", "reported_as"])
    for key, r in d.iterrows():
        rb = b.loc[key]
        L.append(f"| {key[0]} | {r.experiment} | {key[1]} | {r.paper:.2f} | {r.ours:.3f} | "
                 f"{_pct(r.rel_diff)} | {rb.ours:.3f} ({rb.metric}) | {_pct(rb.rel_diff)} |")
    return L


def _disagreements_section(dis: pd.DataFrame, w: str) -> list[str]:
    """Report the values no reading reproduces within ``w``."""
    L = ["", "## Values no reading reproduces", "",
         f"A value is reproduced when some reading comes within {w}. For every value: the "
         "range ours spans over all readings, the closest reading, and the closest among the "
         "readings that pair the value with the metric the text names (not swapped by a value "
         "order).", "",
         "| table | value | paper | ours, default | ours, all readings | closest | closest reading "
         f"| readings within {w} | closest, same metric |", "|---|---|---|---|---|---|---|---|---|"]
    for r in dis.itertuples():
        mark = "" if r.reproduced else " **not reproduced**"
        mark2 = "" if r.reproduced_same_metric else " **not reproduced**"
        L.append(f"| {r.table} | {r.reported_as} | {r.paper:.2f} | {r.ours_default:.3f} | "
                 f"{r.ours_min:.3f}–{r.ours_max:.3f} | {r.closest:.3f} ({_pct(r.closest_rel)}){mark} | "
                 f"`{r.closest_reading}` | {r.n_readings_within} | "
                 f"{r.closest_same_metric:.3f} ({_pct(r.closest_same_metric_rel)}){mark2} |")
    return L


def _paper_section(study: Study, replay: pd.DataFrame) -> list[str]:
    """Report the paper against itself: Table 11 against section 3, the nominal columns."""
    L = ["", "## The paper against itself", ""]
    by_exp = {po.experiment: po.table for po in study.paper_optima}
    for row in study.rows:
        for side, name in (("harsha", row.harsha), ("headrest", row.headrest)):
            rep_vals = study.paper_reported.get(name)
            if not rep_vals or row.aggregate != "rms":
                continue
            y = row.w1 * rep_vals["rms_sth_x"] + row.w2 * rep_vals["rms_sth"]
            t11 = getattr(row.paper, side)
            L.append(f"* Table 11 `{row.objective}` ({side}) prints {t11:.2f}; section 3's values "
                     f"at Table {by_exp.get(name, '?')}'s optimum give {row.w1}·"
                     f"{rep_vals['rms_sth_x']:.2f} + {row.w2}·{rep_vals['rms_sth']:.2f} = {y:.3f}.")
    eff = _flag_effect(replay, "table7")
    if eff is not None:
        L.append(f"* Tables 7–10 print k1v = 1600 and c4v = 324.5 in their nominal columns "
                 f"against Table 1's 16000 and 334.5. Both are design variables, so the reading "
                 f"changes only the nominal seats: the largest change it makes to any value at a "
                 f"published optimum is {eff:.1e} (relative).")
    for po in study.paper_optima:
        if po.note:
            L.append(f"* Table {po.table}: {po.note}.")
    return L


def _claims_section(claims: pd.DataFrame, best: Any, default: Reading) -> list[str]:
    """Report in how many readings each of the paper's claims holds."""
    if not len(claims):
        return []
    L = ["", "## The paper's claims about Figures 3–8", "",
         "Fraction of the model × metric-range × grid readings in which each claim holds; "
         "whether it holds in the default and the best reading, and on the paper's own "
         "reported numbers where it reports both sides.", "",
         "| figure | claim | predicate | holds in | default | best | paper's numbers |",
         "|---|---|---|---|---|---|---|"]
    bkey = f"{best.model_reading} | {best.metric_range} | {best.grid}"
    dkey = f"{default.model_reading} | {default.metric_range} | {default.grid}"
    for (fig, text, pred), g in claims.groupby(["figure", "claim", "predicate"], sort=False):
        hd = g[g["reading"] == dkey].iloc[0]
        hb = g[g["reading"] == bkey].iloc[0]
        ph = hd.paper_holds
        L.append(f"| {fig} | {text} | `{pred}` | {g.holds.mean():.0%} | "
                 f"{'yes' if hd.holds else 'no'} ({hd.lhs:.3f} vs {hd.rhs:.3f}) | "
                 f"{'yes' if hb.holds else 'no'} ({hb.lhs:.3f} vs {hb.rhs:.3f}) | "
                 f"{'—' if ph is None else ('yes' if ph else 'no')} |")
    return L


def _local_section(cfg: ReplayConfig, local: pd.DataFrame) -> list[str]:
    """Report ours against theirs: objectives, single moves and the compass search."""
    L = ["", "## Ours against theirs", "",
         "Our committed optimum (best seed, `" + cfg.our_optima + "`) and the paper's "
         "published optimum, evaluated on the same model and reading with the cell's objective; "
         f"single-variable moves of ±{cfg.local_search.move:.0%} from the paper's optimum, and an "
         f"integer compass search from it (steps {cfg.local_search.step:.0%} halving to "
         f"{cfg.local_search.min_step:.1%}, at most {cfg.local_search.max_evaluations} designs).", "",
         "Ours was optimised on the default reading only; on another reading it is just a "
         "design evaluated there.", "",
         "| reading | table | paper's optimum | ours | ours better by | improving ±10% moves | best move "
         "| local optimum? | compass search | evaluations | at a lower bound after the search |",
         "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in local.itertuples():
        L.append(f"| `{r.reading}` | {r.table} | {r.objective_paper:.4f} | {r.objective_ours:.4f} | "
                 f"{r.ours_better_pct:.1f}% | {r.n_improving_moves}/{r.n_moves} | {r.best_move} → "
                 f"{r.best_move_objective:.4f} | {'yes' if r.local_optimum_pm10 else 'no'} | "
                 f"{r.search_objective:.4f} (−{r.search_improvement_pct:.1f}%) | {r.search_evaluations} | "
                 f"{r.search_at_lower_bound or '—'} |")
    return L


def _flag_effect(replay: pd.DataFrame, flag: str) -> float | None:
    """Largest relative change a model flag makes to any value at a published optimum."""
    opt = replay[replay["table"] != "nominal"]
    parts = opt["model_reading"].str.split("+")
    has = parts.apply(lambda s: flag in s)
    if not has.any():
        return None
    key = ["metric_range", "grid", "value_order", "table", "metric"]
    without = opt[~has].assign(m=parts[~has].apply(lambda s: "+".join(s)))
    with_ = opt[has].assign(m=parts[has].apply(lambda s: "+".join(x for x in s if x != flag) or "default"))
    merged = with_.merge(without.assign(m=without["m"]), on=key + ["m"], suffixes=("", "_without"))
    return float(((merged["ours"] - merged["ours_without"]).abs() / merged["ours_without"].abs()).max())
