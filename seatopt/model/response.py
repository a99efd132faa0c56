"""Frequency response of ``M q'' + C q' + K q = Kb u + Cb u'`` (paper Eq. 1–2).

Pure, vectorised numpy functions over a leading batch axis of designs, and compiled
(numba) kernels in :mod:`seatopt.model.kernels`. Units: matrices in SI (kg, N*s/m, N/m
and their rotational counterparts), angular frequency in rad/s.

Evaluators of the same thing:

* :func:`direct_response`, the reference: a batched complex ``numpy.linalg.solve`` of the
  full system at every frequency (Eq. 2).
* :func:`fast_entries`, the fast path (:func:`entries_response`) on a block's stored entries:
  per block, ``Re D(jw)`` and ``Im D(jw) / w`` (``D = det Z``) and the same parts of
  ``N = H D`` are real polynomials in ``y = w^2`` of degree at most ``n``; ``n + 1``
  exact values at Chebyshev nodes of each sub-band (one sparse elimination of the
  bordered matrix ``[[Z, f], [r, 0]]`` per node, generated as straight-line code for the
  block's structural pattern) fix them, and Horner's rule evaluates them at every
  frequency. A first-order error estimate (a running error analysis of the elimination,
  the Lebesgue constant of the nodes, the rounding of the coefficients and of Horner's
  rule) goes with every point: a point where it exceeds ``rtol`` (next to a lightly
  damped resonance) is solved by the elimination instead, and a point where the
  elimination's own estimate exceeds ``rtol`` too (a worst-case bound, 15-1500x its true
  error there) is solved again by the same elimination in double-double arithmetic
  (about 106 bits, :func:`seatopt.model.kernels._eliminate_dd`), whose estimate is some
  10^14 times smaller. A design whose response is still not finite, or whose estimate
  still exceeds ``rtol``, is solved by the per-point elimination throughout, and points of
  that elimination whose double-double estimate exceeds ``rtol`` by the direct solve.
  Blocks of more than ``_MAX_INTERP_DOFS`` DOFs use the per-point elimination everywhere.
* :func:`modal_response`: one real eigen-decomposition of the first-order form per design
  (:func:`modal_form`), the pole–residue sum evaluated in real arithmetic
  (:func:`evaluate_modal`); the last resort for designs the elimination cannot solve.

Every design's result is bit for bit the same whatever other designs share its batch
(the GA's reproducibility depends on it): all work is per design in compiled loops, the
bordered pattern comes from the model's structure (:meth:`seatopt.model.core.Model._fast_stacks`),
and the assembly's scatter products go through compiled sparse loops
(:func:`rows_matmul`, :func:`monomial_matmul`), not BLAS.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from seatopt.config.terms import FREQUENCY_EXPECTED, omega_squared_overflows
from seatopt.errors import ModelError

EPS = np.finfo(float).eps

# Elements per temporary array in the modal pair loop: large enough to amortise numpy's
# per-call overhead, small enough to stay in the L2 cache (2**15 .. 2**17 equally fast).
_CHUNK = 1 << 16

def real_array(x: Any, what: str, expected: str) -> np.ndarray:
    """``x`` as a C-ordered float array of at least one dimension, or a ModelError."""
    try:
        a = np.asarray(x)
    except (TypeError, ValueError):  # ragged nested lists
        raise ModelError(f"{what} must be real numbers in a regular array", expected=expected,
                         found=type(x).__name__) from None
    if a.dtype.kind not in "biuf":
        found = "complex values" if a.dtype.kind == "c" else f"{a.dtype} values"
        raise ModelError(f"{what} must be real numbers", expected=expected, found=found)
    return np.array(a, dtype=float, order="C", ndmin=1)


def checked_frequencies(freq_hz: Any, what: str = "freq_hz") -> np.ndarray:
    """Frequencies [Hz] as a 1-D float array, validated.

    Raises
    ------
    ModelError
        Not real numbers, not of shape (F,) (a scalar is taken as one frequency), empty,
        non-finite, negative or so high that ``(2 pi f)^2`` overflows.
    """
    f = real_array(freq_hz, f"{what}: frequencies", "shape (F,) of Hz")
    if f.ndim != 1:
        raise ModelError(f"{what}: frequencies have the wrong shape", expected="shape (F,)",
                         found=f"shape {f.shape}")
    if f.size == 0:
        raise ModelError(f"{what}: no frequencies", expected="at least one frequency")
    if not np.isfinite(f).all():
        raise ModelError(f"{what}: frequencies must be finite", found=str(f[~np.isfinite(f)][0]))
    if (f < 0).any():
        raise ModelError(f"{what}: frequencies must be >= 0 Hz", found=str(f[f < 0][0]))
    high = omega_squared_overflows(f)
    if high.any():
        raise ModelError(f"{what}: frequency too high: omega^2 overflows",
                         expected=FREQUENCY_EXPECTED, found=f"{f[high][0]:g} Hz")
    return f


def solve_or_nan(Z: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Batched ``numpy.linalg.solve``; a singular system gives NaN instead of an exception.

    A design can be exactly singular at a grid frequency (undamped, on a resonance). Its
    response is then not finite: NaN marks it for the optimiser to penalise and count,
    while the other designs of the batch keep their values.
    """
    try:
        return np.linalg.solve(Z, rhs)
    except np.linalg.LinAlgError:
        out = np.full(np.broadcast_shapes(Z.shape[:-2], rhs.shape[:-2]) + rhs.shape[-2:], np.nan,
                      dtype=np.result_type(Z, rhs))
        Zf = Z.reshape(-1, *Z.shape[-2:])
        rf = np.broadcast_to(rhs, out.shape).reshape(-1, *rhs.shape[-2:])
        of = out.reshape(-1, *rhs.shape[-2:])
        for i in range(Zf.shape[0]):  # rare: only on a singular batch
            try:
                of[i] = np.linalg.solve(Zf[i], rf[i])
            except np.linalg.LinAlgError:
                pass
        return out


