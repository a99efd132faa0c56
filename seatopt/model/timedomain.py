"""Batched time-domain simulation of a model with end stops and friction (compiled, numba).

The equations of motion of every design ``b`` of a batch under one input history ``u(t)``::

    M q'' + C q' + K q + sum_e a_e f_e(delta_e, delta_e') = Kb u + Cb u'

with the linear part from :meth:`seatopt.model.core.Model.assemble` and, for each element
``e`` with end stops or friction (:meth:`~seatopt.model.core.Model.nonlinear_parts`), its
deflection ``delta_e = a_e . q + b_e . u`` and its nonlinear force along it::

    f_e = KS p + CS delta'   while p != 0     (p = delta - U above U, delta - L below L)
        + F tanh(delta' / V)

**Integrator** (one fixed step ``h``, the input's sample interval over ``substeps``):

* The linear part is discretised exactly (matrix exponential of the state matrix,
  ``x = (q, q')``), with a first-order hold on the input (``u`` and ``u'`` linear between
  samples) and on the nonlinear forces (``g = (f_e)`` linear over the step, between its
  values at the two ends): ``x1 = Phi x0 + P0 z0 + P1 z1``, ``z = (u, u', g)``. The
  matrices come from one exponential of an augmented matrix per design.
* The forces at the step's end are implicit: ``(delta, delta')`` at the end is an affine
  function of ``g1``, and ``g1 = f(delta, delta')`` is solved per element by a safeguarded
  Newton iteration (bisection inside a bracket where Newton leaves it, e.g. across the
  jump of the stop damper at contact), several elements by Gauss-Seidel sweeps. Stiff
  stops and a small friction velocity ``V`` therefore stay stable at a fixed step (the
  treatment of ``g`` is the trapezoidal rule: A-stable, second order).
* A step in which an element enters or leaves a stop, or its rate changes sign with
  friction, is recomputed as ``refine`` sub-steps (matrices for ``h / refine`` are made
  once per design), so that the instants of contact and of friction reversal are
  resolved to ``h / refine``.

**Accuracy** (second order in ``h``; measured, not a bound): against ``solve_ivp`` at
tight tolerances the head's a_w, VDV and peak suspension travel of the shipped suspension
seat on a class D road agree within about 1e-4 at ``h`` = 2 ms (a_w within 2e-5), less at
smaller steps (:func:`seatopt.bench.timedomain.accuracy_table`); without input, damping and friction
the total energy (kinetic, springs, stops' ``KS p^2 / 2``) stays within about 1e-3 at
``h`` = 1 ms over hundreds of stop contacts, four times closer at half the step, and to
rounding without stops (``tests/model/test_timedomain.py``).

**Start and warm-up.** Each design starts at rest relative to the frame: ``q(0)`` and
``q'(0)`` solve the linear static problem for the input's first sample (``K q = Kb u(0)``,
``K q' = Kb u'(0)``: a frame-referenced model then follows the frame rigidly, every
deflection and rate zero), and the nonlinear forces start at their values there. The first
``warmup`` seconds are simulated (and the channel filters run over them) but excluded from
the histories and aggregates. For a periodic synthesised input, pass its periodic
continuation as the warm-up (:func:`seatopt.comfort.records.with_warmup`).

**Determinism.** Designs are simulated one after the other, each by the same sequence of
floating-point operations whatever its batch (its matrices are computed from its own
parameter row, 2-D, with no reduction across designs; the kernel runs on one thread):
a design's histories are bit for bit the same alone or in any batch.

Channels (:class:`Channel`) are what is recorded per design: a model output's or a
combination's displacement ``R q + D u`` or absolute acceleration ``R q'' + D u''``, an
element's deflection or its rate, a nonlinear element's force; optionally filtered by
second-order sections (an ISO 2631-1 weighting: ``Weighting.sos(fs)``), and reduced on the
fly to RMS, VDV and extremes after the warm-up (no history kept unless asked).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.linalg
from numba import njit
from scipy.sparse.csgraph import connected_components

from seatopt.config.expr import parse_coefficient
from seatopt.errors import ModelError

if TYPE_CHECKING:
    from seatopt.model.core import Matrices, Model, NonlinearParts

QUANTITIES = {
    "displacement": "m",
    "velocity": "m/s",
    "acceleration": "m/s^2",
    "deflection": "m",
    "deflection_rate": "m/s",
    "force": "N",
}


@dataclass(frozen=True, eq=False)
class Channel:
    """One quantity recorded per design during a simulation.

    Parameters
    ----------
    name : str
        The channel's name (a key of the results).
    quantity : str
        ``displacement`` (``R q + D u``, [m] or [rad]), ``velocity`` (``R q' + D u'``,
        [m/s]) or ``acceleration`` (``R q'' + D u''``, absolute, [m/s^2]) of ``output`` or
        ``of``;
        ``deflection`` ([m]) or ``deflection_rate`` ([m/s]) of ``element`` (any element's
        ``delta``); ``force`` ([N]) of a nonlinear ``element`` (its stops and friction
        only, not its linear spring and damper).
    output : str, optional
        A model output (displacement, velocity, acceleration).
    of : mapping, optional
        Or a combination ``{coordinate: coefficient}`` of DOFs and inputs (coefficients
        numbers or parameter expressions), e.g. ``{"z2": 1, "z0": -1}``.
    element : str, optional
        An element (deflection, deflection_rate, force).
    sos : ndarray, shape (S, 6), optional
        Digital second-order sections (``scipy.signal`` layout) applied to the channel
        from the start of the simulation, e.g. ``WEIGHTINGS["Wk"].sos(fs)``.
    """

    name: str
    quantity: str
    output: str | None = None
    of: Mapping[str, float | str] | None = None
    element: str | None = None
    sos: np.ndarray | None = None

    @property
    def unit(self) -> str:
        """The channel's SI unit (of its quantity)."""
        return QUANTITIES[self.quantity]


