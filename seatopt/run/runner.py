"""Run experiments into run folders, resumably, through an executor.

The executor is this process, a local process pool or a Dask cluster
(:mod:`seatopt.run.executors`); the work is split into units of (experiment, group of
seeds) and progress is reported per generation.

An experiment is resolved once, in this process (:class:`~seatopt.design.experiment.Resolved`);
each unit of work carries it, pickled, to wherever it runs, and brings back the seeds'
rows, histories and the evaluator's counts; the run folder is assembled here from those
values (and from the seed files of an earlier, interrupted run) and returned as a
:class:`~seatopt.run.result.RunResult`.

A run folder is ``<output>/<experiment>/<run-id>/`` where the run id is the hash of
everything that determines the numbers (config minus seeds and output folder, plus the
resolved model, plus the code). Inside:

* ``seeds/seed-<n>.parquet`` and ``seeds/seed-<n>.history.parquet``: one finished seed,
  written atomically the moment it stops (history first, so a seed file implies its
  history). These make a killed run resumable: seeds already there are skipped.
* ``seeds/evaluator-<n>.json``: what the fast evaluator's tiers solved in one unit of
  seeds (summed into ``run.json``'s ``evaluator``; kept for resume).
* ``optima.parquet``, ``history.parquet``, ``curves.parquet``, ``run.json``: assembled
  once every seed is done.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from seatopt.config import limits
from seatopt.design.diagnostics import VariableSpace, bound_columns
from seatopt.design.experiment import Resolved, load_experiment
from seatopt.design.problem import Problem
from seatopt.design.terms import unit_suffix
from seatopt.errors import ConfigError
from seatopt.io import (
    digest,
    folder_problem,
    provenance,
    read_metadata,
    read_parquet,
    write_json,
    write_parquet,
)
from seatopt.model.response import EvaluatorCounts
from seatopt.optimize.api import Callbacks, SeedResult, minimize
from seatopt.optimize.decomposed import describe
from seatopt.run.executors import Executor, ProcessExecutor, SerialExecutor, Task
from seatopt.run.lock import check_not_linked, locked
from seatopt.run.progress import Progress
from seatopt.run.result import CURVE_GRID, RunResult
from seatopt.run.stored import read_record

FINAL_FILES = ("optima.parquet", "history.parquet", "curves.parquet", "run.json")
RUN_UNITS = {"wall_s": "s", "grid_rel_change": "1"}  # the run's own columns beside the metrics


@dataclass(frozen=True)
class Job:
    """An experiment to run, as a user names it.

    A name, file or mapping, overrides (dotted field -> value, as ``--set``) and the seeds
    (default: the file's).
    """

    source: str | dict
    overrides: dict[str, Any] | None = None
    seeds: tuple[int, ...] | None = None

    def resolve(self) -> Resolved:
        """Resolve the experiment (once; every later stage takes this object)."""
        exp = load_experiment(self.source, overrides=self.overrides)
        return exp if self.seeds is None else exp.with_seeds(self.seeds)


def units(exp: Resolved) -> dict[str, str]:
    """Return the unit of every numeric column of ``optima.parquet`` (and a seed file)."""
    return {**exp.units(), **RUN_UNITS}


def _history_units(exp: Resolved) -> dict[str, str]:
    return {"best": exp.objective_unit, "mean": exp.objective_unit}


def _seed_path(run_dir: Path, seed: int) -> Path:
    return run_dir / "seeds" / f"seed-{seed:04d}.parquet"


def finished_seeds(exp: Resolved, folder: Path | None = None) -> dict[int, Path]:
    """Seeds of ``exp`` already finished in its run folder (same run id, files intact)."""
    return seed_files(exp, folder)[0]


def _seed_problem(exp: Resolved, seed: int, p: Path) -> str | None:
    """Why the seed files at ``p`` are not a finished seed of ``exp``, or None.

    Both files are read in full, every page's checksum verified (a truncated or corrupted
    Parquet file fails here, not later in the assembly), and their content is checked
    against the run.
    """
    hist = p.with_suffix(".history.parquet")
    if not hist.is_file():
        return "its history file is missing"
    try:
        meta, hmeta = read_metadata(p), read_metadata(hist)
        row, h = read_parquet(p), read_parquet(hist)  # every page's checksum verified
    except Exception as exc:  # noqa: BLE001 - any failure to read means damaged
        return f"unreadable ({type(exc).__name__}: {' '.join(str(exc).split())[:80]})"
    for m, frame, name in ((meta, row, "seed file"), (hmeta, h, "history")):
        if m.get("run_id") != exp.hash:
            return f"written by another run id ({m.get('run_id')}; other code or config)"
        if m.get("seed") != seed:
            return f"it holds seed {m.get('seed')}"
        if m.get("digest") != digest(frame):
            return f"the {name}'s content does not match its checksum"
    need = ["seed", "objective", *exp.names]
    if (len(row) != 1 or any(c not in row for c in need) or int(row["seed"].iloc[0]) != seed
            or row["run_id"].iloc[0] != exp.hash):
        return "its row does not belong to this seed and run"
    if len(h) == 0 or any(c not in h for c in ("seed", "generation", "best", "mean")) or \
            not (h["seed"] == seed).all():
        return "its history does not belong to this seed"
    return None


def seed_files(exp: Resolved, folder: Path | None = None
               ) -> tuple[dict[int, Path], dict[int, tuple[Path, str]]]:
    """Sort the seed files of ``exp`` into finished and damaged ones.

    Returns
    -------
    finished : dict of int to Path
        The seeds whose files in the run folder (or ``folder``) are intact.
    damaged : dict of int to (Path, str)
        The seeds with a seed file that is not: its path and the reason.
    """
    ok, damaged = {}, {}
    for s in exp.config.optimizer.seeds:
        p = _seed_path(Path(folder or exp.run_dir), s)
        if not p.is_file():
            continue
        problem = _seed_problem(exp, s, p)
        if problem is None:
            ok[s] = p
        else:
            damaged[s] = (p, problem)
    return ok, damaged


def heal(exp: Resolved, progress: Callable[[str], None] | None = print) -> list[int]:
    """Set aside damaged seed files of ``exp`` (renamed ``*.damaged``), one notice each.

    The seeds are then recomputed.

    Returns
    -------
    list of int
        The seeds whose files were set aside.
    """
    _, damaged = seed_files(exp)
    for s, (p, why) in sorted(damaged.items()):
        for f in (p, p.with_suffix(".history.parquet")):
            if f.exists():
                os.replace(f, f.with_name(f.name + ".damaged"))
        if progress:
            progress(f"notice: {exp.config.name} seed {s}: damaged seed file {p.name} ({why}); "
                     f"set aside as {p.name}.damaged, the seed is recomputed")
    return sorted(damaged)


def _seed_row(exp: Resolved, obj: Problem, fine: Problem, r: SeedResult) -> dict[str, Any]:
    X = r.x[None, :]
    metrics = {k: float(v[0]) for k, v in obj.metrics(X).items()}
    # Grid check: the same metrics on a grid ten times finer (must move < 0.5%).
    fine_metrics = fine.metrics(X)
    change = max(abs(float(fine_metrics[k][0]) - metrics[k]) / max(abs(metrics[k]), 1e-300)
                 for k in metrics)
    # Every constraint's value (in metrics), whether it holds, and the total violation.
    feas = {k: v[0].item() for k, v in obj.feasibility(
        {n: np.array([metrics[n]]) for n in obj.constraint_names}).items()} if obj.n_constr else {}
    return {
        "experiment": exp.config.name, "run_id": exp.hash, "model": exp.model.name, "seed": r.seed,
        "objective": r.f, **metrics, **feas, **dict(zip(exp.names, r.x.tolist(), strict=True)),
        "n_gen": r.n_gen, "n_eval": r.n_eval, "n_penalised": r.n_penalised, "restarts": r.restarts,
        "stop": r.stop, "wall_s": r.seconds, "grid_rel_change": change,
    }


def _meta(exp: Resolved, **extra: Any) -> dict[str, Any]:
    return {"run_id": exp.hash, "config_hash": exp.config_hash, "experiment": exp.config.name,
            **extra, **provenance.record()}


@dataclass
class SeedRuns:
    """What running seeds of one experiment gave.

    Per seed its ``optima.parquet`` row (a one-row frame) and its history, and what the
    evaluator's tiers solved.
    """

    rows: dict[int, pd.DataFrame] = field(default_factory=dict)
    histories: dict[int, pd.DataFrame] = field(default_factory=dict)
    counts: EvaluatorCounts = field(default_factory=EvaluatorCounts)

    def add(self, other: SeedRuns) -> SeedRuns:
        """Merge ``other``'s seeds and counts into this one and return it."""
        self.rows.update(other.rows)
        self.histories.update(other.histories)
        self.counts.add(other.counts)
        return self


