"""Compiled (numba) kernels of the fast frequency response (see :mod:`seatopt.model.response`).

Two kernels, both one design at a time (a design's result cannot depend on its batch):

* :func:`chebyshev_kernel`: per design, exact values of ``D = det Z`` and ``N = H D`` at
  Chebyshev nodes of each sub-band (one sparse elimination per node, all nodes of a
  design vectorised together), their real even/odd parts interpolated as polynomials in
  ``y = w^2`` (monomial coefficients in the sub-band's mapped variable), then Horner's
  rule at every frequency; a point whose error estimate exceeds ``rtol`` is solved by the
  elimination, and, if that estimate exceeds it too, in double-double arithmetic
  (:func:`_eliminate_dd`).
* :func:`elimination_kernel`: the same sparse elimination at every frequency (no
  interpolation): for large blocks, where a polynomial of high degree has too large a
  dynamic range over any useful sub-band; points over ``rtol`` again in double-double.

Both eliminate without pivoting on the structurally non-zero entries of the bordered
matrix ``[[Z, f], [r, 0]]`` (``Z = K - w^2 M + j w C``, ``f = fk + j w fc``), with the
schedule of :func:`seatopt.model.response._symbolic`; the corner left at the end is
``-H``, the product of the pivots ``det Z``. The ratio of the largest diagonal entry to
the smallest pivot is a condition estimate that enters the error bound.

Units: as in :mod:`seatopt.model.response` (SI, angular frequency [rad/s]).
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

EPS = float(np.finfo(float).eps)


@njit(cache=True, error_model="numpy")
def sparse_rows_matmul(a: np.ndarray, indptr: np.ndarray, indices: np.ndarray, data: np.ndarray,
                       m: int) -> np.ndarray:
    """Multiply ``a @ b`` for ``b`` given by rows in CSR form (``indptr, indices, data``).

    ``b`` has ``m`` columns; each row of the result is summed in a fixed order, whatever
    ``a``'s height.
    """
    n, k = a.shape
    out = np.zeros((n, m))
    for i in range(n):
        for t in range(k):
            v = a[i, t]
            for q in range(indptr[t], indptr[t + 1]):
                out[i, indices[q]] += v * data[q]
    return out


@njit(cache=True, error_model="numpy")
def monomial_rows_matmul(pext: np.ndarray, const: np.ndarray, factors: np.ndarray, indptr: np.ndarray,
                         indices: np.ndarray, data: np.ndarray, m: int) -> np.ndarray:
    """Multiply ``(const * prod(pext[:, factors], axis=-1)) @ b``, ``b`` in CSR form.

    ``b`` has ``m`` columns; each monomial is multiplied left to right, as ``numpy.prod``
    does, and each row of the result summed in a fixed order, whatever the batch's height.
    """
    n, k = pext.shape[0], const.size
    width = factors.shape[1]
    out = np.zeros((n, m))
    for i in range(n):
        for t in range(k):
            v = pext[i, factors[t, 0]]
            for f in range(1, width):
                v *= pext[i, factors[t, f]]
            v = const[t] * v
            for q in range(indptr[t], indptr[t + 1]):
                out[i, indices[q]] += v * data[q]
    return out


# Reductions with fast-math flags, so that they vectorise. A NaN would be lost here, but
# a NaN response is caught on the output itself (``fast_entries`` sends it to the fallback).
@njit(cache=True, fastmath=True)
def _largest(a, n):
    m = a[0]
    for i in range(n):
        m = max(m, a[i])
    return m


@njit(cache=True, error_model="numpy")
def _eliminate(Kv, Cv, Mv, y, w, piv, ell_ptr, ell_pos, upd_ptr, upd_tgt, upd_src,
               diag, corner, Er, Ei, tr, ti, want_det, dr, di, Mg, tm, ir, ii, rel_det, rel_corner,
               wl, ml):
    """Eliminate at nodes ``(y, w)`` (``y = w^2``); entries ``Er, Ei`` (E, T) overwritten.

    Fills ``dr, di`` (``det Z``, if ``want_det``) and leaves ``-H`` of output ``j`` in
    ``Er[corner[j]], Ei[corner[j]]``. Error estimate, first order, by a running error
    analysis: ``Mg`` (E, T) carries, per entry, the magnitude of what its rounding errors
    scale with (``|k| + y |m| + w |c|`` to start with, so the cancellation in
    ``K - w^2 M`` counts; then ``|ell| (Mg_kj + |E_kj| rel(ell))`` per update), so that an
    entry is off by about ``eps Mg``. ``rel_det`` gets ``sum_k Mg_kk / |u_kk|`` (relative
    error of ``det Z`` in units of eps), ``rel_corner[j]`` the same for output ``j``'s corner.
    ``tm, ir, ii, wl, ml``: work arrays (T,).
    """
    n_ent = Kv.size
    T = y.size
    for e in range(n_ent):
        k, c, m = Kv[e], Cv[e], Mv[e]
        ak, ac, am = abs(k), abs(c), abs(m)
        for t in range(T):
            Er[e, t] = k - y[t] * m
            Ei[e, t] = w[t] * c
            Mg[e, t] = ak + y[t] * am + w[t] * ac
    for t in range(T):
        dr[t] = 1.0
        di[t] = 0.0
        rel_det[t] = 0.0
    for k in range(piv.size):
        p = piv[k]
        for t in range(T):
            pr, pi = Er[p, t], Ei[p, t]
            m2 = pr * pr + pi * pi
            if want_det:
                a = dr[t] * pr - di[t] * pi
                di[t] = dr[t] * pi + di[t] * pr
                dr[t] = a
            s = 1.0 / m2
            ir[t] = pr * s
            ii[t] = -pi * s
            tm[t] = Mg[p, t] * np.sqrt(s)  # relative error of the pivot
            rel_det[t] += tm[t]
        for q in range(ell_ptr[k], ell_ptr[k + 1]):
            lp = ell_pos[q]
            for t in range(T):  # ell = E[i, k] / pivot, and Mg-weight of the update
                er, ei = Er[lp, t], Ei[lp, t]
                tr[t] = er * ir[t] - ei * ii[t]
                ti[t] = er * ii[t] + ei * ir[t]
                mag_l = np.sqrt(tr[t] * tr[t] + ti[t] * ti[t])
                mag_e = np.sqrt(er * er + ei * ei)
                wl[t] = mag_l * (Mg[lp, t] / mag_e + tm[t]) if mag_e > 0 else 0.0
                ml[t] = mag_l
            for u in range(upd_ptr[q], upd_ptr[q + 1]):
                g, s_ = upd_tgt[u], upd_src[u]
                for t in range(T):  # E[i, j] -= ell * E[k, j]
                    mag_s = np.sqrt(Er[s_, t] * Er[s_, t] + Ei[s_, t] * Ei[s_, t])
                    Mg[g, t] += ml[t] * Mg[s_, t] + wl[t] * mag_s
                    Er[g, t] -= tr[t] * Er[s_, t] - ti[t] * Ei[s_, t]
                    Ei[g, t] -= tr[t] * Ei[s_, t] + ti[t] * Er[s_, t]
    for j in range(corner.size):
        c = corner[j]
        for t in range(T):
            rel_corner[j, t] = Mg[c, t] / np.sqrt(Er[c, t] * Er[c, t] + Ei[c, t] * Ei[c, t])


# Double-double arithmetic (a value is an unevaluated sum hi + lo, |lo| <= ulp(hi) / 2,
# about 106 bits), for the few points whose double-precision elimination estimate
# exceeds rtol. Error-free transformations (Knuth's TwoSum, Dekker's split and product),
# valid because these kernels run IEEE arithmetic as written (no fast-math, no fused
# multiply-add). Addition is the accurate ("IEEE") form of the QD library (Hida, Li and
# Bailey 2001): relative error <= 3 u^2 even under cancellation (Joldes, Muller and Popescu
# 2017, u = 2^-53); product <= 5 u^2 (of the two double-doubles), quotient <= 10 u^2.
_SPLIT = 134217729.0  # 2^27 + 1


@njit(cache=True)
def _two_sum(a, b):
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


@njit(cache=True)
def _fast_two_sum(a, b):  # |a| >= |b|
    s = a + b
    return s, b - (s - a)


@njit(cache=True)
def _two_prod(a, b):
    p = a * b
    t = _SPLIT * a
    ah = t - (t - a)
    al = a - ah
    t = _SPLIT * b
    bh = t - (t - b)
    bl = b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


@njit(cache=True)
def _dd_add(ah, al, bh, bl):
    s1, s2 = _two_sum(ah, bh)
    t1, t2 = _two_sum(al, bl)
    s2 += t1
    s1, s2 = _fast_two_sum(s1, s2)
    s2 += t2
    return _fast_two_sum(s1, s2)


@njit(cache=True)
def _dd_mul(ah, al, bh, bl):
    p1, p2 = _two_prod(ah, bh)
    p2 += ah * bl + al * bh
    return _fast_two_sum(p1, p2)


@njit(cache=True)
def _dd_div(ah, al, bh, bl):
    q1 = ah / bh
    ph, pl = _dd_mul(bh, bl, q1, 0.0)
    rh, rl = _dd_add(ah, al, -ph, -pl)
    q2 = rh / bh
    ph, pl = _dd_mul(bh, bl, q2, 0.0)
    rh, rl = _dd_add(rh, rl, -ph, -pl)
    q3 = rh / bh
    q1, q2 = _fast_two_sum(q1, q2)
    return _dd_add(q1, q2, q3, 0.0)


# Unit of a double-double operation's relative error in the running error analysis: the
# double elimination's estimate is ``4 EPS`` times its running relative error ``rel_corner``
# (one unit EPS = 2u per operation); 32 u^2 per operation here covers the quotient's
# 10 u^2 three times over.
DD_EPS = 8.0 * EPS * EPS


@njit(cache=True, error_model="numpy")
def _eliminate_dd(Kb, Cb, Mb, w, piv, ell_ptr, ell_pos, upd_ptr, upd_tgt, upd_src, corner,
                  Rh, Rl, Ih, Il, Mg, Hr, Hi, rel_corner):
    """One point ``w`` [rad/s] of the sparse elimination in double-double arithmetic.

    The same schedule and running error analysis as :func:`_eliminate` (the magnitudes
    ``Mg`` in double, from the leading parts), on entries ``(Rh + Rl) + j (Ih + Il)``
    (work arrays (E,)); ``y = w^2`` and ``K - y M``, ``w C`` are formed exactly. Leaves
    ``H`` of output ``j`` rounded to double in ``Hr[j], Hi[j]`` and its running relative
    error, in units of :data:`DD_EPS`, in ``rel_corner[j]``.
    """
    yh, yl = _two_prod(w, w)
    for e in range(Kb.size):
        k, c, m = Kb[e], Cb[e], Mb[e]
        ph, pl = _dd_mul(yh, yl, m, 0.0)
        Rh[e], Rl[e] = _dd_add(k, 0.0, -ph, -pl)
        Ih[e], Il[e] = _two_prod(w, c)
        Mg[e] = abs(k) + yh * abs(m) + w * abs(c)
    for k in range(piv.size):
        p = piv[k]
        prh, prl, pih, pil = Rh[p], Rl[p], Ih[p], Il[p]
        ah, al = _dd_mul(prh, prl, prh, prl)
        bh, bl = _dd_mul(pih, pil, pih, pil)
        mh, ml_ = _dd_add(ah, al, bh, bl)
        sh, sl = _dd_div(1.0, 0.0, mh, ml_)
        irh, irl = _dd_mul(prh, prl, sh, sl)  # 1 / pivot = conj(pivot) / |pivot|^2
        iih, iil = _dd_mul(-pih, -pil, sh, sl)
        tm = Mg[p] / np.sqrt(mh)  # relative error of the pivot
        for q in range(ell_ptr[k], ell_ptr[k + 1]):
            lp = ell_pos[q]
            erh, erl, eih, eil = Rh[lp], Rl[lp], Ih[lp], Il[lp]
            ah, al = _dd_mul(erh, erl, irh, irl)
            bh, bl = _dd_mul(eih, eil, iih, iil)
            lrh, lrl = _dd_add(ah, al, -bh, -bl)  # ell = E[i, k] / pivot
            ah, al = _dd_mul(erh, erl, iih, iil)
            bh, bl = _dd_mul(eih, eil, irh, irl)
            lih, lil = _dd_add(ah, al, bh, bl)
            mag_l = np.sqrt(lrh * lrh + lih * lih)
            mag_e = np.sqrt(erh * erh + eih * eih)
            wl = mag_l * (Mg[lp] / mag_e + tm) if mag_e > 0 else 0.0
            for u in range(upd_ptr[q], upd_ptr[q + 1]):
                g, s_ = upd_tgt[u], upd_src[u]
                srh, srl, sih, sil = Rh[s_], Rl[s_], Ih[s_], Il[s_]
                Mg[g] += mag_l * Mg[s_] + wl * np.sqrt(srh * srh + sih * sih)
                ah, al = _dd_mul(lrh, lrl, srh, srl)  # E[i, j] -= ell * E[k, j]
                bh, bl = _dd_mul(lih, lil, sih, sil)
                ah, al = _dd_add(ah, al, -bh, -bl)
                Rh[g], Rl[g] = _dd_add(Rh[g], Rl[g], -ah, -al)
                ah, al = _dd_mul(lrh, lrl, sih, sil)
                bh, bl = _dd_mul(lih, lil, srh, srl)
                ah, al = _dd_add(ah, al, bh, bl)
                Ih[g], Il[g] = _dd_add(Ih[g], Il[g], -ah, -al)
    for j in range(corner.size):
        c = corner[j]
        Hr[j] = -(Rh[c] + Rl[c])
        Hi[j] = -(Ih[c] + Il[c])
        rel_corner[j] = Mg[c] / np.sqrt(Rh[c] * Rh[c] + Ih[c] * Ih[c])


# The Chebyshev kernel is generated per elimination schedule and per (nodes J, outputs o,
# magnitude or complex): the elimination of a design at all nodes is straight-line code
# on scalars (every entry in a register, the loop over nodes the vectorised one; 2.5x
# the generic :func:`_eliminate`, which keeps its entries in memory), and the Horner
# recurrences of all 2 + 2 o polynomials are unrolled the same way (an array-at-a-time
# recurrence was 2-4x slower). No fast-math flags, not even fused multiply-adds ("contract"
# was 15% faster): with them, the compiled code for C- and F-ordered inputs rounded
# differently, so a design's last bits depended on the size of its batch (found in a fresh
# clone, tests/model/test_attack_api.py). IEEE arithmetic as written gives the same bits whatever
# the vectorisation. Sources are written to a cache folder so that numba's on-disk cache
# applies across processes.
_TEMPLATE = """
import numpy as np
from numba import njit
from seatopt.model.kernels import _eliminate, _eliminate_dd, _largest, DD_EPS, EPS


