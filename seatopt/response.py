"""Frequency response of ``M q'' + C q' + K q = Kb u + Cb u'`` (paper Eq. 1–2).

Pure, vectorised numpy functions over a leading batch axis of designs. Units: matrices
in SI (kg, N*s/m, N/m and their rotational counterparts), angular frequency in rad/s.

Two evaluators compute the same thing:

* :func:`direct_response`, the reference: a batched complex ``numpy.linalg.solve`` of the
  full system at every frequency (Eq. 2).
* :func:`modal_response`, the fast path: one real eigen-decomposition of the first-order
  (state-space) form per design, then the pole–residue sum
  ``H(jw) = sum_k R_k / (jw - p_k)`` at every frequency. Designs whose eigenvector basis
  is too ill-conditioned for the requested accuracy are recomputed by the direct solve.
"""

from __future__ import annotations

import numpy as np

EPS = np.finfo(float).eps


def direct_response(M, C, K, fk, fc, r, omega):
    """Reference response by a direct solve at every frequency.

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
    q = np.linalg.solve(Z, rhs)[..., 0]  # (B, F, n)
    return np.einsum("bon,bfn->bof", r, q)


def state_space(M, C, K, fk, fc):
    """First-order form ``x' = A x + b u`` with ``x = (q, q' - M^-1 fc u)``.

    The shifted velocity absorbs the input's derivative, so ``u'`` is not needed and the
    output ``r @ q`` has no direct feed-through.

    Returns
    -------
    A : ndarray, shape (B, 2n, 2n)
    b : ndarray, shape (B, 2n)
    """
    B, n, _ = M.shape
    MK = np.linalg.solve(M, K)
    MC = np.linalg.solve(M, C)
    b1 = np.linalg.solve(M, fc[..., None])[..., 0]
    b2 = np.linalg.solve(M, fk[..., None])[..., 0] - np.einsum("bij,bj->bi", MC, b1)
    A = np.zeros((B, 2 * n, 2 * n))
    A[:, :n, n:] = np.eye(n)
    A[:, n:, :n] = -MK
    A[:, n:, n:] = -MC
    return A, np.concatenate([b1, b2], axis=1)


def poles_residues(M, C, K, fk, fc, r):
    """Poles and residues of every output.

    Returns
    -------
    poles : ndarray, shape (B, 2n), complex
        Eigenvalues of the state matrix [rad/s].
    residues : ndarray, shape (B, o, 2n), complex
        ``H_j(s) = sum_k residues[:, j, k] / (s - poles[:, k])``.
    cond : ndarray, shape (B,)
        2-norm condition number of the eigenvector matrix, for error control.
    """
    n = M.shape[-1]
    A, b = state_space(M, C, K, fk, fc)
    poles, V = np.linalg.eig(A)
    poles = poles.astype(complex)
    V = V.astype(complex)
    w = np.linalg.solve(V, b.astype(complex)[..., None])[..., 0]  # (B, 2n)
    rv = np.einsum("bon,bnk->bok", r.astype(complex), V[:, :n, :])
    cond = np.linalg.cond(V)
    return poles, rv * w[:, None, :], cond


def evaluate_poles(poles, residues, omega):
    """``sum_k residues_k / (j*omega - poles_k)``, shape (B, o, F)."""
    s = 1j * np.asarray(omega, float)
    terms = residues[:, :, None, :] / (s[None, None, :, None] - poles[:, None, None, :])
    return terms.sum(-1), np.abs(terms).sum(-1)


def modal_response(M, C, K, fk, fc, r, omega, rtol=1e-10):
    """Fast response by the pole–residue sum, with a direct-solve fallback.

    The relative error of the modal sum is bounded, to first order, by
    ``eps * cond(V) * sum_k |R_k / (jw - p_k)| / |H|``: rounding in the eigenvectors,
    amplified by cancellation between modes. Designs where that bound exceeds ``rtol``
    at any frequency are recomputed with :func:`direct_response`.

    Parameters and return value as in :func:`direct_response`; also returns the number of
    designs that fell back to the direct solve.
    """
    poles, res, cond = poles_residues(M, C, K, fk, fc, r)
    H, mag = evaluate_poles(poles, res, omega)
    scale = np.maximum(np.abs(H), 1e-300)
    bound = 16 * EPS * (1 + cond[:, None, None]) * mag / scale
    bad = ~np.all(bound <= rtol, axis=(1, 2)) | ~np.all(np.isfinite(H), axis=(1, 2))
    if bad.any():
        H[bad] = direct_response(M[bad], C[bad], K[bad], fk[bad], fc[bad], r[bad], omega)
    return H, int(bad.sum())
