"""A frequency response as an object: named outputs, frequencies, units, designs.

Modelled on python-control's ``FrequencyResponseData`` (``frequency``, ``response``,
``magnitude``, ``phase``, output labels, ``to_pandas()``, ``plot()``), with what a seat
study needs besides: a batch of designs, each output's definition and input, and the
frequency in Hz (the unit of the paper and of ISO 2631-1).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from seatopt.errors import ModelError

if TYPE_CHECKING:
    from matplotlib.figure import Figure


@dataclass(frozen=True, eq=False, repr=False)
class FrequencyResponse:
    """Complex response of named outputs over a frequency grid, for one or more designs.

    Attributes
    ----------
    frequency : ndarray, shape (F,)
        Frequencies [Hz].
    response : ndarray, shape (B, O, F), complex
        Output per unit input amplitude (dimensionless for the seat models: a
        transmissibility is ``abs(response)``), or a biodynamic quantity in its unit
        (apparent mass [kg], impedance [N*s/m], interface force [N/(m/s^2)]).
    outputs : list of str
        Output names, in the order of axis 1.
    labels : dict
        Output name -> its definition from the model file (``"sth_x = |x4 / xb|"``).
    descriptions : dict
        Output name -> the model file's description of it.
    units : dict
        Column name -> unit (``freq_hz``: Hz, each output that of its response over its
        input, :meth:`seatopt.model.core.Model.output_unit`: ``1`` for a transmissibility,
        ``kg`` for an apparent mass).
    model : str
        The model's name.
    designs : list of str
        A label per design (axis 0), e.g. ``"nominal"``, ``"seed 3"``.
    params : DataFrame, optional
        The parameters that differ between or from the nominal designs, one row per design.
    """

    frequency: np.ndarray
    response: np.ndarray
    outputs: list[str]
    labels: dict[str, str]
    descriptions: dict[str, str]
    model: str
    designs: list[str] = field(default_factory=list)
    params: pd.DataFrame | None = None
    units: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        """Check the response's shape; name unnamed designs; default the units."""
        r = np.asarray(self.response)
        if r.ndim != 3 or r.shape[1] != len(self.outputs) or r.shape[2] != len(self.frequency):
            raise ValueError(f"response must have shape (designs, {len(self.outputs)}, "
                             f"{len(self.frequency)}), not {r.shape}")
        if not self.designs:
            object.__setattr__(self, "designs", [f"design {i}" for i in range(r.shape[0])])
        elif len(self.designs) != r.shape[0]:
            raise ModelError(f"{len(self.designs)} design label(s) for {r.shape[0]} design(s)",
                             field="designs", expected=f"{r.shape[0]} label(s)")
        if not self.units:  # the outputs' units are the model's (Model.output_unit)
            object.__setattr__(self, "units", {"freq_hz": "Hz"})

    # ------------------------------------------------------------------ views
    @property
    def magnitude(self) -> np.ndarray:
        """``|response|``, shape (B, O, F), in each output's unit (:attr:`units`).

        The transmissibility [1] of a response output.
        """
        return np.abs(self.response)

    @property
    def phase(self) -> np.ndarray:
        """Phase [rad], shape (B, O, F), in (-pi, pi]."""
        return np.angle(self.response)

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase [deg], shape (B, O, F), in (-180, 180].

        The angle by which the output leads its input (a lag is negative).
        """
        return np.degrees(np.angle(self.response))

    @property
    def n_designs(self) -> int:
        """The number of designs B."""
        return self.response.shape[0]

    def __getitem__(self, output: str) -> np.ndarray:
        """Return the modulus of one output (the transmissibility of a response), in its unit.

        Shape (F,) for one design, else (B, F).
        """
        if output not in self.outputs:
            raise KeyError(f"no output {output!r}; outputs are {', '.join(self.outputs)}")
        m = self.magnitude[:, self.outputs.index(output)]
        return m[0] if self.n_designs == 1 else m

    def select(self, designs: Sequence[int]) -> FrequencyResponse:
        """Return the same response for a subset of the designs (by position)."""
        idx = list(designs)
        return FrequencyResponse(
            self.frequency, self.response[idx], self.outputs, self.labels, self.descriptions,
            self.model, [self.designs[i] for i in idx],
            None if self.params is None else self.params.iloc[idx].reset_index(drop=True),
            self.units)

    def peaks(self) -> pd.DataFrame:
        """Largest modulus of every design and output (in its unit), and where it is."""
        m = self.magnitude
        i = m.argmax(axis=2)
        rows = []
        for b, d in enumerate(self.designs):
            for o, name in enumerate(self.outputs):
                rows.append({"design": d, "output": name, "peak": float(m[b, o, i[b, o]]),
                             "freq_hz": float(self.frequency[i[b, o]])})
        return pd.DataFrame(rows)

    def to_pandas(self, *, phase: bool = True) -> pd.DataFrame:
        """Tabulate the response: one row per (design, frequency).

        Columns ``design``, ``freq_hz``, then per output its modulus (column
        ``<output>``, the transmissibility of a response, in the output's unit) and its
        phase (column ``<output>_phase_deg`` [deg], in (-180, 180]; left out with
        ``phase=False``). The units are in ``DataFrame.attrs["units"]``.
        """
        B, F = self.n_designs, self.frequency.size
        cols: dict[str, Any] = {"design": np.repeat(self.designs, F),
                                "freq_hz": np.tile(self.frequency, B)}
        mag, ph = self.magnitude, self.phase_deg
        units = dict(self.units)
        for o, name in enumerate(self.outputs):
            cols[name] = mag[:, o].ravel()
            if phase:
                cols[f"{name}_phase_deg"] = ph[:, o].ravel()
                units[f"{name}_phase_deg"] = "deg"
        df = pd.DataFrame(cols)
        df.attrs["units"] = units
        df.attrs["model"] = self.model
        return df

    def plot(self, path: Any = None, **kwargs: Any) -> Figure:
        """Plot every output (one panel each), see :func:`seatopt.plots.response_figure`.

        Returns the matplotlib figure; with ``path`` it is also written as PNG.
        """
        from seatopt.plots import response_figure  # deferred: matplotlib's start-up

        return response_figure([(d, self.select([i])) for i, d in enumerate(self.designs)],
                               path=path, **kwargs)

    def __repr__(self) -> str:
        """Show the model, designs, outputs, grid and the first peaks (eight at most)."""
        f = self.frequency
        grid = (f"{f.size} frequencies {f.min():g}–{f.max():g} Hz" if f.size else "no frequencies")
        outs = ", ".join(self.outputs)
        pk = self.peaks()
        lines = [f"FrequencyResponse(model={self.model!r}, {self.n_designs} design(s), "
                 f"outputs [{outs}], {grid})"]
        for r in pk.head(8).itertuples():
            lines.append(f"  {r.design}: {r.output} peak {r.peak:.4g} at {r.freq_hz:.3f} Hz")
        if len(pk) > 8:
            lines.append(f"  ... {len(pk) - 8} more")
        return "\n".join(lines)
