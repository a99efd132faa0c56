"""The ride figure: input and responses in time, running RMS, and the spectra behind a_w."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from seatopt.comfort.metrics import COMFORT_SCALE, ComfortEvaluator  # noqa: E402
from seatopt.comfort.ride import RideResult, running_rms  # noqa: E402
from seatopt.comfort.weighting import weighting_magnitude
from seatopt.plots import Band, Curve, curves_figure, save_figure, ylabels_of  # noqa: E402

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes

    from seatopt.model.core import Model


def ride_figure(path: Path, result: RideResult, ev: ComfortEvaluator | None, P: np.ndarray,
                title: str, window: float = 10.0, model: Model | None = None) -> Path:
    """Draw the ride figure's four panels and write it as a PNG to ``path``.

    Frame input, weighted accelerations and their 1 s running RMS, travel (with a
    nonlinear element's deflection and its end stops), and the weighted PSDs: of the
    spectral computation (``ev``, a linear model) or of the simulated histories (Welch).
    One of ``ev`` and ``model`` is given.

    The time panels show the first ``window`` seconds of the evaluated record when it is
    longer, and say so (the running RMS and the metrics are over all of it).
    """
    import scipy.signal  # deferred: its start-up, for the figure only

    h, s = result.histories, result.summary
    fs = result.info["fs_hz"]
    t = h["t"].to_numpy()
    span = t.size / fs
    sel = t <= window
    shown = (f"all {span:g} s evaluated" if span <= window else
             f"first {window:g} s of {span:g} s evaluated")
    if model is None:
        assert ev is not None  # the caller gives the model or the comfort evaluator
        inputs = [u for u in ev.inputs if f"{u}_disp" in h]
    else:
        inputs = [u for u in model.inputs if f"{u}_disp" in h]
    fig, ax = plt.subplots(2, 2, figsize=(12, 7.5))
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.07, top=0.86, wspace=0.18, hspace=0.34)
    a = ax[0, 0]
    for u in inputs:
        if f"{u}_road" in h:
            a.plot(t[sel], 1e3 * h[f"{u}_road"][sel], color="0.6", lw=0.8,
                   label=f"road under the wheel ({u})")
        a.plot(t[sel], 1e3 * h[f"{u}_disp"][sel], lw=1.2, label=f"seat frame {u}")
    a.set_xlabel("time after the warm-up [s]")
    a.set_ylabel("displacement [mm]")
    a.set_title(f"input ({shown})")
    a.legend(fontsize=8)
    a.grid(alpha=0.3)

    a = ax[0, 1]
    accel = _distinct(h, s[s.metric.isin(["a_w", "seat"])], "measure")
    for _, row in accel.iterrows():
        line, = a.plot(t[sel], h[row.measure][sel], lw=0.6, alpha=0.6)
        rr = running_rms(h[row.measure].to_numpy(), fs)
        tr = t[int(round(fs)) - 1:][: rr.size]
        a.plot(tr[tr <= window], rr[tr <= window], color=line.get_color(), lw=2,
               label=f"{row.measure}: a_w {row.a_w:.3g}, MTVV {row.mtvv:.3g} m/s$^2$, "
                     f"VDV {row.vdv:.3g} m/s$^{{1.75}}$")
    a.set_xlabel("time after the warm-up [s]")
    a.set_ylabel("weighted acceleration [m/s$^2$]")
    a.set_title(f"weighted (thin) and 1 s running RMS (thick), {shown}", fontsize=10)
    a.legend(fontsize=7, loc="lower right")
    a.grid(alpha=0.3)

    a = ax[1, 0]
    _travel_panel(a, h, s, t, sel, model, P)
    a.set_xlabel("time after the warm-up [s]")
    a.set_ylabel("relative displacement [mm]")
    a.set_title(f"travel ({shown})")
    if a.lines:
        a.legend(fontsize=7)
    a.grid(alpha=0.3)

    a = ax[1, 1]
    if ev is not None:
        H = ev.responses(P)
        for name, m in ev.spec.measures.items():
            if m.metric == "a_w":
                a.loglog(ev.freq, ev.output_psd(name, H[name])[0], lw=1.4, label=f"{name} ({m.weighting})")
        for k, u in enumerate(ev.inputs):
            for wname in sorted({m.weighting for m in ev.spec.measures.values() if m.weighting}):
                g = ev.G[k] * weighting_magnitude(wname, ev.freq) ** 2
                a.loglog(ev.freq, np.where(g > 0, g, np.nan), "--", lw=1, label=f"frame {u} ({wname})")
        a.set_xlim(ev.freq[0], ev.freq[-1])
        a.set_title("weighted PSDs (spectral $a_w^2$ = integral over f)")
    else:
        nper = int(min(t.size, round(8 * fs)))  # 8 s segments: 0.125 Hz resolution
        cols = [(r.measure, "-", f"{r.measure} (weighted)") for _, r in accel.iterrows()]
        frames = _distinct(h, s[s.metric == "seat"].assign(frame=lambda d: d.measure + "_frame"),
                           "frame")
        cols += [(r.frame, "--", f"frame under {r.measure} (weighted)") for _, r in frames.iterrows()]
        for col, style, label in cols:
            f, g = scipy.signal.welch(h[col].to_numpy(), fs, nperseg=nper)
            keep = (f >= 0.1) & (f <= min(80.0, fs / 2))
            a.loglog(f[keep], np.where(g[keep] > 0, g[keep], np.nan), style, lw=1.2, label=label)
        a.set_xlim(0.1, min(80.0, fs / 2))
        a.set_title(f"weighted PSDs of the histories (Welch, {nper / fs:g} s segments)")
    a.set_xlabel("frequency [Hz]")
    a.set_ylabel("weighted acceleration PSD [(m/s$^2$)$^2$/Hz]")
    ys = [ln.get_ydata()[np.isfinite(ln.get_ydata())] for ln in a.lines]
    top = max((y.max() for y in ys if y.size), default=1)
    a.set_ylim(top * 1e-6, top * 3)
    if a.lines:
        a.legend(fontsize=7)
    a.grid(alpha=0.3, which="both")
    # the category only where Annex C applies: a seat-surface a_w (ride leaves others empty)
    cats = ", ".join(f"{row.measure} {row.category}" for _, row in accel.iterrows()
                     if row.metric == "a_w" and row.category)
    method = {"simulate": "compiled simulator", "lsim": "linear state space"}.get(
        str(result.info.get("method")), "")
    annex = ("; ISO 2631-1 Annex C at the seat surface (limits "
             + ", ".join(f"{lo:g}" for _, lo, _ in COMFORT_SCALE[1:]) + f" m/s$^2$): {cats}") if cats else ""
    fig.suptitle(f"{title}\n{method}, {result.info.get('warmup_s', 0):g} s warm-up discarded{annex}",
                 fontsize=9)
    return save_figure(fig, path, dpi=100)


def _travel_panel(a: Axes, h: pd.DataFrame, s: pd.DataFrame, t: np.ndarray, sel: np.ndarray,
                  model: Model | None, P: np.ndarray) -> None:
    """Draw the travel measures [mm] and a nonlinear element's deflection with its end stops."""
    for _, row in s[s.metric == "travel"].iterrows():
        a.plot(t[sel], 1e3 * h[row.measure][sel], lw=1,
               label=f"{row.measure}: RMS {1e3 * row.travel_rms:.3g} mm, max {1e3 * row.travel_max:.3g} mm")
    if model is None:
        return
    for e in [e for e in model.nonlinear_elements if f"{e}_deflection" in h]:
        d = h[f"{e}_deflection"].to_numpy()
        line, = a.plot(t[sel], 1e3 * d[sel], lw=1,
                       label=f"{e} deflection: max |.| {1e3 * np.abs(d).max():.3g} mm")
        parts = model.nonlinear_parts(P)
        k = parts.names.index(e)
        if parts.has_stops[k]:
            for lim in (parts.lower[0, k], parts.upper[0, k]):
                a.axhline(1e3 * lim, color=line.get_color(), ls="--", lw=0.9)
            a.plot([], [], color=line.get_color(), ls="--", lw=0.9,
                   label=f"{e} end stops {1e3 * parts.lower[0, k]:.3g} / {1e3 * parts.upper[0, k]:.3g} mm")


def _distinct(h: pd.DataFrame, rows: pd.DataFrame, column: str) -> pd.DataFrame:
    """Keep the rows whose history differs from every earlier one's.

    Column ``column`` names the history; "differs" is beyond 1e-9 of its largest value
    (lsim rounds two equal rows differently); an a_w and a SEAT measure of one location
    share a history.
    """
    keep: list = []
    seen: list[np.ndarray] = []
    for i, name in zip(rows.index, rows[column], strict=True):
        x = h[name].to_numpy()
        if not any(np.allclose(x, y, rtol=0, atol=1e-9 * np.abs(y).max()) for y in seen):
            keep.append(i)
            seen.append(x)
    return rows.loc[keep]


def transmissibility_figure(path: Path, designs: list[tuple[str, Model, np.ndarray]],
                            fmin: float = 0.1, fmax: float = 20.0, bands: Sequence[Band] = ()) -> Path:
    """Draw every output's transmissibility of several designs on a log frequency axis.

    ``bands`` are shaded (none unless given: a comfort spec has no objective bands).

    Drawn by :func:`seatopt.plots.curves_figure` (axis labels from the models' output
    definitions, each curve's peak in the legend). Every curve after the first is dashed
    or dotted, so that two designs with the same response in one direction (a comfort
    optimum that keeps the nominal fore-aft seat) show both lines.
    """
    models = list({id(m): m for _, m, _ in designs}.values())
    outputs = list(dict.fromkeys(o for m in models for o in m.outputs))
    f = np.geomspace(fmin, fmax, 2000)
    curves = []
    for i, (label, model, P) in enumerate(designs):
        fr = model.frequency_response(f, P)
        curves.append(Curve(label, f, {o: fr.magnitude[0, j] for j, o in enumerate(fr.outputs)},
                            style=f"C{i % 10}{('-', '--', '-.', ':')[i % 4]}"))
    names = ", ".join(dict.fromkeys(m.name for m in models))
    curves_figure(path, curves, outputs=outputs, ylabels=ylabels_of(*models), bands=bands,
                  title=f"{names}: transmissibility on {fmin:g}-{fmax:g} Hz", dpi=100)
    return Path(path)
