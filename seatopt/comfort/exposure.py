"""ISO 2631-1 vibration total value and the daily exposure A(8) of Directive 2002/44/EC.

Also where the Annex C comfort scale applies.

Sources
-------
* **Vibration total value** (ISO 2631-1:1997, Eq. (10)):
  ``a_v = (k_x^2 a_wx^2 + k_y^2 a_wy^2 + k_z^2 a_wz^2)^(1/2)`` [m/s^2], the axes' frequency-
  weighted r.m.s. accelerations ``a_w`` times the multiplying factors ``k`` of the
  measuring point and purpose (:data:`FACTORS`).
* **Multiplying factors, seated person** (:data:`FACTORS`, each entry names its clause):

  - comfort, ISO 2631-1:1997 8.2.2 (seated persons): seat surface x, y, z: ``k = 1``
    (x, y weighted Wd, z weighted Wk); backrest x ``k = 0.80`` (Wc), y ``0.50`` (Wd),
    z ``0.40`` (Wd);
  - health, ISO 2631-1:1997 7.2.3: seat surface x ``k = 1.4``, y ``1.4`` (Wd), z ``1.0``
    (Wk). The health evaluation is made on the seat surface only: 7.2.3 encourages
    measuring the backrest x axis (Wc, ``k = 0.8``) but does not use it in the Annex B
    assessment, so no health value is given for the backrest (:func:`multiplying_factor`
    says so).

  The clause numbers and values were checked against two independent public
  reproductions of the standard's tables (the standard's own text could not be read
  here); every value agrees between them.
* **Annex C comfort scale** (ISO 2631-1:1997 Annex C,
  :data:`seatopt.comfort.metrics.COMFORT_SCALE`): "approximate indications of likely
  reactions" to the *overall vibration total value* of a seated person, i.e. the value
  at the seat surface. It is not a statement about an acceleration elsewhere (the head)
  nor about a ratio (SEAT, ISO 10326-1): :func:`category_applies` says which measures may
  carry a category.
* **Daily exposure A(8)** (Directive 2002/44/EC, Annex, Part B, point 1, for a seated or
  standing worker): the highest of ``1.4 a_wx``, ``1.4 a_wy``, ``a_wz`` [m/s^2] (seat
  surface, Wd / Wk weighted), normalised to the reference period ``T0 = 8 h``:
  ``A(8) = max(1.4 a_wx, 1.4 a_wy, a_wz) * sqrt(T / T0)``; the same form as the UK
  Control of Vibration at Work Regulations 2005, Schedule 2, Part I (``k = 1.4`` for x and
  y, ``k = 1.0`` for z, ``T0 = 8 h = 28 800 s``). Several operations of one day combine as
  ``A(8) = sqrt(sum A_i(8)^2)`` per axis (same Schedule).
* **Exposure action and limit values for whole-body vibration** (Directive 2002/44/EC,
  Article 3(2)): limit value ``A(8) = 1.15 m/s^2`` or, at the Member State's choice, a
  vibration dose value of ``21 m/s^1.75``; action value ``A(8) = 0.5 m/s^2`` or a VDV of
  ``9.1 m/s^1.75`` (:data:`WBV_LIMITS`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from seatopt.comfort.metrics import comfort_category
from seatopt.errors import ConfigError

Axis = Literal["x", "y", "z"]
Location = Literal["seat_surface", "backrest", "feet", "head", "floor", "other"]
AXES: tuple[Axis, ...] = ("x", "y", "z")


@dataclass(frozen=True)
class Factor:
    """One multiplying factor of ISO 2631-1 for a seated person.

    Attributes
    ----------
    location : {"seat_surface", "backrest"}
        The measuring point.
    axis : {"x", "y", "z"}
    purpose : {"comfort", "health"}
    k : float
        The multiplying factor [1].
    weighting : str
        The frequency weighting of that axis (Wd, Wk, Wc).
    source : str
        The clause that gives the value.
    assessed : bool
        False for a value the standard asks to measure but leaves out of its assessment
        (the backrest x axis for health).
    """

    location: str
    axis: str
    purpose: str
    k: float
    weighting: str
    source: str
    assessed: bool = True


_COMFORT = "ISO 2631-1:1997, 8.2.2 (comfort, seated persons)"
_HEALTH = "ISO 2631-1:1997, 7.2.3 (health, seated persons)"

#: Every multiplying factor the module knows, with its clause.
FACTORS: tuple[Factor, ...] = (
    Factor("seat_surface", "x", "comfort", 1.0, "Wd", _COMFORT),
    Factor("seat_surface", "y", "comfort", 1.0, "Wd", _COMFORT),
    Factor("seat_surface", "z", "comfort", 1.0, "Wk", _COMFORT),
    Factor("backrest", "x", "comfort", 0.80, "Wc", _COMFORT),
    Factor("backrest", "y", "comfort", 0.50, "Wd", _COMFORT),
    Factor("backrest", "z", "comfort", 0.40, "Wd", _COMFORT),
    Factor("seat_surface", "x", "health", 1.4, "Wd", _HEALTH),
    Factor("seat_surface", "y", "health", 1.4, "Wd", _HEALTH),
    Factor("seat_surface", "z", "health", 1.0, "Wk", _HEALTH),
    Factor("backrest", "x", "health", 0.8, "Wc", _HEALTH + ": to be measured, not used in the "
           "Annex B health assessment", assessed=False),
)


def multiplying_factor(location: str, axis: str, purpose: str = "comfort") -> Factor:
    """Return the ISO 2631-1 multiplying factor of one measuring point, axis and purpose.

    Parameters
    ----------
    location : {"seat_surface", "backrest"}
    axis : {"x", "y", "z"}
    purpose : {"comfort", "health"}

    Returns
    -------
    Factor
        With ``k`` [1] and the clause it comes from.

    Raises
    ------
    ConfigError
        A combination the standard gives no (assessed) factor for, e.g. the backrest for
        health.
    """
    for f in FACTORS:
        if (f.location, f.axis, f.purpose) == (location, axis, purpose):
            if not f.assessed:
                raise ConfigError(f"ISO 2631-1 gives no {purpose} evaluation at the {location} "
                                  f"({f.source})", field="location",
                                  expected="seat_surface for health")
            return f
    known = sorted({(f.location, f.purpose) for f in FACTORS if f.assessed})
    raise ConfigError(f"no ISO 2631-1 multiplying factor for {location} {axis} ({purpose})",
                      field="location", expected="one of " + ", ".join(f"{loc} ({p})" for loc, p in known)
                      + " with axis x, y or z")


def vibration_total_value(a_w: Mapping[str, np.ndarray | float], *, location: str = "seat_surface",
                          purpose: str = "comfort") -> np.ndarray:
    """Compute the vibration total value ``a_v = sqrt(sum_i k_i^2 a_wi^2)`` (ISO 2631-1:1997, Eq. (10)).

    Parameters
    ----------
    a_w : mapping
        Frequency-weighted r.m.s. acceleration per axis present, ``{"x": ..., "z": ...}``
        [m/s^2] (scalars or arrays of one shape); an axis left out counts as 0.
    location : {"seat_surface", "backrest"}
        The measuring point, which chooses the factors (:data:`FACTORS`).
    purpose : {"comfort", "health"}

    Returns
    -------
    ndarray
        ``a_v`` [m/s^2].

    Raises
    ------
    ConfigError
        An unknown axis, a point and purpose without factors, or an ``a_w`` that is not
        finite and >= 0.
    """
    unknown = sorted(set(a_w) - set(AXES))
    if unknown:
        raise ConfigError(f"unknown axis {unknown[0]!r}", field="a_w", expected="x, y or z")
    if not a_w:
        raise ConfigError("no axis given", field="a_w", expected="at least one of x, y, z")
    total: float | np.ndarray = 0.0
    for axis, value in a_w.items():
        k = multiplying_factor(location, axis, purpose).k
        total = total + (k * _checked(f"a_w[{axis!r}]", value)) ** 2
    return np.sqrt(total)


def _checked(name: str, value: ArrayLike) -> np.ndarray:
    """``value`` as floats, refused unless finite and >= 0 (an r.m.s. value, an A(8), a time).

    A NaN would otherwise pass through a total value, or be placed "below the action
    value" by :func:`exposure_zone`; a negative value would count as positive once squared.
    """
    v = np.asarray(value, float)
    if not np.all(np.isfinite(v)) or np.any(v < 0):
        bad = v[~np.isfinite(v) | (v < 0)].ravel()[0]
        raise ConfigError(f"{name} must be finite and >= 0", field=name, found=str(bad))
    return v


# Which values the Annex C scale is a statement about: the (overall) vibration total value,
# or a single-axis a_w, which is that total value when one axis alone is excited, at the
# seat surface. Not a head acceleration, not a ratio such as SEAT, not a travel.
CATEGORY_METRICS = ("a_v", "a_w")
CATEGORY_LOCATIONS = ("seat_surface",)


def category_applies(metric: str, location: str | None) -> bool:
    """Whether an ISO 2631-1 Annex C comfort category may be printed beside a value.

    Annex C gives likely reactions to the vibration total value of a seated person at the
    seat surface, so a category belongs to ``a_v`` (or a single-axis ``a_w``, equal to
    ``a_v`` when one axis alone is excited) **at the seat surface** only: never to a head
    acceleration, a SEAT ratio, a travel, or a value whose location is not known.

    Parameters
    ----------
    metric : str
        ``a_v``, ``a_w``, ``seat``, ``travel``, ...
    location : str or None
        Where the value is taken (:data:`Location`); None when unknown.

    Returns
    -------
    bool
    """
    return metric in CATEGORY_METRICS and location in CATEGORY_LOCATIONS


# --------------------------------------------------------------------------- A(8)

T0_HOURS = 8.0  # reference period of A(8) [h] (Directive 2002/44/EC, Article 3(2))
A8_HORIZONTAL_FACTOR = 1.4  # 1.4 a_wx, 1.4 a_wy (Directive 2002/44/EC, Annex, Part B, point 1)


@dataclass(frozen=True)
class ExposureValues:
    """The daily exposure action and limit values for whole-body vibration.

    Attributes
    ----------
    a8_action, a8_limit : float
        [m/s^2], standardised to an eight-hour reference period.
    vdv_action, vdv_limit : float
        [m/s^1.75], the alternative a Member State may choose.
    source : str
    """

    a8_action: float
    a8_limit: float
    vdv_action: float
    vdv_limit: float
    source: str


#: Directive 2002/44/EC, Article 3(2) (whole-body vibration).
WBV_LIMITS = ExposureValues(a8_action=0.5, a8_limit=1.15, vdv_action=9.1, vdv_limit=21.0,
                            source="Directive 2002/44/EC, Article 3(2)")


def daily_exposure(a_wx: ArrayLike, a_wy: ArrayLike, a_wz: ArrayLike,
                   exposure_hours: ArrayLike) -> np.ndarray:
    """Compute the daily exposure ``A(8) = max(1.4 a_wx, 1.4 a_wy, a_wz) * sqrt(T / 8 h)``.

    Directive 2002/44/EC, Annex, Part B, point 1 (seated or standing worker): the highest
    of the seat-surface axes' weighted r.m.s. accelerations with the factor 1.4 on x and y.

    Parameters
    ----------
    a_wx, a_wy : float or ndarray
        Wd-weighted r.m.s. acceleration at the seat surface along x and y [m/s^2].
    a_wz : float or ndarray
        Wk-weighted r.m.s. acceleration at the seat surface along z [m/s^2].
    exposure_hours : float or ndarray
        Daily exposure time T [h].

    Returns
    -------
    ndarray
        ``A(8)`` [m/s^2].

    Raises
    ------
    ConfigError
        A negative or non-finite acceleration or time, or a time above 24 h.
    """
    ax, ay, az, t = (_checked(name, v) for name, v in (("a_wx", a_wx), ("a_wy", a_wy),
                                                      ("a_wz", a_wz), ("exposure time", exposure_hours)))
    if np.any(t > 24):
        raise ConfigError("a daily exposure time is at most 24 h", field="exposure time",
                          found=str(t[t > 24].ravel()[0]))
    dominant = np.maximum(np.maximum(A8_HORIZONTAL_FACTOR * ax, A8_HORIZONTAL_FACTOR * ay), az)
    return dominant * np.sqrt(t / T0_HOURS)


def combined_daily_exposure(partials: ArrayLike) -> np.ndarray:
    """Combine several operations of one day, one axis: ``A(8) = sqrt(sum_i A_i(8)^2)`` [m/s^2].

    Control of Vibration at Work Regulations 2005, Schedule 2, Part I; over the last axis
    of ``partials`` [m/s^2].
    """
    p = _checked("partial A(8)", partials)
    if p.size == 0:
        return np.sqrt(np.sum(p**2, axis=-1))
    big = np.max(p, axis=-1, keepdims=True)  # scaled: partials of 1e200 do not overflow
    scale = np.where(big > 0, big, 1.0)
    return scale[..., 0] * np.sqrt(np.sum((p / scale) ** 2, axis=-1))


def exposure_zone(a8: ArrayLike, limits: ExposureValues = WBV_LIMITS) -> np.ndarray:
    """Place ``A(8)`` [m/s^2] against the action and limit values (Article 3(2)).

    ``"below the action value"``, ``"above the action value"`` (it exceeds 0.5 m/s^2) or
    ``"above the limit value"`` (it exceeds 1.15 m/s^2).
    """
    a = _checked("A(8)", a8)
    names = np.array(["below the action value", "above the action value", "above the limit value"],
                     dtype=object)
    return names[(a > limits.a8_action).astype(int) + (a > limits.a8_limit).astype(int)]


# --------------------------------------------------------------------------- from measures

@dataclass(frozen=True)
class TotalValue:
    """The vibration total value of one measuring point (ISO 2631-1:1997, Eq. (10)).

    Attributes
    ----------
    location : {"seat_surface", "backrest"}
    purpose : {"comfort", "health"}
    a_v : float
        [m/s^2].
    axes : dict
        Axis -> ``(measure name, a_w [m/s^2], k [1], weighting)`` of the axes that enter.
    category : str
        The Annex C category: at the seat surface only (:func:`category_applies`), else ``""``.
    """

    location: str
    purpose: str
    a_v: float
    axes: dict[str, tuple[str, float, float, str]]
    category: str = ""


@dataclass(frozen=True)
class DailyExposureValue:
    """``A(8)`` of one seat-surface evaluation (Directive 2002/44/EC, Annex, Part B, point 1).

    Attributes
    ----------
    a8 : float
        [m/s^2].
    hours : float
        Daily exposure time T [h].
    axes : dict
        Axis -> ``(measure name, a_w [m/s^2], k [1])`` of the seat-surface axes given.
    dominant : str
        The axis of the highest ``k a_w``.
    zone : str
        :func:`exposure_zone`.
    limits : ExposureValues
    """

    a8: float
    hours: float
    axes: dict[str, tuple[str, float, float]]
    dominant: str
    zone: str
    limits: ExposureValues = WBV_LIMITS


def overall_values(measures: Mapping[str, Any], values: Mapping[str, float], *,
                   hours: float = T0_HOURS) -> tuple[list[TotalValue], DailyExposureValue | None, list[str]]:
    """Compute the vibration total values and the daily exposure of a set of comfort measures.

    Every ``a_w`` measure with a ``location`` of ``seat_surface`` or ``backrest`` and an
    ``axis`` enters that point's comfort ``a_v`` (factors :data:`FACTORS`, ISO 2631-1:1997
    8.2.2) when its weighting is the one the standard gives that axis; the seat surface's
    axes give ``A(8)`` (health factors 1.4, 1.4, 1.0 of Directive 2002/44/EC; the same
    weightings Wd, Wd, Wk) for ``hours`` of exposure. An axis the measures do not give counts
    as 0 (stated in :attr:`TotalValue.axes` by its absence).

    Parameters
    ----------
    measures : mapping
        Name -> an object with ``metric``, ``location``, ``axis``, ``weighting``
        (:class:`seatopt.comfort.metrics.Measure`).
    values : mapping
        Name -> the measure's value [m/s^2 for an a_w].
    hours : float
        Daily exposure time T [h], ``0 < T <= 24``.

    Returns
    -------
    total_values : list of TotalValue
        Seat surface first, then backrest (only the points the measures give).
    exposure : DailyExposureValue or None
        None when no seat-surface axis is given.
    notes : list of str
        Why a measure did not enter (a weighting other than the standard's).
    """
    t = float(hours)
    if not (np.isfinite(t) and 0 < t <= 24):
        raise ConfigError("the daily exposure time must lie in 0 < T <= 24 h", field="--hours",
                          found=str(hours))
    notes: list[str] = []
    by_point: dict[str, dict[str, tuple[str, float, str]]] = {}
    for name, m in measures.items():
        loc, axis = getattr(m, "location", None), getattr(m, "axis", None)
        if getattr(m, "metric", None) != "a_w" or loc not in ("seat_surface", "backrest") or axis is None:
            continue
        f = multiplying_factor(loc, axis, "comfort")
        if m.weighting != f.weighting:
            notes.append(f"{name} is weighted {m.weighting}; ISO 2631-1:1997 8.2.2 weights the {loc} "
                         f"{axis} axis {f.weighting}: it does not enter a_v" +
                         (" or A(8)" if loc == "seat_surface" else ""))
            continue
        by_point.setdefault(loc, {})[axis] = (name, float(values[name]), m.weighting)
    totals = []
    for loc in ("seat_surface", "backrest"):
        axes = by_point.get(loc)
        if not axes:
            continue
        ks = {a: multiplying_factor(loc, a, "comfort").k for a in axes}
        a_v = float(vibration_total_value({a: v for a, (_, v, _) in axes.items()}, location=loc))
        cat = str(comfort_category(a_v)) if category_applies("a_v", loc) else ""
        totals.append(TotalValue(loc, "comfort", a_v, {a: (n, v, ks[a], w) for a, (n, v, w) in
                                                       sorted(axes.items())}, cat))
    seat = by_point.get("seat_surface")
    exposure = None
    if seat:
        a = {ax: seat[ax][1] if ax in seat else 0.0 for ax in AXES}
        a8 = float(daily_exposure(a["x"], a["y"], a["z"], t))
        ks = {ax: multiplying_factor("seat_surface", ax, "health").k for ax in seat}
        dominant = max(seat, key=lambda ax: ks[ax] * seat[ax][1])
        exposure = DailyExposureValue(a8, t, {ax: (seat[ax][0], seat[ax][1], ks[ax]) for ax in sorted(seat)},
                                      dominant, str(exposure_zone(a8)))
    return totals, exposure, notes
