"""The final local searches from a design (polishers), one signature.

They are registered by name in :data:`seatopt.config.registry.POLISHERS`.

Every polisher is ``search(objective, enc, x0, f0, budget, rng, cv0=0.0, *, on_iteration=None,
patience=0, **options) -> Polished``: from the design ``x0`` (value ``f0``, violation
``cv0``) it spends at most ``budget`` evaluations of ``objective`` (``(B, n) -> (B,)`` or
``(f, G)``, compared by Deb's rule), draws random numbers from ``rng`` alone, calls
``on_iteration()`` after each batch, stops where it applies after ``patience`` evaluations
without improvement (0: never), and returns the best design found. ``compass``
(:func:`compass_search`), ``orthogonal`` (:func:`orthogonal_search`, random orthonormal bases
on the integer lattice) or ``cma`` (:func:`cma_search`: CMA-ES on the continuous relaxation,
then the orthogonal search from the free variables; it follows narrow valleys across small
integer variables, where the lattice is coarse, that trap integer searches).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any, NamedTuple

import numpy as np

from seatopt.optimize.common import PENALTY, Encoding, constraint_better, constraint_order, split


class Polished(NamedTuple):
    """A polisher's result.

    The best design, its value, the evaluations used, how many of them were not finite,
    and the design's total constraint violation.
    """

    x: np.ndarray
    f: float
    n_eval: int
    n_penalised: int
    cv: float


def _evaluate(objective: Callable, X: np.ndarray,
              on_iteration: Callable[[], None] | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Evaluate designs ``X`` in one call, then report the iteration.

    Returns their values and violations, their order by Deb's rule (best first) and how
    many of them are not finite.
    """
    f, cv = split(objective(X), len(X))
    if on_iteration:
        on_iteration()
    return f, cv, constraint_order(f, cv), int((f == PENALTY).sum())


# The compass search's first step, as a share of each variable's encoded span.
COMPASS_STEP = 0.25


def compass_search(objective: Callable, enc: Encoding, x0: np.ndarray, f0: float, budget: int,
                   rng: np.random.Generator | None = None, cv0: float = 0.0, *,
                   on_iteration: Callable[[], None] | None = None, patience: int = 0,
                   step: float = COMPASS_STEP, scale: str = "span", min_step: float = 0.0,
                   rtol: float = 0.0) -> Polished:
    """Integer compass search from one design (``rng`` and ``patience`` do not apply).

    Each iteration evaluates the neighbours one step up and down each variable in one
    call, moves to the best of them if it beats the current design by Deb's rule (by more
    than ``rtol`` of its value), else halves the step. It stops when the step no longer
    reaches a new design or falls below ``min_step``, or when the next iteration could
    exceed ``budget`` (each reserves ``2 n`` evaluations).

    Parameters
    ----------
    step : float
        The first step.
    scale : {"span", "value"}
        ``"span"``: a step is that share of each variable's encoded span, snapped to
        integers (the GA's polish; a step below 1e-9 of the smallest span ends it).
        ``"value"``: that share of the variable's value in its own units, at least one
        unit, clipped to the bounds; neighbours that do not move are not evaluated (the
        replay's search from a published optimum).
    min_step, rtol : float
        The smallest step tried; the relative improvement a move needs (0: any).
    """
    x, f, cv = np.array(x0, float), float(f0), float(cv0)
    signs = np.concatenate([np.eye(x.size), -np.eye(x.size)])
    used, n_pen = 0, 0
    while step > 0 and step >= min_step and used + 2 * x.size <= budget:
        if scale == "span":
            cand = enc.decode(enc.encode(x)[None, :] + step * (enc.xu - enc.xl) * signs)
        else:
            cand = np.clip(x + signs * np.maximum(1.0, np.round(step * x)), enc.lower, enc.upper)
            if not (cand := cand[np.any(cand != x, axis=1)]).size:
                break
        fc, cvc, order, bad = _evaluate(objective, cand, on_iteration)
        used, n_pen, j = used + len(cand), n_pen + bad, int(order[0])
        if constraint_better(fc[j], cvc[j], f * (1 - rtol), cv):
            x, f, cv = cand[j], float(fc[j]), float(cvc[j])
        else:  # halve the step, or stop when it no longer reaches anything
            step = step / 2 if np.any(cand != x[None, :]) else 0.0
        if scale == "span" and step * (enc.xu - enc.xl).min() < 1e-9:
            step = 0.0
    return Polished(x, f, used, n_pen, cv)


# The orthogonal pattern search's first step, as a share of each variable's encoded span
# (its value after a reset too); a step below STEP_FLOOR of the span counts as converged.
ORTHO_STEP = 0.05
STEP_FLOOR = 1e-7