def direct_response(M: np.ndarray, C: np.ndarray, K: np.ndarray,
                    fk: np.ndarray, fc: np.ndarray, r: np.ndarray,
                    omega: npt.ArrayLike) -> np.ndarray:
    """Solve for the reference response directly at every frequency.

    Parameters
    ----------
    M, C, K : ndarray, shape (B, n, n)
        Mass [kg], damping [N*s/m] and stiffness [N/m] matrices.
    fk, fc : ndarray, shape (B, n)
        Force per unit input displacement [N/m] and per unit input velocity [N*s/m]
        (one column of Kb and Cb).
    r : ndarray, shape (B, o, n)
        Output rows: output ``j`` is ``r[:, j] @ q``.
    omega : ndarray, shape (F,)
        Angular frequencies [rad/s].

    Returns
    -------
    ndarray, shape (B, o, F), complex
        The outputs per unit input amplitude.
    """
    w = np.asarray(omega, float)[None, :, None, None]
    Z = K[:, None] - w**2 * M[:, None] + 1j * w * C[:, None]
    rhs = fk[:, None, :, None] + 1j * w * fc[:, None, :, None]
    q = solve_or_nan(Z, rhs)[..., 0]  # (B, F, n)
    return np.einsum("bon,bfn->bof", r, q)


