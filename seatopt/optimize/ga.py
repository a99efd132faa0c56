"""Integer genetic algorithm on pymoo, run for many seeds in lockstep (:class:`GeneticAlgorithm`).

Each seed runs ``islands.count`` pymoo ``GA`` instances (population split between them, ring
migration of the best ``migration_fraction`` every ``migration_interval`` generations).
All islands of all seeds are asked for offspring, evaluated in ONE vectorised call of the
objective, and told their fitness: the objective sees large batches and the optimiser's
own overhead is the only per-island cost. Termination follows the paper's Table 6, on each
seed's best objective: stop at ``max_generations``, or when the best has improved by at
most ``function_tolerance`` (relative) over the last ``stall_generations`` generations
(pymoo's default termination is not used: for integer problems its design-space tolerance
is always zero and it stops after ``period + 1`` generations whatever the progress).

Niching (``niching.radius > 0``, vectorized engine): the survival step is clearing
(Petrowski 1996, :func:`clearing`), so the population keeps the best designs of several
basins instead of collapsing into one. With a multistart polisher (orthogonal, cma) and
``niching.polish > 1`` the polish budget is split between the seed's best and the best
design of each further niche of its final population (:func:`niche_leaders`), and the best
*polished* design is the result (a basin's GA value does not tell which polishes best).
The polish (``polish.budget`` evaluations from each seed's best design) is the polisher
``polish.method`` of :data:`seatopt.config.registry.POLISHERS`.

Constraints (an objective returning ``(f, G)``) are handled by Deb's rule in tournament
selection, survival, migration and the choice of each seed's best; the stall test counts
only once the seed's best is feasible. Without constraints the GA is the unconstrained one.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pymoo.algorithms.soo.nonconvex.ga import GA as PymooGA
from pymoo.core.evaluator import Evaluator
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.operators.crossover.sbx import SBX, cross_sbx
from pymoo.operators.mutation.pm import PM, mut_pm
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.problems.static import StaticProblem
from pymoo.termination.max_gen import MaximumGenerationTermination

from seatopt.config.optimizer import GA, Niching
from seatopt.config.registry import POLISHERS
from seatopt.optimize.common import (
    PENALTY,
    Callbacks,
    Encoding,
    SearchSpace,
    SeedResult,
    Snap,
    constraint_better,
    constraint_order,
    split,
)


def stop_reason(best: list[float], max_generations: int, stall: int, tol: float) -> str | None:
    """Why a run with per-generation best values ``best`` stops now, or None.

    ``best[g]`` is the best objective after generation ``g + 1``.
    """
    gen = len(best)
    if gen >= max_generations:
        return "max_generations"
    if gen > stall:
        old, new = best[-1 - stall], best[-1]
        if old - new <= tol * max(abs(old), np.finfo(float).tiny):
            return "stall"
    return None


class _PymooIsland:
    """One island as pymoo's own ``GA`` object, driven by ask/tell.

    Both engines' islands: ``ask()`` the genomes to evaluate, ``tell(F, CV)`` their values
    and violations, the population as ``U`` (genomes), ``F``, ``CV``, and
    ``replace_worst(U, F, CV)`` for migrants.
    """

    def __init__(self, enc: Encoding, opt: GA, pop_size: int, seed: int) -> None:
        # One inequality column, the total violation: pymoo's tournament and survival
        # then apply Deb's rule (feasible first, then least violation, then objective).
        problem = Problem(n_var=enc.lower.size, n_obj=1, n_ieq_constr=1, xl=enc.xl, xu=enc.xu)
        self.algo = PymooGA(
            pop_size=pop_size,
            sampling=FloatRandomSampling(),
            crossover=SBX(prob=opt.crossover_fraction, eta=opt.eta_crossover),
            mutation=PM(eta=opt.eta_mutation),
            repair=Snap(enc),
            eliminate_duplicates=True,
        )
        # Termination is ours (stop_reason); pymoo only needs one that never fires first.
        self.algo.setup(problem, termination=MaximumGenerationTermination(10**9), seed=seed)
        self._evaluator = Evaluator()
        self._asked: Any = None  # the pymoo Population asked for, until it is told

    def ask(self) -> np.ndarray:
        """Return the next genomes to evaluate."""
        self._asked = self.algo.ask()
        return self._asked.get("X")

    def tell(self, F: np.ndarray, CV: np.ndarray | None = None) -> None:
        """Tell the asked genomes' values and violations: survival."""
        CV = np.zeros(len(F)) if CV is None else CV
        self._evaluator.eval(StaticProblem(self.algo.problem, F=F[:, None], G=CV[:, None]), self._asked)
        self.algo.tell(infills=self._asked)

    @property
    def U(self) -> np.ndarray:
        """The population's genomes."""
        return self.algo.pop.get("X")

    @property
    def F(self) -> np.ndarray:
        """The population's objective values."""
        return self.algo.pop.get("F")[:, 0]

    @property
    def CV(self) -> np.ndarray:
        """The population's total constraint violations (0: feasible)."""
        return np.maximum(self.algo.pop.get("G")[:, 0], 0)

    def replace_worst(self, U: np.ndarray, F: np.ndarray, CV: np.ndarray | None = None) -> None:
        """Migrants ``U`` (values ``F``, violations ``CV``) in place of the worst designs."""
        CV = np.zeros(len(F)) if CV is None else CV
        pop = self.algo.pop
        keep = pop[constraint_order(self.F, self.CV)[: len(pop) - len(U)]]
        migrants = Population.new(X=U, F=F[:, None])
        self._evaluator.eval(StaticProblem(self.algo.problem, F=F[:, None], G=CV[:, None]), migrants)
        self.algo.pop = Population.merge(keep, migrants)