@dataclass(frozen=True, eq=False)
class TimeResponse:
    """Results of :func:`simulate` for a batch of B designs.

    All aggregates are over the samples after the warm-up (``N`` of them), of the channel
    as recorded (after its filter, if any).

    Attributes
    ----------
    fs : float
        Sampling rate of the channels [Hz] (the input's).
    t : ndarray, shape (N,)
        Times of the kept samples [s], from the history's first sample.
    channels : tuple of str
    units : dict
        Channel -> SI unit.
    histories : dict or None
        Channel -> ndarray (B, N), when asked for.
    rms : dict
        Channel -> (B,) root mean square.
    vdv : dict
        Channel -> (B,) ``(sum x^4 / fs)^(1/4)`` (ISO 2631-1 VDV of a weighted
        acceleration, [m/s^1.75]).
    maximum, minimum : dict
        Channel -> (B,) largest and smallest value.
    admissible : ndarray, shape (B,), bool
        False where a design's parts are not admissible (its values are NaN).
    refined_steps : ndarray, shape (B,), int
        Steps recomputed as sub-steps (contact or friction reversal).
    unconverged : ndarray, shape (B,), int
        Steps whose force iteration reached its limit without converging (0 expected).
    """

    fs: float
    t: np.ndarray
    channels: tuple[str, ...]
    units: dict[str, str]
    histories: dict[str, np.ndarray] | None
    rms: dict[str, np.ndarray]
    vdv: dict[str, np.ndarray]
    maximum: dict[str, np.ndarray]
    minimum: dict[str, np.ndarray]
    admissible: np.ndarray
    refined_steps: np.ndarray
    unconverged: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)

    def peak(self, name: str) -> np.ndarray:
        """Largest ``|value|`` of channel ``name`` after the warm-up, shape (B,)."""
        return np.maximum(np.abs(self.maximum[name]), np.abs(self.minimum[name]))


def default_channels(model: Model, sos: np.ndarray | None = None) -> list[Channel]:
    """Return a channel of every model output's motion and every nonlinear element's.

    Every model output's displacement (``<output>.disp``) and absolute acceleration
    (``<output>.acc``, filtered by ``sos`` if given, e.g. ``WEIGHTINGS["Wk"].sos(fs)``),
    and every nonlinear element's deflection (``<element>.deflection``) and force
    (``<element>.force``).
    """
    out = []
    for o in model.outputs:
        out += [Channel(f"{o}.disp", "displacement", output=o),
                Channel(f"{o}.acc", "acceleration", output=o, sos=sos)]
    for e in model.nonlinear_elements:
        out += [Channel(f"{e}.deflection", "deflection", element=e),
                Channel(f"{e}.force", "force", element=e)]
    return out


# --------------------------------------------------------------------------- compiled kernel

MAX_ITERATIONS = 60  # per element and step; a smooth piece converges in 2-4
MAX_SWEEPS = 50  # Gauss-Seidel sweeps over the elements (one suffices for one element)
RTOL_FORCE = 1e-12  # relative tolerance of the force iteration


@njit(cache=True, error_model="numpy")
def _force(d, v, par, e):
    """Nonlinear force of element ``e`` and its partial derivatives (f, df/dd, df/dv)."""
    f = 0.0
    fd = 0.0
    fv = 0.0
    if par[e, 6] != 0.0:  # stops
        if d > par[e, 1]:
            f = par[e, 2] * (d - par[e, 1]) + par[e, 3] * v
            fd = par[e, 2]
            fv = par[e, 3]
        elif d < par[e, 0]:
            f = par[e, 2] * (d - par[e, 0]) + par[e, 3] * v
            fd = par[e, 2]
            fv = par[e, 3]
    if par[e, 7] != 0.0:  # friction
        th = math.tanh(v / par[e, 5])
        f += par[e, 4] * th
        fv += par[e, 4] * (1.0 - th * th) / par[e, 5]
    return f, fd, fv


@njit(cache=True, error_model="numpy")
def _region(d, v, par, e):
    """Contact state of element ``e``, times 3, plus the sign of its rate where it has friction.

    The contact state is -1 below its lower stop, 1 above the upper, else 0; a change of
    either calls for sub-steps.
    """
    r = 0
    if par[e, 6] != 0.0:
        if d > par[e, 1]:
            r = 1
        elif d < par[e, 0]:
            r = -1
    s = 0
    if par[e, 7] != 0.0 and par[e, 4] != 0.0:
        s = 1 if v > 0.0 else (-1 if v < 0.0 else 0)
    return 3 * r + s


