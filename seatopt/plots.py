"""Figures: transmissibility curves (paper Figures 3–8), overlays of designs and runs.

Every figure shows the whole stored range (0.1–20 Hz) on a log-frequency axis, so that a
resonance an optimum pushes below the objective's band is seen; shades the objective's
bands; labels each panel with the output's own definition from the model file; puts the
objective in the title and each curve's seed, objective value and peak in the legend.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")  # files only; no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.ticker import FixedLocator, NullFormatter  # noqa: E402

from seatopt.io import atomic_open  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from seatopt.model.core import Model
    from seatopt.model.frequency_response import FrequencyResponse

LOG_TICKS = [0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100]


def save_figure(fig: Figure, path: str | Path, *, dpi: int = 110) -> Path:
    """Write ``fig`` as PNG atomically (never a half-written file) and close it."""
    try:
        with atomic_open(path, "wb") as fh:
            fig.savefig(fh, dpi=dpi, format="png")
    finally:
        plt.close(fig)
    return Path(path)


def maybe_save(fig: Figure, path: str | Path | None, dpi: int = 110) -> Figure:
    """Return ``fig``, first written as PNG to ``path`` (:func:`save_figure`) when given."""
    if path is not None:
        save_figure(fig, path, dpi=dpi)
    return fig


def _unit(unit: str | None) -> str:
    return f" [{unit}]" if unit else ""


def panel_grid(n: int, *, width: float, height: float, max_cols: int = 3) -> tuple[Figure, list[Axes]]:
    """Make a figure of ``n`` panels in rows of at most ``max_cols``.

    A row of six is too wide to read at normal size; the unused cells of the last row are
    hidden. ``width`` and ``height`` are one panel's size [in].

    Returns
    -------
    fig, list of Axes
        The figure and its ``n`` panels, row by row.
    """
    cols = min(n, max_cols)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows),
                             constrained_layout=True, squeeze=False)
    flat = list(axes.ravel())
    for ax in flat[n:]:
        ax.set_visible(False)
    return fig, flat[:n]


_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">")


def sweep_figure(path: Path, table: pd.DataFrame, axes: list[str], terms: list[str], *,
                 units: dict[str, str] | None = None, title: str = "",
                 labels: dict[str, str] | None = None, weights: pd.DataFrame | None = None) -> Path:
    """Plot a sweep's optima against its first swept field.

    One panel for the objective at the optimum (best seed, with a bar to the worst seed)
    and one per term of the objective at the best seed; one marker series per base
    experiment (and value of the other axes).

    Every point is an optimisation of its own (another weighting, another parameter): the
    points are a family of optima, not the curve of one design, so they are drawn as
    markers and never joined. A term whose weight is 0 at a point is not optimised there;
    its marker is hollow.

    Parameters
    ----------
    path : Path
        The PNG to write (atomically).
    table : DataFrame
        ``sweep.parquet``'s rows: the axes' columns, ``experiment``, ``best`` (``worst``,
        ``n_seeds``) and the terms.
    axes : list of str
        The swept fields, in the sweep file's order.
    terms : list of str
        The columns drawn in the term panels.
    units : dict, optional
        Column -> unit, for the axis labels.
    labels : dict, optional
        Column -> the quantity it holds (``RMS(sth_x, 1–2 Hz)``), for the axis labels.
    weights : DataFrame, optional
        The weight of each term (columns) at each point (rows of ``table``): hollow
        markers where it is 0.
    """
    units, labels = units or {}, labels or {}
    x_field, others = axes[0], axes[1:]
    numeric = pd.api.types.is_numeric_dtype(table[x_field])
    levels = {v: i for i, v in enumerate(dict.fromkeys(table[x_field]))}
    fig, panels = panel_grid(1 + len(terms), width=5.2, height=4.3)
    seeds = sorted({int(n) for n in table["n_seeds"]}) if "n_seeds" in table else []
    spread = "worst" in table and any(n > 1 for n in seeds)
    idle = False
    for n, (key, g) in enumerate(table.groupby(["experiment", *others], sort=False)):
        key = key if isinstance(key, tuple) else (key,)
        label = ", ".join([str(key[0]), *(f"{a}={v}" for a, v in zip(others, key[1:], strict=True))])
        color, marker = f"C{n % 10}", _MARKERS[n % len(_MARKERS)]
        x = g[x_field].to_numpy(float) if numeric else g[x_field].map(levels).to_numpy(float)
        panels[0].plot(x, g["best"], marker, ls="none", color=color, ms=6, label=label)
        if spread:
            panels[0].vlines(x, g["best"], g["worst"], color=color, lw=1.2, alpha=0.6)
        for ax, m in zip(panels[1:], terms, strict=True):
            w = weights.loc[g.index, m].to_numpy(float) if weights is not None and m in weights \
                else np.ones(len(g))
            on, off = w > 0, w == 0
            idle |= bool(off.any())
            ax.plot(x[on], g[m].to_numpy(float)[on], marker, ls="none", color=color, ms=6, label=label)
            ax.plot(x[off], g[m].to_numpy(float)[off], marker, ls="none", mfc="none", color=color,
                    ms=6, mew=1.3)
    n_seeds = f"best of {seeds[0]} seeds" if len(seeds) == 1 else "best seed"
    panels[0].set_ylabel(f"objective at the optimum ({n_seeds})" + _unit(units.get("best")))
    panels[0].set_title("objective" + ("; bar: best to worst seed" if spread else ""), fontsize=9)
    for ax, m in zip(panels[1:], terms, strict=True):
        first, *rest = labels.get(m, m).split("\n")  # the unit after the quantity
        ax.set_ylabel("\n".join([first + _unit(units.get(m)), *rest]))
        ax.set_title(f"{m} at the optimum (best seed)", fontsize=9)
    for i, ax in enumerate(panels):
        ax.set_xlabel(x_field + _unit(units.get(x_field)))
        if not numeric:
            ax.set_xticks(list(levels.values()), [str(v) for v in levels], rotation=20, fontsize=7)
        ax.grid(alpha=0.3)
        if np.nanmin(table[["best", *terms]].to_numpy(float)) >= 0:
            ax.set_ylim(bottom=0)
        handles, texts = ax.get_legend_handles_labels()
        if i > 0 and idle:
            handles.append(plt.Line2D([], [], marker="o", ls="none", mfc="none", color="0.3"))
            texts.append("hollow: weight 0 at this point, not optimised")
        ax.legend(handles, texts, fontsize=7)
    fig.suptitle((title + "\n" if title else "") + "each point is its own optimum: markers are "
                 "not joined (a family of optima, not one design's curve)", fontsize=10)
    return save_figure(fig, path)


@dataclass
class Curve:
    """One line per output panel: a label, frequencies [Hz] and ``{output: |H|}``."""

    label: str
    freq_hz: np.ndarray
    values: dict[str, np.ndarray]
    style: str | None = None


@dataclass
class Band:
    """An objective band shaded on an output's panel."""

    output: str
    fmin: float
    fmax: float
    text: str = "objective band"


