"""Input histories for the time domain, from any input kind of the input registry.

An input of :data:`seatopt.config.registry.INPUTS` is a spectrum synthesised with a seed, or
a record.

* A **spectrum** (``white``, ``iso8608``, ``table``: ``spectral`` kinds) is synthesised
  (:func:`seatopt.comfort.history.synthesise`: a periodic history of ``duration`` seconds,
  phases seeded) and its periodic continuation prepended as the warm-up
  (:func:`seatopt.comfort.records.with_warmup`): the simulation starts at rest, runs over
  the warm-up and is close to the periodic steady state when the kept part begins.
* A **record** (``kind: record``) is read, checked and integrated
  (:func:`seatopt.comfort.records.load_record`); its warm-up is its own start, so it must be
  longer than the warm-up by at least 1 s; its length is its own (no ``duration``).

Every history is bounded before it is made: ``(warm-up + duration) x rate x substeps``
time steps (a record: its samples x substeps) at most the limit ``time_samples``
(``SEATOPT_MAX_TIME_SAMPLES``, :mod:`seatopt.config.limits`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from seatopt.comfort import spectra as sp
from seatopt.comfort.history import InputHistory, check_band, check_rate, synthesise
from seatopt.comfort.records import load_record, with_warmup
from seatopt.config import limits
from seatopt.errors import ConfigError

DEFAULT_DURATION = 60.0  # [s] of a synthesised history after the warm-up (as seatopt ride)
DEFAULT_WARMUP = 10.0  # [s]
DEFAULT_FS = 1000.0  # [Hz] of a synthesised history


@dataclass(frozen=True)
class TimeSettings:
    """How an input becomes a simulated history.

    Attributes
    ----------
    duration : float or None
        Evaluated length after the warm-up [s] of a synthesised input (None: the default,
        :data:`DEFAULT_DURATION`); a record has its own.
    warmup : float
        Simulated and discarded lead-in [s].
    fs : float or None
        Sampling rate [Hz] (None: :data:`DEFAULT_FS` for a spectrum, a record's own rate).
    seed : int or tuple
        Seed of a synthesised input's phases.
    substeps : int
        Integration steps per sample.
    """

    duration: float | None = None
    warmup: float = DEFAULT_WARMUP
    fs: float | None = None
    seed: Any = 0
    substeps: int = 1


def is_spectral(spec: Any) -> bool:
    """Whether an input has a PSD (a spectrum) rather than a history (a record)."""
    return bool(getattr(spec, "spectral", True))


def check_steps(steps: float, what: str, field: str | None = None) -> None:
    """Refuse a simulation of more than ``time_samples`` steps, before anything is made."""
    if not steps <= limits.get("time_samples"):  # NaN fails too
        shown = f"{steps:.4g}" if math.isfinite(steps) and steps >= 1e9 else f"{steps:.0f}" \
            if math.isfinite(steps) else str(steps)
        raise ConfigError(f"{what}: " + limits.message("time_samples", shown), field=field)


def check_span(settings: TimeSettings, what: str, weightings: Sequence[str] = (),
               prefix: str = "", spectrum: sp.Spectrum | None = None) -> tuple[float, float]:
    """Check a synthesised input's time settings before anything is made; its duration and rate.

    The rate must cover the weighting's range (:func:`seatopt.comfort.history.check_rate`),
    the history fit the ``time_samples`` limit and hold at least 4 samples. An error names
    the field responsible: ``fs`` when the spans would fit at the default rate, else the
    larger of ``duration`` and ``warmup`` (each after ``prefix``: ``--`` for the options of
    ``seatopt ride``). With ``spectrum``, its stated band must lie below the Nyquist
    frequency (:func:`seatopt.comfort.history.check_band`).

    Returns
    -------
    (duration [s], fs [Hz])
    """
    s = settings
    duration = DEFAULT_DURATION if s.duration is None else s.duration
    fs = DEFAULT_FS if s.fs is None else float(s.fs)
    if not (math.isfinite(duration) and duration > 0):
        raise ConfigError(f"{what}: the duration must be a finite number > 0 s",
                          field=f"{prefix}duration", found=repr(duration))
    for w in weightings:
        check_rate(fs, w, what, f"{prefix}fs")
    check_band(spectrum, fs, f"{prefix}fs", what)
    spans = (duration + s.warmup) * s.substeps
    check_steps(spans * fs, what, prefix + ("fs" if s.fs is not None and
                spans * DEFAULT_FS <= limits.get("time_samples") else
                "warmup" if s.warmup > duration else "duration"))
    n = round(duration * fs)
    if n < 4:
        raise ConfigError(f"{what}: {duration:g} s at {fs:g} Hz make {n} samples",
                          field=prefix + ("fs" if s.fs is not None and
                                          round(duration * DEFAULT_FS) >= 4 else "duration"),
                          expected="at least 4 samples")
    return duration, fs


def input_history(spec: Any, settings: TimeSettings, *, base: Path | None = None,
                  what: str = "input", weighting: str | None = None
                  ) -> tuple[InputHistory, float]:
    """Return the history of one input, warm-up first, and its sampling rate [Hz].

    Parameters
    ----------
    spec : an input of a registered kind
        A spectrum or a record (its file relative to ``base``, or to the folder it was
        prepared with).
    settings : TimeSettings
    base : Path, optional
        Folder a record's relative path is resolved against.
    what : str
        Names the input in errors.
    weighting : str, optional
        The ISO 2631-1 weighting the simulation applies: the rate (and a record's own)
        must cover its frequency range (:func:`seatopt.comfort.history.check_rate`).

    Returns
    -------
    (InputHistory, fs)
        Displacement [m], velocity [m/s], acceleration [m/s^2] from ``t = 0``; the first
        ``round(warmup * fs)`` samples are the warm-up.

    Raises
    ------
    ConfigError
        A bad record, a history beyond the ``time_samples`` limit, a ``duration`` given
        for a record.
    """
    s = settings
    if not (math.isfinite(s.warmup) and s.warmup >= 0):
        raise ConfigError(f"{what}: the warm-up must be a finite number >= 0 s", field="warmup",
                          found=repr(s.warmup))
    if s.fs is not None and not (math.isfinite(s.fs) and s.fs > 0):
        raise ConfigError(f"{what}: the rate must be a finite number > 0 Hz", field="fs",
                          found=repr(s.fs))
    if is_spectral(spec):
        duration, fs = check_span(s, what, () if weighting is None else (weighting,))
        h = synthesise(spec, duration, fs, s.seed)
        return with_warmup(h, s.warmup, fs), fs
    if s.duration is not None:
        raise ConfigError(f"{what}: a record has its own length; remove the duration",
                          field="duration", found=repr(s.duration))
    h = load_record(spec, base, fs=s.fs, warmup=s.warmup,
                    weightings=() if weighting is None else (weighting,))
    check_steps(h.t.size * s.substeps, what, "substeps")
    assert h.fs is not None  # load_record gives the rate it sampled at
    check_rate(h.fs, weighting, what, "fs")
    return h, float(h.fs)