def _save_seed(exp: Resolved, folder: Path, obj: Problem, fine: Problem, r: SeedResult
               ) -> tuple[pd.DataFrame, pd.DataFrame]:
    meta = _meta(exp, seed=r.seed)
    hist = pd.DataFrame(r.history, columns=["generation", "best", "mean"])
    hist.insert(0, "seed", r.seed)
    p = _seed_path(folder, r.seed)
    frame = pd.DataFrame([_seed_row(exp, obj, fine, r)])
    write_parquet(hist, p.with_suffix(".history.parquet"), metadata={**meta, "digest": digest(hist)},
                  units=_history_units(exp))
    try:
        write_parquet(frame, p, metadata={**meta, "digest": digest(frame)}, units=units(exp))
    except BaseException:  # disk full, Ctrl-C: no history without its seed file
        p.with_suffix(".history.parquet").unlink(missing_ok=True)
        raise
    return frame, hist


def run_seeds(exp: Resolved, *, folder: str | Path | None = None,
              progress: Callable[[str], None] | None = None,
              on_generation: Callable[[int, int], None] | None = None) -> SeedRuns:
    """Run the unfinished seeds of ``exp`` in this process (lockstep), saving each at once.

    Each seed is saved into the run folder (or ``folder``, e.g. the absolute path a worker
    was given).

    Returns
    -------
    SeedRuns
        The rows and histories of the seeds run now, and the evaluator's counts.
    """
    folder = Path(folder or exp.run_dir)
    done = finished_seeds(exp, folder)
    todo = [s for s in exp.config.optimizer.seeds if s not in done]
    out = SeedRuns()
    if not todo:
        return out
    obj = Problem(exp)
    fine = Problem(exp.with_grid(df=exp.config.objective.grid.df / 10))
    closed: list[BaseException] = []

    def saved(r: SeedResult) -> None:
        out.rows[r.seed], out.histories[r.seed] = _save_seed(exp, folder, obj, fine, r)
        if progress and not closed:
            try:
                progress(f"{exp.config.name} seed {r.seed}: y = {r.f:.5g}{unit_suffix(exp.objective_unit)} "
                         f"after {_generations_text(r)}, {r.seconds:.1f} s)")
            except OSError as exc:  # a closed pipe or a full disk behind stdout
                closed.append(exc)

    def generation(running: int, gen: int) -> None:
        # Output failed: stop only now, when every seed that finished in this generation
        # has been saved (a seed finishing beside the failed message is kept).
        if closed:
            raise closed[0]
        if on_generation:
            on_generation(running, gen)

    # One BLAS thread, always: a multi-threaded BLAS may round differently, and a seed's
    # result must not depend on how (or beside what) it was run.
    with threadpool_limits(limits=1):
        minimize(obj, exp.config.optimizer, todo, Callbacks(on_generation=generation, on_seed_done=saved))
    out.counts = obj.counts.add(fine.counts)
    # kept for resume: a later assembly sums the counts of every unit
    write_json(folder / "seeds" / f"evaluator-{min(todo):04d}.json", {"seeds": todo, **out.counts.as_dict()})
    if closed:
        raise closed[0]
    return out


