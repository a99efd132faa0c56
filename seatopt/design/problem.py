"""The seat-design objective: band RMS (paper Eq. 6–7) or band max (Eq. 8) of STH, STH_x."""

from __future__ import annotations

import numpy as np

from seatopt.design.experiment import Resolved

DIRECTIONS = ("horizontal", "vertical")
# Band aggregates per design, over the band's points (axis 1): Eq. 6 and the max of Eq. 8.
AGGREGATES = {
    "rms": lambda m: np.sqrt(np.mean(m**2, axis=1)),
    "max": lambda m: m.max(axis=1),
}


class Problem:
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
        self.base = exp.base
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
            for agg, f in AGGREGATES.items():
                out[f"{agg}_{self.outputs[d]}"] = f(mags[d])
        return out

    def combine(self, metrics: dict[str, np.ndarray]) -> np.ndarray:
        """Eq. 7 or 8 from :meth:`metrics`."""
        agg = self.cfg.aggregate
        return sum(self.cfg.weight(d) * metrics[f"{agg}_{self.outputs[d]}"] for d in DIRECTIONS)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """Objective values (B,), computing only the directions with non-zero weight.

        A design whose response is not finite (a singular system) gets ``inf`` or ``nan``;
        :func:`seatopt.optimize.ga.run_ga` penalises and counts it.
        """
        active = [d for d in DIRECTIONS if self.cfg.weight(d) > 0]
        mags = self.magnitudes(X, active)
        y = np.zeros(np.shape(X)[0])
        for d in active:
            y += self.cfg.weight(d) * AGGREGATES[self.cfg.aggregate](mags[d])
        return y  # non-finite values are penalised and counted by the optimiser
