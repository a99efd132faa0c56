"""Seat designs as YAML files: an optimum exported with its variables' units.

A design file is read back by ``seatopt curves``/``describe``/``compare`` and by
experiment files (``model: {design: ...}``).

A design file::

    seatopt_design: 1
    model: harsha9                      # a model name, or a model file path relative to this file
    parameters:                         # SI units; the unit is checked against the model
      k1v: {value: 1600, unit: N/m}
      c1v: {value: 10, unit: N*s/m}
    source: {experiment: harsha9_rms_w0.5, run: ../runs/..., seed: 0, objective: 0.3335}

``source`` is informative (where the design came from; its ``run`` relative to this file)
and never changes a number. A design file is portable: its paths are relative to it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
import yaml

from seatopt.config import paths
from seatopt.config.yamlio import Dumper, line_of, load_yaml
from seatopt.errors import ConfigError, ModelError
from seatopt.io import write_text
from seatopt.model.core import Model, load_model

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from seatopt.design.experiment import Resolved
    from seatopt.model.frequency_response import FrequencyResponse

FORMAT = 1
KEYS = {"seatopt_design", "model", "parameters", "source", "description"}


@dataclass
class Design:
    """A seat design: a model and parameter values that differ from its nominal ones.

    Attributes
    ----------
    model : str
        Model name, or the model file's path (absolute once read; written relative to the
        design file).
    parameters : dict
        Parameter name -> value [SI units].
    units : dict
        Parameter name -> SI unit.
    source : dict
        Where the design came from (experiment, run folder, seed, objective, metrics).
    file : Path, optional
        The file it was read from.
    """

    model: str
    parameters: dict[str, float]
    units: dict[str, str] = field(default_factory=dict)
    source: dict[str, Any] = field(default_factory=dict)
    file: Path | None = None
    description: str = ""

    def load_model(self) -> Model:
        """Load the design's model (its nominal parameters; see :attr:`parameters`)."""
        return load_model(self.model)

    def frequency_response(self, freq_hz: ArrayLike, *, label: str | None = None) -> FrequencyResponse:
        """Compute the design's :class:`~seatopt.model.frequency_response.FrequencyResponse`.

        Parameters
        ----------
        freq_hz : array_like
            Frequencies [Hz].
        label : str, optional
            The design's name in the response (default :attr:`label`).

        Returns
        -------
        FrequencyResponse
            One design.
        """
        return self.load_model().frequency_response(freq_hz, self.parameters,
                                                    designs=[label or self.label])

    @property
    def label(self) -> str:
        """A short name: the source experiment and seed (or front row), else the file or model."""
        s = self.source
        if "experiment" in s and "front_row" in s:
            return f"{s['experiment']} front row {s['front_row']}"
        if "experiment" in s and "seed" in s:
            return f"{s['experiment']} seed {s['seed']}"
        return self.file.stem if self.file else self.model

    def to_yaml(self, folder: str | Path | None = None) -> str:
        """Return the design file's text.

        Paths (a model file, the source run) are written relative to ``folder``, the
        folder the file is written to (default: as they are).
        """
        def rel(p: str) -> str:
            return os.path.relpath(Path(p).absolute(), Path(folder).absolute()) if folder else p

        model = rel(self.model) if paths.looks_like_path(self.model) else self.model
        source = dict(self.source)
        if source.get("run"):
            source["run"] = rel(str(source["run"]))
        head = [f"# seatopt design: {self.description or self.label}",
                "# Parameters in SI units; read back by `seatopt curves`, `seatopt describe`,",
                "# `seatopt compare` and by experiment files (model: {design: <this file>})."]
        body = {"seatopt_design": FORMAT, "model": model,
                "parameters": {n: {"value": _plain(v), "unit": self.units.get(n, "")}
                               for n, v in sorted(self.parameters.items())}}
        if self.description:
            body["description"] = self.description
        if source:
            body["source"] = {k: _plain(v) for k, v in source.items()}
        # The project's Dumper quotes what YAML 1.2 would read as a number (a run id of
        # digits and one 'e'), so that the file reads back as written.
        text = yaml.dump(body, Dumper=Dumper, sort_keys=False, default_flow_style=None, width=100)
        return "\n".join(head) + "\n" + text

    def write(self, path: str | Path) -> Path:
        """Write the design as YAML (atomically), its paths relative to ``path``."""
        return write_text(path, self.to_yaml(Path(path).parent))

    def __repr__(self) -> str:
        """Show the model, the source and every parameter with its unit."""
        vals = ", ".join(f"{n}={v:.10g} {self.units.get(n, '')}".rstrip()
                         for n, v in sorted(self.parameters.items()))
        src = f" from {self.label}" if self.source else ""
        return f"Design(model={self.model!r}{src}: {vals})"