def _resumed_counts(run_dir: Path, skip: set[int]) -> EvaluatorCounts:
    """Sum the evaluator counts earlier processes left for the seeds not in ``skip``."""
    tot = EvaluatorCounts()
    for f in sorted((run_dir / "seeds").glob("evaluator-*.json")):
        data = json.loads(f.read_text())
        if not set(data.get("seeds", [])) & skip:
            tot.add(data)
    return tot


def _evaluator_summary(c: EvaluatorCounts) -> dict[str, Any]:
    return {"block_designs": c.designs, "fallback_designs": c.fallback,
            "fallback_share": c.fallback / c.designs if c.designs else None,
            "interpolated_points": c.interp_points,
            "points_solved_by_elimination": c.point_fixes,
            "points_solved_in_double_double": c.point_dd,
            "direct_points": c.point_fallback,
            "note": "fallback_designs: block-designs of the fast evaluator whose error bound "
                    "exceeded rtol even after their worst points were solved by the "
                    "elimination and in double-double arithmetic, or whose response was not "
                    "finite, recomputed by the per-point elimination throughout; "
                    "points_solved_by_elimination: interpolated points whose bound exceeded "
                    "rtol, solved exactly instead; points_solved_in_double_double: points "
                    "whose elimination bound exceeded rtol too, solved again in double-double "
                    "arithmetic; direct_points: points whose double-double bound still "
                    "exceeded rtol, sent on to LAPACK"}


