"""Frame inputs from measured records: a CSV or Parquet file of time and one quantity.

An input of kind ``record``::

    input:
      z0: {kind: record, file: floor.csv, time: t, column: z0, quantity: acceleration}

reads the column ``column`` (scaled by ``scale``, e.g. 9.80665 for a record in g) against
the time column ``time`` [s] from ``file``, resolved relative to the folder of the file that
names it (never the working directory), and turns it into the displacement [m], velocity
[m/s] and acceleration [m/s^2] histories the simulator needs (:class:`InputHistory`, the
type :func:`seatopt.comfort.history.synthesise` returns).

**Drift removal and integration** (an acceleration record, what an engineer measures):

1. the mean and the linear trend (least squares) are removed;
2. zero pads of ``1.5 n / highpass`` seconds (``n = 4``, the filter's order) are appended
   at both ends, so that the filter's transients and the wrap-around of the discrete
   Fourier transform stay in the pads (Boore, "On pads and filters: processing
   strong-motion data", Bull. Seismol. Soc. Am. 95 (2005) 745; Boore and Bommer, Soil Dyn.
   Earthq. Eng. 25 (2005) 93);
3. the padded record is filtered by a zero-phase high-pass of gain
   ``G(f) = (f/fc)^4 / (1 + (f/fc)^4)`` (a second-order Butterworth run forward and
   backward, response ~ f^4 at low frequency as in Boore's processing), ``fc = highpass``
   (default 0.1 Hz), and integrated once and twice in the frequency domain (division by
   ``j 2 pi f``; Brandt and Brincker, Measurement 58 (2014) 511, recommend this for records
   that fit one transform); the three histories are then cut back to the record's span,
   the pads' filtered content included in the integration (Boore 2005).

What the high-pass does: ``G`` is 0.5 (-6 dB) at ``fc``, 1/17 at ``fc/2`` and falls 24 dB per
octave below; 0.94 at ``2 fc``, 0.996 at ``4 fc``. Content below about ``fc`` is removed
from all three histories alike (they stay consistent: the velocity is the derivative of
the displacement, the acceleration of the velocity); with the default 0.1 Hz the ISO
2631-1 weightings for comfort (from 0.4 Hz) are not affected. Near either end of the record
the filter acts on the step to the zero pads, which leaves a slow error that decays with
the distance from the end: measured on a multi-sine (``tests/comfort/test_records.py``), at ``1/fc``
from an end the displacement is off by about 2% of its largest value and the acceleration
by 1e-4, at ``2/fc`` by 4e-4 and 1e-6, at ``3/fc`` by 1e-6. A seat follows such slow floor
motion rigidly, so its relative motions and accelerations are much less affected; still,
keep the warm-up at least ``1/fc`` (10 s at the default) long.

A velocity or displacement record is differentiated in the time domain (second-order
central differences, ``numpy.gradient``; amplitude error about
``-(2 pi f / fs)^2 / 6`` at ``f``), integrated as above, and high-passed the same way.

**Resampling.** With a simulation rate ``fs`` different from the record's, the histories
are resampled by band-limited interpolation in the same transform (zero bins added above the
record's Nyquist frequency, or bins above the new one dropped: an ideal low-pass), which
needs the two rates in a ratio ``p/q`` with ``q <= 10000``.

**Checks** (each a :class:`~seatopt.errors.ConfigError` naming the file and column): the
file exists and is readable, both columns exist and hold finite numbers, at least two
rows, strictly increasing time sampled evenly (every time stamp within
``TIME_TOLERANCE`` = 1% of a sample interval of the uniform grid through the first and last),
the record longer than the warm-up by at least ``MIN_EVALUATED`` = 1 s, no more samples
than the ``record_samples`` limit (:mod:`seatopt.config.limits`), a known quantity.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction
from pathlib import Path
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field, PrivateAttr

from seatopt.comfort.history import InputHistory, check_rate
from seatopt.config import limits
from seatopt.config.base import Strict
from seatopt.errors import ConfigError
from seatopt.io import count_rows, file_digest, file_problem

TIME_TOLERANCE = 0.01  # largest deviation of a time stamp from the uniform grid [sample intervals]
MIN_EVALUATED = 1.0  # shortest record after the warm-up [s] (ISO 2631-1 MTVV needs 1 s)
FILTER_ORDER = 4  # order n of the forward-backward high-pass: G ~ (f/fc)^n at low frequency
MAX_DENOMINATOR = 10_000  # of the ratio of the simulation rate to the record's
QUANTITIES = ("acceleration", "velocity", "displacement")


class RecordInput(Strict):
    """A frame input measured as a time history (see the module docstring)."""

    kind: Literal["record"]
    spectral: ClassVar[bool] = False  # a history, no PSD: time domain only
    file: str = Field(description="CSV or Parquet file, relative to the file naming it")
    time: str = Field(default="t", description="column of time stamps [s]")
    column: str = Field(description="column of the measured quantity")
    quantity: Literal["acceleration", "velocity", "displacement"] = Field(
        description="acceleration [m/s^2], velocity [m/s] or displacement [m]")
    scale: float = Field(default=1.0, description="factor to SI units (9.80665 for a record in g)")
    highpass: float = Field(default=0.1, gt=0, description="cut-off [Hz] of the drift removal's "
                            "zero-phase high-pass")
    _base: Path | None = PrivateAttr(default=None)
    _digest: str | None = PrivateAttr(default=None)  # of the file, when prepared

    def path(self, base: Path | None = None) -> Path:
        """Return the record's file, relative to folder ``base``.

        ``base`` is the folder of the file naming it; default: the folder :meth:`prepare`
        was given.
        """
        base = self._base if base is None else base
        p = Path(self.file)
        return p if p.is_absolute() or base is None else Path(base) / p

    def prepare(self, base: Path | None = None) -> dict[str, str]:
        """Bind the record to folder ``base`` and check that its file exists.

        Later loads read it there. Returns ``{path: content digest}``. The columns are
        checked when it is loaded at a rate and warm-up (:meth:`load`).
        """
        self._base = None if base is None else Path(base)
        path = self.path()
        _check_file(path)
        self._digest = file_digest(path)
        return {str(path): self._digest}

    def describe(self) -> str:
        """Return one line naming the record, its column and its high-pass."""
        return (f"{self.quantity} record {self.file} (column {self.column}, high-pass "
                f"{self.highpass:g} Hz)")

    def load(self, base: Path | None = None, *, fs: float | None = None,
             warmup: float = 0.0) -> InputHistory:
        """Read, check and integrate the record: :func:`load_record` of this input."""
        return load_record(self, base, fs=fs, warmup=warmup)


def _check_file(path: Path) -> None:
    """Refuse a record path that is not a regular file, saying what it is (never opened)."""
    if problem := file_problem(path):
        raise ConfigError(f"the record file {problem}", file=path, field="file",
                          expected="a CSV or Parquet file")


def _read(spec: RecordInput, path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Read the time and value columns as floats; errors name the file and the column."""
    import pandas as pd

    _check_file(path)
    parquet = path.suffix.lower() == ".parquet"
    wanted = (("time", spec.time), ("column", spec.column))
    try:
        rows = count_rows(path)  # unreadable file or Parquet footer: the except below
        if rows > limits.get("record_samples"):
            raise ConfigError(limits.message("record_samples", rows), file=path)
        if parquet:
            import pyarrow.parquet as pq

            names = pq.read_schema(path).names
        else:
            # the header as written (read_csv renames a repeated name "x" to "x.1")
            names = [str(c) for c in pd.read_csv(path, nrows=1, header=None,
                                                 dtype=str).iloc[0].tolist()]
        for field, col in wanted:
            if names.count(col) > 1:
                raise ConfigError(f"column {col!r} appears {names.count(col)} times: which one is "
                                  "meant is ambiguous", file=path, field=field,
                                  expected="each column name once")
        for field, col in wanted:
            if col not in names:
                raise ConfigError(f"column {col!r} is missing", file=path, field=field,
                                  expected=f"a column named {col!r}",
                                  found="columns " + ", ".join(map(str, names[:20])))
        usecols = list(dict.fromkeys([spec.time, spec.column]))
        df = pd.read_parquet(path, columns=usecols) if parquet else pd.read_csv(path, usecols=usecols)
    except ConfigError:
        raise
    except Exception as exc:
        raise ConfigError(f"cannot read the record ({exc.__class__.__name__}: {exc})",
                          file=path) from None
    out = []
    for field, col in wanted:
        values = pd.to_numeric(df[col], errors="coerce").to_numpy(float)
        bad = ~np.isfinite(values)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raw = df[col].iloc[i]
            raw = float(raw) if isinstance(raw, (float, np.floating)) else raw
            where = f"data row {i + 1}" + ("" if parquet else f" (line {i + 2})")
            raise ConfigError(f"column {col!r} must hold finite numbers; {where} holds "
                              f"{raw!r}", file=path, field=field)
        out.append(values)
    return out[0], out[1]


