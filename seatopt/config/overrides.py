"""Overrides: dotted config fields set from outside the file, by one rule everywhere.

They come from ``--set``, a sweep's axes and ``set``, and the API's ``overrides=``.

* A value replaces the field at its dotted path (``objective.grid.df``) before validation;
  it was written in no file, so an error it causes names the override, not a line.
* Weights follow each other: ``objective.w1`` alone sets ``objective.w2 = 1 - w1`` (and the
  other way round), unless both are given (:func:`with_weights`).
* A run whose overrides change its numbers is named after them (:func:`run_name`):
  ``<experiment>__<field>_<value>__...``, the rule that names a sweep's points
  (:func:`point_name`). Seeds, the output folder, the description and an explicit
  ``name`` do not rename.
"""

from __future__ import annotations

import hashlib
import json
import re
from typing import Any

import numpy as np

from seatopt.config.yamlio import Lines
from seatopt.errors import ConfigError, SeatoptError

WEIGHTS = ("objective.w1", "objective.w2")
BOOKKEEPING = ("name", "output", "description", "optimizer.seeds")  # they change no number
MAX_NAME = 150  # longer names are shortened with a hash of their values


def with_weights(values: dict[str, Any]) -> dict[str, Any]:
    """Set the other weight to 1 minus the one given alone.

    Parameters
    ----------
    values : dict
        Overrides, dotted field -> value.

    Returns
    -------
    dict
        ``values`` with ``objective.w2`` (or ``w1``) added, rounded to 12 significant digits
        so that 1 - 0.7 is 0.3.
    """
    out = dict(values)
    for mine, other in (WEIGHTS, WEIGHTS[::-1]):
        v = values.get(mine)
        if mine in values and other not in values and isinstance(v, (int, float)) \
                and not isinstance(v, bool):
            out[other] = float(f"{1 - v:.12g}")
    return out


def apply(data: dict, lines: Lines, overrides: dict[str, Any],
          file: str | None) -> dict[tuple, int | tuple[str | None, int | None]]:
    """Set ``overrides`` (dotted path -> value) in the mapping ``data``, in place.

    Parameters
    ----------
    data : dict
        The file's mapping.
    lines : Lines
        Where its fields were written.
    overrides : dict
        Dotted field -> value.
    file : str or None
        The file overridden.

    Returns
    -------
    Lines
        The field lines without those of the overridden fields: a value from outside was
        written on no line (``file`` stays the file it overrides).
    """
    out = dict(lines)
    for dotted, value in overrides.items():
        path = tuple(dotted.split("."))
        out = {k: v for k, v in out.items() if tuple(k[:len(path)]) != path}
        out[path] = (file, None)
        node = data
        for k in path[:-1]:
            node = node.setdefault(k, {})
            if not isinstance(node, dict):
                raise ConfigError("cannot set a field inside a non-mapping", field=f"--set {dotted}",
                                  file=file)
        node[path[-1]] = value
    return out


def matches(pattern: str, field: str) -> bool:
    """Whether ``field`` lies on (above or below) the dotted path ``pattern`` (``*``: any key)."""
    a, b = pattern.split("."), field.split(".")
    return all(x == y or x == "*" for x, y in zip(a, b, strict=False))


def culprit(exc: SeatoptError, keys: list[str]) -> str | None:
    """Return the first of ``keys`` (overridden fields) the located error ``exc`` is about."""
    field = (exc.field or "").removeprefix("--set ")
    return next((k for k in keys if field and matches(k, field)), None)


def blamed(exc: SeatoptError, key: str) -> ConfigError:
    """Report ``exc`` against the override ``key`` (``--set key``), not a line of a file."""
    err = ConfigError(exc.message, file=exc.file, field=f"--set {key}", expected=exc.expected,
                      found=exc.found)
    err.override = key
    return err


def _fmt(value: Any) -> str:
    """Write a value as it appears in a folder name."""
    if isinstance(value, bool) or value is None:
        return str(value).lower()
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return np.format_float_positional(value, trim="-")
    if isinstance(value, (list, tuple)):
        return "-".join(_fmt(v) for v in value)
    if isinstance(value, dict):
        return "-".join(f"{k}-{_fmt(v)}" for k, v in value.items())
    return str(value)


def point_name(base: str, values: dict[str, Any]) -> str:
    """``<base>__<field>_<value>__...``: a folder name that says which fields were set to what."""
    text = "__".join([base, *(f"{k.replace('*', 'all')}_{_fmt(v)}" for k, v in values.items())])
    text = re.sub(r"[^A-Za-z0-9_.-]", "_", text)
    if len(text) > MAX_NAME:
        digest = hashlib.sha256(json.dumps(values, sort_keys=True, default=str).encode()).hexdigest()[:10]
        text = f"{text[:MAX_NAME - 12]}__{digest}"
    return text


def run_name(base: str, overrides: dict[str, Any]) -> str:
    """Name a run of experiment ``base`` under ``overrides``.

    Parameters
    ----------
    base : str
        The experiment's name.
    overrides : dict
        Dotted field -> value.

    Returns
    -------
    str
        ``base`` itself when they change no number (or ``name`` when they name the run),
        else :func:`point_name` of those that do, in the order of their fields (the same
        overrides given in another order: the same run).
    """
    if "name" in overrides:
        return overrides["name"]
    changed = {k: v for k, v in sorted(overrides.items())
               if k not in BOOKKEEPING and not k.startswith("optimizer.seeds.")}
    return point_name(base, changed) if changed else base
