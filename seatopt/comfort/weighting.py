"""Frequency weightings of ISO 2631-1:1997 (and ISO 8041, BS 6841) from their analogue form.

With ``s = j*2*pi*f`` and ``w_i = 2*pi*f_i``, every weighting is the product

* band-limiting high pass ``Hh = s^2 / (s^2 + w1*s/Q1 + w1^2)``, ``Q1 = 1/sqrt(2)``,
* band-limiting low pass ``Hl = w2^2 / (s^2 + w2*s/Q2 + w2^2)``, ``Q2 = 1/sqrt(2)``,
* acceleration–velocity transition ``Ht = (1 + s/w3) / (1 + s/(Q4*w4) + s^2/w4^2)``,
* upward step ``Hs = (s^2 + w5*s/Q5 + w5^2) / (s^2 + w6*s/Q6 + w6^2)``,

times a gain ``K`` (ISO 2631-1:1997 Annex A; the same parameters in ISO 8041).
A corner frequency of ``inf`` removes its part of the factor (``f3 = inf``: the numerator
of ``Ht`` is 1; ``f4 = inf``: its denominator is 1; ``f5 = f6 = inf``: ``Hs = 1``). The
upward step has gain ``(f5/f6)^2`` at 0 Hz and 1 at high frequency.

Parameters: the ISO 8041 table as reproduced in the Larson Davis HVM200 manual; Rimell and
Mansfield, Industrial Health 45 (2007) 512 and its erratum (Industrial Health 48, 2010);
``Wb`` from BS 6841:1987. The tests check them against ISO 2631-1 Table 3 (``Wk``) and
published values at 100 rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from seatopt.errors import ConfigError

INF = math.inf
Q_BAND = 1 / math.sqrt(2)


@dataclass(frozen=True)
class Weighting:
    """The analogue parameters of one frequency weighting (frequencies in Hz)."""

    name: str
    use: str
    f1: float
    f2: float
    f3: float
    f4: float
    q4: float
    f5: float = INF
    q5: float = 1.0
    f6: float = INF
    q6: float = 1.0
    k: float = 1.0

    def _factors(self) -> tuple[list[np.ndarray], list[np.ndarray]]:
        w = {i: 2 * np.pi * getattr(self, f"f{i}") for i in range(1, 7)}
        num = [np.array([1.0, 0.0, 0.0]), np.array([w[2] ** 2])]
        den = [np.array([1.0, w[1] / Q_BAND, w[1] ** 2]), np.array([1.0, w[2] / Q_BAND, w[2] ** 2])]
        num.append(np.array([1 / w[3], 1.0]) if math.isfinite(self.f3) else np.array([1.0]))
        den.append(np.array([1 / w[4] ** 2, 1 / (self.q4 * w[4]), 1.0]) if math.isfinite(self.f4)
                   else np.array([1.0]))
        if math.isfinite(self.f5) and math.isfinite(self.f6):
            num.append(np.array([1.0, w[5] / self.q5, w[5] ** 2]))
            den.append(np.array([1.0, w[6] / self.q6, w[6] ** 2]))
        return num, den

    def response(self, freq_hz: ArrayLike) -> np.ndarray:
        """Complex weighting ``H(j*2*pi*f)`` at ``freq_hz`` [Hz] (any shape), dimensionless."""
        s = 2j * np.pi * np.asarray(freq_hz, float)
        out = np.full(s.shape, self.k, complex)
        for a, b in zip(*self._factors(), strict=True):
            # Horner's rule per factor: each factor is well scaled on its own.
            out *= np.polyval(a, s) / np.polyval(b, s)
        return out

    def zpk(self) -> tuple[np.ndarray, np.ndarray, float]:
        """Zeros, poles [rad/s] and gain of ``H(s)``."""
        num, den = self._factors()
        z = np.concatenate([np.roots(a) for a in num])
        p = np.concatenate([np.roots(b) for b in den])
        gain = self.k * np.prod([a[0] for a in num]) / np.prod([b[0] for b in den])
        return z, p, float(gain)

    def sos(self, fs: float) -> np.ndarray:
        """Digital second-order sections by the bilinear transform at ``fs`` [Hz].

        No pre-warping: the digital response at ``f`` is the analogue one at
        ``(fs/pi)*tan(pi*f/fs)``, within 1% of ``f`` below ``fs/18``.
        """
        import scipy.signal  # lazy: the spectral metrics do not need it

        z, p, k = self.zpk()
        zd, pd_, kd = scipy.signal.bilinear_zpk(z, p, k, fs)
        return scipy.signal.zpk2sos(zd, pd_, kd)


# ISO 2631-1:1997 Annex A / ISO 8041 (Wb: BS 6841:1987). Frequencies in Hz.
WEIGHTINGS: dict[str, Weighting] = {w.name: w for w in (
    Weighting("Wk", "vertical (z) at the seat surface, feet; ISO 2631-1", 0.4, 100, 12.5, 12.5, 0.63,
              2.37, 0.91, 3.35, 0.91),
    Weighting("Wd", "horizontal (x, y) at the seat surface; ISO 2631-1", 0.4, 100, 2.0, 2.0, 0.63),
    Weighting("Wf", "motion sickness (z); ISO 2631-1", 0.08, 0.63, INF, 0.25, 0.86,
              0.0625, 0.80, 0.10, 0.80),
    Weighting("Wc", "seat back (x); ISO 2631-1", 0.4, 100, 8.0, 8.0, 0.63),
    Weighting("We", "rotational (all directions); ISO 2631-1", 0.4, 100, 1.0, 1.0, 0.63),
    Weighting("Wj", "head, recumbent (x); ISO 2631-1", 0.4, 100, INF, INF, 1.0, 3.75, 0.91, 5.32, 0.91),
    Weighting("Wb", "vertical, rail vehicles; BS 6841", 0.4, 100, 16.0, 16.0, 0.55, 2.5, 0.9, 4.0, 0.95,
              1.024),
)}


def get(name: str) -> Weighting:
    """Return the weighting called ``name`` (``Wk``, ``Wd``, ...); ValueError if unknown."""
    try:
        return WEIGHTINGS[name]
    except KeyError:

        raise ConfigError(f"unknown frequency weighting {name!r}",
                          expected=f"one of {', '.join(WEIGHTINGS)}") from None


def weighting(name: str, freq_hz: ArrayLike) -> np.ndarray:
    """Complex frequency weighting ``name`` at ``freq_hz`` [Hz], dimensionless.

    Parameters
    ----------
    name : str
        ``Wk``, ``Wd``, ``Wf``, ``Wc``, ``We``, ``Wj`` or ``Wb``.
    freq_hz : array_like
        Frequencies [Hz], any shape.

    Returns
    -------
    ndarray, complex, the shape of ``freq_hz``
    """
    return get(name).response(freq_hz)


def weighting_magnitude(name: str, freq_hz: ArrayLike) -> np.ndarray:
    """``|W(f)|`` of weighting ``name`` at ``freq_hz`` [Hz], dimensionless."""
    return np.abs(weighting(name, freq_hz))


def apply_weighting(name: str, signal: np.ndarray, fs: float) -> np.ndarray:
    """Filter an acceleration history [m/s^2] sampled at ``fs`` [Hz] by weighting ``name``.

    The analogue weighting is discretised by the bilinear transform (:meth:`Weighting.sos`)
    and applied causally from rest along the last axis.
    """
    import scipy.signal

    return scipy.signal.sosfilt(get(name).sos(fs), np.asarray(signal, float), axis=-1)