def _uniform(t: np.ndarray, path: Path) -> float:
    """Return the sampling rate [Hz] of strictly increasing, evenly sampled time stamps."""
    if t.size < 2:
        raise ConfigError(f"the record has {t.size} row(s); a history needs at least two",
                          file=path, field="time")
    dt = np.diff(t)
    if not (dt > 0).all():
        i = int(np.flatnonzero(~(dt > 0))[0])
        raise ConfigError(f"time must increase strictly; data row {i + 2} ({float(t[i + 1])!r} "
                          f"s) follows {float(t[i])!r} s", file=path, field="time")
    step = (t[-1] - t[0]) / (t.size - 1)
    dev = np.abs(t - (t[0] + step * np.arange(t.size))) / step
    if dev.max() > TIME_TOLERANCE:
        i = int(np.argmax(dev))
        raise ConfigError(f"uneven sampling: the time stamp of data row {i + 1} ({float(t[i])!r} s) is "
                          f"{dev[i]:.3g} sample intervals off the uniform grid",
                          file=path, field="time",
                          expected=f"within {TIME_TOLERANCE:g} of {step:.6g} s steps")
    return 1.0 / step


def _derivative(x: np.ndarray, fs: float) -> np.ndarray:
    """Second-order central differences (one-sided, second order, at the ends)."""
    return np.gradient(x, 1.0 / fs, edge_order=2)


