"""The schema of an experiment's objective.

The frequency grid, terms (an output, a band or load case, an aggregate of
:data:`seatopt.config.registry.AGGREGATES`, a weight), the paper's w1/w2/bands shorthand
translated into terms, and the objective itself.
"""

from __future__ import annotations

import copy
import json
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
import numpy.typing as npt
import pydantic
from pydantic import BaseModel, ConfigDict, Field, model_validator

from seatopt.config import limits
from seatopt.config.base import LocatedError, Strict, _check_name, validate_located
from seatopt.config.registry import AGGREGATES


class Band(Strict):
    """A frequency band [Hz] and the output whose transmissibility it aggregates."""

    output: str
    fmin: float = Field(ge=0)
    fmax: float = Field(gt=0)

    @model_validator(mode="after")
    def _order(self) -> Band:
        if self.fmin >= self.fmax:
            raise ValueError(f"fmin {self.fmin} must be below fmax {self.fmax}")
        return self


#: What a frequency [Hz] must be beside finite and >= 0: above about 2.1e153 Hz,
#: ``omega^2 = (2 pi f)^2`` [rad^2/s^2] overflows to inf and ``K - omega^2 M`` is not finite.
FREQUENCY_EXPECTED = (f"a frequency whose omega^2 = (2 pi f)^2 is finite (at most about "
                      f"{np.sqrt(np.finfo(float).max) / (2 * np.pi):.3g} Hz)")


def omega_squared_overflows(freq_hz: npt.ArrayLike) -> np.ndarray:
    """Where ``omega^2 = (2 pi f)^2`` [rad^2/s^2] of the frequencies ``freq_hz`` [Hz] is not finite.

    Parameters
    ----------
    freq_hz : array_like
        Finite frequencies [Hz].

    Returns
    -------
    ndarray of bool
        True where the square overflows (:data:`FREQUENCY_EXPECTED`), same shape.
    """
    with np.errstate(over="ignore"):
        return ~np.isfinite((2 * np.pi * np.asarray(freq_hz, dtype=float)) ** 2)


class Grid(Strict):
    """The frequency grid [Hz]: ``fmin, fmin + df, ..., fmax``."""

    fmin: float = Field(default=0.5, ge=0)
    fmax: float = Field(default=20.0, gt=0)
    df: float = Field(default=0.005, gt=0)

    @model_validator(mode="after")
    def _order(self) -> Grid:
        if self.fmin >= self.fmax:
            raise ValueError(f"fmin {self.fmin} must be below fmax {self.fmax}")
        # Before any array is made: df = 1e-8 would ask for 2e9 points.
        n = (self.fmax - self.fmin) / self.df + 1
        if not n <= limits.get("grid_points"):
            raise LocatedError(("df",), limits.message("grid_points", int(min(n, 1e300))))
        if omega_squared_overflows(self.fmax):
            raise LocatedError(("fmax",), "fmax too high: omega^2 overflows; expected "
                               + FREQUENCY_EXPECTED, f"{self.fmax:g} Hz")
        return self

    def points(self) -> np.ndarray:
        """Return the grid's frequencies [Hz], ``fmin + k * df`` up to ``fmax`` inclusive."""
        n = int(np.floor((self.fmax - self.fmin) / self.df + 1e-9)) + 1
        return self.fmin + self.df * np.arange(n)

    def check_band(self, band: tuple[float, float] | None, loc: tuple, what: str = "band") -> None:
        """Refuse, at the field ``loc``, a band [Hz] that lies outside the grid."""
        if band is not None and (band[0] < self.fmin - 1e-12 or band[1] > self.fmax + 1e-12):
            raise LocatedError(loc, f"{what} [{band[0]}, {band[1]}] Hz lies outside the grid "
                                    f"[{self.fmin}, {self.fmax}] Hz")


TERM_FIELDS = ("output", "aggregate", "band", "load", "weight", "occupants", "max", "min")


def _pair(value: Any) -> Any:
    """Turn a list of two into a tuple, as in a file's JSON form.

    The objective's shorthand is translated in Python, where strict validation would
    refuse a list.
    """
    return tuple(value) if isinstance(value, list) else value


