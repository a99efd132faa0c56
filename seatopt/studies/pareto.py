"""Pareto fronts of multi-objective experiments (``seatopt pareto``).

For each experiment (``objective.combine: vector``) NSGA-II runs every seed
(:class:`seatopt.optimize.nsga2.NSGA2Algorithm`); the seeds' fronts are merged into one
non-dominated set and written to the run folder ``<output>/<name>/<run-id>/``:

* ``pareto.parquet``: one row per non-dominated feasible design: ``seed`` (the seed that
  found it), every variable, every objective term by name, every constraint's value,
  ``<constraint>_ok`` and ``feasible``;
* ``pareto.json``: the config, per-seed statistics and provenance;
* ``pareto.png``: the fronts of every experiment of the call (e.g. both models) on the
  first two terms, each model's nominal seat (a star), and the weighted-sum optima drawn
  on them when there are any (the title names only what is drawn): the best seed of each
  stored GA run whose terms are these two (the Table 11 cells in ``runs/reference``, runs
  under the runs folder), and the points of any w1/w2 sweep table (``sweep.parquet``)
  found under the runs folder.

:func:`pareto` returns a :class:`ParetoResult` per experiment, built from the fronts it
computed (or reused).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from seatopt.config.paths import PACKAGE
from seatopt.config.terms import Term
from seatopt.design.experiment import Resolved
from seatopt.design.export import Design, design_from_row
from seatopt.design.problem import Problem
from seatopt.design.terms import unit_suffix
from seatopt.errors import ConfigError
from seatopt.io import provenance, read_parquet, write_json, write_parquet
from seatopt.optimize.api import Callbacks, minimize
from seatopt.optimize.nsga2 import ParetoResult as SeedFront
from seatopt.optimize.nsga2 import merge_fronts
from seatopt.run.result import resolve_run
from seatopt.run.runner import check_writable
from seatopt.run.runner import units as run_units
from seatopt.run.stored import find_folders, read_record, read_table
from seatopt.studies.pick import pick_index, pick_row

REFERENCE = PACKAGE.parent / "runs" / "reference" / "runs"


def _term_key(t: Term) -> tuple:
    return (t.output, t.aggregate, tuple(float(b) for b in t.band) if t.band else None, t.load)


def is_pareto_folder(folder: str | Path) -> bool:
    """Whether ``folder`` holds a finished front (``pareto.json`` beside ``pareto.parquet``)."""
    folder = Path(folder)
    return (folder / "pareto.json").is_file() and (folder / "pareto.parquet").is_file()


def compromise_index(front: pd.DataFrame, terms: list[str]) -> int:
    """Return the position of the front's *compromise* row.

    Each term is scaled to [0, 1] over the front (0 its best value on the front, 1 its
    worst); the compromise is the row nearest the ideal point (all 0) in the Euclidean
    norm, the first such row on a tie. The default row of ``seatopt report`` and
    ``compare`` on a Pareto run folder (``export`` asks for ``--pick`` or ``--index``).
    """
    if front.empty:
        raise ConfigError("the front has no designs", field="pareto.parquet")
    F = front[terms].to_numpy(float)
    lo, hi = np.nanmin(F, axis=0), np.nanmax(F, axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    d = np.sqrt(np.nansum(((F - lo) / span) ** 2, axis=1))
    return int(np.argmin(np.where(np.isfinite(d), d, np.inf)))


@dataclass(frozen=True)
class ParetoResult:
    """One experiment's merged front.

    The experiment, its run folder, the front (``pareto.parquet``, units in ``attrs``) and
    ``pareto.json``'s record.
    """

    experiment: Resolved
    folder: Path
    front: pd.DataFrame
    info: dict[str, Any]

    @property
    def name(self) -> str:
        """The experiment's name."""
        return self.experiment.config.name

    @property
    def terms(self) -> list[str]:
        """The objective terms (the front's objectives), in order."""
        return list(self.experiment.terms)

    @classmethod
    def load(cls, folder: str | Path) -> ParetoResult:
        """Read a finished Pareto run folder (``pareto.json`` and ``pareto.parquet``).

        Its experiment is rebuilt from ``pareto.json``.
        """
        folder = Path(folder)
        if not is_pareto_folder(folder):
            raise ConfigError("not a finished Pareto run folder (no pareto.json and pareto.parquet)",
                              file=folder, expected="runs/<experiment>/<run-id>/ as written by "
                              "`seatopt pareto`")
        exp = resolve_run(folder, "pareto.json")
        front = read_table(folder / "pareto.parquet", ["seed", *exp.names, *exp.terms], min_rows=0,
                           limit=False)  # units in attrs; a tampered table is one line
        return cls(exp, folder, front, read_record(folder / "pareto.json", keys=()))

    def row(self, *, pick: str | None = None, index: int | None = None) -> tuple[int, pd.Series]:
        """Choose a row of the front: ``(position, row)``.

        By ``pick`` (:func:`~seatopt.studies.pick.pick_row`), by ``index``
        (:func:`~seatopt.studies.pick.pick_index`), else the compromise
        (:func:`compromise_index`).
        """
        if pick is not None and index is not None:
            raise ConfigError("give --pick or --index, not both", field="--pick/--index")
        if pick is not None:
            r = pick_row(self.front, pick)
        elif index is not None:
            r = pick_index(self.front, index)
        else:
            r = self.front.iloc[compromise_index(self.front, self.terms)]
        return int(self.front.index.get_loc(r.name)), r

    def design(self, *, pick: str | None = None, index: int | None = None) -> Design:
        """Export the chosen row (:meth:`row`) as a :class:`~seatopt.design.export.Design`.

        Its variables, and in ``source`` the front row, the pick, its terms and
        constraints with values and units.
        """
        pos, r = self.row(pick=pick, index=index)
        how = {"run_id": self.info.get("run_id", self.experiment.hash), "front_row": pos,
               **({"pick": pick} if pick is not None else {}),
               **({"index": index} if index is not None else {})}
        units = self.experiment.units()
        text = ", ".join(f"{n} {float(r[n]):.6g}{unit_suffix(units.get(n, ''))}" for n in self.terms)
        return design_from_row(self.experiment, r, run_dir=self.folder, extra=how,
                               description=f"row {pos} of the Pareto front of {self.name} "
                                           f"(seed {int(r['seed'])}): {text}")


