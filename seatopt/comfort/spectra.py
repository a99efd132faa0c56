"""Input spectra as data: one-sided PSDs of the seat frame's motion.

Each spectrum is a validated pydantic spec (``kind`` selects which) with methods returning
the one-sided **acceleration** PSD [(m/s^2)^2/Hz] and **displacement** PSD [m^2/Hz] at given
frequencies [Hz]; they are related by ``G_a(f) = (2*pi*f)^4 * G_z(f)``.

* ``white``: a flat acceleration PSD between ``fmin`` and ``fmax`` (zero outside), given as
  the PSD level or as the unweighted RMS acceleration over the band.
* ``iso8608``: a road of ISO 8608 class A–H (or an explicit ``G_d(n0)``) at a vehicle speed,
  ``G_d(n) = G_d(n0) (n/n0)^-2`` with ``n0 = 0.1`` cycles/m over ``n_min <= n <= n_max``;
  in time frequency ``f = v n``, ``G_z(f) = G_d(n0) n0^2 v / f^2``. The road moves the
  seat frame either as it is (``vehicle: none``, a frame bolted to the road) or through a
  quarter-vehicle filter (``vehicle: golden_car``, or explicit parameters), the frame then
  moving with the sprung mass.
* ``table``: a user PSD table (CSV or Parquet) of frequency and PSD columns, interpolated
  log-log and zero outside the table's range.

Several inputs (e.g. ``z0`` vertical, ``xb`` fore-aft) are treated as uncorrelated.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike
from pydantic import Field, PrivateAttr, model_validator

from seatopt.config import limits
from seatopt.config.base import Strict
from seatopt.errors import ConfigError
from seatopt.io import count_rows, file_digest

N0 = 0.1  # ISO 8608 reference spatial frequency [cycles/m]
# ISO 8608 class geometric means of G_d(n0) [m^3] (class limits are x2 and /2 of these).
ROAD_CLASSES: dict[str, float] = {c: 16e-6 * 4**i for i, c in enumerate("ABCDEFGH")}


def _two_pi_f_4(f: np.ndarray) -> np.ndarray:
    return (2 * np.pi * f) ** 4


class WhiteSpectrum(Strict):
    """Flat acceleration PSD over ``[fmin, fmax]`` Hz, zero outside."""

    kind: Literal["white"]
    spectral: ClassVar[bool] = True  # it has a PSD (a record has not)
    fmin: float = Field(default=0.1, gt=0, description="lowest frequency [Hz]")
    fmax: float = Field(default=80.0, gt=0, description="highest frequency [Hz]")
    psd: float | None = Field(default=None, ge=0, description="level [(m/s^2)^2/Hz]")
    rms: float | None = Field(default=None, ge=0, description="unweighted RMS over the band [m/s^2]")

    @model_validator(mode="after")
    def _level(self) -> WhiteSpectrum:
        if self.fmin >= self.fmax:
            raise ValueError(f"fmin {self.fmin} must be below fmax {self.fmax}")
        if (self.psd is None) == (self.rms is None):
            raise ValueError("give exactly one of psd [(m/s^2)^2/Hz] and rms [m/s^2]")
        try:
            level = self.level
        except OverflowError:
            level = math.inf
        if not math.isfinite(level):
            raise ValueError(f"the level (psd, or rms^2 / (fmax - fmin)) is not a finite number "
                             f"(psd {self.psd}, rms {self.rms} m/s^2)")
        return self

    @property
    def level(self) -> float:
        """The PSD level [(m/s^2)^2/Hz]."""
        if self.psd is not None:
            return self.psd
        assert self.rms is not None  # _level: exactly one of psd and rms
        return self.rms**2 / (self.fmax - self.fmin)

    def acceleration_psd(self, freq_hz: ArrayLike) -> np.ndarray:
        """One-sided acceleration PSD [(m/s^2)^2/Hz] at ``freq_hz`` [Hz]: the level in the band, 0 outside."""
        f = np.asarray(freq_hz, float)
        return np.where((f >= self.fmin) & (f <= self.fmax), self.level, 0.0)

    def displacement_psd(self, freq_hz: ArrayLike) -> np.ndarray:
        """One-sided displacement PSD [m^2/Hz] at ``freq_hz`` [Hz] (0 at 0 Hz)."""
        f = np.asarray(freq_hz, float)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(f > 0, self.acceleration_psd(f) / _two_pi_f_4(f), 0.0)

    @property
    def band_top(self) -> float | None:
        """The top [Hz] of the band the spectrum states: ``fmax``."""
        return float(self.fmax)

    def describe(self) -> str:
        """Describe the spectrum in one line."""
        return f"white acceleration {self.level:.4g} (m/s^2)^2/Hz on {self.fmin:g}-{self.fmax:g} Hz"


class QuarterCar(Strict):
    """A linear quarter-vehicle: sprung mass on a suspension, unsprung mass on a tyre.

    Parameters per unit sprung mass. The defaults are the "Golden Car" of the International
    Roughness Index (Sayers, Gillespie and Queiroz, World Bank Technical Paper 45, 1986;
    ASTM E1926): ``kt/ms = 653 s^-2``, ``ks/ms = 63.3 s^-2``, ``cs/ms = 6.0 s^-1``,
    ``mu/ms = 0.15``, body bounce near 1.2 Hz, wheel hop near 10 Hz.
    """

    name: str = "golden_car"
    kt_per_ms: float = Field(default=653.0, gt=0, description="tyre stiffness / sprung mass [1/s^2]")
    ks_per_ms: float = Field(default=63.3, gt=0, description="suspension stiffness / sprung mass [1/s^2]")
    cs_per_ms: float = Field(default=6.0, ge=0, description="suspension damping / sprung mass [1/s]")
    mu_per_ms: float = Field(default=0.15, gt=0, description="unsprung mass / sprung mass [1]")

    def polynomials(self) -> tuple[np.ndarray, np.ndarray]:
        """``Zs/Zr`` (sprung over road displacement) as polynomials in ``s`` [rad/s]."""
        k1, k2, c, mu = self.kt_per_ms, self.ks_per_ms, self.cs_per_ms, self.mu_per_ms
        num = k1 * np.array([c, k2])
        den = np.polysub(np.polymul([1.0, c, k2], [mu, c, k2 + k1]), np.polymul([c, k2], [c, k2]))
        return num, den

    def transfer(self, freq_hz: ArrayLike) -> np.ndarray:
        """Complex ``Zs/Zr`` at ``freq_hz`` [Hz], dimensionless (1 at 0 Hz)."""
        num, den = self.polynomials()
        s = 2j * np.pi * np.asarray(freq_hz, float)
        return np.polyval(num, s) / np.polyval(den, s)


class RoadSpectrum(Strict):
    """An ISO 8608 road at a vehicle speed, applied to the frame directly or via a vehicle."""

    kind: Literal["iso8608"]
    spectral: ClassVar[bool] = True
    road_class: Literal["A", "B", "C", "D", "E", "F", "G", "H"] | None = Field(
        default=None, description="ISO 8608 class; G_d(n0) is its geometric mean")
    gd_n0: float | None = Field(default=None, gt=0, description="G_d(n0) [m^3] instead of a class")
    speed: float = Field(gt=0, description="vehicle speed [m/s]")
    n_min: float = Field(default=0.011, gt=0, description="lowest spatial frequency [cycles/m]")
    n_max: float = Field(default=2.83, gt=0, description="highest spatial frequency [cycles/m]")
    vehicle: Literal["none", "golden_car"] | QuarterCar = Field(
        default="none", description="'none': the road moves the frame as it is; 'golden_car' or "
        "explicit quarter-car parameters: the frame moves with the sprung mass")

    @model_validator(mode="after")
    def _check(self) -> RoadSpectrum:
        if (self.road_class is None) == (self.gd_n0 is None):
            raise ValueError("give exactly one of road_class (A-H) and gd_n0 [m^3]")
        if self.n_min >= self.n_max:
            raise ValueError(f"n_min {self.n_min} must be below n_max {self.n_max}")
        return self

    @property
    def gd(self) -> float:
        """``G_d(n0)`` [m^3]."""
        if self.road_class:
            return ROAD_CLASSES[self.road_class]
        assert self.gd_n0 is not None  # _check: exactly one of road_class and gd_n0
        return self.gd_n0

    @property
    def quarter_car(self) -> QuarterCar | None:
        """The quarter vehicle the road goes through, or None (the frame on the road)."""
        if self.vehicle == "none":
            return None
        return QuarterCar() if self.vehicle == "golden_car" else self.vehicle

    @property
    def band(self) -> tuple[float, float]:
        """Time-frequency range [Hz] of the road content, ``v * n_min .. v * n_max``."""
        return self.speed * self.n_min, self.speed * self.n_max

    @property
    def band_top(self) -> float | None:
        """None: a road states no top; its content above its vehicle's band is negligible."""
        return None

    def road_displacement_psd(self, freq_hz: ArrayLike) -> np.ndarray:
        """PSD of the road profile under the wheel [m^2/Hz] (before any vehicle)."""
        f = np.asarray(freq_hz, float)
        lo, hi = self.band
        inside = (f >= lo) & (f <= hi)
        with np.errstate(divide="ignore"):
            return np.where(inside, self.gd * N0**2 * self.speed / np.where(inside, f, 1.0) ** 2, 0.0)

    def displacement_psd(self, freq_hz: ArrayLike) -> np.ndarray:
        """PSD of the frame's displacement [m^2/Hz]."""
        g = self.road_displacement_psd(freq_hz)
        qc = self.quarter_car
        return g if qc is None else g * np.abs(qc.transfer(freq_hz)) ** 2

    def acceleration_psd(self, freq_hz: ArrayLike) -> np.ndarray:
        """PSD of the frame's acceleration [(m/s^2)^2/Hz]."""
        f = np.asarray(freq_hz, float)
        return _two_pi_f_4(f) * self.displacement_psd(f)

    def describe(self) -> str:
        """Describe the road, the speed and the vehicle in one line."""
        what = f"class {self.road_class}" if self.road_class else f"G_d(n0) = {self.gd:.4g} m^3"
        how = "on the seat frame as is" if self.quarter_car is None else \
            f"through the quarter car {self.quarter_car.name!r}"
        return f"ISO 8608 road {what} at {self.speed:g} m/s, {how}"


