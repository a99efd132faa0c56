"""Comfort aggregates for experiment terms and constraints, in the frequency or the time domain.

They are listed in :data:`seatopt.config.registry.AGGREGATES`.

**Frequency domain** (a linear model under an input spectrum): each aggregate turns ``|H|``
of the term's output over its input (the output's acceleration over the frame's, or a
relative displacement over the frame's) into one number per design:

* ``a_w``: frequency-weighted RMS acceleration [m/s^2],
  ``[int |W|^2 |H|^2 G_a df]^(1/2)`` (ISO 2631-1);
* ``seat``: SEAT-like ratio [1], ``a_w`` of the output over ``a_w`` of the frame input,
  same weighting (ISO 10326-1);
* ``travel``: RMS relative displacement [m], ``[int |H|^2 G_a / (2 pi f)^4 df]^(1/2)``
  for an output such as ``z2 - z0`` (the cushion under the pelvis).

**Time domain** (:func:`seatopt.model.timedomain.simulate`): on a model with end stops or
friction, or for an input given as a record, ``a_w``, ``seat`` and ``travel`` are computed
from the simulated histories after the warm-up (the RMS of the weighted acceleration, the
ratio of the output's to the frame's, the RMS of the displacement), and two aggregates
exist only there:

* ``vdv``: ISO 2631-1 vibration dose value of the weighted acceleration,
  ``(int a_w(t)^4 dt)^(1/4)`` [m/s^1.75] (clause 6.3.2);
* ``peak``: the largest ``|value|`` after the warm-up of the output's ``quantity``
  (``displacement`` by default, e.g. suspension travel against its stroke; ``velocity``,
  or ``acceleration``, optionally weighted), in the output's unit (per s, per s^2).

A term::

    objective:
      terms:
        head: {output: sth, aggregate: a_w, weighting: Wk,
               spectrum: {kind: iso8608, road_class: C, speed: 20, vehicle: golden_car}}
    constraints:
      travel: {output: cushion_travel, aggregate: travel, max: 0.002,
               spectrum: {kind: iso8608, road_class: C, speed: 20, vehicle: golden_car}}
      stroke: {output: susp_travel, aggregate: peak, max: 0.05, duration: 20, warmup: 5,
               fs: 500, spectrum: {kind: record, file: floor.csv, column: az,
                                   quantity: acceleration}}

Options: ``spectrum``, the input: any kind of :data:`seatopt.config.registry.INPUTS` (a
spectrum, or a ``record``: time domain only); a ``table``'s or a ``record``'s file is
relative to the experiment file that names it. ``weighting`` (``a_w``, ``seat``, ``vdv``;
``peak`` of an acceleration, optional), ``location``
(``a_w``, ``seat``; where the value is taken, e.g. ``seat_surface`` or ``head``: only a
seat-surface ``a_w`` carries an Annex C category in a report). Frequency domain only: the logarithmic
integration grid ``fmin`` (0.1 Hz), ``fmax`` (80 Hz), ``points_per_decade`` (200), which
replaces the experiment grid for these terms (the spectrum's band edges are added to it).
Time domain only: ``duration`` (a synthesised input's evaluated length, 60 s; a record
has its own), ``warmup`` (10 s), ``fs`` (1000 Hz; a record: its own rate), ``seed`` (0,
of the synthesised input's phases), ``substeps`` (1, integration steps per sample). An
option of the other domain is an error. The frequency-domain values are the ones
:class:`seatopt.comfort.metrics.ComfortEvaluator` computes for the same output and input;
the time-domain ones those of ``seatopt ride``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Literal, get_args

import numpy as np
from pydantic import Field, PrivateAttr, model_validator

from seatopt.comfort.history import InputHistory
from seatopt.comfort.inputs import (
    DEFAULT_WARMUP,
    TimeSettings,
    check_span,
    input_history,
    is_spectral,
)
from seatopt.comfort.metrics import ComfortGrid, _edges, check_log_grid, trapezoid_weights
from seatopt.comfort.weighting import WEIGHTINGS
from seatopt.config import limits
from seatopt.config.registry import Aggregate, AggregateOptions, InputSpec, TimeDomain
from seatopt.model.timedomain import Channel, TimeResponse

WeightingName = Literal["Wk", "Wd", "Wf", "Wc", "We", "Wj", "Wb"]
assert set(get_args(WeightingName)) == set(WEIGHTINGS)

FREQUENCY_OPTIONS = ("fmin", "fmax", "points_per_decade")
TIME_OPTIONS = ("duration", "warmup", "fs", "seed", "substeps")


class TimeOptions(AggregateOptions):
    """The input and, for the time domain, how it is simulated."""

    spectrum: InputSpec = Field(description="the input: a spectrum or a record")
    duration: float | None = Field(default=None, gt=0, description="time domain: evaluated "
                                   "length [s] of a synthesised input (60; a record: its own)")
    warmup: float = Field(default=DEFAULT_WARMUP, ge=0, description="time domain: simulated and "
                          "discarded lead-in [s]")
    fs: float | None = Field(default=None, gt=0, description="time domain: sampling rate [Hz] "
                             "(1000; a record: its own)")
    seed: int = Field(default=0, ge=0, le=limits.INT64_MAX, description="time domain: seed of a "
                      "synthesised input's phases")
    substeps: int = Field(default=1, ge=1, le=64, description="time domain: integration steps "
                          "per sample")
    _base: Path | None = PrivateAttr(default=None)

    def prepare(self, base: Path | None) -> dict[str, str]:
        """Read the input's file (a table, a record) relative to ``base``; its digest."""
        self._base = None if base is None else Path(base)
        return self.spectrum.prepare(base) if hasattr(self.spectrum, "prepare") else {}

    @property
    def settings(self) -> TimeSettings:
        """How the input becomes a simulated history (these options' time settings)."""
        return TimeSettings(self.duration, self.warmup, self.fs, self.seed, self.substeps)

    def simulation(self, input: str) -> tuple[str, str, str, TimeSettings]:
        """Return what a simulation of this term shares with others (a hashable key).

        The key is the input it drives, the input's description and file folder, and the
        time settings.
        """
        return (input, json.dumps(self.spectrum.model_dump(mode="json"), sort_keys=True),
                str(self._base), self.settings)

    def history(self, what: str = "input") -> tuple[InputHistory, float, float, int]:
        """Return the input history with its warm-up first, and how to simulate it.

        Returns ``(InputHistory, fs [Hz], warm-up [s], substeps)``; the warm-up rounded to
        whole samples.
        """
        h, fs = input_history(self.spectrum, self.settings, base=self._base, what=what,
                              weighting=getattr(self, "weighting", None))
        return h, fs, round(self.warmup * fs) / fs, self.substeps

    def check_history(self, what: str) -> None:
        """Check the input can be simulated, without keeping the history.

        Checked: the limits; a record's columns, length and sampling.
        """
        if is_spectral(self.spectrum):
            w = getattr(self, "weighting", None)
            check_span(self.settings, what, () if w is None else (w,), spectrum=self.spectrum)
        else:
            self.history(what)


