"""Plug-ins, registered in one place: term aggregates, input kinds, polishers, executors.

A registry maps the name a config file or the command line writes (``aggregate: a_w``,
``polish: {method: cma}``) to an implementation. The built-ins are listed here as
``"module:attribute"`` entries and imported on first lookup, so this low floor imports
nothing above it, and reading a config does not import the optimiser. The schema checks
every name when a file is resolved (:meth:`Registry.check`): an unknown name is an error
naming the file, the field and the line, and listing the registered names.

A third party registers with one call, before the experiments that use it are read::

    import numpy as np
    from seatopt.config.registry import AGGREGATES, AggregateOptions, register_aggregate

    class Quantile(AggregateOptions):       # the aggregate's own term fields
        q: float

    register_aggregate("quantile", lambda values, freq, opts: np.quantile(values, opts.q, axis=1),
                       options=Quantile, description="a quantile of |H| over the band")

    # any registry: POLISHERS.register("mine", Polisher(my_search)) (seatopt.optimize.polish),
    # EXECUTORS.register("mine", MyExecutor)  (the interface of seatopt.run.executors)

What each kind of plug-in must provide is documented where the built-ins live: aggregates
in :mod:`seatopt.design.terms` (and :mod:`seatopt.comfort.terms`), polishers in
:mod:`seatopt.optimize.polish`, executors in :mod:`seatopt.run.executors`.
"""

from __future__ import annotations

import importlib
from collections import UserDict
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
import pydantic
from pydantic import BaseModel, ConfigDict

from seatopt.config.base import LocatedError, validate_located


class Registry(UserDict[str, Any]):
    """Names to plug-ins; built-ins given as ``"module:attribute"`` are imported on first lookup.

    ``kind`` names the plug-in in error messages (``"aggregate"``). A mapping in the order
    names were added; ``registry[name] = value`` replaces an entry (:meth:`register`
    refuses that), and ``name in registry`` imports nothing.
    """

    def __init__(self, kind: str, builtins: dict[str, str]) -> None:
        super().__init__(builtins)
        self.kind = kind

    def __getitem__(self, name: str) -> Any:
        """Return the plug-in ``name``, importing a built-in on its first lookup."""
        entry = self.data[name]
        if isinstance(entry, str):  # a built-in not loaded yet
            module, attribute = entry.split(":")
            entry = self.data[name] = getattr(importlib.import_module(module), attribute)
        return entry

    def register(self, name: str, value: Any) -> Any:
        """Add ``value`` under ``name`` (a name may be registered once); returns ``value``."""
        if name in self.data:
            raise ValueError(f"{self.kind} {name!r} is already registered")
        self.data[name] = value
        return value

    def check(self, name: Any, loc: tuple = ()) -> Any:
        """Return the plug-in registered as ``name``, or refuse the name.

        Raises
        ------
        LocatedError
            At ``loc``, listing the registered names, when ``name`` is not one of them.
        """
        if not isinstance(name, str) or name not in self.data:
            names = [repr(n) for n in self]
            listed = ", ".join(names[:-1]) + f" or {names[-1]}" if len(names) > 1 else "".join(names)
            raise LocatedError(loc, f"unknown {self.kind} {name!r}; registered: {listed}", repr(name))
        return self[name]


# --------------------------------------------------------------------------- aggregates

