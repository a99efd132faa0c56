"""The fast path's last tier: points whose elimination bound exceeds rtol are solved again
in double-double arithmetic, so that no design leaves the fast path for a bound that its
true error does not reach.

Everything is checked against exact rational arithmetic (Python's ``fractions``): the
error-free transformations and double-double operations against their exact values, and
the response at a point against ``H = r Z^-1 f`` solved exactly in Gaussian rationals,
independent of the compiled code and of LAPACK.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from helpers import band_magnitudes

from seatopt import load_model
from seatopt.model import kernels, response

U2 = Fraction(1, 2**106)  # u^2, u = 2^-53 the unit roundoff of double precision
RTOL = 1e-10


# ------------------------------------------------------------------ exact references
def _exact_response(M, C, K, fk, fc, r, w):
    """``H = r (K - w^2 M + j w C)^-1 (fk + j w fc)`` in exact Gaussian rationals, one
    design at ``w`` [rad/s] (a double, taken exactly): a list of ``(Re, Im)`` per output."""
    n = K.shape[0]
    wf = Fraction(float(w))
    y = wf * wf
    A = [[(Fraction(float(K[i, j])) - y * Fraction(float(M[i, j])), wf * Fraction(float(C[i, j])))
          for j in range(n)] + [(Fraction(float(fk[i])), wf * Fraction(float(fc[i])))]
         for i in range(n)]
    for k in range(n):  # Gauss-Jordan; exact arithmetic needs no pivoting but a non-zero
        p = next(i for i in range(k, n) if A[i][k] != (0, 0))
        A[k], A[p] = A[p], A[k]
        pr, pi = A[k][k]
        m2 = pr * pr + pi * pi
        inv = (pr / m2, -pi / m2)
        A[k] = [(a * inv[0] - b * inv[1], a * inv[1] + b * inv[0]) for a, b in A[k]]
        for i in range(n):
            if i != k and A[i][k] != (0, 0):
                lr, li = A[i][k]
                A[i] = [(a - (lr * c - li * d), b - (lr * d + li * c))
                        for (a, b), (c, d) in zip(A[i], A[k], strict=True)]
    x = [row[n] for row in A]
    return [(sum(Fraction(float(r[o, j])) * x[j][0] for j in range(n)),
             sum(Fraction(float(r[o, j])) * x[j][1] for j in range(n))) for o in range(r.shape[0])]


def _rel(value: tuple, exact: tuple) -> float:
    """Relative error of a complex value (as a pair of Fractions or floats) against an
    exact pair."""
    dr, di = Fraction(value[0]) - exact[0], Fraction(value[1]) - exact[1]
    return float((dr * dr + di * di) / (exact[0] ** 2 + exact[1] ** 2)) ** 0.5


# ------------------------------------------------------------------ arithmetic
def _doubles(rng, n):
    """Doubles of random sign over 40 orders of magnitude."""
    return rng.choice([-1.0, 1.0], n) * 10 ** rng.uniform(-20, 20, n)


def test_two_sum_and_two_prod_are_error_free():
    rng = np.random.default_rng(0)
    a, b = _doubles(rng, 3000), _doubles(rng, 3000)
    b[:1000] = -a[:1000] * (1 + rng.uniform(-1e-12, 1e-12, 1000))  # heavy cancellation
    for x, y in zip(a, b, strict=True):
        s, e = kernels._two_sum(x, y)
        assert Fraction(s) + Fraction(e) == Fraction(x) + Fraction(y)
        p, e = kernels._two_prod(x, y)
        assert Fraction(p) + Fraction(e) == Fraction(x) * Fraction(y)


def _dd(rng, n):
    """Random normalised double-doubles ``(hi, lo)``."""
    hi = _doubles(rng, n)
    lo = hi * rng.uniform(-1, 1, n) * 2.0**-53
    return [kernels._fast_two_sum(h, lo_) for h, lo_ in zip(hi, lo, strict=True)]


@pytest.mark.parametrize("op, bound", [("add", 3), ("mul", 5), ("div", 10)])
def test_double_double_operations_within_their_published_bounds(op, bound):
    """Accurate addition <= 3 u^2 even under cancellation, product <= 5 u^2, quotient
    <= 10 u^2 (Joldes, Muller and Popescu 2017), all well inside the 32 u^2 per operation
    the running error analysis assumes (:data:`kernels.DD_EPS`)."""
    rng = np.random.default_rng(1)
    xs, ys = _dd(rng, 2000), _dd(rng, 2000)
    if op == "add":  # half of the sums cancel to about 1e-20 of their terms
        ys[:1000] = [(-h * (1 + 1e-20 * rng.uniform(-1, 1)), -lo_) for h, lo_ in xs[:1000]]
    fn = {"add": kernels._dd_add, "mul": kernels._dd_mul, "div": kernels._dd_div}[op]
    worst = Fraction(0)
    for (ah, al), (bh, bl) in zip(xs, ys, strict=True):
        a, b = Fraction(ah) + Fraction(al), Fraction(bh) + Fraction(bl)
        exact = {"add": a + b, "mul": a * b, "div": a / b if b else None}[op]
        if not exact:
            continue
        h, lo_ = fn(ah, al, bh, bl)
        assert abs(lo_) <= np.spacing(abs(h))  # normalised
        worst = max(worst, abs((Fraction(h) + Fraction(lo_) - exact) / exact))
    assert worst <= bound * U2
    assert Fraction(kernels.DD_EPS) == 32 * U2  # DD_EPS = 8 eps^2 = 32 u^2


# ------------------------------------------------------------------ the response
# A design the GA visited in headrest10 Eq. 7 (seeds 1-2): soft, lightly damped vertical
# seat springs. On the optimiser's 4-8 Hz grid, the elimination's own estimate exceeds
# rtol at a few points next to a resonance (before double-double, the whole design fell
# back to the per-point elimination, and those points to LAPACK).
_SEAT = {"k1v": 26226.0, "c1v": 14.0, "k2v": 17038.0, "c2v": 22.0, "k4v": 3894.0,
         "c4v": 36.0, "k5v": 2028.0, "c5v": 271.0}
_BAND = 2 * np.pi * (np.arange(1601) * 0.0025 + 4.0)


def _stack(P):
    model = load_model("headrest10")
    (stack,) = model._fast_stacks((model.outputs.index("sth"),))
    vals = model._stack_entries(stack, model._assemble(P))
    return model, stack.layout, np.ascontiguousarray(vals)


def _hard_points(vals, layout, omega):
    """Per-point elimination of design 0 at ``omega``: the points whose double estimate
    exceeds rtol, and the double values and estimates there."""
    w = np.abs(omega)
    B, o = vals.shape[1], layout.o
    Hr, Hi, bpt = np.empty((B, o, w.size)), np.empty((B, o, w.size)), np.empty((B, w.size))
    dd = np.zeros(B, np.int64)
    kernels.elimination_kernel(vals[0], vals[1], vals[2], w * w, w, *layout.sched, False,
                               np.inf, Hr, Hi, bpt, dd)  # rtol = inf: double only
    assert not dd.any()
    (idx,) = np.nonzero(bpt[0] > RTOL)
    return idx, Hr[0][:, idx].T, Hi[0][:, idx].T, bpt[0, idx]  # (points, outputs)


def test_double_double_elimination_is_exact_where_the_double_estimate_fails():
    model = load_model("headrest10")
    P = model.params(_SEAT)
    _, layout, vals = _stack(P)
    idx, Hr, Hi, est = _hard_points(vals, layout, _BAND)
    assert idx.size >= 2  # the case this is about occurs
    dense = [d[0] for d in layout.dense(vals)]
    n_e = vals.shape[2]
    for n, t in enumerate(idx):
        exact = _exact_response(*dense, _BAND[t])
        work = [np.zeros(n_e) for _ in range(5)]
        hr, hi, rel = np.zeros(layout.o), np.zeros(layout.o), np.zeros(layout.o)
        kernels._eliminate_dd(vals[0, 0], vals[1, 0], vals[2, 0], _BAND[t], *layout.sched[:6],
                              layout.sched[7], *work, hr, hi, rel)
        for j in range(layout.o):
            c = layout.sched[7][j]
            unrounded = (-(Fraction(work[0][c]) + Fraction(work[1][c])),
                         -(Fraction(work[2][c]) + Fraction(work[3][c])))
            dd_err = _rel(unrounded, exact[j])
            assert dd_err <= 4 * kernels.DD_EPS * rel[j]  # within its own estimate
            assert dd_err < 1e-24
            assert _rel((hr[j], hi[j]), exact[j]) <= 2.0**-52  # rounded to double
            # the double elimination's true error: inside its estimate, and far below it
            # (the estimate is what sent the point here; its error never exceeded rtol)
            err = _rel((Hr[n, j], Hi[n, j]), exact[j])
            assert err <= est[n]
            assert err < RTOL


@pytest.mark.parametrize("interpolate", [None, False])
def test_no_design_falls_back_for_its_bound_alone(interpolate):
    """On the interpolating kernel (default) and the per-point elimination kernel, the
    hard points are solved in double-double, the design stays on the fast path, and the
    values there are the exact response rounded."""
    model = load_model("headrest10")
    rng = np.random.default_rng(4)
    base = model.params(_SEAT)
    others = base * 10 ** rng.uniform(-0.5, 0.5, (3, base.size))
    P = np.vstack([others[:1], base, others[1:]])  # the hard design inside a batch
    _, layout, vals = _stack(P)
    idx, _, _, _ = _hard_points(vals[:, 1:2], layout, _BAND)
    counts = response.EvaluatorCounts()
    H, bound = response.entries_response(vals, layout, _BAND, RTOL, magnitude=False,
                                         interpolate=interpolate, counts=counts)
    stats = counts.as_dict()
    assert stats["point_dd"] >= idx.size > 0
    assert stats["point_fallback"] == 0
    assert np.all(bound <= RTOL)  # no design leaves
    dense = [d[1] for d in layout.dense(vals)]
    for t in idx:
        for j, (er, ei) in enumerate(_exact_response(*dense, _BAND[t])):
            assert _rel((H[1, j, t].real, H[1, j, t].imag), (er, ei)) <= 2.0**-52
    # the hard design's bits do not depend on its batch
    alone, _ = response.entries_response(np.ascontiguousarray(vals[:, 1:2]), layout, _BAND,
                                         RTOL, magnitude=False, interpolate=interpolate)
    assert np.array_equal(alone[0].view(np.uint64), H[1].view(np.uint64))


def test_the_optimiser_path_reports_points_in_double_double_and_no_fallback():
    model = load_model("headrest10")
    P = model.params(_SEAT)
    f = _BAND / (2 * np.pi)
    counts = response.EvaluatorCounts()
    fast = band_magnitudes(model, {"sth": f}, P, counts=counts)["sth"]
    stats = counts.as_dict()
    assert stats["point_dd"] > 0 and stats["fallback"] == 0
    ref = np.abs(model.frequency_response(f, P, outputs=["sth"], method="direct").response[:, 0])
    assert np.max(np.abs(fast - ref) / ref) < 1e-9


def test_a_forty_dof_block_is_exact_where_its_elimination_estimate_fails():
    """chain40 (benchmarks/, 40 DOFs per block: the per-point elimination everywhere): 4%
    of the bench grid's points go to double-double. At the worst of them the fast result
    is the exact response rounded (the direct solve is off by about 1e-11 there)."""
    from seatopt.bench.frequency import _model, random_designs

    model = _model("chain40")
    P = random_designs(model, 50, 0)[27:28]
    f = np.linspace(0.5, 20.0, 400)[31:32]
    counts = response.EvaluatorCounts()
    fast = model._frf(f, P, counts=counts)[0, 0, 0]
    stats = counts.as_dict()
    assert stats["point_dd"] == 1 and stats["fallback"] == 0
    (stack,) = model._fast_stacks((0,))
    vals = np.ascontiguousarray(model._stack_entries(stack, model._assemble(P)))
    (exact,) = _exact_response(*[d[0] for d in stack.layout.dense(vals)], 2 * np.pi * f[0])
    assert _rel((fast.real, fast.imag), exact) <= 2.0**-52