@njit(cache=True, error_model="numpy")
def _solve_element(d0, v0, sd, sv, par, e, g, scale):
    """``g = f_e(d0 + sd g, v0 + sv g)`` for one element: safeguarded Newton.

    ``r(g) = g - f`` increases along ``g`` on each smooth piece (``sd, sv <= 0``: a
    force along ``delta`` reduces the deflection and its rate); where a Newton step
    leaves the bracket ``[lo, hi]`` of a sign change it is replaced by bisection, and a
    bracket narrowed to rounding (a jump of the stop damper with no root) ends it.
    Returns (g, force evaluations, converged).
    """
    lo = -np.inf
    hi = np.inf
    for it in range(MAX_ITERATIONS):
        f, fd, fv = _force(d0 + sd * g, v0 + sv * g, par, e)
        r = g - f
        if r == 0.0:
            return g, it + 1, True
        if r < 0.0:
            lo = g
        else:
            hi = g
        dr = 1.0 - fd * sd - fv * sv
        tol = RTOL_FORCE * (abs(g) + scale)
        if hi - lo <= tol:
            return 0.5 * (lo + hi), it + 1, True
        gn = g - r / dr if dr > 0.0 else g - r
        if not (lo < gn < hi):
            if lo > -np.inf and hi < np.inf:
                gn = 0.5 * (lo + hi)
            elif dr <= 0.0:
                gn = g - r
        if abs(gn - g) <= tol:
            return gn, it + 1, True
        g = gn
    return g, MAX_ITERATIONS, False


@njit(cache=True, error_model="numpy")
def _solve_forces(yp, S, par, scale, g, E):
    """Solve for the forces ``g`` (in: a guess, out: the solution) with ``y = yp + S g``, ``g = f(y)``.

    Returns (converged, force evaluations).
    """
    ok = True
    evals = 0
    for _sweep in range(MAX_SWEEPS):
        change = 0.0
        size = 0.0
        for e in range(E):
            d0 = yp[e]
            v0 = yp[E + e]
            for j in range(E):
                if j != e:
                    d0 += S[e, j] * g[j]
                    v0 += S[E + e, j] * g[j]
            ge, it, conv = _solve_element(d0, v0, S[e, e], S[E + e, e], par, e, g[e], scale[e])
            ok = ok and conv
            evals += it
            change = max(change, abs(ge - g[e]))
            size = max(size, abs(ge) + scale[e])
            g[e] = ge
        if E == 1 or change <= 1e-11 * size:
            return ok, evals
    return False, evals


@njit(cache=True, error_model="numpy", inline="always")
def _predict(x, g, wa, wb, phi_t, p0_t, p1_t, cy, dy, n2, m2, E, xp, yp):
    """Predict a step's end with the forces held at their start, in place.

    ``xp`` gets the state at the step's end under the start forces ``g`` (inputs ``wa``
    at the start, ``wb`` at the end), ``yp`` the deflections and rates ``(delta, delta')``
    from ``xp`` and ``wb``. The matrices come transposed (see :func:`_step`).
    """
    for i in range(n2):
        xp[i] = 0.0
    for j in range(n2):
        xj = x[j]
        for i in range(n2):
            xp[i] += phi_t[j, i] * xj
    for j in range(m2):
        a = wa[j]
        c = wb[j]
        for i in range(n2):
            xp[i] += p0_t[j, i] * a + p1_t[j, i] * c
    for e in range(E):
        ge = g[e]
        for i in range(n2):
            xp[i] += p0_t[m2 + e, i] * ge
    for r in range(2 * E):
        s = 0.0
        for j in range(n2):
            s += cy[r, j] * xp[j]
        for j in range(m2):
            s += dy[r, j] * wb[j]
        yp[r] = s


@njit(cache=True, error_model="numpy", inline="always")
def _correct(x, g, y, p1_t, S, n2, m2, E, xp, yp, gn, gd):
    """Add the step-end forces ``gn`` to the prediction ``xp, yp``, in place.

    ``x`` and ``y`` get the step's end; ``g`` the forces ``gn``, ``gd`` their change.
    """
    for i in range(n2):
        x[i] = xp[i]
    for e in range(E):
        ge = gn[e]
        for i in range(n2):
            x[i] += p1_t[m2 + e, i] * ge
    for r in range(2 * E):
        s = yp[r]
        for j in range(E):
            s += S[r, j] * gn[j]
        y[r] = s
    for e in range(E):
        gd[e] = gn[e] - g[e]
        g[e] = gn[e]


@njit(cache=True, error_model="numpy", inline="always")
def _step(x, g, y, wa, wb, phi_t, p0_t, p1_t, cy, dy, S, par, scale, n2, m2, E, xp, yp, gn, gd):
    """Take one step from ``x, g`` (state and forces at its start, inputs ``wa``), in place.

    The step ends at inputs ``wb``; ``y`` gets ``(delta, delta')`` at the end. The force
    iteration starts from ``g + gd`` (``gd``: the previous step's change, updated).
    The step's matrices come transposed (``phi_t[j, i] = Phi[i, j]``): the products are
    column by column, each entry summed in the same order (j ascending) as a row-wise
    product, with no reduction to serialise. Returns (converged, force evaluations).
    """
    _predict(x, g, wa, wb, phi_t, p0_t, p1_t, cy, dy, n2, m2, E, xp, yp)
    for e in range(E):
        gn[e] = g[e] + gd[e]
    ok = True
    evals = 0
    if E > 0:
        ok, evals = _solve_forces(yp, S, par, scale, gn, E)
    _correct(x, g, y, p1_t, S, n2, m2, E, xp, yp, gn, gd)
    return ok, evals


