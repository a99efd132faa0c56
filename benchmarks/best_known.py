"""Best-known optima of the study's cells, by an independent optimiser with a large budget.

For each experiment this runs scipy's ``differential_evolution`` (integrality on every
variable, the objective vectorised, no gradient polish) in the same log-encoded space as
the GA, with a budget far above the GA's, over a few seeds, and records the best value.
The GA's success rate in ``make table11`` is measured against min(this, any GA result).

Usage::

    .venv/bin/python benchmarks/best_known.py [--maxiter 600] [--popsize 20] [--seeds 2] [EXP ...]

Writes ``configs/studies/best_known.yaml`` (merged with what is already there: a value is
only ever replaced by a lower one) and prints a table.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from scipy.optimize import differential_evolution

from seatopt.config.yamlio import dump_yaml, load_yaml
from seatopt.design.experiment import load_experiment
from seatopt.design.problem import Problem
from seatopt.studies.study_spec import load_study

OUT = Path(__file__).resolve().parent.parent / "configs" / "studies" / "best_known.yaml"


def best_known(name: str, maxiter: int, popsize: int, seed: int) -> tuple[float, list[float], int, float]:
    """Minimise one experiment by scipy's ``differential_evolution``, one seed.

    Parameters
    ----------
    name : str
        The experiment's name or file.
    maxiter, popsize, seed : int
        scipy's generations, population per variable, and seed.

    Returns
    -------
    tuple of (float, list of float, int, float)
        The best objective [-], its design (the variables' units), the evaluations, and
        the wall time [s].
    """
    exp = load_experiment(name)
    obj = Problem(exp)
    lo, hi = np.log(exp.lower), np.log(exp.upper)

    def f(U: np.ndarray) -> np.ndarray:  # scipy passes (n_var, S) when vectorized
        X = np.clip(np.round(np.exp(U.T)), exp.lower, exp.upper)
        y = obj(X)
        return np.where(np.isfinite(y), y, 1e6)

    t = time.perf_counter()
    res = differential_evolution(f, list(zip(lo, hi, strict=True)), maxiter=maxiter, popsize=popsize,
                                 tol=0, atol=0, seed=seed, polish=False, vectorized=True,
                                 updating="deferred", init="sobol", mutation=(0.5, 1.0),
                                 recombination=0.9)
    x = np.clip(np.round(np.exp(res.x)), exp.lower, exp.upper)
    # With vectorized=True scipy counts calls (generations); each call is a population.
    n_eval = int(res.nfev) * popsize * len(exp.names)
    return float(obj(x[None])[0]), x.tolist(), n_eval, time.perf_counter() - t


def main(argv: list[str] | None = None) -> None:
    """Run the experiments from the command line and merge their best values into the file."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("experiments", nargs="*")
    p.add_argument("--maxiter", type=int, default=600)
    p.add_argument("--popsize", type=int, default=20, help="population per variable (scipy's popsize)")
    p.add_argument("--seeds", type=int, default=2)
    a = p.parse_args(argv)
    names = a.experiments or load_study("table11")[0].experiments()
    known = load_yaml(OUT)[0] if OUT.exists() else {}
    known = known or {}
    for name in names:
        for seed in range(a.seeds):
            y, x, nfev, dt = best_known(name, a.maxiter, a.popsize, seed)
            exp = load_experiment(name)
            print(f"{name:22s} seed {seed}: DE best {y:.6f} ({nfev} evaluations, {dt:.0f} s)", flush=True)
            old = known.get(name)
            if old is None or y < old["value"]:
                known[name] = {"value": y, "method": f"scipy differential_evolution, popsize {a.popsize}"
                               f" per variable, maxiter {a.maxiter}, seed {seed}, about {nfev} evaluations",
                               "problem_hash": exp.problem_hash, "x": dict(zip(exp.names, x, strict=True))}
        OUT.write_text("# Best-known objective values (benchmarks/best_known.py); lower replaces higher.\n"
                       + dump_yaml(known))


if __name__ == "__main__":
    main()
