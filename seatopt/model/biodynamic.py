"""Biodynamic outputs: apparent mass, driving-point impedance and interface forces.

The quantities a biodynamics laboratory measures on a seated person, computed from a
model's elements for a batch of designs on a frequency grid (complex: modulus and phase).
For a harmonic motion of one input ``u`` (unit displacement amplitude ``U``, every other
input at rest) the DOFs respond with ``Q(w)`` and every element ``e`` (a spring ``k_e``
and a damper ``c_e`` on ``delta_e = sum_i a_ei q_i + sum_j b_ej u_j``) carries the force

    f_e = -(k_e + j w c_e) * delta_e(w)        [N per m of input motion]

counted positive in compression: it is the force the element pushes on the coordinates
that enter its ``delta`` with a positive coefficient (a cushion ``{z1: 1, z0: -1}``
pushes the occupant up with ``f_e``; a neck ``{z5: 1, z4: -1}`` holds the head up).

- :func:`interface_force`: ``f_e`` over the input's acceleration ``-w^2 U``
  [N/(m/s^2)]; at ``f -> 0`` the part of the supported mass the element carries.
- :func:`driving_point_force`: the force the input applies to the body, the sum over
  the elements attached to the input of what each carries onto it,
  ``F = -sum_e b_eu f_e`` [N per m] (``b_eu = -1`` for a cushion under the occupant).
- :func:`apparent_mass`: ``F`` over the input's acceleration [kg]; at ``f -> 0`` the mass
  the input supports (for the seat models, the whole occupant).
- :func:`impedance`: ``F`` over the input's velocity ``j w U`` [N*s/m], which is
  ``j w`` times the apparent mass.

At 0 Hz the ratios to an acceleration or a velocity are their limits, from the series
``Q(s) = Q0 + s Q1 + s^2 Q2 + ...`` of the static solves (``s = j w``); a limit that is
infinite (an element that holds the input against a fixed point) is ``inf``.

:func:`evaluate_output` evaluates any output of a model file (``kind: response``,
``apparent_mass``, ``impedance`` or ``interface_force``) and :func:`output_unit` gives
its unit: the one entry point for the response path.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from seatopt.config.expr import parse_coefficient
from seatopt.config.modelspec import KIND_UNITS
from seatopt.errors import ModelError
from seatopt.model import response
from seatopt.model.response import checked_frequencies

if TYPE_CHECKING:  # annotations only: core imports this module (Model.frequency_response)
    from seatopt.model.core import Matrices, Model

__all__ = ["KIND_UNITS", "OutputValues", "apparent_mass", "driving_point_force",
           "evaluate_output", "impedance", "interface_force", "output_unit"]
_CHUNK_BYTES = 64 * 2**20  # of the complex systems solved at once
_STATIC_TOL = 1e-9  # a static force below this fraction of its terms' size is zero


@dataclass(frozen=True, eq=False)
class OutputValues:
    """One output of a model on a frequency grid, for a batch of designs.

    Attributes
    ----------
    name, kind : str
        The output and its kind (``response``, ``apparent_mass``, ``impedance``,
        ``interface_force``).
    unit : str
        Unit of :attr:`values` (``1`` for a transmissibility, ``kg``, ``N*s/m``,
        ``N/(m/s^2)``; see :func:`output_unit`).
    freq_hz : ndarray, shape (F,)
        Frequencies [Hz].
    values : ndarray, shape (B, F), complex
        The output, per unit input amplitude (response) or per unit input acceleration
        or velocity (see the module docstring).
    """

    name: str
    kind: str
    unit: str
    freq_hz: np.ndarray
    values: np.ndarray

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase [deg] in (-180, 180], shape (B, F)."""
        return np.degrees(np.angle(self.values))


# --------------------------------------------------------------------------- elements

@dataclass(frozen=True)
class _Element:
    name: str
    k: Any  # parsed coefficient or None
    c: Any
    dof_coef: tuple[tuple[int, Any], ...]  # (DOF index, parsed coefficient)
    input_coef: dict[str, Any]  # input name -> parsed coefficient


def _elements(model: Model) -> dict[str, _Element]:
    cache = model.__dict__.setdefault("_biodynamic_elements", {})
    if not cache:
        dof = {d: i for i, d in enumerate(model.dofs)}
        for name, el in model.spec.elements.items():
            cache[name] = _Element(
                name,
                None if el.k is None else parse_coefficient(el.k),
                None if el.c is None else parse_coefficient(el.c),
                tuple((dof[q], parse_coefficient(a)) for q, a in el.delta.items() if q in dof),
                {u: parse_coefficient(a) for u, a in el.delta.items() if u in model.inputs})
    return cache