@njit(cache=True, error_model="numpy", inline="always")
def _start(b, x0, cy, dy, W, par, x, y, g, gd, zi, stats, n2, m2, E, Ch, s_max):
    """Start design ``b`` at rest on its static solution, in place.

    ``x`` its start state, ``y`` the deflections and rates, ``g`` the forces, ``gd`` zero;
    the filter states ``zi`` zero and the channel statistics ``stats[b]`` reset.
    """
    for i in range(n2):
        x[i] = x0[b, i]
    for r in range(2 * E):
        s = 0.0
        for j in range(n2):
            s += cy[r, j] * x[j]
        for j in range(m2):
            s += dy[r, j] * W[j, 0]
        y[r] = s
    for e in range(E):
        g[e], _, _ = _force(y[e], y[E + e], par, e)
        gd[e] = 0.0
    for c in range(Ch):
        for s_ in range(s_max):
            zi[c, s_, 0] = 0.0
            zi[c, s_, 1] = 0.0
        stats[b, c, 0] = 0.0
        stats[b, c, 1] = 0.0
        stats[b, c, 2] = -np.inf
        stats[b, c, 3] = np.inf


@njit(cache=True, error_model="numpy", inline="always")
def _record(b, k, x, g, W, ox, ow, og, sos, nsos, zi, nw, keep, hist, stats, n2, m3, E, Ch):
    """Record sample ``k`` of design ``b`` on every channel: filter, statistics, history.

    A channel's value is ``ox x + ow w + og g``, then its sections (direct form II
    transposed, as scipy's ``sosfilt``); after the warm-up (``k >= nw``) it enters
    ``stats[b]`` and, if ``keep``, ``hist[b]``.
    """
    for c in range(Ch):
        v = 0.0
        for j in range(n2):
            v += ox[c, j] * x[j]
        for j in range(m3):
            v += ow[c, j] * W[j, k]
        for j in range(E):
            v += og[c, j] * g[j]
        for s_ in range(nsos[c]):  # direct form II transposed, as scipy's sosfilt
            xn = sos[c, s_, 0] * v + zi[c, s_, 0]
            zi[c, s_, 0] = sos[c, s_, 1] * v - sos[c, s_, 4] * xn + zi[c, s_, 1]
            zi[c, s_, 1] = sos[c, s_, 2] * v - sos[c, s_, 5] * xn
            v = xn
        if k >= nw:
            v2 = v * v
            stats[b, c, 0] += v2
            stats[b, c, 1] += v2 * v2
            if v > stats[b, c, 2]:
                stats[b, c, 2] = v
            if v < stats[b, c, 3]:
                stats[b, c, 3] = v
            if keep:
                hist[b, c, k - nw] = v


@njit(cache=True, error_model="numpy", inline="always")
def _save(x, g, y, gd, xs, gs, ys, gds, n2, E):
    """Copy the state, forces, deflections and force change (to redo a step refined)."""
    for i in range(n2):
        xs[i] = x[i]
    for e in range(E):
        gs[e] = g[e]
    for r in range(2 * E):
        ys[r] = y[r]
    for e in range(E):
        gds[e] = gd[e]


@njit(cache=True, error_model="numpy", inline="always")
def _region_changed(ys, y, par, E):
    """Whether any element's contact state (:func:`_region`) differs between ``ys`` and ``y``."""
    change = False
    for e in range(E):
        if _region(ys[e], ys[E + e], par, e) != _region(y[e], y[E + e], par, e):
            change = True
    return change


@njit(cache=True, error_model="numpy", inline="always")
def _refined(x, g, y, wa, wb, xs, gs, gds, phi_r, p0_r, p1_r, cy, dy, s_r, par, scale, refine,
             n2, m2, E, xp, yp, gn, gd, ra, rb):
    """Redo a step from its saved start ``xs, gs, gds`` in ``refine`` sub-steps, in place.

    Returns (every sub-step converged, force evaluations).
    """
    for i in range(n2):
        x[i] = xs[i]
    for e in range(E):
        g[e] = gs[e]
        gd[e] = gds[e] / refine
    ok = True
    evals = 0
    for q in range(refine):
        for j in range(m2):
            ra[j] = wa[j] + (wb[j] - wa[j]) * (q / refine)
            rb[j] = wa[j] + (wb[j] - wa[j]) * ((q + 1) / refine)
        okq, ev = _step(x, g, y, ra, rb, phi_r, p0_r, p1_r, cy, dy, s_r, par, scale,
                        n2, m2, E, xp, yp, gn, gd)
        ok = ok and okq
        evals += ev
    return ok, evals