@njit(cache=True, error_model="numpy")
def kernel(Kv, Cv, Mv, node_y, node_w, seg_nodes, seg_pts, seg_dst, xs, wpt, lebesgue,
           rtol, piv, ell_ptr, ell_pos, upd_ptr, upd_tgt, upd_src, diag, corner, out_re, bound,
           fixed):
    B = Kv.shape[0]
    o = {O}
    S = seg_nodes.size - 1
    Tn = node_y.size
    J = {J}
    npoly = 2 + 2 * o
    # Work arrays start at zero, never as np.empty: an entry read before it is written
    # made results depend on what the heap held before, i.e. on what the process had
    # computed earlier (found comparing a sweep run twice).
    dr = np.zeros(Tn)
    di = np.zeros(Tn)
    rel_det = np.zeros(Tn)
    cr = np.zeros((o, Tn))
    ci = np.zeros((o, Tn))
    rel_corner = np.zeros((o, Tn))
    vals = np.zeros((npoly, J))
    nmax = np.zeros(o)
    maxp = 0
    for s in range(S):
        maxp = max(maxp, seg_pts[s + 1] - seg_pts[s])
    n2a = np.zeros((o, maxp))
    # one point of the generic elimination, for the points whose bound exceeds rtol
    n_ent = Kv.shape[1]
    E1r = np.zeros((n_ent, 1))
    E1i = np.zeros((n_ent, 1))
    G1 = np.zeros((n_ent, 1))
    W1 = np.zeros((12, 1))
    C1 = np.zeros((o, 1))
    y1 = np.zeros(1)
    w1 = np.zeros(1)
    D1 = np.zeros((5, n_ent))
    Hd = np.zeros((3, o))
    for b in range(B):
        Kb, Cb, Mb = Kv[b], Cv[b], Mv[b]
{NODE_LOADS}
        for t in range(Tn):
            yt = node_y[t]
            wt = node_w[t]
{NODE_ELIM}
            dr[t] = Dr
            di[t] = Di
            rel_det[t] = rD
{NODE_STORE}
        fixed[b, 0] = 0
        fixed[b, 1] = 0
        for j in range(o):
            bound[b, j] = 0.0
        for s in range(S):
            n0 = seg_nodes[s]
            dm = 0.0
            wmin = np.inf
            for q in range(J):
                t = n0 + q
                dm = max(dm, dr[t] * dr[t] + di[t] * di[t])
                wmin = min(wmin, node_w[t])
            sc = 1.0 / np.sqrt(dm)  # scale-free: the largest |D| of the sub-band is 1
            errD = 0.0  # squared, as nmax, until the end of the loop
            for j in range(o):
                nmax[j] = 0.0
            for q in range(J):
                t = n0 + q
                Dr, Di = dr[t] * sc, di[t] * sc
                vals[0, q] = Dr
                vals[1, q] = Di / node_w[t]
                errD = max(errD, rel_det[t] * rel_det[t] * (Dr * Dr + Di * Di))
                for j in range(o):  # N = H D = -corner * D
                    c_r, c_i = -cr[j, t], -ci[j, t]
                    nr, ni = c_r * Dr - c_i * Di, c_r * Di + c_i * Dr
                    vals[2 + 2 * j, q] = nr
                    vals[3 + 2 * j, q] = ni / node_w[t]
                    rn = rel_det[t] + rel_corner[j, t]
                    nmax[j] = max(nmax[j], rn * rn * (nr * nr + ni * ni))
            errD = np.sqrt(errD)
            for j in range(o):
                nmax[j] = np.sqrt(nmax[j])
            node_err = 4.0 * EPS * lebesgue
{COEF}
            p0 = seg_pts[s]
            P = seg_pts[s + 1] - p0
            d0 = seg_dst[s]
{LOAD}
            xv = xs[p0:p0 + P]  # views: plain indices vectorise, offsets do not
            wv = wpt[p0:p0 + P]
{VIEWS}
            for i in range(P):
                x = xv[i]
                w_ = wv[i]
{EVAL}
            # A point whose bound exceeds rtol (next to a lightly damped resonance, where
            # |D| is far below its largest value in the sub-band) is solved exactly by
            # the elimination; only if that bound too exceeds rtol does the design leave.
            worst = 0.0
            for j in range(o):
                worst = max(worst, _largest(n2a[j], P))
            if not np.sqrt(worst) + 8.0 * EPS <= rtol:
                for i in range(P):
                    e = 0.0
                    for j in range(o):
                        e = max(e, n2a[j, i])
                    if not np.sqrt(e) + 8.0 * EPS <= rtol:
                        fixed[b, 0] += 1
                        w1[0] = wv[i]
                        y1[0] = wv[i] * wv[i]
                        _eliminate(Kb, Cb, Mb, y1, w1, piv, ell_ptr, ell_pos, upd_ptr, upd_tgt,
                                   upd_src, diag, corner, E1r, E1i, W1[0], W1[1], False, W1[2],
                                   W1[3], G1, W1[4], W1[5], W1[6], W1[7], C1, W1[8], W1[9])
{FIX}
                        # and if the elimination's own estimate exceeds rtol too (its
                        # first-order bound is 15-1500x the true error there), the point
                        # is solved again in double-double arithmetic
                        e = 0.0
                        for j in range(o):
                            e = max(e, n2a[j, i])
                        if not np.sqrt(e) + 8.0 * EPS <= rtol:
                            fixed[b, 1] += 1
                            _eliminate_dd(Kb, Cb, Mb, wv[i], piv, ell_ptr, ell_pos, upd_ptr,
                                          upd_tgt, upd_src, corner, D1[0], D1[1], D1[2], D1[3],
                                          D1[4], Hd[0], Hd[1], Hd[2])
{FIXDD}
            for j in range(o):
                e = np.sqrt(_largest(n2a[j], P)) + 8.0 * EPS
                if not e <= bound[b, j]:  # NaN propagates as a failed bound
                    bound[b, j] = e
