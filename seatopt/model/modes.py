"""Damped modes of a model: the state-space eigenproblem of ``M q'' + C q' + K q = 0``.

With ``M = L L^T`` (Cholesky) and ``p = L^T q`` the free motion is ``x' = A x`` with
``x = (p, p')`` and

    A = [[0, I], [-L^-1 K L^-T, -L^-1 C L^-T]]    [1/s],

whose eigenvalues ``lambda`` are those of ``M s^2 + C s + K`` (the coordinates change
the eigenvectors, not the eigenvalues; ``q = L^-T p``). It is solved per uncoupled
block of DOFs (:attr:`Model.blocks`), so a mode's shape is exactly 0 on the DOFs of the
other blocks. Per design:

- a complex pair ``lambda, conj(lambda)`` is one **underdamped** mode, reported once
  (the member with ``Im(lambda) > 0``): damped natural frequency ``Im(lambda) / 2 pi``,
  undamped natural frequency ``|lambda| / 2 pi``, damping ratio ``-Re(lambda) / |lambda|``;
- a real eigenvalue is an **overdamped** decay (``lambda < 0``, no oscillation: damped
  frequency 0, ratio 1 by the same formula), reported as such, one entry each;
- ``Re(lambda) > 0`` is **unstable** (e.g. a head too heavy for its neck against
  gravity), and ``lambda = 0`` a **rigid** motion with no restoring stiffness.

Entries are sorted by undamped natural frequency ``|lambda|``. Mode shapes are the
eigenvectors over the named DOFs, divided by their entry of largest modulus (that entry
is exactly 1; the others are complex: modulus and phase relative to it). The DOFs may
mix units (m, rad), so "largest" compares numbers in SI units.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

if TYPE_CHECKING:  # annotations only: core imports this module (Model.describe)
    from seatopt.model.core import Model

_RIGID_TOL = 1e-10  # |lambda| below this fraction of the largest |lambda| is 0


@dataclass(frozen=True, eq=False, repr=False)
class DampedModes:
    """Damped modes of a batch of designs, padded to ``2 n`` entries per design.

    Attributes
    ----------
    model : str
        The model's name.
    dofs : list of str
        The DOFs, in the order of the mode shapes' last axis.
    units : dict
        DOF -> unit (``m`` or ``rad``).
    eigenvalues : ndarray, shape (B, 2n), complex
        The reported eigenvalues [rad/s], sorted by modulus; NaN past :attr:`count`.
    shapes : ndarray, shape (B, 2n, n), complex
        Mode shapes, largest entry 1; NaN past :attr:`count`.
    count : ndarray, shape (B,), int
        Number of entries of each design (``n`` when every mode is underdamped).
    kinds : ndarray, shape (B, 2n), object
        ``underdamped``, ``overdamped``, ``unstable``, ``rigid``, or ``""`` past
        :attr:`count`.
    """

    model: str
    dofs: list[str]
    units: dict[str, str]
    eigenvalues: np.ndarray
    shapes: np.ndarray
    count: np.ndarray
    kinds: np.ndarray

    @property
    def damped_frequency_hz(self) -> np.ndarray:
        """``Im(lambda) / 2 pi`` [Hz], shape (B, 2n): 0 for a real eigenvalue."""
        return self.eigenvalues.imag / (2 * np.pi)

    @property
    def undamped_frequency_hz(self) -> np.ndarray:
        """``|lambda| / 2 pi`` [Hz], shape (B, 2n)."""
        return np.abs(self.eigenvalues) / (2 * np.pi)

    @property
    def damping_ratio(self) -> np.ndarray:
        """``-Re(lambda) / |lambda|`` [1], shape (B, 2n); NaN for a rigid motion."""
        mod = np.abs(self.eigenvalues)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(mod > 0, -self.eigenvalues.real / mod, np.nan)

    @property
    def decay_rate(self) -> np.ndarray:
        """``-Re(lambda)`` [1/s], shape (B, 2n): the amplitude decays as ``exp(-rate t)``."""
        return -self.eigenvalues.real

    def design(self, b: int = 0) -> pd.DataFrame:
        """Tabulate the modes of one design (see :meth:`to_pandas`)."""
        df = self.to_pandas()
        return df[df["design"] == b].drop(columns="design").reset_index(drop=True)

    def to_pandas(self) -> pd.DataFrame:
        """One row per design and mode.

        Columns ``design``, ``mode`` (1-based, by frequency), ``kind``,
        ``frequency_hz`` (damped), ``undamped_frequency_hz``, ``damping_ratio``,
        ``decay_rate_1_s``, then per DOF ``<dof>_magnitude`` (its unit per unit of the
        largest entry) and ``<dof>_phase_deg``.
        """
        rows = []
        fd, fn, zeta = self.damped_frequency_hz, self.undamped_frequency_hz, self.damping_ratio
        for b in range(self.eigenvalues.shape[0]):
            for k in range(int(self.count[b])):
                row = {"design": b, "mode": k + 1, "kind": self.kinds[b, k],
                       "frequency_hz": fd[b, k], "undamped_frequency_hz": fn[b, k],
                       "damping_ratio": zeta[b, k], "decay_rate_1_s": self.decay_rate[b, k]}
                for i, d in enumerate(self.dofs):
                    v = self.shapes[b, k, i]
                    row[f"{d}_magnitude"] = abs(v)
                    row[f"{d}_phase_deg"] = float(np.degrees(np.angle(v))) if v != 0 else 0.0
                rows.append(row)
        return pd.DataFrame(rows)

    def to_records(self, b: int = 0) -> list[dict]:
        """List the modes of one design as plain JSON-ready dicts (for ``describe --json``).

        Each has ``mode``, ``kind``, ``frequency_hz``, ``undamped_frequency_hz``,
        ``damping_ratio``, ``decay_rate_1_s`` and ``shape``
        ``{dof: {"magnitude", "phase_deg", "unit"}}``. A number that does not apply is
        None (JSON ``null``): the frequency of an overdamped decay, the damping ratio of
        a rigid motion; JSON has no NaN.
        """
        df = self.design(b)
        out = []
        for _, r in df.iterrows():
            rec: dict[str, Any] = {k: (None if isinstance(r[k], float) and not np.isfinite(r[k]) else r[k])
                   for k in ("mode", "kind", "frequency_hz", "undamped_frequency_hz",
                             "damping_ratio", "decay_rate_1_s")}
            rec["mode"] = int(rec["mode"])
            if rec["kind"] == "overdamped":  # a real decay: no frequency of oscillation
                rec["frequency_hz"] = None
            if rec["decay_rate_1_s"] == 0:  # -0.0 of a rigid motion: 0
                rec["decay_rate_1_s"] = 0.0
            rec["shape"] = {d: {"magnitude": float(r[f"{d}_magnitude"]),
                                "phase_deg": float(r[f"{d}_phase_deg"]), "unit": self.units[d]}
                            for d in self.dofs}
            out.append({k: (float(v) if isinstance(v, np.floating) else v) for k, v in rec.items()})
        return out

    def text(self, b: int = 0) -> str:
        """Write the modes of design ``b`` as plain text (for ``seatopt describe``).

        Per mode its kind, damped and undamped frequency [Hz], damping ratio and the DOFs
        of the shape with a modulus of at least 0.1, largest first
        (``z5 1.00, z4 0.06/-12``: modulus/phase in degrees).
        """
        lines = ["damped modes (state space; sorted by undamped frequency):",
                 "  mode  kind          f_d [Hz]  f_n [Hz]  zeta    shape (|v|/phase deg)"]
        fd, fn, zeta = self.damped_frequency_hz[b], self.undamped_frequency_hz[b], self.damping_ratio[b]
        for k in range(int(self.count[b])):
            v = self.shapes[b, k]
            order = [i for i in np.argsort(-np.abs(v), kind="stable") if abs(v[i]) >= 0.1]
            shape = ", ".join(f"{self.dofs[i]} {abs(v[i]):.2f}" +
                              ("" if abs(np.angle(v[i])) < 1e-9 else f"/{np.degrees(np.angle(v[i])):.0f}")
                              for i in order)
            lines.append(f"  {k + 1:4d}  {self.kinds[b, k]:12s}  {fd[k]:8.3f}  {fn[k]:8.3f}  "
                         f"{zeta[k]:6.3f}  {shape}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        """Show the model, the number of designs and design 0's frequencies and damping."""
        b = self.eigenvalues.shape[0]
        first = ", ".join(f"{f:.3g} Hz ({z:.2f})" for f, z in
                          zip(self.damped_frequency_hz[0, :self.count[0]],
                              self.damping_ratio[0, :self.count[0]], strict=True))
        return f"DampedModes({self.model!r}, {b} design(s); design 0: {first})"