def assemble(exp: Resolved, runs: SeedRuns | None = None, started: str | None = None) -> RunResult:
    """Write optima, history, curves and run.json of a run whose seeds are all finished.

    ``runs`` holds the seeds computed in this call (their rows and histories as the
    workers returned them); the other seeds come from their seed files (resume). The
    experiment's overrides are recorded in ``run.json`` so that ``seatopt collect`` can
    tell the runs of one file apart.
    """
    runs = runs or SeedRuns()
    seeds = exp.config.optimizer.seeds
    d = exp.run_dir
    files = finished_seeds(exp) if set(seeds) - set(runs.rows) else {}
    missing = [s for s in seeds if s not in runs.rows and s not in files]
    if missing:
        raise RuntimeError(f"seeds {missing} of {exp.config.name} are not finished")
    optima = pd.concat([runs.rows[s] if s in runs.rows else read_parquet(files[s]) for s in seeds],
                       ignore_index=True)
    # per variable, whether the seed's optimum sits on a bound ("lower"/"upper"/""; strings,
    # no unit): seatopt.design.diagnostics.bound_flags
    optima = optima.join(bound_columns(optima, VariableSpace.of(exp)))
    history = pd.concat([runs.histories[s] if s in runs.histories else
                         read_parquet(files[s].with_suffix(".history.parquet")) for s in seeds],
                        ignore_index=True)
    counts = EvaluatorCounts().add(runs.counts).add(_resumed_counts(d, set(runs.rows)))
    meta = _meta(exp)
    # run.json marks a complete folder: gone while the others are rewritten, written last,
    # so a failure in between (disk full) leaves no folder that looks complete but mixes.
    (d / "run.json").unlink(missing_ok=True)
    col_units = units(exp)
    write_parquet(optima, d / "optima.parquet", metadata=meta, units=col_units)
    write_parquet(history, d / "history.parquet", metadata=meta, units=_history_units(exp))
    cv = curves(exp, optima)
    write_parquet(cv, d / "curves.parquet", metadata=meta, units=cv.attrs["units"])
    y = optima["objective"].to_numpy()
    info = {
        "experiment": exp.config.name,
        "config": exp.config.model_dump(mode="json"),
        "run_id": exp.hash,
        "config_hash": exp.config_hash,
        "config_file": str(exp.source) if exp.source else None,
        "overrides": {k: v for k, v in exp.overrides.items() if k != "output"},
        "model_file": str(exp.model.source),
        "model_spec": exp.model.spec.model_dump(mode="json"),  # to say what changed, later
        "seeds": seeds,
        "summary": {"best": float(y.min()), "median": float(np.median(y)), "worst": float(y.max()),
                    "unit": exp.objective_unit},
        "evaluator": _evaluator_summary(counts),
        # the groups optimised apart and the idle variables' values (None: one joint GA)
        "decomposition": describe(Problem(exp), exp.config.optimizer),
        "started": started, "finished": provenance.now(),
        **provenance.record(),
    }
    write_json(d / "run.json", info, sort_keys=False)  # the terms in their order
    optima.attrs["units"] = {c: u for c, u in col_units.items() if c in optima}
    history.attrs["units"] = _history_units(exp)
    return RunResult(exp, d, optima, history, cv, json.loads(json.dumps(info, default=str)),
                     reused=len(seeds) - len(runs.rows))


