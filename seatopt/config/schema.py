"""The configuration schema, in one place: model files and experiment files.

Both are validated by pydantic with unknown keys rejected. Validation errors are turned
into :class:`~seatopt.errors.SeatoptError` naming the file, the field and the line, by
:func:`validate`.
"""

from __future__ import annotations

import json
import math
import typing
from enum import StrEnum
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import pydantic
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from seatopt.config import limits
from seatopt.config.expr import NAME_RE, parse_coefficient
from seatopt.config.yamlio import Lines, locate
from seatopt.errors import ConfigError, ModelError, SeatoptError


class Strict(BaseModel):
    """Base for every schema class: unknown keys are errors, no silent coercion."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Located(ValueError):
    """A validation error raised by a model-level check, with the field path it is about."""

    def __init__(self, loc: tuple, message: str) -> None:
        super().__init__(message)
        self.loc = loc


def _check_name(name: str, what: str) -> str:
    if not NAME_RE.match(name):
        raise ValueError(f"{what} name {name!r} must be a letter or _ followed by letters, digits or _")
    return name


# --------------------------------------------------------------------------- model files

class ParameterKind(StrEnum):
    """What a parameter is; it fixes the SI unit and the admissible values."""

    mass = "mass"
    inertia = "inertia"
    length = "length"
    stiffness = "stiffness"
    damping = "damping"
    rotational_stiffness = "rotational_stiffness"
    rotational_damping = "rotational_damping"
    acceleration = "acceleration"
    dimensionless = "dimensionless"


UNITS: dict[ParameterKind, str] = {
    ParameterKind.mass: "kg",
    ParameterKind.inertia: "kg*m^2",
    ParameterKind.length: "m",
    ParameterKind.stiffness: "N/m",
    ParameterKind.damping: "N*s/m",
    ParameterKind.rotational_stiffness: "N*m/rad",
    ParameterKind.rotational_damping: "N*m*s/rad",
    ParameterKind.acceleration: "m/s^2",
    ParameterKind.dimensionless: "1",
}
POSITIVE = {ParameterKind.mass, ParameterKind.inertia}
NON_NEGATIVE = {
    ParameterKind.stiffness,
    ParameterKind.damping,
    ParameterKind.rotational_stiffness,
    ParameterKind.rotational_damping,
}


# Magnitudes of a non-zero parameter value [SI]: beyond them M, C, K overflow or lose all
# precision (a spring of 1e13 N/m beside one of 1e2 N/m leaves the latter below rounding).
MAGNITUDE = (1e-12, 1e12)


def check_parameter_value(kind: ParameterKind, value: float) -> str | None:
    """Why ``value`` is not admissible for a parameter of ``kind``, or None."""
    if not math.isfinite(value):
        return f"must be a finite number, found {value!r}"
    if kind in POSITIVE and value <= 0:
        return f"a {kind.value} must be > 0, found {value!r}"
    if kind in NON_NEGATIVE and value < 0:
        return f"a {kind.value} must be >= 0, found {value!r}"
    if value != 0 and not MAGNITUDE[0] <= abs(value) <= MAGNITUDE[1]:
        return (f"must be 0 or of magnitude {MAGNITUDE[0]:g} to {MAGNITUDE[1]:g} in SI units "
                f"(beyond, the matrices overflow or lose all precision), found {value!r}")
    return None


def admissible_mask(kinds: list[ParameterKind], P: np.ndarray) -> np.ndarray:
    """Vectorised :func:`check_parameter_value`: True where ``P[:, j]`` is *not* admissible
    for ``kinds[j]`` (``P`` of shape (B, len(kinds)))."""
    positive = np.array([k in POSITIVE for k in kinds])
    non_negative = np.array([k in NON_NEGATIVE for k in kinds])
    a = np.abs(P)
    return (~np.isfinite(P) | (positive & ~(P > 0)) | (non_negative & (P < 0))
            | ((P != 0) & ((a < MAGNITUDE[0]) | (a > MAGNITUDE[1]))))


Coefficient = float | str


def _check_coefficient(value: Any) -> Any:
    parse_coefficient(value)  # raises ValueError with a readable message
    return value


Coef = Annotated[Coefficient, pydantic.AfterValidator(_check_coefficient)]
Combination = dict[str, Coef]


class Parameter(Strict):
    """A named model parameter, in SI units."""

    value: float
    kind: ParameterKind
    description: str = ""

    @model_validator(mode="after")
    def _admissible(self) -> Parameter:
        problem = check_parameter_value(self.kind, self.value)
        if problem:
            raise ValueError(problem)
        return self

    @property
    def unit(self) -> str:
        return UNITS[self.kind]


class Coordinate(Strict):
    """A degree of freedom or an input motion."""

    kind: Literal["translation", "rotation"] = "translation"
    direction: Literal["vertical", "horizontal", "pitch"]
    description: str = ""

    @property
    def unit(self) -> str:
        return "m" if self.kind == "translation" else "rad"


class QuadraticTerm(Strict):
    """``1/2 * coefficient * (sum_i a_i q_i)^2`` added to the kinetic or potential energy."""

    coefficient: Coef
    of: Combination = Field(min_length=1)
    description: str = ""


class Element(Strict):
    """A spring ``k`` and a damper ``c`` in parallel on ``delta = sum_i a_i q_i + sum_j b_j u_j``."""

    k: Coef | None = None
    c: Coef | None = None
    delta: Combination = Field(min_length=1)
    description: str = ""

    @model_validator(mode="after")
    def _has_k_or_c(self) -> Element:
        if self.k is None and self.c is None:
            raise ValueError("an element needs a spring 'k', a damper 'c', or both")
        return self


class Output(Strict):
    """A response ``sum_i a_i Q_i`` over the named input at unit amplitude."""

    response: Combination = Field(min_length=1)
    input: str
    description: str = ""


class ModelSpec(Strict):
    """A lumped-parameter model of a seated occupant, as written in a model file."""

    name: str
    description: str = ""
    dofs: dict[str, Coordinate] = Field(min_length=1)
    inputs: dict[str, Coordinate] = Field(min_length=1)
    parameters: dict[str, Parameter]
    inertia: dict[str, QuadraticTerm] = Field(min_length=1)
    elements: dict[str, Element] = Field(min_length=1)
    stiffness: dict[str, QuadraticTerm] = Field(default_factory=dict)
    outputs: dict[str, Output] = Field(min_length=1)

    @field_validator("dofs", "inputs", "parameters", "outputs")
    @classmethod
    def _names(cls, value: dict, info: pydantic.ValidationInfo) -> dict:
        for name in value:
            _check_name(name, info.field_name.rstrip("s"))
        return value

    @model_validator(mode="after")
    def _references(self) -> ModelSpec:
        # Cross references: every name used must be defined, in the right namespace.
        for a, b in (("dofs", "inputs"), ("dofs", "parameters"), ("inputs", "parameters")):
            clash = sorted(set(getattr(self, a)) & set(getattr(self, b)))
            if clash:
                raise Located((b, clash[0]), f"name {clash[0]!r} is used in both {a} and {b}")
        params = set(self.parameters)

        def coef_names(loc: tuple, value: Any) -> None:
            unknown = parse_coefficient(value).names() - params
            if unknown:
                raise Located(loc, f"uses undefined parameter(s) {sorted(unknown)}; "
                                   f"defined: {sorted(params)}")

        def combo(loc: tuple, comb: dict, allowed: set[str], what: str) -> None:
            for name, coef in comb.items():
                if name not in allowed:
                    raise Located(loc + (name,), f"{name!r} is not a defined {what} "
                                                 f"(defined: {sorted(allowed)})")
                coef_names(loc + (name,), coef)

        dofs, coords = set(self.dofs), set(self.dofs) | set(self.inputs)
        for section in ("inertia", "stiffness"):
            for name, term in getattr(self, section).items():
                coef_names((section, name, "coefficient"), term.coefficient)
                combo((section, name, "of"), term.of, dofs, "DOF")
        for name, el in self.elements.items():
            for attr in ("k", "c"):
                if getattr(el, attr) is not None:
                    coef_names(("elements", name, attr), getattr(el, attr))
            combo(("elements", name, "delta"), el.delta, coords, "DOF or input")
            if not set(el.delta) & dofs:
                raise Located(("elements", name, "delta"), "the element moves no DOF")
        for name, out in self.outputs.items():
            combo(("outputs", name, "response"), out.response, dofs, "DOF")
            if out.input not in self.inputs:
                raise Located(("outputs", name, "input"), f"{out.input!r} is not a defined input "
                                                          f"(defined: {sorted(self.inputs)})")
        return self


# --------------------------------------------------------------------------- validation

def _loc_text(loc: tuple) -> str:
    return ".".join(str(p) for p in loc if not (isinstance(p, str) and p.startswith("function-")))


def validate(
    cls: type[BaseModel],
    data: Any,
    *,
    file: str | Path | None,
    lines: Lines | None = None,
    error: type[SeatoptError] = ConfigError,
    context: dict | None = None,
) -> Any:
    """Validate ``data`` against ``cls``, raising a located :class:`SeatoptError`.

    Only the first error is reported, with its field path and line; the others are
    counted, since one fix often clears several.
    """
    if not isinstance(data, dict):
        raise error(
            "the file must hold a YAML mapping of keys to values",
            file=file,
            expected="a mapping",
            found=type(data).__name__,
        )
    try:
        # Strict validation of the JSON form: numbers must be numbers and integers integers
        # (no silent "50" -> 50), while strings may still name enum members and YAML lists
        # fill tuples, as they would in a JSON document.
        text = json.dumps(data, default=str, allow_nan=True)
        return cls.model_validate_json(text, strict=True, context=context)
    except pydantic.ValidationError as exc:
        errs = exc.errors(include_url=False)
        first = errs[0]
        loc = tuple(p for p in first["loc"] if p != "__root__")
        # Strip pydantic's union/tag markers from the path shown to the user.
        loc = tuple(p for p in loc if not (isinstance(p, str) and ("[" in p or p in
                    ("float", "str", "int", "constrained-str", "function-after"))))
        msg = first["msg"].removeprefix("Value error, ")
        # pydantic's JSON-mode wording, in YAML terms
        msg = msg.replace("an object", "a mapping (key: value)").replace("a valid array", "a list")
        typ = first["type"]
        located = first.get("ctx", {}).get("error")
        if isinstance(located, Located):  # a model-level check that knows its field
            loc, msg, typ = loc + located.loc, str(located), "located"
        if typ == "extra_forbidden":
            msg = "unknown key (misspelled?)"
            allowed = _allowed_keys(cls, loc[:-1])
            if allowed:
                msg += f"; allowed here: {', '.join(allowed)}"
        elif typ == "missing":
            msg = "required key is missing"
        found = None
        if typ not in ("extra_forbidden", "missing", "located") and "input" in first:
            shown = repr(first["input"])
            found = shown if len(shown) < 80 else shown[:77] + "..."
        more = f" (and {len(errs) - 1} more error(s))" if len(errs) > 1 else ""
        where = locate(lines or {}, loc)
        raise error(
            msg + more,
            file=(where[0] or file) if where else file,
            field=_loc_text(loc) or None,
            line=where[1] if where else None,
            found=found if found and "found" not in msg else None,
        ) from None


def _allowed_keys(cls: type[BaseModel], loc: tuple) -> list[str]:
    """The keys a schema class accepts at ``loc`` (best effort, for error messages)."""
    target: Any = cls
    skip = False
    for part in loc:
        if skip:  # the key or index inside a dict or list field
            skip = False
            continue
        field = target.model_fields.get(part) if isinstance(part, str) else None
        if field is None:
            return []
        target = _inner(field.annotation)
        skip = _is_container(field.annotation)
        if not (isinstance(target, type) and issubclass(target, BaseModel)):
            return []
    return sorted(target.model_fields)


def _is_container(annotation: Any) -> bool:
    origin = typing.get_origin(annotation)
    if origin in (dict, list, tuple):
        return True
    return any(_is_container(a) for a in typing.get_args(annotation) if a is not type(None))


def _inner(annotation: Any) -> Any:
    for a in reversed(typing.get_args(annotation)):
        inner = _inner(a)
        if isinstance(inner, type) and issubclass(inner, BaseModel):
            return inner
    return annotation


__all__ = [
    "Coordinate",
    "Element",
    "ModelError",
    "ModelSpec",
    "Output",
    "Parameter",
    "ParameterKind",
    "QuadraticTerm",
    "UNITS",
    "validate",
]


# --------------------------------------------------------------------------- experiment files

class ModelRef(Strict):
    """Which model an experiment uses, with parameter overrides (SI units)."""

    name: str = Field(description="model name in configs/models or a path to a model file")
    parameters: dict[str, float] = Field(default_factory=dict)


class Variable(Strict):
    """One design variable: explicit bounds, or a scale of the nominal value."""

    lower: float | None = None
    upper: float | None = None
    scale: tuple[float, float] | None = Field(
        default=None, description="bounds as (low, high) multiples of the nominal value")
    integer: bool = True

    @model_validator(mode="after")
    def _bounds(self) -> Variable:
        explicit = self.lower is not None or self.upper is not None
        if explicit and self.scale is not None:
            raise ValueError("give either lower/upper or scale, not both")
        if explicit and (self.lower is None or self.upper is None):
            raise ValueError("give both lower and upper")
        if not explicit and self.scale is None:
            raise ValueError("give lower and upper, or scale: [low, high]")
        lo, hi = (self.lower, self.upper) if explicit else self.scale
        if lo >= hi:
            raise ValueError(f"lower bound {lo} must be below upper bound {hi}")
        if lo < 0:
            raise ValueError(f"bounds must be >= 0 for springs and dampers, found lower {lo}")
        if explicit and hi > MAGNITUDE[1]:
            raise ValueError(f"upper bound {hi:g} exceeds {MAGNITUDE[1]:g} (SI): the matrices would "
                             "overflow or lose all precision")
        return self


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
            raise Located(("df",), limits.message("grid_points", int(min(n, 1e300))))
        return self

    def points(self) -> np.ndarray:
        """The grid's frequencies [Hz], ``fmin + k * df`` up to ``fmax`` inclusive."""
        n = int(np.floor((self.fmax - self.fmin) / self.df + 1e-9)) + 1
        return self.fmin + self.df * np.arange(n)