def clearing(U: np.ndarray, F: np.ndarray, CV: np.ndarray, xl: np.ndarray, xu: np.ndarray,
             radius: float, capacity: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Clear a population (Petrowski 1996): its order for survival, and which are cleared.

    Designs are visited best first (Deb's rule, :func:`constraint_order`); each one not yet
    cleared heads a niche: of the designs after it within Euclidean distance ``radius`` of
    it, in the encoded space scaled to [0, 1] per variable (``(U - xl) / (xu - xl)``), the
    first ``capacity - 1`` keep their rank and the others are cleared. The order returned
    puts every kept design (best first) before every cleared one (best first), so a
    niche's best design survives however many better designs crowd another niche.

    Parameters
    ----------
    U : ndarray, shape (n, n_var)
        Genomes.
    F, CV : ndarray, shape (n,)
        Objective values and total constraint violations.
    xl, xu : ndarray, shape (n_var,)
        The genome's bounds.
    radius : float
        The niche radius in the scaled space [-].
    capacity : int
        Designs a niche keeps.

    Returns
    -------
    order : ndarray of int, shape (n,)
        A permutation of the rows.
    cleared : ndarray of bool, shape (n,)
        Per row, whether it was cleared.
    """
    from scipy.spatial.distance import cdist  # here: its import costs 0.1 s, and only clearing needs it

    Z = (np.asarray(U, float) - xl) / np.where(xu > xl, xu - xl, 1.0)
    first = constraint_order(F, CV)
    Z = Z[first]
    near = cdist(Z, Z, "sqeuclidean") < radius * radius
    cleared_sorted = np.zeros(len(first), bool)
    for i in range(len(first)):
        if cleared_sorted[i]:
            continue
        members = np.flatnonzero(near[i, i + 1:] & ~cleared_sorted[i + 1:]) + i + 1
        cleared_sorted[members[capacity - 1:]] = True
    order = first[np.concatenate([np.flatnonzero(~cleared_sorted), np.flatnonzero(cleared_sorted)])]
    cleared = np.zeros(len(first), bool)
    cleared[first] = cleared_sorted
    return order, cleared


def niche_leaders(U: np.ndarray, F: np.ndarray, CV: np.ndarray, xl: np.ndarray, xu: np.ndarray,
                  radius: float, count: int) -> np.ndarray:
    """Return the rows of the best design of each of the ``count`` best niches, best first.

    The niches are those of :func:`clearing` with one design per niche; the arguments are
    its own.
    """
    order, cleared = clearing(U, F, CV, xl, xu, radius, 1)
    return order[~cleared[order]][:count]


class _VectorIsland:
    """The same GA as pymoo's, on plain arrays.

    Binary tournament on fitness, SBX and polynomial mutation (pymoo's ``cross_sbx`` and
    ``mut_pm`` kernels), the snapping repair, duplicate elimination, and (mu + lambda)
    survival of the fittest.

    It exists because pymoo's object-per-individual bookkeeping costs ~10 ms per
    generation, more than evaluating the population; see ``seatopt bench``.
    """

    def __init__(self, enc: Encoding, opt: GA, pop_size: int, seed: int) -> None:
        self.enc, self.opt, self.n = enc, opt, pop_size
        self.rng = np.random.default_rng(seed)
        self.xl, self.xu = enc.xl, enc.xu
        self.U: np.ndarray | None = None
        self.F: np.ndarray | None = None
        self.CV: np.ndarray | None = None  # total constraint violation, 0 when feasible
        self._asked: np.ndarray | None = None
        n_var = enc.lower.size
        self.prob_var = min(0.5, 1.0 / n_var)  # pymoo's PM default

    def _snap(self, U: np.ndarray) -> np.ndarray:
        """Snap genomes to the integer designs they stand for."""
        return self.enc.encode(self.enc.decode(U))

    def _population(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return the population: genomes, values, violations (once it has been told)."""
        if self.U is None or self.F is None or self.CV is None:
            raise RuntimeError("the island has no population before its first tell()")
        return self.U, self.F, self.CV

    def _offspring(self, n_off: int) -> np.ndarray:
        """``n_off`` children: binary tournament, SBX crossover, polynomial mutation, snapped."""
        rng, n_mat = self.rng, (n_off + 1) // 2
        pop_u, pop_f, pop_cv = self._population()
        a, b = rng.integers(0, len(pop_u), (2, 2 * n_mat))
        tie = rng.random(a.size) < 0.5
        if self.opt.niching.radius > 0:
            # The population is in clearing order (kept designs first, best first): the
            # earlier of the two wins, a cleared design only against a worse cleared one.
            win = np.minimum(a, b)
        else:
            fa, fb, ca, cb = pop_f[a], pop_f[b], pop_cv[a], pop_cv[b]
            win = np.where(constraint_better(fa, ca, fb, cb), a,
                           np.where(constraint_better(fb, cb, fa, ca), b, np.where(tie, a, b)))
        parents = pop_u[win].reshape(2, n_mat, -1)
        Q = parents.copy()
        do = rng.random(n_mat) < self.opt.crossover_fraction
        if do.any():
            k = int(do.sum())
            Q[:, do] = cross_sbx(parents[:, do], self.xl, self.xu,
                                 np.full((k, 1), self.opt.eta_crossover), np.full((k, 1), 0.5),
                                 np.full((k, 1), 0.5), random_state=rng)
        off = Q.reshape(2 * n_mat, -1)[:n_off]
        mutate = rng.random(n_off) < 0.9  # pymoo's PM default probability per individual
        if mutate.any():
            k = int(mutate.sum())
            off[mutate] = mut_pm(off[mutate], self.xl, self.xu, np.full(k, self.opt.eta_mutation),
                                 np.full(k, self.prob_var), at_least_once=False, random_state=rng)
        return self._snap(off)

    def ask(self) -> np.ndarray:
        """Return the next genomes to evaluate: a random first population, then new offspring."""
        if self.U is None:
            U = self._snap(self.rng.uniform(self.xl, self.xu, (self.n, self.xl.size)))
            self._asked = _unique_new(U, np.empty((0, U.shape[1])))
            return self._asked
        pop_u = self.U
        found = np.empty((0, pop_u.shape[1]))
        for _ in range(20):  # as pymoo: mate again until the offspring are new designs
            # Ask for twice what is missing: snapping to integers makes duplicates common.
            cand = self._offspring(2 * (self.n - len(found)))
            found = np.concatenate([found, _unique_new(cand, np.concatenate([pop_u, found]))])
            if len(found) >= self.n:
                break
        self._asked = found[: self.n]
        return self._asked

    def _order(self, U: np.ndarray, F: np.ndarray, CV: np.ndarray) -> np.ndarray:
        """Return the survival order: Deb's rule, or clearing with niching.

        With niching the population is kept in this order, which the tournament relies on.
        """
        if self.opt.niching.radius > 0:
            return clearing(U, F, CV, self.xl, self.xu, self.opt.niching.radius,
                            self.opt.niching.capacity)[0]
        return constraint_order(F, CV)

    def tell(self, F: np.ndarray, CV: np.ndarray | None = None) -> None:
        """Tell the asked genomes' values and violations: (mu + lambda) survival."""
        CV = np.zeros(len(F)) if CV is None else np.asarray(CV, float)
        if self._asked is None:
            raise RuntimeError("tell() before ask()")
        if self.U is None:
            U, f_all, cv_all = self._asked, np.asarray(F, float), CV
            if self.opt.niching.radius == 0:  # the first population as evaluated
                self.U, self.F, self.CV = U, f_all, cv_all
                return
        else:
            pop_u, pop_f, pop_cv = self._population()
            U = np.concatenate([pop_u, self._asked])
            f_all, cv_all = np.concatenate([pop_f, F]), np.concatenate([pop_cv, CV])
        keep = self._order(U, f_all, cv_all)[: self.n]
        self.U, self.F, self.CV = U[keep], f_all[keep], cv_all[keep]

    def replace_worst(self, U: np.ndarray, F: np.ndarray, CV: np.ndarray | None = None) -> None:
        """Migrants ``U`` (values ``F``, violations ``CV``) in place of the worst designs."""
        CV = np.zeros(len(F)) if CV is None else CV
        pop_u, pop_f, pop_cv = self._population()
        keep = self._order(pop_u, pop_f, pop_cv)[: len(pop_f) - len(U)]
        pop_u = np.concatenate([pop_u[keep], U])
        pop_f = np.concatenate([pop_f[keep], F])
        pop_cv = np.concatenate([pop_cv[keep], CV])
        if self.opt.niching.radius > 0:  # migrants take their place in the clearing order
            order = self._order(pop_u, pop_f, pop_cv)
            pop_u, pop_f, pop_cv = pop_u[order], pop_f[order], pop_cv[order]
        self.U, self.F, self.CV = pop_u, pop_f, pop_cv


def _unique_new(cand: np.ndarray, existing: np.ndarray) -> np.ndarray:
    """Rows of ``cand`` that are neither in ``existing`` nor repeated, in order.

    Rows are compared bit for bit as single opaque (void) items: a 1-D sort of
    byte strings, about 5x faster than ``np.unique(axis=0)``'s lexicographic sort of rows.
    """
    both = np.ascontiguousarray(np.concatenate([existing, cand]), float)
    keys = both.view(np.dtype((np.void, both.dtype.itemsize * both.shape[1]))).ravel()
    _, first = np.unique(keys, return_index=True)
    new = np.sort(first[first >= len(existing)]) - len(existing)
    return cand[new]


# Second word of the polish's seed sequence: its stream is the seed's own, apart from the
# GA's (SeedSequence(seed)) and its restarts' (SeedSequence([seed, k]), k >= 1).
POLISH_STREAM = 2**32 - 1

ENGINES = {"vectorized": _VectorIsland, "pymoo": _PymooIsland}


def _migrate(islands: list, fraction: float) -> None:
    """Ring migration: each island's best replace the next island's worst."""
    sent = []
    for isl in islands:
        k = max(1, int(round(fraction * len(isl.F))))
        best = constraint_order(isl.F, isl.CV)[:k]
        sent.append((isl.U[best].copy(), isl.F[best].copy(), isl.CV[best].copy()))
    for i, isl in enumerate(islands):
        isl.replace_worst(*sent[i - 1])


@dataclass
class _Seed:
    """One seed's state while the GA runs.

    Its islands and budget, its best design so far (``x``, ``f``, ``cv``), its counts, the
    stall test's values and its history.
    """

    seed: int
    islands: list
    max_gen: int
    polish: int
    t0: float = field(default_factory=time.perf_counter)
    x: np.ndarray | None = None
    f: float = np.inf
    cv: float = np.inf
    n_gen: int = 0
    n_eval: int = 0
    n_pen: int = 0
    restarts: int = 0
    local: list[float] = field(default_factory=list)  # the current population's best, per generation
    history: list[tuple[int, float, float]] = field(default_factory=list)
    stop: str | None = None
    result: SeedResult | None = None


def _other_niches(s: _Seed, x: np.ndarray, enc: Encoding,
                  niching: Niching) -> list[tuple[np.ndarray, float, float]]:
    """Find the best design of each further niche of a seed's final population, best first.

    At most ``niching.polish - 1`` designs, each at least ``niching.radius`` from the
    seed's best ``x`` and from each other, as ``(x, f, cv)``.
    """
    U = np.concatenate([enc.encode(x)[None, :]] + [isl.U for isl in s.islands])
    F = np.concatenate([[s.f]] + [isl.F for isl in s.islands])
    CV = np.concatenate([[s.cv]] + [isl.CV for isl in s.islands])
    F = np.where(np.arange(len(F)) == 0, -np.inf, F)  # the seed's best heads the first niche
    rows = niche_leaders(U, F, np.where(np.arange(len(F)) == 0, 0.0, CV), enc.xl, enc.xu,
                         niching.radius, niching.polish)
    return [(enc.decode(U[i]), float(F[i]), float(CV[i])) for i in rows if i != 0]


class GeneticAlgorithm:
    """The integer GA for several seeds in lockstep (a seed's result depends on its seed alone).

    Parameters
    ----------
    config : GA
        The optimizer config.
    budgets : list of (int, int), optional
        Per seed (in :meth:`setup`'s order), its ``(max_generations, polish budget)`` in
        place of the config's (the decomposition's per-group budgets).
    patience : int
        Passed to the polisher: an orthogonal or cma polish stops after this many
        evaluations without improvement (0: it spends its budget).
    """

    def __init__(self, config: GA, budgets: list[tuple[int, int]] | None = None, patience: int = 0) -> None:
        self.config, self.budgets, self.patience = config, budgets, patience
        self.polisher = POLISHERS[config.polish.method]
        self.search = self.polisher.bind(config.polish)

    def setup(self, problem: Any, seeds: list[int] | None = None,
              callbacks: Callbacks | None = None) -> GeneticAlgorithm:
        """Start on ``problem`` for ``seeds``.

        Parameters
        ----------
        problem : Problem or SearchSpace
            A design problem or a search space; its objective is called once per
            generation for all seeds.
        seeds : list of int, optional
            Default: the config's.
        callbacks : Callbacks, optional
            Told of every generation and finished seed.

        Returns
        -------
        GeneticAlgorithm
            ``self``.
        """
        space = SearchSpace.of(problem)
        opt = self.config
        self.objective = space.objective
        self.enc = Encoding(np.asarray(space.lower, float), np.asarray(space.upper, float),
                            np.asarray(space.integer, bool), opt.encoding == "log")
        seeds = list(opt.seeds if seeds is None else seeds)
        budgets = self.budgets or [(opt.max_generations, opt.polish.budget)] * len(seeds)
        if len(budgets) != len(seeds):
            raise ValueError(f"{len(budgets)} budgets for {len(seeds)} seeds")
        self.callbacks = callbacks or Callbacks()
        self.seeds = [_Seed(s, self._islands(s, 0), int(g), int(p))
                      for s, (g, p) in zip(seeds, budgets, strict=True)]
        self.gen = 0
        return self

    def _islands(self, seed: int, restart: int) -> list:
        """Make a seed's fresh islands; their streams derive from the seed (and the restart) alone."""
        opt, n = self.config, self.config.islands.count
        streams = np.random.SeedSequence([seed, restart] if restart else seed).generate_state(n)
        return [ENGINES[opt.engine](self.enc, opt, opt.population // n, int(st)) for st in streams]

    def has_next(self) -> bool:
        """Whether any seed is still running."""
        return any(s.stop is None for s in self.seeds)

    def next(self) -> None:
        """Run one generation of every running seed.

        Each island is asked, all are evaluated in one call, each is told; then each seed's
        migration, best, stop test and polish.
        """
        self.gen += 1
        active = [s for s in self.seeds if s.stop is None]
        asked = [(s, isl, isl.ask()) for s in active for isl in s.islands]
        U = np.concatenate([u for _, _, u in asked])
        F, CV = split(self.objective(self.enc.decode(U)), len(U))
        bad = F == PENALTY
        start = 0
        for s, isl, u in asked:
            isl.tell(F[start:start + len(u)], CV[start:start + len(u)])
            s.n_pen += int(bad[start:start + len(u)].sum())
            start += len(u)
            s.n_eval += len(u)
        for s in active:
            self._advance(s)
        self._progress()

    def _progress(self) -> None:
        """Report the current generation (also called during a polish)."""
        self.callbacks.generation(sum(s.stop is None for s in self.seeds), self.gen)

    def _advance(self, s: _Seed) -> None:
        """Keep a seed's books after a generation (and its polish and result once it stops)."""
        opt = self.config
        if opt.islands.count > 1 and self.gen % opt.islands.migration_interval == 0:
            _migrate(s.islands, opt.islands.migration_fraction)
        fs = np.concatenate([isl.F for isl in s.islands])
        cvs = np.concatenate([isl.CV for isl in s.islands])
        i_best = int(constraint_order(fs, cvs)[0])
        if s.x is None or constraint_better(fs[i_best], cvs[i_best], s.f, s.cv):
            s.f, s.cv = float(fs[i_best]), float(cvs[i_best])
            s.x = self.enc.decode(np.concatenate([isl.U for isl in s.islands])[i_best])
        s.n_gen += 1
        finite = fs[np.isfinite(fs)]
        s.history.append((self.gen, s.f, float(finite.mean()) if finite.size else float("nan")))
        # The stall test watches the current population's own best (elitist, so monotone),
        # which restarts reset; the result is the best over all of them. (An infeasible
        # best counts as inf: no stall until the seed is feasible.)
        s.local.append(float(fs[i_best]) if cvs[i_best] == 0 else np.inf)
        s.stop = stop_reason(s.local, s.max_gen, opt.stall_generations, opt.function_tolerance)
        if s.n_gen >= s.max_gen:
            s.stop = "max_generations"
        elif s.stop == "stall" and opt.restart_on_stall:
            s.restarts += 1
            s.local, s.stop = [], None
            s.islands = self._islands(s.seed, s.restarts)
        if s.stop and s.polish:
            self._polish(s)
        if s.stop:
            s.result = SeedResult(s.seed, s.x, s.f, s.n_gen, s.n_eval, s.stop, s.history,
                                  time.perf_counter() - s.t0, s.n_pen, s.restarts, s.cv)
            self.callbacks.seed_done(s.result)

    def _polish(self, s: _Seed) -> None:
        """Polish a stopped seed's best design (with niching, the best of several niches)."""
        if s.x is None:
            raise RuntimeError("a seed is polished after its first generation")
        starts = [(s.x, s.f, s.cv)]
        niching = self.config.niching
        if niching.radius > 0 and niching.polish > 1 and self.polisher.multistart:
            starts += _other_niches(s, s.x, self.enc, niching)
        probe = min(int(s.polish * niching.probe), s.polish // len(starts)) if len(starts) > 1 else 0
        if probe:  # a probe each, then the best probed one goes on with the rest
            shares = [probe] * len(starts)
        else:  # equal shares
            shares = [s.polish // len(starts)] * len(starts)
            shares[0] += s.polish - sum(shares)
        used, pen = 0, 0
        best: tuple[np.ndarray, float, float, np.random.Generator] | None = None
        for k, ((x0, f0, cv0), share) in enumerate(zip(starts, shares, strict=True)):
            # each further niche's polish has its own stream of the seed
            rng = np.random.default_rng(np.random.SeedSequence([s.seed, POLISH_STREAM] + ([k] if k else [])))
            x, f, u, p, cv = self.search(self.objective, self.enc, x0, f0, share, rng, cv0,
                                         on_iteration=self._progress, patience=self.patience)
            used, pen = used + u, pen + p
            if best is None or constraint_better(f, cv, best[1], best[2]):
                best = (x, f, cv, rng)
        assert best is not None  # starts holds at least the seed's best
        x, f, cv, rng = best
        if probe and s.polish - used > 0:
            x, f, u, p, cv = self.search(self.objective, self.enc, x, f, s.polish - used, rng, cv,
                                         on_iteration=self._progress, patience=self.patience)
            used, pen = used + u, pen + p
        s.x, s.f, s.cv, s.n_eval, s.n_pen = x, f, cv, s.n_eval + used, s.n_pen + pen
        s.history.append((self.gen + 1, s.f, float("nan")))  # the polish, as one more row

    def result(self) -> list[SeedResult]:
        """Return per seed its result, in seed order (once :meth:`has_next` is false)."""
        if any(s.result is None for s in self.seeds):
            raise RuntimeError("result() before every seed has stopped")
        return [s.result for s in self.seeds if s.result is not None]