def curves(exp: Resolved, optima: pd.DataFrame) -> pd.DataFrame:
    """Tabulate every output on 0.1–20 Hz for the nominal seat and every seed's optimum.

    The grid is :data:`~seatopt.run.result.CURVE_GRID`; the units are in
    ``attrs["units"]``. A model with end stops or friction has no frequency response: the
    table then has its columns and no row.
    """
    if exp.model.is_nonlinear:  # no transmissibility: the time domain has none to store
        out = pd.DataFrame({"design": pd.Series(dtype=str), "seed": pd.Series(dtype="int64"),
                            "is_best": pd.Series(dtype=bool), "freq_hz": pd.Series(dtype=float)})
        out.attrs["units"] = {"freq_hz": "Hz"}
        return out
    f = CURVE_GRID.points()
    obj = Problem(exp)
    X = np.vstack([obj.base[obj.var_index], optima[exp.names].to_numpy(float)])
    fr = exp.model.frequency_response(f, obj.params(X))
    H = fr.magnitude
    labels = ["nominal"] + ["optimum"] * len(optima)
    seed = [-1] + optima["seed"].tolist()
    best = [False] + (optima["objective"] == optima["objective"].min()).tolist()
    # one block of rows per design, the grid within it
    out = pd.DataFrame({"design": np.repeat(labels, f.size), "seed": np.repeat(seed, f.size),
                        "is_best": np.repeat(best, f.size), "freq_hz": np.tile(f, len(labels)),
                        **{o: H[:, j].ravel() for j, o in enumerate(fr.outputs)}})
    out.attrs["units"] = dict(fr.units)
    return out


def check_writable(exp: Resolved) -> None:
    """Fail early if the run folder of ``exp`` could not be created and written.

    This runs before any work and creates nothing.
    """
    if problem := folder_problem(exp.run_dir):  # a file, a read-only parent, a dangling symlink, a loop
        raise exp.error(("output",), f"the output folder cannot be written: {problem}",
                        found=str(exp.config.output))
    check_not_linked(exp.run_dir)  # a run folder planted as a symlink to elsewhere


@dataclass(frozen=True)
class Unit:
    """A unit of work: some seeds of one experiment, run in lockstep in one process.

    ``exp`` is the experiment resolved by this process, with the unit's seeds; ``folder``
    its run folder as an absolute path (a worker may run in another folder); ``code`` this
    process's :func:`~seatopt.io.provenance.code_identity`: a worker whose code differs
    (other package versions, other source) refuses to run the unit.
    """

    exp: Resolved
    folder: Path
    code: dict[str, str]
    key: int


REPORT_EVERY_S = 0.25  # a unit's progress events, at most this often (and at every seed's end)