class AggregateOptions(BaseModel):
    """Base of an aggregate's option model: strict, unknown keys rejected, immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    # Options that belong to one domain only, ``{domain: field names}``: giving one on a
    # term evaluated in another domain is an error (e.g. a frequency grid on a term that
    # is simulated).
    DOMAIN_FIELDS: ClassVar[dict[str, tuple[str, ...]]] = {}

    def prepare(self, base: Path | None) -> dict[str, str]:
        """Read and check the files the options name (an input table, a record).

        Parameters
        ----------
        base : Path or None
            The folder of the file that wrote the options; their paths are relative to it.

        Returns
        -------
        dict
            ``{file: content digest}``: what the run id adds, so that another file's
            content is another run. Nothing to read by default.
        """
        return {}


class NoOptions(AggregateOptions):
    """An aggregate without options."""


# The ``opts`` an aggregate's callables receive are its own options model (a subclass of
# AggregateOptions): a callable's parameters are contravariant, so the aliases say Any.
Evaluate = Callable[[np.ndarray, np.ndarray | None, Any], np.ndarray]
Points = Callable[[tuple[float, float] | None, np.ndarray, Any], np.ndarray]
Domain = Literal["frequency", "static", "time"]


@dataclass(frozen=True)
class TimeDomain:
    """How an aggregate is computed from a time-domain simulation, for a term of one output.

    The simulation is :func:`seatopt.model.timedomain.simulate`.

    Attributes
    ----------
    channels : callable
        ``(prefix, output, input, opts, fs) -> list of Channel``: what to record for the
        term (channel names start with ``prefix``; ``input`` is the output's frame input).
    reduce : callable
        ``(response, prefix, opts) -> (B,)``: the term's value from the
        :class:`~seatopt.model.timedomain.TimeResponse`.
    required : callable
        ``opts -> bool``: True when the options call for the time domain whatever the
        model (an input given as a record has no spectrum).

    The options (``opts``) provide the input: ``opts.simulation(input)`` returns the
    settings a simulation shares with the terms it can serve (a hashable key), and
    ``opts.history(fs)`` the input history with its warm-up (see
    :mod:`seatopt.comfort.terms`).
    """

    channels: Callable[..., list]
    reduce: Callable[..., np.ndarray]
    required: Callable[[Any], bool] = lambda opts: False
# (options, model, output name) -> options ready to evaluate (what they name read and checked)
Prepare = Callable[[Any, Any, str], AggregateOptions]


@dataclass(frozen=True)
class Aggregate:
    """A registered aggregate (see :mod:`seatopt.design.terms` for what it computes).

    Attributes
    ----------
    name : str
        What ``aggregate:`` says in a term.
    evaluate : callable
        ``(values, freq, opts) -> (B,)``.
    options : type of AggregateOptions
        The aggregate's own option fields.
    domain : {"frequency", "static", "time"}
        What the term is evaluated on: a frequency response, a static solution or a
        time-domain simulation.
    points : callable, optional
        ``(band, grid, opts) -> freq`` [Hz], the frequencies the term needs; by default
        the experiment grid's points inside ``band`` (which is then required).
    description : str
    unit : str, optional
        The unit of the aggregate's value (stored in Parquet metadata); None: that of the
        domain (:func:`seatopt.design.terms.term_unit`).
    time : TimeDomain, optional
        How to compute it from a simulation: required for ``domain="time"``; a frequency
        aggregate that has it is computed in the time domain on a model with end stops
        or friction, or when its options require it (a record input).
    values : {"modulus", "complex"}
        What ``evaluate`` receives for a frequency term: the modulus ``|H|`` (B, F), or
        the complex response (modulus and phase; e.g. ``fit`` against a target's phase).
    files : tuple of str
        Option names whose values are paths, relative to the file that writes the term
        (made absolute when the experiment is read, as a model path is).
    prepare : callable, optional
        ``(options, model, output) -> options``: reads what the options name (a target
        file) and checks it against the term's output, once, when the experiment is
        resolved; it raises :class:`~seatopt.config.base.LocatedError` (an option's field) or
        a :class:`~seatopt.errors.ConfigError` (a file's own error). Prepared options may
        define ``identity() -> dict``: the option values the run id hashes in place of
        the written ones (a file's content digest instead of its path).
    """

    name: str
    evaluate: Evaluate | None
    options: type[AggregateOptions] = NoOptions
    domain: Domain = "frequency"
    points: Points | None = None
    description: str = ""
    unit: str | None = None
    time: TimeDomain | None = None

    values: Literal["modulus", "complex"] = "modulus"
    files: tuple[str, ...] = ()
    prepare: Prepare | None = None

    def domain_for(self, opts: AggregateOptions, nonlinear: bool) -> Domain:
        """Return the domain a term of this aggregate is evaluated in.

        Parameters
        ----------
        opts : AggregateOptions
            The term's options.
        nonlinear : bool
            Whether the model has end stops or friction.

        Returns
        -------
        {"frequency", "static", "time"}
        """
        if self.domain == "frequency" and self.time is not None and (
                nonlinear or self.time.required(opts)):
            return "time"
        return self.domain


AGGREGATES = Registry("aggregate", {
    "rms": "seatopt.design.terms:RMS", "max": "seatopt.design.terms:MAX",
    "abs": "seatopt.design.terms:ABS", "value": "seatopt.design.terms:VALUE",
    "a_w": "seatopt.comfort.terms:A_W", "seat": "seatopt.comfort.terms:SEAT",
    "travel": "seatopt.comfort.terms:TRAVEL", "vdv": "seatopt.comfort.terms:VDV",
    "peak": "seatopt.comfort.terms:PEAK", "fit": "seatopt.design.fit:FIT",
})


def register_aggregate(name: str, evaluate: Evaluate | None, *,
                       options: type[AggregateOptions] = NoOptions, domain: Domain = "frequency",
                       points: Points | None = None, description: str = "",
                       unit: str | None = None, time: TimeDomain | None = None,
                       values: Literal["modulus", "complex"] = "modulus",
                       files: tuple[str, ...] = (), prepare: Prepare | None = None) -> Aggregate:
    """Make an :class:`Aggregate` and add it to :data:`AGGREGATES` (a name may be registered once).

    Parameters
    ----------
    name : str
        The name used in experiment files (``aggregate: <name>``).
    evaluate : callable
        ``(values (B, F), freq (F,) [Hz] or None, opts) -> (B,)``.
    options : type of AggregateOptions
        Pydantic model of the aggregate's own term fields.
    domain : {"frequency", "static", "time"}
    points : callable, optional
        ``(band, grid [Hz], opts) -> frequencies [Hz]`` to evaluate the response at.
    description : str
    unit : str, optional
        The unit of the value, when not the domain's (e.g. ``m/s^2``).
    time : TimeDomain, optional
        The time-domain computation (required for ``domain="time"``; ``evaluate`` may then
        be None).
    values, files, prepare
        As in :class:`Aggregate`.

    Returns
    -------
    Aggregate
    """
    if not (isinstance(options, type) and issubclass(options, AggregateOptions)):
        raise TypeError("options must be a subclass of AggregateOptions")
    if domain == "time" and time is None:
        raise TypeError("a time-domain aggregate needs time=TimeDomain(...)")
    return AGGREGATES.register(name, Aggregate(name, evaluate, options, domain, points,
                                               description, unit, time, values, tuple(files),
                                               prepare))


# --------------------------------------------------------------------------- input kinds

INPUTS = Registry("input kind", {
    "white": "seatopt.comfort.spectra:WhiteSpectrum",
    "iso8608": "seatopt.comfort.spectra:RoadSpectrum",
    "table": "seatopt.comfort.spectra:TableSpectrum",
    "record": "seatopt.comfort.records:RecordInput",
})
"""Input kinds a comfort spec, a comfort or time-domain term, ``ride`` and ``seat-test``
accept (``{kind: ..., ...}``): a strict pydantic model per kind, with ``describe()``,
``spectral`` (True: it has an acceleration PSD, ``acceleration_psd(f)``; False: a
record, time domain only), ``prepare(base)`` (read its file, relative to the folder of
the file naming it) and ``history(...)`` (see :mod:`seatopt.comfort.spectra`).
A new kind registers with ``INPUTS.register("mine", MyInput)``."""


def _input_kind(value: Any) -> Any:
    """Validate an input mapping as the model its ``kind`` names in :data:`INPUTS`."""
    if isinstance(value, BaseModel):
        return value
    if not isinstance(value, dict):
        raise ValueError("an input is a mapping with a kind (" + ", ".join(INPUTS) + ")")
    if "kind" not in value:
        raise LocatedError(("kind",), "required key is missing (one of " + ", ".join(INPUTS) + ")")
    return validate_located(INPUTS.check(value["kind"], ("kind",)), value)


InputSpec = Annotated[Any, pydantic.PlainValidator(_input_kind, json_schema_input_type=dict),
                      pydantic.PlainSerializer(lambda v: v.model_dump(mode="json"),
                                               return_type=dict)]
"""A field holding one input of any registered kind (validated by its ``kind``)."""


# --------------------------------------------------------------------------- polishers, executors

POLISHERS = Registry("polisher", {
    "compass": "seatopt.optimize.polish:COMPASS", "orthogonal": "seatopt.optimize.polish:ORTHOGONAL",
    "cma": "seatopt.optimize.polish:CMA",
})

EXECUTORS = Registry("executor", {
    "serial": "seatopt.run.executors:SerialExecutor", "process": "seatopt.run.executors:ProcessExecutor",
    "dask": "seatopt.run.executors:DaskExecutor",
})