def _values(coef: Any, P: np.ndarray, model: Model) -> np.ndarray:
    """Evaluate a parsed coefficient for every design of ``P`` (B,); zero for None."""
    if coef is None:
        return np.zeros(P.shape[0])
    return coef.evaluate({k: P[:, model.param_index[k]] for k in coef.names()}, P.shape[0])


def _check_input(model: Model, input: str) -> int:
    if input not in model.inputs:
        raise ModelError(f"model {model.name!r} has no input {input!r}",
                         expected=f"one of {', '.join(model.inputs)}")
    return model.inputs.index(input)


def _input_dofs(model: Model, u: int) -> np.ndarray:
    """Find the DOFs of the uncoupled blocks the input drives (the others stay at rest)."""
    s = model.structure
    driven = s["Kb"][:, u] | s["Cb"][:, u]
    blocks = [b for b in model.blocks if driven[b].any()]
    return np.sort(np.concatenate(blocks)) if blocks else np.zeros(0, int)


# --------------------------------------------------------------------------- the solve

@dataclass(frozen=True)
class _Response:
    """DOF responses to a unit displacement of one input: ``Q(w) = Q0 + Y(w)``.

    ``Q0`` is the static response, and the series ``Q0 + s Q1 + s^2 Q2`` is about ``s = 0``.
    """

    dofs: np.ndarray  # (n_b,) indices of the DOFs solved
    omega: np.ndarray  # (F,) [rad/s]
    Y: np.ndarray  # (B, F, n_b) complex: Q(w) - Q0 [m/m]; NaN at w = 0
    series: np.ndarray  # (3, B, n_b): Q0 [m/m], Q1 [s], Q2 [s^2]


def _clean(value: np.ndarray, size: np.ndarray) -> np.ndarray:
    """Set the entries of ``value`` that are rounding residue of their terms to exactly 0.

    Residue: below :data:`_STATIC_TOL` times ``size``.
    """
    return np.where(np.abs(value) <= _STATIC_TOL * size, 0.0, value)