class Term(BaseModel):
    """One term of an objective or one constraint.

    An output, where it is evaluated, an aggregate, a weight, and for a constraint a limit.

    The keys other than :data:`TERM_FIELDS` are the aggregate's own options, validated by
    the option model registered with it (:mod:`seatopt.config.registry`).
    """

    model_config = ConfigDict(extra="allow", frozen=True, allow_inf_nan=False)

    output: str = Field(description="a model output, or one the experiment defines in 'outputs'")
    aggregate: str = Field(default="rms", description="a name in seatopt.config.registry.AGGREGATES")
    band: Annotated[tuple[float, float] | None, pydantic.BeforeValidator(_pair)] = Field(
        default=None, description="[fmin, fmax] Hz: the grid points a frequency term aggregates")
    load: str | None = Field(default=None, description="a load case name, for a static term")
    weight: float = Field(default=1.0, ge=0, description="weight in the objective's sum")
    occupants: Literal["mean", "worst"] | None = Field(
        default=None, description="over the occupants (default: the occupants' aggregate; "
        "'worst' for a constraint)")
    max: float | None = Field(default=None, description="constraint: the term must be <= max")
    min: float | None = Field(default=None, description="constraint: the term must be >= min")
    _options: Any = pydantic.PrivateAttr(default=None)

    @model_validator(mode="after")
    def _aggregate_options(self) -> Term:
        agg = AGGREGATES.check(self.aggregate, ("aggregate",))
        extra = dict(self.model_extra or {})
        try:
            self._options = agg.options.model_validate_json(json.dumps(extra, allow_nan=True),
                                                            strict=True)
        except pydantic.ValidationError as exc:
            first = exc.errors(include_url=False)[0]
            loc = tuple(first["loc"])
            if first["type"] == "extra_forbidden":
                allowed = sorted(set(TERM_FIELDS) | set(agg.options.model_fields))
                raise LocatedError(loc, f"unknown key (misspelled?); allowed for aggregate "
                                        f"{self.aggregate!r}: {', '.join(allowed)}") from None
            if first["type"] == "missing":
                raise LocatedError(loc, f"required key is missing (aggregate {self.aggregate!r})") from None
            inner = first.get("ctx", {}).get("error")
            if isinstance(inner, LocatedError):  # e.g. a field of the input inside the options
                raise LocatedError(loc + inner.loc, str(inner), inner.found) from None
            raise LocatedError(loc, first["msg"].removeprefix("Value error, ")) from None
        if self.band is not None and not 0 <= self.band[0] < self.band[1]:
            raise LocatedError(("band",), f"band [{self.band[0]}, {self.band[1]}] Hz: need 0 <= fmin < fmax")
        if agg.domain == "time":
            for key in ("band", "load"):
                if getattr(self, key) is not None:
                    raise LocatedError((key,), f"aggregate {self.aggregate!r} is computed from a "
                                               f"time-domain simulation: no {key}")
        elif agg.domain == "frequency":
            if self.load is not None:
                raise LocatedError(("load",), f"aggregate {self.aggregate!r} is a frequency aggregate; "
                                              "'load' is for static ones (abs, value)")
            if self.band is None and agg.points is None:
                raise LocatedError(("band",), f"aggregate {self.aggregate!r} needs band: [fmin, fmax] (Hz)")
        else:
            if self.load is None:
                raise LocatedError(("load",), f"aggregate {self.aggregate!r} is static: name a load case")
            if self.band is not None:
                raise LocatedError(("band",), f"aggregate {self.aggregate!r} is static: no band")
        return self

    @property
    def options(self) -> Any:
        """The validated options of the term's aggregate."""
        return self._options

    @property
    def domain(self) -> str:
        """The aggregate's own domain (``frequency``, ``static`` or ``time``).

        A resolved experiment says where each term is evaluated (:attr:`Resolved.domains`: a
        frequency aggregate with a time-domain form goes to the time domain on a model
        with end stops or friction, or for a record input).
        """
        return AGGREGATES[self.aggregate].domain

    @property
    def limit(self) -> tuple[str, float] | None:
        """``("max", value)`` or ``("min", value)`` for a constraint, else None."""
        if self.max is not None:
            return ("max", self.max)
        if self.min is not None:
            return ("min", self.min)
        return None


