"""Run experiments into run folders, resumably, on one or several processes.

A run folder is ``<output>/<experiment>/<run-id>/`` where the run id is the hash of
everything that determines the numbers (config minus seeds and output folder, plus the
resolved model). Inside:

* ``seeds/seed-<n>.parquet`` and ``seeds/seed-<n>.history.parquet``: one finished seed,
  written atomically the moment it stops (history first, so a seed file implies its
  history). These make a killed run resumable: seeds already there are skipped.
* ``seeds/evaluator-<n>.json``: how often the fast evaluator fell back in one batch of
  seeds (summed into ``run.json``'s ``evaluator``).
* ``optima.parquet``, ``history.parquet``, ``curves.parquet``, ``run.json``: assembled
  from the seed files once every seed is done.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from seatopt.config.schema import UNITS, Grid
from seatopt.design.experiment import Resolved, load_experiment
from seatopt.design.problem import Problem
from seatopt.model import response
from seatopt.optimize.ga import SeedResult, run_ga
from seatopt.run import provenance
from seatopt.run.store import read_metadata, write_json, write_parquet

CURVE_GRID = Grid(fmin=0.5, fmax=20.0, df=0.01)  # the curves stored with every run (Figs. 3-8)
METRIC_UNITS = {"objective": "1", "rms_sth": "1", "max_sth": "1", "rms_sth_x": "1", "max_sth_x": "1",
                "wall_s": "s", "grid_rel_change": "1"}


@dataclass(frozen=True)
class Job:
    """One experiment (as a file path or mapping, plus overrides) and the seeds to run."""

    source: str | dict
    overrides: dict[str, Any] | None = None
    seeds: tuple[int, ...] | None = None

    def resolve(self) -> Resolved:
        exp = load_experiment(self.source, overrides=self.overrides)
        if self.seeds is not None:
            opt = exp.config.optimizer.model_copy(update={"seeds": list(self.seeds)})
            exp.config = exp.config.model_copy(update={"optimizer": opt})
        return exp


def _seed_path(run_dir: Path, seed: int) -> Path:
    return run_dir / "seeds" / f"seed-{seed:04d}.parquet"


def finished_seeds(exp: Resolved) -> dict[int, Path]:
    """Seeds of ``exp`` already finished in its run folder (same config hash)."""
    out = {}
    for s in exp.config.optimizer.seeds:
        p = _seed_path(exp.run_dir, s)
        if p.is_file() and p.with_suffix(".history.parquet").is_file():
            try:
                meta = read_metadata(p)
                ok = meta.get("config_hash") == exp.hash and meta.get("seed") == s
            except Exception:  # an unreadable file is treated as not finished
                ok = False
            if ok:
                out[s] = p
    return out


def _units(exp: Resolved) -> dict[str, str]:
    m = exp.model
    return {**METRIC_UNITS, **{n: UNITS[m.kinds[m.param_index[n]]] for n in exp.names}}


def _seed_row(exp: Resolved, obj: Problem, fine: Problem, r: SeedResult) -> dict[str, Any]:
    X = r.x[None, :]
    metrics = {k: float(v[0]) for k, v in obj.metrics(X).items()}
    # Grid check: the same metrics on a grid ten times finer (MODEL.md: must move < 0.5%).
    fine_metrics = fine.metrics(X)
    change = max(abs(float(fine_metrics[k][0]) - metrics[k]) / max(abs(metrics[k]), 1e-300)
                 for k in metrics)
    return {
        "experiment": exp.config.name, "run_id": exp.hash, "model": exp.model.name, "seed": r.seed,
        "objective": r.f, **metrics, **dict(zip(exp.names, r.x.tolist(), strict=True)),
        "n_gen": r.n_gen, "n_eval": r.n_eval, "n_penalised": r.n_penalised, "restarts": r.restarts,
        "stop": r.stop, "wall_s": r.seconds, "grid_rel_change": change,
    }


def _finer(exp: Resolved) -> Resolved:
    data = exp.config.model_dump(mode="json")
    data["objective"]["grid"]["df"] /= 10
    if exp.source is not None:  # a relative model path is relative to the experiment file
        data["model"]["name"] = str(exp.model.source)
    return load_experiment(data)


def _save_seed(exp: Resolved, obj: Problem, fine: Problem, r: SeedResult) -> dict[str, Any]:
    meta = {"config_hash": exp.hash, "experiment": exp.config.name, "seed": r.seed,
            **provenance.record()}
    hist = pd.DataFrame(r.history, columns=["generation", "best", "mean"])
    hist.insert(0, "seed", r.seed)
    p = _seed_path(exp.run_dir, r.seed)
    write_parquet(hist, p.with_suffix(".history.parquet"), metadata=meta,
                  units={"best": "1", "mean": "1"})
    row = _seed_row(exp, obj, fine, r)
    write_parquet(pd.DataFrame([row]), p, metadata=meta, units=_units(exp))
    return row


def run_seeds(job: Job, progress: Callable[[str], None] | None = None,
              on_generation: Callable[[int, int], None] | None = None) -> list[dict[str, Any]]:
    """Run the unfinished seeds of ``job`` in this process (lockstep), saving each at once."""
    exp = job.resolve()
    done = finished_seeds(exp)
    todo = [s for s in exp.config.optimizer.seeds if s not in done]
    if not todo:
        return []
    obj, fine = Problem(exp), Problem(_finer(exp))
    rows = []

    def saved(r: SeedResult) -> None:
        rows.append(_save_seed(exp, obj, fine, r))
        if progress:
            progress(f"{exp.config.name} seed {r.seed}: y = {r.f:.5g} after {r.n_gen} generations "
                     f"({r.stop}, {r.seconds:.1f} s)")

    # One BLAS thread, always: a multi-threaded BLAS may round differently, and a seed's
    # result must not depend on how (or beside what) it was run.
    response.fallback_stats(reset=True)
    with threadpool_limits(limits=1):
        run_ga(obj, exp.lower, exp.upper, exp.integer, exp.config.optimizer, todo,
               on_seed_done=saved, on_generation=on_generation)
    # How often the fast evaluator fell back (summed into run.json by assemble)
    write_json(exp.run_dir / "seeds" / f"evaluator-{min(todo):04d}.json",
               {"seeds": todo, **response.fallback_stats(reset=True)})
    return rows


def _evaluator_stats(run_dir: Path) -> dict[str, Any]:
    """Sum of the evaluator counts the seed runs left (see :func:`run_seeds`)."""
    import json

    tot = {"designs": 0, "fallback": 0, "points": 0, "point_fallback": 0}
    for f in sorted((run_dir / "seeds").glob("evaluator-*.json")):
        data = json.loads(f.read_text())
        for k in tot:
            tot[k] += int(data.get(k, 0))
    return {"block_designs": tot["designs"], "fallback_designs": tot["fallback"],
            "fallback_share": tot["fallback"] / tot["designs"] if tot["designs"] else None,
            "direct_points": tot["point_fallback"],
            "note": "block-designs of the fast evaluator whose interpolation error bound "
                    "exceeded rtol and were recomputed by the per-point elimination; "
                    "direct_points: points of that elimination sent on to LAPACK"}


def _ignore_sigint() -> None:
    """Worker set-up: Ctrl-C is left to the parent, which stops the workers (no traceback
    per worker), and BLAS runs one thread per process (the batches are small; several
    threads per process only compete with the other workers)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threadpool_limits(limits=1)