def _solve(model: Model, mats: Matrices, u: int, freq_hz: np.ndarray) -> _Response:
    """Solve for the response about the static one.

    With ``K Q0 = fk``, ``Y = Q - Q0`` solves
    ``Z(w) Y = j w (fc - C Q0) + w^2 M Q0``, whose right side is small at low frequency
    instead of a difference of nearly equal numbers (the relative motions the element
    forces need stay accurate as ``f -> 0``). ``fc - C Q0`` is 0 for dampers between the
    input and a rigidly following body; its rounding residue is set to exactly 0.
    """
    model.require_linear("biodynamic response")
    dofs = _input_dofs(model, u)
    ix = np.ix_(np.arange(mats.M.shape[0]), dofs, dofs)
    M, C, K = mats.M[ix], mats.C[ix], mats.K[ix]
    fk, fc = mats.Kb[:, dofs, u], mats.Cb[:, dofs, u]
    B, nb = fk.shape
    # Z(s) Q(s) = fk + s fc with Z(s) = K + s C + s^2 M, order by order in s
    q0 = response.solve_or_nan(K, fk[..., None])[..., 0]
    r1 = _clean(fc - np.einsum("bij,bj->bi", C, q0), np.abs(fc) + np.einsum("bij,bj->bi", np.abs(C),
                                                                            np.abs(q0)))
    q1 = response.solve_or_nan(K, r1[..., None])[..., 0]
    m_q0 = np.einsum("bij,bj->bi", M, q0)
    q2 = response.solve_or_nan(K, (-np.einsum("bij,bj->bi", C, q1) - m_q0)[..., None])[..., 0]
    omega = 2 * np.pi * freq_hz
    Y = np.full((B, omega.size, nb), np.nan, complex)
    live = np.flatnonzero(omega > 0)
    step = max(1, _CHUNK_BYTES // max(1, 16 * B * nb * (nb + 1)))
    for a in range(0, live.size, step):
        sel = live[a:a + step]
        w = omega[sel][None, :, None, None]
        Z = K[:, None] - w**2 * M[:, None] + 1j * w * C[:, None]
        rhs = 1j * w * r1[:, None, :, None] + w**2 * m_q0[:, None, :, None]
        Y[:, sel] = response.solve_or_nan(Z, rhs)[..., 0]
    return _Response(dofs, omega, Y, np.stack([q0, q1, q2]))


def _element_force(el: _Element, P: np.ndarray, model: Model, sol: _Response, input: str
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Compute ``f_e`` per unit input displacement, (B, F) complex (NaN at 0 Hz).

    With its series coefficients (3, B) about ``s = 0`` and their scales (3, B).
    """
    pos = {int(d): i for i, d in enumerate(sol.dofs)}
    B, F = P.shape[0], sol.omega.size
    k, c = _values(el.k, P, model), _values(el.c, P, model)
    b = _values(el.input_coef.get(input), P, model)
    moving = np.zeros((B, F), complex)
    ser = np.zeros((3, B)) + np.array([1.0, 0.0, 0.0])[:, None] * b
    size = np.zeros((3, B)) + np.array([1.0, 0.0, 0.0])[:, None] * np.abs(b)
    for d, a in el.dof_coef:
        if d not in pos:  # a DOF the input does not drive: at rest
            continue
        av = _values(a, P, model)
        moving = moving + av[:, None] * sol.Y[:, :, pos[d]]
        ser = ser + av * sol.series[:, :, pos[d]]
        size = size + np.abs(av * sol.series[:, :, pos[d]])
    ser[0] = _clean(ser[0], size[0])  # a static deflection at the rounding level is none
    delta = ser[0][:, None] + moving
    s = 1j * sol.omega[None, :]
    force = -(k[:, None] + s * c[:, None]) * delta
    # f(s) = -(k + s c)(D0 + s D1 + s^2 D2): coefficients of 1, s, s^2
    coef = -np.stack([k * ser[0], k * ser[1] + c * ser[0], k * ser[2] + c * ser[1]])
    scale = np.stack([np.abs(k) * size[0], np.abs(k) * size[1] + np.abs(c) * size[0],
                      np.abs(k) * size[2] + np.abs(c) * size[1]])
    return force, coef, scale


def _per_motion(force: np.ndarray, coef: np.ndarray, scale: np.ndarray, omega: np.ndarray,
                order: int) -> np.ndarray:
    """Divide ``force`` by ``s^order`` (``s = j w``): per unit input velocity or acceleration.

    Order 1 gives velocity, 2 acceleration; at ``w = 0`` the limit from the series
    (``inf`` where it diverges).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        out = force / (1j * omega[None, :]) ** order
    zero = omega == 0
    if zero.any():
        small = np.all(np.abs(coef[:order]) <= _STATIC_TOL * scale[:order], axis=0)
        finite = np.isfinite(coef[order])
        limit = np.where(small, coef[order] + 0j, np.inf + 0j)
        out[:, zero] = np.where(finite, limit, np.nan + 0j)[:, None]
    return out


# --------------------------------------------------------------------------- public API

def interface_force(model: Model, freq_hz: Any, P: np.ndarray | None = None, *, element: str,
                    input: str, check: bool = True) -> np.ndarray:
    """Force carried by one element per unit acceleration of one input.

    Parameters
    ----------
    model : Model
    freq_hz : array_like, shape (F,)
        Frequencies [Hz] (0 Hz gives the static limit).
    P : ndarray, shape (B, P), optional
        Parameter rows (:meth:`Model.params`); nominal if omitted.
    element : str
        An element of the model file.
    input : str
        The input that moves (the others are at rest).
    check : bool
        Refuse inadmissible designs (:meth:`Model.assemble`); False is the optimiser's
        path, where such a design gives non-finite values.

    Returns
    -------
    ndarray, shape (B, F), complex
        ``f_e / (-w^2 U)`` [N/(m/s^2)], compression positive (see the module docstring).
    """
    els = _elements(model)
    if element not in els:
        raise ModelError(f"model {model.name!r} has no element {element!r}",
                         expected=f"one of {', '.join(els)}")
    f = checked_frequencies(freq_hz)
    u = _check_input(model, input)
    P, mats = model.rows_and_matrices(P, check=check)
    sol = _solve(model, mats, u, f)
    force, coef, scale = _element_force(els[element], P, model, sol, input)
    return _per_motion(force, coef, scale, sol.omega, 2)


def driving_point_force(model: Model, freq_hz: Any, P: np.ndarray | None = None, *, input: str,
                        order: int = 0, check: bool = True) -> np.ndarray:
    """Force the input applies to the body, from the elements attached to it.

    Parameters
    ----------
    model, freq_hz, P, input, check
        As in :func:`interface_force`.
    order : {0, 1, 2}
        Per unit input displacement [N/m] (0), velocity [N*s/m] (1, the impedance) or
        acceleration [kg] (2, the apparent mass).

    Returns
    -------
    ndarray, shape (B, F), complex
        ``F = -sum_e b_eu f_e`` over the elements whose ``delta`` holds the input, divided
        by ``(j w)^order``. At 0 Hz the displacement ratio (order 0) is the static
        stiffness holding the input (0 for the seat models).
    """
    f = checked_frequencies(freq_hz)
    u = _check_input(model, input)
    attached = [e for e in _elements(model).values() if input in e.input_coef]
    if not attached:
        raise ModelError(f"no element of model {model.name!r} acts on input {input!r}",
                         expected="an element whose delta holds the input")
    P, mats = model.rows_and_matrices(P, check=check)
    sol = _solve(model, mats, u, f)
    total = np.zeros((P.shape[0], f.size), complex)
    coef, scale = np.zeros((3, P.shape[0])), np.zeros((3, P.shape[0]))
    for el in attached:
        b = _values(el.input_coef[input], P, model)
        force, c, s = _element_force(el, P, model, sol, input)
        total = total - b[:, None] * force
        coef, scale = coef - b * c, scale + np.abs(b) * s
    if order == 0:  # total is this function's own array
        total[:, sol.omega == 0] = coef[0][:, None]
        return total
    if order not in (1, 2):
        raise ValueError(f"order must be 0, 1 or 2, not {order!r}")
    return _per_motion(total, coef, scale, sol.omega, order)


def apparent_mass(model: Model, freq_hz: Any, P: np.ndarray | None = None, *, input: str,
                  check: bool = True) -> np.ndarray:
    """Apparent mass at an input: driving-point force over the input's acceleration.

    Parameters as in :func:`interface_force` (without ``element``).

    Returns
    -------
    ndarray, shape (B, F), complex
        ``F / (-w^2 U)`` [kg]; at 0 Hz the mass the input supports.
    """
    return driving_point_force(model, freq_hz, P, input=input, order=2, check=check)


def impedance(model: Model, freq_hz: Any, P: np.ndarray | None = None, *, input: str,
              check: bool = True) -> np.ndarray:
    """Driving-point mechanical impedance at an input: force over the input's velocity.

    Parameters as in :func:`interface_force` (without ``element``).

    Returns
    -------
    ndarray, shape (B, F), complex
        ``F / (j w U)`` [N*s/m], ``j w`` times :func:`apparent_mass`.
    """
    return driving_point_force(model, freq_hz, P, input=input, order=1, check=check)


def output_unit(model: Model, name: str) -> str:
    """Return the unit of an output of the model file (any kind): :meth:`Model.output_unit`.

    ``1`` for a response whose coordinates have the input's unit (a transmissibility,
    a deflection over an input displacement, m/m), ``rad/m`` or ``m/rad`` otherwise;
    ``kg`` (apparent mass), ``N*s/m`` (impedance), ``N/(m/s^2)`` (interface force).
    """
    _output(model, name)
    return model.output_unit(name)


def _output(model: Model, name: str) -> Any:
    if name not in model.spec.outputs:
        raise ModelError(f"unknown output {name!r} for model {model.name!r}",
                         expected=f"one of {', '.join(model.spec.outputs)}")
    return model.spec.outputs[name]


def evaluate_output(model: Model, name: str, freq_hz: Any, P: np.ndarray | None = None, *,
                    check: bool = True) -> OutputValues:
    """Any output of the model file on a grid, as complex values with their unit.

    Parameters
    ----------
    model : Model
    name : str
        An output of ``model.spec.outputs``, of any kind.
    freq_hz : array_like, shape (F,)
        Frequencies [Hz].
    P : ndarray, shape (B, P), optional
        Parameter rows; nominal if omitted.
    check : bool
        As in :func:`interface_force`: False is the optimiser's path (a non-physical
        design gives non-finite values, no exception).

    Returns
    -------
    OutputValues
        A response by a direct complex solve (the same values as :meth:`Model.frf`
        with ``method="direct"``, within rounding), or the biodynamic quantity.
    """
    out = _output(model, name)
    f = checked_frequencies(freq_hz)
    if out.kind == "apparent_mass":
        v = apparent_mass(model, f, P, input=out.input, check=check)
    elif out.kind == "impedance":
        v = impedance(model, f, P, input=out.input, check=check)
    elif out.kind == "interface_force":
        v = interface_force(model, f, P, element=out.element, input=out.input, check=check)
    else:
        o = model.outputs.index(name)
        u = model.output_input[o]
        P, mats = model.rows_and_matrices(P, check=check)
        sol = _solve(model, mats, int(u), f)
        R = mats.R[:, o][:, sol.dofs]
        v = np.einsum("bn,bfn->bf", R, sol.series[0][:, None, :] + sol.Y) + mats.D[:, o, u][:, None]
        if (sol.omega == 0).any():
            v[:, sol.omega == 0] = (np.einsum("bn,bn->b", R, sol.series[0])
                                    + mats.D[:, o, u])[:, None]
    return OutputValues(name, out.kind, output_unit(model, name), f, v)