class SpectralOptions(TimeOptions):
    """The input, the integration grid of the frequency domain, the settings of the time domain."""

    DOMAIN_FIELDS = {"frequency": FREQUENCY_OPTIONS, "time": TIME_OPTIONS}

    fmin: float = Field(default=0.1, gt=0, description="frequency domain: lowest integration "
                        "frequency [Hz]")
    fmax: float = Field(default=80.0, gt=0, description="frequency domain: highest integration "
                        "frequency [Hz]")
    points_per_decade: int = Field(default=200, ge=10, le=100_000,
                                   description="frequency domain: grid points per decade")

    @model_validator(mode="after")
    def _check(self) -> SpectralOptions:
        check_log_grid(self.fmin, self.fmax, self.points_per_decade)
        return self

    def freq(self) -> np.ndarray:
        """Return the integration grid [Hz] (a table's file must have been read: :meth:`prepare`)."""
        grid = ComfortGrid(fmin=self.fmin, fmax=self.fmax, points_per_decade=self.points_per_decade)
        return grid.points(_edges(self.spectrum))


class WeightedOptions(SpectralOptions):
    """Options of ``a_w`` and ``seat``: a frequency weighting and where the value is taken."""

    weighting: WeightingName
    location: Literal["seat_surface", "backrest", "feet", "head", "floor", "other"] | None = Field(
        default=None, description="where the value is taken; only a seat-surface a_w carries an "
        "ISO 2631-1 Annex C category (seatopt.comfort.exposure.category_applies)")


class VdvOptions(TimeOptions):
    """Options of ``vdv``: the input and the frequency weighting."""

    weighting: WeightingName


class PeakOptions(TimeOptions):
    """Options of ``peak``: the quantity of the output, and an acceleration's weighting."""

    quantity: Literal["displacement", "velocity", "acceleration"] = Field(
        default="displacement", description="what of the output: displacement [its unit], "
        "velocity [per s], absolute acceleration [per s^2]")
    weighting: WeightingName | None = Field(default=None, description="an acceleration's "
                                            "frequency weighting (ISO 2631-1), optional")

    @model_validator(mode="after")
    def _check(self) -> PeakOptions:
        if self.weighting is not None and self.quantity != "acceleration":
            raise ValueError("a weighting applies to quantity: acceleration only")
        return self

    def value_unit(self, unit: str) -> str:
        """Return the unit of the peak of an output whose displacement is in ``unit``."""
        return {"displacement": unit, "velocity": f"{unit}/s", "acceleration": f"{unit}/s^2"}[
            self.quantity]


