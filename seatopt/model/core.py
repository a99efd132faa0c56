"""Compile a model file into vectorised assembly and frequency-response functions.

A model is data (``configs/models/*.yaml``, schema in :mod:`seatopt.config.modelspec`). Compiling
it expands every inertia term, spring, damper and output into monomials
``const * prod(params**powers)`` scattered into the entries of M, C, K, Kb, Cb and the
output rows R. Assembling a batch of designs is then one gather, one product and one
matrix multiply: no Python loop over designs or frequencies.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
import scipy.linalg
from scipy.sparse.csgraph import connected_components

from seatopt.config import extends, paths
from seatopt.config.base import validate
from seatopt.config.expr import Expression, Monomial, parse_coefficient
from seatopt.config.modelspec import (
    KIND_UNITS,
    UNITS,
    Combination,
    Element,
    ModelSpec,
    Output,
    admissible_mask,
    check_parameter_value,
    nonlinear_problem,
)
from seatopt.config.yamlio import FileLines, Lines
from seatopt.errors import ModelError, SeatoptError
from seatopt.model import biodynamic, modes, response
from seatopt.model.frequency_response import FrequencyResponse
from seatopt.model.response import checked_frequencies, real_array

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

_ITEM_SECTIONS = ("dofs", "inputs", "inertia", "elements", "stiffness", "outputs")


# --------------------------------------------------------------------------- loading

def _line(lines: Lines, key: tuple) -> int | None:
    """Return the line ``lines`` gives the field ``key`` (None when it has none)."""
    hit = lines.get(key)
    return hit[1] if isinstance(hit, tuple) else hit


def _merge(base: dict, patch: dict, file: Path, lines: FileLines) -> dict:
    if not base:  # the root of the chain
        if "remove" in patch:
            raise ModelError("'remove' needs 'extends'", file=file, field="remove",
                             line=_line(lines, ("remove",)))
        return copy.deepcopy(patch)  # never alias the file's own mapping
    # `elements: {}` over the base's elements would keep them all: say how to remove them
    extends.refuse_empty(base, {k: v for k, v in patch.items() if k != "remove"}, file, lines,
                         ModelError, {s: (s,) for s in (*_ITEM_SECTIONS, "parameters")})
    out = copy.deepcopy(base)
    for key, value in patch.items():
        if key in ("extends", "remove"):
            continue
        if key == "parameters" and isinstance(value, dict):
            params = out.setdefault("parameters", {})
            for name, item in value.items():
                if isinstance(item, dict) and isinstance(params.get(name), dict):
                    params[name] = {**params[name], **item}
                elif isinstance(item, (int, float)) and isinstance(params.get(name), dict):
                    params[name] = {**params[name], "value": item}
                else:
                    params[name] = item
        elif key in _ITEM_SECTIONS and isinstance(value, dict):
            out.setdefault(key, {}).update(copy.deepcopy(value))
        else:
            out[key] = value
    remove = patch.get("remove", {})
    if not isinstance(remove, dict):
        raise ModelError("'remove' maps a section to the names to delete", file=file,
                         field="remove", line=_line(lines, ("remove",)),
                         expected="e.g. {elements: [21x]}")
    for section, names in remove.items():
        if section not in _ITEM_SECTIONS + ("parameters",) or not isinstance(names, list):
            raise ModelError("unknown section or not a list of names", file=file,
                             field=f"remove.{section}", line=_line(lines, ("remove", section)),
                             expected=f"one of {', '.join(_ITEM_SECTIONS)} with a list")
        for i, name in enumerate(names):
            if name not in out.get(section, {}):
                raise ModelError(f"cannot remove {name!r}: the base model has no such entry",
                                 file=file, field=f"remove.{section}.{i}",
                                 line=_line(lines, ("remove", section, i)))
            del out[section][name]
    return out


def _model_path(name_or_path: str | Path) -> Path:
    """Find a model file by name or path; an unknown name is a ModelError."""
    try:
        return paths.resolve(name_or_path, "models")
    except SeatoptError as exc:  # an unknown name, re-typed as a model error
        raise ModelError(exc.message, expected=exc.expected) from None


def load_model(name_or_path: str | Path) -> Model:
    """Load a model by name (``harsha9``, ``headrest10``, a variant) or by file path.

    Parameters
    ----------
    name_or_path : str or Path
        A name found in ``configs/models/`` (see :func:`seatopt.config.paths.config_dirs`) or a
        path to a ``.yaml`` model file.

    Returns
    -------
    Model

    Raises
    ------
    ModelError, ConfigError
        The file is missing or invalid; the message names the file, field and line.
    """
    path = _model_path(name_or_path)
    # extends / remove resolved into one plain mapping; the lines are the file's own
    raw, chain = extends.resolve(path, "models", ModelError, "model", _merge)
    spec = validate(ModelSpec, raw, file=path, lines=chain[-1][2], error=ModelError)
    return Model(spec, source=path.resolve())


def compose_model(base: str | Path, variants: list[str | Path] | tuple = (), *,
                  name: str | None = None, chains: dict | None = None) -> Model:
    """Apply several variant files' patches to a base model, in order.

    A variant file ``extends`` the base (directly) and patches it; composing applies each
    variant's own patch (its last file) to the base with the same merge rule as
    ``extends``, so a reading made of several alternatives is data, not code. Two variants
    that patch or remove the same entry are refused: their combination is not defined.

    Parameters
    ----------
    base : str or Path
        The base model (name or path), e.g. ``headrest10``.
    variants : list of str or Path
        Variant models of ``base`` (names or paths), e.g. ``["headrest10_no_gravity"]``.
    name : str, optional
        Name of the composed model (default: ``base+variant+...``).
    chains : dict, optional
        A cache of the files read (path -> ``extends`` chain), to share between calls
        that compose many readings of the same files.

    Returns
    -------
    Model

    Raises
    ------
    ModelError
        A variant does not extend ``base``, or two variants touch the same entry.
    """
    base_path = _model_path(base).resolve()
    vpaths = [_model_path(v).resolve() for v in variants]
    chains = {} if chains is None else chains

    def read(path: Path) -> list:
        if path not in chains:
            chains[path] = extends.read_chain(path, "models", ModelError, "model")
        return chains[path]

    chain = read(base_path)
    merged: dict = {}
    for file, data, file_lines in chain:
        merged = _merge(merged, data, file, file_lines)
    base_files = [c[0] for c in chain]
    touched: dict[tuple[str, str], Path] = {}
    lines: dict = chain[-1][2]
    for vpath in vpaths:
        vchain = read(vpath)
        if [c[0] for c in vchain[:-1]] != base_files:
            raise ModelError(f"variant {vpath.stem!r} does not extend {base_path.stem!r} directly",
                             file=vpath, field="extends", expected=f"extends: {base_path.stem}")
        file, patch, lines = vchain[-1]
        keys = [(sec, k) for sec in (*_ITEM_SECTIONS, "parameters")
                for k in list(patch.get(sec) or {}) + list((patch.get("remove") or {}).get(sec) or [])]
        for key in keys:
            if key in touched:
                raise ModelError(f"variants {touched[key].stem!r} and {file.stem!r} both change "
                                 f"{key[0]}.{key[1]}: their combination is not defined",
                                 file=file, field=f"{key[0]}.{key[1]}")
            touched[key] = file
        merged = _merge(merged, patch, file, lines)
    merged = copy.deepcopy(merged)  # never alter the cached chains
    merged["name"] = name or "+".join([base_path.stem, *(v.stem for v in vpaths)])
    merged["description"] = ("composed reading: " + " + ".join(v.stem for v in vpaths)
                             if vpaths else merged.get("description", ""))
    spec = validate(ModelSpec, merged, file=vpaths[-1] if vpaths else base_path, lines=lines,
                    error=ModelError)
    return Model(spec, source=vpaths[-1] if vpaths else base_path)


def _term(coef: Any, name: str) -> str:
    """``+ name``, ``- name``, ``+ l*name`` for printing a linear combination."""
    if isinstance(coef, (int, float)):
        sign = "-" if coef < 0 else "+"
        mag = abs(coef)
        return f"{sign} {name}" if mag == 1 else f"{sign} {mag:g}*{name}"
    text = str(coef).strip()
    return f"- {text.lstrip('-')}*{name}" if text.startswith("-") else f"+ {text}*{name}"


def _combination(out: Output) -> Combination:
    """Return the linear combination of a ``response`` output (``{dof or input: coefficient}``)."""
    assert out.response is not None  # the model spec gives every response output one
    return out.response


def _element_entries(el: Element, where: str, dof: dict[str, int], inp: dict[str, int],
                     coef: Callable[[Any, str], Monomial], mats: dict[str, list]) -> None:
    """Scatter an element's spring and damper into K, C (and Kb, Cb for its inputs' part).

    With ``delta = sum_i a_i q_i + sum_j b_j u_j``, a spring ``k`` adds ``k a_i a_j`` to
    ``K[i, j]`` and moves the input's part to the right side, ``-k a_i b_j`` in
    ``Kb[i, j]``; a damper ``c`` does the same in ``C`` and ``Cb``. ``coef`` turns a
    coefficient into a monomial; ``mats`` collects ``(row, column, monomial)`` entries.
    """
    d = [(dof[q], coef(a, f"{where}.delta.{q}")) for q, a in el.delta.items() if q in dof]
    e = [(inp[u], coef(a, f"{where}.delta.{u}")) for u, a in el.delta.items() if u in inp]
    for attr, mat, rhs in (("k", "K", "Kb"), ("c", "C", "Cb")):
        if getattr(el, attr) is None:
            continue
        g = coef(getattr(el, attr), f"{where}.{attr}")
        for i, ai in d:
            for j, aj in d:
                mats[mat].append((i, j, g * ai * aj))
            for u, bu in e:  # move the input's part of the force to the right side
                mats[rhs].append((i, u, Monomial(-1.0) * g * ai * bu))


# --------------------------------------------------------------------------- compiled terms

@dataclass(frozen=True)
class _Terms:
    """Monomials scattered into one batch of matrices of ``shape``."""

    shape: tuple[int, int]
    const: np.ndarray  # (T,)
    factors: np.ndarray  # (T, F) indices into the extended parameter row
    scatter: np.ndarray  # (T, rows*cols) 0/1

    def evaluate(self, pext: np.ndarray) -> np.ndarray:
        """Matrices for a batch, shape (B, rows, cols)."""
        if not len(self.const):
            return np.zeros((pext.shape[0], *self.shape))
        # Fancy indexing hands back a Fortran-ordered product for B > 1; BLAS would then
        # take a transposed kernel whose rounding depends on the batch. C order, always,
        # and rows_matmul: a design's matrices must not depend on the size of its batch.
        vals = np.ascontiguousarray(self.const * pext[:, self.factors].prod(axis=-1))
        return response.rows_matmul(vals, self.scatter).reshape(pext.shape[0], *self.shape)


def _compile_terms(entries: list[tuple[int, int, Monomial]], shape: tuple[int, int],
                   index: dict[str, int]) -> _Terms:
    n = len(index)
    one = 2 * n  # column of ones in the extended parameter row
    width = max([sum(abs(p) for p in m.powers.values()) for _, _, m in entries] + [1])
    const = np.array([m.const for _, _, m in entries], float)
    factors = np.full((len(entries), width), one, int)
    scatter = np.zeros((len(entries), shape[0] * shape[1]))
    for t, (i, j, m) in enumerate(entries):
        cols = []
        for name, p in sorted(m.powers.items()):
            cols += [index[name] if p > 0 else n + index[name]] * abs(p)
        factors[t, : len(cols)] = cols
        scatter[t, i * shape[1] + j] = 1.0
    return _Terms(shape, const, factors, scatter)


@dataclass(frozen=True)
class Matrices:
    """Assembled matrices for a batch of designs (leading axis B), SI units."""

    M: np.ndarray  # (B, n, n) [kg], [kg*m], [kg*m^2]
    C: np.ndarray  # (B, n, n) [N*s/m] ...
    K: np.ndarray  # (B, n, n) [N/m] ...
    Kb: np.ndarray  # (B, n, m) force per unit input displacement
    Cb: np.ndarray  # (B, n, m) force per unit input velocity
    R: np.ndarray  # (B, o, n) output rows (DOF part)
    D: np.ndarray  # (B, o, m) output rows (input part: relative outputs such as z2 - z0)
    # All of them side by side, one row per design, and a last column of zeros (what the
    # fast path gathers its stored entries from; see Model._flat_terms)
    flat: np.ndarray | None = None


@dataclass(frozen=True)
class _Stack:
    """Blocks solved together by the fast path (see :meth:`Model._fast_stacks`)."""

    layout: response.EntryLayout
    idx: np.ndarray  # (3, items, E): per stiffness/damping/mass part, columns of Matrices.flat
    pos: tuple[np.ndarray, ...]  # per item, its outputs' positions in the request


class ParameterRows(np.ndarray):
    """Parameter rows, shape (B, P) [SI units], that keep the parameter names.

    A plain float ``ndarray`` for all numerics (the names ride along as an attribute);
    besides, ``P["k1v"]`` is that parameter's column (B,), ``P.names`` the names in column
    order and :meth:`to_pandas` a DataFrame with one named column per parameter. A slice
    that drops parameters is a plain ``ndarray``.
    """

    names: list[str]

    def __new__(cls, values: np.ndarray, names: list[str]) -> ParameterRows:
        """View ``values`` (B, P) as float parameter rows named ``names``."""
        obj = np.asarray(values, float).view(cls)
        obj.names = list(names)
        return obj

    def __array_finalize__(self, obj: Any) -> None:
        """Carry the names over to a view or a result of numpy (none: an empty list)."""
        self.names = getattr(obj, "names", [])

    def _column(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no parameter {name!r}; parameters are {', '.join(self.names)}") from None

    def __getitem__(self, key: Any) -> Any:
        """Return a parameter's column by name, else index as an ``ndarray``.

        A result that no longer has one column per parameter is a plain ``ndarray``.
        """
        if isinstance(key, str):
            return self.view(np.ndarray)[..., self._column(key)]
        out = super().__getitem__(key)
        if isinstance(out, ParameterRows) and (out.ndim == 0 or out.shape[-1] != len(self.names)):
            return out.view(np.ndarray)
        return out

    def __setitem__(self, key: Any, value: Any) -> None:
        """Set a parameter's column by name, else as an ``ndarray``."""
        if isinstance(key, str):
            self.view(np.ndarray)[..., self._column(key)] = value
        else:
            super().__setitem__(key, value)

    def to_pandas(self) -> pd.DataFrame:
        """One row per design, one column per parameter."""
        return pd.DataFrame(np.atleast_2d(self.view(np.ndarray)), columns=self.names)

    def to_dict(self) -> dict[str, float]:
        """``{name: value}`` of a single design."""
        rows = np.atleast_2d(self.view(np.ndarray))
        if rows.shape[0] != 1:
            raise ValueError(f"to_dict needs one design, not {rows.shape[0]}")
        return dict(zip(self.names, map(float, rows[0]), strict=True))

    def __repr__(self) -> str:
        """Show one design's values by name, or the batch's size and first names."""
        rows = np.atleast_2d(self.view(np.ndarray))
        if rows.shape[0] == 1 and len(self.names) == rows.shape[1]:
            body = ", ".join(f"{n}={v:g}" for n, v in zip(self.names, rows[0], strict=True))
            return f"ParameterRows(1 design: {body})"
        return f"ParameterRows({rows.shape[0]} designs x {len(self.names)} parameters " \
               f"[{', '.join(self.names[:6])}{', ...' if len(self.names) > 6 else ''}])"