def orthogonal_search(objective: Callable, enc: Encoding, x0: np.ndarray, f0: float, budget: int,
                      rng: np.random.Generator, cv0: float = 0.0, *,
                      on_iteration: Callable[[], None] | None = None, patience: int = 0,
                      free_first: bool = False) -> Polished:
    """Integer pattern search along random orthonormal bases, from one design.

    Each iteration draws a random orthonormal basis ``Q`` of the encoded space and
    evaluates the ``2 n`` designs ``u +- step * span * q_j`` (snapped to integers) in one
    call. It moves to the best of them if it beats the current design (Deb's rule) and
    doubles the step, else halves it. Random directions find descent where the compass
    directions of :func:`compass_search` all fail: at a kink of a max objective (two band
    peaks of equal height) the descent cone rarely contains a coordinate axis. When the
    step no longer reaches a new integer, or falls below ``STEP_FLOOR`` of the span, it
    restarts at ``ORTHO_STEP`` from the best design; it stops when the next iteration would
    exceed ``budget`` evaluations, or, with ``patience > 0``, once ``patience`` evaluations
    in a row have not improved the design.

    Parameters
    ----------
    free_first : bool
        Draw each basis in the subspace of the variables not at a bound (``2 m`` designs
        for ``m`` free variables; the variables at a bound stay there), and only when that
        fails, the full space at the same step before halving it. Optima mostly sit at
        several bounds: the free subspace has fewer dimensions, so a random basis is more
        likely to hold a descent direction, and each iteration costs less.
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
        fc, cvc, order, bad = _evaluate(objective, cand, on_iteration)
        used, n_pen, j = used + 2 * m, n_pen + bad, int(order[0])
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
    return Polished(x, f, used, n_pen, cv)


# CMA-ES's first step size, as a share of each variable's encoded span (the search runs on
# the span scaled to [0, 1]), and its population per iteration.
CMA_SIGMA = 0.05
CMA_POPSIZE = 16


def cma_search(objective: Callable, enc: Encoding, x0: np.ndarray, f0: float, budget: int,
               rng: np.random.Generator, cv0: float = 0.0, *,
               on_iteration: Callable[[], None] | None = None, patience: int = 0,
               share: float = 0.7) -> Polished:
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

    ``patience`` ends either phase early. The random numbers come from ``rng`` alone, and
    numpy's global random state, which ``cma`` may use, is seeded from it and restored.
    """
    import cma  # here: only this polish needs it, and its import costs about 1 s

    x0 = np.array(x0, float)
    span = enc.xu - enc.xl
    relax = Encoding(enc.lower, enc.upper, np.zeros(x0.size, bool), enc.log)
    # cma's own bound handling (linear inside, quadratic near a bound, periodic outside),
    # applied to all of an iteration's coordinates at once: every bound is [0, 1] here
    box = cma.transformations.BoxConstraintsLinQuadTransformation([[0.0, 1.0]])
    best = (x0, float(f0), float(cv0))
    cma_budget = int(share * budget)
    used, n_pen, improved = 0, 0, 0
    if x0.size > 1 and cma_budget >= CMA_POPSIZE:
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
                X = relax.decode(enc.xl + np.clip(box(Z.ravel()).reshape(Z.shape), 0.0, 1.0) * span)
                fz, cvz, order, bad = _evaluate(objective, X, on_iteration)
                used, n_pen = used + len(X), n_pen + bad
                rank = np.empty(len(X))
                rank[order] = np.arange(len(X))
                es.tell(list(Z), list(rank))
                j = int(order[0])
                if constraint_better(fz[j], cvz[j], best[1], best[2]):
                    best, improved = (X[j], float(fz[j]), float(cvz[j])), used
        finally:
            np.random.set_state(state)  # noqa: NPY002
    x, f, cv = np.array(x0, float), float(f0), float(cv0)
    if improved:  # CMA-ES found a relaxed design better than the start: rounded, does it still?
        xi = enc.decode(enc.encode(best[0])[None, :])
        fi, cvi, _, bad = _evaluate(objective, xi, None)
        used, n_pen = used + 1, n_pen + bad
        if constraint_better(fi[0], cvi[0], f, cv):
            x, f, cv = xi[0], float(fi[0]), float(cvi[0])
    x, f, u, p, cv = orthogonal_search(objective, enc, x, f, budget - used, rng, cv,
                                       on_iteration=on_iteration, patience=patience, free_first=True)
    return Polished(x, f, used + u, n_pen + p, cv)


@dataclass(frozen=True)
class Polisher:
    """A registered polisher.

    Its ``search`` (the signature of the module docstring), the fields of the config's
    ``polish`` block it takes as ``options``, and whether the GA's niching may share its
    budget between several niches' best designs (``multistart``: for searches that spend
    what they get; a compass search stops once its step reaches nothing).
    """

    search: Callable[..., Polished]
    options: tuple[str, ...] = ()
    multistart: bool = True

    def bind(self, spec: Any) -> Callable[..., Polished]:
        """Bind the search's options from ``spec`` (a config's ``polish`` block)."""
        return partial(self.search, **{k: getattr(spec, k) for k in self.options})


# The built-ins, listed by name in seatopt.config.registry.POLISHERS.
COMPASS = Polisher(compass_search, multistart=False)
ORTHOGONAL = Polisher(orthogonal_search)
CMA = Polisher(cma_search, ("share",))
