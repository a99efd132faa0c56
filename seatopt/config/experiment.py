"""The schema of experiment files (``configs/experiments/``).

An experiment names the model reference, design variables, objective
(:mod:`seatopt.config.terms`), extra outputs, load cases, constraints, occupants and the
optimizer (:mod:`seatopt.config.optimizer`).
"""

from __future__ import annotations

from typing import Annotated, Literal

import pydantic
from pydantic import Field, field_validator, model_validator

from seatopt.config import limits
from seatopt.config.base import LocatedError, Strict, folder_name
from seatopt.config.modelspec import MAGNITUDE, Output
from seatopt.config.optimizer import GA, Optimizer
from seatopt.config.terms import Objective, Term, check_term_names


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
        if explicit:
            assert self.lower is not None and self.upper is not None  # both given: checked above
            lo, hi = self.lower, self.upper
        else:
            assert self.scale is not None  # neither bound: scale given, checked above
            lo, hi = self.scale
        if lo >= hi:
            raise ValueError(f"lower bound {lo} must be below upper bound {hi}")
        if lo < 0:
            raise ValueError(f"bounds must be >= 0 for springs and dampers, found lower {lo}")
        if explicit and hi > MAGNITUDE[1]:  # the others at resolve (nominal, rounding)
            raise ValueError(bound_problem("upper", hi))
        return self


def bound_problem(which: str, value: float, how: str = "") -> str | None:
    """Say why a variable's bound lets the GA make an inadmissible parameter, or return None.

    Parameters
    ----------
    which : str
        ``lower`` or ``upper``.
    value : float
        The bound as the GA sees it [SI units]: a scale's times the nominal value, an
        integer's rounded inwards.
    how : str, optional
        How it was derived, written after the value, e.g. ``" (scale 4 x nominal 0.5)"``.

    Returns
    -------
    str or None
        Why it is beyond the magnitudes a non-zero parameter may have
        (:data:`~seatopt.config.modelspec.MAGNITUDE`), else None.
    """
    why = "the matrices would overflow or lose all precision"
    if abs(value) > MAGNITUDE[1]:
        return f"{which} bound {value:g}{how} exceeds {MAGNITUDE[1]:g} (SI): {why}"
    if value != 0 and abs(value) < MAGNITUDE[0]:
        return f"{which} bound {value:g}{how} is below {MAGNITUDE[0]:g} (SI) and not 0: {why}"
    return None


class LoadCase(Strict):
    """A static load case: gravity and a steady acceleration of the seat frame [m/s^2].

    The load on the DOFs is ``f = -M r``, with ``r`` per DOF the acceleration of the frame
    along that DOF's direction (translational DOFs only; z up, x forward), gravity counting
    as an upward frame acceleration of ``gravity`` (the weight acts downward). The static
    response solves ``K q = f`` for ``q`` relative to the frame (the inputs are zero).
    """

    gravity: float = Field(default=0.0, ge=0, description="[m/s^2], acting downward (-z)")
    frame_acceleration: dict[Literal["vertical", "horizontal"], float] = Field(
        default_factory=dict, description="[m/s^2] steady frame acceleration, +z up, +x forward")
    description: str = ""


class Occupant(Strict):
    """One occupant: a body mass and/or explicit parameter overrides (SI units).

    A body mass scales the model's segment masses.
    """

    body_mass: float | None = Field(default=None, gt=0, description="[kg]")
    parameters: dict[str, float] = Field(default_factory=dict)
    description: str = ""

    @model_validator(mode="after")
    def _something(self) -> Occupant:
        if self.body_mass is None and not self.parameters:
            raise ValueError("an occupant needs body_mass, parameters, or both")
        return self