def run_unit(unit: Unit, report: Callable[[dict], None]) -> SeedRuns:
    """Run a unit's unfinished seeds (where the executor put it), reporting progress.

    Events sent: ``{"key", "done"}`` (seed-generations done, cumulative) about every
    :data:`REPORT_EVERY_S` and ``{"key", "msg"}`` per finished seed. Returns what the
    seeds gave (:class:`SeedRuns`).
    """
    exp = unit.exp
    mine = provenance.code_identity()
    if mine != unit.code:
        differ = sorted(k for k in {*mine, *unit.code} if mine.get(k) != unit.code.get(k))
        raise ConfigError(f"{exp.config.name}: this worker runs other code than the process that "
                          f"resolved the experiment ({', '.join(differ)} differ): other package "
                          "versions or another seatopt source", file=exp.source)
    max_gen = exp.config.optimizer.max_generations
    todo = [s for s in exp.config.optimizer.seeds if s not in finished_seeds(exp, unit.folder)]
    state = {"finished": 0, "running": len(todo), "gen": 0, "last": 0.0}

    def send(force: bool = False) -> None:
        now = time.monotonic()
        if force or now - state["last"] >= REPORT_EVERY_S:
            state["last"] = now
            report({"key": unit.key, "done": state["finished"] * max_gen + state["running"] * state["gen"]})

    def on_generation(running: int, gen: int) -> None:
        state["running"], state["gen"] = running, gen
        send()

    def on_seed(msg: str) -> None:
        state["finished"] += 1
        state["running"] -= 1
        report({"key": unit.key, "msg": msg})
        send(force=True)

    out = run_seeds(exp, folder=unit.folder, progress=on_seed, on_generation=on_generation)
    state["finished"], state["running"] = len(todo), 0
    send(force=True)
    return out


def assembled(exp: Resolved) -> bool:
    """Whether the run folder of ``exp`` is complete for its config and seeds."""
    d = exp.run_dir
    if not all((d / f).is_file() for f in FINAL_FILES):
        return False
    try:
        rj = read_record(d / "run.json", keys=())  # a FIFO or device is not opened
    except ConfigError:
        return False
    return rj.get("run_id") == exp.hash and rj.get("seeds") == list(exp.config.optimizer.seeds)


def _reread(exp: Resolved, started: str) -> RunResult:
    """Read back a run whose seeds were all finished before.

    It is assembled (again) from the seed files when its assembled files are missing,
    stale or cannot be read (damaged).
    """
    if assembled(exp):
        try:
            return RunResult.read(exp, exp.run_dir, reused=len(exp.config.optimizer.seeds))
        except ConfigError:  # an unreadable optima, history or curves file: rebuilt below
            pass
    return assemble(exp, None, started)


def split_seeds(seeds: Sequence[int], groups: int) -> list[tuple[int, ...]]:
    """``seeds`` in ``groups`` contiguous groups of nearly equal size (none empty)."""
    groups = max(1, min(groups, len(seeds)))
    bounds = np.linspace(0, len(seeds), groups + 1).round().astype(int)
    return [tuple(seeds[a:b]) for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b > a]


def _generations_text(r: SeedResult) -> str:
    """Describe a seed's generations and stop reason, e.g. ``30 generations (max_generations``.

    For a decomposed run (its blocks optimised in turn, the stop reasons joined by ``+``):
    the generations summed over the blocks, with each block's reason.
    """
    blocks = r.stop.split("+")
    if len(blocks) == 1:
        return f"{r.n_gen} generations ({r.stop}"
    return f"{r.n_gen} generations over {len(blocks)} blocks (stopped by {', '.join(blocks)}"


def run_jobs(jobs: Sequence[Job], *, workers: int = 1, progress: Callable[[str], None] | None = print,
             executor: Executor | None = None, seeds_per_unit: int | None = None,
             live: bool | None = None, label: str = "experiment") -> list[RunResult]:
    """Run every job's unfinished seeds, then assemble each run folder.

    Parameters
    ----------
    jobs : sequence of Job
    workers : int
        Processes when no ``executor`` is given; 1 runs in this process. Results do not
        depend on it.
    progress : callable, optional
        Receives log lines (one per finished seed, and a status line now and then).
    executor : Executor, optional
        Where the units of work run (:mod:`seatopt.run.executors`).
    seeds_per_unit : int, optional
        Seeds per unit of work; default: whole experiments when there are at least as
        many as the executor's workers, else each split to keep every worker busy.
    live : bool, optional
        A live progress line on stderr; default: when ``progress`` is ``print`` and
        stderr is a terminal.
    label : str
        What the jobs are called in log lines ("experiment", "point").

    Returns
    -------
    list of RunResult, one per job, built from the values computed here (and the seed
    files of an earlier run that were resumed).
    """
    exps = [j.resolve() for j in jobs]  # validate everything before starting anything
    for e in exps:
        check_writable(e)
    return run_resolved(exps, workers=workers, progress=progress, executor=executor,
                        seeds_per_unit=seeds_per_unit, live=live, label=label)