def _block_modes(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solve one block's state matrix in mass-normalised coordinates.

    Returns its eigenvalues (B, 2m) [rad/s] and the DOF parts of its eigenvectors
    (B, m, 2m).
    """
    B, m, _ = M.shape
    Li = np.linalg.inv(np.linalg.cholesky(M))
    li_t = np.swapaxes(Li, 1, 2)
    A = np.zeros((B, 2 * m, 2 * m))
    A[:, :m, m:] = np.eye(m)
    A[:, m:, :m] = -(Li @ K @ li_t)
    A[:, m:, m:] = -(Li @ C @ li_t)
    lam, V = np.linalg.eig(A)
    return lam.astype(complex), np.einsum("bij,bjk->bik", li_t, V[:, :m, :].astype(complex))


def damped_modes(model: Model, P: np.ndarray | None = None) -> DampedModes:
    """Compute the damped modes of a batch of designs.

    Parameters
    ----------
    model : Model
    P : ndarray, shape (B, P), optional
        Parameter rows (:meth:`Model.params`); nominal if omitted.

    Returns
    -------
    DampedModes
        Per design, every underdamped mode once and every real eigenvalue, sorted by
        undamped natural frequency [Hz] (see the module docstring).

    Raises
    ------
    ModelError
        An inadmissible design (as :meth:`Model.assemble`).
    """
    mats = model.assemble(P)
    B, n, _ = mats.M.shape
    lams, vecs = [], []
    for block in model.blocks:  # structurally uncoupled: shapes are exactly 0 elsewhere
        ix = np.ix_(np.arange(B), block, block)
        lam_b, q_b = _block_modes(mats.M[ix], mats.C[ix], mats.K[ix])
        q = np.zeros((B, n, lam_b.shape[1]), complex)
        q[:, block] = q_b
        lams.append(lam_b)
        vecs.append(q)
    lam, q = np.concatenate(lams, axis=1), np.concatenate(vecs, axis=2)
    norm = np.max(np.abs(lam), axis=1, keepdims=True)
    keep = lam.imag >= 0  # one of each conjugate pair, every real eigenvalue
    order = np.argsort(np.where(keep, np.abs(lam), np.inf), axis=1, kind="stable")
    lam = np.take_along_axis(lam, order, axis=1)
    q = np.take_along_axis(q, order[:, None, :], axis=2)
    count = keep.sum(axis=1)
    valid = np.arange(2 * n)[None, :] < count[:, None]
    big = np.argmax(np.abs(q), axis=1)  # (B, 2n)
    pivot = np.take_along_axis(q, big[:, None, :], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        shapes = np.swapaxes(q / pivot, 1, 2)  # (B, 2n, n)
    shapes[np.arange(B)[:, None], np.arange(2 * n)[None, :], big] = 1.0  # exactly 1
    kinds = np.where(np.abs(lam) <= _RIGID_TOL * norm, "rigid",
                     np.where(lam.real > _RIGID_TOL * norm, "unstable",
                              np.where(lam.imag > 0, "underdamped", "overdamped"))).astype(object)
    lam = np.where(valid, lam, np.nan)
    shapes = np.where(valid[..., None], shapes, np.nan)
    kinds = np.where(valid, kinds, "")
    units = {d: c.unit for d, c in model.spec.dofs.items()}
    return DampedModes(model.name, list(model.dofs), units, lam, shapes, count, kinds)
