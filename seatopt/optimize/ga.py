"""Integer genetic algorithm on pymoo, run for many seeds in lockstep.

Each seed runs ``islands`` pymoo ``GA`` instances (population split between them, ring
migration of the best ``migration_fraction`` every ``migration_interval`` generations).
All islands of all seeds are asked for offspring, evaluated in ONE vectorised call of the
objective, and told their fitness: the objective sees large batches and the optimiser's
own overhead is the only per-island cost.

Encoding: ``log`` searches ``u = ln(x)`` (variables span two decades, so a step means the
same relative change everywhere); ``linear`` searches ``x``. In both, a repair snaps every
genome to the integer design it stands for, so the GA's population holds exact integers.

Termination follows the paper's Table 6, measured on each seed's best objective: stop at
``max_generations``, or when the best has improved by at most ``function_tolerance``
(relative) over the last ``stall_generations`` generations. pymoo's own default
termination is not used: for integer problems its design-space tolerance is always zero
and it stops after ``period + 1`` generations whatever the progress.

Niching (``niche_radius > 0``, vectorized engine, off by default): the survival step is
clearing (Petrowski 1996, :func:`clearing`): of the designs within ``niche_radius`` of a
better one (Euclidean distance in the encoded space scaled to [0, 1] per variable), only
the best ``niche_capacity`` of each niche keep their rank; the others rank after every kept
design, in survival and in the tournament. The population then keeps the best designs of
several basins instead of collapsing into one. With an orthogonal or cma polish and
``niche_polish > 1`` the polish budget is split between the seed's best and the best
design of each further niche of its final population (:func:`niche_leaders`), and the
best *polished* design is the result (a basin's GA value does not tell which polishes
best).

Polish (``polish`` evaluations from each seed's best design, :func:`run_ga`): ``compass``
(:func:`polish`), ``orthogonal`` (:func:`orthogonal_search`, random orthonormal bases on the
integer lattice) or ``cma`` (:func:`cma_search`: CMA-ES on the continuous relaxation, then
the orthogonal search from the free variables; it follows narrow valleys across small
integer variables, where the lattice is coarse, that trap integer searches).

Constraints (an objective returning ``(f, G)``, ``G <= 0`` feasible) are handled by Deb's
constraint-domination rule, :func:`constraint_order` and :func:`constraint_better`, in
tournament selection, survival, migration and the choice of each seed's best: a feasible
design beats an infeasible one, two infeasible designs compare by their total violation
``cv = sum(max(G, 0))``, two feasible ones by objective. The objective itself is never
penalised. The stall test counts only once the seed's best is feasible. Without
constraints every ``cv`` is 0 and the GA is exactly the unconstrained one.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial

import numpy as np
from pymoo.algorithms.soo.nonconvex.ga import GA
from pymoo.core.evaluator import Evaluator
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.core.repair import Repair
from pymoo.operators.crossover.sbx import SBX, cross_sbx
from pymoo.operators.mutation.pm import PM, mut_pm
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.problems.static import StaticProblem
from pymoo.termination.max_gen import MaximumGenerationTermination

from seatopt.config.schema import Optimizer


@dataclass
class Encoding:
    """Maps designs (integers within bounds) to genomes and back."""

    lower: np.ndarray
    upper: np.ndarray
    integer: np.ndarray
    log: bool

    @property
    def xl(self) -> np.ndarray:
        return np.log(self.lower) if self.log else self.lower.astype(float)

    @property
    def xu(self) -> np.ndarray:
        return np.log(self.upper) if self.log else self.upper.astype(float)

    def decode(self, U: np.ndarray) -> np.ndarray:
        X = np.exp(U) if self.log else np.array(U, float)
        X = np.where(self.integer, np.round(X), X)
        return np.clip(X, self.lower, self.upper)

    def encode(self, X: np.ndarray) -> np.ndarray:
        return np.log(X) if self.log else np.asarray(X, float)


class _Snap(Repair):
    """Rounding repair in the encoded space: genome -> nearest integer design -> genome."""

    def __init__(self, enc: Encoding) -> None:
        super().__init__()
        self.enc = enc

    def _do(self, problem, X, **kwargs):
        return self.enc.encode(self.enc.decode(X))


# A design whose objective is not finite (e.g. a singular system) is given +inf: it loses
# every comparison whatever the objective's scale, and it is counted, never silent.
PENALTY = np.inf


def constraint_order(f: np.ndarray, cv: np.ndarray) -> np.ndarray:
    """Indices of designs best first under Deb's rule: by violation ``cv`` (0 when
    feasible), then by objective ``f``; stable (ties keep their order)."""
    return np.lexsort((f, cv))


def constraint_better(fa: np.ndarray, cva: np.ndarray, fb: np.ndarray, cvb: np.ndarray) -> np.ndarray:
    """Whether design a beats design b under Deb's rule (elementwise)."""
    return (cva < cvb) | ((cva == cvb) & (fa < fb))


