"""Sweep files (``configs/sweeps/``): base experiments and axes over dotted config fields."""

from __future__ import annotations

import math
import re
from typing import Any, Literal

import pydantic
from pydantic import ConfigDict, Field, field_validator, model_validator

from seatopt.config import limits
from seatopt.config.base import LocatedError, Strict, folder_name
from seatopt.config.overrides import BOOKKEEPING

SWEEP_FORBIDDEN_FIELDS = BOOKKEEPING  # the sweep names the points; seeds are its own
_DOTTED_RE = r"[A-Za-z_][A-Za-z0-9_]*(\.([A-Za-z0-9_]+|\*))*"  # '*': every key at that level
MAX_SWEEP_VALUES = 10_000


def _clean_number(v: float) -> float | int:
    """``v`` rounded to 12 significant digits: 0.1 * 3 is 0.3, not 0.30000000000000004."""
    return float(f"{v:.12g}")


class Range(Strict):
    """Values ``from, from + step, ..., to`` (inclusive).

    ``to - from`` must be a whole number of steps. Integers stay integers when all three
    are integers.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False,
                              populate_by_name=True)

    start: float = Field(alias="from")
    to: float
    step: float = Field(gt=0)

    @model_validator(mode="after")
    def _whole_steps(self) -> Range:
        span = (self.to - self.start) / self.step
        if not math.isfinite(span):  # a step so small that the count overflows (5e-324)
            raise ValueError(f"the range from {self.start:g} to {self.to:g} in steps of "
                             f"{self.step:g} holds more than {MAX_SWEEP_VALUES} values")
        n = round(span)
        if span < -1e-9:
            raise ValueError(f"'to' ({self.to:g}) must not be below 'from' ({self.start:g})")
        if abs(span - n) > 1e-9 * max(1.0, abs(span)):
            raise ValueError(f"to - from = {self.to - self.start:g} is not a whole number of steps "
                             f"of {self.step:g}")
        if n + 1 > MAX_SWEEP_VALUES:
            raise ValueError(f"the range holds {n + 1} values, more than {MAX_SWEEP_VALUES}")
        return self

    def size(self) -> int:
        """Return how many values the range holds (without making them)."""
        return round((self.to - self.start) / self.step) + 1

    def values(self) -> list[float | int]:
        """Return the range's values, counted in whole steps (no accumulated rounding)."""
        n = round((self.to - self.start) / self.step)
        if all(float(v).is_integer() for v in (self.start, self.to, self.step)):
            return [int(self.start) + i * int(self.step) for i in range(n + 1)]
        return [_clean_number(self.start + i * self.step) for i in range(n + 1)]


class Sweep(Strict):
    """A sweep file (``configs/sweeps/``): base experiments and axes over dotted fields.

    Every point is ``base experiment + set + one value per axis`` (the product of the
    axes, or their values taken side by side with ``mode: zip``). A ``*`` in a field path
    stands for every key at that level of the base experiment (``variables.*.scale``: the
    bounds' scale of every variable at once). Sweeping
    ``objective.w1`` without ``objective.w2`` sets ``w2 = 1 - w1`` (and the other way
    round), unless the other weight is an axis too or given in ``set``.
    """

    name: str
    description: str = ""
    experiments: list[str] = Field(min_length=1, description="experiment names in configs/experiments "
                                   "or paths relative to this file")
    axes: dict[str, list[Any] | Range] = Field(
        min_length=1, description="dotted config field -> a list of values or {from, to, step}")
    mode: Literal["product", "zip"] = "product"
    set: dict[str, Any] = Field(default_factory=dict, description="dotted field -> value, for "
                                "every point (the command line's --set wins)")
    seeds: list[int] | None = Field(default=None, min_length=1)
    output: str = Field(default="runs/sweeps", description="the sweep goes to <output>/<name>/")

    _name = field_validator("name")(classmethod(lambda cls, v: folder_name(v)))

    @field_validator("axes", mode="before")
    @classmethod
    def _ranges(cls, value: Any) -> Any:
        if not isinstance(value, dict):
            return value
        out = {}
        for key, v in value.items():
            if isinstance(v, dict):
                try:
                    v = Range.model_validate(v, strict=True)
                except pydantic.ValidationError as exc:
                    err = exc.errors(include_url=False)[0]
                    msg = err["msg"].removeprefix("Value error, ")
                    if err["type"] == "missing":
                        msg = "required key is missing"
                    elif err["type"] == "extra_forbidden":
                        msg = "unknown key (misspelled?); allowed here: from, to, step"
                    raise LocatedError((key, *err["loc"]), f"range: {msg}") from None
            elif not isinstance(v, list):
                raise LocatedError((key,), f"an axis is a list of values or {{from, to, step}}, found {v!r}")
            out[key] = v
        return out

    @field_validator("axes", "set")
    @classmethod
    def _fields(cls, value: dict, info: pydantic.ValidationInfo) -> dict:
        for key, v in value.items():
            if not re.fullmatch(_DOTTED_RE, key):
                raise LocatedError((key,), f"{key!r} is not a dotted field path (e.g. objective.w1, "
                                           "variables.*.scale)")
            if key in SWEEP_FORBIDDEN_FIELDS or key.startswith("optimizer.seeds."):
                raise LocatedError((key,), f"{key!r} cannot be swept or set here (the sweep names the "
                                           "points and their folders; seeds are 'seeds:' or --seeds)")
            if info.field_name == "axes" and isinstance(v, list):
                if not v:
                    raise LocatedError((key,), "an axis needs at least one value")
                if len(v) > MAX_SWEEP_VALUES:
                    raise LocatedError((key,), f"more than {MAX_SWEEP_VALUES} values")
        return value

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, v: list[int] | None) -> list[int] | None:
        if v is not None and (len(set(v)) != len(v) or any(s < 0 for s in v)):
            raise ValueError("seeds must be distinct and >= 0")
        return v

    @model_validator(mode="after")
    def _zip_lengths(self) -> Sweep:
        sizes = [axis.size() if isinstance(axis, Range) else len(axis) for axis in self.axes.values()]
        n = len(self.experiments) * (math.prod(sizes) if self.mode == "product" else max(sizes))
        if n > limits.get("sweep_points"):  # before any point is made (10^8 points: a MemoryError)
            raise LocatedError(("axes",), limits.message("sweep_points", n))
        if self.mode == "zip":
            lengths = {k: len(self.values(k)) for k in self.axes}
            if len(set(lengths.values())) > 1:
                first = next(iter(lengths))
                other = next(k for k, n in lengths.items() if n != lengths[first])
                raise LocatedError(("axes", other), f"mode: zip needs axes of one length; {first} has "
                                                    f"{lengths[first]} values, {other} has {lengths[other]}")
        return self

    def values(self, field: str) -> list[Any]:
        """Return the values of one axis, ranges expanded."""
        axis = self.axes[field]
        return axis.values() if isinstance(axis, Range) else list(axis)