def check_term_names(value: dict) -> dict:
    """Check every key of ``value`` as a term name (a located error at the first bad one)."""
    for name in value:
        try:
            _check_name(name, "term")
        except ValueError as exc:
            raise LocatedError((name,), str(exc)) from None
    return value


# The shorthand of a weighted sum of two band terms, the form of the paper's Eq. 7 / Eq. 8:
# ``w1 * agg(horizontal band) + w2 * agg(vertical band)``. It is a translation into terms.
SHORTHAND = ("w1", "w2", "aggregate", "bands")


class _Shorthand(Strict):
    """What the shorthand's keys must be (validated before translation)."""

    w1: float = Field(ge=0, le=1, description="weight of the horizontal band")
    w2: float = Field(ge=0, le=1, description="weight of the vertical band")
    aggregate: Literal["rms", "max"] = "rms"
    bands: dict[Literal["horizontal", "vertical"], Band]


def shorthand_terms(data: dict) -> tuple[dict, dict, dict[str, tuple]]:
    """Translate the shorthand of an objective mapping into plain term mappings.

    ``w1``/``w2`` weigh the ``horizontal``/``vertical`` band; each band becomes one term
    ``<aggregate>_<output>`` (both bands on one output: named ``horizontal`` and
    ``vertical``), horizontal first. The other aggregate of each band (the max of an RMS
    objective, the RMS of a max one) goes to the report, named alike.

    Parameters
    ----------
    data : dict
        The objective as written (``w1``, ``w2``, ``aggregate``, ``bands``, ``grid``).

    Returns
    -------
    terms, report : dict
        ``{name: term mapping}``, in evaluation order.
    origins : dict
        ``{name: ("bands", direction)}``: where each term was written.

    Raises
    ------
    LocatedError
        A shorthand key that is missing or invalid, or a band outside the grid.
    """
    given = {k: data[k] for k in SHORTHAND if k in data}
    for name in ("w1", "w2"):
        if name not in given:
            raise LocatedError((name,), "required key is missing (or give terms)")
    sh = validate_located(_Shorthand, given)
    if abs(sh.w1 + sh.w2 - 1) > 1e-9:
        raise LocatedError((), f"w1 + w2 must be 1, found {sh.w1} + {sh.w2} = {sh.w1 + sh.w2:g}")
    for d in ("horizontal", "vertical"):
        if d not in sh.bands:
            raise LocatedError(("bands",), f"bands.{d} is missing")
    try:  # the grid's own errors are reported by the grid
        g = Grid.model_validate_json(json.dumps(data.get("grid") or {}, allow_nan=True), strict=True)
        for d, b in sh.bands.items():
            g.check_band((b.fmin, b.fmax), (), f"bands.{d}")
    except pydantic.ValidationError:
        pass
    one_output = sh.bands["horizontal"].output == sh.bands["vertical"].output
    other = "max" if sh.aggregate == "rms" else "rms"
    terms, report, origins = {}, {}, {}
    directions: tuple[tuple[Literal["horizontal", "vertical"], float], ...] = (
        ("horizontal", sh.w1), ("vertical", sh.w2))
    for d, w in directions:
        b = sh.bands[d]
        band = {"output": b.output, "band": [b.fmin, b.fmax]}
        name = d if one_output else f"{sh.aggregate}_{b.output}"
        extra = f"{other}_{d if one_output else b.output}"
        terms[name] = {**band, "aggregate": sh.aggregate, "weight": w}
        report[extra] = {**band, "aggregate": other}
        origins[name] = origins[extra] = ("bands", d)
    return terms, report, origins


def merge_objectives(base: dict, patch: dict) -> dict:
    """Merge objectives for ``extends``: recursively, the extending file winning.

    An objective form given by the extending file replaces the base's other form (terms
    replace the shorthand, and the other way round).
    """
    base = copy.deepcopy(base)
    if "terms" in patch:
        for k in (*SHORTHAND, "terms"):
            base.pop(k, None)
    elif {"w1", "w2"} & set(patch):
        base.pop("terms", None)
        base.pop("combine", None)
    return base