def _default_bands() -> dict[str, Band]:
    return {
        "horizontal": Band(output="sth_x", fmin=1.0, fmax=2.0),
        "vertical": Band(output="sth", fmin=4.0, fmax=8.0),
    }


class Objective(Strict):
    """Paper Eq. 7 (``aggregate: rms``) or Eq. 8 (``max``).

    ``y = w1 * agg(horizontal band) + w2 * agg(vertical band)``; w1 weighs the horizontal
    direction, w2 the vertical; ``w1 + w2 = 1``.
    """

    aggregate: Literal["rms", "max"] = "rms"
    w1: float = Field(ge=0, le=1, description="weight of the horizontal direction")
    w2: float = Field(ge=0, le=1, description="weight of the vertical direction")
    bands: dict[Literal["horizontal", "vertical"], Band] = Field(default_factory=_default_bands)
    grid: Grid = Field(default_factory=Grid)

    @model_validator(mode="after")
    def _weights(self) -> Objective:
        if abs(self.w1 + self.w2 - 1) > 1e-9:
            raise ValueError(f"w1 + w2 must be 1, found {self.w1} + {self.w2} = {self.w1 + self.w2:g}")
        for name in ("horizontal", "vertical"):
            if name not in self.bands:
                raise ValueError(f"bands.{name} is missing")
        g = self.grid
        for name, b in self.bands.items():
            if b.fmin < g.fmin - 1e-12 or b.fmax > g.fmax + 1e-12:
                raise ValueError(f"bands.{name} [{b.fmin}, {b.fmax}] Hz lies outside the grid "
                                 f"[{g.fmin}, {g.fmax}] Hz")
        return self

    def weight(self, direction: str) -> float:
        return self.w1 if direction == "horizontal" else self.w2