"""


def chebyshev_points(J: int) -> tuple[np.ndarray, np.ndarray]:
    """Return the ``J`` Chebyshev points of the first kind in [-1, 1] and their inverse Vandermonde.

    The points are the sub-bands' nodes in the mapped variable; the inverse of their
    Vandermonde matrix maps node values to monomial coefficients.
    """
    xq = np.cos(np.pi * (np.arange(J) + 0.5) / J)
    return xq, np.linalg.inv(np.vander(xq, J, increasing=True))


def _elimination_code(schedule: Sequence[Any], n_ent: int, indent: str,
                      arrays: tuple[str, str, str] = ("Kv", "Cv", "Mv")) -> tuple[list[str], list[str]]:
    """Straight-line code of the sparse elimination with its running error estimate.

    The same arithmetic and error model as :func:`_eliminate`, on scalars ``r<e>, i<e>``
    (entry ``e``) and ``g<e>`` (its error weight). Returns (loads of the design's
    entries from the arrays named ``arrays``, the elimination given ``yt, wt``), the
    latter leaving ``Dr, Di`` (``det Z``),
    ``rD`` (its relative error in units of eps), and the corners in ``r<c>, i<c>``.
    """
    piv, ell_ptr, ell_pos, upd_ptr, upd_tgt, upd_src = (np.asarray(a) for a in schedule[:6])
    kv, cv, mv = arrays
    loads = [f"k{e}, c{e}, m{e} = {kv}[{e}], {cv}[{e}], {mv}[{e}]" for e in range(n_ent)]
    loads += [f"ak{e}, ac{e}, am{e} = abs(k{e}), abs(c{e}), abs(m{e})" for e in range(n_ent)]
    L = []
    for e in range(n_ent):
        L.append(f"r{e} = k{e} - yt * m{e}")
        L.append(f"i{e} = wt * c{e}")
        L.append(f"g{e} = ak{e} + yt * am{e} + wt * ac{e}")
    L.append("Dr = 1.0")
    L.append("Di = 0.0")
    L.append("rD = 0.0")
    for k in range(piv.size):
        p = int(piv[k])
        L.append(f"Dr, Di = Dr * r{p} - Di * i{p}, Dr * i{p} + Di * r{p}")
        L.append(f"s_ = 1.0 / (r{p} * r{p} + i{p} * i{p})")
        L.append("sq = np.sqrt(s_)")
        L.append(f"pr = r{p} * s_")
        L.append(f"pi = -i{p} * s_")
        L.append(f"tm = g{p} * sq")  # relative error of the pivot
        L.append("rD += tm")
        srcs = sorted({int(upd_src[u]) for q in range(ell_ptr[k], ell_ptr[k + 1])
                       for u in range(upd_ptr[q], upd_ptr[q + 1])})
        for s_ in srcs:  # pivot-row entries: not updated during this step
            L.append(f"a{s_} = np.sqrt(r{s_} * r{s_} + i{s_} * i{s_})")
        for q in range(ell_ptr[k], ell_ptr[k + 1]):
            lp = int(ell_pos[q])
            # ell = E[i, k] / pivot; |d ell| <= g_e / |p| + |ell| g_p / |p|
            L.append(f"lr = r{lp} * pr - i{lp} * pi")
            L.append(f"li = r{lp} * pi + i{lp} * pr")
            L.append("ml = np.sqrt(lr * lr + li * li)")
            L.append(f"wl = g{lp} * sq + ml * tm")
            for u in range(upd_ptr[q], upd_ptr[q + 1]):
                g, s_ = int(upd_tgt[u]), int(upd_src[u])
                L.append(f"g{g} += ml * g{s_} + wl * a{s_}")
                L.append(f"r{g}, i{g} = r{g} - (lr * r{s_} - li * i{s_}), "
                         f"i{g} - (lr * i{s_} + li * r{s_})")
    return [indent + x for x in loads], [indent + x for x in L]


def _source(J: int, o: int, magnitude: bool, schedule: Sequence[Any], n_ent: int) -> str:
    """Source of the Chebyshev kernel for a schedule (see :func:`chebyshev_kernel`)."""
    corner = [int(c) for c in np.asarray(schedule[7])]
    load, ev = [], []
    # Node values to monomial coefficients in x (Vm, the inverse Vandermonde matrix of
    # the Chebyshev points, a constant of J) as straight-line code with literal weights.
    _, Vm = chebyshev_points(J)
    coef = []
    for p in range(2 + 2 * o):
        coef.append("            " + ", ".join(f"u{q}" for q in range(J)) + ("," if J == 1 else "")
                    + " = " + ", ".join(f"vals[{p}, {q}]" for q in range(J)))
        for k in range(J):
            terms = " + ".join(f"{Vm[k, q]!r} * u{q}" for q in range(J))
            aterms = " + ".join(f"{abs(Vm[k, q])!r} * abs(u{q})" for q in range(J))
            coef.append(f"            c{p}_{k} = {terms}")
            # |x|^k weights of the running error: Horner's rounding and the rounding
            # of the coefficient itself
            coef.append(f"            a{p}_{k} = {2.0 * J * EPS!r} * abs(c{p}_{k}) + "
                        f"{J * EPS!r} * ({aterms})")
        scale = "errD" if p < 2 else f"nmax[{(p - 2) // 2}]"
        # node values off by 4 eps (their running error estimate), times the Lebesgue
        # constant anywhere in the sub-band
        coef.append(f"            g{p} = node_err * {scale}" + (" / wmin" if p % 2 else ""))
        expr = f"c{p}_{J - 1}"
        for k in range(J - 2, -1, -1):
            expr = f"({expr}) * x + c{p}_{k}"
        ev.append(f"                v{p} = {expr}")
        # error bound: Horner's and the coefficients' rounding at |x| <= 1 (the sum of
        # the weights, a constant of the sub-band), plus the nodes' error
        load.append(f"            e{p} = " + " + ".join(f"a{p}_{k}" for k in range(J)) + f" + g{p}")
    ev.append("                eD = e0 + e1 * w_")
    views = []
    for j in range(o):
        views.append(f"            re{j} = out_re[b, {j}, d0:d0 + P]")
        views.append(f"            nn{j} = n2a[{j}]")
    ev.append("                dI = v1 * w_")
    ev.append("                d2 = v0 * v0 + dI * dI")
    for j in range(o):
        a, bb = 2 + 2 * j, 3 + 2 * j
        ev.append(f"                nI = v{bb} * w_")
        ev.append(f"                n2 = v{a} * v{a} + nI * nI")
        ev.append("                inv = 1.0 / d2")
        ev.append(f"                eN = e{a} + e{bb} * w_")
        # relative error of H <= eD/|D| + eN/|N|; squared, <= 2 (eD^2/|D|^2 + eN^2/|N|^2)
        ev.append(f"                nn{j}[i] = 2.0 * (eD * eD * inv + eN * eN / n2)")
        if magnitude:
            ev.append(f"                re{j}[i] = np.sqrt(n2 * inv)")
        else:
            ev.append(f"                re{j}[i] = complex((v{a} * v0 + nI * dI) * inv, "
                      f"(nI * v0 - v{a} * dI) * inv)")
    node_loads, _ = _elimination_code(schedule, n_ent, "        ", ("Kb", "Cb", "Mb"))
    _, node_elim = _elimination_code(schedule, n_ent, "            ")
    store, fix, fixdd = [], [], []
    for j, c in enumerate(corner):
        store.append(f"            cr[{j}, t] = r{c}")
        store.append(f"            ci[{j}, t] = i{c}")
        store.append(f"            rel_corner[{j}, t] = g{c} / np.sqrt(r{c} * r{c} + i{c} * i{c})")
        cr_, ci_ = f"E1r[{c}, 0]", f"E1i[{c}, 0]"
        value = (f"np.sqrt({cr_} * {cr_} + {ci_} * {ci_})" if magnitude
                 else f"complex(-{cr_}, -{ci_})")
        fix.append(f"                        out_re[b, {j}, d0 + i] = {value}")
        # the per-point elimination's estimate, as in elimination_kernel
        fix.append(f"                        e{j} = 4.0 * EPS * C1[{j}, 0]")
        fix.append(f"                        n2a[{j}, i] = e{j} * e{j}")
        value = (f"np.sqrt(Hd[0, {j}] * Hd[0, {j}] + Hd[1, {j}] * Hd[1, {j}])" if magnitude
                 else f"complex(Hd[0, {j}], Hd[1, {j}])")
        fixdd.append(f"                            out_re[b, {j}, d0 + i] = {value}")
        fixdd.append(f"                            e{j} = 4.0 * DD_EPS * Hd[2, {j}]")
        fixdd.append(f"                            n2a[{j}, i] = e{j} * e{j}")
    out = _TEMPLATE.replace("{J}", str(J))
    for key, text in (("{O}", str(o)),
                      ("{NODE_LOADS}", "\n".join(node_loads)),
                      ("{NODE_ELIM}", "\n".join(node_elim)), ("{NODE_STORE}", "\n".join(store)),
                      ("{FIX}", "\n".join(fix)), ("{FIXDD}", "\n".join(fixdd)),
                      ("{LOAD}", "\n".join(load)), ("{COEF}", "\n".join(coef)),
                      ("{VIEWS}", "\n".join(views)), ("{EVAL}", "\n".join(ev))):
        out = out.replace(key, text)
    return out


_KERNELS: dict[tuple, object] = {}


def _cache_dir() -> Path:
    import numba

    base = os.environ.get("SEATOPT_KERNEL_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "seatopt")
    return Path(base) / f"kernels-numba{numba.__version__}"


def chebyshev_kernel(J: int, o: int, magnitude: bool, schedule: Sequence[Any], n_ent: int) -> Any:
    """Compile the Chebyshev kernel for one elimination schedule (once per process, cached on disk).

    ``J`` nodes per sub-band and ``o`` outputs.

    Arguments of the returned function: the stored entries ``Kv, Cv, Mv`` (B, E); the
    nodes ``node_y, node_w`` (``y = w^2`` [rad^2/s^2], ``w`` [rad/s]); offsets
    ``seg_nodes, seg_pts``, and where each sub-band's points go in the output
    (``seg_dst``); per point ``xs`` (the mapped coordinate in [-1, 1]) and ``wpt``
    [rad/s]; the nodes' Lebesgue constant; ``rtol``; the elimination schedule (for the
    points solved by the generic :func:`_eliminate`); outputs ``out_re`` (B, o, P),
    points in sub-band order (complex, unless magnitude); ``bound`` (B, o), the
    first-order estimate of the relative error (maximum over the points); ``fixed``
    (B,), points solved by the elimination because their interpolation estimate
    exceeded ``rtol``.
    """
    key = (int(J), int(o), bool(magnitude), int(n_ent),
           b"".join(np.asarray(a, np.int64).tobytes() + b"|" for a in schedule))
    if key not in _KERNELS:
        src = _source(int(J), int(o), bool(magnitude), schedule, int(n_ent))
        tag = hashlib.sha256(src.encode()).hexdigest()[:16]
        name = f"cheb_J{J}_o{o}_{'mag' if magnitude else 'cplx'}_{tag}"
        try:
            folder = _cache_dir()
            folder.mkdir(parents=True, exist_ok=True)
            path = folder / f"{name}.py"
            if not path.exists():
                tmp = path.with_suffix(f".tmp{os.getpid()}")
                tmp.write_text(src)
                os.replace(tmp, path)
            spec = importlib.util.spec_from_file_location(name, path)
            if spec is None or spec.loader is None:  # a .py path always has a loader
                raise OSError(f"cannot load {path}")
            mod = importlib.util.module_from_spec(spec)
            sys.modules[name] = mod  # numba's cache re-imports it by name
            spec.loader.exec_module(mod)
            fn = mod.kernel
        except OSError:  # no writable cache folder: compile in memory, every process
            ns: dict = {}
            exec(compile(src.replace("cache=True", "cache=False"), name, "exec"), ns)
            fn = ns["kernel"]
        _KERNELS[key] = fn
    return _KERNELS[key]


@njit(cache=True, error_model="numpy")
def elimination_kernel(Kv: np.ndarray, Cv: np.ndarray, Mv: np.ndarray, y: np.ndarray, w: np.ndarray,
                       piv: np.ndarray, ell_ptr: np.ndarray, ell_pos: np.ndarray, upd_ptr: np.ndarray,
                       upd_tgt: np.ndarray, upd_src: np.ndarray, diag: np.ndarray, corner: np.ndarray,
                       magnitude: bool, rtol: float, out_re: np.ndarray, out_im: np.ndarray,
                       bound_pt: np.ndarray, dd: np.ndarray) -> None:
    """Solve every design at the points ``(y = w^2, w)``, one sparse elimination per point.

    Into ``out_re, out_im`` (B, o, T) (``|H|`` in ``out_re`` if ``magnitude``);
    ``bound_pt`` (B, T) gets the running error estimate of ``H`` per point. A point whose
    estimate exceeds ``rtol`` is solved again in double-double arithmetic
    (:func:`_eliminate_dd`), with that elimination's estimate; ``dd`` (B,) counts them.
    ``y`` is in [rad^2/s^2], ``w`` in [rad/s].
    """
    B = Kv.shape[0]
    n_ent = Kv.shape[1]
    o = corner.size
    T = y.size
    Er = np.zeros((n_ent, T))
    Ei = np.zeros((n_ent, T))
    tr = np.zeros(T)
    ti = np.zeros(T)
    W = np.zeros((8, T))
    dr, di, tm, ir, ii, rel_det, wl, ml = W[0], W[1], W[2], W[3], W[4], W[5], W[6], W[7]
    Mg = np.zeros((n_ent, T))
    rel_corner = np.zeros((o, T))
    D1 = np.zeros((5, n_ent))
    Hd = np.zeros((3, o))
    for b in range(B):
        _eliminate(Kv[b], Cv[b], Mv[b], y, w, piv, ell_ptr, ell_pos, upd_ptr, upd_tgt,
                   upd_src, diag, corner, Er, Ei, tr, ti, False, dr, di, Mg, tm, ir, ii,
                   rel_det, rel_corner, wl, ml)
        for j in range(o):
            c = corner[j]
            for t in range(T):
                if magnitude:
                    out_re[b, j, t] = np.sqrt(Er[c, t] ** 2 + Ei[c, t] ** 2)
                else:
                    out_re[b, j, t] = -Er[c, t]
                    out_im[b, j, t] = -Ei[c, t]
        dd[b] = 0
        for t in range(T):
            e = 0.0
            for j in range(o):
                e = max(e, rel_corner[j, t])
            bound_pt[b, t] = 4.0 * EPS * e + 8.0 * EPS
            if not bound_pt[b, t] <= rtol:
                dd[b] += 1
                _eliminate_dd(Kv[b], Cv[b], Mv[b], w[t], piv, ell_ptr, ell_pos, upd_ptr,
                              upd_tgt, upd_src, corner, D1[0], D1[1], D1[2], D1[3], D1[4],
                              Hd[0], Hd[1], Hd[2])
                e = 0.0
                for j in range(o):
                    e = max(e, Hd[2, j])
                    if magnitude:
                        out_re[b, j, t] = np.sqrt(Hd[0, j] ** 2 + Hd[1, j] ** 2)
                    else:
                        out_re[b, j, t] = Hd[0, j]
                        out_im[b, j, t] = Hd[1, j]
                bound_pt[b, t] = 4.0 * DD_EPS * e + 8.0 * EPS
