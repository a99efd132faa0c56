"""Target curves as data.

A target is a measured or standardised curve a model output is fitted to or compared with
(``aggregate: fit``, ``seatopt curves --target``).

A target is two files side by side:

* a **table**, CSV (a header row, then numbers) or Parquet, with the columns

  - ``frequency`` [Hz]: strictly increasing, finite, >= 0;
  - ``modulus``: the curve's modulus in the sidecar's ``unit``, finite and > 0 (not subnormal);
  - ``phase`` [deg] (optional): finite, within +-36000 (100 turns); the angle by which the
    quantity leads the input (a lag is negative), any branch (compared modulo 360 degrees);
  - ``lower`` and ``upper`` (optional, both or neither): an envelope (e.g. the range of
    a standard's population), finite with ``0 <= lower <= modulus <= upper``;

* a **sidecar** YAML with the same name and the suffix ``.yaml`` (``sth.csv`` and
  ``sth.yaml``)::

      seatopt_target: 1
      quantity: sth            # sth, transmissibility, response, apparent_mass, impedance,
                               # interface_force
      unit: "1"                # the modulus' unit: 1, kg, N*s/m, N/(m/s^2) ...
      source: "where the values come from (a standard's table, a measurement, synthetic)"
      description: ""          # optional
      output: sth              # optional: the model output the curve is of, when one is meant

The quantity says what kind of model output the curve may be compared with (``sth``,
``transmissibility`` and ``response``: an output of kind ``response``; the biodynamic kinds
by their name) and the unit must be the output's own (:meth:`Model.output_unit`): a
target in kg is never compared with a transmissibility. Every problem is one line naming
the file, the column (and the row: its line in a CSV) and what was expected.

:func:`load_target` reads and checks a target, :func:`write_target` writes one (both
files, atomically). :data:`COLUMNS_TEXT` is the format in one sentence (for the error
of a missing file).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd
import pydantic
import yaml
from pydantic import Field

from seatopt.config import limits
from seatopt.config.base import LocatedError as Located
from seatopt.config.base import Strict, validate
from seatopt.config.yamlio import Dumper, load_yaml
from seatopt.errors import ConfigError
from seatopt.io import check_output_path, count_rows, file_problem, write_table, write_text

FORMAT = 1
SUFFIXES = (".csv", ".parquet")
COLUMNS = ("frequency", "modulus", "phase", "lower", "upper")
COLUMN_UNITS = {"frequency": "Hz", "phase": "deg"}  # modulus, lower, upper: the sidecar's unit
# What a quantity may be compared with: the kind of the model output, and the unit its
# modulus must have (None: the output's own, whatever it is).
QUANTITIES: dict[str, tuple[str, str | None]] = {
    "sth": ("response", "1"), "transmissibility": ("response", "1"), "response": ("response", None),
    "apparent_mass": ("apparent_mass", "kg"), "impedance": ("impedance", "N*s/m"),
    "interface_force": ("interface_force", "N/(m/s^2)"),
}
# [deg] the largest phase magnitude read: 100 turns. A lumped model's phase lags by at most
# 180 degrees per pole pair, so this allows 200 of them; beyond it the number is a unit
# error (1e300 degrees has no value modulo 360: its last bit is worth 1e284 degrees).
MAX_PHASE_DEG = 36000.0
COLUMNS_TEXT = ("a CSV or Parquet table with columns frequency [Hz], modulus, optional phase "
                "[deg], optional lower and upper, and beside it a YAML sidecar of the same name "
                "(.yaml) with seatopt_target: 1, quantity, unit and source")


class Sidecar(Strict):
    """The sidecar of a target table: what the curve is and where it comes from."""

    seatopt_target: Literal[1]
    quantity: Literal["sth", "transmissibility", "response", "apparent_mass", "impedance",
                      "interface_force"]
    unit: str = Field(min_length=1, description="the unit of modulus, lower and upper")
    source: str = Field(min_length=1, description="where the values come from")
    description: str = ""
    output: str = Field(default="", description="the model output the curve is of, when one is "
                        "meant (seatopt curves --target compares that one by default)")

    @pydantic.model_validator(mode="after")
    def _unit(self) -> Sidecar:
        unit = QUANTITIES[self.quantity][1]
        if unit is not None and self.unit != unit:
            raise Located(("unit",), f"quantity {self.quantity!r} is in {unit!r}", repr(self.unit))
        if not self.source.strip():
            raise Located(("source",), "source must say where the values come from")
        return self


@dataclass(frozen=True, eq=False)
class Target:
    """A target curve, read and checked (:func:`load_target`).

    Attributes
    ----------
    file : Path
        The table.
    quantity, unit, source, description, output : str
        From the sidecar (see the module docstring); ``output`` may be empty.
    frequency : ndarray, shape (N,)
        [Hz], strictly increasing.
    modulus : ndarray, shape (N,)
        [:attr:`unit`], > 0.
    phase_deg : ndarray, shape (N,), optional
        [deg]; None when the table has no phase.
    lower, upper : ndarray, shape (N,), optional
        The envelope [:attr:`unit`]; None when the table has none.
    """

    file: Path
    quantity: str
    unit: str
    source: str
    description: str
    frequency: np.ndarray
    modulus: np.ndarray
    phase_deg: np.ndarray | None = None
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None
    output: str = ""

    @property
    def kind(self) -> str:
        """The output kind the target may be compared with (``response``, ...)."""
        return QUANTITIES[self.quantity][0]

    @property
    def has_envelope(self) -> bool:
        """Whether the table has the ``lower`` and ``upper`` envelope."""
        return self.lower is not None

    def columns(self) -> dict[str, np.ndarray]:
        """Return the table's columns present, in :data:`COLUMNS` order."""
        cols = {"frequency": self.frequency, "modulus": self.modulus, "phase": self.phase_deg,
                "lower": self.lower, "upper": self.upper}
        return {k: v for k, v in cols.items() if v is not None}

    def digest(self) -> str:
        """Hash the numbers (bit patterns), the quantity and the unit with SHA-256.

        What a fit term's numbers depend on: it enters the run id in place of the file's
        path.
        """
        h = hashlib.sha256(f"{self.quantity}\0{self.unit}\0".encode())
        for name, col in self.columns().items():
            h.update(f"{name}\0".encode())
            h.update(np.ascontiguousarray(col, dtype=float).tobytes())
        return h.hexdigest()

    def to_pandas(self) -> pd.DataFrame:
        """Return the table as a DataFrame, the columns' units in ``attrs["units"]``."""
        df = pd.DataFrame(self.columns())
        df.attrs["units"] = {c: COLUMN_UNITS.get(c, self.unit) for c in df.columns}
        return df

    def __repr__(self) -> str:
        """Show the quantity, unit, grid, phase and envelope present, file and source."""
        f = self.frequency
        extra = [x for x, v in (("phase", self.phase_deg), ("envelope", self.lower)) if v is not None]
        return (f"Target({self.quantity} [{self.unit}], {f.size} points {f[0]:g}–{f[-1]:g} Hz"
                f"{', with ' + ' and '.join(extra) if extra else ''}; file={str(self.file)!r}; "
                f"source: {self.source})")


