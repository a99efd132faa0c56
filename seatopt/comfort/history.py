"""Input histories: a frame input's motion over time, and its seeded synthesis.

The synthesis from a spectrum is a harmonic superposition, summed exactly by an inverse real
FFT. Used by
:mod:`seatopt.comfort.ride`, :mod:`seatopt.comfort.records` and
:mod:`seatopt.comfort.inputs`, which all build or read :class:`InputHistory`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from seatopt.comfort import spectra as sp
from seatopt.errors import ConfigError

__all__ = ["InputHistory", "check_band", "check_rate", "synthesise"]

# The top of the frequency range a weighted acceleration covers, ISO 2631-1:1997 clause 1
# (scope): 0.5 Hz to 80 Hz for health, comfort and perception, 0.1 Hz to 0.5 Hz for motion
# sickness (Wf). A history sampled at ``fs`` holds nothing above ``fs / 2``.
RANGE_TOP_HZ = 80.0
RANGE_TOP_HZ_OF = {"Wf": 0.5}


def check_rate(fs: float, weighting: str | None, what: str, field: str,
               file: str | Path | None = None) -> None:
    """Refuse a rate whose Nyquist frequency lies below the weighting's frequency range.

    Parameters
    ----------
    fs : float
        Sampling rate [Hz] of the history (of the simulation, or a record's own).
    weighting : str or None
        The ISO 2631-1 weighting applied to it (None: no check).
    what, field : str
        Name the history and the option in the error; ``file`` the record, if any.

    Raises
    ------
    ConfigError
        ``fs / 2`` below 80 Hz (0.5 Hz for Wf): the weighted value would miss part of
        the band the standard defines it on.
    """
    if weighting is None:
        return
    top = RANGE_TOP_HZ_OF.get(weighting, RANGE_TOP_HZ)
    if not fs / 2 >= top:
        raise ConfigError(f"{what}: a rate of {fs:g} Hz holds nothing above {fs / 2:g} Hz, below "
                          f"the top of the range of weighting {weighting} ({top:g} Hz, ISO 2631-1 "
                          "clause 1)", file=file, field=field, expected=f"at least {2 * top:g} Hz")


@dataclass(frozen=True)
class InputHistory:
    """A frame input's history on ``t`` [s].

    Displacement [m], velocity [m/s], acceleration [m/s^2], for a road the profile under the
    wheel [m], and the sampling rate [Hz].
    """

    t: np.ndarray
    disp: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    road: np.ndarray | None = None
    fs: float | None = None


def check_band(spectrum: sp.Spectrum | None, fs: float, field: str, what: str = "") -> None:
    """Refuse a spectrum whose stated band (its ``band_top``) reaches above ``fs / 2``.

    Parameters
    ----------
    spectrum : WhiteSpectrum, RoadSpectrum or TableSpectrum, optional
        The input's spectrum (None, or a road: no check).
    fs : float
        Sampling rate [Hz].
    field, what : str
        Name the option and the history in the error.

    Raises
    ------
    ConfigError
        The band's top above the Nyquist frequency: its content there would be dropped.
    """
    top = None if spectrum is None else spectrum.band_top
    if top is not None and not top <= fs / 2:
        raise ConfigError(f"{what + ': ' if what else ''}the input's band reaches {top:g} Hz, above "
                          f"the Nyquist frequency {fs / 2:g} Hz of a {fs:g} Hz rate: its content "
                          "there would be dropped", field=field,
                          expected=f"a rate of at least {2 * top:g} Hz")


def synthesise(spectrum: sp.Spectrum, duration: float, fs: float,
               seed: int | tuple[int, ...] = 0, *, field: str = "fs") -> InputHistory:
    """Return a seeded, periodic history of the frame motion described by ``spectrum``.

    Parameters
    ----------
    spectrum : WhiteSpectrum, RoadSpectrum or TableSpectrum
    duration : float
        Record length ``T`` [s]; the frequency step is ``1/T``.
    fs : float
        Sampling rate [Hz]; content above ``fs/2`` is not synthesised.
    seed : int or tuple of int
        Seeds :func:`numpy.random.default_rng` for the phases.
    field : str
        The option that sets ``fs``, named in errors.

    Returns
    -------
    InputHistory
        ``round(duration * fs)`` samples from ``t = 0`` [s]; for a road spectrum ``road`` is
        the profile [m] and the motion is the quarter car's (if it has one).
    """
    n = int(round(duration * fs))
    check_band(spectrum, fs, field)
    if n < 4:
        raise ConfigError(f"the history is too short: {duration:g} s at {fs:g} Hz make {n} "
                          "samples", field="duration", expected="at least 4 samples")
    f = np.fft.rfftfreq(n, 1 / fs)
    df = f[1] - f[0]
    road = spectrum if isinstance(spectrum, sp.RoadSpectrum) else None
    G = spectrum.displacement_psd(f) if road is None else road.road_displacement_psd(f)
    G[0] = 0.0
    if n % 2 == 0:
        G[-1] = 0.0  # the Nyquist bin carries no phase; leave it empty
    amp = np.sqrt(2 * G * df)
    phase = np.random.default_rng(seed).uniform(0, 2 * np.pi, f.size)
    X = amp * np.exp(1j * phase) * (n / 2)  # z(t) = sum_k amp_k cos(2 pi f_k t + phase_k)
    road_x = None
    if road is not None:
        road_x = np.fft.irfft(X, n)
        qc = road.quarter_car
        if qc is not None:
            X = X * qc.transfer(f)
    jw = 2j * np.pi * f
    t = np.arange(n) / fs
    return InputHistory(t, np.fft.irfft(X, n), np.fft.irfft(jw * X, n), np.fft.irfft(jw**2 * X, n),
                        road_x, float(fs))