class Optimizer(Strict):
    """GA settings; defaults are the paper's Table 6 (see the README for the pymoo mapping)."""

    algorithm: Literal["ga"] = "ga"
    engine: Literal["vectorized", "pymoo"] = Field(
        default="vectorized", description="'pymoo': pymoo's GA object; 'vectorized': the same "
        "algorithm on arrays with pymoo's SBX and PM kernels, ~10x less overhead")
    population: int = Field(default=50, ge=2)
    max_generations: int = Field(default=300, ge=1)
    stall_generations: int = Field(default=50, ge=1)
    function_tolerance: float = Field(default=1e-6, ge=0)
    crossover_fraction: float = Field(default=0.8, ge=0, le=1)
    elite_count: int = Field(default=3, ge=0, description="recorded; pymoo's survival keeps the best of "
                             "parents and offspring, a stronger elitism with no count")
    migration_fraction: float = Field(default=0.2, ge=0, le=1)
    migration_interval: int = Field(default=20, ge=1)
    islands: int = Field(default=1, ge=1)
    polish: int = Field(
        default=0, ge=0, description="evaluations of a final integer compass search from each "
        "seed's best design (0: none); it refines the GA's answer, mostly for max objectives")
    restart_on_stall: bool = Field(
        default=False, description="on a stall, start a fresh population (keeping the best found "
        "so far as the result) until max_generations is used up, instead of stopping")
    encoding: Literal["log", "linear"] = "log"
    eta_crossover: float = Field(default=15, gt=0)
    eta_mutation: float = Field(default=20, gt=0)
    seeds: list[int] = Field(default_factory=lambda: [0, 1, 2, 3, 4], min_length=1)

    @field_validator("seeds")
    @classmethod
    def _unique(cls, v: list[int]) -> list[int]:
        if len(set(v)) != len(v):
            raise ValueError("seeds must be distinct")
        if any(s < 0 for s in v):
            raise ValueError("seeds must be >= 0")
        if any(s > limits.INT64_MAX for s in v):
            raise ValueError(f"seeds must be at most 2**63 - 1 = {limits.INT64_MAX} (stored as int64)")
        limits.check("seeds", len(v))
        return v

    @model_validator(mode="after")
    def _islands(self) -> Optimizer:
        for field, name, value in (("population", "population", self.population),
                                   ("max_generations", "generations", self.max_generations),
                                   ("islands", "islands", self.islands), ("polish", "polish", self.polish)):
            if value > limits.get(name):
                raise Located((field,), limits.message(name, value))
        evaluations = self.population * (self.max_generations + 1) * len(self.seeds)
        if evaluations > limits.get("evaluations"):
            raise Located(("population",), limits.message("evaluations", evaluations))
        if self.population // self.islands < 2:
            raise ValueError(f"population {self.population} over {self.islands} islands leaves "
                             "fewer than 2 individuals per island")
        return self


