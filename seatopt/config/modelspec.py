"""The schema of model files (``configs/models/``).

Parameters, coordinates, inertia, elements (with optional end stops and friction),
outputs. Validated by :func:`seatopt.config.base.validate`, unknown keys rejected.
"""

from __future__ import annotations

import math
from enum import StrEnum
from typing import Annotated, Any, Literal

import numpy as np
import pydantic
from pydantic import Field, field_validator, model_validator

from seatopt.config.base import LocatedError, Strict, _check_name
from seatopt.config.expr import Expression, parse_coefficient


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
    force = "force"
    velocity = "velocity"
    dimensionless = "dimensionless"
    angle = "angle"  # a posture or geometry angle, for sin/cos in coefficient expressions


UNITS: dict[ParameterKind, str] = {
    ParameterKind.mass: "kg",
    ParameterKind.inertia: "kg*m^2",
    ParameterKind.length: "m",
    ParameterKind.stiffness: "N/m",
    ParameterKind.damping: "N*s/m",
    ParameterKind.rotational_stiffness: "N*m/rad",
    ParameterKind.rotational_damping: "N*m*s/rad",
    ParameterKind.acceleration: "m/s^2",
    ParameterKind.force: "N",
    ParameterKind.velocity: "m/s",
    ParameterKind.dimensionless: "1",
    ParameterKind.angle: "rad",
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
    """Vectorised :func:`check_parameter_value`: True where ``P[:, j]`` is *not* admissible.

    Admissible for ``kinds[j]``; ``P`` has shape (B, len(kinds)).
    """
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
        """The parameter's SI unit (from its kind)."""
        return UNITS[self.kind]


class Coordinate(Strict):
    """A degree of freedom or an input motion."""

    kind: Literal["translation", "rotation"] = "translation"
    direction: Literal["vertical", "horizontal", "pitch"]
    description: str = ""

    @property
    def unit(self) -> str:
        """``m`` for a translation, ``rad`` for a rotation."""
        return "m" if self.kind == "translation" else "rad"


class QuadraticTerm(Strict):
    """``1/2 * coefficient * (sum_i a_i q_i)^2`` added to the kinetic or potential energy."""

    coefficient: Coef
    of: Combination = Field(min_length=1)
    description: str = ""


class Stops(Strict):
    """End stops on an element's deflection.

    Limits ``lower < upper`` [m or rad], stiffness ``k`` and damping ``c`` of the buffers
    (N/m and N*s/m for a translation).

    With penetration ``p = delta - upper`` when ``delta > upper``, ``p = delta - lower`` when
    ``delta < lower``, else 0, the stops add the force ``k*p + c*d(delta)/dt`` while
    ``p != 0``, along ``delta`` like the element's spring. As written, the buffer's damper
    acts while the deflection returns too, so a stop may pull for a moment before contact
    ends (a spring-damper contact); its force jumps by ``c*d(delta)/dt`` at contact.
    """

    lower: Coef
    upper: Coef
    k: Coef
    c: Coef = 0.0
    description: str = ""


class Friction(Strict):
    """Smoothed Coulomb friction on an element: ``force * tanh(d(delta)/dt / velocity)``.

    ``force`` [N or N*m] >= 0, ``velocity`` [m/s or rad/s] > 0: the rate over which the
    force changes sign.
    """

    force: Coef
    velocity: Coef
    description: str = ""


def nonlinear_problem(section: str, field: str, value: float, lower: float | None = None
                      ) -> str | None:
    """Say why ``value`` of ``section.field`` is not admissible, or return None.

    ``section.field`` is ``stops.upper``, ``friction.velocity``, ...; ``lower`` is the
    stops' lower limit, for ``stops.upper``.
    """
    if not math.isfinite(value):
        return f"must be a finite number, found {value!r}"
    if section == "stops" and field == "upper" and lower is not None and not lower < value:
        return f"the stops need lower < upper, found lower {lower!r} and upper {value!r}"
    if field == "velocity" and not value > 0:
        return f"a friction velocity must be > 0, found {value!r}"
    if field in ("k", "c", "force") and value < 0:
        what = {"k": "a stop stiffness", "c": "a stop damping", "force": "a friction force"}[field]
        return f"{what} must be >= 0, found {value!r}"
    return None


class Element(Strict):
    """A spring ``k`` and a damper ``c`` in parallel on ``delta = sum_i a_i q_i + sum_j b_j u_j``.

    Optionally with end stops and friction on the same ``delta`` (see :class:`Stops`,
    :class:`Friction`); such an element makes the model nonlinear (time domain only).
    """

    k: Coef | None = None
    c: Coef | None = None
    delta: Combination = Field(min_length=1)
    # An element without stops or friction dumps (and hashes) exactly as before they
    # existed: every run id and stored result of a linear model stays valid.
    stops: Stops | None = Field(default=None, exclude_if=lambda v: v is None)
    friction: Friction | None = Field(default=None, exclude_if=lambda v: v is None)
    description: str = ""

    @model_validator(mode="after")
    def _has_k_or_c(self) -> Element:
        if self.k is None and self.c is None and self.stops is None and self.friction is None:
            raise ValueError("an element needs a spring 'k', a damper 'c', end 'stops' or "
                             "'friction' (any of them)")
        return self

    @property
    def nonlinear(self) -> bool:
        """True if the element has end stops or friction."""
        return self.stops is not None or self.friction is not None


OutputKind = Literal["response", "apparent_mass", "impedance", "interface_force"]
# The unit of a biodynamic output's value (a response's follows its coordinates).
KIND_UNITS = {"apparent_mass": "kg", "impedance": "N*s/m", "interface_force": "N/(m/s^2)"}


class Output(Strict):
    """What a model (or experiment) reports over the named input at unit amplitude.

    ``kind: response`` (the default): a response ``sum_i a_i Q_i + sum_j b_j U_j``. The
    response may combine DOFs and inputs: ``{z2: 1, z0: -1}`` is the cushion deflection
    under the pelvis, ``{x4: 1, xb: -1}`` the torso's motion relative to the frame. In a
    static solution (relative to the frame) the inputs are zero.

    Biodynamic kinds (no ``response``; see :mod:`seatopt.model.biodynamic`):
    ``apparent_mass``, the driving-point force at ``input`` over its acceleration [kg];
    ``impedance``, that force over the input's velocity [N*s/m]; ``interface_force``, the
    force carried by ``element`` over the input's acceleration [N/(m/s^2)].
    """

    # Only what is used is dumped: a response output dumps (and hashes) exactly as it did
    # before output kinds existed, so model hashes and run ids stay valid.
    response: Annotated[Combination, Field(min_length=1)] | None = Field(
        default=None, exclude_if=lambda v: v is None)
    input: str
    kind: OutputKind = Field(default="response", exclude_if=lambda v: v == "response")
    element: str | None = Field(default=None, exclude_if=lambda v: v is None)
    description: str = ""

    @model_validator(mode="after")
    def _kind_fields(self) -> Output:
        if self.kind == "response":
            if self.response is None:
                raise ValueError("an output of kind 'response' needs 'response' (a combination "
                                 "of DOFs and inputs)")
            if self.element is not None:
                raise ValueError("'element' belongs to kind 'interface_force' only")
            return self
        if self.response is not None:
            raise ValueError(f"an output of kind {self.kind!r} is computed from the elements; "
                             "it takes no 'response'")
        if (self.kind == "interface_force") != (self.element is not None):
            raise ValueError("kind 'interface_force' needs 'element' (the element whose force "
                             "it reports)" if self.kind == "interface_force" else
                             f"'element' belongs to kind 'interface_force', not {self.kind!r}")
        return self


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
        assert info.field_name is not None  # a field validator: pydantic names the field
        for name in value:
            _check_name(name, info.field_name.rstrip("s"))
        return value

    @model_validator(mode="after")
    def _references(self) -> ModelSpec:
        # Cross references: every name used must be defined, in the right namespace.
        for a, b in (("dofs", "inputs"), ("dofs", "parameters"), ("inputs", "parameters")):
            clash = sorted(set(getattr(self, a)) & set(getattr(self, b)))
            if clash:
                raise LocatedError((b, clash[0]), f"name {clash[0]!r} is used in both {a} and {b}")
        refs = _References(self)
        for section in ("inertia", "stiffness"):
            for name, term in getattr(self, section).items():
                refs.coefficient((section, name, "coefficient"), term.coefficient)
                refs.combination((section, name, "of"), term.of, refs.dofs, "DOF")
        for name, el in self.elements.items():
            refs.element(name, el)
        for name, out in self.outputs.items():
            refs.output(name, out)
        return self


class _References:
    """The cross-reference checks of a model file (:meth:`ModelSpec._references`).

    Each raises :class:`~seatopt.config.base.LocatedError` at the first name used that the
    file does not define in the right namespace, or a coefficient that is not finite at
    the nominal parameters.
    """

    def __init__(self, spec: ModelSpec) -> None:
        self.spec = spec
        self.params = set(spec.parameters)
        self.nominal = {name: p.value for name, p in spec.parameters.items()}
        self.dofs = set(spec.dofs)
        self.coords = set(spec.dofs) | set(spec.inputs)

    def coefficient(self, loc: tuple, value: Any) -> None:
        """Check that a coefficient names defined parameters and is finite at the nominal ones."""
        coef = parse_coefficient(value)
        unknown = coef.names() - self.params
        if unknown:
            raise LocatedError(loc, f"uses undefined parameter(s) {sorted(unknown)}; "
                                    f"defined: {sorted(self.params)}")
        if isinstance(coef, Expression):
            v = coef.value(self.nominal)
            if not math.isfinite(v):
                raise LocatedError(loc, f"coefficient {coef.text!r} is not finite at the nominal "
                                        f"parameters (it evaluates to {v}); check the domain of "
                                        "sqrt and the divisions")

    def combination(self, loc: tuple, comb: dict, allowed: set[str], what: str) -> None:
        """Check that a linear combination names only ``allowed`` coordinates, with valid coefficients."""
        for name, coef in comb.items():
            if name not in allowed:
                raise LocatedError(loc + (name,), f"{name!r} is not a defined {what} "
                                                  f"(defined: {sorted(allowed)})")
            self.coefficient(loc + (name,), coef)

    def element(self, name: str, el: Element) -> None:
        """Check an element's spring, damper, deflection, end stops and friction."""
        for attr in ("k", "c"):
            if getattr(el, attr) is not None:
                self.coefficient(("elements", name, attr), getattr(el, attr))
        self.combination(("elements", name, "delta"), el.delta, self.coords, "DOF or input")
        if not set(el.delta) & self.dofs:
            raise LocatedError(("elements", name, "delta"), "the element moves no DOF")
        for section in ("stops", "friction"):
            part = getattr(el, section)
            if part is None:
                continue
            fields = ("lower", "upper", "k", "c") if section == "stops" else ("force", "velocity")
            values: dict[str, float] = {}
            for f in fields:
                loc = ("elements", name, section, f)
                self.coefficient(loc, getattr(part, f))
                values[f] = parse_coefficient(getattr(part, f)).value(self.nominal)
                problem = nonlinear_problem(section, f, values[f], values.get("lower"))
                if problem:
                    raise LocatedError(loc, problem + " (at the nominal parameters)")

    def output(self, name: str, out: Output) -> None:
        """Check an output's input, and its response combination or element by kind."""
        spec = self.spec
        if out.input not in spec.inputs:
            raise LocatedError(("outputs", name, "input"), f"{out.input!r} is not a defined input "
                                                           f"(defined: {sorted(spec.inputs)})")
        if out.kind == "response":
            assert out.response is not None  # Output requires it of kind 'response'
            self.combination(("outputs", name, "response"), out.response, self.coords, "DOF or input")
            if not set(out.response) & self.dofs:
                raise LocatedError(("outputs", name, "response"), "the output moves no DOF")
        elif out.kind == "interface_force":
            if out.element not in spec.elements:
                raise LocatedError(("outputs", name, "element"),
                                   f"{out.element!r} is not a defined element (defined: "
                                   f"{sorted(spec.elements)})")
        elif not any(out.input in el.delta for el in spec.elements.values()):
            raise LocatedError(("outputs", name, "input"),
                               f"no element acts on input {out.input!r}: its driving-point force "
                               "is zero")