def _plain(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return int(f) if f.is_integer() and abs(f) < 2**53 else f
    if isinstance(v, Path):
        return str(v)
    return v


def is_design_file(name: str | Path) -> bool:
    """Tell whether ``name`` is a YAML file whose top level has ``seatopt_design``."""
    p = Path(str(name))
    try:
        if not (paths.looks_like_path(str(name)) and p.is_file()):
            return False
    except (OSError, ValueError):  # a name too long, a NUL: the caller's own reader reports it
        return False
    try:
        data, _ = load_yaml(p)
    except Exception:  # not YAML: not a design (the caller's own reader reports it)
        return False
    return isinstance(data, dict) and "seatopt_design" in data


def load_design(path: str | Path) -> Design:
    """Read and check a design file (units against the model's parameter kinds).

    Raises
    ------
    ConfigError
        Naming the file, field, line and what was expected.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError("the design file does not exist", file=path)
    data, lines = load_yaml(path)

    def err(msg: str, loc: tuple, **kw: Any) -> ConfigError:
        return ConfigError(msg, file=path, field=".".join(map(str, loc)) or None,
                           line=line_of(lines, loc), **kw)

    if not isinstance(data, dict) or data.get("seatopt_design") != FORMAT:
        raise err("not a seatopt design file", ("seatopt_design",),
                  expected=f"a mapping with seatopt_design: {FORMAT}")
    unknown = sorted(set(data) - KEYS)
    if unknown:
        raise err(f"unknown key {unknown[0]!r}", (unknown[0],), expected=f"one of {', '.join(sorted(KEYS))}")
    model_name = data.get("model")
    if not isinstance(model_name, str) or not model_name:
        raise err("a design names its model", ("model",), expected="a model name or path")
    if paths.looks_like_path(model_name) and not Path(model_name).is_absolute():
        model_name = str((path.parent / model_name).resolve())  # relative to the design file
    model = load_model(model_name)
    params = data.get("parameters")
    if not isinstance(params, dict) or not params:
        raise err("a design lists its parameters", ("parameters",),
                  expected="{name: {value: number, unit: SI unit}}")
    values, units = {}, {}
    for name, item in params.items():
        loc = ("parameters", name)
        if name not in model.param_index:
            raise err(f"{name!r} is not a parameter of model {model.name!r}", loc,
                      expected=f"one of {', '.join(model.param_names)}")
        si = model.parameter_unit(name)
        if isinstance(item, dict):
            extra = sorted(set(item) - {"value", "unit"})
            if extra or "value" not in item:
                raise err("a parameter is {value: number, unit: SI unit}", loc,
                          found=repr(item))
            value, unit = item["value"], item.get("unit", si)
        else:
            value, unit = item, si
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
            raise err("the value is not a finite number", (*loc, "value"), found=repr(value))
        if unit != si:
            raise err(f"unit {unit!r} for {name}: designs are in SI units", (*loc, "unit"),
                      expected=si, found=str(unit))
        values[name], units[name] = float(value), si
    _admissible(model, values, err)
    source = data.get("source") or {}
    if not isinstance(source, dict):
        raise err("source is a mapping", ("source",))
    return Design(model_name, values, units, source, path, str(data.get("description", "")))


def _admissible(model: Model, values: dict[str, float], err: Any) -> None:
    """Refuse a design value the model cannot hold (kind-specific), at its file and line."""
    try:
        model.params(values)
    except ModelError as exc:
        bad = exc.field if exc.field in values else next(iter(values))
        raise err(exc.message, ("parameters", bad), expected=exc.expected, found=exc.found) from None


def check_columns(columns: Any, needed: Any, file: str | Path | None) -> None:
    """Refuse a stored table (``optima.parquet``, ``pareto.parquet``) that lacks a column.

    Parameters
    ----------
    columns : iterable of str
        The table's columns (or a row's index).
    needed : iterable of str
        The columns the caller reads: ``seed``, the variables, the terms.
    file : str or Path, optional
        The table or its run folder, named in the error.

    Raises
    ------
    ConfigError
        The first missing column, with the table's columns.
    """
    have = set(columns)
    missing = [c for c in needed if c not in have]
    if missing:
        raise ConfigError(f"the stored table has no column {missing[0]!r} (tampered?)", file=file,
                          field=missing[0], expected="the table seatopt wrote, with columns "
                          + ", ".join(map(str, needed)))


def design_from_row(exp: Resolved, row: pd.Series, *, run_dir: Path | None = None,
                    extra: dict[str, Any] | None = None, description: str | None = None) -> Design:
    """Make the design of one optimum of experiment ``exp``.

    The row is one of ``optima.parquet``, or of a Pareto front's ``pareto.parquet``.

    Its ``source`` names the experiment, run folder, run id and seed, and gives the row's
    ``metrics`` (objective, terms, report entries, constraints) as numbers, ``terms`` and
    ``constraints`` as ``{value, unit}`` (a constraint with its ``max`` or ``min`` too) and
    ``extra`` (e.g. the pick expression).
    """
    m = exp.model
    name = exp.config.model.name
    if paths.looks_like_path(name):
        name = str(m.source)
    check_columns(row.index, ["seed", *exp.names], run_dir)
    params = {**exp.config.model.parameters, **{n: float(row[n]) for n in exp.names}}
    bad = [n for n in exp.names if not np.isfinite(params[n])]
    if bad:  # a design seatopt would refuse to read back
        raise ConfigError(f"the optimum of seed {row.get('seed')} has no finite value of "
                          f"{', '.join(bad)}", file=run_dir, field=bad[0], expected="finite numbers",
                          found=str(params[bad[0]]))
    units = {n: m.parameter_unit(n) for n in params}
    metric_cols = [c for c in ("objective", *exp.metrics) if c in row.index]
    col_units = exp.units()
    terms = {n: {"value": float(row[n]), "unit": col_units.get(n, "")}
             for n in (*exp.terms, *exp.report) if n in row.index}
    # every constraint has a limit (the experiment config requires max: or min:)
    constraints = {n: {"value": float(row[n]), "unit": col_units.get(n, ""), lim[0]: float(lim[1])}
                   for n, t in exp.constraints.items() if n in row.index and (lim := t.limit) is not None}
    source = {"experiment": exp.config.name, "run": str(run_dir or exp.run_dir),
              "run_id": exp.hash, "config_hash": exp.config_hash, "seed": int(row["seed"]),
              **(extra or {}), "metrics": {c: float(row[c]) for c in metric_cols}, "terms": terms}
    if constraints:
        source["constraints"] = constraints
    if description is None:
        description = (f"optimum of {exp.config.name}, seed {int(row['seed'])}, "
                       f"objective {float(row['objective']):.6g}")
    return Design(name, params, units, source, description=description)


def resolve_design(arg: str | Path) -> tuple[Model, dict[str, float], str]:
    """``(model, parameter overrides, label)`` for a model name/file or a design file."""
    if is_design_file(arg):
        d = load_design(arg)
        return d.load_model(), d.parameters, d.label
    model = load_model(arg)
    return model, {}, f"{model.name} nominal"