def run_pareto(exp: Resolved, seeds: list[int] | None = None,
               progress: Callable[[str], None] | None = print) -> ParetoResult:
    """Run NSGA-II for every seed of ``exp``; write ``pareto.parquet`` and ``pareto.json``.

    Both go into the experiment's run folder.
    """
    problem = Problem(exp)
    opt = exp.config.optimizer
    seeds = list(opt.seeds if seeds is None else seeds)
    started = provenance.now()

    def done(r: SeedFront) -> None:
        if progress:
            progress(f"  {exp.config.name} seed {r.seed}: {len(r.X)} non-dominated designs of "
                     f"{r.n_eval} evaluated ({r.n_feasible} feasible), {r.seconds:.1f} s")

    with threadpool_limits(limits=1):  # one BLAS thread: numbers independent of the machine load
        results = minimize(problem, opt, seeds, Callbacks(on_seed_done=done))
    X, F, G, found_by = merge_fronts(results)
    front = pd.DataFrame({"seed": found_by, **dict(zip(exp.names, X.T, strict=True)),
                          **dict(zip(problem.objective_names, F.T, strict=True))})
    if problem.n_constr:
        values = problem.values(X, problem.constraint_names)
        front = front.assign(**{n: values[n] for n in problem.constraint_names} | problem.feasibility(values))
    else:
        front["feasible"] = True
    front = front.sort_values(problem.objective_names, kind="stable").reset_index(drop=True)
    front.attrs["units"] = {c: u for c, u in run_units(exp).items() if c in front}
    meta = {"run_id": exp.hash, "config_hash": exp.config_hash, "experiment": exp.config.name,
            **provenance.record()}
    d = exp.run_dir
    write_parquet(front, d / "pareto.parquet", metadata=meta, units=front.attrs["units"])
    info = {
        "experiment": exp.config.name, "config": exp.config.model_dump(mode="json"),
        "run_id": exp.hash, "config_hash": exp.config_hash,
        "config_file": str(exp.source) if exp.source else None,
        "model_file": str(exp.model.source), "seeds": seeds, "algorithm": "pymoo NSGA2",
        "per_seed": [{"seed": r.seed, "front": len(r.X), "n_gen": r.n_gen, "n_eval": r.n_eval,
                      "n_feasible": r.n_feasible, "n_penalised": r.n_penalised,
                      "seconds": r.seconds} for r in results],
        "front": len(front), "started": started, "finished": provenance.now(), **provenance.record(),
    }
    write_json(d / "pareto.json", info, sort_keys=False)  # the terms in their order
    return ParetoResult(exp, d, front, json.loads(json.dumps(info, default=str)))


