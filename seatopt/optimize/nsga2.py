"""NSGA-II (pymoo's ``NSGA2``) on a design problem's objective vector, integer designs.

The same genome as the GA (:class:`seatopt.optimize.common.Encoding`: log or linear) and the
same rounding repair (every genome is snapped to the integer design it stands for), SBX
crossover and polynomial mutation with the experiment's settings, duplicates eliminated.
Constraints go to pymoo as inequality columns ``G <= 0``; pymoo's NSGA-II ranks by
constraint domination (feasible first, then least total violation, then Pareto rank and
crowding).

Every design NSGA-II evaluates is kept; the returned front is the non-dominated set of
the feasible ones (a design that leaves the population may still be on the front).
Nothing seeds the search with known optima: its agreement with the weighted-sum GA
(tests/studies/test_pareto.py) is a comparison of two independent methods.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from pymoo.algorithms.moo import nsga2 as pymoo_nsga2
from pymoo.core.problem import Problem as PymooProblem
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.optimize import minimize
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

from seatopt.config.optimizer import NSGA2
from seatopt.design.problem import Problem
from seatopt.optimize.common import Callbacks, Encoding, Snap

# A design whose objectives or constraints are not finite: worst in every objective and
# infeasible (finite, so that pymoo's crowding distances stay defined); counted.
BAD = 1e30


@dataclass
class ParetoResult:
    """One NSGA-II seed: every design evaluated and the feasible non-dominated front."""

    seed: int
    X: np.ndarray  # (N, n_var) the front's designs
    F: np.ndarray  # (N, n_obj)
    G: np.ndarray  # (N, n_constr)
    n_gen: int
    n_eval: int
    n_penalised: int
    n_feasible: int  # feasible designs among all evaluated
    seconds: float


class _Wrapped(PymooProblem):
    """The design problem as pymoo sees it: genomes in, F and G out, every call archived."""

    def __init__(self, problem: Problem, enc: Encoding) -> None:
        super().__init__(n_var=problem.n_var, n_obj=problem.n_obj, n_ieq_constr=problem.n_constr,
                         xl=enc.xl, xu=enc.xu)
        self.problem, self.enc = problem, enc
        self.archive: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self.n_penalised = 0

    def _evaluate(self, U, out, *args, **kwargs):
        """Pymoo's evaluation hook: genomes ``U`` -> ``out["F"]``, ``out["G"]``, archived."""
        X = self.enc.decode(U)
        F, G = self.problem.evaluate(X)
        F, G = np.array(F, float), np.array(G, float)
        bad = ~np.isfinite(F).all(axis=1) | ~np.isfinite(G).all(axis=1)
        F[bad] = BAD
        G[bad] = BAD
        self.n_penalised += int(bad.sum())
        self.archive.append((X, F, G))
        out["F"] = F
        if self.n_ieq_constr:
            out["G"] = G


def non_dominated(F: np.ndarray) -> np.ndarray:
    """Find the rows of ``F`` (minimised) that no other row dominates.

    Of equal rows, the first. Two objectives by one sort, more by pymoo's sorting.

    Parameters
    ----------
    F : ndarray, shape (n, n_obj)
        Objective vectors.

    Returns
    -------
    ndarray of int
        Their row indices, ascending.
    """
    if len(F) == 0:
        return np.zeros(0, int)
    _, first = np.unique(F, axis=0, return_index=True)
    first = np.sort(first)
    Fu = F[first]
    if F.shape[1] == 2:
        order = np.lexsort((Fu[:, 1], Fu[:, 0]))
        keep, best = [], np.inf
        for i in order:
            if Fu[i, 1] < best:
                keep.append(i)
                best = Fu[i, 1]
        return first[np.sort(np.array(keep, int))]
    front = NonDominatedSorting().do(Fu, only_non_dominated_front=True)
    return first[np.sort(front)]


class NSGA2Algorithm:
    """NSGA-II for several seeds, one after the other.

    :meth:`next` runs one seed for all of the config's ``max_generations`` (pymoo's own
    ``minimize``) and reports its front (``on_seed_done``; there are no generation events).
    """

    def __init__(self, config: NSGA2) -> None:
        self.config = config

    def setup(self, problem: Problem, seeds: list[int] | None = None,
              callbacks: Callbacks | None = None) -> NSGA2Algorithm:
        """Start on ``problem`` (a vector objective, optionally with constraints) for ``seeds``.

        ``seeds`` defaults to the config's; returns ``self``.
        """
        self.problem, self.callbacks = problem, callbacks or Callbacks()
        self.seeds = list(self.config.seeds if seeds is None else seeds)
        self.results: list[ParetoResult] = []
        return self

    def has_next(self) -> bool:
        """Whether a seed is left to run."""
        return len(self.results) < len(self.seeds)

    def next(self) -> None:
        """Run the next seed and report its front."""
        opt, exp = self.config, self.problem.exp
        seed = self.seeds[len(self.results)]
        enc = Encoding(np.asarray(exp.lower, float), np.asarray(exp.upper, float),
                       np.asarray(exp.integer, bool), opt.encoding == "log")
        wrapped = _Wrapped(self.problem, enc)
        algo = pymoo_nsga2.NSGA2(pop_size=opt.population, sampling=FloatRandomSampling(),
                                 crossover=SBX(prob=opt.crossover_fraction, eta=opt.eta_crossover),
                                 mutation=PM(eta=opt.eta_mutation), repair=Snap(enc),
                                 eliminate_duplicates=True)
        t0 = time.perf_counter()
        res = minimize(wrapped, algo, ("n_gen", opt.max_generations), seed=seed, verbose=False)
        X, F, G = (np.concatenate(part) for part in zip(*wrapped.archive, strict=True))
        feasible = np.all(G <= 0, axis=1) & np.all(F < BAD, axis=1)
        idx = np.flatnonzero(feasible)[non_dominated(F[feasible])]
        # pymoo counts the generation it would run next: one more than it ran
        r = ParetoResult(seed, X[idx], F[idx], G[idx], int(res.algorithm.n_gen) - 1, len(X),
                         wrapped.n_penalised, int(feasible.sum()), time.perf_counter() - t0)
        self.results.append(r)
        self.callbacks.seed_done(r)

    def result(self) -> list[ParetoResult]:
        """Return per seed its front, in seed order."""
        return self.results


def merge_fronts(results: list[ParetoResult]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Merge several seeds' fronts into their non-dominated set: X, F, G and the seed of each."""
    if not results:
        raise ValueError("no results to merge")
    X, F, G, seeds = (np.concatenate(part) for part in zip(
        *[(r.X, r.F, r.G, np.full(len(r.X), r.seed)) for r in results], strict=True))
    idx = non_dominated(F)
    return X[idx], F[idx], G[idx], seeds[idx]