def check_workers(workers: object) -> int:
    """Return ``workers`` (processes), refusing what is not a whole number from 1 to the limit.

    The limit is ``--workers``' (``workers``, :mod:`seatopt.config.limits`).

    Raises
    ------
    ConfigError
        ``0``, ``-3``, ``1.5``, ``True``, ``10**6``: before any folder is made.
    """
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ConfigError("workers is a whole number >= 1 (processes)", field="workers",
                          found=repr(workers))
    if workers > limits.get("workers"):
        raise ConfigError(limits.message("workers", int(workers)), field="workers")
    return int(workers)


def run_resolved(exps: Sequence[Resolved], *, workers: int = 1,
                 progress: Callable[[str], None] | None = print, executor: Executor | None = None,
                 seeds_per_unit: int | None = None, live: bool | None = None,
                 label: str = "experiment", fresh: bool = False) -> list[RunResult]:
    """Run experiments already resolved and checked, as :func:`run_jobs` does.

    ``fresh``: delete the run folders' files once their locks are held (recompute every
    seed).
    """
    for e in exps:  # every caller (run, table11, sweep): the GA needs one objective
        if e.config.optimizer.algorithm != "ga":
            raise e.error(("optimizer", "algorithm"), f"{e.config.optimizer.algorithm} finds a Pareto "
                          "front, not one optimum per seed: run it with `seatopt pareto`",
                          expected="algorithm: ga")
        if e.config.objective.combine == "vector":
            raise e.error(("objective", "combine"), "a vector objective has no single optimum for "
                          "the GA; run it with `seatopt pareto`", expected="combine: sum")
    own = executor is None
    if executor is None:
        check_workers(workers)
        executor = SerialExecutor() if workers <= 1 else ProcessExecutor(workers)
    try:
        # One process at a time per run folder (a second one stops with the first's pid);
        # damaged seed files are set aside and recomputed before anything is counted.
        with locked((exp.run_dir for exp in exps), fresh=fresh):
            for exp in exps:
                heal(exp, progress)
            return _run(list(exps), executor, progress, seeds_per_unit, live, label)
    finally:
        if own:
            executor.close()


def _pending(exps: list[Resolved]) -> tuple[list[tuple[int, list[int]]], int]:
    """Find the seeds left to run: ``(experiment index, seeds left)`` pairs and the reused count."""
    work = []  # (experiment index, seeds left)
    reused = 0
    for i, exp in enumerate(exps):
        done = finished_seeds(exp)
        reused += len(done)
        left = [s for s in exp.config.optimizer.seeds if s not in done]
        if left:
            work.append((i, left))
    return work, reused