def weighted_sum_optima(exp: Resolved, reference: Path = REFERENCE,
                        runs_root: Path | None = None,
                        skip: Callable[[str], None] | None = None) -> pd.DataFrame:
    """Collect the weighted-sum optima of the same model and the same two terms.

    The best seed of every stored GA run under ``reference`` (and under ``runs_root``)
    whose objective is a weighted sum of exactly the experiment's first two terms, with
    the same outputs, load cases, constraints and occupants; and the rows of any
    ``sweep.parquet`` under ``runs_root`` with those terms.

    Returns columns ``source``, ``experiment``, ``w1``, ``w2`` (the two terms' weights),
    ``objective`` and the experiment's first two term names. A damaged run folder (its
    ``run.json`` or ``optima.parquet`` unreadable, a FIFO or device, incomplete or too
    long) is left out, and ``skip``, when given, is called with one line naming it.
    """
    names = list(exp.terms)[:2]
    want = {_term_key(exp.terms[n]): n for n in names}
    rows = []
    same = ("outputs", "load_cases", "constraints", "occupants")
    mine = exp.config.model_dump(mode="json")
    folders = [(Path(reference), "Table 11 (GA)")]
    if runs_root is not None and Path(runs_root).resolve() != Path(reference).resolve():
        folders.append((Path(runs_root), "GA run"))
    for root, source in folders:
        for d in find_folders([root]) if root.is_dir() else []:
            if d.parent.parent != root:
                continue  # <root>/<experiment>/<run-id> only
            try:
                info = read_record(d / "run.json")
                cfg = info["config"]
                if cfg.get("model") != mine["model"] or any(cfg.get(k) != mine.get(k) for k in same):
                    continue  # another model, or other limits, occupants
                cell = resolve_run(d)
                keys = {_term_key(t): n for n, t in cell.terms.items()}
                if set(keys) != set(want) or cell.config.objective.combine != "sum":
                    continue
                optima = read_table(d / "optima.parquet", ["objective", *keys.values()])
            except ConfigError as err:  # a damaged folder: left out
                if skip is not None:
                    skip(f"skipped {d}: {err}")
                continue
            best = optima.loc[optima["objective"].idxmin()]
            w = [cell.terms[keys[k]].weight for k in want]
            rows.append({"source": source, "experiment": cell.config.name, "w1": w[0], "w2": w[1],
                         "objective": float(best["objective"]),
                         **{want[k]: float(best[keys[k]]) for k in want}})
    sweeps = sorted(Path(runs_root).rglob("sweep.parquet")) if runs_root and Path(runs_root).is_dir() else []
    for sweep in sweeps:
        try:
            df = read_parquet(sweep)  # a stored sweep table, its pages' checksums verified
        except Exception:  # not ours to judge: skip what cannot be read
            continue
        if not {"model", "objective.w1", *names} <= set(df.columns):
            continue
        for _, r in df[df["model"] == exp.model.name].iterrows():
            w1 = float(r["objective.w1"])
            rows.append({"source": "w1/w2 sweep (GA)", "experiment": str(r.get("experiment", "")),
                         "w1": w1, "w2": float(r.get("objective.w2", 1 - w1)),
                         "objective": float(r.get("best", np.nan)), **{n: float(r[n]) for n in names}})
    return pd.DataFrame(rows, columns=["source", "experiment", "w1", "w2", "objective", *names])


