"""The schema of an experiment's optimizer, and the upgrade of the old flat fields.

The config is discriminated on ``algorithm`` (``GA``, ``NSGA2``), with its nested blocks
(``polish``, ``decompose``, ``islands``, ``niching``).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

import pydantic
from pydantic import Field, field_validator, model_validator

from seatopt.config import limits
from seatopt.config.base import LocatedError, Strict
from seatopt.config.registry import POLISHERS


class Polish(Strict):
    """The final local search from each seed's best design (``budget`` 0: none)."""

    method: str = Field(
        default="compass", description="'compass' moves one variable at a time (halving the "
        "step, stopping when it no longer moves); 'orthogonal' moves along random orthonormal "
        "bases, restarting its step until the budget is spent (finds descent at the kinks of a "
        "max objective); 'cma' first spends `share` of the budget on CMA-ES over the continuous "
        "relaxation (designs not rounded), then rounds its best and goes on with the orthogonal "
        "search, from the free variables first (follows narrow valleys across small integer "
        "variables that trap integer searches)")
    budget: int = Field(default=0, ge=0, description="evaluations per seed (0: no polish); it "
                        "refines the GA's answer, mostly for max objectives")
    share: float = Field(default=0.7, gt=0, le=1, description="method 'cma' only: the share of "
                         "the budget CMA-ES spends on the continuous relaxation; the rest goes "
                         "to the integer search")

    @field_validator("method")
    @classmethod
    def _registered(cls, v: str) -> str:
        POLISHERS.check(v)  # a name of seatopt.config.registry.POLISHERS
        return v


class Decompose(Strict):
    """Optimising separable groups of variables apart (:mod:`seatopt.optimize.decomposed`)."""

    enabled: bool = Field(
        default=False, description="when the objective is a sum of terms over disjoint groups "
        "of variables (derived from the model's structure), optimise each group as its own "
        "problem with its share of the budget, then evaluate the combined design; variables "
        "no term depends on stay at their nominal value within bounds. Off: one joint GA")
    handoff_patience: int = Field(
        default=0, ge=0, description="with more than one group: a group's orthogonal or cma "
        "polish that has not improved for this many evaluations stops, and what its seed's "
        "budget has left goes to the groups after it (in proportion to their number of "
        "variables); the last group spends all that is left. 0: each group spends its share")


class Islands(Strict):
    """The population split into islands with ring migration."""

    count: int = Field(default=1, ge=1, description="islands per seed (1: one population)")
    migration_fraction: float = Field(default=0.2, ge=0, le=1, description="share of an island "
                                      "sent to the next one at each migration")
    migration_interval: int = Field(default=20, ge=1, description="generations between migrations")


class Niching(Strict):
    """Clearing (Petrowski 1996) in the GA's survival (vectorized engine only)."""

    radius: float = Field(
        default=0, ge=0, description="designs within this Euclidean distance of a better one, "
        "in the encoded space scaled to [0, 1] per variable, beyond the best `capacity` of "
        "their niche, rank after every kept design (survival and tournament), so other basins "
        "stay in the population. 0: off")
    capacity: int = Field(default=1, ge=1, description="designs per niche that keep their rank")
    polish: int = Field(
        default=1, ge=1, description="with an orthogonal or cma polish: polish the best design "
        "of this many niches of the final population (best first, each at least `radius` from "
        "the ones before), each with an equal share of the polish budget, and keep the best")
    probe: float = Field(
        default=0, ge=0, le=0.5, description="with polish > 1: instead of equal shares, each "
        "niche's polish first gets this fraction of the polish budget, then the best polished "
        "one goes on with what is left (0: equal shares)")


def without_inert(optimizer: dict[str, Any]) -> dict[str, Any]:
    """Return a dumped optimizer config without the fields that do nothing in it.

    What a run id hashes (:meth:`seatopt.design.experiment.Resolved.identity`): a field
    that cannot change a number must not give another run folder. Inert are
    ``polish.share`` unless ``polish.method`` is ``cma``, the ``islands`` migration
    settings with one island, and ``decompose.handoff_patience`` when ``decompose`` is off.

    Parameters
    ----------
    optimizer : dict
        ``Experiment.optimizer`` dumped to JSON types (``model_dump(mode="json")``).

    Returns
    -------
    dict
        A copy without those fields (the others as given).
    """
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in optimizer.items()}
    polish, islands, decompose = out.get("polish"), out.get("islands"), out.get("decompose")
    if isinstance(polish, dict) and polish.get("method") != "cma":
        polish.pop("share", None)
    if isinstance(islands, dict) and islands.get("count", 1) == 1:
        islands.pop("migration_fraction", None)
        islands.pop("migration_interval", None)
    if isinstance(decompose, dict) and not decompose.get("enabled", False):
        decompose.pop("handoff_patience", None)
    return out


class _Evolutionary(Strict):
    """What every optimiser has: the integer genome, its operators and the seeds."""

    population: int = Field(default=50, ge=2)
    max_generations: int = Field(default=300, ge=1)
    crossover_fraction: float = Field(default=0.8, ge=0, le=1)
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

    def _limits(self, extra: tuple = ()) -> None:
        for loc, name, value in ((("population",), "population", self.population),
                                 (("max_generations",), "generations", self.max_generations), *extra):
            if value > limits.get(name):
                raise LocatedError(loc, limits.message(name, value))
        evaluations = self.population * (self.max_generations + 1) * len(self.seeds)
        if evaluations > limits.get("evaluations"):
            raise LocatedError(("population",), limits.message("evaluations", evaluations))