def sidecar_path(table: str | Path) -> Path:
    """Return the sidecar of a target table: the same name with the suffix ``.yaml``."""
    return Path(table).with_suffix(".yaml")


def _read_table(path: Path) -> tuple[pd.DataFrame, int]:
    """Read the table, and the line offset of its first data row.

    The offset is 2 for a CSV (the header is line 1) and 0 for Parquet, which has no lines.
    """
    try:
        rows = count_rows(path)  # before the table is read whole
        if rows > limits.get("table_rows"):
            raise ConfigError(limits.message("table_rows", rows), file=path)
        if path.suffix.lower() == ".parquet":
            return pd.read_parquet(path), 0
        return pd.read_csv(path, skipinitialspace=True), 2
    except ConfigError:
        raise
    except Exception as exc:  # unreadable or malformed: the reader's reason, in one line
        reason = " ".join(str(exc).split())[:160] or type(exc).__name__
        raise ConfigError(f"cannot read the target table ({reason})", file=path,
                          expected=COLUMNS_TEXT) from None


def load_target(path: str | Path) -> Target:
    """Read a target table and its sidecar, and check both.

    Parameters
    ----------
    path : str or Path
        The table (``.csv`` or ``.parquet``); its sidecar is :func:`sidecar_path`.

    Returns
    -------
    Target

    Raises
    ------
    ConfigError
        One line naming the file, the column or field (and the line) and what was
        expected: a missing file, an unknown or missing column, a value that is not a
        number or not finite, frequencies not strictly increasing, a modulus <= 0, an
        envelope that does not hold the modulus, a sidecar without quantity, unit or
        source, a unit that is not the quantity's.
    """
    path = Path(path)
    meta = _read_sidecar(path)
    df, first = _read_table(path)
    _check_columns(df, path)
    cols = {c: _numbers(df[c], path, c, first) for c in df.columns}
    _check_curve(cols, path, first, meta.unit)
    return Target(path, meta.quantity, meta.unit, meta.source, meta.description,
                  cols["frequency"], cols["modulus"], cols.get("phase"), cols.get("lower"),
                  cols.get("upper"), meta.output)