def nominal_terms(exp: Resolved) -> dict[str, float]:
    """Every objective term of the nominal seat (the model's own parameter values)."""
    problem = Problem(exp)
    F, _ = problem.evaluate(problem.base[problem.var_index][None, :])
    return {n: float(F[0, j]) for j, n in enumerate(problem.objective_names)}


def pareto_figure(path: Path, fronts: list[tuple[str, pd.DataFrame, list[str]]],
                  optima: list[tuple[str, pd.DataFrame]], units: dict[str, str] | None = None,
                  nominal: list[tuple[str, dict[str, float]]] | None = None) -> Path:
    """Draw the fronts on their first two terms, the nominal seats and the weighted-sum optima.

    The optima are drawn when there are any (the title says what is drawn). Left:
    everything; right: the fronts alone, zoomed to their extent (the nominal seat usually
    lies far away).

    Parameters
    ----------
    fronts : list of (label, front DataFrame, term names)
    optima : list of (label, DataFrame from :func:`weighted_sum_optima`)
    nominal : list of (label, {term: value}), optional
        The nominal seat of each front's model (:func:`nominal_terms`), a star.
    """
    from seatopt.plots import plt, save_figure  # deferred: matplotlib's start-up (and its Agg backend)

    fig, axes = plt.subplots(1, 2, figsize=(12.0, 5.4))
    names = fronts[0][2][:2]
    markers = {"Table 11 (GA)": "s", "w1/w2 sweep (GA)": "^", "GA run": "D"}
    for ax in axes:
        for i, (label, df, terms) in enumerate(fronts):
            a, b = terms[:2]
            d = df.sort_values(a)
            ax.plot(d[a], d[b], "o-", color=f"C{i}", ms=4, lw=1.2,
                    label=f"{label}: NSGA-II front ({len(d)})")
        for i, (label, values) in enumerate(nominal or []):
            ax.scatter([values[names[0]]], [values[names[1]]], marker="*", s=160, color=f"C{i}",
                       edgecolors="k", linewidths=0.6, zorder=6, label=f"{label}: nominal seat")
        for i, (label, df) in enumerate(optima):
            for src, part in df.groupby("source"):
                ax.scatter(part[names[0]], part[names[1]], s=90, facecolors="none", linewidths=1.5,
                           edgecolors=f"C{i}", marker=markers.get(src, "D"), zorder=5,
                           label=f"{label}: weighted-sum optima, {src}")
                # One label per point; optima of several weightings at one design share it.
                at = part.groupby([part[names[0]].round(3), part[names[1]].round(3)], sort=False)
                for (x, y), grp in at:
                    text = "w1=" + ", ".join(f"{w:g}" for w in sorted(grp["w1"].unique()))
                    ax.annotate(text, (x, y), fontsize=7, xytext=(6, 4 + 8 * (i % 2)),
                                textcoords="offset points", color=f"C{i}", annotation_clip=True)
        units = units or {}
        ax.set_xlabel(f"{names[0]} [{units.get(names[0], '1')}] (objective 1)")
        ax.set_ylabel(f"{names[1]} [{units.get(names[1], '1')}] (objective 2)")
        ax.grid(alpha=0.3)
    # right: the fronts' extent, 8% margin
    F = np.vstack([df[terms[:2]].to_numpy(float) for _, df, terms in fronts])
    lo, hi = np.nanmin(F, axis=0), np.nanmax(F, axis=0)
    pad = np.where(hi > lo, 0.08 * (hi - lo), 0.05 * np.maximum(np.abs(hi), 1e-12))
    axes[1].set_xlim(lo[0] - pad[0], hi[0] + pad[0])
    axes[1].set_ylim(lo[1] - pad[1], hi[1] + pad[1])
    axes[0].set_title("all: fronts, nominal seat" + (", weighted-sum optima" if any(
        not df.empty for _, df in optima) else ""), fontsize=10)
    axes[1].set_title("the fronts, zoomed", fontsize=10)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=7.5, frameon=False)
    shown = ["nominal seat"] if nominal else []
    if any(not df.empty for _, df in optima):
        shown.append("weighted-sum optima (GA)")
    front = "Pareto front" if len(fronts) == 1 else "Pareto fronts"
    fig.suptitle(f"{front} (NSGA-II)" + (" with the " + " and ".join(shown) if shown else ""), fontsize=11)
    rows = -(-len(labels) // 2)
    fig.tight_layout(rect=(0, 0.035 * rows + 0.02, 1, 1))
    return save_figure(fig, path, dpi=110)


def pareto(exps: list[Resolved], seeds: list[int] | None = None,
           progress: Callable[[str], None] | None = print,
           skip: Callable[[str], None] | None = None) -> list[ParetoResult]:
    """Run every experiment's front (or reuse a finished one), then draw all fronts.

    The figure goes into each run folder's ``pareto.png``. ``skip`` is called with one
    line for each damaged run folder the weighted-sum optima leave out
    (:func:`weighted_sum_optima`).
    """
    for e in exps:
        if not (e.config.objective.combine == "vector" and e.terms and len(e.terms) >= 2):
            raise e.error(("objective", "combine"), "a Pareto front needs a vector objective of two "
                          "or more terms", expected="combine: vector and terms")
        if e.config.optimizer.algorithm != "nsga2":
            raise e.error(("optimizer", "algorithm"), "a Pareto front is found by NSGA-II",
                          expected="algorithm: nsga2")
        check_writable(e)  # a file in its place, a run folder planted as a symlink
    done = []
    for e in exps:
        d = e.run_dir
        want = list(e.config.optimizer.seeds if seeds is None else seeds)
        try:  # a finished front of the same config and seeds is reused (the folder is its run id)
            info = read_record(d / "pareto.json", keys=())  # a FIFO or device is not opened
            reuse = info["run_id"] == e.hash and info["seeds"] == want
        except (OSError, ValueError, KeyError):
            reuse = False
        if reuse and (d / "pareto.parquet").is_file():
            try:  # an earlier process's front; a damaged one is computed again
                front = read_table(d / "pareto.parquet", min_rows=0, limit=False)
            except ConfigError as err:
                if progress:
                    progress(f"  {e.config.name}: {err.message}; the front is computed again")
            else:
                if progress:
                    progress(f"  {e.config.name}: reusing the finished front in {d}")
                done.append(ParetoResult(e, d, front, info))
                continue
        done.append(run_pareto(e, seeds, progress))
    fronts = [(f"{r.experiment.model.name} ({r.name})", r.front, list(r.experiment.terms)) for r in done]
    optima = [(r.name, weighted_sum_optima(r.experiment, runs_root=Path(r.experiment.config.output),
                                           skip=skip))
              for r in done]
    nominal = [(r.experiment.model.name, nominal_terms(r.experiment)) for r in done]
    for r in done:
        terms = list(r.experiment.terms)[:2]
        sel = [i for i, o in enumerate(done) if list(o.experiment.terms)[:2] == terms]
        pareto_figure(r.folder / "pareto.png", [fronts[i] for i in sel], [optima[i] for i in sel],
                      r.experiment.units(), nominal=[nominal[i] for i in sel])
    return done