@dataclass(frozen=True)
class NonlinearParts:
    """End stops and friction of a model's nonlinear elements for a batch of designs.

    Element ``e`` (of ``names``) has the deflection ``delta = dof_rows[b, e] @ q +
    input_rows[b, e] @ u``; its nonlinear force along ``delta`` is
    ``stop_k * p + stop_c * d(delta)/dt`` while the penetration ``p`` (``delta - upper``
    above ``upper``, ``delta - lower`` below ``lower``) is not 0, plus
    ``friction_force * tanh(d(delta)/dt / friction_velocity)``. An element without stops
    has ``has_stops`` False (and ``lower = upper = stop_k = stop_c = 0``, never used); one
    without friction has ``friction_force = 0``, ``friction_velocity = 1``.
    Units SI: [m] or [rad] for ``lower``, ``upper``; [N/m], [N*s/m], [N], [m/s] (or their
    rotational counterparts) for the others.
    """

    FIELDS = ("lower", "upper", "stop_k", "stop_c", "friction_force", "friction_velocity")
    _SOURCE = (("stops", "lower"), ("stops", "upper"), ("stops", "k"), ("stops", "c"),
               ("friction", "force"), ("friction", "velocity"))

    names: tuple[str, ...]
    dof_rows: np.ndarray  # (B, E, n)
    input_rows: np.ndarray  # (B, E, m)
    lower: np.ndarray  # (B, E)
    upper: np.ndarray
    stop_k: np.ndarray
    stop_c: np.ndarray
    friction_force: np.ndarray
    friction_velocity: np.ndarray
    has_stops: np.ndarray  # (E,) bool
    has_friction: np.ndarray  # (E,) bool

    @property
    def values(self) -> np.ndarray:
        """The six values side by side, shape (B, E, 6), in :attr:`FIELDS` order."""
        return np.stack([getattr(self, f) for f in self.FIELDS], axis=-1)

    @property
    def admissible(self) -> np.ndarray:
        """Per design (B,), whether every element's parts are admissible.

        Admissible: finite values, lower < upper, stop stiffness and damping and friction
        force >= 0, friction velocity > 0.
        """
        V = self.values
        stops, fric = self.has_stops[None, :], self.has_friction[None, :]
        with np.errstate(invalid="ignore"):
            ok_stops = (np.isfinite(V[..., :4]).all(axis=-1) & (V[..., 0] < V[..., 1])
                        & (V[..., 2] >= 0) & (V[..., 3] >= 0))
            ok_fric = np.isfinite(V[..., 4:]).all(axis=-1) & (V[..., 4] >= 0) & (V[..., 5] > 0)
        return ((ok_stops | ~stops) & (ok_fric | ~fric)).all(axis=-1)

    def problem(self, b: int) -> tuple[str, str, str, str] | None:
        """Find the first inadmissible part of design ``b``: (element, section, field, why)."""
        V = self.values[b]
        for e, name in enumerate(self.names):
            for j, (section, field) in enumerate(self._SOURCE):
                used = self.has_stops[e] if section == "stops" else self.has_friction[e]
                if not used:
                    continue
                why = nonlinear_problem(section, field, float(V[e, j]),
                                        float(V[e, 0]) if field == "upper" else None)
                if why:
                    return name, section, field, why
        return None