class Objective(Strict):
    """What is minimised, and what a run reports beside it.

    Terms are combined as their weighted sum (``combine: sum``, one objective) or kept as
    a vector (``combine: vector``, one objective per term, for NSGA-II).

    Terms: ``terms: {name: {output, band | load, aggregate, weight, ...}}``.

    Report: ``report: {name: {output, band | load, aggregate, ...}}``: terms without a
    weight that are evaluated and stored with every optimum (``optima.parquet``, the
    sweep table, compare) but do not enter the objective.

    Shorthand (the form of the paper's Eq. 7 / Eq. 8): ``w1``, ``w2`` (``w1 + w2 = 1``),
    ``aggregate`` (``rms`` or ``max``) and ``bands`` (``horizontal`` and ``vertical``:
    ``{output, fmin, fmax}``) are translated before validation
    (:func:`shorthand_terms`): ``y = w1 * agg(horizontal band) + w2 * agg(vertical
    band)`` is two terms, ``<aggregate>_<output>`` of each band, horizontal first, and
    the other aggregate of each band is reported.
    """

    ALSO_ACCEPTED: ClassVar[tuple[str, ...]] = SHORTHAND  # translated before validation

    terms: Annotated[dict[str, Term], pydantic.AfterValidator(check_term_names)] = Field(min_length=1)
    # An objective without a report dumps (and hashes) exactly as before reports existed.
    report: Annotated[dict[str, Term], pydantic.AfterValidator(check_term_names)] = Field(
        default_factory=dict, exclude_if=lambda v: not v,
        description="terms stored with every optimum, not optimised")
    combine: Literal["sum", "vector"] = "sum"
    grid: Grid = Field(default_factory=Grid)

    @model_validator(mode="before")
    @classmethod
    def _translate(cls, data: Any) -> Any:
        if not isinstance(data, dict) or "terms" in data and not set(SHORTHAND) & set(data):
            return data
        if not set(SHORTHAND) & set(data):  # neither form: say what is expected
            unknown = sorted(set(data) - set(cls.model_fields))
            allowed = ", ".join(sorted({*cls.model_fields, *SHORTHAND}))
            if unknown:
                raise LocatedError((unknown[0],), f"unknown key (misspelled?); allowed here: {allowed}")
            raise LocatedError(("terms",), "required key is missing (terms, or the w1/w2/bands form)")
        given = [k for k in SHORTHAND if k in data]
        if "terms" in data:
            raise LocatedError((given[0],), "give either terms or the w1/w2/bands/aggregate form, "
                                            "not both")
        if "combine" in data:
            raise LocatedError(("combine",), "combine needs terms")
        terms, report, _ = shorthand_terms(data)
        written = data.get("report", {})  # beside the translation's (not a mapping: its error)
        report = {**report, **written} if isinstance(written, dict) else written
        return {**{k: v for k, v in data.items() if k not in SHORTHAND}, "terms": terms, "report": report}

    @model_validator(mode="after")
    def _weights(self) -> Objective:
        for section, terms in (("terms", self.terms), ("report", self.report)):
            for name, t in terms.items():
                if t.limit is not None:
                    raise LocatedError((section, name, t.limit[0]), f"an objective {section[:-1]} has no "
                                                                    "limit; put limits under 'constraints'")
                if section == "report" and "weight" in t.model_fields_set:
                    raise LocatedError((section, name, "weight"), "a report entry has no weight: it is "
                                                                  "stored, not optimised")
                self.grid.check_band(t.band, (section, name, "band"))
        clash = sorted(set(self.terms) & set(self.report))
        if clash:
            raise LocatedError(("report", clash[0]), "a report entry and an objective term share this name")
        return self

    @pydantic.field_serializer("report", mode="wrap")
    def _no_weight(self, report: dict[str, Term], handler: Any) -> dict:
        # a report entry has no weight
        return {n: {k: v for k, v in e.items() if k != "weight"} for n, e in handler(report).items()}