class GA(_Evolutionary):
    """The integer GA (``seatopt run``); defaults are the paper's Table 6."""

    algorithm: Literal["ga"] = "ga"
    engine: Literal["vectorized", "pymoo"] = Field(
        default="vectorized", description="'pymoo': pymoo's GA object; 'vectorized': the same "
        "algorithm on arrays with pymoo's SBX and PM kernels, ~10x less overhead")
    stall_generations: int = Field(default=50, ge=1)
    function_tolerance: float = Field(default=1e-6, ge=0)
    restart_on_stall: bool = Field(
        default=False, description="on a stall, start a fresh population (keeping the best found "
        "so far as the result) until max_generations is used up, instead of stopping")
    islands: Islands = Field(default_factory=Islands)
    niching: Niching = Field(default_factory=Niching)
    polish: Polish = Field(default_factory=Polish)
    decompose: Decompose = Field(default_factory=Decompose)

    @model_validator(mode="after")
    def _checks(self) -> GA:
        self._limits(((("islands", "count"), "islands", self.islands.count),
                      (("polish", "budget"), "polish", self.polish.budget)))
        if self.niching.radius > 0 and self.engine != "vectorized":
            raise LocatedError(("niching", "radius"), "niching needs engine: vectorized")
        if self.population // self.islands.count < 2:
            raise LocatedError(("islands", "count"), f"population {self.population} over "
                               f"{self.islands.count} islands leaves fewer than 2 individuals per island")
        return self


class NSGA2(_Evolutionary):
    """pymoo's NSGA-II for a vector objective (``seatopt pareto``).

    It has the GA's encoding, repair and operators, and runs all ``max_generations``.
    """

    algorithm: Literal["nsga2"]

    @model_validator(mode="after")
    def _checks(self) -> NSGA2:
        self._limits()
        return self


OPTIMIZERS: dict[str, type[_Evolutionary]] = {"ga": GA, "nsga2": NSGA2}

# The flat optimizer fields before the nested blocks: each old name's new place, so that an
# old file gets one line saying where its field went.
MOVED = {"polish": "polish.budget", "polish_method": "polish.method", "cma_share": "polish.share",
         "decompose": "decompose.enabled", "handoff_patience": "decompose.handoff_patience",
         "islands": "islands.count", "migration_fraction": "islands.migration_fraction",
         "migration_interval": "islands.migration_interval", "niche_radius": "niching.radius",
         "niche_capacity": "niching.capacity", "niche_polish": "niching.polish",
         "niche_probe": "niching.probe"}
REMOVED = {"elite_count": "it had no effect (the survival keeps the best of parents and offspring, "
                          "an elitism with no count)"}


def _optimizer_before(value: Any) -> Any:
    """Refuse an unknown algorithm, the old flat fields and another algorithm's fields.

    Each is refused with a line saying what to write instead.
    """
    if not isinstance(value, dict):
        if isinstance(value, _Evolutionary):
            return value
        raise LocatedError((), f"the optimizer is a mapping (key: value), found {value!r}")
    algorithm = value.get("algorithm", "ga")
    if algorithm not in OPTIMIZERS:
        raise LocatedError(("algorithm",), f"unknown algorithm {algorithm!r}; known: {', '.join(OPTIMIZERS)}")
    fields = OPTIMIZERS[algorithm].model_fields
    for key, v in value.items():
        other = [a for a, c in OPTIMIZERS.items() if key in c.model_fields]
        if key in REMOVED:
            raise LocatedError((key,), f"removed: {REMOVED[key]}")
        if key in MOVED and not other:
            raise LocatedError((key,), f"moved to optimizer.{MOVED[key]}")
        if key in MOVED and key in fields and not isinstance(v, dict):
            block: Any = fields[key].annotation  # a nested block's schema class
            raise LocatedError((key,), f"this value moved to optimizer.{MOVED[key]} ({key} is now a mapping "
                                       f"of {', '.join(block.model_fields)})")
        if key not in fields and other:
            raise LocatedError((key,), f"applies to algorithm {' or '.join(other)} only, not {algorithm}")
    return value


def upgrade_optimizer(stored: dict) -> dict:
    """Bring a stored run's optimizer block (``run.json``) to the current form.

    The flat fields of before the nested blocks move into them; ``elite_count`` (it did
    nothing) and the fields its algorithm does not have are dropped. A current block comes
    back unchanged.

    Parameters
    ----------
    stored : dict
        The block as a run stored it.

    Returns
    -------
    dict
        The block in the current form.
    """
    out: dict = {}
    for key, value in stored.items():
        if key in MOVED and not isinstance(value, dict):
            block, name = MOVED[key].split(".")
            out.setdefault(block, {})[name] = value
        elif key not in REMOVED:
            out[key] = value
    keep = optimizer_fields(out.get("algorithm", "ga"))
    return {k: v for k, v in out.items() if k in keep} if keep else out


def optimizer_fields(algorithm: Any) -> set[str]:
    """Return the fields of ``algorithm``'s optimizer config (none for an unknown algorithm)."""
    cls = OPTIMIZERS.get(algorithm) if isinstance(algorithm, str) else None
    return set(cls.model_fields) if cls else set()


def _algorithm_of(value: Any) -> str | None:
    """Return the tag of an optimizer config: its ``algorithm`` (``ga`` when not given)."""
    return value.get("algorithm", "ga") if isinstance(value, dict) else getattr(value, "algorithm", None)


Optimizer = Annotated[
    Annotated[GA, pydantic.Tag("ga")] | Annotated[NSGA2, pydantic.Tag("nsga2")],
    pydantic.Discriminator(_algorithm_of),
    pydantic.BeforeValidator(_optimizer_before)]