def _make_units(exps: list[Resolved], work: list[tuple[int, list[int]]], workers: int,
                seeds_per_unit: int | None
                ) -> tuple[list[tuple[int, Unit]], list[Task], dict[int, int]]:
    """Split the seeds left into units of work.

    Returns the units with their experiment's index, the executor's tasks, and the
    seed-generations of each unit by its key.
    """
    if seeds_per_unit is None:
        groups = 1 if len(work) >= workers else -(-workers // max(len(work), 1))
    code = provenance.code_identity()
    units_: list[tuple[int, Unit]] = []
    tasks: list[Task] = []
    total: dict[int, int] = {}
    for i, left in work:
        exp = exps[i]
        n_groups = groups if seeds_per_unit is None else -(-len(left) // seeds_per_unit)
        for group in split_seeds(left, n_groups):
            unit = Unit(exp.with_seeds(group), exp.run_dir.absolute(), code, len(units_))
            units_.append((i, unit))
            tasks.append((run_unit, (unit,)))
            total[unit.key] = len(group) * exp.config.optimizer.max_generations
    return units_, tasks, total


def check_seeds_per_unit(seeds_per_unit: int | None) -> None:
    """Refuse a number of seeds per unit of work that is not None or a whole number >= 1."""
    if seeds_per_unit is not None and (isinstance(seeds_per_unit, bool)
                                       or not isinstance(seeds_per_unit, int) or seeds_per_unit < 1):
        raise ConfigError("seeds per unit of work must be a whole number >= 1",
                          field="--seeds-per-task", found=str(seeds_per_unit))


def _run(exps: list[Resolved], executor: Executor, progress: Callable[[str], None] | None,
         seeds_per_unit: int | None, live: bool | None, label: str) -> list[RunResult]:
    check_seeds_per_unit(seeds_per_unit)
    started = provenance.now()
    work, reused = _pending(exps)
    n_seeds = sum(len(w[1]) for w in work)
    units_, tasks, total = _make_units(exps, work, executor.workers, seeds_per_unit)
    if progress and n_seeds:
        if reused:
            progress(f"reusing {reused} finished seed(s)")
        progress(f"running {n_seeds} seed(s) of {len(work)} {label}(s) in {len(units_)} unit(s) "
                 f"on {executor.describe()}")
    t0 = time.perf_counter()
    if live is None:
        live = progress is print and sys.stderr.isatty()
    bar = Progress(sum(total.values()), emit=progress if n_seeds else None, live=bool(live),
                   desc=f"{len(work)} {label}(s)")
    units_left = Counter(i for i, _ in units_)  # per experiment, its units not yet finished
    seeds_done = [0]
    runs = {i: SeedRuns() for i, _ in work}
    results: dict[int, RunResult] = {}

    def on_event(event: dict) -> None:
        if "msg" in event:
            seeds_done[0] += 1
            bar.message("  " + event["msg"])
        if "done" in event:
            finished = len(work) - len(units_left)
            bar.update(event["key"], event["done"],
                       f"{label}s {finished}/{len(work)}, seeds {seeds_done[0]}/{n_seeds}")

    try:
        for k, got in executor.run(tasks, on_event):
            i, unit = units_[k]
            runs[i].add(got)
            bar.update(unit.key, total[unit.key])
            units_left[i] -= 1
            if units_left[i] == 0:
                del units_left[i]
                results[i] = assemble(exps[i], runs[i], started)
            bar.set_postfix(f"{label}s {len(work) - len(units_left)}/{len(work)}, "
                            f"seeds {seeds_done[0]}/{n_seeds}")
    finally:
        bar.close()
    for i, exp in enumerate(exps):  # runs whose seeds were all finished before
        if i not in results:
            results[i] = _reread(exp, started)
    if progress and n_seeds:
        progress(f"done in {time.perf_counter() - t0:.1f} s")
    sys.stdout.flush()
    return [results[i] for i in range(len(exps))]


def run_experiment(source: str | Path | dict, *, seeds: Sequence[int] | None = None,
                   overrides: dict[str, Any] | None = None, out: str | Path | None = None,
                   fresh: bool = False, workers: int = 1,
                   progress: Callable[[str], None] | None = print) -> RunResult:
    """Run (or resume) one experiment and return its :class:`~seatopt.run.result.RunResult`.

    Parameters
    ----------
    source : str, Path or dict
        Experiment name, file or mapping (as :func:`seatopt.load_experiment`).
    seeds : sequence of int, optional
        Seeds to run (default: the file's).
    overrides : dict, optional
        Dotted field paths to values, e.g. ``{"objective.w1": 0.3}`` (``w2`` follows);
        the run is then named after them (``<name>__objective.w1_0.3``).
    out : path, optional
        Root of the run folders (default: the config's ``output``, ``runs``).
    fresh : bool
        Delete the run folder's files first (once its lock is held): recompute every seed.
    workers : int
        Processes; results do not depend on it.
    """
    check_workers(workers)  # before anything is resolved, made or deleted
    ov = dict(overrides or {})
    if out is not None:
        ov["output"] = str(out)
    exp = Job(source if isinstance(source, dict) else str(source), overrides=ov or None,
              seeds=tuple(seeds) if seeds is not None else None).resolve()
    check_writable(exp)
    (result,) = run_resolved([exp], workers=workers, progress=progress, fresh=fresh)
    return result