def _read_sidecar(path: Path) -> Sidecar:
    """Check that the table ``path`` and its sidecar exist, and return the sidecar, checked."""
    if path.suffix.lower() not in SUFFIXES:
        raise ConfigError(f"a target table is .csv or .parquet, not {path.suffix or 'no suffix'!r}",
                          file=path, expected=COLUMNS_TEXT)
    if problem := file_problem(path):
        raise ConfigError(f"the target table {problem}", file=path, expected=COLUMNS_TEXT)
    side = sidecar_path(path)
    if problem := file_problem(side):
        raise ConfigError(f"the target's sidecar {side.name} {problem}", file=side,
                          expected="seatopt_target: 1, quantity, unit and source beside the table")
    data, lines = load_yaml(side)
    meta: Sidecar = validate(Sidecar, data, file=side, lines=lines)
    return meta


def _check_columns(df: pd.DataFrame, path: Path) -> None:
    """Refuse an unknown or missing column, half an envelope, or a table without rows."""
    unknown = [c for c in df.columns if c not in COLUMNS]
    if unknown:
        raise ConfigError(f"unknown column {unknown[0]!r}", file=path, field=str(unknown[0]),
                          expected=f"columns among {', '.join(COLUMNS)}")
    for c in ("frequency", "modulus"):
        if c not in df.columns:
            raise ConfigError(f"column {c!r} is missing", file=path, field=c, expected=COLUMNS_TEXT,
                              found=", ".join(map(str, df.columns)) or "no columns")
    if ("lower" in df.columns) != ("upper" in df.columns):
        have, miss = ("lower", "upper") if "lower" in df.columns else ("upper", "lower")
        raise ConfigError(f"column {have!r} needs {miss!r}: an envelope has both", file=path,
                          field=miss)
    if len(df) == 0:
        raise ConfigError("the target table has no rows", file=path, expected="at least one row")


def _check_curve(cols: dict[str, np.ndarray], path: Path, first: int, unit: str) -> None:
    """Refuse a curve whose numbers are wrong, naming the first bad row (its line in a CSV).

    Wrong are a negative or non-increasing frequency, a modulus <= 0 and an envelope that
    does not hold the modulus.
    """
    f, m = cols["frequency"], cols["modulus"]

    def bad(c: str, i: int, message: str, expected: str) -> ConfigError:
        return ConfigError(f"{message} (row {i + 1})", file=path, field=c,
                           line=first + i if first else None, expected=expected,
                           found=f"{float(cols[c][i]):g}")

    if (f < 0).any():
        raise bad("frequency", int(np.flatnonzero(f < 0)[0]), "a frequency is negative", ">= 0 Hz")
    steps = np.flatnonzero(np.diff(f) <= 0)
    if steps.size:
        i = int(steps[0]) + 1
        raise bad("frequency", i, f"frequencies must be strictly increasing ({float(f[i - 1]):g} before)",
                  "each frequency above the one before")
    if (m <= 0).any():
        raise bad("modulus", int(np.flatnonzero(m <= 0)[0]), "a modulus is not > 0",
                  f"a modulus > 0 {unit}")
    tiny = float(np.finfo(float).tiny)  # a subnormal modulus: relative errors overflow
    if (m < tiny).any():
        raise bad("modulus", int(np.flatnonzero(m < tiny)[0]), "a modulus is subnormal",
                  f"a modulus >= {tiny:.3g} {unit}")
    phase = cols.get("phase")
    if phase is not None and (np.abs(phase) > MAX_PHASE_DEG).any():
        raise bad("phase", int(np.flatnonzero(np.abs(phase) > MAX_PHASE_DEG)[0]),
                  "a phase is beyond 100 turns (degrees, not another unit?)",
                  f"a phase within +-{MAX_PHASE_DEG:g} deg")
    lower, upper = cols.get("lower"), cols.get("upper")
    if lower is not None and upper is not None:
        for c, wrong, says in (("lower", (lower < 0) | (lower > m), "0 <= lower <= modulus"),
                               ("upper", upper < m, "upper >= modulus")):
            if wrong.any():
                raise bad(c, int(np.flatnonzero(wrong)[0]), "the envelope does not hold the modulus",
                          says)


