"""The seat-design objective: band RMS (paper Eq. 6–7) or band max (Eq. 8) of STH, STH_x."""

from __future__ import annotations

import numpy as np

from .experiment import Resolved

DIRECTIONS = ("horizontal", "vertical")


class Objective:
    """Vectorised objective for one resolved experiment.

    Parameters
    ----------
    exp : Resolved
        The experiment: model, variables, bands, grid, weights.
    """

    def __init__(self, exp: Resolved) -> None:
        self.exp = exp
        self.model = exp.model
        self.cfg = exp.config.objective
        self.base = exp.model.params(exp.config.model.parameters)[0]
        self.var_index = np.array([exp.model.param_index[n] for n in exp.names])
        self.bands = {d: exp.freq[exp.band_index[d]] for d in DIRECTIONS}
        self.outputs = {d: self.cfg.bands[d].output for d in DIRECTIONS}

    def params(self, X: np.ndarray) -> np.ndarray:
        """Full parameter rows for design variables ``X`` (B, n_var)."""
        P = np.tile(self.base, (X.shape[0], 1))
        P[:, self.var_index] = X
        return P

    def magnitudes(self, X: np.ndarray, directions=DIRECTIONS) -> dict[str, np.ndarray]:
        """|H| on each direction's band, ``{direction: (B, F_band)}``."""
        P = self.params(np.asarray(X, float))
        mags = self.model.band_magnitudes({self.outputs[d]: self.bands[d] for d in directions}, P)
        return {d: mags[self.outputs[d]] for d in directions}

    def metrics(self, X: np.ndarray) -> dict[str, np.ndarray]:
        """RMS (Eq. 6) and max of both outputs in their bands, per design."""
        mags = self.magnitudes(X)
        out = {}
        for d in DIRECTIONS:
            o = self.outputs[d]
            out[f"rms_{o}"] = np.sqrt(np.mean(mags[d] ** 2, axis=1))
            out[f"max_{o}"] = mags[d].max(axis=1)
        return out

    def combine(self, metrics: dict[str, np.ndarray]) -> np.ndarray:
        """Eq. 7 or 8 from :meth:`metrics`."""
        agg = self.cfg.aggregate
        return sum(self.cfg.weight(d) * metrics[f"{agg}_{self.outputs[d]}"] for d in DIRECTIONS)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """Objective values (B,), computing only the directions with non-zero weight.

        A design whose response is not finite (a singular system) gets ``inf`` or ``nan``;
        :func:`seatopt.optimize.run_ga` penalises and counts it.
        """
        active = [d for d in DIRECTIONS if self.cfg.weight(d) > 0]
        mags = self.magnitudes(X, active)
        y = np.zeros(np.shape(X)[0])
        for d in active:
            m = mags[d]
            agg = np.sqrt(np.mean(m**2, axis=1)) if self.cfg.aggregate == "rms" else m.max(axis=1)
            y += self.cfg.weight(d) * agg
        return y  # non-finite values are penalised and counted by the optimiser