def term_bands(terms: dict[str, Any]) -> list[Band]:
    """List the bands of an experiment's frequency terms (``{name: Term}``) to shade.

    Each is shaded on its output's panels; terms without a band (static, or on their own
    frequencies) have none.
    """
    return [Band(t.output, t.band[0], t.band[1],
                 f"{name} band {t.band[0]:g}–{t.band[1]:g} Hz (weight {t.weight:g})")
            for name, t in terms.items() if t.band is not None]


def _peak_text(f: np.ndarray, y: np.ndarray) -> str:
    if not np.isfinite(y).any():
        return "not finite"
    i = int(np.nanargmax(y))
    return f"peak {y[i]:.3g} at {f[i]:.2f} Hz"


def curves_figure(path: str | Path | None, curves: Sequence[Curve], *, outputs: Sequence[str],
                  ylabels: dict[str, str], title: str, bands: Sequence[Band] = (),
                  logx: bool = True, dpi: int = 110, key: bool = False) -> Figure:
    """One panel per output, one line per curve; written atomically as PNG if ``path``.

    Parameters
    ----------
    path : path or None
        The PNG to write; None only returns the figure.
    curves : sequence of Curve
    outputs : sequence of str
        The panels, left to right in rows of at most three.
    ylabels : dict
        Output -> axis label (the model's definition of the output).
    title : str
        Figure title (say what objective the curves optimise).
    bands : sequence of Band
        Shaded frequency ranges [Hz].
    logx : bool
        Log-frequency axis (default), with ticks at 0.1, 0.2, 0.5, 1, 2, 5, 10, 20 Hz.
    key : bool
        Number the curves: one legend below the figure gives each curve's number and
        label, each panel's legend only the numbers and peaks (for long labels, such as
        compare's, that a legend per panel would repeat and squeeze the panels with).

    Returns
    -------
    matplotlib.figure.Figure (closed if written to ``path``)
    """
    fig, axes = panel_grid(len(outputs), width=6.0, height=5.2)
    fmin = min(float(np.min(c.freq_hz)) for c in curves)
    fmax = max(float(np.max(c.freq_hz)) for c in curves)
    drawn: dict[int, Any] = {}  # curve -> one of its lines
    for ax, out in zip(axes, outputs, strict=True):
        for b in bands:
            if b.output == out:
                ax.axvspan(b.fmin, b.fmax, color="0.88", zorder=0, label=b.text)
        for i, c in enumerate(curves):
            if out not in c.values:  # a model without this output
                continue
            y = np.asarray(c.values[out], float)
            style = c.style or f"C{i}-"
            name = f"[{i + 1}]" if key else f"{c.label};"
            (drawn[i],) = ax.plot(c.freq_hz, y, style, lw=1.5,
                                  label=f"{name} {_peak_text(c.freq_hz, y)}")
        _frequency_axis(ax, fmin, fmax, log=logx)
        ax.set_ylim(bottom=0)
        ax.set_ylabel(ylabels.get(out, out))
        # Below the panel: a legend inside could cover a peak.
        ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.16), frameon=False)
    if key:
        shown = sorted(drawn)
        fig.legend([drawn[i] for i in shown], [f"[{i + 1}] {curves[i].label}" for i in shown],
                   loc="outside lower center", fontsize=8, frameon=False)
    fig.suptitle(title, fontsize=11)
    return maybe_save(fig, path, dpi)