# --------------------------------------------------------------------------- frequency domain

def _points(band: tuple[float, float] | None, grid: np.ndarray, opts: SpectralOptions
            ) -> np.ndarray:
    return opts.freq()


def _weighted_power(freq: np.ndarray, opts: WeightedOptions) -> np.ndarray:
    """``|W|^2 G_a df`` per frequency point: a_w^2 = sum(|H|^2 * this)."""
    W2 = np.abs(WEIGHTINGS[opts.weighting].response(freq)) ** 2
    return W2 * opts.spectrum.acceleration_psd(freq) * trapezoid_weights(freq)


def _a_w(values: np.ndarray, freq: np.ndarray | None, opts: WeightedOptions) -> np.ndarray:
    assert freq is not None  # a frequency aggregate is given its points
    return np.sqrt(np.sum(values**2 * _weighted_power(freq, opts), axis=1))


def _seat(values: np.ndarray, freq: np.ndarray | None, opts: WeightedOptions) -> np.ndarray:
    assert freq is not None  # a frequency aggregate is given its points
    p = _weighted_power(freq, opts)
    return np.sqrt(np.sum(values**2 * p, axis=1) / np.sum(p))


def _travel(values: np.ndarray, freq: np.ndarray | None, opts: SpectralOptions) -> np.ndarray:
    assert freq is not None  # a frequency aggregate is given its points
    g = opts.spectrum.displacement_psd(freq) * trapezoid_weights(freq)
    return np.sqrt(np.sum(values**2 * g, axis=1))


# --------------------------------------------------------------------------- time domain

def _sos(opts: TimeOptions, fs: float) -> np.ndarray | None:
    w = getattr(opts, "weighting", None)
    return None if w is None else WEIGHTINGS[w].sos(fs)


def _acc(prefix: str, output: str, input: str, opts: TimeOptions, fs: float) -> list[Channel]:
    return [Channel(prefix, "acceleration", output=output, sos=_sos(opts, fs))]


def _seat_channels(prefix: str, output: str, input: str, opts: TimeOptions, fs: float) -> list[Channel]:
    return _acc(prefix, output, input, opts, fs) + [
        Channel(f"{prefix}:frame", "acceleration", of={input: 1}, sos=_sos(opts, fs))]


def _disp(prefix: str, output: str, input: str, opts: TimeOptions, fs: float) -> list[Channel]:
    return [Channel(prefix, "displacement", output=output)]


def _peak_channels(prefix: str, output: str, input: str, opts: PeakOptions, fs: float
                   ) -> list[Channel]:
    return [Channel(prefix, opts.quantity, output=output, sos=_sos(opts, fs))]


def _rms(res: TimeResponse, prefix: str, opts: TimeOptions) -> np.ndarray:
    return res.rms[prefix]


def _seat_ratio(res: TimeResponse, prefix: str, opts: TimeOptions) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        return res.rms[prefix] / res.rms[f"{prefix}:frame"]


def _vdv(res: TimeResponse, prefix: str, opts: TimeOptions) -> np.ndarray:
    return res.vdv[prefix]


def _peak(res: TimeResponse, prefix: str, opts: TimeOptions) -> np.ndarray:
    return res.peak(prefix)


def _record_input(opts: TimeOptions) -> bool:
    return not is_spectral(opts.spectrum)


A_W = Aggregate("a_w", _a_w, options=WeightedOptions, points=_points, unit="m/s^2",
                description="frequency-weighted RMS acceleration under an input (ISO 2631-1) "
                            "[m/s^2]",
                time=TimeDomain(_acc, _rms, _record_input))
SEAT = Aggregate("seat", _seat, options=WeightedOptions, points=_points, unit="1",
                 description="SEAT-like ratio: weighted RMS of the output over that of the input "
                             "(ISO 10326-1)",
                 time=TimeDomain(_seat_channels, _seat_ratio, _record_input))
TRAVEL = Aggregate("travel", _travel, options=SpectralOptions, points=_points, unit="m",
                   description="RMS of a relative displacement (e.g. z2 - z0) under an input [m]",
                   time=TimeDomain(_disp, _rms, _record_input))
VDV = Aggregate("vdv", None, options=VdvOptions, domain="time", unit="m/s^1.75",
                description="vibration dose value of the weighted acceleration (ISO 2631-1), "
                            "simulated [m/s^1.75]",
                time=TimeDomain(_acc, _vdv))
PEAK = Aggregate("peak", None, options=PeakOptions, domain="time",
                 description="largest |value| after the warm-up (e.g. suspension travel against "
                             "its stroke), simulated [the output's unit]",
                 time=TimeDomain(_peak_channels, _peak))