class Experiment(Strict):
    """An experiment file: one model, its design variables, one objective, the GA."""

    name: str
    description: str = ""
    model: ModelRef
    variables: dict[str, Variable] = Field(min_length=1)
    objective: Objective
    optimizer: Optimizer = Field(default_factory=Optimizer)
    output: str = Field(default="runs", description="folder under which runs/<name>/<run-id>/ go")

    @field_validator("name")
    @classmethod
    def _name(cls, v: str) -> str:
        import re

        if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", v):
            raise ValueError("name must be letters, digits, '_', '-' or '.', as it names a folder")
        return v

    @model_validator(mode="after")
    def _batch_limit(self) -> Experiment:
        """Every generation evaluates seeds x population designs on the band points in one
        call: its size is known (and refused) before any array is made."""
        g, o = self.objective.grid, self.optimizer
        points = sum(int((b.fmax - b.fmin) / g.df) + 1 for b in self.objective.bands.values())
        values = len(o.seeds) * o.population * points
        if values > limits.get("batch_values"):
            raise Located(("optimizer", "population"), limits.message("batch_values", values))
        return self


# --------------------------------------------------------------------------- study files

class PaperValues(Strict):
    """A row of the paper's Table 11."""

    harsha: float
    headrest: float
    improvement_pct: float