def highpass_gain(f: np.ndarray, fc: float) -> np.ndarray:
    """Gain of the drift removal's zero-phase high-pass at ``f`` [Hz], cut-off ``fc`` [Hz].

    ``(f/fc)^4 / (1 + (f/fc)^4)`` (dimensionless, real: no phase).
    """
    r = (np.asarray(f, float) / fc) ** FILTER_ORDER
    return r / (1.0 + r)


def _rate_ratio(fs_out: float, fs_in: float, path: Path) -> tuple[int, int]:
    """``fs_out / fs_in`` as ``p / q`` in lowest terms (exact to 1e-12), ``q <= 10000``."""
    frac = Fraction(fs_out / fs_in).limit_denominator(MAX_DENOMINATOR)
    if abs(float(frac) * fs_in - fs_out) > 1e-12 * fs_out:
        raise ConfigError(f"cannot resample the record from {fs_in:.9g} Hz to {fs_out:.9g} Hz: "
                          f"their ratio is no fraction p/q with q <= {MAX_DENOMINATOR}",
                          file=path, field="time")
    return frac.numerator, frac.denominator


def integrate(values: np.ndarray, fs: float, quantity: str, highpass: float,
              fs_out: float | None = None, *, path: Path | None = None
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Displacement, velocity and acceleration from one measured quantity.

    Parameters
    ----------
    values : ndarray, shape (N,)
        The record, evenly sampled at ``fs`` [Hz], SI units ([m/s^2], [m/s] or [m]).
    fs : float
        Its sampling rate [Hz].
    quantity : {"acceleration", "velocity", "displacement"}
    highpass : float
        Cut-off ``fc`` [Hz] of the zero-phase high-pass (:func:`highpass_gain`).
    fs_out : float, optional
        Rate of the result [Hz] (default ``fs``): band-limited resampling.

    Returns
    -------
    disp, vel, acc : ndarray, shape (N_out,)
        [m], [m/s], [m/s^2] at ``k / fs_out``, ``N_out = floor((N - 1) fs_out / fs) + 1``.
    """
    x = np.asarray(values, float)
    N = x.size
    t = np.arange(N) / fs
    x = x - np.polyval(np.polyfit(t, x, 1), t)  # mean and linear trend
    if quantity == "acceleration":
        given = [x]
    elif quantity == "velocity":
        given = [_derivative(x, fs), x]
    elif quantity == "displacement":
        v = _derivative(x, fs)
        given = [_derivative(v, fs), v, x]
    else:
        raise ConfigError(f"unknown quantity {quantity!r}", field="quantity",
                          expected=", ".join(QUANTITIES))
    p, q = (1, 1) if fs_out is None else _rate_ratio(fs_out, fs, path or Path("record"))
    pad = int(math.ceil(1.5 * FILTER_ORDER / highpass * fs / q)) * q  # a multiple of q
    L = int(math.ceil((N + 2 * pad) / (2 * q))) * 2 * q  # even, a multiple of q
    length_out = L * p // q
    f = np.fft.rfftfreq(L, 1.0 / fs)
    G = highpass_gain(f, highpass)
    jw = 2j * np.pi * f
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(f > 0, 1.0 / np.where(f > 0, jw, 1.0), 0.0)
    spectra = []
    for series in given:  # acceleration, then velocity, then displacement
        padded = np.zeros(L)
        padded[pad:pad + N] = series
        X = np.fft.rfft(padded) * G
        X[-1] = 0.0  # the Nyquist bin (L is even) carries no phase: left empty
        spectra.append(X)
    while len(spectra) < 3:  # integrate what was not given
        spectra.append(spectra[-1] * inv)
    n_out = int(math.floor((N - 1) * p / q + 1e-9)) + 1
    start = pad * p // q
    out = []
    for X in spectra[::-1]:  # displacement, velocity, acceleration
        Y = np.zeros(length_out // 2 + 1, complex)
        k = min(Y.size, X.size)
        Y[:k] = X[:k]
        Y[-1] = 0.0
        y = np.fft.irfft(Y, length_out) * (length_out / L)
        out.append(np.ascontiguousarray(y[start:start + n_out]))
    return out[0], out[1], out[2]


def load_record(spec: RecordInput, base: Path | None = None, *, fs: float | None = None,
                warmup: float = 0.0, weightings: Sequence[str] = ()) -> InputHistory:
    """Read, check, integrate and (if asked) resample a record input.

    Parameters
    ----------
    spec : RecordInput
    base : Path, optional
        Folder the record's relative path is resolved against (that of the file naming it).
    fs : float, optional
        Simulation rate [Hz]; default: the record's own.
    warmup : float
        Warm-up [s] the simulation will discard from the record's start; the record must
        be longer by at least :data:`MIN_EVALUATED`.
    weightings : sequence of str
        The ISO 2631-1 weightings its simulation will apply: the record's own rate must
        cover their frequency range (:func:`seatopt.comfort.history.check_rate`);
        resampling adds no content above the record's own Nyquist frequency.

    Returns
    -------
    InputHistory
        ``t`` from 0 [s] at ``fs``; ``disp`` [m], ``vel`` [m/s], ``acc`` [m/s^2].

    Raises
    ------
    ConfigError
        A bad record (one line naming the file and the column; see the module docstring).
    """
    path = spec.path(base)
    if not (math.isfinite(spec.scale) and spec.scale != 0):
        raise ConfigError("scale must be a finite number other than 0", file=path, field="scale",
                          found=repr(spec.scale))
    if fs is not None and not (math.isfinite(fs) and fs > 0):
        raise ConfigError("the simulation rate must be a finite number > 0 Hz", field="fs",
                          found=repr(fs))
    if not (math.isfinite(warmup) and warmup >= 0):
        raise ConfigError("the warm-up must be >= 0 s", field="warmup", found=repr(warmup))
    t, values = _read(spec, path)
    rate = _uniform(t, path)
    for w in weightings:
        check_rate(rate, w, f"the record's own rate ({t.size} time stamps)", "time", file=path)
    if not spec.highpass < rate / 2:
        raise ConfigError(f"the high-pass at {spec.highpass:g} Hz is not below the record's "
                          f"Nyquist frequency {rate / 2:.6g} Hz (it would remove everything)",
                          file=path, field="highpass", expected=f"below {rate / 2:.6g} Hz")
    with np.errstate(over="ignore"):
        values = values * spec.scale
    if not np.isfinite(values).all():
        raise ConfigError(f"scale {spec.scale!r} takes the record's values beyond the "
                          "floating-point range", file=path, field="scale")
    duration = t.size / rate
    if duration < warmup + MIN_EVALUATED:
        raise ConfigError(f"the record lasts {duration:.6g} s, too short for the warm-up of "
                          f"{warmup:g} s", file=path, field="warmup",
                          expected=f"at least {warmup + MIN_EVALUATED:g} s "
                                   f"(warm-up + {MIN_EVALUATED:g} s)")
    out_rate = rate if fs is None else float(fs)
    n_out = int(math.floor((t.size - 1) * out_rate / rate + 1e-9)) + 1
    if n_out > limits.get("record_samples"):
        raise ConfigError(limits.message("record_samples", n_out), file=path)
    disp, vel, acc = integrate(values, rate, spec.quantity, spec.highpass,
                               None if fs is None else out_rate, path=path)
    return InputHistory(np.arange(disp.size) / out_rate, disp, vel, acc, None, out_rate)


def with_warmup(history: InputHistory, warmup: float, fs: float) -> InputHistory:
    """Prepend a periodic history's periodic continuation as its warm-up.

    The history is :func:`seatopt.comfort.history.synthesise`'s; the warm-up is
    ``round(warmup * fs)`` samples, and the times run from 0.

    A simulation started from rest over this warm-up is, at the record's start, close to the
    periodic steady state; a measured record's warm-up is its own start instead.
    """
    N = history.t.size
    nw = int(round(warmup * fs))
    idx = np.arange(-nw, N) % N
    road = None if history.road is None else history.road[idx]
    return InputHistory(np.arange(idx.size) / fs, history.disp[idx], history.vel[idx],
                        history.acc[idx], road, float(fs))