def ylabels_of(*models: Model) -> dict[str, str]:
    """Label the axes from the models' own output definitions.

    The output's description, then its formula; where models define an output
    differently, each model's formula.
    """
    out = {}
    for o in dict.fromkeys(o for m in models for o in m.output_names):
        texts = {m.name: (m.spec.outputs[o].description or o, m.output_label(o) + _unit(m.output_unit(o)))
                 for m in models if o in m.output_names}
        if len(set(texts.values())) == 1:
            out[o] = "\n".join(next(iter(texts.values())))
        else:
            out[o] = f"{o} (per model):\n" + ", ".join(
                f"{n} {t[1].split(' = ', 1)[1]}" for n, t in texts.items())
    return out


def response_figure(series: Sequence[tuple[str, FrequencyResponse]], path: str | Path | None = None,
                    *, title: str | None = None, bands: Sequence[Band] = (),
                    logx: bool = True) -> Figure:
    """Overlay :class:`~seatopt.model.frequency_response.FrequencyResponse` objects.

    Parameters
    ----------
    series : list of (label, FrequencyResponse)
        One line per design of each response.
    """
    curves: list[Curve] = []
    outputs: list[str] = []
    ylabels: dict[str, str] = {}
    for label, fr in series:
        for o in fr.outputs:
            if o not in outputs:
                outputs.append(o)
                ylabels[o] = f"{fr.descriptions.get(o) or o}\n{fr.labels.get(o, o)}" + _unit(fr.units.get(o))
        for b in range(fr.n_designs):
            name = label if fr.n_designs == 1 else f"{label} {fr.designs[b]}".strip()
            curves.append(Curve(name, fr.frequency,
                                {o: fr.magnitude[b, fr.outputs.index(o)] for o in fr.outputs}))
    models = sorted({fr.model for _, fr in series})
    return curves_figure(path, curves, outputs=outputs, ylabels=ylabels, bands=bands, logx=logx,
                         title=title or f"transmissibility of {', '.join(models)}")


