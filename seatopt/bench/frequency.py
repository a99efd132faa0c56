"""``seatopt bench``: frequency-response throughput on one core (figures in BENCHMARKS.md).

For each model, on the same random seat designs (springs and dampers log-uniform in
0.1x–10x nominal, the optimiser's bounds) and in one process:

* evaluations per second of the fast evaluator (the raw kernel behind
  ``Model.frequency_response(method="fast")``) and of the reference (``method="direct"``)
  on ``--points`` frequencies over 0.5–20 Hz; one
  evaluation is one design at one frequency, every output. The two are timed in
  alternating rounds; each figure is the best round, in CPU time of this process
  (``time.process_time``: time other processes took from the core does not count;
  wall-clock rates are printed too), so figures and ratio are robust to a busy machine;
* designs per second on the optimiser's grid: ``sth`` on 4–8 Hz and ``sth_x`` on 1–2 Hz
  at step ``--df``, with one complex response call per band, and with one call of the
  optimiser's magnitude path (``Model._magnitudes``, what :mod:`seatopt.design.problem` calls);
* the largest relative difference between the two evaluators on those designs;
* the wall time of one GA run (population 50, 300 generations), split into evaluation
  and optimiser overhead (:func:`ga_run_seconds`), and the CPU time of one GA seed of the
  time-domain experiment ``suspension_seat_vdv`` at its full budget
  (:func:`ga_seed_seconds`);
* the time-domain simulator against ``solve_ivp`` on the suspension seat
  (:func:`seatopt.bench.timedomain.bench_timedomain`) and one seed of seatopt against the
  afternoon baseline (:func:`baseline_comparison`), each side timed alternately
  ``--repeats`` times (2) and the best CPU time of each taken.

One core: BLAS/OpenMP thread pools are limited to one thread, with ``threadpoolctl`` if
it is installed, otherwise by setting ``OMP_NUM_THREADS`` etc. to 1 and re-executing
``python -m seatopt.bench`` (the pools read them when numpy loads), and the process is
pinned to one CPU (``os.sched_setaffinity``). The last line is machine-readable:
``bench headrest10 grid400 evals_per_s=<n> ratio_vs_reference=<r>``, then
``bench timedomain suspension_seat designs=N seconds=T steps_per_s=S ratio_vs_solve_ivp=R
max_rel_diff=E``.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import platform
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType

import numpy as np

from seatopt.bench import timedomain
from seatopt.config.optimizer import GA
from seatopt.config.paths import available
from seatopt.design.experiment import load_experiment
from seatopt.design.problem import Problem
from seatopt.model import response
from seatopt.model.core import Model, load_model
from seatopt.optimize.api import SearchSpace, minimize

THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
               "BLIS_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")
_CHILD = "SEATOPT_BENCH_CHILD"

# The optimiser's seat variables (paper Tables 4-5), where the model has them.
SEAT_VARIABLES = ["k1v", "k1h", "k2v", "k2h", "k4v", "k4h", "k5v", "k5h",
                  "c1v", "c1h", "c2v", "c2h", "c4v", "c4h", "c5v", "c5h"]
BANDS = {"sth": (4.0, 8.0), "sth_x": (1.0, 2.0)}  # the objective's bands [Hz]


def build_parser() -> argparse.ArgumentParser:
    """Return the parser of ``seatopt bench`` (and ``python -m seatopt.bench``)."""
    p = argparse.ArgumentParser(prog="seatopt bench", description=__doc__.splitlines()[0])
    p.add_argument("--models", nargs="+", default=["harsha9", "headrest10", "chain20", "chain40"],
                   metavar="MODEL", help="models to time; chain20/chain40: benchmarks/ (synthetic)")
    p.add_argument("--designs", type=int, default=50, help="designs per call, a GA population (50)")
    p.add_argument("--points", type=int, default=400, help="frequencies on 0.5-20 Hz (400)")
    p.add_argument("--df", type=float, default=None,
                   help="optimiser grid step [Hz] (default: the study cells' grid, 0.0025)")
    p.add_argument("--rounds", type=int, default=7, help="alternating timing rounds (7)")
    p.add_argument("--seed", type=int, default=0, help="random designs' seed (0)")
    p.add_argument("--baseline-evals", type=int, default=15000,
                   help="budget of the baseline comparison, per seed (15000; 0 skips it)")
    p.add_argument("--repeats", type=int, default=2,
                   help="alternating repeats of the baseline and the time-domain comparisons, "
                   "best of each side (2)")
    p.add_argument("--timedomain-designs", type=int, default=2,
                   help="suspension-seat designs of the time-domain comparison (2; 0 skips it)")
    p.add_argument("--skip-ga", action="store_true", help="do not time the GA runs")
    p.add_argument("--no-pin", action="store_true",
                   help="do not limit BLAS threads or pin the CPU (measures the machine as is)")
    return p


def pin_one_core(argv: Sequence[str]) -> str:
    """Limit thread pools to one thread and the process to one CPU; say how.

    May re-execute the interpreter (``python -m seatopt.bench argv``) with the thread
    variables set, when ``threadpoolctl`` is not installed.
    """
    how = []
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
        how.append("BLAS/OpenMP limited to 1 thread by threadpoolctl")
    except ImportError:
        if any(os.environ.get(v) != "1" for v in THREAD_VARS) and not os.environ.get(_CHILD):
            env = {**os.environ, **dict.fromkeys(THREAD_VARS, "1"), _CHILD: "1"}
            sys.stdout.flush()
            os.execve(sys.executable, [sys.executable, "-m", "seatopt.bench", *argv], env)
        how.append("BLAS/OpenMP limited to 1 thread by " + ",".join(THREAD_VARS[:2]) + "=1"
                   + (" (re-executed)" if os.environ.get(_CHILD) else ""))
    if hasattr(os, "sched_setaffinity"):
        cpu = min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpu})
        how.append(f"pinned to CPU {cpu}")
    return "; ".join(how)


def machine() -> dict[str, str]:
    """CPU model, core count, numpy version and BLAS."""
    cpu = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(line.split(":", 1)[1].strip() for line in fh if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    blas = "unknown"
    try:
        from numpy import show_config

        info = show_config(mode="dicts")["Build Dependencies"]["blas"]
        blas = f"{info.get('name')} {info.get('version')}"
    except Exception:  # the config layout is numpy's, not ours
        pass
    return {"cpu": cpu, "nproc": str(os.cpu_count()), "numpy": np.__version__, "blas": blas,
            "python": platform.python_version()}


def random_designs(model: Model, n: int, seed: int) -> np.ndarray:
    """``n`` parameter rows, seat variables log-uniform in [0.1, 10] x nominal."""
    names = [v for v in SEAT_VARIABLES if v in model.param_index]
    rng = np.random.default_rng(seed)
    nominal = np.array([model.nominal[model.param_index[v]] for v in names])
    scale = 10.0 ** rng.uniform(-1, 1, (n, len(names)))
    return model.params({v: nominal[i] * scale[:, i] for i, v in enumerate(names)})


def band_grid(lo: float, hi: float, df: float) -> np.ndarray:
    """Inclusive grid ``lo, lo+df, ..., hi`` [Hz]."""
    return np.linspace(lo, hi, int(round((hi - lo) / df)) + 1)


def _timed(fn: Callable[[], object]) -> tuple[float, float]:
    """(wall, CPU) seconds of one call; CPU time excludes time other processes had the core."""
    w0, c0 = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w0, time.process_time() - c0


def ga_run_seconds(model_name: str) -> tuple[float, float, int, int] | None:
    """One full GA run of the study: population 50, 300 generations (no stall stop).

    Runs the ``<model>_rms_w0.5`` cell's objective and bounds for one seed, the GA alone
    (no polish, no decomposition), with ``stall_generations`` set beyond the budget,
    timing the objective calls apart.

    Returns
    -------
    (total wall [s], of which evaluation [s], generations, evaluations), or None if the
    model has no such study cell.
    """
    name = f"{model_name}_rms_w0.5"
    if name not in available("experiments"):
        return None
    exp = load_experiment(name, overrides={"optimizer.seeds": [0], "optimizer.stall_generations": 1000,
                                           "optimizer.population": 50, "optimizer.max_generations": 300,
                                           "optimizer.polish.budget": 0,
                                           "optimizer.decompose.enabled": False})
    obj = Problem(exp)
    spent = [0.0]

    def timed(X: np.ndarray) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        t = time.perf_counter()
        y = obj(X)
        spent[0] += time.perf_counter() - t
        return y

    t0 = time.perf_counter()
    (res,) = minimize(SearchSpace(timed, exp.lower, exp.upper, exp.integer), exp.config.optimizer)
    return time.perf_counter() - t0, spent[0], res.n_gen, res.n_eval


def ga_seed_seconds(seed: int = 0) -> dict[str, float]:
    """Time one GA seed of the shipped ``suspension_seat_vdv`` at its full budget, in this process.

    The experiment's own optimiser settings (GA and polish, as ``seatopt run`` runs a seed),
    timed in CPU and wall-clock time. Returns ``cpu_s``, ``wall_s``, ``n_eval`` and the
    seed's objective ``f`` [m/s^1.75].
    """
    c0, w0 = time.process_time(), time.perf_counter()
    exp = load_experiment("suspension_seat_vdv", overrides={"optimizer.seeds": [seed]})
    (res,) = minimize(Problem(exp), exp.config.optimizer)
    return {"cpu_s": time.process_time() - c0, "wall_s": time.perf_counter() - w0,
            "n_eval": res.n_eval, "f": float(res.f)}


def _load_baseline() -> ModuleType:
    """``benchmarks/baseline.py`` of this checkout (the afternoon baseline)."""
    path = Path(__file__).resolve().parents[2] / "benchmarks" / "baseline.py"
    spec = importlib.util.spec_from_file_location("seatopt_bench_baseline", path)
    assert spec is not None and spec.loader is not None  # a .py file has a source loader
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def baseline_comparison(name: str = "harsha9_rms_w0.5", evals: int = 15000, seed: int = 0,
                        repeats: int = 2) -> dict[str, float]:
    """One seed of seatopt against one seed of the afternoon baseline, same budget, CPU time.

    seatopt: the cell's own settings, as ``seatopt run`` runs them
    (:func:`seatopt.optimize.api.minimize`: per group of variables, GA and polish), with the
    budget ``population * max_generations + polish.budget`` capped at ``evals``; the baseline:
    ``benchmarks/baseline.py`` (pymoo's GA, integer operators, ``numpy.linalg.solve`` per
    design on the same band points). Both are timed in this process, alternately
    ``repeats`` times (seatopt, baseline, seatopt, ...); the best CPU time of each is kept,
    so that the ratio holds on a loaded machine (each repeat computes the same seed).
    """
    opt0 = load_experiment(name).config.optimizer
    assert isinstance(opt0, GA)  # a scalar cell: the GA, with its polish
    overrides: dict = {"optimizer.seeds": [seed]}
    if opt0.population * opt0.max_generations + opt0.polish.budget > evals:
        overrides["optimizer.max_generations"] = max(1, (evals - opt0.polish.budget) // opt0.population)
    baseline = _load_baseline()
    ours = theirs = float("inf")
    for _ in range(max(1, repeats)):
        c0 = time.process_time()
        exp = load_experiment(name, overrides=overrides)
        (res,) = minimize(Problem(exp), exp.config.optimizer)
        ours = min(ours, time.process_time() - c0)
        f_base, cpu, n_base = baseline.run_baseline(name, evals, seed)
        theirs = min(theirs, cpu)
    return {"cpu": ours, "cpu_baseline": theirs, "f": res.f, "f_baseline": f_base,
            "n_eval": res.n_eval, "n_eval_baseline": n_base}


SYNTHETIC = ("chain20", "chain40")  # benchmarks/<name>.yaml (benchmarks/chains.py)


def _model(name: str) -> Model:
    if name in SYNTHETIC:
        return load_model(Path(__file__).resolve().parents[2] / "benchmarks" / f"{name}.yaml")
    return load_model(name)


def bench_model(name: str, args: argparse.Namespace) -> dict[str, float]:
    """All figures for one model; see the module docstring."""
    model = _model(name)
    P = random_designs(model, args.designs, args.seed)
    f = np.linspace(0.5, 20.0, args.points)
    bands = {o: band_grid(*BANDS[o], args.df) for o in BANDS if o in model.outputs}
    n_eval = P.shape[0] * f.size

    def optimiser(method: str) -> list[np.ndarray]:
        return [np.abs(model._frf(g, P, outputs=[o], method=method))[:, 0] for o, g in bands.items()]

    stats = response.EvaluatorCounts()
    fast = model._frf(f, P, counts=stats)  # warm-up: plan caches, page faults
    ref = model._frf(f, P, method="direct")
    diff = float(np.max(np.abs(fast - ref) / np.abs(ref)))
    ref_bands = optimiser("direct")
    pairs = list(bands.items())
    mags = model._magnitudes(pairs, P, counts=stats)
    counts = stats.as_dict()
    diff = max(diff, *(float(np.max(np.abs(a - b) / b))
                       for a, b in zip(optimiser("fast") + mags, ref_bands * 2, strict=True)))
    t: dict[str, list[tuple[float, float]]] = {k: [] for k in ("fast", "ref", "opt", "bm", "opt_ref")}
    for r in range(args.rounds):
        t["fast"] += [_timed(lambda: model._frf(f, P)) for _ in range(5)]
        t["ref"].append(_timed(lambda: model._frf(f, P, method="direct")))
        t["opt"] += [_timed(lambda: optimiser("fast")) for _ in range(5)]
        t["bm"] += [_timed(lambda: model._magnitudes(pairs, P)) for _ in range(5)]
        if r < 2:
            t["opt_ref"].append(_timed(lambda: optimiser("direct")))
    wall = {k: min(v[0] for v in x) for k, x in t.items()}
    cpu = {k: min(v[1] for v in x) for k, x in t.items()}
    med = {k: float(np.median([v[1] for v in x])) for k, x in t.items()}
    return {
        "fast": n_eval / cpu["fast"], "ref": n_eval / cpu["ref"], "ratio": cpu["ref"] / cpu["fast"],
        "ratio_median": med["ref"] / med["fast"],
        "fast_wall": n_eval / wall["fast"], "ref_wall": n_eval / wall["ref"],
        "ratio_wall": wall["ref"] / wall["fast"],
        "opt": P.shape[0] / cpu["opt"], "opt_bm": P.shape[0] / cpu["bm"],
        "opt_ref": P.shape[0] / cpu["opt_ref"], "opt_wall": P.shape[0] / wall["opt"],
        "diff": diff, "fallback": counts["fallback"] / max(counts["designs"], 1),
        "fixes": counts["point_fixes"] / max(counts["interp_points"], 1),
        "dd": counts["point_dd"] / max(counts["interp_points"] + counts["points"], 1),
    }


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark; print one table and the machine-readable last line."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    if args.df is None:  # the grid `make table11` uses

        args.df = load_experiment("harsha9_rms_w0.5").config.objective.grid.df
    pinning = "not pinned (--no-pin)" if args.no_pin else pin_one_core(argv)
    info = machine()
    print(f"seatopt bench: {info['cpu']}, nproc {info['nproc']}, python {info['python']}, "
          f"numpy {info['numpy']}, BLAS {info['blas']}")
    print(f"  {pinning}; {args.designs} designs (seed {args.seed}), best of {args.rounds} "
          "alternating rounds")
    print(f"  grid400: {args.points} points on 0.5-20 Hz; optimiser grid: sth on 4-8 Hz and "
          f"sth_x on 1-2 Hz at df = {args.df:g} Hz")
    print("  rates per CPU-second of this process (best round; wall-clock rates in brackets)")
    print(f"{'':12s} {'grid400 [evaluations/s]':^46s}  {'optimiser grid [designs/s]':^36s}")
    print(f"{'model':12s} {'fast':>11s} {'reference':>11s} {'ratio':>7s} {'(median)':>8s} "
          f"{'(wall)':>6s}  {'frf x2':>11s} {'band_mags':>11s} {'reference':>11s}  "
          f"{'max rel diff':>12s} {'fallback':>9s}")
    results = {}
    for name in args.models:
        r = results[name] = bench_model(name, args)
        print(f"{name:12s} {r['fast']:11.4g} {r['ref']:11.4g} {r['ratio']:7.1f} "
              f"{r['ratio_median']:8.1f} {r['ratio_wall']:6.1f}  {r['opt']:11.4g} "
              f"{r['opt_bm']:11.4g} {r['opt_ref']:11.4g}  {r['diff']:12.2e} {r['fallback']:9.2%}")
        print(f"{'':12s} [{r['fast_wall']:9.4g}] [{r['ref_wall']:9.4g}] {'':25s}[{r['opt_wall']:9.4g}]")
    for name in [] if args.skip_ga else args.models:
        ga = ga_run_seconds(name)
        if ga is None:
            print(f"ga run {name}: no study cell to time")
        else:
            total, ev, gens, n = ga
            print(f"ga run {name}: {total:.2f} s wall for {gens} generations, {n} evaluations: "
                  f"evaluation {ev:.2f} s ({ev / total:.0%}), optimiser {total - ev:.2f} s "
                  f"({(total - ev) / total:.0%})")
    if not args.skip_ga:
        g = ga_seed_seconds(0)
        print(f"ga run suspension_seat_vdv: seed 0 at its full budget, {g['cpu_s']:.1f} s CPU "
              f"({g['wall_s']:.1f} s wall), {g['n_eval']} evaluations, head VDV {g['f']:.4f} m/s^1.75")
    td = None
    if args.timedomain_designs > 0:
        td = timedomain.bench_timedomain(args.timedomain_designs, args.repeats, seed=args.seed)
        r = timedomain.GA_RECORD
        print(f"timedomain: suspension_seat on an ISO 8608 class {r['road_class']} road at "
              f"{r['speed']:g} m/s ({r['vehicle']}), {r['duration']:g} s after a {r['warmup']:g} s "
              f"warm-up at {r['fs']:g} Hz; the simulator and solve_ivp (RK45, rtol 1e-6) "
              f"alternately, best CPU time of {args.repeats} repeats each")
    if args.baseline_evals > 0:
        b = baseline_comparison("harsha9_rms_w0.5", args.baseline_evals, 0, args.repeats)
        print(f"baseline harsha9_rms_w0.5, seed 0, budget {args.baseline_evals}: seatopt "
              f"{b['cpu']:.2f} s CPU ({b['n_eval']} evaluations), afternoon baseline "
              f"{b['cpu_baseline']:.2f} s CPU ({b['n_eval_baseline']} evaluations); best of "
              f"{args.repeats} alternating repeats each")
        print(f"bench baseline harsha9_rms_w0.5 cpu_ratio={b['cpu_baseline'] / b['cpu']:.1f} "
              f"objective={b['f']:.4f} baseline_objective={b['f_baseline']:.4f}")
    print("  fallback: share of block-designs whose error bound exceeded rtol even where their "
          "points were solved by the elimination (all grids of the warm-up), recomputed by the "
          "per-point elimination; fixes: share of interpolated points whose bound exceeded rtol, "
          "solved by the elimination instead; dd: share of all points whose elimination bound "
          "exceeded rtol too, solved again in double-double arithmetic")
    for label in [m for m in results if m != "headrest10"] + ["headrest10"]:
        if label in results:
            r = results[label]
            print(f"bench {label} grid{args.points} evals_per_s={r['fast']:.0f} "
                  f"ratio_vs_reference={r['ratio']:.1f} fallback={r['fallback']:.4f} "
                  f"fixes={r['fixes']:.5f} dd={r['dd']:.6f}")
    if td is not None:
        print(td)
    return 0


if __name__ == "__main__":
    sys.exit(main())
