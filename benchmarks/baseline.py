"""The afternoon baseline: what an engineer would write without seatopt's fast paths.

pymoo's own ``GA`` object with its integer setup (``IntegerRandomSampling``, ``SBX`` and
``PM`` with ``RoundingRepair``, duplicate elimination), run by ``pymoo.optimize.minimize``
on the experiment's bounds (linear, integer), and an objective that solves the full
``(K - w^2 M + j w C) q = Kb u + j w Cb u`` system of each design with
``numpy.linalg.solve`` on the same band points the study's objective uses (paper Eq. 2),
then takes the band RMS (Eq. 6) or max (Eq. 8) and the weighted sum (Eq. 7/8).

``seatopt bench`` times one seed of it against one seed of seatopt at the same budget,
in CPU time of the same process (:func:`run_baseline`). As a script::

    .venv/bin/python benchmarks/baseline.py [EXPERIMENT] [--evals 15000] [--seed 0]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from pymoo.algorithms.soo.nonconvex.ga import GA
from pymoo.core.problem import Problem as PymooProblem
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.repair.rounding import RoundingRepair
from pymoo.operators.sampling.rnd import IntegerRandomSampling
from pymoo.optimize import minimize

from seatopt.design.experiment import Resolved, load_experiment

POPULATION = 50  # the paper's Table 6
# a band term's aggregate of the magnitudes at its band points: RMS (Eq. 6) or max (Eq. 8)
_AGGREGATES: dict[str, Callable[[np.ndarray], Any]] = {"rms": lambda v: np.sqrt(np.mean(v**2)),
                                                       "max": np.max}


def direct_objective(exp: Resolved, X: np.ndarray) -> np.ndarray:
    """Evaluate the experiment's objective by one ``numpy.linalg.solve`` per design and point.

    Parameters
    ----------
    exp : Resolved
        The experiment: band terms of aggregate ``rms`` or ``max``.
    X : ndarray, shape (n, n_var)
        The designs, in the units of the experiment's variables (N/m, N s/m).

    Returns
    -------
    ndarray, shape (n,)
        The weighted sum of the terms [-]; ``inf`` where a solve is singular.
    """
    model = exp.model
    var = np.array([model.param_index[n] for n in exp.names])
    y = np.zeros(len(X))
    for i, x in enumerate(X):
        p = exp.base.copy()
        p[var] = x
        m = model.assemble(p[None])
        for name, t in exp.terms.items():
            if t.weight == 0:
                continue
            o = model.outputs.index(t.output)
            u = int(model.output_input[o])
            w = 2 * np.pi * exp.term_freq[name][:, None, None]
            Z = m.K[0] - w**2 * m.M[0] + 1j * w * m.C[0]
            rhs = (m.Kb[0, :, u] + 1j * w[:, 0] * m.Cb[0, :, u])[..., None]
            try:
                q = np.linalg.solve(Z, rhs)[..., 0]
            except np.linalg.LinAlgError:
                y[i] = np.inf
                break
            mag = np.abs(q @ m.R[0, o])
            y[i] += t.weight * _AGGREGATES[t.aggregate](mag)
    return y


class _Problem(PymooProblem):
    def __init__(self, exp: Resolved) -> None:
        super().__init__(n_var=len(exp.names), n_obj=1, xl=exp.lower, xu=exp.upper, vtype=int)
        self.exp = exp

    def _evaluate(self, X, out, *args, **kwargs):
        f = direct_objective(self.exp, np.asarray(X, float))
        out["F"] = np.where(np.isfinite(f), f, 1e6)


def run_baseline(name: str = "harsha9_rms_w0.5", evals: int = 15000, seed: int = 0
                 ) -> tuple[float, float, int]:
    """One seed of the baseline; returns (best objective, CPU seconds, evaluations)."""
    exp = load_experiment(name)
    algo = GA(pop_size=POPULATION, sampling=IntegerRandomSampling(),
              crossover=SBX(prob=1.0, eta=3.0, vtype=float, repair=RoundingRepair()),
              mutation=PM(prob=1.0, eta=3.0, vtype=float, repair=RoundingRepair()),
              eliminate_duplicates=True)
    c0 = time.process_time()
    res = minimize(_Problem(exp), algo, ("n_evals", evals), seed=seed, verbose=False)
    cpu = time.process_time() - c0
    return float(direct_objective(exp, np.atleast_2d(res.X).astype(float))[0]), cpu, \
        int(res.algorithm.evaluator.n_eval)


def main(argv: list[str] | None = None) -> None:
    """Run one seed of the baseline from the command line and print its result."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("experiment", nargs="?", default="harsha9_rms_w0.5")
    p.add_argument("--evals", type=int, default=15000)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args(argv)
    f, cpu, n = run_baseline(a.experiment, a.evals, a.seed)
    print(f"baseline {a.experiment} seed {a.seed}: objective {f:.6f}, {n} evaluations, "
          f"{cpu:.1f} s CPU")


if __name__ == "__main__":
    main()