def _exit_if_orphaned(parent: int) -> None:
    """A worker whose parent died (killed, out of memory) stops instead of running on."""
    if os.getppid() != parent:
        os._exit(1)


def _worker(job: Job, parent: int) -> list[dict[str, Any]]:
    return run_seeds(job, progress=lambda msg: print(f"  {msg}", flush=True),
                     on_generation=lambda *_: _exit_if_orphaned(parent))


def assemble(exp: Resolved, started: str | None = None) -> Path:
    """Write optima, history, curves and run.json of a run whose seeds are all finished."""
    seeds = exp.config.optimizer.seeds
    files = finished_seeds(exp)
    missing = [s for s in seeds if s not in files]
    if missing:
        raise RuntimeError(f"seeds {missing} of {exp.config.name} are not finished")
    optima = pd.concat([pd.read_parquet(files[s]) for s in seeds], ignore_index=True)
    history = pd.concat([pd.read_parquet(files[s].with_suffix(".history.parquet")) for s in seeds],
                        ignore_index=True)
    meta = {"config_hash": exp.hash, "experiment": exp.config.name, **provenance.record()}
    d = exp.run_dir
    write_parquet(optima, d / "optima.parquet", metadata=meta, units=_units(exp))
    write_parquet(history, d / "history.parquet", metadata=meta, units={"best": "1", "mean": "1"})
    write_parquet(curves(exp, optima), d / "curves.parquet", metadata=meta,
                  units={"freq_hz": "Hz", "sth": "1", "sth_x": "1"})
    y = optima["objective"].to_numpy()
    write_json(d / "run.json", {
        "experiment": exp.config.name,
        "config": exp.config.model_dump(mode="json"),
        "config_hash": exp.hash,
        "config_file": str(exp.source) if exp.source else None,
        "model_file": str(exp.model.source),
        "seeds": seeds,
        "summary": {"best": float(y.min()), "median": float(np.median(y)), "worst": float(y.max())},
        "evaluator": _evaluator_stats(d),
        "started": started, "finished": provenance.now(),
        **provenance.record(),
    })
    return d