class Occupants(Strict):
    """The people who sit in the seat; every term is evaluated for each and aggregated."""

    reference_body_mass: float | None = Field(
        default=None, gt=0, description="[kg] the body mass the model's nominal segment masses "
        "stand for; needed by occupants given by body_mass")
    aggregate: Literal["mean", "worst"] = Field(
        default="mean", description="how an objective term is combined over the occupants "
        "(constraints: worst, unless the term says otherwise)")
    members: Annotated[dict[str, Occupant], pydantic.AfterValidator(check_term_names)] = Field(
        min_length=1)
    source: str = Field(default="", description="where the figures come from")
    masses: list[str] | None = Field(  # not given: not dumped (it hashes as before it existed)
        default=None, exclude_if=lambda v: v is None, description="the mass parameters body_mass "
        "scales (default: every parameter of kind mass; name the body's segments when the model "
        "also has a seat mass)")

    @model_validator(mode="after")
    def _reference(self) -> Occupants:
        for name, o in self.members.items():
            if o.body_mass is not None and self.reference_body_mass is None:
                raise LocatedError(("members", name, "body_mass"), "body_mass needs "
                                   "occupants.reference_body_mass (the mass of the nominal model's body)")
        return self


class Experiment(Strict):
    """An experiment file: one model, its design variables, one objective, the GA.

    Optionally also extra outputs, static load cases, constraints and occupants.
    """

    name: str
    description: str = ""
    model: ModelRef
    variables: dict[str, Variable] = Field(min_length=1)
    objective: Objective
    # Sections not used are not dumped: an experiment without them dumps (and hashes)
    # exactly as before they existed.
    outputs: dict[str, Output] = Field(default_factory=dict, exclude_if=lambda v: not v,
                                       description="outputs added to the model's (DOFs and inputs)")
    load_cases: dict[str, LoadCase] = Field(default_factory=dict, exclude_if=lambda v: not v)
    constraints: Annotated[dict[str, Term], pydantic.AfterValidator(check_term_names)] = Field(
        default_factory=dict, exclude_if=lambda v: not v)
    occupants: Occupants | None = Field(default=None, exclude_if=lambda v: not v)
    optimizer: Optimizer = Field(default_factory=GA)
    output: str = Field(default="runs", description="folder under which runs/<name>/<run-id>/ go")

    _name = field_validator("name")(classmethod(lambda cls, v: folder_name(v)))

    @model_validator(mode="after")
    def _terms(self) -> Experiment:
        terms: dict[tuple[str, ...], Term] = {
            ("objective", "terms", k): t for k, t in self.objective.terms.items()}
        terms.update({("objective", "report", k): t for k, t in self.objective.report.items()})
        terms.update({("constraints", k): t for k, t in self.constraints.items()})
        for loc, t in terms.items():
            if t.load is not None and t.load not in self.load_cases:
                raise LocatedError(loc + ("load",), f"no load case {t.load!r}; defined in load_cases: "
                                                    f"{', '.join(self.load_cases) or '(none)'}")
            if loc[0] == "constraints":
                if (t.max is None) == (t.min is None):
                    raise LocatedError(loc, "a constraint needs exactly one of max: or min:")
                self.objective.grid.check_band(t.band, loc + ("band",))
        clash = sorted((set(self.objective.terms) | set(self.objective.report)) & set(self.constraints))
        if clash:
            raise LocatedError(("constraints", clash[0]), "a constraint and an objective term or report "
                                                          "entry share this name")
        return self

    def batch_values(self, own: dict[str, int] | None = None) -> int:
        """Count the values one generation evaluates in one call.

        Parameters
        ----------
        own : dict, optional
            Term or constraint name -> its number of points, for those whose aggregate
            chooses its own (a fit's target points), once known (at resolve). Without it,
            such a term counts its band's grid points, as every other term does.

        Returns
        -------
        int
            Seeds x population x the points of the terms and constraints.
        """
        g, o = self.objective.grid, self.optimizer
        terms = {**self.objective.terms, **self.constraints}
        points = {n: int((t.band[1] - t.band[0]) / g.df) + 1 for n, t in terms.items()
                  if t.band is not None}
        points.update({n: v for n, v in (own or {}).items() if n in terms})
        return len(o.seeds) * o.population * sum(points.values())

    @model_validator(mode="after")
    def _batch_limit(self) -> Experiment:
        """Refuse a generation's call too large, before any array is made."""
        values = self.batch_values()
        if values > limits.get("batch_values"):
            raise LocatedError(("optimizer", "population"), limits.message("batch_values", values))
        return self