@njit(cache=True, error_model="numpy")
def simulate_kernel(W, x0, phi, P0, P1, phi_r, p0_r, p1_r, Cy, Dy, S, Sr, par, scale, Ox, Ow, Og,
                    sos, nsos, valid, substeps, refine, nw, keep, hist, stats, counts):
    """Simulate every design of a batch, one after the other (see the module docstring).

    ``W`` (3m, N): input samples ``(u, u', u'')``; per design ``b``: ``x0[b]`` start state,
    ``phi, P0, P1`` one step's matrices, transposed (``P*`` on ``z = (u, u', g)``),
    ``phi_r, p0_r, p1_r, Sr`` those of a refined sub-step, ``Cy, Dy`` the nonlinear
    deflections and rates from ``x`` and ``(u, u')``, ``S`` their dependence on the step-end
    forces, ``par`` (E, 8) element values (lower, upper, KS, CS, F, V, has stops, has
    friction), ``scale`` (E,) force scales, ``Ox, Ow, Og`` channel rows on ``x``,
    ``(u, u', u'')``, ``g``; ``sos`` (Ch, S, 6) filters with ``nsos`` sections each. Fills
    ``hist`` (B, Ch, N - nw) if ``keep``; ``stats`` (B, Ch, 4): sum x^2, sum x^4, max, min
    after the warm-up; ``counts`` (B, 3): refined steps, unconverged steps, force
    evaluations.
    """
    B = x0.shape[0]
    n2 = x0.shape[1]
    m3, N = W.shape
    m = m3 // 3
    m2 = 2 * m
    E = par.shape[1]
    Ch = Ox.shape[1]
    s_max = sos.shape[1]
    x = np.empty(n2)
    xs = np.empty(n2)
    xp = np.empty(n2)
    g = np.empty(E)
    gs = np.empty(E)
    gds = np.empty(E)
    gn = np.empty(E)
    gd = np.empty(E)
    y = np.empty(2 * E)
    ys = np.empty(2 * E)
    yp = np.empty(2 * E)
    wa = np.empty(m2)
    wb = np.empty(m2)
    ra = np.empty(m2)
    rb = np.empty(m2)
    zi = np.empty((Ch, s_max, 2))
    for b in range(B):
        if not valid[b]:
            stats[b] = np.nan
            if keep:
                hist[b] = np.nan
            continue
        _start(b, x0, Cy[b], Dy[b], W, par[b], x, y, g, gd, zi, stats, n2, m2, E, Ch, s_max)
        refined = 0
        failed = 0
        evals = 0
        for k in range(N):
            _record(b, k, x, g, W, Ox[b], Ow[b], Og[b], sos, nsos, zi, nw, keep, hist, stats,
                    n2, m3, E, Ch)
            if k == N - 1:
                break
            # advance to sample k + 1 in `substeps` steps
            for sub in range(substeps):
                ta = sub / substeps
                tb = (sub + 1) / substeps
                for j in range(m2):
                    wa[j] = W[j, k] + (W[j, k + 1] - W[j, k]) * ta
                    wb[j] = W[j, k] + (W[j, k + 1] - W[j, k]) * tb
                _save(x, g, y, gd, xs, gs, ys, gds, n2, E)
                ok, ev = _step(x, g, y, wa, wb, phi[b], P0[b], P1[b], Cy[b], Dy[b], S[b], par[b],
                               scale[b], n2, m2, E, xp, yp, gn, gd)
                evals += ev
                if _region_changed(ys, y, par[b], E) and refine > 1:
                    refined += 1
                    ok, ev = _refined(x, g, y, wa, wb, xs, gs, gds, phi_r[b], p0_r[b], p1_r[b],
                                      Cy[b], Dy[b], Sr[b], par[b], scale[b], refine, n2, m2, E,
                                      xp, yp, gn, gd, ra, rb)
                    evals += ev
                if not ok:
                    failed += 1
        counts[b, 0] = refined
        counts[b, 1] = failed
        counts[b, 2] = evals


# --------------------------------------------------------------------------- preparation