def _frequency_axis(ax: Axes, fmin: float, fmax: float, *, log: bool = True) -> None:
    """Label the frequency axis [Hz]; log scale, ticks at :data:`LOG_TICKS`, if ``log`` and ``fmin > 0``."""
    log = log and fmin > 0
    if log:
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(FixedLocator([t for t in LOG_TICKS if fmin <= t <= fmax]))
        ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}"))
        ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlim(fmin, fmax)
    ax.set_xlabel("frequency [Hz]" + (" (log scale)" if log else ""))
    ax.grid(alpha=0.3, which="both")


def target_figure(path: str | Path | None, *, curves: Sequence[tuple[str, np.ndarray, np.ndarray,
                  np.ndarray]], target: dict[str, Any], ylabel: str, title: str,
                  dpi: int = 110) -> Figure:
    """Plot a model's curve against a target curve and its range.

    Modulus (and phase, where the target has one) over frequency; written atomically as
    PNG if ``path``.

    Parameters
    ----------
    path : path or None
    curves : sequence of (label, freq [Hz], modulus, phase [deg])
        The model's curves on a fine grid.
    target : dict
        ``label``, ``frequency`` [Hz], ``modulus``, and optionally ``phase`` [deg],
        ``lower``/``upper`` (the range, shaded), ``outside`` (bool per target point: the
        model's value there leaves the range; marked).
    ylabel : str
        The modulus axis label, with its unit.
    title : str

    Returns
    -------
    matplotlib.figure.Figure (closed if written to ``path``)
    """
    has_phase = target.get("phase") is not None
    fig, axes = plt.subplots(1, 2 if has_phase else 1, figsize=(12.0 if has_phase else 7.0, 5.2),
                             constrained_layout=True, squeeze=False)
    tf = np.asarray(target["frequency"], float)
    fmin = min([float(tf.min())] + [float(np.min(c[1])) for c in curves])
    fmax = max([float(tf.max())] + [float(np.max(c[1])) for c in curves])
    ax = axes[0, 0]
    if target.get("lower") is not None:
        ax.fill_between(tf, target["lower"], target["upper"], color="0.85", zorder=0,
                        label=f"{target['label']}: range")
    ax.plot(tf, target["modulus"], "ko", ms=3.5, label=f"{target['label']}: modulus")
    for i, (label, f, mod, _) in enumerate(curves):
        ax.plot(f, mod, f"C{i}-", lw=1.5, label=f"{label}; {_peak_text(np.asarray(f), np.asarray(mod))}")
    outside = target.get("outside")
    if outside is not None and np.any(outside):
        ax.plot(tf[outside], np.asarray(target["model_at_points"])[outside], "rx", ms=7, mew=1.5,
                label="model outside the range (at the target's points)")
    _frequency_axis(ax, fmin, fmax)
    ax.set_ylim(bottom=0)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.16), frameon=False)
    if has_phase:
        ax = axes[0, 1]
        ax.plot(tf, target["phase"], "ko", ms=3.5, label=f"{target['label']}: phase")
        for i, (label, f, _, ph) in enumerate(curves):
            ax.plot(f, np.degrees(np.unwrap(np.radians(ph))), f"C{i}-", lw=1.5, label=label)
        _frequency_axis(ax, fmin, fmax)
        ax.set_ylabel("phase [deg] (a lag is negative)")
        ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.16), frameon=False)
    fig.suptitle(title, fontsize=11)
    return maybe_save(fig, path, dpi)