def _split(out, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``(f, cv)`` from an objective's return value, ``f`` or ``(f, G)``; a design with a
    non-finite objective or constraint gets ``f = cv = PENALTY``."""
    if isinstance(out, tuple):
        f, G = np.asarray(out[0], float), np.asarray(out[1], float).reshape(n, -1)
        cv = np.maximum(G, 0).sum(axis=1)
    else:
        f, cv = np.asarray(out, float), np.zeros(n)
    f = np.array(f, float)
    bad = ~np.isfinite(f) | ~np.isfinite(cv)
    f[bad] = PENALTY
    cv = np.where(bad, PENALTY, cv)
    return f, cv


def polish(objective: Callable[[np.ndarray], np.ndarray], enc: Encoding, X0: np.ndarray,
           f0: np.ndarray, budget: int, step: float = 0.25, cv0: np.ndarray | None = None
           ) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
    """Integer compass search from several designs at once.

    Each iteration evaluates, for every design, the ``2 n`` neighbours one step up and
    down each variable (in the encoded space, snapped to integers) in one vectorised call,
    moves to the best improving neighbour, or halves the step when none improves. It
    stops when the step no longer reaches a new integer or the budget is spent.

    Returns
    -------
    X, f : the polished designs and values; n_eval : evaluations used per design;
    n_penalised : per design, how many of its evaluations were not finite; cv : the
    designs' total constraint violations (``cv0`` where they did not move).
    An objective returning ``(f, G)`` is compared by Deb's rule from violations ``cv0``.
    """
    X, f = np.array(X0, float), np.array(f0, float)
    n_designs, n_var = X.shape
    cv = np.zeros(n_designs) if cv0 is None else np.array(cv0, float)
    steps = np.full(n_designs, step)
    used = 0
    n_pen = np.zeros(n_designs, int)
    span = enc.xu - enc.xl
    eye = np.eye(n_var)
    while used + 2 * n_var <= budget and np.any(steps > 0):
        U = enc.encode(X)
        cand = U[:, None, :] + steps[:, None, None] * span * np.concatenate([eye, -eye])[None]
        cand = enc.decode(cand.reshape(-1, n_var)).reshape(n_designs, 2 * n_var, n_var)
        fc, cvc = _split(objective(cand.reshape(-1, n_var)), n_designs * 2 * n_var)
        fc, cvc = fc.reshape(n_designs, 2 * n_var), cvc.reshape(n_designs, 2 * n_var)
        n_pen += (fc == PENALTY).sum(axis=1)
        used += 2 * n_var
        j = np.array([constraint_order(fc[i], cvc[i])[0] for i in range(n_designs)], int)
        rows = np.arange(n_designs)
        best, best_cv = fc[rows, j], cvc[rows, j]
        better = constraint_better(best, best_cv, f, cv)
        X[better] = cand[better, j[better]]
        f[better] = best[better]
        cv[better] = best_cv[better]
        moved = np.any(cand != X[:, None, :], axis=2).any(axis=1)  # does the step still reach anything?
        steps[~better] /= 2
        steps[~better & ~moved] = 0
        steps[steps * span.min() < 1e-9] = 0
    return X, f, used, n_pen, cv


# The orthogonal pattern search's first step, as a share of each variable's encoded span
# (its value after a reset too); a step below STEP_FLOOR of the span counts as converged.
ORTHO_STEP = 0.05
STEP_FLOOR = 1e-7


def orthogonal_search(objective: Callable[[np.ndarray], np.ndarray], enc: Encoding, x0: np.ndarray,
                      f0: float, budget: int, rng: np.random.Generator, cv0: float = 0.0,
                      on_iteration: Callable[[], None] | None = None, patience: int = 0,
                      free_first: bool = False) -> tuple[np.ndarray, float, int, int, float]:
    """Integer pattern search along random orthonormal bases, from one design.

    Each iteration draws a random orthonormal basis ``Q`` of the encoded space and
    evaluates the ``2 n`` designs ``u +- step * span * q_j`` (snapped to integers) in one
    call. It moves to the best of them if it beats the current design (Deb's rule, see
    :func:`constraint_better`) and doubles the step, else halves it. Random directions
    find descent where the compass directions of :func:`polish` all fail: at a kink of a
    max objective (two band peaks of equal height) the descent cone rarely contains a
    coordinate axis. When the step no longer reaches a new integer, or falls below
    ``STEP_FLOOR`` of the span, it restarts at ``ORTHO_STEP`` from the best design; it
    stops when the next iteration would exceed ``budget`` evaluations, or, with
    ``patience > 0``, once ``patience`` evaluations in a row have not improved the design.

    Parameters
    ----------
    objective : callable
        ``(B, n) designs -> (B,)`` or ``(f, G)``, as for :func:`run_ga`.
    enc : Encoding
    x0 : ndarray, shape (n,)
        The start design (integers within bounds); ``f0``, ``cv0`` its value and violation.
    budget : int
        The most evaluations to spend.
    rng : numpy.random.Generator
        The source of the bases (seed it from the run's seed alone).
    on_iteration : callable, optional
        Called after every iteration (a long polish keeps reporting progress, and a pool
        worker whose parent died finds out there).
    patience : int
        Stop after this many evaluations without improvement (0: spend the budget).
    free_first : bool
        Draw each basis in the subspace of the variables not at a bound (``2 m`` designs
        for ``m`` free variables; the variables at a bound stay there), and only when that
        fails, the full space at the same step before halving it. Optima mostly sit at
        several bounds: the free subspace has fewer dimensions, so a random basis is more
        likely to hold a descent direction, and each iteration costs less.

    Returns
    -------
    x, f : the best design and its value; n_eval : evaluations used; n_penalised : how many
    of them were not finite; cv : the best design's total violation.
    """
    x, f, cv = np.array(x0, float), float(f0), float(cv0)
    n = x.size
    span = enc.xu - enc.xl
    step, used, n_pen, improved = ORTHO_STEP, 0, 0, 0
    full = not free_first  # this iteration's basis spans every variable
    while True:
        axes = np.arange(n) if full else np.flatnonzero((x > enc.lower) & (x < enc.upper))
        if axes.size == 0:
            axes, full = np.arange(n), True
        m = axes.size
        if used + 2 * m > budget or (patience and used - improved >= patience):
            break
        B = np.linalg.qr(rng.standard_normal((m, m)))[0]  # without free_first, m = n
        Q = np.zeros((m, n))
        Q[:, axes] = B.T if free_first else B  # (rows of B.T: the measured free_first stream)
        cand = enc.decode(enc.encode(x)[None, :] + step * span * np.concatenate([Q, -Q]))
        fc, cvc = _split(objective(cand), 2 * m)
        used += 2 * m
        n_pen += int((fc == PENALTY).sum())
        if on_iteration:
            on_iteration()
        j = int(constraint_order(fc, cvc)[0])
        if constraint_better(fc[j], cvc[j], f, cv):
            x, f, cv = cand[j], float(fc[j]), float(cvc[j])
            step, improved = min(2 * step, 1.0), used
            full = not free_first
            continue
        if not full and m < n:  # the free subspace failed: the full space, same step
            full = True
            continue
        full = not free_first
        step /= 2
        if step < STEP_FLOOR or not np.any(cand != x[None, :]):
            step = ORTHO_STEP
    return x, f, used, n_pen, cv


# CMA-ES's first step size, as a share of each variable's encoded span (the search runs on
# the span scaled to [0, 1]), and its population per iteration.
CMA_SIGMA = 0.05
CMA_POPSIZE = 16


def cma_search(objective: Callable[[np.ndarray], np.ndarray], enc: Encoding, x0: np.ndarray,
               f0: float, budget: int, rng: np.random.Generator, cv0: float = 0.0,
               on_iteration: Callable[[], None] | None = None, patience: int = 0,
               share: float = 0.7) -> tuple[np.ndarray, float, int, int, float]:
    """CMA-ES on the continuous relaxation, then the integer pattern search, from one design.

    First, ``share`` of ``budget`` goes to CMA-ES (Hansen's ``cma``, population
    :data:`CMA_POPSIZE`, first step :data:`CMA_SIGMA` of each encoded span) over the encoded
    space scaled to [0, 1], where designs are NOT rounded to integers: on the integer lattice
    a variable near a small bound (a damper of 4-12 N s/m) moves in steps of 10-25%, and a
    narrow valley of the objective that runs across such variables (two dampers that act
    nearly as their sum) looks like a local minimum to any integer search. CMA-ES learns the
    valley's direction from its own samples (its covariance), which random bases do not. Its
    selection sees each iteration's designs ranked by Deb's rule (:func:`constraint_order`);
    CMA-ES uses ranks only, so this is the objective's own order. Then the best relaxed
    design, rounded (or the start, if that is better), goes to :func:`orthogonal_search`
    (``free_first``) with the evaluations left. Every relaxed evaluation counts.

    Parameters are as for :func:`orthogonal_search`; ``patience`` (evaluations without
    improvement) ends either phase early. The random numbers come from ``rng`` alone, and
    numpy's global random state, which ``cma`` may use, is seeded from it and restored.

    Returns
    -------
    As :func:`orthogonal_search`: x, f, n_eval, n_penalised, cv.
    """
    import cma  # here: only this polish needs it, and its import costs about 1 s

    x0 = np.array(x0, float)
    n, span = x0.size, enc.xu - enc.xl
    relax = Encoding(enc.lower, enc.upper, np.zeros(n, bool), enc.log)

    # cma's own bound handling (linear inside, quadratic near a bound, periodic outside),
    # applied to all of an iteration's coordinates at once: every bound is [0, 1] here
    box = cma.transformations.BoxConstraintsLinQuadTransformation([[0.0, 1.0]])

    def designs(Z: np.ndarray) -> np.ndarray:
        return relax.decode(enc.xl + np.clip(box(Z.ravel()).reshape(Z.shape), 0.0, 1.0) * span)

    best = (x0, float(f0), float(cv0))
    cma_budget = int(share * budget)
    used, n_pen, improved = 0, 0, 0
    if n > 1 and cma_budget >= CMA_POPSIZE:
        # cma may draw from numpy's legacy global state: seed it from rng, restore it after
        state = np.random.get_state()  # noqa: NPY002
        np.random.seed(int(rng.integers(2**32)))  # noqa: NPY002
        try:
            opts = {"popsize": CMA_POPSIZE, "verbose": -9, "seed": np.nan,
                    "randn": lambda *shape: rng.standard_normal(shape), "maxfevals": cma_budget,
                    # it sees ranks, so its tests on the spread of f values do not apply
                    "tolfunhist": 0, "tolstagnation": 0, "tolflatfitness": 10**9,
                    "verb_log": 0, "verb_disp": 0}
            es = cma.CMAEvolutionStrategy(list((enc.encode(x0) - enc.xl) / span), CMA_SIGMA, opts)
            while (used + CMA_POPSIZE <= cma_budget and not es.stop()
                   and not (patience and used - improved >= patience)):
                Z = np.asarray(es.ask(), float)
                X = designs(Z)
                fz, cvz = _split(objective(X), len(X))
                used += len(X)
                n_pen += int((fz == PENALTY).sum())
                order = constraint_order(fz, cvz)
                rank = np.empty(len(X))
                rank[order] = np.arange(len(X))
                es.tell(list(Z), list(rank))
                j = int(order[0])
                if constraint_better(fz[j], cvz[j], best[1], best[2]):
                    best, improved = (X[j], float(fz[j]), float(cvz[j])), used
                if on_iteration:
                    on_iteration()
        finally:
            np.random.set_state(state)  # noqa: NPY002
    x, f, cv = np.array(x0, float), float(f0), float(cv0)
    if improved:  # CMA-ES found a relaxed design better than the start: rounded, does it still?
        xi = enc.decode(enc.encode(best[0])[None, :])
        fi, cvi = _split(objective(xi), 1)
        used += 1
        n_pen += int(fi[0] == PENALTY)
        if constraint_better(fi[0], cvi[0], f, cv):
            x, f, cv = xi[0], float(fi[0]), float(cvi[0])
    x, f, u, p, cv = orthogonal_search(objective, enc, x, f, budget - used, rng, cv, on_iteration,
                                       patience, free_first=True)
    return x, f, used + u, n_pen + p, cv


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


@dataclass
class SeedResult:
    """The outcome of one seed."""

    seed: int
    x: np.ndarray
    f: float
    n_gen: int
    n_eval: int
    stop: str
    history: list[tuple[int, float, float]] = field(default_factory=list)  # gen, best, mean
    seconds: float = 0.0
    n_penalised: int = 0  # evaluations whose objective was not finite
    restarts: int = 0
    cv: float = 0.0  # the best design's total constraint violation (0: feasible)


class _PymooIsland:
    """One island as pymoo's own ``GA`` object, driven by ask/tell."""

    def __init__(self, enc: Encoding, opt: Optimizer, pop_size: int, seed: int) -> None:
        # One inequality column, the total violation: pymoo's tournament and survival
        # then apply Deb's rule (feasible first, then least violation, then objective).
        problem = Problem(n_var=enc.lower.size, n_obj=1, n_ieq_constr=1, xl=enc.xl, xu=enc.xu)
        self.algo = GA(
            pop_size=pop_size,
            sampling=FloatRandomSampling(),
            crossover=SBX(prob=opt.crossover_fraction, eta=opt.eta_crossover),
            mutation=PM(eta=opt.eta_mutation),
            repair=_Snap(enc),
            eliminate_duplicates=True,
        )
        # Termination is ours (stop_reason); pymoo only needs one that never fires first.
        self.algo.setup(problem, termination=MaximumGenerationTermination(10**9), seed=seed)
        self._evaluator = Evaluator()
        self._asked = None

    def ask(self) -> np.ndarray:
        self._asked = self.algo.ask()
        return self._asked.get("X")

    def tell(self, F: np.ndarray, CV: np.ndarray | None = None) -> None:
        CV = np.zeros(len(F)) if CV is None else CV
        self._evaluator.eval(StaticProblem(self.algo.problem, F=F[:, None], G=CV[:, None]), self._asked)
        self.algo.tell(infills=self._asked)

    @property
    def U(self) -> np.ndarray:
        return self.algo.pop.get("X")

    @property
    def F(self) -> np.ndarray:
        return self.algo.pop.get("F")[:, 0]

    @property
    def CV(self) -> np.ndarray:
        return np.maximum(self.algo.pop.get("G")[:, 0], 0)

    def replace_worst(self, U: np.ndarray, F: np.ndarray, CV: np.ndarray | None = None) -> None:
        CV = np.zeros(len(F)) if CV is None else CV
        pop = self.algo.pop
        keep = pop[constraint_order(self.F, self.CV)[: len(pop) - len(U)]]
        migrants = Population.new(X=U, F=F[:, None])
        self._evaluator.eval(StaticProblem(self.algo.problem, F=F[:, None], G=CV[:, None]), migrants)
        self.algo.pop = Population.merge(keep, migrants)


def clearing(U: np.ndarray, F: np.ndarray, CV: np.ndarray, xl: np.ndarray, xu: np.ndarray,
             radius: float, capacity: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Clearing (Petrowski 1996) of a population: its order for survival, and which are cleared.

    Designs are visited best first (Deb's rule, :func:`constraint_order`); each one not yet
    cleared heads a niche: of the designs after it within Euclidean distance ``radius`` of
    it, in the encoded space scaled to [0, 1] per variable (``(U - xl) / (xu - xl)``), the
    first ``capacity - 1`` keep their rank and the others are cleared. The order returned
    puts every kept design (best first) before every cleared one (best first), so a
    niche's best design survives however many better designs crowd another niche.

    Returns
    -------
    order : int array, a permutation of the rows; cleared : bool array, per row.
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
    """Rows of the best design of each of the ``count`` best niches (clearing with one
    design per niche, :func:`clearing`), best first."""
    order, cleared = clearing(U, F, CV, xl, xu, radius, 1)
    return order[~cleared[order]][:count]


class _VectorIsland:
    """The same GA as pymoo's, on plain arrays: binary tournament on fitness, SBX and
    polynomial mutation (pymoo's ``cross_sbx`` and ``mut_pm`` kernels), the snapping
    repair, duplicate elimination, and (mu + lambda) survival of the fittest.

    It exists because pymoo's object-per-individual bookkeeping costs ~10 ms per
    generation, more than evaluating the population; see BENCHMARKS.md.
    """

    def __init__(self, enc: Encoding, opt: Optimizer, pop_size: int, seed: int) -> None:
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
        return self.enc.encode(self.enc.decode(U))

    def _offspring(self, n_off: int) -> np.ndarray:
        rng, n_mat = self.rng, (n_off + 1) // 2
        a, b = rng.integers(0, len(self.U), (2, 2 * n_mat))
        tie = rng.random(a.size) < 0.5
        if self.opt.niche_radius > 0:
            # The population is in clearing order (kept designs first, best first): the
            # earlier of the two wins, a cleared design only against a worse cleared one.
            win = np.minimum(a, b)
        else:
            fa, fb, ca, cb = self.F[a], self.F[b], self.CV[a], self.CV[b]
            win = np.where(constraint_better(fa, ca, fb, cb), a,
                           np.where(constraint_better(fb, cb, fa, ca), b, np.where(tie, a, b)))
        parents = self.U[win].reshape(2, n_mat, -1)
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
        if self.U is None:
            U = self._snap(self.rng.uniform(self.xl, self.xu, (self.n, self.xl.size)))
            self._asked = _unique_new(U, np.empty((0, U.shape[1])))
            return self._asked
        found = np.empty((0, self.U.shape[1]))
        for _ in range(20):  # as pymoo: mate again until the offspring are new designs
            # Ask for twice what is missing: snapping to integers makes duplicates common.
            cand = self._offspring(2 * (self.n - len(found)))
            found = np.concatenate([found, _unique_new(cand, np.concatenate([self.U, found]))])
            if len(found) >= self.n:
                break
        self._asked = found[: self.n]
        return self._asked

    def _order(self, U: np.ndarray, F: np.ndarray, CV: np.ndarray) -> np.ndarray:
        """Survival order: Deb's rule, or clearing with niching (the population is then kept
        in this order, which the tournament relies on)."""
        if self.opt.niche_radius > 0:
            return clearing(U, F, CV, self.xl, self.xu, self.opt.niche_radius,
                            self.opt.niche_capacity)[0]
        return constraint_order(F, CV)

    def tell(self, F: np.ndarray, CV: np.ndarray | None = None) -> None:
        CV = np.zeros(len(F)) if CV is None else np.asarray(CV, float)
        if self.U is None:
            U, Fall, CVall = self._asked, np.asarray(F, float), CV
            if self.opt.niche_radius == 0:  # the first population as evaluated
                self.U, self.F, self.CV = U, Fall, CVall
                return
        else:
            U = np.concatenate([self.U, self._asked])
            Fall, CVall = np.concatenate([self.F, F]), np.concatenate([self.CV, CV])
        keep = self._order(U, Fall, CVall)[: self.n]
        self.U, self.F, self.CV = U[keep], Fall[keep], CVall[keep]

    def replace_worst(self, U: np.ndarray, F: np.ndarray, CV: np.ndarray | None = None) -> None:
        CV = np.zeros(len(F)) if CV is None else CV
        keep = self._order(self.U, self.F, self.CV)[: len(self.F) - len(U)]
        self.U = np.concatenate([self.U[keep], U])
        self.F = np.concatenate([self.F[keep], F])
        self.CV = np.concatenate([self.CV[keep], CV])
        if self.opt.niche_radius > 0:  # migrants take their place in the clearing order
            order = self._order(self.U, self.F, self.CV)
            self.U, self.F, self.CV = self.U[order], self.F[order], self.CV[order]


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


# Second word of the orthogonal search's seed sequence: its stream is the seed's own, apart
# from the GA's (SeedSequence(seed)) and its restarts' (SeedSequence([seed, k]), k >= 1).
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


def _other_niches(r: dict, enc: Encoding, opt: Optimizer) -> list[tuple[np.ndarray, float, float]]:
    """The best design of each further niche of a seed's final population (at most
    ``niche_polish - 1``, each at least ``niche_radius`` from the seed's best and from each
    other), as ``(x, f, cv)``, best first."""
    U = np.concatenate([enc.encode(r["x"])[None, :]] + [isl.U for isl in r["islands"]])
    F = np.concatenate([[r["f"]]] + [isl.F for isl in r["islands"]])
    CV = np.concatenate([[r["cv"]]] + [isl.CV for isl in r["islands"]])
    F = np.where(np.arange(len(F)) == 0, -np.inf, F)  # the seed's best heads the first niche
    rows = niche_leaders(U, F, np.where(np.arange(len(F)) == 0, 0.0, CV), enc.xl, enc.xu,
                         opt.niche_radius, opt.niche_polish)
    return [(enc.decode(U[i]), float(F[i]), float(CV[i])) for i in rows if i != 0]


def run_ga(objective: Callable[[np.ndarray], np.ndarray], lower, upper, integer, opt: Optimizer,
           seeds: list[int] | None = None, *, on_generation: Callable[[int, int], None] | None = None,
           on_seed_done: Callable[[SeedResult], None] | None = None,
           budgets: list[tuple[int, int]] | None = None, patience: int = 0) -> list[SeedResult]:
    """Minimise ``objective`` over integer designs, for several seeds in lockstep.

    Parameters
    ----------
    objective : callable
        ``(B, n_var) designs -> (B,)`` values, or ``-> (f (B,), G (B, m))`` with
        constraints ``G <= 0`` (handled by Deb's rule, see the module docstring); called
        once per generation for all seeds.
    lower, upper : array_like
        Bounds of each variable (inclusive).
    integer : array_like of bool
        Which variables are integers.
    opt : Optimizer
        GA settings (``seeds`` used unless ``seeds`` is given).
    on_generation : callable, optional
        ``(seeds_running, generation)`` after each generation, for progress display.
    on_seed_done : callable, optional
        Called with each seed's result as soon as that seed stops (to save it at once).
    budgets : list of (int, int), optional
        Per seed (in ``seeds`` order), its ``(max_generations, polish)`` in place of ``opt``'s.
    patience : int
        Passed to the polish (:func:`orthogonal_search` or :func:`cma_search`): it stops
        after this many evaluations without improvement (0: it spends its budget).

    Returns
    -------
    list of SeedResult, in seed order. A seed's result depends on its seed alone, not on
    which other seeds run beside it.
    """
    enc = Encoding(np.asarray(lower, float), np.asarray(upper, float), np.asarray(integer, bool),
                   opt.encoding == "log")
    seeds = list(opt.seeds if seeds is None else seeds)
    per_island = opt.population // opt.islands
    island_cls = ENGINES[opt.engine]
    if budgets is None:
        budgets = [(opt.max_generations, opt.polish)] * len(seeds)
    if len(budgets) != len(seeds):
        raise ValueError(f"{len(budgets)} budgets for {len(seeds)} seeds")
    runs = []
    for s, (max_gen, pol) in zip(seeds, budgets, strict=True):
        # Island streams derive from the seed alone, so a seed's result does not depend
        # on the other seeds in the batch.
        streams = np.random.SeedSequence(s).generate_state(opt.islands)
        runs.append({
            "seed": s, "islands": [island_cls(enc, opt, per_island, int(st)) for st in streams],
            "best": [], "hist": [], "n_eval": 0, "stop": None, "t0": time.perf_counter(),
            "x": None, "f": np.inf, "cv": np.inf, "seconds": 0.0, "n_pen": 0, "local": [], "restarts": 0,
            "max_gen": int(max_gen), "polish": int(pol),
        })
    gen = 0
    while any(r["stop"] is None for r in runs):
        gen += 1
        active = [r for r in runs if r["stop"] is None]
        asked = [(r, isl, isl.ask()) for r in active for isl in r["islands"]]
        U = np.concatenate([u for _, _, u in asked])
        F, CV = _split(objective(enc.decode(U)), len(U))
        bad = F == PENALTY
        start = 0
        for r, isl, u in asked:
            isl.tell(F[start:start + len(u)], CV[start:start + len(u)])
            r["n_pen"] += int(bad[start:start + len(u)].sum())
            start += len(u)
            r["n_eval"] += len(u)
        for r in active:
            if opt.islands > 1 and gen % opt.migration_interval == 0:
                _migrate(r["islands"], opt.migration_fraction)
            fs = np.concatenate([isl.F for isl in r["islands"]])
            cvs = np.concatenate([isl.CV for isl in r["islands"]])
            i_best = int(constraint_order(fs, cvs)[0])
            if constraint_better(fs[i_best], cvs[i_best], r["f"], r["cv"]) or r["x"] is None:
                r["f"], r["cv"] = float(fs[i_best]), float(cvs[i_best])
                r["x"] = enc.decode(np.concatenate([isl.U for isl in r["islands"]])[i_best])
            r["best"].append(r["f"])
            finite = fs[np.isfinite(fs)]
            r["hist"].append((gen, r["f"], float(finite.mean()) if finite.size else float("nan")))
            # The stall test watches the current population's own best (elitist, so
            # monotone), which restarts reset; the result is the best over all of them.
            # (An infeasible best counts as inf: no stall until the seed is feasible.)
            r["local"].append(float(fs[i_best]) if cvs[i_best] == 0 else np.inf)
            r["stop"] = stop_reason(r["local"], r["max_gen"], opt.stall_generations,
                                    opt.function_tolerance)
            if len(r["best"]) >= r["max_gen"]:
                r["stop"] = "max_generations"
            elif r["stop"] == "stall" and opt.restart_on_stall:
                r["restarts"] += 1
                r["local"], r["stop"] = [], None
                streams = np.random.SeedSequence([r["seed"], r["restarts"]]).generate_state(opt.islands)
                r["islands"] = [island_cls(enc, opt, per_island, int(st)) for st in streams]
            if r["stop"] and r["polish"] and opt.polish_method in ("orthogonal", "cma"):
                rng = np.random.default_rng(np.random.SeedSequence([r["seed"], POLISH_STREAM]))

                def tick(gen: int = gen) -> None:
                    if on_generation:  # progress (and a parent-death check) during the polish
                        on_generation(sum(q["stop"] is None for q in runs), gen)

                search = orthogonal_search if opt.polish_method == "orthogonal" else \
                    partial(cma_search, share=opt.cma_share)
                starts = [(r["x"], r["f"], r["cv"])]
                if opt.niche_radius > 0 and opt.niche_polish > 1:
                    starts += _other_niches(r, enc, opt)
                probe = min(int(r["polish"] * opt.niche_probe), r["polish"] // len(starts)) \
                    if len(starts) > 1 else 0
                if probe:  # a probe each, then the best probed one goes on with the rest
                    shares = [probe] * len(starts)
                else:  # equal shares
                    shares = [r["polish"] // len(starts)] * len(starts)
                    shares[0] += r["polish"] - sum(shares)
                used, pen, best = 0, 0, None
                for k, ((x0, f0, cv0), share) in enumerate(zip(starts, shares, strict=True)):
                    if k:  # each further niche's polish has its own stream of the seed
                        rng_k = np.random.default_rng(np.random.SeedSequence([r["seed"], POLISH_STREAM, k]))
                    else:
                        rng_k = rng
                    x, f, u, p, cv = search(objective, enc, x0, f0, share, rng_k, cv0,
                                            on_iteration=tick, patience=patience)
                    used, pen = used + u, pen + p
                    if best is None or constraint_better(f, cv, best[1], best[2]):
                        best = (x, f, cv, rng_k)
                x, f, cv, rng_k = best
                if probe and r["polish"] - used > 0:
                    x, f, u, p, cv = search(objective, enc, x, f, r["polish"] - used, rng_k, cv,
                                            on_iteration=tick, patience=patience)
                    used, pen = used + u, pen + p
                r["x"], r["f"], r["cv"], r["n_eval"] = x, f, cv, r["n_eval"] + used
                r["n_pen"] += pen
                r["hist"].append((gen + 1, r["f"], float("nan")))  # the polish, as one more row
            elif r["stop"] and r["polish"]:
                X, f, used, pen, cv = polish(objective, enc, r["x"][None, :], np.array([r["f"]]),
                                             r["polish"], cv0=np.array([r["cv"]]))
                r["x"], r["f"], r["cv"], r["n_eval"] = X[0], float(f[0]), float(cv[0]), r["n_eval"] + used
                r["n_pen"] += int(pen[0])
                r["hist"].append((gen + 1, r["f"], float("nan")))  # the polish, as one more row
            if r["stop"]:
                r["seconds"] = time.perf_counter() - r["t0"]
                r["result"] = SeedResult(r["seed"], r["x"], r["f"], len(r["best"]), r["n_eval"],
                                         r["stop"], r["hist"], r["seconds"], r["n_pen"],
                                         r["restarts"], r["cv"])
                if on_seed_done:
                    on_seed_done(r["result"])
        if on_generation:
            on_generation(sum(r["stop"] is None for r in runs), gen)
    return [r["result"] for r in runs]