class Model:
    """A compiled seat–occupant model.

    Parameters
    ----------
    spec : ModelSpec
        The validated model file.
    source : Path, optional
        Where it was read from.
    """

    def __init__(self, spec: ModelSpec, source: Path | None = None) -> None:
        self.spec = spec
        self.source = source
        self.name = spec.name
        self.dofs = list(spec.dofs)
        self.inputs = list(spec.inputs)
        # Response outputs (output over input; what frf and every consumer of outputs
        # read). Outputs of the biodynamic kinds (apparent mass, impedance, interface
        # force) are listed apart: seatopt.model.biodynamic evaluates them.
        self.outputs = [n for n, o in spec.outputs.items() if o.kind == "response"]
        self.output_kinds = {n: o.kind for n, o in spec.outputs.items()}
        self.biodynamic_outputs = [n for n, k in self.output_kinds.items() if k != "response"]
        # Every output of every kind, in file order: what frequency_response evaluates.
        self.output_names = list(spec.outputs)
        self.param_names = list(spec.parameters)
        self.param_index = {p: i for i, p in enumerate(self.param_names)}
        self.nominal = np.array([p.value for p in spec.parameters.values()], float)
        self.kinds = [p.kind for p in spec.parameters.values()]
        self._compile()
        self._check_mass_matrix()

    # ----------------------------------------------------------------- compilation
    def _compile(self) -> None:
        spec, dof = self.spec, {d: i for i, d in enumerate(self.dofs)}
        inp = {u: i for i, u in enumerate(self.inputs)}
        mats: dict[str, list] = {k: [] for k in ("M", "C", "K", "Kb", "Cb", "R", "D")}
        # Expression coefficients (not monomials) become derived columns of the parameter
        # row, computed from the parameters per design (derived_values); the monomial
        # path then reads them like parameters. Without expressions nothing changes.
        self.derived: list[tuple[Expression, str]] = []  # (expression, where it is first used)
        columns = dict(self.param_index)

        def coef(value: Any, where: str) -> Monomial:
            c = parse_coefficient(value)
            if isinstance(c, Monomial):
                return c
            key = f"<{c.text}>"  # not a parameter name: no clash
            if key not in columns:
                columns[key] = len(columns)
                self.derived.append((c, where))
            return Monomial(1.0, {key: 1})

        # an inertia or extra stiffness term 1/2 c (a . q)^2 adds c a_i a_j to M or K
        for target, section, items in (("M", "inertia", spec.inertia), ("K", "stiffness", spec.stiffness)):
            for name, term in items.items():
                c = coef(term.coefficient, f"{section}.{name}.coefficient")
                of = [(dof[q], coef(a, f"{section}.{name}.of.{q}")) for q, a in term.of.items()]
                for i, ai in of:
                    for j, aj in of:
                        mats[target].append((i, j, c * ai * aj))
        for name, el in spec.elements.items():
            _element_entries(el, f"elements.{name}", dof, inp, coef, mats)
        for o, name in enumerate(self.outputs):
            for q, a in _combination(spec.outputs[name]).items():
                c = coef(a, f"outputs.{name}.response.{q}")
                if q in dof:
                    mats["R"].append((o, dof[q], c))
                else:  # an input in the response: a relative output
                    mats["D"].append((o, inp[q], c))
        n, m, o = len(self.dofs), len(self.inputs), len(self.outputs)
        shapes = {"M": (n, n), "C": (n, n), "K": (n, n), "Kb": (n, m), "Cb": (n, m), "R": (o, n),
                  "D": (o, m)}
        self._columns = list(columns)  # the parameter row's columns: parameters, then derived
        self._terms = {k: _compile_terms(v, shapes[k], columns) for k, v in mats.items()}
        self.output_input = np.array([inp[spec.outputs[o].input] for o in self.outputs], int)
        # Outputs whose response names their own input (its part is a constant per design).
        self.relative = self.structure["D"][np.arange(o), self.output_input]
        self._compile_nonlinear(dof, inp)

    def _compile_nonlinear(self, dof: dict[str, int], inp: dict[str, int]) -> None:
        """Compile the elements with end stops or friction into monomials.

        Their deflection rows over the DOFs and the inputs, and the six values (lower,
        upper, stop stiffness, stop damping, friction force, friction velocity) per element.
        """
        names = [name for name, el in self.spec.elements.items() if el.nonlinear]
        rows: dict[str, list] = {"A": [], "Bu": [], "V": []}
        for e, name in enumerate(names):
            el = self.spec.elements[name]
            for q, a in el.delta.items():
                target, col = ("A", dof[q]) if q in dof else ("Bu", inp[q])
                rows[target].append((e, col, parse_coefficient(a)))
            values = ([el.stops.lower, el.stops.upper, el.stops.k, el.stops.c] if el.stops
                      else [0.0, 0.0, 0.0, 0.0])
            values += [el.friction.force, el.friction.velocity] if el.friction else [0.0, 1.0]
            for j, v in enumerate(values):
                rows["V"].append((e, j, parse_coefficient(v)))
        E = len(names)
        shapes = {"A": (E, len(dof)), "Bu": (E, len(inp)), "V": (E, len(NonlinearParts.FIELDS))}
        self.nonlinear_elements = names
        self._nl_terms = {k: _compile_terms(v, shapes[k], self.param_index) for k, v in rows.items()}
        self._nl_has = (np.array([self.spec.elements[n].stops is not None for n in names], bool),
                        np.array([self.spec.elements[n].friction is not None for n in names], bool))

    @cached_property
    def nonlinear_structure(self) -> np.ndarray:
        """Which DOFs each nonlinear element's deflection can move, whatever the parameters.

        Boolean (E, n), elements in :attr:`nonlinear_elements` order.
        """
        t = self._nl_terms["A"]
        return t.scatter.any(axis=0).reshape(t.shape)

    @property
    def is_nonlinear(self) -> bool:
        """True if an element has end stops or friction (the model needs the time domain)."""
        return bool(self.nonlinear_elements)

    def require_linear(self, what: str) -> None:
        """Refuse a nonlinear model on a frequency-domain path, in one line.

        Parameters
        ----------
        what : str
            What was asked, e.g. ``"transmissibility"`` or ``"objective term head"``.

        Raises
        ------
        ModelError
            The model has end stops or friction; the message names the model file and
            points to the time domain.
        """
        if self.is_nonlinear:
            raise ModelError(f"{what}: model {self.name!r} has end stops/friction (element(s) "
                             f"{', '.join(self.nonlinear_elements)}); the frequency domain would "
                             "linearise it: use the time domain (seatopt ride, time-domain terms)",
                             file=self.source)

    def nonlinear_parts(self, P: np.ndarray | None = None, *, check: bool = True) -> NonlinearParts:
        """Evaluate the end stops and friction of every nonlinear element for a batch of designs.

        Parameters
        ----------
        P : ndarray, shape (B, P), optional
            Parameter rows (:meth:`params`); nominal if omitted.
        check : bool
            Raise on a design whose parts are not admissible (lower >= upper, a negative
            stop stiffness, damping or friction force, a friction velocity <= 0). Without
            it (the optimiser's path) such designs are only marked in
            :attr:`NonlinearParts.admissible` (the simulator gives them NaN).

        Returns
        -------
        NonlinearParts

        Raises
        ------
        ModelError
            With ``check``: the first inadmissible design, naming the element and field.
        """
        A = self.checked_rows(P, physical=check)
        with np.errstate(divide="ignore"):
            pext = np.concatenate([A, 1.0 / A, np.ones((A.shape[0], 1))], axis=1)
        t = self._nl_terms
        V = t["V"].evaluate(pext)
        has_stops, has_friction = self._nl_has
        lower, upper, stop_k, stop_c, force, velocity = (V[..., j] for j in range(V.shape[-1]))
        parts = NonlinearParts(tuple(self.nonlinear_elements), t["A"].evaluate(pext),
                               t["Bu"].evaluate(pext), lower, upper, stop_k, stop_c, force,
                               velocity, has_stops=has_stops, has_friction=has_friction)
        if check:
            bad = ~parts.admissible
            if bad.any():
                b = int(np.flatnonzero(bad)[0])
                found = parts.problem(b)
                assert found is not None  # design b is not admissible: some part says why
                e, section, field, problem = found
                raise ModelError(f"design {b}: {problem}", file=self.source,
                                 field=f"elements.{e}.{section}.{field}")
        return parts

    def fixed_nonlinear_problem(self, base: np.ndarray, names: list[str], lower: list[float],
                                upper: list[float]) -> tuple[str, str, str, str] | None:
        """Say why no design of a search space can have admissible end stops or friction.

        The designs are ``base`` (a parameter row, shape (P,)) with the variables ``names``
        at their ``lower`` bounds, their midpoints and their ``upper`` bounds. When all three
        fail on the same part with the same value, the variables do not reach it: every
        design would be inadmissible (penalised), so the search is refused.

        Returns
        -------
        (element, section, field, why) or None
        """
        if not self.is_nonlinear:
            return None
        rows = np.repeat(np.asarray(base, float)[None, :], 3, axis=0)
        for j, name in enumerate(names):
            i = self.param_index[name]
            rows[:, i] = [lower[j], 0.5 * (lower[j] + upper[j]), upper[j]]
        parts = self.nonlinear_parts(rows, check=False)
        found = [parts.problem(b) for b in range(3)]
        if found[0] is None or any(f is None or f[:3] != found[0][:3] for f in found):
            return None
        name, section, field, _ = found[0]
        e, j = parts.names.index(name), parts._SOURCE.index((section, field))
        cols = [0, j] if field == "upper" else [j]  # lower < upper involves both
        V = parts.values[:, e, cols]
        if not all(np.array_equal(V[0], V[b], equal_nan=True) for b in (1, 2)):
            return None  # the variables move this part: some designs may be admissible
        return found[0]

    @cached_property
    def structure(self) -> dict[str, np.ndarray]:
        """Per matrix (M, C, K, Kb, Cb, R, D), which entries any term can make non-zero.

        Whatever the parameter values: boolean arrays of the matrices' shapes.
        """
        return {k: t.scatter.any(axis=0).reshape(t.shape) for k, t in self._terms.items()}

    def _check_mass_matrix(self) -> None:
        M = self._assemble(self.nominal[None, :]).M[0]
        missing = [d for i, d in enumerate(self.dofs) if M[i, i] <= 0]
        if missing:
            raise ModelError(f"singular mass matrix: DOF(s) {missing} carry no inertia",
                             file=self.source, field="inertia")
        try:
            np.linalg.cholesky(M)
        except np.linalg.LinAlgError:
            w = np.linalg.eigvalsh(M)
            raise ModelError("the mass matrix is not positive definite at the nominal "
                             f"parameters (smallest eigenvalue {w.min():.3g})",
                             file=self.source, field="inertia") from None

    @cached_property
    def coupling(self) -> np.ndarray:
        """Which DOFs any inertia, spring or damper term couples, whatever the parameters.

        Boolean (n, n): the structural pattern of M, C and K together.
        """
        s = self.structure
        return s["M"] | s["C"] | s["K"]

    @cached_property
    def blocks(self) -> list[np.ndarray]:
        """Groups of DOFs that no inertia, spring or damper term couples to each other.

        Found from the structural pattern of M, C and K (:attr:`coupling`), not from the
        model's name.
        """
        pattern = self.coupling
        count, labels = connected_components(pattern | pattern.T, directed=False)
        return [np.flatnonzero(labels == c) for c in range(count)]

    @cached_property
    def _output_groups(self) -> list[tuple[np.ndarray, int, np.ndarray]]:
        """(DOF indices, input index, output indices) solved together by the fast path."""
        r_pattern = self.structure["R"]
        groups: dict[tuple, list[int]] = {}
        for o in range(len(self.outputs)):
            dofs = np.concatenate([b for b in self.blocks if r_pattern[o, b].any()])
            groups.setdefault((tuple(np.sort(dofs)), int(self.output_input[o])), []).append(o)
        return [(np.array(k[0]), k[1], np.array(v)) for k, v in groups.items()]

    def _fast_stacks(self, want: tuple[int, ...]) -> list[_Stack]:
        """Plan how the fast path solves outputs ``want`` (indices).

        Blocks of one size and output count are stacked as one batch (half the kernel
        calls for the two 5-DOF blocks of the seat models), each with the layout of its
        bordered matrix from the structural patterns (which entries any term can make
        non-zero), so that one compiled kernel serves every batch. Cached per ``want``.
        """
        cache = self.__dict__.setdefault("_stack_cache", {})
        if want in cache:
            return cache[want]
        terms, spans = self._flat_terms
        struct = self.structure
        zero = terms.shape[1] - 1
        want_a = np.array(want, int)
        groups: dict[tuple[int, int], list] = {}
        for dofs, u, outs in self._output_groups:
            pos = np.flatnonzero(np.isin(want_a, outs))
            if pos.size:
                groups.setdefault((dofs.size, pos.size), []).append((dofs, u, pos))
        stacks = []
        for (n, o), items in groups.items():
            # One pattern for every block of n DOFs and every output of theirs (the union:
            # entries that are zero in one block stay exactly zero), so that one kernel
            # per (n, o) serves all requests; fewer kernels to compile.
            pattern = np.zeros((n + o, n + 1), bool)
            for dofs, u, outs in self._output_groups:
                if dofs.size == n:
                    pattern[:n, :n] |= self.coupling[np.ix_(dofs, dofs)]
                    pattern[:n, n] |= struct["Kb"][dofs, u] | struct["Cb"][dofs, u]
                    pattern[n:, :n] |= struct["R"][np.ix_(outs, dofs)].any(axis=0)
            layout = response.entry_layout(pattern, n)
            rows, cols = layout.rows, layout.cols
            idx = np.full((3, len(items), rows.size), zero, np.int64)

            def at(key: str, i: int, j: int) -> int:
                a, _, shape = spans[key]
                return a + i * shape[1] + j

            for it, (dofs, u, pos) in enumerate(items):
                for e, (i, j) in enumerate(zip(rows, cols, strict=True)):
                    if i < n and j < n:
                        idx[:, it, e] = [at(k, dofs[i], dofs[j]) for k in ("K", "C", "M")]
                    elif i < n:
                        idx[:2, it, e] = at("Kb", dofs[i], u), at("Cb", dofs[i], u)
                    elif j < n:
                        idx[0, it, e] = at("R", want_a[pos[i - n]], dofs[j])
            stacks.append(_Stack(layout, idx, tuple(pos for _, _, pos in items)))
        cache[want] = stacks
        return stacks

    @staticmethod
    def _stack_entries(stack: _Stack, mats: Matrices) -> np.ndarray:
        """Gather the stored entries (3, B * items, E) of a stack's bordered matrices.

        Design by design: row ``b * items + i`` is item ``i`` of design ``b``.
        """
        flat = mats.flat
        assert flat is not None  # _assemble always sets it
        B = flat.shape[0]
        out = np.empty((3, B * stack.idx.shape[1], stack.idx.shape[2]))  # C order, always
        for c, ix in enumerate(stack.idx):
            out[c] = flat[:, ix].reshape(B * ix.shape[0], ix.shape[1])
        return out

    # ----------------------------------------------------------------- parameters
    def params(self, params: dict[str, Any] | pd.DataFrame | None = None, *,
               check: bool = True) -> ParameterRows:
        """Make a batch of full parameter rows, shape (B, P), that keep the parameter names.

        The result is a float ``ndarray`` (:class:`ParameterRows`): ``P["k1v"]`` is a
        column, ``P.to_pandas()`` a named table.

        Parameters
        ----------
        params : dict or DataFrame, optional
            Overrides by parameter name; each value a scalar or a 1-D array of length B
            (arrays and DataFrame columns give a batch). None gives the nominal model.
        check : bool
            Validate names and values (kind-specific admissible ranges).
        """
        if params is None:
            return ParameterRows(self.nominal[None, :].copy(), self.param_names)
        items = dict(params.items()) if isinstance(params, dict) else {
            c: params[c].to_numpy() for c in params.columns}
        unknown = [k for k in items if k not in self.param_index]
        if unknown:
            raise ModelError(f"unknown parameter(s) {unknown} for model {self.name!r}",
                             expected=f"one of {', '.join(self.param_names)}")
        arrays = {k: np.atleast_1d(np.asarray(v, float)) for k, v in items.items()}
        sizes = {a.shape[0] for a in arrays.values() if a.shape[0] != 1}
        if len(sizes) > 1 or any(a.ndim != 1 for a in arrays.values()):
            raise ModelError("parameter overrides must be scalars or 1-D arrays of one length",
                             found=str({k: a.shape for k, a in arrays.items()}))
        B = sizes.pop() if sizes else 1
        P = np.tile(self.nominal, (B, 1))
        for k, a in arrays.items():
            i = self.param_index[k]
            if check:
                for v in np.unique(a):
                    problem = check_parameter_value(self.kinds[i], float(v))
                    if problem:
                        raise ModelError(f"parameter {k} {problem}", field=k)
            P[:, i] = a
        return ParameterRows(P, self.param_names)

    def assemble(self, P: np.ndarray | None = None) -> Matrices:
        """M, C, K, Kb, Cb, R and D for a batch of parameter rows (see :meth:`params`).

        Raises
        ------
        ModelError
            ``P`` is not of shape (B, P) (or (P,) for one design), holds a non-finite or
            inadmissible value (a mass <= 0, a stiffness < 0, a magnitude beyond the
            limit of :func:`~seatopt.config.modelspec.check_parameter_value`), or gives
            non-finite matrices or a mass matrix that is not positive definite.
        """
        P = self.checked_rows(P, physical=True)
        if self.derived:
            values = self.derived_values(P)
            bad = ~np.isfinite(values)
            if bad.any():
                b, d = np.argwhere(bad)[0]
                expr, where = self.derived[d]
                names = ", ".join(f"{k}={P[b, self.param_index[k]]:g}" for k in sorted(expr.names()))
                raise ModelError(f"coefficient {expr.text!r} of design {b} is not finite "
                                 f"({values[b, d]}) at {names}", file=self.source, field=where)
        mats = self._assemble(P)
        self.check_matrices(mats)
        return mats

    def rows_and_matrices(self, P: Any = None, *, check: bool = True) -> tuple[np.ndarray, Matrices]:
        """Validate parameter rows (:meth:`checked_rows`) and assemble their matrices.

        With ``check`` as :meth:`assemble` does (an inadmissible design is a ModelError);
        without it the optimiser's path (:meth:`_assemble`): shapes checked, a non-physical
        design gives non-finite matrices, penalised and counted, not an error.
        """
        P = self.checked_rows(P, physical=check)
        return P, self.assemble(P) if check else self._assemble(P)

    def derived_values(self, P: np.ndarray) -> np.ndarray:
        """Evaluate the expression coefficients of a batch (the derived columns of the parameter row).

        Parameters
        ----------
        P : ndarray, shape (B, P)
            Parameter rows in model order, SI units.

        Returns
        -------
        ndarray, shape (B, len(derived))
            One column per expression of :attr:`derived`, in its unit (the product of
            its parameters' units); NaN or inf where an expression is not defined there
            (the optimiser's path penalises such a design, :meth:`assemble` refuses it).
        """
        cols = {name: P[:, i] for name, i in self.param_index.items()}
        out = np.empty((P.shape[0], len(self.derived)))
        for d, (expr, _) in enumerate(self.derived):
            out[:, d] = expr.evaluate({k: cols[k] for k in expr.names()}, P.shape[0])
        return out

    @cached_property
    def column_parameters(self) -> np.ndarray:
        """Which parameters each column of the extended parameter row depends on.

        The row is ``[P, derived, 1/P, 1/derived, 1]``, what the compiled terms' factors
        index; a bool array of shape (2 * columns + 1, len(param_names)).
        """
        n_par, n_col = len(self.param_names), len(self._columns)
        dep = np.zeros((n_col, n_par), bool)
        dep[np.arange(n_par), np.arange(n_par)] = True
        for d, (expr, _) in enumerate(self.derived):
            dep[n_par + d, [self.param_index[k] for k in expr.names()]] = True
        return np.concatenate([dep, dep, np.zeros((1, n_par), bool)])

    def extended_rows(self, P: np.ndarray) -> np.ndarray:
        """Extend parameter rows to what the compiled terms' factors index.

        That is ``[P, D, 1/P, 1/D, 1]`` with ``D`` the derived columns
        (:meth:`derived_values`; none without expressions), shape (B, 2 * (P + D) + 1).
        """
        if self.derived:
            P = np.concatenate([P, self.derived_values(P)], axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.concatenate([P, 1.0 / P, np.ones((P.shape[0], 1))], axis=1)

    def _assemble(self, P: np.ndarray) -> Matrices:
        """Assemble as :meth:`assemble` does, without the checks.

        The optimiser's path: a non-physical design there gives a non-finite objective,
        penalised and counted.
        """
        pext = self.extended_rows(P)
        terms, spans = self._flat_terms
        B = P.shape[0]
        if len(terms.const):
            flat = response.monomial_matmul(pext, terms.const, terms.factors, terms.scatter)
        else:
            flat = np.zeros((B, terms.shape[1]))
        # views of the one array (row-strided): no copies
        return Matrices(**{k: flat[:, a:b].reshape(B, *shape)
                           for k, (a, b, shape) in spans.items()}, flat=flat)

    @cached_property
    def _flat_terms(self) -> tuple[_Terms, dict[str, tuple[int, int, tuple[int, int]]]]:
        """Every matrix's monomials as one :class:`_Terms`, and where each matrix lies in a row.

        One product per batch instead of one per matrix; each entry sums the same terms
        in the same order, so the values are bit for bit those of the matrices' own
        terms. The spans are ``{key: (start, stop, shape)}``; a last column stays zero.
        """
        spans, start = {}, 0
        for k, t in self._terms.items():
            size = t.shape[0] * t.shape[1]
            spans[k] = (start, start + size, t.shape)
            start += size
        one = 2 * len(self._columns)
        width = max([t.factors.shape[1] for t in self._terms.values()] + [1])
        rows = sum(len(t.const) for t in self._terms.values())
        const = np.zeros(rows)
        factors = np.full((rows, width), one, int)
        scatter = np.zeros((rows, start + 1))
        r = 0
        for k, t in self._terms.items():
            a, b, _ = spans[k]
            m = len(t.const)
            const[r:r + m] = t.const
            factors[r:r + m, :t.factors.shape[1]] = t.factors
            scatter[r:r + m, a:b] = t.scatter
            r += m
        return _Terms((1, start + 1), const, factors, scatter), spans

    # ----------------------------------------------------------------- API validation
    def checked_rows(self, P: Any = None, *, physical: bool = True) -> np.ndarray:
        """``P`` as a C-ordered float array of shape (B, P), validated.

        Parameters
        ----------
        P : array_like, shape (B, P) or (P,), optional
            Parameter rows in model order, SI units; None gives the nominal row.
        physical : bool
            Also refuse values a parameter's kind does not admit (a mass <= 0, a
            negative stiffness, a magnitude beyond the limit).

        Raises
        ------
        ModelError
            The shape, a non-finite value or (with ``physical``) an inadmissible value.
        """
        n = len(self.param_names)
        if P is None:
            return self.nominal[None, :].copy()
        expected = f"shape (B, {n}) (or ({n},) for one design), one column per parameter of {self.name!r}"
        A = real_array(P, "parameter rows", expected)
        if A.ndim == 1:
            A = A[None, :]
        if A.ndim != 2 or A.shape[1] != n:
            raise ModelError("parameter rows have the wrong shape", expected=expected,
                             found=f"shape {np.shape(P)}")
        bad = ~np.isfinite(A)
        if physical:
            with np.errstate(invalid="ignore"):
                bad |= admissible_mask(self.kinds, A)
        if bad.any():
            b, j = np.argwhere(bad)[0]
            problem = check_parameter_value(self.kinds[j], float(A[b, j])) or "is not finite"
            raise ModelError(f"parameter {self.param_names[j]} of design {b} {problem}",
                             field=self.param_names[j])
        return A

    def check_matrices(self, mats: Matrices) -> None:
        """Refuse matrices that overflowed or a mass matrix that is not positive definite.

        The message names the first design concerned.
        """
        keys: tuple[str, ...] = ("M", "C", "K", "Kb", "Cb", "R")
        flat = mats.flat
        if flat is not None and all(getattr(mats, k).base is flat for k in keys) \
                and np.isfinite(flat).all():
            keys = ()  # all are views of one finite array: nothing to name
        for key in keys:
            finite = np.isfinite(getattr(mats, key)).all(axis=(1, 2))
            if not finite.all():
                b = int(np.flatnonzero(~finite)[0])
                raise ModelError(f"the {key} matrix of design {b} overflows (non-finite entries); "
                                 "the parameters are too large for double precision",
                                 expected="parameters of physical magnitude")
        try:
            np.linalg.cholesky(mats.M)
        except np.linalg.LinAlgError:
            w = np.linalg.eigvalsh(mats.M)[:, 0]
            b = int(np.flatnonzero(~(w > 0))[0]) if (~(w > 0)).any() else 0
            raise ModelError(f"the mass matrix of design {b} is singular or not positive definite "
                             f"(smallest eigenvalue {w[b]:.3g})", field="inertia") from None

    def _rows(self, params: dict[str, Any] | pd.DataFrame | np.ndarray | None) -> np.ndarray:
        """Parameter rows from overrides by name (:meth:`params`) or full rows (:meth:`checked_rows`)."""
        if params is None or isinstance(params, (dict, pd.DataFrame)):
            return self.params(params)
        return self.checked_rows(params)

    def _check_outputs(self, names: list[str], known: list[str]) -> None:
        """Refuse output names that are not among ``known`` (a ModelError naming them)."""
        unknown = [o for o in names if o not in known]
        if unknown:
            raise ModelError(f"unknown output(s) {unknown} for model {self.name!r}",
                             expected=f"one of {', '.join(known)}")

    # ----------------------------------------------------------------- response
    def _frf(self, freq_hz: ArrayLike, P: np.ndarray | None = None, *,
             outputs: list[str] | None = None, method: str = "fast", rtol: float = 1e-10,
             counts: response.EvaluatorCounts | None = None) -> np.ndarray:
        """Compute the raw complex response (B, len(outputs), F) behind :meth:`frequency_response`.

        ``P`` are full parameter rows, validated by :meth:`assemble`; what the fast
        path's tiers solved is counted into ``counts``.
        """
        self.require_linear("frequency response")
        omega = 2 * np.pi * checked_frequencies(freq_hz)
        names = self.outputs if outputs is None else list(outputs)
        self._check_outputs(names, self.outputs)
        want = np.array([self.outputs.index(o) for o in names], int)
        mats = self.assemble(P)
        B = mats.M.shape[0]
        H = np.empty((B, want.size, omega.size), complex)
        if method == "direct":
            for u in np.unique(self.output_input[want]):
                pos = np.flatnonzero(self.output_input[want] == u)
                H[:, pos] = response.direct_response(
                    mats.M, mats.C, mats.K, mats.Kb[..., u], mats.Cb[..., u],
                    mats.R[:, want[pos]], omega)
            return self._add_input_part(H, mats, want)
        if method != "fast":
            raise ValueError(f"method must be 'fast' or 'direct', not {method!r}")
        stacks = self._fast_stacks(tuple(int(w) for w in want))
        for stack in stacks:
            Hs, _ = response.fast_entries(self._stack_entries(stack, mats), stack.layout,
                                          omega, rtol=rtol, counts=counts)
            if len(stacks) == 1 and np.array_equal(np.concatenate(stack.pos),
                                                   np.arange(want.size)):
                # design-major rows: the stack's result is the response, as it is
                H = Hs.reshape(B, want.size, omega.size)
                break
            per_item = Hs.reshape(B, len(stack.pos), stack.layout.o, omega.size)
            for i, pos in enumerate(stack.pos):
                H[:, pos] = per_item[:, i]
        return self._add_input_part(H, mats, want)

    def _add_input_part(self, H: np.ndarray, mats: Matrices, want: np.ndarray | list[int]) -> np.ndarray:
        """Add the input's own part of relative outputs (``z2 - z0`` over ``z0``)."""
        for j, o in enumerate(want):
            if self.relative[o]:
                H[:, j] += mats.D[:, o, self.output_input[o]][:, None]
        return H

    def _magnitudes(self, pairs: list[tuple[str, Any]], P: np.ndarray | None = None, *,
                    rtol: float = 1e-10, counts: response.EvaluatorCounts | None = None
                    ) -> list[np.ndarray]:
        """Compute ``|H|`` of each ``(output, frequencies [Hz])`` pair: the optimiser's hot path.

        An output may appear several times; for a batch of parameter rows ``P`` (B, P)
        the result is a list of (B, F_pair) arrays. The matrices are assembled once and
        each output solves only its own uncoupled block, on its own grid, by the fast
        path without forming the complex response. Equal to the magnitude of
        :meth:`frequency_response` within ``rtol``; what each tier solved is counted into
        ``counts``.

        A relative output (one whose response names its own input, ``z2 - z0``) is
        solved complex and its input part added before taking ``|H|``; its accuracy is
        ``rtol`` relative to the DOF part, which for ``|H - 1|`` much below 1 is weaker
        than ``rtol`` relative to the result.
        """
        self.require_linear("transmissibility (the optimiser's magnitude path)")
        self._check_outputs([o for o, _ in pairs], self.outputs)
        pairs = [(name, checked_frequencies(f, f"bands[{name!r}]")) for name, f in pairs]
        # The optimiser's path: shapes checked, a non-physical design gives a non-finite
        # value (penalised and counted), not an error.
        mats = self._assemble(self.checked_rows(P, physical=False))
        out = []
        for name, freq_hz in pairs:
            o = self.outputs.index(name)
            rel = bool(self.relative[o])
            (stack,) = self._fast_stacks((o,))
            # A non-admissible design's NaN entries are expected here (penalised and
            # counted by the optimiser): its arithmetic stays silent.
            with np.errstate(invalid="ignore"):
                H, _ = response.fast_entries(self._stack_entries(stack, mats), stack.layout,
                                             2 * np.pi * freq_hz, rtol=rtol, magnitude=not rel,
                                             counts=counts)
            out.append(np.abs(self._add_input_part(H, mats, [o])[:, 0]) if rel else H[:, 0])
        return out

    def static_response(self, P: np.ndarray | None, acceleration: dict[str, float],
                        outputs: list[str] | None = None) -> np.ndarray:
        """Solve the static response to a steady frame acceleration: ``K q = -M r``.

        ``r`` is the acceleration along each translational DOF (z up, x forward); gravity
        ``g`` downward is the frame accelerating upward at ``g``. The solution is relative
        to the frame, the outputs' inputs zero.

        Parameters
        ----------
        P : ndarray, shape (B, P), optional
            Parameter rows (:meth:`params`); nominal if omitted.
        acceleration : dict
            Frame acceleration [m/s^2] per direction (``vertical``, ``horizontal``).
        outputs : list of str, optional
            Output names (default: all).

        Returns
        -------
        ndarray, shape (B, len(outputs))
            Static outputs [m, rad]; NaN where K is singular.
        """
        mats = self.assemble(P)
        vec = {d: np.array([float(c.kind == "translation" and c.direction == d)
                            for c in self.spec.dofs.values()]) for d in ("vertical", "horizontal")}
        r = sum(a * vec[d] for d, a in acceleration.items()) + np.zeros(len(self.dofs))
        load = -np.einsum("bij,j->bi", mats.M, r)
        names = self.outputs if outputs is None else list(outputs)
        want = np.array([self.outputs.index(o) for o in names], int)
        q = response.solve_or_nan(mats.K, load[..., None])[..., 0]
        return np.einsum("bon,bn->bo", mats.R[:, want], q)

    def output_label(self, name: str) -> str:
        """Write an output's definition from the model file as plain text.

        ``"sth_x = |(x4 + l*theta) / xb|"`` for a response, ``"am = force at z0 /
        acceleration of z0"`` for an apparent mass (impedance: over its velocity;
        interface force: the force in the element over the input's acceleration).
        """
        out = self.spec.outputs[name]
        if out.kind == "apparent_mass":
            return f"{name} = force at {out.input} / acceleration of {out.input}"
        if out.kind == "impedance":
            return f"{name} = force at {out.input} / velocity of {out.input}"
        if out.kind == "interface_force":
            return f"{name} = force in element {out.element} / acceleration of {out.input}"
        response = _combination(out)
        combo = " ".join(_term(a, q) for q, a in response.items()).lstrip("+ ")
        combo = f"({combo})" if len(response) > 1 else combo
        return f"{name} = |{combo} / {out.input}|"

    def with_outputs(self, outputs: dict[str, dict], *, replace: bool = False) -> Model:
        """Return this model with ``outputs`` added to its own (or instead, with ``replace``).

        ``outputs`` maps a name to ``{response, input}``, as in a model file; the result
        is validated as a model file.
        """
        data = self.spec.model_dump(mode="json")
        data["outputs"] = dict(outputs) if replace else {**data["outputs"], **outputs}
        return Model(validate(ModelSpec, data, file=self.source, error=ModelError), source=self.source)

    def parameter_unit(self, name: str) -> str:
        """Return the SI unit of a parameter (from its kind)."""
        return UNITS[self.kinds[self.param_index[name]]]

    def output_unit(self, name: str, *, static: bool = False) -> str:
        """Return the unit of an output's value over its input.

        For a response ``1`` when both are displacements (m/m) or both angles (rad/rad),
        else ``m/rad`` or ``rad/m``; with ``static``, the unit of the output itself (m, or
        rad for angles alone). For the
        biodynamic kinds ``kg`` (apparent mass), ``N*s/m`` (impedance), ``N/(m/s^2)``
        (interface force); they have no static value (a ModelError with ``static``).
        """
        out = self.spec.outputs[name]
        if out.kind != "response":
            if static:
                raise ModelError(f"output {name!r} is of kind {out.kind!r}: it has no static "
                                 "value", expected="an output of kind 'response'")
            return KIND_UNITS[out.kind]
        kinds = {self.spec.dofs[q].kind for q in _combination(out) if q in self.spec.dofs}
        unit = "rad" if kinds == {"rotation"} else "m"
        if static:
            return unit
        over = self.spec.inputs[out.input].unit
        return "1" if unit == over else f"{unit}/{over}"

    def frequency_response(self, freq_hz: ArrayLike,
                           params: dict[str, Any] | pd.DataFrame | np.ndarray | None = None,
                           *, outputs: list[str] | None = None, designs: list[str] | None = None,
                           method: str = "fast", rtol: float = 1e-10) -> FrequencyResponse:
        """Compute the complex frequency response of the outputs, as an object.

        The object has named outputs, units and designs; ``.magnitude`` is the modulus,
        ``.phase_deg`` the phase, ``.to_pandas()`` a table.

        Every output kind goes through here: a ``response`` (output over input, a
        transmissibility for the seat models) by the path ``method`` names, and the
        biodynamic kinds (``apparent_mass`` [kg], ``impedance`` [N*s/m],
        ``interface_force`` [N/(m/s^2)]) by :func:`seatopt.model.biodynamic.evaluate_output`
        (a direct complex solve whatever ``method``).

        Parameters
        ----------
        freq_hz : array_like, shape (F,)
            Frequencies [Hz].
        params : dict, DataFrame or ndarray, optional
            Parameter overrides by name, as in :meth:`params` (arrays give a batch), or
            full parameter rows (B, P) in model order [SI units], e.g. a
            :class:`ParameterRows`. None: the nominal model.
        outputs : list of str, optional
            Output names of any kind (default: all, in model file order); only these are
            computed.
        designs : list of str, optional
            A label per design (default ``"nominal"`` or ``"design <i>"``).
        method : {"fast", "direct"}
            ``"direct"``: the reference, a complex solve of the full system at every
            frequency. ``"fast"``: only the decoupled blocks the outputs need, each by
            exact polynomial interpolation from node values of a compiled sparse
            elimination (:func:`seatopt.model.response.fast_entries`); points where the
            error estimate exceeds ``rtol`` are solved by the elimination, and from
            there by the direct solve.
        rtol : float
            Relative accuracy the fast path aims at, to first order (an estimate from a
            running error analysis, not a rigorous bound), at every point.

        Returns
        -------
        FrequencyResponse
            ``response`` of shape (B, len(outputs), F), complex: a response per unit input
            amplitude, a biodynamic quantity in its unit (``units``).

        Raises
        ------
        ModelError
            Unknown outputs or parameters, inadmissible values, bad frequencies.
        """
        f = checked_frequencies(freq_hz)
        P = self._rows(params)
        names = self.output_names if outputs is None else list(outputs)
        self._check_outputs(names, self.output_names)
        H = np.empty((P.shape[0], len(names), f.size), complex)
        plain = [j for j, o in enumerate(names) if self.output_kinds[o] == "response"]
        if plain:
            H[:, plain] = self._frf(f, P, outputs=[names[j] for j in plain], method=method, rtol=rtol)
        for j, o in enumerate(names):
            if self.output_kinds[o] != "response":
                H[:, j] = biodynamic.evaluate_output(self, o, f, P).values
        if designs is None:
            designs = ["nominal"] if params is None else [f"design {i}" for i in range(len(P))]
        changed = [(n, i) for n, i in self.param_index.items() if np.any(P[:, i] != self.nominal[i])]
        return FrequencyResponse(
            f, H, names, {o: self.output_label(o) for o in names},
            {o: self.spec.outputs[o].description for o in names}, self.name, list(designs),
            pd.DataFrame({n: P[:, i] for n, i in changed}) if changed else None,
            {"freq_hz": "Hz", **{o: self.output_unit(o) for o in names}})

    def __repr__(self) -> str:
        """Show the model's name, file, DOFs, inputs, outputs, sizes and lowest natural frequency."""
        fn = self.natural_frequencies()
        src = f", file={self.source.name!r}" if self.source else ""
        return (f"Model({self.name!r}{src}: {len(self.dofs)} DOFs [{' '.join(self.dofs)}], "
                f"inputs [{' '.join(self.inputs)}], outputs [{' '.join(self.outputs)}], "
                f"{len(self.param_names)} parameters, {len(self.spec.elements)} elements, "
                f"lowest natural frequency {fn[0]:.3g} Hz)")

    def natural_frequencies(self, P: np.ndarray | None = None) -> np.ndarray:
        """Undamped natural frequencies [Hz] of the first design, ascending.

        From ``K v = w^2 M v``; a negative eigenvalue (statically unstable, e.g. too weak a
        neck against gravity) is returned as a negative frequency.
        """
        mats = self.assemble(P)
        lam = scipy.linalg.eigh(mats.K[0], mats.M[0], eigvals_only=True)
        return np.sign(lam) * np.sqrt(np.abs(lam)) / (2 * np.pi)

    def damped_modes(self, params: dict[str, Any] | pd.DataFrame | np.ndarray | None = None
                     ) -> modes.DampedModes:
        """Compute the damped modes (state-space eigenproblem) of a batch of designs.

        Parameters
        ----------
        params : dict, DataFrame or ndarray, optional
            Overrides by name (:meth:`params`) or full parameter rows (B, P) [SI units];
            None: the nominal model.

        Returns
        -------
        DampedModes
            Damped and undamped frequency [Hz], damping ratio [1] and shape over the
            named DOFs (largest entry 1) of every mode (:mod:`seatopt.model.modes`).
        """
        return modes.damped_modes(self, self._rows(params))

    def summary(self, params: dict[str, Any] | None = None) -> dict[str, Any]:
        """Return what :meth:`describe` prints, as plain JSON-ready data.

        This is ``seatopt describe --json``; the schema is documented in
        ``docs/guide/occupants.md``.

        Parameters
        ----------
        params : dict, optional
            Overrides by name (a design's parameters) [SI units].

        Returns
        -------
        dict
            ``seatopt_describe`` (the schema's version, 1), ``model``, ``description``,
            ``file``, ``dofs``, ``inputs``, ``parameters`` (value at the design, nominal,
            kind, unit), ``elements``, ``outputs`` (kind, input, element, definition, unit),
            ``blocks``, ``undamped_natural_frequencies_hz`` and ``damped_modes``
            (:meth:`DampedModes.to_records`).
        """
        P = self.params(params)
        s = self.spec

        def coords(items: dict) -> list[dict]:
            return [{"name": n, "kind": c.kind, "direction": c.direction, "unit": c.unit,
                     "description": c.description} for n, c in items.items()]

        def text(v: Any) -> str | float | None:
            return v if v is None or isinstance(v, str) else float(v)

        return {
            "seatopt_describe": 1, "model": self.name, "description": s.description,
            "file": None if self.source is None else str(self.source),
            "dofs": coords(s.dofs), "inputs": coords(s.inputs),
            "parameters": [{"name": n, "value": float(P[0, i]), "nominal": float(self.nominal[i]),
                            "kind": self.kinds[i].value, "unit": self.parameter_unit(n),
                            "description": s.parameters[n].description}
                           for n, i in self.param_index.items()],
            "elements": [{"name": n, "k": text(e.k), "c": text(e.c),
                          "delta": {q: text(a) for q, a in e.delta.items()},
                          "description": e.description} for n, e in s.elements.items()],
            "outputs": [{"name": n, "kind": o.kind, "input": o.input, "element": o.element,
                         "definition": self.output_label(n), "unit": self.output_unit(n),
                         "description": o.description} for n, o in s.outputs.items()],
            "blocks": [[self.dofs[i] for i in b] for b in self.blocks],
            "undamped_natural_frequencies_hz": [float(x) for x in self.natural_frequencies(P)],
            "damped_modes": modes.damped_modes(self, P).to_records(0),
        }

    def describe(self, params: dict[str, Any] | None = None) -> str:
        """Write a plain-text summary of the model.

        DOFs, inputs, elements, outputs with their units, the undamped natural
        frequencies and the damped modes (frequency, damping ratio, shape), M and K.

        With ``params`` (overrides by name, e.g. a design's), the natural frequencies and
        the matrices are those of that design.
        """
        P = self.params(params)
        s, lines = self.spec, []
        lines.append(f"model {s.name}: {s.description}".rstrip(": "))
        if self.source:
            lines.append(f"file: {self.source}")
        for title, coords in (("DOFs", s.dofs), ("inputs", s.inputs)):
            lines.append(f"\n{title} ({len(coords)}):")
            for name, d in coords.items():
                lines.append(f"  {name:8s} {d.kind:11s} {d.direction:10s} [{d.unit}]  {d.description}")
        lines.append(f"\nelements ({len(s.elements)}):")
        w = max((len(n) for n in s.elements), default=6)  # names aligned, however long
        for name, e in s.elements.items():
            delta = " ".join(_term(a, q) for q, a in e.delta.items()).lstrip("+ ")
            lines.append(f"  {name:{w}s} k={e.k!s:8s} c={e.c!s:8s} on {delta}  {e.description}"
                         .rstrip())
            if e.stops is not None:
                st = e.stops
                lines.append(f"  {'':{w}s} stops [{st.lower}, {st.upper}] k={st.k} c={st.c}")
            if e.friction is not None:
                lines.append(f"  {'':{w}s} friction {e.friction.force}*tanh(rate/{e.friction.velocity})")
        if s.stiffness:
            lines.append("\nextra stiffness terms:")
            for name, t in s.stiffness.items():
                lines.append(f"  {name}: 1/2*({t.coefficient})*({t.of})^2  {t.description}")
        lines.append(f"\noutputs ({len(s.outputs)}):")
        for name, o in s.outputs.items():
            lines.append(f"  {o.kind:15s} {self.output_label(name)} [{self.output_unit(name)}]"
                         f"  {o.description}".rstrip())
        blocks = " ".join("(" + " ".join(self.dofs[i] for i in b) + ")" for b in self.blocks)
        lines.append(f"\nuncoupled blocks: {blocks}")
        fn = self.natural_frequencies(P)
        lines.append("\nundamped natural frequencies [Hz] (K v = w^2 M v, no damping): "
                     + ", ".join(f"{x:.3f}" for x in fn))
        lines.append("\n" + modes.damped_modes(self, P).text())
        mats = self.assemble(P)
        with pd.option_context("display.width", 200, "display.max_columns", 20):
            for key in ("M", "K"):
                df = pd.DataFrame(getattr(mats, key)[0], index=self.dofs, columns=self.dofs)
                lines.append(f"\n{key}:\n{df.to_string(float_format=lambda v: f'{v:.6g}')}")
        return "\n".join(lines)
