"""Experiment files: read, resolve (model, bounds, grid, terms), and hash.

An experiment file may ``extends:`` another (a path relative to it, or a name in
``configs/experiments``); mappings are merged recursively, the extending file winning.
An experiment is resolved once into a :class:`Resolved`: frozen and picklable, it is what
every later stage (the optimiser, a worker process, the run folder) receives; a variant
of it (other seeds, a finer grid) is derived from it without reading any file again.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import os
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from seatopt.config import extends, limits, paths
from seatopt.config.base import LocatedError, validate
from seatopt.config.experiment import Experiment, bound_problem
from seatopt.config.modelspec import ParameterKind, check_parameter_value
from seatopt.config.optimizer import optimizer_fields, without_inert
from seatopt.config.overrides import apply, blamed, culprit, run_name, with_weights
from seatopt.config.registry import AGGREGATES
from seatopt.config.terms import Grid, Term, merge_objectives, shorthand_terms
from seatopt.config.yamlio import FileLines, Lines, locate, tag_lines
from seatopt.design.export import load_design
from seatopt.design.terms import term_unit
from seatopt.errors import ConfigError, SeatoptError, SeatoptWarning
from seatopt.io import config_hash, file_problem, provenance
from seatopt.model.core import Model, load_model


class NominalOutsideBounds(SeatoptWarning):
    """A variable's nominal value lies outside its bounds (the paper's Table 7 has one)."""


def _deep_merge(base: dict, patch: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in patch.items():
        out[k] = _deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


# The sections an extending file's ``remove:`` deletes inherited entries of, and where
# each lies in an experiment mapping (``occupants`` names the members).
REMOVABLE: dict[str, tuple[str, ...]] = {
    "variables": ("variables",), "outputs": ("outputs",), "load_cases": ("load_cases",),
    "constraints": ("constraints",), "occupants": ("occupants", "members"),
    "objective.terms": ("objective", "terms"), "objective.report": ("objective", "report"),
    "model.parameters": ("model", "parameters"),
}


def _merge_experiment(base: dict, patch: dict, file: Path, lines: FileLines | None = None
                      ) -> dict:
    """Merge one extending experiment file (``patch``, with its ``lines``) into its ``base``.

    The inherited entries the extending file's ``remove:`` names are deleted
    (:func:`seatopt.config.extends.remove_entries`), then the file is merged recursively,
    the extending file winning; an objective form given by the extending file replaces the
    base's other form; an ``optimizer.algorithm`` other than the base's keeps only the
    base's optimizer fields that algorithm has. What would change nothing
    (``constraints: {}`` over a base's constraints) is an error
    (:func:`seatopt.config.extends.refuse_empty`).
    """
    lines = lines or {}
    patch = dict(patch)
    remove = patch.pop("remove", None)
    if not base:  # the root of the chain
        if ("remove",) in lines or remove is not None:
            raise ConfigError("'remove' needs 'extends': a file without a base has nothing to "
                              "remove", file=file, field="remove", line=lines.get(("remove",)))
        return copy.deepcopy(patch)
    extends.refuse_empty(base, patch, file, lines, ConfigError, REMOVABLE)
    if remove is not None or ("remove",) in lines:
        base = _remove(base, remove, patch, file, lines)
    base = copy.deepcopy(base)
    if isinstance(base.get("objective"), dict) and isinstance(patch.get("objective"), dict):
        base["objective"] = merge_objectives(base["objective"], patch["objective"])
    b_opt, p_opt = base.get("optimizer"), patch.get("optimizer")
    if isinstance(b_opt, dict) and isinstance(p_opt, dict) and "algorithm" in p_opt \
            and p_opt["algorithm"] != b_opt.get("algorithm", "ga"):
        keep = optimizer_fields(p_opt["algorithm"])  # another algorithm keeps only its own fields
        base["optimizer"] = {k: v for k, v in b_opt.items() if k in keep}
    return _deep_merge(base, patch)


def _remove(base: dict, remove: Any, patch: dict, file: Path, lines: FileLines) -> dict:
    """Return ``base`` without the entries ``remove:`` names.

    Removing every occupant drops the ``occupants`` section (the terms are then evaluated
    at the model's own parameters).
    """
    objective = patch["objective"] if isinstance(patch.get("objective"), dict) else {}
    if isinstance(remove, dict) and "objective.terms" in remove and "terms" in objective:
        raise ConfigError("this file's objective.terms replace all of the base's terms: nothing "
                          "inherited is left to remove", file=file, field="remove.objective.terms",
                          line=lines.get(("remove", "objective.terms")))
    shorthand = isinstance(base.get("objective"), dict) and "terms" not in base["objective"]
    hint = ("the base writes its objective as w1/w2/bands, whose terms and reported maxima "
            "are made from it: give objective.terms (and report) here to replace them"
            if shorthand else "")
    out = extends.remove_entries(base, remove, REMOVABLE, file, lines, ConfigError, "experiment",
                                 written=patch, hints={"objective.terms": hint,
                                                       "objective.report": hint})
    if isinstance(out.get("occupants"), dict) and out["occupants"].get("members") == {}:
        del out["occupants"]
    return out


def read_experiment(path: Path) -> tuple[dict, dict]:
    """Read an experiment file, resolving ``extends``.

    Returns the merged mapping (as written: before validation) and, for every field,
    ``(file, line)`` of where it was written, so an error in a base file is reported
    against the base file.
    """
    merged, chain = extends.resolve(path, "experiments", ConfigError, "experiment",
                                    _merge_experiment)
    tagged: dict = {}
    for file, _, lines in chain:
        tagged.update(tag_lines(lines, file))
    return merged, tagged


@dataclass(frozen=True, eq=False)
class Resolved:
    """An experiment ready to run: validated config, compiled model, arrays.

    Frozen and picklable: a worker receives it as it is. :meth:`with_seeds` and
    :meth:`with_grid` derive variants without reading a file.

    Attributes
    ----------
    config : Experiment
    source : Path or None
        The experiment file (None for a mapping).
    model : Model
        The model with the experiment's own outputs.
    names : list of str
        The design variables, in name order.
    lower, upper : ndarray
        Their bounds [SI units]; ``integer`` which are integers.
    freq : ndarray
        The objective's grid [Hz].
    lines : dict
        Where each field was written (for located errors).
    base : ndarray
        The model's full parameter row with the config's overrides [SI units].
    terms, report, constraints : dict
        Objective terms, report entries and constraints by name, in evaluation order.
    term_freq : dict
        The frequencies [Hz] of every frequency-domain term, report entry and constraint.
    occupants : dict
        Occupant name -> full parameter row.
    where : dict
        Term, report entry or constraint name -> the field it was written as.
    overrides : dict
        The dotted fields set from outside the file, as applied (a weight that followed
        the other included).
    domains : dict
        Term, report entry or constraint name -> where it is evaluated (:meth:`domain`).
    files : dict
        The input files the terms read (PSD tables, records): field -> SHA-256 of the
        content; part of the run id.
    """

    config: Experiment
    source: Path | None
    model: Model
    names: list[str]
    lower: np.ndarray
    upper: np.ndarray
    integer: np.ndarray
    freq: np.ndarray
    lines: Lines
    base: np.ndarray
    terms: dict[str, Term]
    report: dict[str, Term]
    constraints: dict[str, Term]
    term_freq: dict[str, np.ndarray]
    occupants: dict[str, np.ndarray]
    where: dict[str, tuple] = dataclasses.field(default_factory=dict)  # name -> field written
    overrides: dict[str, Any] = dataclasses.field(default_factory=dict)  # as applied
    domains: dict[str, str] = dataclasses.field(default_factory=dict)  # name -> where evaluated
    files: dict[str, str] = dataclasses.field(default_factory=dict)  # field -> content digest

    def domain(self, name: str) -> str:
        """Return where the term, report entry or constraint ``name`` is evaluated.

        ``frequency``, ``static`` or ``time``: a frequency aggregate with a time-domain
        form is simulated on a model with end stops or friction, or for a record input.
        """
        return self.domains.get(name) or self.metrics[name].domain

    @property
    def hash(self) -> str:
        """The run id: the hash of :meth:`identity` and of the code.

        The code is :func:`seatopt.io.provenance.code_identity`: other code, other run folder.
        """
        return config_hash({"config": self.config_hash, "code": provenance.code_identity()})

    @property
    def config_hash(self) -> str:
        """Hash of :meth:`identity` alone (config and model, whatever the code)."""
        return config_hash(self.identity())

    def identity(self) -> dict[str, Any]:
        """Return what determines the numbers: config minus seeds and output, plus the model."""
        cfg = self.config.model_dump(mode="json")
        cfg["optimizer"].pop("seeds")
        cfg["optimizer"] = without_inert(cfg["optimizer"])  # a field that does nothing: not hashed
        cfg.pop("output")
        cfg.pop("description")
        cfg["model_spec"] = self.model.spec.model_dump(mode="json")
        if self.files:  # the content of the input files the terms read (none: as before)
            cfg["input_files"] = dict(sorted(self.files.items()))
        for name, t in self.metrics.items():  # e.g. a fit's target by content, not by path
            if hasattr(t.options, "identity"):
                section = cfg["constraints"] if name in self.constraints else \
                    cfg["objective"]["report" if name in self.report else "terms"]
                section[name].update(t.options.identity())
        return cfg

    @property
    def problem_hash(self) -> str:
        """Hash of the optimisation problem alone (model, variables, objective).

        What a best-known value belongs to, whatever optimiser found it.
        """
        ident = self.identity()
        ident.pop("optimizer")
        ident.pop("name")
        return config_hash(ident)

    @property
    def run_dir(self) -> Path:
        """The run folder, ``<output>/<name>/<run id>``."""
        return Path(self.config.output) / self.config.name / self.hash

    # ----------------------------------------------------------------- variants
    def with_seeds(self, seeds: Any) -> Resolved:
        """Return the same experiment with other seeds (validated: distinct, >= 0, the limits)."""
        data = self.config.optimizer.model_dump(mode="json")
        given = list(seeds)
        bad = [s for s in given if isinstance(s, bool) or not isinstance(s, (int, np.integer))]
        if bad:  # 0.5 must not run seed 0
            raise ConfigError("seeds are whole numbers >= 0", file=self.source,
                              field="optimizer.seeds", found=repr(bad[0]))
        data["seeds"] = [int(s) for s in given]
        try:
            opt = validate(type(self.config.optimizer), data, file=self.source)
        except SeatoptError as exc:
            raise ConfigError(exc.message, file=self.source, found=exc.found,
                              field="optimizer" + (f".{exc.field}" if exc.field else "")) from None
        cfg = self.config.model_copy(update={"optimizer": opt})
        values = cfg.batch_values(_own_points(self.metrics, self.term_freq))
        if values > limits.get("batch_values"):
            raise ConfigError(limits.message("batch_values", values), file=self.source,
                              field="optimizer.seeds")
        return dataclasses.replace(self, config=cfg)

    def with_grid(self, *, df: float) -> Resolved:
        """Return the same experiment on a grid of step ``df`` [Hz].

        The limits are lifted: it serves a check of one design at a time, e.g. the grid
        check of an optimum.
        """
        objective = self.config.objective
        with limits.lifted():
            grid = Grid(fmin=objective.grid.fmin, fmax=objective.grid.fmax, df=df)
            cfg = self.config.model_copy(update={"objective": objective.model_copy(update={"grid": grid})})
            freq = grid.points()
            term_freq = _term_frequencies(self.metrics, grid, freq, self.where, self.source, self.lines,
                                          self.domains)
        return dataclasses.replace(self, config=cfg, freq=freq, term_freq=term_freq)

    # ----------------------------------------------------------------- what it stores
    @property
    def metrics(self) -> dict[str, Term]:
        """Everything a run stores per design beside the objective, by name.

        The terms, the report entries and the constraints.
        """
        return {**self.terms, **self.report, **self.constraints}

    @property
    def objective_unit(self) -> str:
        """The unit of the objective: that of its weighted terms when they share one.

        Else ``mixed``.
        """
        units = {term_unit(t, self.model) for t in self.terms.values() if t.weight > 0}
        return units.pop() if len(units) == 1 else "mixed"

    def units(self) -> dict[str, str]:
        """Return the unit of every column a run stores about a design.

        ``objective``, each term, report entry and constraint
        (:func:`seatopt.design.terms.term_unit`), the total constraint ``violation`` and
        each variable.
        """
        m = self.model
        out = {"objective": self.objective_unit,
               **{n: term_unit(t, m) for n, t in self.metrics.items()}}
        if self.constraints:
            cu = {out[n] for n in self.constraints}
            out["violation"] = cu.pop() if len(cu) == 1 else "mixed"
        out.update({n: m.parameter_unit(n) for n in self.names})
        return out

    def error(self, loc: tuple, message: str, **kw: Any) -> ConfigError:
        """Make a :class:`ConfigError` located at the field ``loc`` of the experiment.

        Its file and line: a base file's for an inherited field.
        """
        return _err(self.source, self.lines, loc, message, **kw)

    def __repr__(self) -> str:
        """Show the name, source, model, objective, variables, optimizer and run folder."""
        c, o = self.config, self.config.optimizer
        src = f" from {self.source}" if self.source else ""
        seeds = o.seeds if len(o.seeds) <= 6 else f"[{o.seeds[0]}, ..., {o.seeds[-1]}] ({len(o.seeds)})"
        return (f"Resolved experiment {c.name!r}{src}\n"
                f"  model      {self.model.name} ({len(self.model.dofs)} DOFs)\n"
                f"  objective  {objective_text(c.objective)} [{self.objective_unit}]\n"
                f"  variables  {len(self.names)}: {' '.join(self.names)}\n"
                f"  optimizer  GA population {o.population}, <= {o.max_generations} generations, "
                f"seeds {seeds}\n"
                f"  run folder {self.run_dir}")


def objective_text(objective: Any) -> str:
    """Write the objective as a formula, ``y = 0.5*RMS(sth_x, 1-2 Hz) + 0.5*RMS(sth, 4-8 Hz)``.

    A vector objective as ``minimise (RMS(sth_x, 1-2 Hz), RMS(sth, 4-8 Hz))``.
    """
    vector = objective.combine == "vector"
    terms = [term_text(t) if t.weight == 1 or vector else f"{t.weight:g}*{term_text(t)}"
             for t in objective.terms.values() if t.weight != 0 or vector]
    return ("minimise (" + ", ".join(terms) + ")") if vector else "y = " + " + ".join(terms)


def term_text(term: Term) -> str:
    """Write a term as its aggregate of its output.

    ``RMS(sth, 4–8 Hz)``, ``abs(pelvis_sag, load gravity)``, ``a_w(sth)``: over its band,
    under its load case, or as its aggregate says.
    """
    where = (f", {term.band[0]:g}–{term.band[1]:g} Hz" if term.band is not None else
             f", load {term.load}" if term.load is not None else "")
    return f"{_AGGREGATE_TEXT.get(term.aggregate, term.aggregate)}({term.output}{where})"


_AGGREGATE_TEXT = {"rms": "RMS", "max": "max"}


def _origin(lines: Lines, loc: tuple, file: Path | None) -> Path | None:
    """Return the file that wrote the field at ``loc`` (a base file, for an inherited field)."""
    where = locate(lines, loc)
    return Path(where[0]) if where and where[0] else file


def _err(resolved_file: Path | None, lines: Lines, loc: tuple, message: str, **kw: Any
         ) -> ConfigError:
    where = locate(lines, loc)
    return ConfigError(message, file=(where[0] if where and where[0] else resolved_file),
                       field=".".join(map(str, loc)), line=where[1] if where else None, **kw)


@contextlib.contextmanager
def _at_field(file: Path | None, lines: Lines, loc: tuple, *, own_file: bool = True) -> Iterator[None]:
    """Report a :class:`SeatoptError` raised inside as an error of the experiment's field ``loc``.

    With ``own_file``, an error that names a file of its own (a line of a model or input
    file) is raised as it is.
    """
    try:
        yield
    except SeatoptError as exc:
        if own_file and exc.file is not None:
            raise
        raise _err(file, lines, loc, exc.message, expected=exc.expected) from None


def load_experiment(source: str | Path | dict, *, overrides: dict[str, Any] | None = None,
                    model_file: str | Path | None = None) -> Resolved:
    """Read, validate and resolve an experiment.

    Parameters
    ----------
    source : str, Path or dict
        An experiment name in ``configs/experiments``, a path to a YAML file, or the
        mapping itself.
    overrides : dict, optional
        Dotted field paths to values (``{"objective.w1": 0.3}``), applied before
        validation, by the rule of :mod:`seatopt.config.overrides` (the one of ``--set``
        and of sweeps): a weight given alone sets the other to 1 minus it; overrides that
        change the numbers rename the run (``<name>__objective.w1_0.3``); an error they
        cause names the override (``--set objective.w1``).
    model_file : path, optional
        The file a relative model path of a mapping ``source`` names (a stored run's
        ``model_file``); by default a model path is relative to the file that names it
        (the working directory for a mapping).

    Returns
    -------
    Resolved

    Raises
    ------
    ConfigError, ModelError
        Located errors (file, field, line).
    """
    lines: Lines
    file: Path | None
    if isinstance(source, dict):
        data, lines, file = copy.deepcopy(source), {}, None
    else:
        file = paths.resolve(source, "experiments")
        data, lines = read_experiment(file)
    given = dict(overrides or {})
    ov = with_weights(given)
    try:
        if ov:
            lines = apply(data, lines, ov, str(file) if file else None)
            if "name" not in given and isinstance(data.get("name"), str):
                data["name"] = run_name(data["name"], given)
        return _resolve(data, lines, file, model_file, ov)
    except SeatoptError as exc:
        key = culprit(exc, list(given))
        if key is None:
            raise
        raise blamed(exc, key) from None


def _resolve(data: dict, lines: Lines, file: Path | None, model_file: str | Path | None,
             applied: dict[str, Any]) -> Resolved:
    raw_objective = data.get("objective")
    _apply_design(data, lines, file)
    _absolute_files(data, lines, file)
    cfg: Experiment = validate(Experiment, data, file=file, lines=lines)
    model = _model(cfg, lines, file, model_file)
    if cfg.outputs:
        model = _with_outputs(model, cfg, file, lines)
    with _at_field(file, lines, ("model", "parameters"), own_file=False):
        base = np.asarray(model.params(cfg.model.parameters))[0]  # plain floats for numerics
    names, lower, upper, integer = _variables(cfg, model, base, file, lines)
    fixed = model.fixed_nonlinear_problem(base, names, lower, upper)
    if fixed:  # e.g. --set model.parameters.stroke=0: every design inadmissible
        e, section, field, why = fixed
        raise _err(file, lines, ("model", "parameters"), f"elements.{e}.{section}.{field}: {why} "
                   "for every design (no variable changes it)")

    obj = cfg.objective
    where = {**{n: ("objective", "terms", n) for n in obj.terms},
             **{n: ("objective", "report", n) for n in obj.report},
             **{n: ("constraints", n) for n in cfg.constraints}}
    if isinstance(raw_objective, dict) and "w1" in raw_objective:  # written as the shorthand
        where.update({n: ("objective", *loc) for n, loc in shorthand_terms(raw_objective)[2].items()})
    resolved = {}
    for name, t in {**obj.terms, **obj.report, **cfg.constraints}.items():
        if t.output not in model.output_kinds:
            raise _err(file, lines, where[name] + ("output",), f"model {model.name!r} has no output "
                       f"{t.output!r}", expected=f"one of {', '.join(model.output_names)} (or define "
                       "it in 'outputs')")
        if t.domain == "static" and model.output_kinds[t.output] != "response":
            raise _err(file, lines, where[name] + ("output",), f"output {t.output!r} is of kind "
                       f"{model.output_kinds[t.output]!r}: it has no static value",
                       expected="an output of kind 'response' for a static aggregate")
        resolved[name] = _prepared(t, model, where[name], file, lines)
    domains, files = _domains(cfg, model, where, file, lines)
    freq = obj.grid.points()
    term_freq = _term_frequencies(resolved, obj.grid, freq, where, file, lines, domains)
    values = cfg.batch_values(_own_points(resolved, term_freq))  # the schema's count, with the targets'
    if values > limits.get("batch_values"):
        raise _err(file, lines, ("optimizer", "population"), limits.message("batch_values", values))
    occupants = _occupants(cfg, model, base, names, file, lines)
    terms, report, constraints = ({n: resolved[n] for n in section}
                                  for section in (obj.terms, obj.report, cfg.constraints))
    return Resolved(cfg, file, model, names, np.array(lower), np.array(upper), np.array(integer),
                    freq, lines, base, terms, report, constraints, term_freq, occupants, where,
                    applied, domains, files)


def _model(cfg: Experiment, lines: Lines, file: Path | None, model_file: str | Path | None
           ) -> Model:
    """Load the experiment's model: a name in ``configs/models``, or a path.

    A model path is relative to the experiment file that names it, or is ``model_file``
    when given.
    """
    model_name = cfg.model.name
    if paths.looks_like_path(model_name):
        # A model path is relative to the experiment file that names it (never the cwd).
        origin = _origin(lines, ("model", "name"), file)
        p = Path(model_name)
        if model_file is not None:
            p = Path(model_file)
        elif not p.is_absolute() and origin is not None:
            p = origin.parent / p
        problem = file_problem(p)
        if problem:
            raise _err(file, lines, ("model", "name"), f"the model file {problem}: {p}",
                       expected="a model name or a path relative to this file")
        model_name = str(p)
    with _at_field(file, lines, ("model", "name")):
        return load_model(model_name)


def _variables(cfg: Experiment, model: Model, base: np.ndarray, file: Path | None, lines: Lines
               ) -> tuple[list[str], list[float], list[float], list[bool]]:
    """Return the design variables' names, lower and upper bounds [SI units] and integer flags.

    A bound given as a scale multiplies the nominal value of ``base``, which must then be
    > 0; an integer variable's bounds are rounded inwards.
    """
    rows: list[tuple[str, float, float, bool]] = []  # (name, lower, upper, integer)
    outside: list[str] = []  # NominalOutsideBounds notices
    # Variables in name order: the GA's numbers then depend on the config's content, not
    # on the order its keys were written in (the config hash ignores key order too).
    for name, var in sorted(cfg.variables.items()):
        if name not in model.param_index:
            raise _err(file, lines, ("variables", name),
                       f"variable {name!r} is not a parameter of model {model.name!r}",
                       expected=f"one of {', '.join(model.param_names)}")
        nominal = base[model.param_index[name]]
        if var.scale is None:
            assert var.lower is not None and var.upper is not None  # Variable: bounds or scale
            lo, hi = var.lower, var.upper
        elif nominal <= 0:  # [0, 0] or inverted bounds: a scale needs a positive nominal
            raise _err(file, lines, ("variables", name), f"a scale multiplies the nominal value "
                       f"{nominal:g}, which must be > 0 for it", expected="lower and upper bounds")
        else:
            lo, hi = var.scale[0] * nominal, var.scale[1] * nominal
        if var.integer:
            lo, hi = float(np.ceil(lo)), float(np.floor(hi))
            if lo > hi:
                raise _err(file, lines, ("variables", name),
                           f"no integer lies between the bounds {lo} and {hi}")
        for which, value in (("lower", lo), ("upper", hi)):
            problem = bound_problem(which, value, "" if var.scale is None else
                                    f" (scale {var.scale[which == 'upper']:g} x nominal {nominal:g})")
            if problem:
                raise _err(file, lines, ("variables", name), problem)
        if not lo <= nominal <= hi:
            outside.append(f"{file or 'config'}: variables.{name}: nominal value {nominal:g} lies "
                           f"outside the bounds [{lo:g}, {hi:g}]")
        if cfg.optimizer.encoding == "log" and lo <= 0:
            raise _err(file, lines, ("variables", name), "log encoding needs a lower bound > 0",
                       found=f"{lo:g}")
        rows.append((name, lo, hi, var.integer))
    for text in outside:  # once every variable is valid: no notice before an error line
        warnings.warn(text, NominalOutsideBounds, stacklevel=4)
    names, lower, upper, integer = (list(column) for column in zip(*rows, strict=True))
    return names, lower, upper, integer


def _domains(cfg: Experiment, model: Model, where: dict[str, tuple], file: Path | None,
             lines: Lines) -> tuple[dict[str, str], dict[str, str]]:
    """Return where each term, report entry and constraint is evaluated, and its input files.

    The input files are read (relative to the file that wrote them) and checked; the
    result is ``(domains, {field: digest})``.

    A frequency aggregate with a time-domain form (``a_w``, ``seat``, ``travel``) is
    simulated on a model with end stops or friction, or for a record input; any other
    frequency-domain term on such a model is refused (it would linearise it), as is an
    option that belongs to the other domain.
    """
    domains, files = {}, {}
    for name, t in {**cfg.objective.terms, **cfg.objective.report, **cfg.constraints}.items():
        loc = where[name]
        agg = AGGREGATES[t.aggregate]
        origin = _origin(lines, loc + ("spectrum", "file"), file)
        with _at_field(file, lines, loc):
            digests = t.options.prepare(None if origin is None else origin.parent)
        if digests:
            files[".".join(map(str, loc)) + ".spectrum"] = " ".join(digests.values())
        domain = agg.domain_for(t.options, model.is_nonlinear)
        for other, fields in type(t.options).DOMAIN_FIELDS.items():
            given = [f for f in fields if f in t.options.model_fields_set]
            if other != domain and given:
                why = ("the model has end stops or friction" if model.is_nonlinear else
                       "the input is a record" if domain == "time" else
                       "the model is linear and the input a spectrum")
                raise _err(file, lines, loc + (given[0],), f"{given[0]} is an option of the "
                           f"{other} domain, but this term is evaluated in the {domain} domain "
                           f"({why})")
        if domain == "frequency":
            with _at_field(file, lines, loc + ("aggregate",), own_file=False):
                model.require_linear(f"{'.'.join(map(str, loc))} ({t.aggregate})")
        if domain == "time":
            check = getattr(t.options, "check_history", None)
            if check is not None:
                try:
                    check(".".join(map(str, loc)))
                except SeatoptError as exc:
                    if exc.file is None:
                        raise _err(file, lines, loc + ((exc.field,) if exc.field else ()),
                                   exc.message, expected=exc.expected) from None
                    raise
        domains[name] = domain
    return domains, files


def _prepared(t: Term, model: Model, loc: tuple, file: Path | None, lines: Lines) -> Term:
    """Return the term with its aggregate's options prepared.

    E.g. a target read and checked against the output
    (:attr:`seatopt.config.registry.Aggregate.prepare`); the term itself when its
    aggregate prepares nothing.
    """
    agg = AGGREGATES[t.aggregate]
    if agg.prepare is None:
        return t
    try:
        options = agg.prepare(t.options, model, t.output)
    except LocatedError as exc:
        raise _err(file, lines, loc + exc.loc, str(exc), found=exc.found) from None
    out = t.model_copy()
    out._options = options
    return out


def _absolute_files(data: dict, lines: Lines, file: Path | None) -> None:
    """Make the paths a term's aggregate options name absolute, in place.

    These are :attr:`Aggregate.files`, e.g. a fit's target, relative to the file that
    wrote them (the working directory for a mapping): the config then holds absolute
    paths, as a run's record needs.
    """
    for loc in (("objective", "terms"), ("objective", "report"), ("constraints",)):
        terms = extends.at_path(data, loc)
        if not isinstance(terms, dict):
            continue
        for name, term in terms.items():
            agg = term.get("aggregate") if isinstance(term, dict) else None
            if not isinstance(agg, str) or agg not in AGGREGATES:
                continue  # the schema reports it
            for key in AGGREGATES[agg].files:
                value = term.get(key)
                if isinstance(value, str) and value and not Path(value).is_absolute():
                    origin = _origin(lines, (*loc, name, key), file)
                    base = origin.parent if origin is not None else Path.cwd()
                    term[key] = os.path.normpath((base / value).absolute())  # no '..' in messages


def _term_frequencies(terms: dict[str, Term], g: Grid, freq: np.ndarray, where: dict[str, tuple],
                      file: Path | None, lines: Lines, domains: dict[str, str]
                      ) -> dict[str, np.ndarray]:
    """Return the frequencies [Hz] of every frequency term.

    ``terms`` are resolved, their options prepared: the grid's points in the term's band,
    or the aggregate's own (:attr:`seatopt.config.registry.Aggregate.points`).
    """
    out = {}
    for name, t in terms.items():
        if domains.get(name, t.domain) != "frequency":
            continue
        agg = AGGREGATES[t.aggregate]
        if agg.points is not None:
            f = np.asarray(agg.points(t.band, freq, t.options), float)
            if f.size == 0:
                raise _err(file, lines, where[name], "the term's frequencies hold no point")
        else:
            assert t.band is not None  # Term: a frequency aggregate without points has a band
            tol = 1e-9 * max(1.0, g.df)
            f = freq[(freq >= t.band[0] - tol) & (freq <= t.band[1] + tol)]
            if f.size == 0:
                raise _err(file, lines, where[name], f"the band [{t.band[0]}, {t.band[1]}] Hz holds "
                           f"no point of the grid (fmin {g.fmin}, df {g.df})")
        out[name] = f
    return out


def _own_points(terms: dict[str, Term], term_freq: dict[str, np.ndarray]) -> dict[str, int]:
    """Return the number of points of each term whose aggregate chooses its own (a fit's)."""
    return {n: term_freq[n].size for n, t in terms.items()
            if n in term_freq and AGGREGATES[t.aggregate].points is not None}


def _with_outputs(model: Model, cfg: Experiment, file: Path | None, lines: Lines) -> Model:
    """Return the model with the experiment's own outputs added (validated as a model's outputs)."""
    clash = sorted(set(cfg.outputs) & set(model.output_names))  # every kind of output
    if clash:
        raise _err(file, lines, ("outputs", clash[0]), f"model {model.name!r} already has an "
                   f"output {clash[0]!r}")
    try:
        return model.with_outputs({k: v.model_dump(mode="json") for k, v in cfg.outputs.items()})
    except SeatoptError as exc:
        raise _err(file, lines, tuple((exc.field or "outputs").split(".")), exc.message) from None


def mass_parameters(model: Model) -> list[str]:
    """Return the names of the model's parameters of kind mass, in model order."""
    return [n for n, k in zip(model.param_names, model.kinds, strict=True) if k == ParameterKind.mass]


def _occupants(cfg: Experiment, model: Model, base: np.ndarray, names: list[str],
               file: Path | None, lines: Lines) -> dict[str, np.ndarray]:
    """Each occupant's full parameter row: segment masses scaled, then explicit overrides."""
    occ = cfg.occupants
    if occ is None:
        return {}

    known = mass_parameters(model)
    for j, p in enumerate(occ.masses or ()):
        if p not in known:
            raise _err(file, lines, ("occupants", "masses", j), f"{p!r} is not a mass parameter "
                       f"of model {model.name!r}", expected="one of " + ", ".join(known))
    masses = [model.param_index[p] for p in (known if occ.masses is None else occ.masses)]
    out = {}
    for name, o in occ.members.items():
        row = base.copy()
        if o.body_mass is not None:
            assert occ.reference_body_mass is not None  # Occupants: body_mass needs it
            row[masses] = base[masses] * (o.body_mass / occ.reference_body_mass)
            problem = _scaled_problem(model, row, masses, {*names, *o.parameters})
            if problem:
                raise _err(file, lines, ("occupants", "members", name, "body_mass"), problem)
        for p, v in o.parameters.items():
            loc = ("occupants", "members", name, "parameters", p)
            if p not in model.param_index:
                raise _err(file, lines, loc, f"{p!r} is not a parameter of model {model.name!r}",
                           expected=f"one of {', '.join(model.param_names)}")
            if p in names:
                raise _err(file, lines, loc, f"{p!r} is a design variable; an occupant cannot set it")
            problem = check_parameter_value(model.kinds[model.param_index[p]], v)
            if problem:
                raise _err(file, lines, loc, f"parameter {p} {problem}")
            row[model.param_index[p]] = v
        out[name] = row
    return out


def _scaled_problem(model: Model, row: np.ndarray, masses: list[int], kept: set[str]
                    ) -> str | None:
    """Say why a mass an occupant's body mass scaled in ``row`` is not admissible, or None.

    ``masses`` are the scaled parameters' indices; those named in ``kept`` (design
    variables, the occupant's own parameters) take other values.
    """
    for j in masses:
        p = model.param_names[j]
        problem = None if p in kept else check_parameter_value(model.kinds[j], float(row[j]))
        if problem:
            return f"parameter {p} scaled by body_mass / reference_body_mass {problem}"
    return None


def _apply_design(data: dict, lines: Lines, file: Path | None) -> None:
    """``model: {design: best.yaml}``: the design file's model and parameters, in place.

    The path is relative to the file that wrote it; parameters written beside ``design``
    win over the design's. The design's values (not its path) then enter the config, so
    the run id follows the numbers.
    """
    model = data.get("model")
    if not isinstance(model, dict) or "design" not in model:
        return

    ref = model.pop("design")
    if not isinstance(ref, str):
        raise _err(file, lines, ("model", "design"), "model.design is a path to a design file",
                   found=repr(ref))
    origin = _origin(lines, ("model", "design"), file)
    p = Path(ref)
    p = p if p.is_absolute() or origin is None else origin.parent / p
    if not p.is_file():
        raise _err(file, lines, ("model", "design"), f"the design file does not exist: {p}",
                   expected="a path relative to this file")
    design = load_design(p)
    if "name" in model and Path(str(model["name"])).stem != Path(design.model).stem:
        raise _err(file, lines, ("model", "name"), f"the design {p.name} is for model "
                   f"{design.model!r}, not {model['name']!r}")
    model.setdefault("name", design.model)
    model["parameters"] = {**design.parameters, **(model.get("parameters") or {})}