class StudyRow(Strict):
    """One Table 11 objective: the two experiments (one per model) and the paper's values."""

    objective: str
    w1: float
    w2: float
    aggregate: Literal["rms", "max"]
    harsha: str
    headrest: str
    paper: PaperValues


class PaperOptimum(Strict):
    """A table of published optimal seat parameters, and the experiment it belongs to."""

    table: str
    experiment: str
    values: dict[str, float]
    note: str = ""


class Figure(Strict):
    """A figure of the study: nominal vs optimal curves of one or two experiments."""

    number: int
    title: str
    experiments: list[str] = Field(min_length=1, max_length=2)


class Study(Strict):
    """A study file (``configs/studies/``): the cells to run and what to compare them with."""

    name: str
    description: str = ""
    rows: list[StudyRow] = Field(min_length=1)
    extra_experiments: list[str] = Field(default_factory=list)
    paper_optima: list[PaperOptimum] = Field(default_factory=list)
    paper_reported: dict[str, dict[str, float]] = Field(
        default_factory=dict, description="experiment -> metrics the paper reports at its optimum")
    figures: list[Figure] = Field(default_factory=list)

    def experiments(self) -> list[str]:
        names = [n for r in self.rows for n in (r.harsha, r.headrest)] + self.extra_experiments
        names += [n for f in self.figures for n in f.experiments]
        return list(dict.fromkeys(names))