def curves(exp: Resolved, optima: pd.DataFrame) -> pd.DataFrame:
    """STH and STH_x on 0.5–20 Hz for the nominal seat and every seed's optimum."""
    f = CURVE_GRID.points()
    obj = Problem(exp)
    X = np.vstack([obj.base[obj.var_index], optima[exp.names].to_numpy(float)])
    H = np.abs(exp.model.frf(f, obj.params(X)))
    labels = ["nominal"] + ["optimum"] * len(optima)
    seed = [-1] + optima["seed"].tolist()
    best = [False] + (optima["objective"] == optima["objective"].min()).tolist()
    frames = []
    for i in range(X.shape[0]):
        frames.append(pd.DataFrame({
            "design": labels[i], "seed": seed[i], "is_best": best[i], "freq_hz": f,
            **{o: H[i, j] for j, o in enumerate(exp.model.outputs)}}))
    return pd.concat(frames, ignore_index=True)


def check_writable(exp: Resolved) -> None:
    """Fail early, before any work and without creating anything, if the run folder of
    ``exp`` could not be created and written."""
    folder = exp.run_dir.absolute()
    probe = folder
    while not probe.exists():
        probe = probe.parent
    problem = None
    if not probe.is_dir():
        problem = f"{probe} is a file, not a folder"
    elif not os.access(probe, os.W_OK | os.X_OK):
        problem = f"{probe} is not writable"
    if problem:
        from seatopt.design.experiment import _err

        raise _err(exp.source, exp.lines, ("output",), f"the output folder cannot be written: {problem}",
                   found=str(exp.config.output))


def run_jobs(jobs: Sequence[Job], *, workers: int = 1,
             progress: Callable[[str], None] | None = print) -> list[Resolved]:
    """Run every job's unfinished seeds, then assemble each run folder.

    Parameters
    ----------
    jobs : sequence of Job
    workers : int
        Processes; 1 runs in this process. Results do not depend on it.
    progress : callable, optional
        Receives one line per finished seed.

    Returns
    -------
    list of Resolved, one per job, with complete run folders.
    """
    exps = [j.resolve() for j in jobs]  # validate everything before starting anything
    for e in exps:
        check_writable(e)
    started = provenance.now()
    left = [len(e.config.optimizer.seeds) - len(finished_seeds(e)) for e in exps]
    todo = [(j, e) for j, e, n in zip(jobs, exps, left, strict=True) if n]
    n_seeds = sum(left)
    if progress and n_seeds:
        progress(f"running {n_seeds} seed(s) of {len(todo)} experiment(s) on {workers} process(es)")
    t0 = time.perf_counter()
    if workers <= 1 or len(todo) <= 1:
        for j, _ in todo:
            run_seeds(j, progress=(lambda m: progress("  " + m)) if progress else None)
    else:
        pool = ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint)
        try:
            pending = {pool.submit(_worker, j, os.getpid()) for j, _ in todo}
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in finished:
                    fut.result()
        except BaseException:
            # Ctrl-C or an error: stop the workers now. Finished seeds are already saved
            # atomically; a seed in progress is simply run again next time.
            for proc in list(getattr(pool, "_processes", {}).values()):
                proc.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown()
    for e in exps:
        assemble(e, started)
    if progress and n_seeds:
        progress(f"done in {time.perf_counter() - t0:.1f} s")
    sys.stdout.flush()
    return exps
