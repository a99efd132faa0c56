"""What an optimum presses against, and whether other designs are as good.

Three findings about a table of optima (one row per seed, as ``optima.parquet``):

* **Active bounds** (:func:`bound_flags`): per variable and optimum, ``"lower"``,
  ``"upper"`` or ``""``. A variable is at a bound when it equals it or when its distance
  to it, in the optimiser's encoding (``log``: ``ln x``; ``linear``: ``x``), is at most
  :data:`BOUND_RTOL` (0.1%) of the variable's span in that encoding; in the log encoding
  and a 100-fold span that is within a factor 1.0046 of the bound. The same rule holds for
  integer variables: ``k2v = 15163`` against its lower bound 15162 presses on it as much as
  15162 does (a factor 1.00007), while ``c1v = 11`` against 10 does not (a factor 1.1).
* **Active constraints** (:func:`constraint_margins`): a constraint ``value <= max`` (or
  ``>= min``) is active when its margin ``max - value`` (``value - min``) is at most
  :data:`CONSTRAINT_RTOL` (0.1%) of ``|limit|`` (a violated constraint, negative margin,
  is active too).
* **Flat optima** (:func:`flat_variables`): among the seeds whose objective lies within
  :data:`FLAT_OBJECTIVE_RTOL` (0.1%) of the best (feasible seeds only, when the table has
  ``feasible``), a variable is *flat* when the seeds' values spread over at least
  :data:`FLAT_SPREAD` (0.1) of its span in the log encoding: ``(ln max - ln min) /
  (ln upper - ln lower)``. The log encoding is the GA's (``encoding: log``), in which a
  step means the same relative change anywhere in the range. Why 0.1: the study's bounds
  span 100-fold (the paper's Table 5), where 0.1 of the log span is a factor of
  ``100**0.1 = 1.58`` between two designs, a different part and five times the +-10%
  manufacturing tolerance, yet objectives within 0.1%. It is also well above the
  resolution of the integer variables: one integer step at 10 (``c1v``'s lower bound in
  the comfort cell) is ``ln(11/10) = 0.095``, 0.02 of a 100-fold log span.

:func:`diagnose` returns a :class:`Diagnostics` summary of the three, with its text lines.
Functions take plain values (a DataFrame, a :class:`VariableSpace`, limits), not a run.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from seatopt.errors import ConfigError

BOUND_RTOL = 1e-3  # continuous variable at a bound: within 0.1% of its encoded span
CONSTRAINT_RTOL = 1e-3  # constraint active: margin within 0.1% of |limit|
FLAT_OBJECTIVE_RTOL = 1e-3  # seeds "as good": objective within 0.1% of the best
FLAT_SPREAD = 0.1  # flat: values spread over >= 0.1 of the log span


@dataclass(frozen=True)
class VariableSpace:
    """The design variables: names, bounds [SI units], integrality, encoding, units.

    Attributes
    ----------
    names : tuple of str
    lower, upper : ndarray
        Bounds [SI units of each variable].
    integer : ndarray of bool
    encoding : {"log", "linear"}
        The optimiser's encoding (used for the distance to a continuous bound).
    units : dict
        Unit per variable (for text), e.g. ``{"k1v": "N/m"}``.
    """

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    integer: np.ndarray
    encoding: str = "log"
    units: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        """Check that ``lower``, ``upper`` and ``integer`` have one entry per variable."""
        n = len(self.names)
        for what in ("lower", "upper", "integer"):
            if np.shape(getattr(self, what)) != (n,):
                raise ValueError(f"{what} must have one entry per variable ({n})")

    @classmethod
    def of(cls, exp: Any, units: Mapping[str, str] | None = None) -> VariableSpace:
        """Build the space of a resolved experiment.

        Anything with ``names``, ``lower``, ``upper``, ``integer`` and
        ``config.optimizer.encoding`` serves.
        """
        return cls(tuple(exp.names), np.asarray(exp.lower, float), np.asarray(exp.upper, float),
                   np.asarray(exp.integer, bool), str(exp.config.optimizer.encoding), dict(units or {}))

    def unit(self, name: str) -> str:
        """Return the unit of variable ``name`` ("" when none is known)."""
        return self.units.get(name, "")


def _encode(x: np.ndarray, log: bool) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log(x) if log else x


def bound_flags(X: np.ndarray, space: VariableSpace, *, rtol: float = BOUND_RTOL) -> np.ndarray:
    """Per optimum and variable, ``"lower"``, ``"upper"`` or ``""``.

    Parameters
    ----------
    X : ndarray (n, n_var)
        Designs [SI units], columns in ``space.names`` order.
    space : VariableSpace
    rtol : float
        The largest distance to a bound, as a fraction of the span in the encoding
        (default 0.1%); a value equal to its bound is at it whatever the tolerance.

    Returns
    -------
    ndarray of str (n, n_var)
    """
    X = np.atleast_2d(np.asarray(X, float))
    lo, hi = space.lower[None, :], space.upper[None, :]
    log = space.encoding == "log" and bool(np.all(space.lower > 0))
    e, elo, ehi = (_encode(v, log) for v in (X, lo, hi))
    tol = rtol * (ehi - elo)
    at_lo = (X == lo) | (np.abs(e - elo) <= tol)
    at_hi = (X == hi) | (np.abs(e - ehi) <= tol)
    out = np.full(X.shape, "", dtype=object)
    out[at_lo] = "lower"
    out[at_hi & ~at_lo] = "upper"
    return out


def bound_columns(optima: pd.DataFrame, space: VariableSpace, *, rtol: float = BOUND_RTOL) -> pd.DataFrame:
    """Flag, per optimum, the variables at a bound in ``<var>_at_bound`` columns.

    The values are ``"lower"``, ``"upper"`` or ``""``; the index is that of ``optima``.
    """
    flags = bound_flags(optima[list(space.names)].to_numpy(float), space, rtol=rtol)
    return pd.DataFrame({f"{n}_at_bound": flags[:, j] for j, n in enumerate(space.names)},
                        index=optima.index)


def best_position(optima: pd.DataFrame, objective: str = "objective") -> int:
    """Return the position of the best row.

    Feasible rows come first (when ``feasible`` is a column), then the lowest objective,
    then the lowest seed (then the first row).

    Raises
    ------
    ConfigError
        The table has no rows (a tampered ``optima.parquet``): there is no best.
    """
    if optima.empty:
        raise ConfigError("the table of optima has no rows: there is no optimum to choose",
                          field="optima.parquet", expected="one row per seed, as seatopt wrote it")
    i = np.arange(len(optima))  # row positions
    feasible = optima["feasible"].astype(bool).to_numpy() if "feasible" in optima else np.ones(i.size, bool)
    seed = optima["seed"].to_numpy() if "seed" in optima else i
    return int(np.lexsort((i, seed, optima[objective].to_numpy(float), ~feasible))[0])  # last key first


@dataclass(frozen=True)
class ConstraintMargin:
    """A constraint at a design.

    Attributes
    ----------
    name : str
    kind : {"max", "min"}
    limit, value, margin : float
        [unit of the constraint]; ``margin = limit - value`` (max) or ``value - limit``
        (min), negative when violated.
    active : bool
        ``margin <= rtol * |limit|``.
    unit : str
    """

    name: str
    kind: str
    limit: float
    value: float
    margin: float
    active: bool
    unit: str = ""


def constraint_margins(values: Mapping[str, float], limits: Mapping[str, tuple[str, float]], *,
                       units: Mapping[str, str] | None = None,
                       rtol: float = CONSTRAINT_RTOL) -> list[ConstraintMargin]:
    """Margins of the constraints at one design.

    Parameters
    ----------
    values : mapping
        Constraint name -> its value at the design [its unit].
    limits : mapping
        Constraint name -> ``("max" | "min", limit)``.
    units : mapping, optional
    rtol : float
        Active when the margin is at most ``rtol * |limit|`` (default 0.1%).

    Returns
    -------
    list of ConstraintMargin
    """
    out = []
    for name, (kind, lim) in limits.items():
        v = float(values[name])
        margin = lim - v if kind == "max" else v - lim
        out.append(ConstraintMargin(name, kind, float(lim), v, float(margin),
                                    bool(margin <= rtol * abs(lim)), (units or {}).get(name, "")))
    return out


@dataclass(frozen=True)
class FlatVariable:
    """A variable in which the optimum is flat.

    Attributes
    ----------
    name : str
    low, high : float
        Smallest and largest value among the near-best seeds [unit].
    spread : float
        ``(ln high - ln low) / (ln upper - ln lower)``: the spread in units of the log span.
    seeds : tuple of int
        The near-best seeds.
    objectives : tuple of float
        Their objective values.
    unit : str
    """

    name: str
    low: float
    high: float
    spread: float
    seeds: tuple[int, ...]
    objectives: tuple[float, ...]
    unit: str = ""

    @property
    def ratio(self) -> float:
        """``high / low``."""
        return self.high / self.low if self.low > 0 else float("inf")


def near_best(optima: pd.DataFrame, *, objective: str = "objective",
              rtol: float = FLAT_OBJECTIVE_RTOL) -> pd.DataFrame:
    """Select the rows whose objective lies within ``rtol`` of the best.

    That is ``y <= best + rtol |best|``, among the feasible rows when the table has
    ``feasible`` and any row is feasible.
    """
    rows = optima
    if "feasible" in optima and optima["feasible"].astype(bool).any():
        rows = optima[optima["feasible"].astype(bool)]
    y = rows[objective].to_numpy(float)
    finite = np.isfinite(y)
    if not finite.any():
        return rows.iloc[:0]
    best = y[finite].min()
    return rows[finite & (y <= best + rtol * abs(best))]


def log_spread(values: np.ndarray, lower: float, upper: float) -> float:
    """Return ``(ln max - ln min) / (ln upper - ln lower)`` of positive ``values``.

    NaN when a value or a bound is not positive.
    """
    v = np.asarray(values, float)
    if v.size == 0 or np.any(v <= 0) or lower <= 0 or upper <= lower:
        return float("nan")
    return float((np.log(v.max()) - np.log(v.min())) / (np.log(upper) - np.log(lower)))


def flat_variables(optima: pd.DataFrame, space: VariableSpace, *, objective: str = "objective",
                   rtol: float = FLAT_OBJECTIVE_RTOL, threshold: float = FLAT_SPREAD) -> list[FlatVariable]:
    """Find the variables in which the optimum is flat (see the module docstring).

    Parameters
    ----------
    optima : DataFrame
        One row per seed: ``seed``, ``objective`` (or ``objective``'s name), every variable,
        optionally ``feasible``.
    space : VariableSpace
    rtol : float
        Near-best: within ``rtol`` of the best objective (default 0.1%).
    threshold : float
        Flat: a spread of at least ``threshold`` of the log span (default 0.1).

    Returns
    -------
    list of FlatVariable
        In ``space.names`` order; empty with fewer than two near-best seeds.
    """
    rows = near_best(optima, objective=objective, rtol=rtol)
    if len(rows) < 2:
        return []
    seeds = tuple(int(s) for s in rows["seed"]) if "seed" in rows else tuple(range(len(rows)))
    ys = tuple(float(v) for v in rows[objective])
    out = []
    for j, n in enumerate(space.names):
        v = rows[n].to_numpy(float)
        s = log_spread(v, float(space.lower[j]), float(space.upper[j]))
        if np.isfinite(s) and s >= threshold:
            out.append(FlatVariable(n, float(v.min()), float(v.max()), s, seeds, ys, space.unit(n)))
    return out


@dataclass(frozen=True)
class Diagnostics:
    """What the optimum presses against and where it is flat.

    Attributes
    ----------
    best_seed : int
        The seed the bounds and constraints are reported for (:func:`best_position`).
    active_bounds : dict
        Variable -> ``"lower"``/``"upper"`` at the best seed's optimum.
    bound_counts : dict
        Variable -> how many seeds' optima sit on that same bound.
    n_seeds : int
    constraints : list of ConstraintMargin
        Every constraint at the best seed's optimum.
    flat : list of FlatVariable
    bounds : dict
        Variable -> (lower, upper) [unit], for the text.
    units : dict
    """

    best_seed: int
    active_bounds: dict[str, str]
    bound_counts: dict[str, int]
    n_seeds: int
    constraints: list[ConstraintMargin]
    flat: list[FlatVariable]
    bounds: dict[str, tuple[float, float]]
    units: dict[str, str]

    @property
    def active_constraints(self) -> list[ConstraintMargin]:
        """The constraints the best design presses against."""
        return [c for c in self.constraints if c.active]

    def lines(self, design: str | None = None, population: str = "seeds") -> list[str]:
        """Write the summary as plain-text lines (for a run summary or a report).

        Parameters
        ----------
        design : str, optional
            Names the design the bounds and constraints are of (default
            ``"best seed <n>"``).
        population : str
            What :attr:`bound_counts` counts (``"seeds"``, ``"front designs"``).

        Returns
        -------
        list of str
            One line per finding.
        """
        design = design or f"best seed {self.best_seed}"

        def u(name: str) -> str:
            unit = self.units.get(name, "")
            return f" {unit}" if unit and unit != "1" else ""

        parts = [f"{n} at its {side} bound {self.bounds[n][0 if side == 'lower' else 1]:.6g}{u(n)} "
                 f"({self.bound_counts[n]} of {self.n_seeds} {population})"
                 for n, side in self.active_bounds.items()]
        out = [f"active bounds ({design}): " + ("; ".join(parts) or "none")]
        if self.constraints:
            act = self.active_constraints
            if act:
                out.append("active constraints: " + "; ".join(
                    f"{c.name} = {c.value:.6g}{u(c.name)} at its {c.kind} {c.limit:.6g}{u(c.name)} "
                    f"(margin {c.margin:.3g}{u(c.name)})" for c in act))
            else:
                out.append("active constraints: none (" + "; ".join(
                    f"{c.name} margin {c.margin:.3g}{u(c.name)}" for c in self.constraints) + ")")
        for f in self.flat:
            ys = f"{min(f.objectives):.6g}–{max(f.objectives):.6g}"
            out.append(f"the optimum is flat in {f.name}: seeds {', '.join(map(str, f.seeds))} reach "
                       f"objectives within {FLAT_OBJECTIVE_RTOL:.1%} of the best ({ys}) with {f.name} "
                       f"from {f.low:.6g} to {f.high:.6g}{u(f.name)} ({f.ratio:.3g}-fold, "
                       f"{f.spread:.2f} of its log span)")
        return out


def diagnose(optima: pd.DataFrame, space: VariableSpace, *,
             limits: Mapping[str, tuple[str, float]] | None = None, units: Mapping[str, str] | None = None,
             objective: str = "objective", bound_rtol: float = BOUND_RTOL,
             constraint_rtol: float = CONSTRAINT_RTOL, flat_rtol: float = FLAT_OBJECTIVE_RTOL,
             flat_threshold: float = FLAT_SPREAD) -> Diagnostics:
    """Active bounds, active constraints and flat variables of a table of optima.

    Parameters
    ----------
    optima : DataFrame
        One row per seed: ``seed``, ``objective``, every variable, every constraint's
        value (when ``limits`` is given), optionally ``feasible``.
    space : VariableSpace
    limits : mapping, optional
        Constraint name -> ``("max" | "min", limit)``.
    units : mapping, optional
        Unit per variable and constraint (text only); defaults to ``space.units``.

    Returns
    -------
    Diagnostics
    """
    if optima.empty:
        raise ValueError("no optima to diagnose")
    units = {**space.units, **(units or {})}
    i = best_position(optima, objective)
    flags = bound_flags(optima[list(space.names)].to_numpy(float), space, rtol=bound_rtol)
    active = {n: flags[i, j] for j, n in enumerate(space.names) if flags[i, j]}
    counts = {n: int(np.sum(flags[:, space.names.index(n)] == side)) for n, side in active.items()}
    row = optima.iloc[i]
    margins = constraint_margins({n: row[n] for n in (limits or {})}, limits or {}, units=units,
                                 rtol=constraint_rtol)
    flat = flat_variables(optima, space, objective=objective, rtol=flat_rtol, threshold=flat_threshold)
    seed = int(row["seed"]) if "seed" in optima else i
    return Diagnostics(seed, active, counts, len(optima), margins, flat,
                       {n: (float(space.lower[j]), float(space.upper[j])) for j, n in enumerate(space.names)},
                       dict(units))