def _numbers(col: pd.Series, path: Path, name: str, first: int) -> np.ndarray:
    """Return a column as finite floats, or refuse it naming the first bad row.

    A boolean column (Parquet's ``True``), or a cell that is a list (a nested Parquet
    column) is not a number, as the CSV's text ``True`` is not.
    """
    if pd.api.types.is_bool_dtype(col) or col.map(np.ndim).ne(0).any():
        i = 0 if pd.api.types.is_bool_dtype(col) else int(np.flatnonzero(col.map(np.ndim).ne(0))[0])
        raise ConfigError(f"a value is not a number (row {i + 1})", file=path, field=name,
                          line=first + i if first else None, expected="a finite number",
                          found=" ".join(repr(col.iloc[i]).split())[:40])
    values = pd.to_numeric(col, errors="coerce").to_numpy(float)
    wrong = ~np.isfinite(values)
    if wrong.any():
        i = int(np.flatnonzero(wrong)[0])
        raw = col.iloc[i]
        what = ("empty or NaN" if pd.isna(raw) else
                "not a number" if pd.isna(pd.to_numeric(raw, errors="coerce")) else "not finite")
        raise ConfigError(f"a value is {what} (row {i + 1})", file=path, field=name,
                          line=first + i if first else None, expected="a finite number",
                          found=repr(raw if isinstance(raw, str) else float(raw)))
    return values


def write_target(path: str | Path, frequency: Any, modulus: Any, *, quantity: str, unit: str,
                 source: str, phase_deg: Any = None, lower: Any = None, upper: Any = None,
                 description: str = "", output: str = "") -> Target:
    """Write a target table and its sidecar (atomically), and read them back checked.

    Parameters
    ----------
    path : str or Path
        The table, ``.csv`` or ``.parquet``; the sidecar goes beside it.
    frequency, modulus : array_like, shape (N,)
        [Hz] and [``unit``].
    quantity, unit, source, description, output : str
        The sidecar's fields (see the module docstring).
    phase_deg, lower, upper : array_like, shape (N,), optional
        [deg], and the envelope [``unit``].

    Returns
    -------
    Target
        The files as read back by :func:`load_target`.
    """
    path = Path(path)
    if path.suffix.lower() not in SUFFIXES:
        raise ConfigError(f"a target table is .csv or .parquet, not {path.suffix or 'no suffix'!r}",
                          file=path, field="--out")
    cols = {"frequency": frequency, "modulus": modulus, "phase": phase_deg, "lower": lower,
            "upper": upper}
    arrays = {k: np.asarray(v, float).ravel() for k, v in cols.items() if v is not None}
    sizes = {k: a.size for k, a in arrays.items()}
    if len(set(sizes.values())) != 1:
        raise ConfigError("the columns of a target have one length", file=path, field="--out",
                          found=", ".join(f"{k} {n}" for k, n in sizes.items()))
    for k, a in arrays.items():  # the checks of load_target, before anything is written
        _numbers(pd.Series(a), path, k, 0)
    df = pd.DataFrame(arrays)
    _check_columns(df, path)
    _check_curve(arrays, path, 0, unit)
    meta = {"seatopt_target": FORMAT, "quantity": quantity, "unit": unit, "source": source,
            **{k: v for k, v in (("description", description), ("output", output)) if v}}
    validate(Sidecar, meta, file=sidecar_path(path))  # refuse a bad sidecar before writing
    for out in (path, sidecar_path(path)):  # both writable before either is written
        check_output_path(out)
    write_table(df, path, units={c: COLUMN_UNITS.get(c, unit) for c in df.columns},
                metadata={"target": meta})
    head = "# seatopt target: the sidecar of " + path.name + " (what the curve is, its unit, its source)\n"
    write_text(sidecar_path(path), head + yaml.dump(meta, Dumper=Dumper, sort_keys=False, width=100))
    return load_target(path)
