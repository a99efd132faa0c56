"""The ``fit`` aggregate: how far a model output sits from a target curve.

Also where a curve leaves the target's envelope (:func:`envelope_excursions`).

A term::

    objective:
      terms:
        sth_fit: {output: sth, aggregate: fit, target: ../targets/sth.csv, band: [0.5, 20]}

``target`` is a target table (:mod:`seatopt.config.targets`), relative to the file that
writes the term. The model is evaluated exactly at the target's frequencies inside
``band`` (all of them without a band): no interpolation of either curve. With ``H_i`` the
model's complex value, ``m_i`` the target's modulus and ``phi_i`` its phase at those N
points, the term's value [1] is

    fit = sqrt(E_mod^2 + (phase_weight * E_phase)^2)

    E_mod   = sqrt(mean_i ((|H_i| - m_i) / s_i)^2)       normalised modulus error [1]
    E_phase = sqrt(mean_i wrap(arg H_i - phi_i)^2)       phase error [rad], wrapped to (-pi, pi]

with ``s_i = m_i`` (``scale: modulus``, the default: the RMS relative error of the
modulus) or ``s_i = (upper_i - lower_i) / 2`` (``scale: envelope``: the error in
half-widths of the target's range, so that a point at the edge of the range counts 1).

``phase_weight`` (>= 0) defaults to 1 where the target has a phase and 0 where it has
none. Why 1: for ``H = T (1 + e) exp(j d)`` with small relative modulus error ``e`` and
phase error ``d`` [rad], the relative complex error is ``|H / T - 1| = sqrt(e^2 + d^2)``
to first order; with weight 1 and ``scale: modulus`` the fit is the RMS relative complex
error, modulus and phase counted alike (a 10 % modulus error weighs as 0.1 rad = 5.7
degrees of phase). A weight > 0 on a target without phase is an error, as are
``scale: envelope`` on a target without ``lower``/``upper`` and a target whose quantity or
unit is not the output's. ``source`` (text) says where the target's values come from;
it is repeated in the error when the target file is missing.

:func:`envelope_excursions` says where a curve, at the target's points, leaves the
target's range ``[lower, upper]`` (``seatopt curves --target``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, PrivateAttr

from seatopt.config import limits
from seatopt.config.base import LocatedError
from seatopt.config.registry import Aggregate, AggregateOptions
from seatopt.config.targets import COLUMNS_TEXT, Target, load_target, sidecar_path
from seatopt.io import file_problem
from seatopt.model.core import Model

_TOL = 1e-9  # [Hz] a target point on a band's edge is inside


class FitOptions(AggregateOptions):
    """The options of a ``fit`` term (see the module docstring)."""

    target: str = Field(min_length=1, description="a target table (.csv or .parquet with its .yaml sidecar), "
                        "relative to the file that writes the term")
    phase_weight: float | None = Field(default=None, ge=0, description="weight of the phase error "
                                       "[1/rad]; default 1 with a target phase, 0 without")
    scale: Literal["modulus", "envelope"] = Field(
        default="modulus", description="modulus: errors relative to the target's modulus; "
        "envelope: in half-widths of its lower/upper range")
    source: str = Field(default="", description="where the target's values come from (said when "
                        "the file is missing)")
    _target: Target | None = PrivateAttr(default=None)

    @property
    def loaded(self) -> Target:
        """The target, read by :func:`prepare`."""
        if self._target is None:
            raise RuntimeError("the fit term's target was not read (prepare was not called)")
        return self._target

    @property
    def weight_of_phase(self) -> float:
        """The phase weight in use [1/rad]."""
        if self.phase_weight is not None:
            return self.phase_weight
        return 1.0 if self.loaded.phase_deg is not None else 0.0

    def identity(self) -> dict[str, Any]:
        """Return what the run id hashes in place of the written options: the target's content.

        Not its path: the same numbers elsewhere are the same run.
        """
        return {"target": f"sha256:{self.loaded.digest()}"}


def prepare(opts: FitOptions, model: Model, output: str) -> FitOptions:
    """Read the term's target and check it against the output (kind, unit, phase, envelope).

    Parameters
    ----------
    opts : FitOptions
        The term's options as written (``target`` made absolute).
    model : Model
        The experiment's model.
    output : str
        The term's output.

    Returns
    -------
    FitOptions
        A copy of ``opts`` holding the target (:attr:`FitOptions.loaded`).

    Raises
    ------
    LocatedError
        At the option concerned: a missing file (with what it must hold and ``source``),
        a target of more points than the limit ``grid_points`` (they are the term's grid),
        a quantity or unit that is not the output's, a phase weight without a target
        phase, ``scale: envelope`` without an envelope or with an empty one.
    ConfigError
        The target table or sidecar is malformed (its own file and line).
    """
    path = Path(opts.target)
    if problem := file_problem(path):
        side = sidecar_path(path) if path.name else path
        where = f"; its values come from {opts.source}" if opts.source else ""
        raise LocatedError(("target",), f"the target file {path} {problem}: it needs {COLUMNS_TEXT} "
                           f"({side.name}){where}")
    target = load_target(path)
    if target.frequency.size > limits.get("grid_points"):  # the term's grid is the target's points
        raise LocatedError(("target",), limits.message("grid_points", target.frequency.size))
    kind, unit = model.output_kinds[output], model.output_unit(output)
    if target.kind != kind:
        raise LocatedError(("target",), f"the target is a {target.quantity} curve (outputs of kind "
                           f"{target.kind!r}); output {output!r} is of kind {kind!r}")
    if target.unit != unit:
        raise LocatedError(("target",), f"the target's unit is {target.unit!r} ({sidecar_path(path).name}); "
                           f"output {output!r} is in {unit!r}")
    if opts.phase_weight and target.phase_deg is None:
        raise LocatedError(("phase_weight",), "the target has no phase column: a phase weight needs one",
                           f"{opts.phase_weight:g}")
    if opts.scale == "envelope":
        if not target.has_envelope:
            raise LocatedError(("scale",), "scale 'envelope' needs the target's lower and upper columns")
        lower, upper = target.lower, target.upper
        assert lower is not None and upper is not None  # load_target: both or neither
        if (upper <= lower).any():
            i = int(np.flatnonzero(upper <= lower)[0])
            raise LocatedError(("scale",), f"scale 'envelope': the target's range is empty at "
                               f"{target.frequency[i]:g} Hz (upper = lower)")
    out = opts.model_copy()
    out._target = target
    return out


def _points(band: tuple[float, float] | None, grid: np.ndarray, opts: FitOptions) -> np.ndarray:
    """Return the target's frequencies inside ``band`` (all without one) [Hz]."""
    f = opts.loaded.frequency
    if band is None:
        return f.copy()
    return f[(f >= band[0] - _TOL) & (f <= band[1] + _TOL)]


def _index(target: Target, freq: np.ndarray) -> np.ndarray:
    idx = np.searchsorted(target.frequency, freq)
    if idx.size and (idx.max() >= target.frequency.size
                     or not np.array_equal(target.frequency[idx], freq)):
        raise ValueError("fit: the frequencies are not the target's")
    return idx


def fit_error(values: np.ndarray, freq: np.ndarray | None, opts: FitOptions) -> np.ndarray:
    """Compute the fit of the module docstring, per design.

    Parameters
    ----------
    values : ndarray, shape (B, F), complex
        The output at ``freq`` [its unit].
    freq : ndarray, shape (F,)
        Target frequencies [Hz] (those :func:`_points` chose); never None (that is for a
        static aggregate).
    opts : FitOptions
        Prepared options.

    Returns
    -------
    ndarray, shape (B,)
        ``sqrt(E_mod^2 + (phase_weight E_phase)^2)`` [1]; NaN for a design whose response
        is not finite.
    """
    assert freq is not None  # a frequency aggregate is given its points
    t = opts.loaded
    i = _index(t, freq)
    m = t.modulus[i]
    if opts.scale == "modulus":
        s = m
    else:
        assert t.lower is not None and t.upper is not None  # prepare: envelope needs both
        s = (t.upper[i] - t.lower[i]) / 2
    rel = (np.abs(values) - m) / s
    with np.errstate(over="ignore"):
        err = np.mean(rel**2, axis=1)
    w = opts.weight_of_phase
    if w > 0:
        assert t.phase_deg is not None  # prepare: a phase weight needs the target's phase
        d = np.angle(values * np.exp(-1j * np.radians(t.phase_deg[i])))
        with np.errstate(over="ignore"):
            err = err + w**2 * np.mean(d**2, axis=1)
    fit = np.sqrt(err)
    over = np.isinf(fit) & np.isfinite(rel).all(axis=1)
    if over.any():  # squares beyond the float range (a tiny modulus): the same RMS, scaled
        fit[over] = _scaled_fit(rel[over], None if w == 0 else w * d[over])
    return fit


def _scaled_fit(rel: np.ndarray, wd: np.ndarray | None) -> np.ndarray:
    """``sqrt(mean(rel^2) + mean(wd^2))`` per row, by scaling with each row's largest entry."""
    parts = rel if wd is None else np.hstack([rel, wd])
    big = np.abs(parts).max(axis=1, keepdims=True)
    n = rel.shape[1]
    return big[:, 0] * np.sqrt((((parts / big) ** 2).sum(axis=1)) / n)


FIT = Aggregate("fit", fit_error, options=FitOptions, points=_points, unit="1", values="complex",
                files=("target",), prepare=prepare,
                description="distance of an output from a target curve: RMS normalised modulus "
                            "error and phase error at the target's frequencies [1]")


# --------------------------------------------------------------------------- envelopes

@dataclass(frozen=True)
class Excursions:
    """Where a curve leaves a target's range, at the target's points.

    Attributes
    ----------
    intervals : list of (float, float, str)
        ``(first, last frequency [Hz], "above" | "below")`` of each run of consecutive
        target points outside ``[lower, upper]`` (nothing is claimed between points).
    largest : tuple or None
        ``(frequency [Hz], value, bound, relative)`` of the largest excursion, relative to
        the bound it passes (``(value - bound) / bound``); None when the curve stays inside.
    inside : int
        Points inside the range, of ``points``.
    points : int
    """

    intervals: list[tuple[float, float, str]]
    largest: tuple[float, float, float, float] | None
    inside: int
    points: int

    def text(self, unit: str = "1") -> str:
        """One line per interval and the largest excursion, plain text."""
        u = "" if unit == "1" else f" {unit}"
        if not self.intervals:
            return f"inside the target's range at all {self.points} target points"
        lines = [f"outside the target's range at {self.points - self.inside} of {self.points} "
                 "target points:"]
        for a, b, side in self.intervals:
            span = f"{a:g} Hz" if a == b else f"{a:g}-{b:g} Hz"
            lines.append(f"  {span}: {side} the range")
        assert self.largest is not None  # an interval has a largest excursion
        f, v, bound, rel = self.largest
        lines.append(f"largest excursion (relative to the bound it passes) at {f:g} Hz: {v:.4g}{u} "
                     f"against {bound:.4g}{u} ({100 * rel:+.1f} %)")
        return "\n".join(lines)


def envelope_excursions(target: Target, values: np.ndarray) -> Excursions:
    """Find where a curve leaves the target's range ``[lower, upper]``.

    Parameters
    ----------
    target : Target
        A target with an envelope.
    values : array_like, shape (N,)
        The curve's modulus at the target's frequencies [the target's unit].

    Returns
    -------
    Excursions

    Raises
    ------
    ValueError
        The target has no envelope, or ``values`` is not of its length.
    """
    if not target.has_envelope:
        raise ValueError("the target has no lower/upper envelope")
    lower, upper = target.lower, target.upper
    assert lower is not None and upper is not None  # load_target: both or neither
    v = np.asarray(values, float)
    if v.shape != target.frequency.shape:
        raise ValueError(f"values must have shape {target.frequency.shape}, not {v.shape}")
    above, below = v > upper, v < lower
    side = np.where(above, 1, np.where(below, -1, 0))
    edges = np.flatnonzero(np.diff(np.r_[0, side, 0]))  # where a run of one side starts or ends
    intervals = [(float(target.frequency[a]), float(target.frequency[b - 1]),
                  "above" if side[a] > 0 else "below")
                 for a, b in zip(edges[:-1], edges[1:], strict=True) if side[a] != 0]
    largest = None
    if intervals:
        bound = np.where(above, upper, lower)
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.where(side != 0, (v - bound) / bound, 0.0)
        k = int(np.argmax(np.abs(np.where(side != 0, rel, 0.0))))
        largest = (float(target.frequency[k]), float(v[k]), float(bound[k]), float(rel[k]))
    return Excursions(intervals, largest, int((side == 0).sum()), int(v.size))