def state_space(M: np.ndarray, C: np.ndarray, K: np.ndarray,
                fk: np.ndarray, fc: np.ndarray, r: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Balanced first-order form ``x' = A x + b u``, ``y = c x`` of the outputs ``r @ q``.

    Coordinates: mass-normalised ``p = L^T q`` (``M = L L^T``), so that the stiffness and
    damping blocks ``L^-1 K L^-T``, ``L^-1 C L^-T`` are symmetric, and the state
    ``x = (p, (p' - L^-1 fc u) / w0)`` with ``w0 = sqrt(||L^-1 K L^-T||_F)`` [rad/s],
    about the highest natural frequency. The shifted velocity absorbs the input's
    derivative (no ``u'`` and no feed-through); the symmetric blocks and the scaling by
    ``w0`` balance ``A``, which keeps both its norm and the condition of its eigenvectors,
    and so the fast path's error bound, small. Poles and residues do not depend on the
    coordinates.

    Returns
    -------
    A : ndarray, shape (B, 2n, 2n)
        State matrix [1/s].
    b : ndarray, shape (B, 2n)
        Input vector, per unit input.
    c : ndarray, shape (B, o, 2n)
        Output rows.
    """
    B, n, _ = M.shape
    Li = np.linalg.inv(np.linalg.cholesky(M))
    Lt = np.swapaxes(Li, 1, 2)  # L^-T
    Kt, Ct = Li @ K @ Lt, Li @ C @ Lt
    w0 = np.sqrt(np.sqrt(np.sum(Kt**2, axis=(1, 2))))
    w0 = np.where(w0 > 0, w0, 1.0)[:, None]
    b1 = np.einsum("bij,bj->bi", Li, fc)
    b2 = np.einsum("bij,bj->bi", Li, fk) - np.einsum("bij,bj->bi", Ct, b1)
    A = np.zeros((B, 2 * n, 2 * n))
    A[:, :n, n:] = w0[:, :, None] * np.eye(n)
    A[:, n:, :n] = -Kt / w0[:, :, None]
    A[:, n:, n:] = -Ct
    c = np.zeros((B, r.shape[1], 2 * n))
    c[:, :, :n] = r @ Lt
    return A, np.concatenate([b1, b2 / w0], axis=1), c


def poles_residues(M: np.ndarray, C: np.ndarray, K: np.ndarray,
                   fk: np.ndarray, fc: np.ndarray, r: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Find the poles and residues of every output, with what the error bound needs.

    Returns
    -------
    poles : ndarray, shape (B, 2n), complex
        Eigenvalues of the state matrix [rad/s].
    residues : ndarray, shape (B, o, 2n), complex
        ``H_j(s) = sum_k residues[:, j, k] / (s - poles[:, k])``.
    cond : ndarray, shape (B,)
        Upper bound on the 2-norm condition number of the eigenvector matrix,
        ``sqrt(2n) ||V^-1||_F`` (the eigenvectors have unit norm): no SVD needed.
    kappa : ndarray, shape (B, 2n)
        Condition number of each eigenvalue, ``||y_k|| ||v_k||`` with ``y_k`` the rows
        of ``V^-1``.
    norm_a : ndarray, shape (B,)
        Frobenius norm of the (balanced) state matrix [rad/s].
    """
    n = M.shape[-1]
    A, b, c = state_space(M, C, K, fk, fc, r)
    poles, V = np.linalg.eig(A)
    poles = poles.astype(complex)
    Vi = np.linalg.inv(V.astype(complex))
    w = np.einsum("bkn,bn->bk", Vi, b)
    rv = np.einsum("bon,bnk->bok", c[:, :, :n], V[:, :n, :])
    kappa = np.sqrt(np.sum(Vi.real**2 + Vi.imag**2, axis=2))
    cond = np.sqrt(2 * n) * np.sqrt(np.sum(kappa**2, axis=1))
    return poles, rv * w[:, None, :], cond, kappa, np.sqrt(np.sum(A**2, axis=(1, 2)))


@dataclass(frozen=True)
class ModalForm:
    """Pole–residue form of a batch of designs, one real quadratic per pair of poles.

    ``H_j(s) = sum_k (a[:, j, k] s + b[:, j, k]) / (s^2 + c[:, k] s + d[:, k])``; each pair
    is a complex-conjugate pair or two real poles, so every coefficient is real.
    The error-bound weights enter as ``(alpha x + beta) / Q`` and ``(gamma x + eta) / Q``
    with ``x = w^2`` and ``Q = |(jw - p1)(jw - p2)|^2``.
    """

    c: np.ndarray  # (B, P) [rad/s]
    d: np.ndarray  # (B, P) [rad^2/s^2]
    a: np.ndarray  # (B, o, P) output per unit input [rad/s]
    b: np.ndarray  # (B, o, P) [rad^2/s^2]
    alpha: np.ndarray  # (B, o, P) |R1|^2 + |R2|^2
    beta: np.ndarray  # (B, o, P) |R1|^2 |p2|^2 + |R2|^2 |p1|^2
    gamma: np.ndarray  # (B, o, P) |R1| dp1 + |R2| dp2, dp = bound on a pole's error
    eta: np.ndarray  # (B, o, P) |R1| dp1 |p2|^2 + |R2| dp2 |p1|^2
    res_err: np.ndarray  # (B,) relative error of each residue (first order)
    ok: np.ndarray  # (B,) bool: decomposition usable (finite, pairs well formed)


def modal_form(M: np.ndarray, C: np.ndarray, K: np.ndarray,
               fk: np.ndarray, fc: np.ndarray, r: np.ndarray) -> ModalForm:
    """Eigen-decompose each design's state-space form into real pole pairs.

    Parameters as in :func:`direct_response` (without ``omega``).

    Notes
    -----
    Error model, first order, for the term ``t_k = R_k / (jw - p_k)``: the residue is off
    by ``e_R = 16 eps (1 + cond(V))`` relative (eigenvector rounding, amplified by their
    conditioning), the pole by ``dp_k = 16 eps kappa_k ||A||`` absolute (LAPACK's backward
    error ``~eps ||A||`` times the eigenvalue's condition number: small, slow poles are
    only known to an absolute accuracy). So

    ``|dH| <= e_R sum_k |t_k| + sum_k |R_k| dp_k / |jw - p_k|^2
    <= e_R sqrt(2n S) + T``,  ``S = sum_k |t_k|^2``, ``T = sum_k |R_k| dp_k / |jw - p_k|^2``

    (Cauchy–Schwarz for the first sum). Per pair of poles both sums are rational in
    ``w^2`` with the pair's own denominator, so :func:`evaluate_modal` accumulates them
    with no square roots. This replaces a bound with ``np.linalg.cond`` (an SVD per
    design): ``cond(V) <= sqrt(2n) ||V^-1||_F``, and ``V^-1`` is needed for the residues.
    """
    B, n, _ = M.shape
    try:
        poles, res, cond, kappa, norm_a = poles_residues(M, C, K, fk, fc, r)
        ok = np.ones(B, bool)
    except np.linalg.LinAlgError:  # some design is defective or failed to converge
        poles = np.zeros((B, 2 * n), complex)
        res = np.zeros((B, r.shape[1], 2 * n), complex)
        cond, kappa, norm_a = np.full(B, np.inf), np.ones((B, 2 * n)), np.ones(B)
        ok = np.zeros(B, bool)
        for i in range(B):
            try:
                one = poles_residues(M[i:i + 1], C[i:i + 1], K[i:i + 1], fk[i:i + 1],
                                     fc[i:i + 1], r[i:i + 1])
            except np.linalg.LinAlgError:
                continue
            poles[i], res[i], cond[i], kappa[i], norm_a[i] = (x[0] for x in one)
            ok[i] = True
    # Pair poles: complex pairs first (conjugates share their real part exactly, LAPACK
    # returns them as exact conjugates), then the real poles in ascending order.
    order = np.lexsort((np.abs(poles.imag), poles.real, poles.imag == 0), axis=-1)
    p = np.take_along_axis(poles, order, axis=1)
    R = np.take_along_axis(res, order[:, None, :], axis=2)
    dp = 16 * EPS * np.take_along_axis(kappa, order, axis=1) * norm_a[:, None]
    p1, p2 = p[:, None, 0::2], p[:, None, 1::2]
    R1, R2 = R[..., 0::2], R[..., 1::2]
    dp1, dp2 = dp[:, None, 0::2], dp[:, None, 1::2]
    paired = (p1 == p2.conj()) | ((p1.imag == 0) & (p2.imag == 0))
    ok &= paired.all(axis=(1, 2))
    A1, A2, P1, P2 = np.abs(R1), np.abs(R2), np.abs(p1) ** 2, np.abs(p2) ** 2
    res_err = 16 * EPS * (1 + cond)
    ok &= np.isfinite(res_err) & np.all(np.isfinite(R), axis=(1, 2)) & np.isfinite(norm_a)
    return ModalForm(
        c=-(p1 + p2).real[:, 0], d=(p1 * p2).real[:, 0],
        a=(R1 + R2).real, b=-(R1 * p2 + R2 * p1).real,
        alpha=A1**2 + A2**2, beta=A1**2 * P2 + A2**2 * P1,
        gamma=A1 * dp1 + A2 * dp2, eta=A1 * dp1 * P2 + A2 * dp2 * P1,
        res_err=res_err, ok=ok)


def evaluate_modal(form: ModalForm, omega: npt.ArrayLike, *,
                   magnitude: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Evaluate a :class:`ModalForm` at angular frequencies ``omega`` [rad/s].

    Per pair and frequency: ``t = d - w^2``, ``Q = t^2 + c^2 w^2 = |den|^2``, then
    ``Re H += (b t + a c w^2)/Q`` and ``Im H / w += (a t - b c)/Q``, plus the two error
    sums of :func:`modal_form`: about 22 real operations and no complex division.

    Returns
    -------
    H : ndarray, shape (B, o, F)
        Complex response, or ``|H|`` if ``magnitude``.
    bound : ndarray, shape (B, o, F)
        First-order bound on the relative error at each frequency (``inf`` where the
        decomposition is unusable).
    """
    omega = np.asarray(omega, float).ravel()
    B, o, P = form.a.shape
    F = omega.size
    H = np.empty((B, o, F), float if magnitude else complex)
    bound = np.empty((B, o, F))
    # Per-pair coefficients as (B, 1) columns: 2-D broadcasting against (B, Fc) rows is
    # about twice as fast in numpy as the same operation on 3-D arrays.
    col = {k: np.ascontiguousarray(np.moveaxis(v, -1, 0))[..., None] for k, v in {
        "c2": form.c**2, "d": form.d}.items()}
    per = {k: np.ascontiguousarray(np.moveaxis(v, (1, 2), (0, 1)))[..., None] for k, v in {
        "a": form.a, "b": form.b, "ac": form.a * form.c[:, None], "bc": form.b * form.c[:, None],
        "al": form.alpha, "be": form.beta, "ga": form.gamma, "et": form.eta}.items()}
    cs = (4 * P * form.res_err**2)[:, None]  # 2 (e_R sqrt(2n S))^2, see modal_form
    step = max(8, _CHUNK // max(1, B * o))
    for lo in range(0, F, step):
        w = omega[lo:lo + step]
        x = w * w
        shape = (B, w.size)
        q, t = np.empty(shape), np.empty(shape)
        tmp, tmp2 = np.empty(shape), np.empty(shape)
        acc = np.zeros((o, 4, *shape))  # re, im / w, S, T per output
        for k in range(P):
            np.subtract(col["d"][k], x, out=t)
            np.multiply(t, t, out=q)
            np.multiply(col["c2"][k], x, out=tmp)
            q += tmp
            np.reciprocal(q, out=q)
            for j in range(o):
                re, im, ssq, tsum = acc[j]
                np.multiply(per["b"][j, k], t, out=tmp)
                np.multiply(per["ac"][j, k], x, out=tmp2)
                tmp += tmp2
                tmp *= q
                re += tmp
                np.multiply(per["a"][j, k], t, out=tmp)
                tmp -= per["bc"][j, k]
                tmp *= q
                im += tmp
                np.multiply(per["al"][j, k], x, out=tmp)
                tmp += per["be"][j, k]
                tmp *= q
                ssq += tmp
                np.multiply(per["ga"][j, k], x, out=tmp)
                tmp += per["et"][j, k]
                tmp *= q
                tsum += tmp
        for j in range(o):
            re, im, ssq, tsum = acc[j]
            im *= w
            np.multiply(re, re, out=q)
            np.multiply(im, im, out=tmp)
            q += tmp  # |H|^2
            ssq *= cs
            tsum *= tsum
            tsum *= 2
            ssq += tsum
            with np.errstate(divide="ignore", invalid="ignore"):
                np.divide(ssq, q, out=bound[:, j, lo:lo + step])
            if magnitude:
                np.sqrt(q, out=H[:, j, lo:lo + step])
            else:
                H.real[:, j, lo:lo + step] = re
                H.imag[:, j, lo:lo + step] = im
    np.sqrt(bound, out=bound)
    bound[~form.ok] = np.inf
    bound[np.isnan(bound)] = np.inf
    return H, bound


def modal_response(M: np.ndarray, C: np.ndarray, K: np.ndarray,
                   fk: np.ndarray, fc: np.ndarray, r: np.ndarray,
                   omega: npt.ArrayLike, rtol: float = 1e-10, *,
                   magnitude: bool = False) -> tuple[np.ndarray, int]:
    """Compute the response fast by the pole–residue sum, with a direct-solve fallback per point.

    Points (design, frequency) whose first-order error bound (:func:`modal_form`) exceeds
    ``rtol``, or whose result is not finite, are recomputed with a direct solve of that
    design at that frequency only: typically a few points next to a slow, lightly damped
    pole, whose position LAPACK only guarantees to ``eps ||A||``.

    Parameters and return value as in :func:`direct_response` (``|H|`` if ``magnitude``);
    also returns the number of points recomputed by the direct solve.
    """
    omega = np.asarray(omega, float).ravel()
    form = modal_form(M, C, K, fk, fc, r)
    H, bound = evaluate_modal(form, omega, magnitude=magnitude)
    bad = ~(bound <= rtol).all(axis=1)
    bad |= ~np.isfinite(H).all(axis=1)
    ib, jf = np.nonzero(bad)
    if ib.size:
        H[ib, :, jf] = _solve_points(M, C, K, fk, fc, r, ib, omega[jf], magnitude)
    return H, int(ib.size)


def _solve_points(M: np.ndarray, C: np.ndarray, K: np.ndarray, fk: np.ndarray, fc: np.ndarray,
                  r: np.ndarray, ib: np.ndarray, w: np.ndarray, magnitude: bool) -> np.ndarray:
    """Solve design ``ib[k]`` at ``w[k]`` [rad/s] directly, one point each.

    Returns (k, o), complex, or ``|H|`` if ``magnitude``.
    """
    w = w[:, None, None]
    Z = K[ib] - w**2 * M[ib] + 1j * w * C[ib]
    q = solve_or_nan(Z, (fk[ib] + 1j * w[:, 0] * fc[ib])[..., None])[..., 0]
    Hd = np.einsum("kon,kn->ko", r[ib], q)
    return np.abs(Hd) if magnitude else Hd


# --------------------------------------------------------------------------- sparse products


def _csr(b: np.ndarray) -> tuple:
    """``b`` (2-D) in CSR form ``(b, indptr, indices, data)``, cached by identity."""
    key = (b.__array_interface__["data"][0], b.shape, b.strides)
    csr = _CSR.get(key)
    if csr is None or csr[0] is not b:
        rows, cols = np.nonzero(b)
        indptr = np.searchsorted(rows, np.arange(b.shape[0] + 1)).astype(np.int64)
        csr = (b, indptr, cols.astype(np.int64), np.ascontiguousarray(b[rows, cols], float))
        if len(_CSR) >= 64:
            _CSR.pop(next(iter(_CSR)))
        _CSR[key] = csr
    return csr


def monomial_matmul(pext: np.ndarray, const: np.ndarray, factors: np.ndarray,
                    b: np.ndarray) -> np.ndarray:
    """Multiply ``(const * pext[:, factors].prod(axis=-1)) @ b`` in one compiled pass.

    Bit for bit the two-step numpy form (see :func:`rows_matmul`).
    """
    from seatopt.model import kernels  # deferred: numba's start-up, paid by the fast paths only

    csr = _csr(b)
    return kernels.monomial_rows_matmul(np.ascontiguousarray(pext, float), const,
                                        np.ascontiguousarray(factors, np.int64), csr[1],
                                        csr[2], csr[3], b.shape[1])


def rows_matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Multiply ``a @ b`` for real 2-D arrays, with every row's result independent of ``a``'s height.

    BLAS picks its kernel (and so its rounding) from the shapes, even for a stacked
    product of fixed-height blocks (numpy may merge them into one call), so a design's
    matrices could change with the size of its batch (observed at 16383 against 16384
    designs). Here the product is a compiled loop over ``b``'s non-zero entries (the
    model's scatter matrices are 0/1 with one entry per row), each row summed in a fixed
    order.
    """
    from seatopt.model import kernels  # deferred: numba's start-up, paid by the fast paths only

    csr = _csr(b)
    return kernels.sparse_rows_matmul(np.ascontiguousarray(a, float), csr[1], csr[2], csr[3],
                                      b.shape[1])


_CSR: dict[tuple, tuple] = {}


def _symbolic(pattern: np.ndarray, n: int) -> tuple:
    """Elimination schedule of a bordered ``(n + o, n + 1)`` sparsity pattern.

    Returns ``(entries, steps)``: ``entries`` lists every position that is non-zero or
    fills in; each step ``(k, rows, cols)`` eliminates column ``k`` (natural order, no
    pivoting) from the non-zero ``rows`` below it, updating their non-zero ``cols``.
    """
    P = pattern.copy()
    steps = []
    for k in range(n):
        rows = [i for i in range(k + 1, P.shape[0]) if P[i, k]]
        cols = [j for j in range(k + 1, P.shape[1]) if P[k, j]]
        for i in rows:
            P[i, cols] = True
        steps.append((k, rows, cols))
    return list(zip(*np.nonzero(P), strict=True)), steps


# --------------------------------------------------------------------------- Chebyshev

# Sub-bands of the Chebyshev path: at most _RATIO times as high as they start, at least
# _MIN_WIDTH and at most _WIDTH wide [rad/s], and on a dense grid at most _POINTS grid
# spacings wide. The rounding of the interpolated D and N grows with their dynamic range
# over a sub-band (poles below it, a lightly damped one inside it), and with it the number
# of points next to a resonance whose bound exceeds rtol and that the elimination solves
# instead; the nodes (J eliminations per sub-band) cost about as much as 35 interpolated
# points. The balance, measured on GA populations and random designs (BENCHMARKS.md):
# 4 Hz sub-bands on the 0.05 Hz grid of `seatopt bench`, 2 Hz on the optimiser's 0.0025 Hz
# grid (4 Hz there: 12% of points solved twice; 1 Hz: 7% slower).
_RATIO = 2.0
_WIDTH = 2 * np.pi * 4.0
_MIN_WIDTH = 2 * np.pi * 0.5
_POINTS = 800
# Blocks with more DOFs than this are solved at every point by the sparse elimination:
# a polynomial of degree 2n has too large a dynamic range over any useful sub-band.
_MAX_INTERP_DOFS = 12
_CPLANS: dict[tuple, ChebyshevPlan] = {}


@dataclass
class EvaluatorCounts:
    """What each tier of the fast path solved.

    Counted by the evaluator that owns it (:class:`seatopt.design.problem.Problem`) and
    summed into a run's ``run.json``.

    Attributes
    ----------
    designs : int
        Block-designs evaluated.
    fallback : int
        Of them, recomputed by the per-point elimination throughout.
    points : int
        Points of that elimination; ``point_fallback`` of them sent to LAPACK.
    interp_points : int
        Interpolated points; ``point_fixes`` of them solved by the elimination.
    point_dd : int
        Points of either solved in double-double arithmetic.
    """

    designs: int = 0
    fallback: int = 0
    points: int = 0
    point_fallback: int = 0
    interp_points: int = 0
    point_fixes: int = 0
    point_dd: int = 0

    def add(self, other: EvaluatorCounts | dict) -> EvaluatorCounts:
        """Add ``other``'s counts (another counter or its :meth:`as_dict`) to these."""
        d = other if isinstance(other, dict) else other.as_dict()
        for k in self.as_dict():
            setattr(self, k, getattr(self, k) + int(d.get(k, 0)))
        return self

    def as_dict(self) -> dict[str, int]:
        """Return the counts by field name."""
        return asdict(self)


@dataclass(frozen=True)
class ChebyshevPlan:
    """Design-independent part of the Chebyshev evaluation on one grid, for degree 2n."""

    node_y: np.ndarray  # (S*J,) [rad^2/s^2]
    node_w: np.ndarray  # (S*J,) [rad/s]
    seg_nodes: np.ndarray  # (S+1,)
    seg_pts: np.ndarray  # (S+1,)
    pts: np.ndarray  # (P,) grid indices, sub-band by sub-band
    seg_dst: np.ndarray  # (S,) first grid index of each sub-band's points, if contiguous
    contiguous: bool  # every sub-band's points are consecutive grid points, in order
    xs: np.ndarray  # (P,) mapped coordinate in [-1, 1]
    wpt: np.ndarray  # (P,) [rad/s]
    lebesgue: float
    elim: np.ndarray  # grid indices solved by the per-point elimination
    direct: np.ndarray  # grid indices solved by LAPACK (not finite)


def _edges(lo: float, hi: float, width: float, points: int) -> np.ndarray | None:
    """Return the sub-band edges from ``lo`` to ``hi`` [rad/s]; None if more than ``points``.

    A sparse grid over a wide range (10 points up to 1e300 Hz) would need more sub-bands
    than it has points, most of them empty: its points are then solved one by one.
    """
    edge_list = [lo]
    while edge_list[-1] < hi:
        if len(edge_list) > points + 2:
            return None
        e = edge_list[-1]
        edge_list.append(min(hi, max(e * _RATIO, e + _MIN_WIDTH), e + width))
    return np.array(edge_list if len(edge_list) > 1 else [lo, hi])


def chebyshev_plan(omega: npt.ArrayLike, n: int, interpolate: bool = True) -> ChebyshevPlan:
    """Plan the sub-bands and Chebyshev nodes (``n + 1`` per sub-band, in ``y = w^2``) for ``omega``.

    ``Re D(jw)`` is a polynomial of degree ``n`` in ``y``, ``Im D(jw) / w`` of degree
    ``n - 1``, and so are both parts of ``N = H D`` (``deg N < 2n``): ``n + 1`` values fix
    them exactly. Sub-bands with fewer points than nodes, and every point when
    ``interpolate`` is false, go to the per-point elimination. Cached by grid.
    """
    omega = np.asarray(omega, float).ravel()
    key = (omega.tobytes(), int(n), bool(interpolate))
    if key in _CPLANS:
        return _CPLANS[key]
    J = int(n) + 1
    finite = np.isfinite(omega)
    direct = np.flatnonzero(~finite)
    fin = np.flatnonzero(finite)
    elim, segs = [], []
    edges: np.ndarray | None = None
    if fin.size and interpolate:
        wabs = np.abs(omega[fin])
        lo, hi = float(wabs.min()), float(wabs.max())
        steps = np.diff(np.unique(wabs))
        width = _WIDTH
        if steps.size:
            width = min(_WIDTH, max(_MIN_WIDTH, _POINTS * float(np.median(steps))))
        edges = _edges(lo, hi, width, fin.size)
    if fin.size and interpolate and edges is not None:
        which = np.clip(np.searchsorted(edges[1:-1], wabs, side="right"), 0, len(edges) - 2)
        # a last sub-band too short for its nodes joins the one before
        if len(edges) > 2 and np.count_nonzero(which == len(edges) - 2) <= J:
            which[which == len(edges) - 2] = len(edges) - 3
        for i in range(len(edges) - 1):
            idx = fin[which == i]
            if idx.size <= J or np.ptp(omega[idx] ** 2) <= 1e-9 * max(omega[idx].max() ** 2, 1.0):
                elim.append(idx)
            else:
                segs.append(idx)
    elif fin.size:
        elim.append(fin)  # no interpolation, or a grid too sparse for sub-bands
    from seatopt.model.kernels import chebyshev_points  # deferred: numba's start-up

    xq, _ = chebyshev_points(J)  # the kernel's coefficients are generated for these points
    ny, xs = [], []  # per sub-band its nodes in y, its points' mapped coordinates
    for idx in segs:
        y = omega[idx] ** 2
        a, b = float(y.min()), float(y.max())
        ny.append((a + b) / 2 + (b - a) / 2 * xq)
        xs.append((2 * y - (a + b)) / (b - a))
    def cat(v: list[np.ndarray]) -> np.ndarray:
        return (np.concatenate(v) if v else np.zeros(0))
    pts = cat(segs).astype(np.int64)
    sp = np.concatenate([[0], np.cumsum([i.size for i in segs])]).astype(np.int64)
    contiguous = all(np.array_equal(i, np.arange(i[0], i[0] + i.size)) for i in segs)
    dst = np.array([i[0] for i in segs] if contiguous else sp[:-1], np.int64)
    plan = ChebyshevPlan(
        cat(ny), np.sqrt(cat(ny)), J * np.arange(len(segs) + 1, dtype=np.int64), sp, pts, dst,
        bool(contiguous), cat(xs), np.abs(omega[pts]),
        float(1 + 2 / np.pi * np.log(J + 1)), np.sort(cat(elim)).astype(np.int64), direct)
    if len(_CPLANS) >= 32:
        _CPLANS.pop(next(iter(_CPLANS)))
    _CPLANS[key] = plan
    return plan


# The kernels' schedule arguments: piv, ell_ptr, ell_pos, upd_ptr, upd_tgt, upd_src, diag, corner
Schedule = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                 np.ndarray]


def _schedule(pattern: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, *Schedule]:
    """Flatten the elimination schedule of :func:`_symbolic` into integer arrays for the kernels.

    Returns ``(rows, cols, piv, ell_ptr, ell_pos, upd_ptr, upd_tgt, upd_src, diag,
    corner)``: stored entries, and per step the pivot, the rows below it (their entry in
    the pivot column) and, per row, the entries updated and their sources in the pivot row.
    """
    entries, steps = _symbolic(pattern, n)
    pos = {e: i for i, e in enumerate(entries)}
    piv, ell_ptr, ell_pos, upd_ptr, tgt, src = [], [0], [], [0], [], []
    for k, below, right in steps:
        piv.append(pos[k, k])
        for i in below:
            ell_pos.append(pos[i, k])
            for j in right:
                tgt.append(pos[i, j])
                src.append(pos[k, j])
            upd_ptr.append(len(tgt))
        ell_ptr.append(len(ell_pos))
    o = pattern.shape[0] - n
    def arr(v: list[int]) -> np.ndarray:
        return (np.array(v, np.int64))
    rows, cols = np.array(entries).T
    return (rows, cols, arr(piv), arr(ell_ptr), arr(ell_pos), arr(upd_ptr), arr(tgt), arr(src),
            arr([pos[i, i] for i in range(n)]), arr([pos[n + j, n] for j in range(o)]))


def _entries(M: np.ndarray, C: np.ndarray, K: np.ndarray,
             fk: np.ndarray, fc: np.ndarray, r: np.ndarray
             ) -> tuple[np.ndarray, EntryLayout]:
    """Store the bordered matrix's entries per design, with the elimination schedule.

    The pattern: the entries non-zero in any design of the batch.
    """
    B, n, _ = M.shape
    o = r.shape[1]
    X = np.zeros((n + o, n + 1, B, 3))
    for c, mat in enumerate((K, C, M)):
        X[:n, :n, :, c] = mat.transpose(1, 2, 0)
    X[:n, n, :, 0], X[:n, n, :, 1] = fk.T, fc.T
    X[n:, :n, :, 0] = r.transpose(1, 2, 0)
    pattern = np.any(X != 0, axis=(2, 3))
    layout = entry_layout(pattern, n)
    vals = np.ascontiguousarray(X[layout.rows, layout.cols].transpose(2, 1, 0))  # (3, B, E)
    return vals, layout


@dataclass(frozen=True)
class EntryLayout:
    """The stored entries of a bordered ``(n + o, n + 1)`` pattern, and their elimination schedule.

    The pattern is ``[[Z, f], [r, 0]]``; the schedule is :func:`_schedule`'s.
    """

    n: int
    o: int
    rows: np.ndarray  # (E,) row of each stored entry
    cols: np.ndarray  # (E,) column of each stored entry
    sched: Schedule  # piv, ell_ptr, ell_pos, upd_ptr, upd_tgt, upd_src, diag, corner

    def dense(self, vals: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                               np.ndarray, np.ndarray]:
        """Rebuild ``M, C, K, fk, fc, r`` of designs given by their entries ``vals`` (3, B, E).

        For the rare fallbacks to the direct solve.
        """
        n, o, B = self.n, self.o, vals.shape[1]
        X = np.zeros((3, B, n + o, n + 1))
        X[:, :, self.rows, self.cols] = vals
        K, C, M = X[0, :, :n, :n], X[1, :, :n, :n], X[2, :, :n, :n]
        return (np.ascontiguousarray(M), np.ascontiguousarray(C), np.ascontiguousarray(K),
                X[0, :, :n, n].copy(), X[1, :, :n, n].copy(), X[0, :, n:, :n].copy())


_LAYOUTS: dict[bytes, EntryLayout] = {}


def entry_layout(pattern: np.ndarray, n: int) -> EntryLayout:
    """Lay out a bordered pattern's stored entries (its corners always stored).

    Cached by pattern: the schedule (:func:`_schedule`) is made once per pattern.
    """
    pattern = np.array(pattern, bool)
    pattern[n:, n] = True  # the corner is always stored (zero if no path to the output)
    key = pattern.tobytes() + bytes(pattern.shape) + bytes([n])
    if key not in _LAYOUTS:
        sched = _schedule(pattern, n)
        _LAYOUTS[key] = EntryLayout(int(n), pattern.shape[0] - n, sched[0], sched[1], sched[2:])
    return _LAYOUTS[key]


def chebyshev_response(M: np.ndarray, C: np.ndarray, K: np.ndarray,
                       fk: np.ndarray, fc: np.ndarray, r: np.ndarray,
                       omega: npt.ArrayLike, rtol: float = 1e-10, *, magnitude: bool = False,
                       interpolate: bool | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Interpolate the response by exact Chebyshev interpolation of ``N`` and ``D`` in ``w^2`` (compiled).

    Parameters
    ----------
    M, C, K, fk, fc, r, omega
        As in :func:`direct_response`.
    rtol : float
        Points whose interpolation bound exceeds it are solved by the per-point
        elimination; points of the per-point elimination above it are solved again in
        double-double arithmetic, and points above it even then go to the direct solve.
    magnitude : bool
        Return ``|H|``.
    interpolate : bool, optional
        Interpolate (default for blocks of at most ``_MAX_INTERP_DOFS`` DOFs) or solve
        every point by the sparse elimination.

    Returns
    -------
    H : ndarray, shape (B, o, F)
        Complex, or ``|H|`` if ``magnitude``.
    bound : ndarray, shape (B, o)
        First-order estimate of the relative error (maximum over the points): for an
        interpolated point, Horner's and the coefficients' rounding plus node values off
        by their running error estimate times the Lebesgue constant, over ``|D|`` and
        ``|N|`` at the point; for a point solved by the elimination (in double or in
        double-double arithmetic), that elimination's running error estimate. Points of
        the per-point elimination (``interpolate`` false) are exact here (their own check
        sends them on to the direct solve).
    """
    vals, layout = _entries(M, C, K, fk, fc, r)
    return entries_response(vals, layout, omega, rtol, magnitude=magnitude,
                            interpolate=interpolate)


def entries_response(vals: np.ndarray, layout: EntryLayout, omega: npt.ArrayLike, rtol: float = 1e-10, *,
                     magnitude: bool = False, interpolate: bool | None = None,
                     counts: EvaluatorCounts | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Compute :func:`chebyshev_response` of designs given by their stored entries.

    Parameters
    ----------
    vals : ndarray, shape (3, B, E)
        Per design, the stiffness, damping and mass parts of each stored entry of
        ``layout`` (SI units; the force and output entries in the stiffness and damping
        parts).
    layout : EntryLayout
    omega, rtol, magnitude, interpolate
        As in :func:`chebyshev_response`.
    counts : EvaluatorCounts, optional
        Where to count what each tier solved.
    """
    from seatopt.model import kernels  # deferred: numba's start-up, paid by the fast paths only

    c = EvaluatorCounts() if counts is None else counts

    omega = np.asarray(omega, float).ravel()
    n, o, B = layout.n, layout.o, vals.shape[1]
    sched = layout.sched
    # C order, always: one compiled specialisation, whatever the caller's layout
    vals = np.ascontiguousarray(vals, float)
    interpolate = n <= _MAX_INTERP_DOFS if interpolate is None else interpolate
    plan = chebyshev_plan(omega, n, interpolate)
    H = np.empty((B, o, omega.size), float if magnitude else complex)
    bound = np.zeros((B, o))
    dense = None
    with np.errstate(all="ignore"):
        if plan.pts.size:
            out = H if plan.contiguous else np.empty((B, o, plan.pts.size), H.dtype)
            kern = kernels.chebyshev_kernel(n + 1, o, magnitude, sched, vals.shape[2])
            fixed = np.zeros((B, 2), np.int64)
            kern(vals[0], vals[1], vals[2], plan.node_y, plan.node_w, plan.seg_nodes,
                 plan.seg_pts, plan.seg_dst, plan.xs, plan.wpt,
                 plan.lebesgue, float(rtol), *sched, out, bound, fixed)
            c.interp_points += B * plan.pts.size
            c.point_fixes += int(fixed[:, 0].sum())
            c.point_dd += int(fixed[:, 1].sum())
            if not plan.contiguous:
                H[:, :, plan.pts] = out
        if plan.elim.size:
            w = np.abs(omega[plan.elim])
            bpt = np.empty((B, w.size))
            Hr = np.empty((B, o, w.size))
            Hi = np.empty((B, o, w.size)) if not magnitude else Hr
            dd = np.zeros(B, np.int64)
            kernels.elimination_kernel(vals[0], vals[1], vals[2], w * w, w, *sched,
                                       magnitude, float(rtol), Hr, Hi, bpt, dd)
            c.point_dd += int(dd.sum())
            if magnitude:
                H[:, :, plan.elim] = Hr
            else:
                sign = np.where(omega[plan.elim] < 0, -1.0, 1.0)  # H(-jw) = conj H(jw)
                H[:, :, plan.elim] = Hr + 1j * (sign * Hi)
            ib, jp = np.nonzero(~(bpt <= rtol))
            c.points += bpt.size
            c.point_fallback += ib.size
            if ib.size:
                dense = layout.dense(vals)
                jf = plan.elim[jp]
                H[ib, :, jf] = _solve_points(*dense, ib, omega[jf], magnitude)
    if plan.pts.size and not magnitude and omega[plan.pts].min() < 0:
        neg = plan.pts[omega[plan.pts] < 0]
        H[:, :, neg] = H[:, :, neg].conj()
    static = np.flatnonzero(omega == 0)
    for idx in (plan.direct, static):
        # Not finite: the direct solve, as the reference treats it. At w = 0 a design with
        # a free body (a singular K) has no response: the sparse elimination skips the
        # zero force there and would report 0; the direct solve says NaN, as the
        # reference does, so that it is refused or penalised, never stored.
        if idx.size:
            dense = layout.dense(vals) if dense is None else dense
            Hd = direct_response(*dense, omega[idx])
            H[:, :, idx] = np.abs(Hd) if magnitude else Hd
    bound[~np.isfinite(bound)] = np.inf
    return H, bound


def fast_entries(vals: np.ndarray, layout: EntryLayout, omega: npt.ArrayLike, rtol: float = 1e-10, *,
                 magnitude: bool = False,
                 counts: EvaluatorCounts | None = None) -> tuple[np.ndarray, int]:
    """Take the fast path for designs given by their stored entries (see :func:`entries_response`).

    Compiled Chebyshev interpolation; points whose error bound exceeds ``rtol`` solved by
    the per-point sparse elimination (in double-double arithmetic where its own bound
    exceeds ``rtol``); designs whose bound still exceeds it (or that are not finite) by
    the per-point elimination throughout (and from there, per point, by the direct
    solve). What each tier solved is counted into ``counts``.

    Returns
    -------
    H : ndarray, shape (B, o, F)
        Complex, or ``|H|`` if ``magnitude``.
    n_left : int
        The number of designs that left the interpolation.
    """
    omega = np.asarray(omega, float).ravel()
    B = vals.shape[1]
    if B == 0:
        return np.zeros((0, layout.o, omega.size), float if magnitude else complex), 0
    c = EvaluatorCounts() if counts is None else counts
    H, bound = entries_response(vals, layout, omega, rtol, magnitude=magnitude, counts=counts)
    # (the kernel's maximum of the estimates is a fast-math reduction that may drop a
    # NaN: the response itself is checked too)
    bad = ~np.all(bound <= rtol, axis=1) | ~np.isfinite(H.reshape(B, -1).sum(axis=1))
    c.designs += B
    c.fallback += int(bad.sum())
    if bad.any():
        sub = np.ascontiguousarray(vals[:, bad])
        H[bad], _ = entries_response(sub, layout, omega, rtol, magnitude=magnitude,
                                     interpolate=False, counts=counts)
        still = ~np.all(np.isfinite(H[bad]), axis=(1, 2))
        if still.any():  # not finite after the elimination: the modal form decides
            ib = np.flatnonzero(bad)[still]
            dense = layout.dense(np.ascontiguousarray(vals[:, ib]))
            H[ib], _ = modal_response(*dense, omega, rtol, magnitude=magnitude)
    return H, int(bad.sum())
