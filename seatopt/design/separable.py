"""Separable problems: which design variables each term can affect, and their groups.

The seat models' mass, damping and stiffness matrices are block diagonal (a vertical and a
horizontal block): an output read from one block depends on the parameters of that block
only. :func:`term_variables` derives, from the model's compiled structure (which
parameters appear in which matrix entries, :attr:`seatopt.model.core.Model.blocks`), the
design variables each objective term and constraint can depend on; never from a name.

:func:`decompose` groups the variables: two variables are in one group when an active
objective term (weight > 0) or a constraint depends on both (connected components). When
the objective is a weighted sum of terms (the only scalar form :class:`Problem` has) and
the groups are disjoint, the minimum of the sum is the sum of the minima: each group is
its own sub-problem, its terms' weighted sum under its own constraints. A term's
aggregation over occupants (mean or worst case) happens inside the term, so it does not
couple groups; a term or constraint whose output reads two blocks does, and merges them.
One group holding every variable is the joint problem: nothing to decompose.

Variables no active term or constraint depends on (*idle*: e.g. the horizontal springs
when only max(STH) is minimised) are held at their nominal value, rounded to an integer
and clipped to the bounds (:func:`fixed_design`); the result says which they are.

The wrapper algorithm that optimises the groups apart, with the budget split and the
hand-off between groups, is :class:`seatopt.optimize.decomposed.Decomposed`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse.csgraph import connected_components

from seatopt.config.expr import parse_coefficient
from seatopt.config.terms import Term
from seatopt.design.problem import Problem
from seatopt.model.core import Model

# Per domain, the compiled matrices a response is computed from: those whose rows are
# DOFs (an entry in a row of an output's blocks can change it) and those whose rows are
# outputs (an entry in the output's own row can). A frequency response solves
# (K - w^2 M + i w C) q = (Kb + i w Cb) u and adds D u; a static one solves K q = -M r
# (the frame's inputs are zero), so damping and the input matrices play no part.
_MATRICES = {"frequency": (("M", "C", "K", "Kb", "Cb"), ("R", "D")),
             "static": (("M", "K"), ("R",))}


def output_parameters(model: Model, domain: str = "frequency") -> dict[str, np.ndarray]:
    """Which model parameters each output's response can depend on.

    An output reads some DOFs (its row of R) and perhaps an input (D); the DOFs it needs
    are the uncoupled blocks (:attr:`Model.blocks`) holding them. Its response is
    determined by the entries, in those blocks' rows, of the matrices the ``domain``'s
    solve uses and by its own rows of R (and D), so it depends on at most the parameters
    appearing in any monomial of those entries. A superset is safe: it can only merge
    groups.

    Parameters
    ----------
    model : Model
    domain : {"frequency", "static"}
        The response the output is read from (see :data:`_MATRICES`).

    Returns
    -------
    dict
        ``{output: bool (n_params,)}``, in the model's parameter order; every output of
        the frequency domain (biodynamic kinds included), the response outputs of the
        static one.
    """
    n_par = len(model.param_names)
    terms = model._terms  # compiled monomials: factors index the extended parameter row

    def params_per_row(key: str) -> np.ndarray:
        t = terms[key]
        rows, cols = t.shape
        out = np.zeros((rows, n_par), bool)
        if not len(t.const):
            return out
        row_of_term = np.argmax(t.scatter, axis=1) // cols  # each monomial fills one entry
        depends = model.column_parameters  # x, 1/x or a derived expression's parameters
        for r, factors in zip(row_of_term, t.factors, strict=True):
            out[r] |= depends[factors].any(axis=0)
        return out

    dof_rows, out_rows = (np.any([params_per_row(key) for key in keys], axis=0) for keys in _MATRICES[domain])
    r_pattern = model.structure["R"]
    result = {}
    for o, name in enumerate(model.outputs):
        need = out_rows[o].copy()
        for b in model.blocks:
            if r_pattern[o, b].any():
                need |= dof_rows[b].any(axis=0)
        result[name] = need
    if domain == "frequency":  # biodynamic outputs have no static value
        result.update(_biodynamic_parameters(model, dof_rows))
    return {n: result[n] for n in model.output_names if n in result}


def _biodynamic_parameters(model: Model, dof_rows: np.ndarray) -> dict[str, np.ndarray]:
    """Find which parameters each biodynamic output can depend on.

    Those of every DOF row of the blocks its input drives (their elements' springs,
    dampers and coefficients enter those rows) and those the coefficients of its elements
    name (the element of an interface force; every element on the input for an apparent
    mass or impedance).
    """
    s, idx = model.structure, model.param_index
    out = {}
    for name in model.biodynamic_outputs:
        o = model.spec.outputs[name]
        u = model.inputs.index(o.input)
        driven = s["Kb"][:, u] | s["Cb"][:, u]
        need = np.zeros(len(model.param_names), bool)
        for b in model.blocks:
            if driven[b].any():
                need |= dof_rows[b].any(axis=0)
        # the model spec gives an interface force, and only it, an element
        elements = ([o.element] if o.kind == "interface_force" and o.element is not None else
                    [e for e, el in model.spec.elements.items() if o.input in el.delta])
        for e in elements:
            el = model.spec.elements[e]
            for coef in (el.k, el.c, *el.delta.values()):
                if coef is not None:
                    need[[idx[p] for p in parse_coefficient(coef).names() if p in idx]] = True
        out[name] = need
    return out


def term_variables(problem: Problem) -> dict[str, np.ndarray]:
    """Which design variables each objective term and constraint can depend on.

    Parameters
    ----------
    problem : Problem

    Returns
    -------
    dict
        ``{term or constraint name: bool (n_var,)}``, in the order of ``problem.exp.names``.
    """
    deps = {d: output_parameters(problem.model, d) for d in _MATRICES}
    every = np.ones(len(problem.var_index), bool)  # a simulation: end stops and friction
    return {n: every if problem.domains[n] == "time" else   # couple what they touch
            deps[problem.domains[n]][t.output][problem.var_index]
            for n, t in {**problem.terms, **problem.constraints}.items()}


@dataclass(frozen=True)
class Group:
    """One sub-problem: its variables (indices into the design), terms and constraints."""

    variables: np.ndarray
    terms: tuple[str, ...]
    constraints: tuple[str, ...]


@dataclass(frozen=True)
class Decomposition:
    """The groups of a problem's variables and the variables nothing depends on.

    Attributes
    ----------
    groups : tuple of Group
        Disjoint; each holds the active terms and constraints that depend on its variables.
    idle : ndarray of int
        Variables no active term (weight > 0) or constraint depends on.
    constant : tuple of str
        Active terms and constraints that depend on no design variable.
    """

    groups: tuple[Group, ...]
    idle: np.ndarray
    constant: tuple[str, ...]

    @property
    def separable(self) -> bool:
        """More than one group, or idle variables: something to gain over the joint GA."""
        return len(self.groups) > 1 or self.idle.size > 0


def decompose(problem: Problem) -> Decomposition:
    """Group ``problem``'s variables by the active terms and constraints that depend on them.

    Parameters
    ----------
    problem : Problem
        A scalar problem (``combine: sum``, a weighted sum of its terms).

    Returns
    -------
    Decomposition
    """
    if problem.vector:
        raise ValueError("a vector objective (combine: vector) has no scalar sum to decompose")
    deps = term_variables(problem)
    active = [n for n, t in problem.terms.items() if t.weight > 0] + list(problem.constraints)
    n = problem.n_var
    link = np.eye(n, dtype=bool)
    for name in active:
        idx = np.flatnonzero(deps[name])
        link[np.ix_(idx, idx)] = True
    used = np.zeros(n, bool)
    for name in active:
        used |= deps[name]
    _, labels = connected_components(link, directed=False)
    groups = []
    for label in dict.fromkeys(labels[used]):  # in order of each group's first variable
        members = np.flatnonzero((labels == label) & used)
        mine = {name for name in active if deps[name][members].any()}
        groups.append(Group(members, tuple(t for t in problem.terms if t in mine),
                            tuple(c for c in problem.constraints if c in mine)))
    constant = tuple(name for name in active if not deps[name].any())
    return Decomposition(tuple(groups), np.flatnonzero(~used), constant)


def fixed_design(problem: Problem) -> np.ndarray:
    """Return the values variables hold outside their own sub-problem.

    Each variable's nominal value, rounded to an integer if it is one, and clipped to its
    bounds.
    """
    exp = problem.exp
    x = problem.base[problem.var_index].astype(float)
    lo, hi = exp.lower.astype(float), exp.upper.astype(float)
    x = np.where(exp.integer, np.clip(np.round(x), np.ceil(lo), np.floor(hi)), np.clip(x, lo, hi))
    return x


class GroupObjective:
    """One group's sub-problem: designs of its variables -> its terms' weighted sum.

    With the group's constraints it also gives their G; the other variables are held at
    ``fixed``.

    Parameters
    ----------
    problem : Problem
    group : Group
    fixed : ndarray, shape (n_var,)
        The full design the group's variables are written into.
    """

    def __init__(self, problem: Problem, group: Group, fixed: np.ndarray) -> None:
        self.problem, self.group, self.fixed = problem, group, np.asarray(fixed, float)

    def full(self, Xg: np.ndarray) -> np.ndarray:
        """Full designs (B, n_var) for the group's designs ``Xg`` (B, n_group)."""
        X = np.tile(self.fixed, (len(Xg), 1))
        X[:, self.group.variables] = Xg
        return X

    def __call__(self, Xg: np.ndarray) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """Evaluate the group's weighted sum ``(B,)`` of designs ``Xg``.

        With the group's constraints' ``G`` ``(B, m)`` when it has any.
        """
        p, g = self.problem, self.group
        vals = p.values(self.full(np.asarray(Xg, float)), list(g.terms + g.constraints))
        y = np.zeros(len(Xg))
        for n in g.terms:
            y += p.terms[n].weight * vals[n]
        if not g.constraints:
            return y
        G = np.stack([_violation(vals[n], p.constraints[n]) for n in g.constraints], axis=1)
        return y, G


def _violation(value: np.ndarray, term: Term) -> np.ndarray:
    """Return a constraint's G: ``value - max`` or ``min - value`` (<= 0 where it holds)."""
    limit = term.limit
    if limit is None:  # unreachable: the experiment config gives every constraint max: or min:
        raise ValueError("a constraint without max: or min:")
    side, bound = limit
    return value - bound if side == "max" else bound - value