class TableSpectrum(Strict):
    """A PSD table from a CSV or Parquet file (path relative to the config file naming it)."""

    kind: Literal["table"]
    spectral: ClassVar[bool] = True
    file: str
    frequency_column: str = "freq_hz"
    psd_column: str = "psd"
    quantity: Literal["acceleration", "displacement"] = Field(
        default="acceleration", description="acceleration [(m/s^2)^2/Hz] or displacement [m^2/Hz]")
    _f: np.ndarray | None = PrivateAttr(default=None)
    _g: np.ndarray | None = PrivateAttr(default=None)
    _digest: str | None = PrivateAttr(default=None)  # of the file read

    def path(self, base: Path | None) -> Path:
        """Return the table's file, relative to folder ``base`` (the folder of the file naming it)."""
        p = Path(self.file)
        return p if p.is_absolute() or base is None else Path(base) / p

    def prepare(self, base: Path | None = None) -> dict[str, str]:
        """Read and check the table relative to folder ``base``; ``{path: content digest}``."""
        self.load(base)
        assert self._digest is not None  # load sets it
        return {str(self.path(base)): self._digest}

    def load(self, base: Path | None = None) -> TableSpectrum:
        """Read the table (relative to folder ``base``); returns ``self``, ready to use."""
        path = self.path(base)
        import pandas as pd

        if path.is_file():  # count the rows (a Parquet file: its metadata) before reading it whole
            try:
                rows = count_rows(path)
            except Exception as exc:  # an unreadable file or Parquet footer
                raise ConfigError(f"cannot read the PSD table ({exc.__class__.__name__}: {exc})",
                                  file=path) from None
            if rows > limits.get("table_rows"):
                raise ConfigError(limits.message("table_rows", rows), file=path)
        try:
            df = pd.read_parquet(path) if path.suffix == ".parquet" else pd.read_csv(path)
        except FileNotFoundError:
            raise ConfigError("PSD table not found", file=path, field="file") from None
        except Exception as exc:  # unreadable or malformed file
            raise ConfigError(f"cannot read the PSD table ({exc.__class__.__name__}: {exc})",
                              file=path) from None
        for col in (self.frequency_column, self.psd_column):
            if col not in df.columns:
                raise ConfigError(f"column {col!r} is missing", file=path, field=col,
                                  expected=f"columns {self.frequency_column!r} and {self.psd_column!r}",
                                  found=", ".join(map(str, df.columns)))
        try:
            f = df[self.frequency_column].to_numpy(float)
            g = df[self.psd_column].to_numpy(float)
        except (TypeError, ValueError):
            raise ConfigError("the columns must hold numbers", file=path) from None
        if f.size > limits.get("table_rows"):
            raise ConfigError(limits.message("table_rows", f.size), file=path)
        if f.size < 2 or not (np.all(np.isfinite(f)) and np.all(np.isfinite(g))):
            raise ConfigError("the table needs at least two rows of finite numbers", file=path)
        if np.any(f <= 0) or np.any(np.diff(f) <= 0):
            raise ConfigError("frequencies must be > 0 and strictly increasing", file=path,
                              field=self.frequency_column)
        if np.any(g < 0):
            raise ConfigError("a PSD must be >= 0", file=path, field=self.psd_column)
        self._f, self._g = f, g
        self._digest = file_digest(path)
        return self

    def _interp(self, f: np.ndarray) -> np.ndarray:
        tf, tg = self._f, self._g  # set together by load
        if tf is None or tg is None:
            raise RuntimeError("TableSpectrum.load() was not called")
        inside = (f >= tf[0]) & (f <= tf[-1])
        fi = np.where(inside, f, tf[0])
        # log-log interpolation; a zero in the table interpolates to zero next to it
        with np.errstate(divide="ignore"):
            lg = np.log(tg)
        val = np.exp(np.interp(np.log(fi), np.log(tf), lg))
        return np.where(inside, val, 0.0)

    def acceleration_psd(self, freq_hz: ArrayLike) -> np.ndarray:
        """One-sided acceleration PSD [(m/s^2)^2/Hz] at ``freq_hz`` [Hz] (0 outside the table)."""
        f = np.asarray(freq_hz, float)
        g = self._interp(f)
        return g if self.quantity == "acceleration" else _two_pi_f_4(f) * g

    def displacement_psd(self, freq_hz: ArrayLike) -> np.ndarray:
        """One-sided displacement PSD [m^2/Hz] at ``freq_hz`` [Hz] (0 outside the table)."""
        f = np.asarray(freq_hz, float)
        g = self._interp(f)
        if self.quantity == "displacement":
            return g
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(f > 0, g / _two_pi_f_4(f), 0.0)

    @property
    def band_top(self) -> float | None:
        """The table's last frequency [Hz] once it is read (:meth:`load`), else None."""
        return None if self._f is None else float(self._f[-1])

    def describe(self) -> str:
        """Describe the table in one line."""
        return f"{self.quantity} PSD table {self.file}"


Spectrum = Annotated[WhiteSpectrum | RoadSpectrum | TableSpectrum, Field(discriminator="kind")]