def discretise(F: np.ndarray, Bz: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact discretisation of ``x' = F x + Bz z`` with ``z`` linear over a step ``h`` [s].

    Returns ``Phi, P0, P1`` with ``x(h) = Phi x(0) + P0 z(0) + P1 z(h)``: ``Phi = e^{F h}``,
    ``P1 = int_0^h e^{F (h - s)} (s / h) ds Bz``, ``P0 = int_0^h e^{F s} ds Bz - P1`` (one
    exponential of the augmented matrix ``[[F h, Bz h, 0], [0, 0, I], [0, 0, 0]]``).
    """
    n, p = Bz.shape
    A = np.zeros((n + 2 * p, n + 2 * p))
    A[:n, :n] = F * h
    A[:n, n:n + p] = Bz * h
    A[n:n + p, n + p:] = np.eye(p)
    X = scipy.linalg.expm(A)
    phi = np.ascontiguousarray(X[:n, :n])
    G0 = X[:n, n:n + p]
    G1 = X[:n, n + p:]
    return phi, np.ascontiguousarray(G0 - G1), np.ascontiguousarray(G1)


def _combination_rows(model: Model, comb: Mapping[str, Any], P: np.ndarray, what: str
                      ) -> tuple[np.ndarray, np.ndarray]:
    """DOF and input coefficients (B, n), (B, m) of a combination, per design."""
    B = P.shape[0]
    rq, ru = np.zeros((B, len(model.dofs))), np.zeros((B, len(model.inputs)))
    for q, a in comb.items():
        try:
            mono = parse_coefficient(a)
        except ValueError as exc:
            raise ModelError(f"{what}: {exc}", field=str(q)) from None
        unknown = mono.names() - set(model.param_index)
        if unknown:
            raise ModelError(f"{what}: unknown parameter(s) {sorted(unknown)}", field=str(q))
        # a monomial or an expression (e.g. "l1 + l2*sin(b)"), per design
        val = mono.evaluate({k: P[:, model.param_index[k]] for k in mono.names()}, B)
        if q in model.dofs:
            rq[:, model.dofs.index(q)] += val
        elif q in model.inputs:
            ru[:, model.inputs.index(q)] += val
        else:
            raise ModelError(f"{what}: {q!r} is neither a DOF nor an input of model "
                             f"{model.name!r}", expected=", ".join(model.dofs + model.inputs))
    return rq, ru


def _channel_rows(model: Model, ch: Channel, P: np.ndarray, mats: Matrices
                  ) -> tuple[str, np.ndarray, np.ndarray, int, np.ndarray]:
    """Return a channel's rows: its kind, DOF rows (B, n), input rows (B, m), element.

    The element index is -1 if none; last, the DOFs the channel can look at whatever the
    values, (n,) bool.
    """
    what = f"channel {ch.name!r}"
    if ch.quantity not in QUANTITIES:
        raise ModelError(f"{what}: unknown quantity {ch.quantity!r}", expected=", ".join(QUANTITIES))
    if ch.quantity in ("displacement", "velocity", "acceleration"):
        if (ch.output is None) == (ch.of is None) or ch.element is not None:
            raise ModelError(f"{what}: a {ch.quantity} needs exactly one of output and of")
        if ch.output is not None:
            if ch.output not in model.outputs:
                raise ModelError(f"{what}: model {model.name!r} has no output {ch.output!r}",
                                 expected=", ".join(model.outputs))
            o = model.outputs.index(ch.output)
            return (ch.quantity, mats.R[:, o, :].copy(), mats.D[:, o, :].copy(), -1,
                    model.structure["R"][o].copy())
        assert ch.of is not None  # exactly one of output and of, checked above
        rq, ru = _combination_rows(model, ch.of, P, what)
        return ch.quantity, rq, ru, -1, np.isin(model.dofs, list(ch.of))
    if ch.element is None or ch.output is not None or ch.of is not None:
        raise ModelError(f"{what}: a {ch.quantity} needs an element (and no output or of)")
    if ch.element not in model.spec.elements:
        raise ModelError(f"{what}: model {model.name!r} has no element {ch.element!r}",
                         expected=", ".join(model.spec.elements))
    e = model.nonlinear_elements.index(ch.element) if ch.element in model.nonlinear_elements else -1
    if ch.quantity == "force" and e < 0:
        raise ModelError(f"{what}: element {ch.element!r} has no stops or friction",
                         expected=", ".join(model.nonlinear_elements) or "(none in this model)")
    delta = model.spec.elements[ch.element].delta
    rq, ru = _combination_rows(model, delta, P, what)
    return ch.quantity, rq, ru, e, np.isin(model.dofs, list(delta))


def _selected_dofs(model: Model, used: list[np.ndarray]) -> np.ndarray:
    """Return the DOFs of the uncoupled blocks that any channel looks at, sorted.

    The blocks are coupled through M, C, K and the nonlinear deflections, by structure:
    whatever the parameter values, so a design's system does not depend on its batch.
    ``used``: per channel, (n,) bool.
    """
    pattern = model.coupling.copy()
    for on in model.nonlinear_structure:
        pattern |= on[:, None] & on[None, :]
    _, labels = connected_components(pattern | pattern.T, directed=False)
    seen = np.any(used, axis=0)  # what some channel looks at
    return np.flatnonzero(np.isin(labels, np.unique(labels[seen])))


def simulate(model: Model, P: np.ndarray | None, inputs: Mapping[str, Any], fs: float,
             channels: Sequence[Channel], *, warmup: float = 0.0, substeps: int = 1,
             refine: int = 8, histories: bool = False, check: bool = True) -> TimeResponse:
    """Simulate a batch of designs under one input history.

    Parameters
    ----------
    model : Model
    P : ndarray, shape (B, P), optional
        Parameter rows (:meth:`Model.params`; occupants are more rows); nominal if None.
    inputs : mapping
        ``{input name: history}``, each with arrays ``disp`` [m], ``vel`` [m/s], ``acc``
        [m/s^2] of one length N sampled at ``fs`` (e.g.
        :class:`seatopt.comfort.history.InputHistory`); inputs not given are still. The
        warm-up is the start of these arrays.
    fs : float
        Sampling rate of the histories [Hz].
    channels : sequence of Channel
        What to record (at least one).
    warmup : float
        Simulated and discarded time at the start [s] (a whole number of samples).
    substeps : int
        Integration steps per input sample (``h = 1 / (fs * substeps)``), the input
        linear in between.
    refine : int
        Sub-steps of a step with a contact change or friction reversal (1: none).
    histories : bool
        Keep every channel's history (B, N - warm-up samples); the aggregates are always
        computed.
    check : bool
        Raise a ModelError on a non-physical design (the default, for a user's designs).
        Without it (the optimiser's path) such a design gets NaN results and
        ``admissible`` False.

    Returns
    -------
    TimeResponse

    Raises
    ------
    ModelError
        A bad channel, input or history, a non-physical design (with ``check``).
    """
    if not channels:
        raise ModelError("simulate: no channels to record", expected="at least one Channel")
    names = [c.name for c in channels]
    if len(set(names)) != len(names):
        raise ModelError("simulate: channel names must be distinct", found=", ".join(names))
    if not (isinstance(substeps, int) and substeps >= 1 and isinstance(refine, int) and refine >= 1):
        raise ModelError("simulate: substeps and refine must be whole numbers >= 1",
                         found=f"substeps {substeps!r}, refine {refine!r}")
    if not (math.isfinite(fs) and fs > 0):
        raise ModelError("simulate: the sampling rate must be a finite number > 0 Hz", found=repr(fs))
    cols, N = _input_columns(model, inputs)
    nw = int(round(warmup * fs))
    if not (warmup >= 0 and abs(nw - warmup * fs) <= 1e-6 * max(1.0, warmup * fs)):
        raise ModelError("simulate: the warm-up must be a whole number of samples >= 0",
                         found=f"{warmup} s at {fs} Hz")
    if N - nw < 2:
        raise ModelError("simulate: the history is too short for the warm-up",
                         expected=f"more than {nw + 1} samples", found=f"{N} samples")

    rows, mats = model.rows_and_matrices(P, check=check)
    B = rows.shape[0]
    nl = model.nonlinear_parts(rows, check=check)
    assert mats.flat is not None  # _assemble always sets it
    valid = nl.admissible & np.isfinite(mats.flat).all(axis=1)
    specs = [_channel_rows(model, c, rows, mats) for c in channels]
    dofs = _selected_dofs(model, [s[4] for s in specs])
    n = dofs.size
    elements = np.flatnonzero(model.nonlinear_structure[:, dofs].any(axis=1))
    E = elements.size
    given = [u for u in model.inputs if u in inputs]
    inp = np.array([model.inputs.index(u) for u in given], int)
    m = inp.size
    W = np.zeros((3 * m, N))
    for j, u in enumerate(given):
        W[j], W[m + j], W[2 * m + j] = cols[f"{u}.disp"], cols[f"{u}.vel"], cols[f"{u}.acc"]

    n2, p = 2 * n, 2 * m + E
    h = 1.0 / (fs * substeps)
    Ch = len(channels)
    arrays = {k: np.zeros((B, *shape)) for k, shape in {
        "x0": (n2,), "Phi": (n2, n2), "P0": (p, n2), "P1": (p, n2), "Phr": (n2, n2),
        "P0r": (p, n2), "P1r": (p, n2), "Cy": (2 * E, n2), "Dy": (2 * E, 2 * m),
        "S": (2 * E, E), "Sr": (2 * E, E), "par": (E, 8), "scale": (E,),
        "Ox": (Ch, n2), "Ow": (Ch, 3 * m), "Og": (Ch, E)}.items()}
    sel = np.ix_(dofs, dofs)
    from threadpoolctl import threadpool_limits

    # One BLAS thread: these are small matrices (a thread pool only costs time here, 100x
    # on a loaded machine) and a design's numbers must not depend on the machine's load.
    with threadpool_limits(limits=1):
        for b in range(B):
            if valid[b]:
                valid[b] = _prepare_design(b, mats, nl, specs, dofs, sel, inp, elements, h,
                                           refine, W, arrays)
    sos, nsos = _filters(channels)
    keep = np.zeros((B, Ch, N - nw)) if histories else np.zeros((0, 0, 0))
    stats = np.zeros((B, Ch, 4))
    counts = np.zeros((B, 3), np.int64)
    a = arrays
    simulate_kernel(W, a["x0"], a["Phi"], a["P0"], a["P1"], a["Phr"], a["P0r"], a["P1r"],
                    a["Cy"], a["Dy"], a["S"], a["Sr"], a["par"], a["scale"], a["Ox"], a["Ow"],
                    a["Og"], sos, nsos, valid, substeps, refine, nw, histories, keep, stats, counts)
    if check and not valid.all():
        b = int(np.flatnonzero(~valid)[0])
        raise ModelError(f"design {b} cannot be simulated: its linear static problem is singular "
                         "or its matrices are not finite", file=model.source)
    Nk = N - nw
    with np.errstate(invalid="ignore"):
        rms = np.sqrt(stats[..., 0] / Nk)
        vdv = (stats[..., 1] / fs) ** 0.25
    res = {k: {c: v[:, i] for i, c in enumerate(names)} for k, v in (
        ("rms", rms), ("vdv", vdv), ("maximum", stats[..., 2]), ("minimum", stats[..., 3]))}
    hist = {c: keep[:, i] for i, c in enumerate(names)} if histories else None
    return TimeResponse(
        fs, (nw + np.arange(Nk)) / fs, tuple(names), {c.name: c.unit for c in channels}, hist,
        res["rms"], res["vdv"], res["maximum"], res["minimum"], valid, counts[:, 0].copy(),
        counts[:, 1].copy(),
        {"dofs": [model.dofs[i] for i in dofs], "inputs": given,
         "elements": [model.nonlinear_elements[e] for e in elements], "step_s": h,
         "refine": refine, "warmup_samples": nw, "force_evaluations": counts[:, 2].copy()})


def _input_columns(model: Model, inputs: Mapping[str, Any]) -> tuple[dict[str, np.ndarray], int]:
    """Return the checked input histories, ``{"<input>.<disp|vel|acc>": (N,)}``, and N.

    Raises
    ------
    ModelError
        An input the model lacks, none, a part not a 1-D array of finite numbers, or
        histories of different lengths.
    """
    unknown = [u for u in inputs if u not in model.inputs]
    if unknown:
        raise ModelError(f"simulate: model {model.name!r} has no input(s) {unknown}",
                         expected=", ".join(model.inputs))
    if not inputs:
        raise ModelError("simulate: no input history", expected=f"one of {', '.join(model.inputs)}")
    cols: dict[str, np.ndarray] = {}
    for u, h in inputs.items():
        for part in ("disp", "vel", "acc"):
            a = np.asarray(getattr(h, part), float)
            if a.ndim != 1 or not np.isfinite(a).all():
                raise ModelError(f"simulate: input {u!r} {part} must be a 1-D array of finite "
                                 "numbers", found=f"shape {a.shape}")
            cols[f"{u}.{part}"] = a
    sizes = {a.size for a in cols.values()}
    if len(sizes) != 1:
        raise ModelError("simulate: every input history must have one length",
                         found=str(sorted(sizes)))
    return cols, sizes.pop()


def _filters(channels: Sequence[Channel]) -> tuple[np.ndarray, np.ndarray]:
    """Second-order sections of every channel, padded: (Ch, S, 6) and counts (Ch,)."""
    secs = []
    for c in channels:
        if c.sos is None:
            secs.append(np.zeros((0, 6)))
            continue
        s = np.asarray(c.sos, float)
        if s.ndim != 2 or s.shape[1] != 6 or not np.isfinite(s).all() or (s[:, 3] != 1).any():
            raise ModelError(f"channel {c.name!r}: sos must be (S, 6) finite second-order "
                             "sections with a0 = 1", found=f"shape {s.shape}")
        secs.append(s)
    S = max([s.shape[0] for s in secs] + [1])
    out = np.zeros((len(channels), S, 6))
    for i, s in enumerate(secs):
        out[i, :s.shape[0]] = s
    return out, np.array([s.shape[0] for s in secs], np.int64)


def _prepare_design(b: int, mats: Matrices, nl: NonlinearParts,
                    specs: list[tuple[str, np.ndarray, np.ndarray, int, np.ndarray]],
                    dofs: np.ndarray, sel: tuple[np.ndarray, ...], inp: np.ndarray,
                    elements: np.ndarray, h: float, refine: int, W: np.ndarray,
                    arrays: dict[str, np.ndarray]) -> bool:
    """Fill design ``b``'s matrices in ``arrays`` from its own 2-D matrices only.

    So they do not depend on the batch. Returns False if its static problem is singular.
    """
    n, m, E = dofs.size, inp.size, elements.size
    M, C, K = (np.ascontiguousarray(x[b][sel]) for x in (mats.M, mats.C, mats.K))
    Kb, Cb = (np.ascontiguousarray(x[b][np.ix_(dofs, inp)]) for x in (mats.Kb, mats.Cb))
    A = np.ascontiguousarray(nl.dof_rows[b][np.ix_(elements, dofs)])  # (E, n)
    Bn = np.ascontiguousarray(nl.input_rows[b][np.ix_(elements, inp)])  # (E, m)
    try:
        L = np.linalg.cholesky(M)
        m_inv = scipy.linalg.cho_solve((L, True), np.eye(n))
        q0 = np.linalg.solve(K, Kb @ W[:m, 0]) if m else np.zeros(n)
        v0 = np.linalg.solve(K, Kb @ W[m:2 * m, 0]) if m else np.zeros(n)
    except np.linalg.LinAlgError:
        return False
    if not (np.isfinite(q0).all() and np.isfinite(v0).all()):
        return False
    Z = np.zeros
    F = np.block([[Z((n, n)), np.eye(n)], [-m_inv @ K, -m_inv @ C]])
    Bz = np.block([[Z((n, 2 * m + E))], [m_inv @ Kb, m_inv @ Cb, -m_inv @ A.T]])
    a = arrays
    a["x0"][b] = np.concatenate([q0, v0])
    Cy = np.block([[A, Z((E, n))], [Z((E, n)), A]])
    Dy = np.block([[Bn, Z((E, m))], [Z((E, m)), Bn]])
    a["Cy"][b], a["Dy"][b] = Cy, Dy
    for suffix, step in (("", h), ("r", h / refine)):
        phi, P0, P1 = discretise(F, Bz, step)
        a["Phi" if not suffix else "Phr"][b] = phi.T  # transposed: see _step
        a["P0" + suffix][b], a["P1" + suffix][b] = P0.T, P1.T
        a["S" + suffix][b] = Cy @ P1[:, 2 * m:]
    vals = nl.values[b][elements]  # (E, 6)
    has = np.stack([nl.has_stops[elements], nl.has_friction[elements]], axis=-1).astype(float)
    a["par"][b] = np.concatenate([vals, has], axis=-1)
    a["scale"][b] = (np.where(has[:, 0] > 0, np.abs(vals[:, 2] * (vals[:, 1] - vals[:, 0])), 0.0)
                     + np.where(has[:, 1] > 0, np.abs(vals[:, 4]), 0.0))
    acc_x = np.hstack([-m_inv @ K, -m_inv @ C])  # q'' from x, (u, u'), g
    acc_w = np.hstack([m_inv @ Kb, m_inv @ Cb])
    acc_g = -m_inv @ A.T
    for c, (kind, rq, ru, e, _) in enumerate(specs):
        r, s = rq[b, dofs], ru[b, inp]
        Ox, Ow, Og = a["Ox"][b, c], a["Ow"][b, c], a["Og"][b, c]
        if kind in ("displacement", "deflection"):
            Ox[:n], Ow[:m] = r, s
        elif kind in ("velocity", "deflection_rate"):
            Ox[n:], Ow[m:2 * m] = r, s
        elif kind == "acceleration":
            Ox[:] = r @ acc_x
            Ow[:2 * m] = r @ acc_w
            Ow[2 * m:] = s
            Og[:] = r @ acc_g
        else:  # force
            Og[int(np.flatnonzero(elements == e)[0])] = 1.0
    return True
