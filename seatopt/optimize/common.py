"""What every optimiser shares: the integer genome, Deb's rule, the search space, results.

And the events an algorithm reports (:func:`seatopt.optimize.api.minimize` runs them).

Encoding: ``log`` searches ``u = ln(x)`` (variables span two decades, so a step means the
same relative change everywhere); ``linear`` searches ``x``. In both, a repair snaps every
genome to the integer design it stands for, so a population holds exact integers.

Constraints (an objective returning ``(f, G)``, ``G <= 0`` feasible) are compared by Deb's
rule (:func:`constraint_order`, :func:`constraint_better`): a feasible design beats an
infeasible one, two infeasible designs compare by their total violation
``cv = sum(max(G, 0))``, two feasible ones by objective. The objective is never penalised.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, overload

import numpy as np
from pymoo.core.repair import Repair


@dataclass
class Encoding:
    """Maps designs to genomes and back.

    Designs are integers within the inclusive bounds ``lower``, ``upper``, in each
    variable's SI unit (N/m, N s/m); genomes are ``ln(x)`` when ``log``, else ``x``.
    """

    lower: np.ndarray
    upper: np.ndarray
    integer: np.ndarray
    log: bool

    @property
    def xl(self) -> np.ndarray:
        """The genome's lower bounds."""
        return np.log(self.lower) if self.log else self.lower.astype(float)

    @property
    def xu(self) -> np.ndarray:
        """The genome's upper bounds."""
        return np.log(self.upper) if self.log else self.upper.astype(float)

    def decode(self, U: np.ndarray) -> np.ndarray:
        """Designs of genomes ``U``: integer variables rounded, all clipped to the bounds."""
        X = np.exp(U) if self.log else np.array(U, float)
        X = np.where(self.integer, np.round(X), X)
        return np.clip(X, self.lower, self.upper)

    def encode(self, X: np.ndarray) -> np.ndarray:
        """Genomes of designs ``X``."""
        return np.log(X) if self.log else np.asarray(X, float)


class Snap(Repair):
    """Rounding repair in the encoded space: genome -> nearest integer design -> genome."""

    def __init__(self, enc: Encoding) -> None:
        super().__init__()
        self.enc = enc

    def _do(self, problem, X, **kwargs):
        """Pymoo's repair hook: ``X`` (genomes) snapped."""
        return self.enc.encode(self.enc.decode(X))


# A design whose objective is not finite (e.g. a singular system) is given +inf: it loses
# every comparison whatever the objective's scale, and it is counted, never silent.
PENALTY = np.inf


def constraint_order(f: np.ndarray, cv: np.ndarray) -> np.ndarray:
    """Order designs best first under Deb's rule.

    Parameters
    ----------
    f : ndarray, shape (n,)
        Objective values.
    cv : ndarray, shape (n,)
        Total constraint violations (0 when feasible).

    Returns
    -------
    ndarray of int, shape (n,)
        Indices by violation, then by objective; stable (ties keep their order).
    """
    return np.lexsort((f, cv))


@overload
def constraint_better(fa: float, cva: float, fb: float, cvb: float) -> bool: ...
@overload
def constraint_better(fa: np.ndarray, cva: np.ndarray, fb: np.ndarray, cvb: np.ndarray) -> np.ndarray: ...
def constraint_better(fa: Any, cva: Any, fb: Any, cvb: Any) -> Any:
    """Tell whether design a beats design b under Deb's rule (elementwise for arrays)."""
    return (cva < cvb) | ((cva == cvb) & (fa < fb))


def split(out: Any, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Split an objective's return value, ``f`` or ``(f, G)``, into ``(f, cv)`` of ``n`` designs.

    A design with a non-finite objective or constraint gets ``f = cv = PENALTY``.

    Parameters
    ----------
    out : ndarray or tuple of ndarray
        ``f`` (n,), or ``(f (n,), G (n, m))`` with constraints ``G <= 0``.
    n : int
        The number of designs.

    Returns
    -------
    f, cv : ndarray, shape (n,)
        The objective values and total violations ``sum(max(G, 0))``.
    """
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


@dataclass(frozen=True)
class SearchSpace:
    """What a scalar optimiser sees: an objective over bounded designs.

    ``objective`` maps ``(B, n)`` designs to ``(B,)`` values, or to ``(f (B,), G (B, m))``
    with constraints ``G <= 0``, over designs within the inclusive bounds ``lower``,
    ``upper`` (which variables are ``integer``).
    """

    objective: Callable[[np.ndarray], Any]
    lower: np.ndarray
    upper: np.ndarray
    integer: np.ndarray

    @classmethod
    def of(cls, problem: Any) -> SearchSpace:
        """Return the space of a design problem (its experiment's bounds), or ``problem`` itself."""
        if isinstance(problem, SearchSpace):
            return problem
        return cls(problem, problem.exp.lower, problem.exp.upper, problem.exp.integer)


@dataclass
class SeedResult:
    """The outcome of one seed of a scalar optimiser."""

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


@dataclass(frozen=True)
class Callbacks:
    """The events an algorithm reports.

    ``on_generation(seeds_running, generation)`` after each generation and during a long
    polish (progress; a pool worker whose parent died finds out there);
    ``on_seed_done(result)`` as soon as a seed stops (to save it at once).
    """

    on_generation: Callable[[int, int], None] | None = None
    on_seed_done: Callable[[Any], None] | None = None

    def generation(self, running: int, gen: int) -> None:
        """Report a generation (nothing without ``on_generation``)."""
        if self.on_generation:
            self.on_generation(running, gen)

    def seed_done(self, result: Any) -> None:
        """Report a finished seed (nothing without ``on_seed_done``)."""
        if self.on_seed_done:
            self.on_seed_done(result)
