"""Figures: transmissibility curves (paper Figures 3–8), overlays of designs and runs.

Every figure shows the whole stored range (0.1–20 Hz) on a log-frequency axis, so that a
resonance an optimum pushes below the objective's band is seen; shades the objective's
bands; labels each panel with the output's own definition from the model file; puts the
objective in the title and each curve's seed, objective value and peak in the legend.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only; no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.ticker import FixedLocator, NullFormatter  # noqa: E402

from seatopt.io import atomic_open  # noqa: E402

LOG_TICKS = [0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100]


def save_figure(fig, path: str | Path, *, dpi: int = 110) -> Path:
    """Write ``fig`` as PNG atomically (never a half-written file) and close it."""
    try:
        with atomic_open(path, "wb") as fh:
            fig.savefig(fh, dpi=dpi, format="png")
    finally:
        plt.close(fig)
    return Path(path)


def _unit(unit: str | None) -> str:
    return f" [{unit}]" if unit else ""


def sweep_figure(path: Path, table: pd.DataFrame, axes: list[str], terms: list[str], *,
                 units: dict[str, str] | None = None, title: str = "") -> Path:
    """A sweep's optima against its first swept field: the best objective over seeds (left)
    and the objective's terms at the best seed (right), one line per base experiment (and
    per value of the other axes).

    Parameters
    ----------
    path : Path
        The PNG to write (atomically).
    table : DataFrame
        ``sweep.parquet``'s rows: the axes' columns, ``experiment``, ``best`` and the terms.
    axes : list of str
        The swept fields, in the sweep file's order.
    terms : list of str
        The columns drawn on the right.
    units : dict, optional
        Column -> unit, for the axis labels.
    """
    units = units or {}
    x_field, others = axes[0], axes[1:]
    numeric = pd.api.types.is_numeric_dtype(table[x_field])
    levels = {v: i for i, v in enumerate(dict.fromkeys(table[x_field]))}
    fig, axs = plt.subplots(1, 2, figsize=(12, 4.8), constrained_layout=True)
    for n, (key, g) in enumerate(table.groupby(["experiment", *others], sort=False)):
        key = key if isinstance(key, tuple) else (key,)
        label = ", ".join([str(key[0]), *(f"{a}={v}" for a, v in zip(others, key[1:], strict=True))])
        color = f"C{n % 10}"
        x = g[x_field].to_numpy(float) if numeric else g[x_field].map(levels).to_numpy(float)
        axs[0].plot(x, g["best"], "o-", color=color, label=label, ms=4)
        for m, style in zip(terms, ("-", "--", ":", "-."), strict=False):
            axs[1].plot(x, g[m], style, marker="o", ms=3, color=color, label=f"{m} {label}")
    term_units = {units.get(m) for m in terms}
    axs[0].set_ylabel("best objective over seeds" + _unit(units.get("best")))
    axs[1].set_ylabel("objective terms at the optimum (best seed)"
                      + (_unit(term_units.pop()) if len(term_units) == 1 else ""))
    for ax in axs:
        ax.set_xlabel(x_field + _unit(units.get(x_field)))
        if not numeric:
            ax.set_xticks(list(levels.values()), [str(v) for v in levels], rotation=20, fontsize=7)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title)
    return save_figure(fig, path)


@dataclass
class Curve:
    """One line per output panel: a label, frequencies [Hz] and ``{output: |H|}``."""

    label: str
    freq_hz: np.ndarray
    values: dict[str, np.ndarray]
    style: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass
class Band:
    """An objective band shaded on an output's panel."""

    output: str
    fmin: float
    fmax: float
    text: str = "objective band"


def term_bands(terms: dict[str, Any]) -> list[Band]:
    """The bands of an experiment's frequency terms (``{name: Term}``), to shade on their
    outputs' panels; terms without a band (static, or on their own frequencies) have none."""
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
                  logx: bool = True, dpi: int = 110):
    """One panel per output, one line per curve; written atomically as PNG if ``path``.

    Parameters
    ----------
    path : path or None
        The PNG to write; None only returns the figure.
    curves : sequence of Curve
    outputs : sequence of str
        The panels, left to right.
    ylabels : dict
        Output -> axis label (the model's definition of the output).
    title : str
        Figure title (say what objective the curves optimise).
    bands : sequence of Band
        Shaded frequency ranges [Hz].
    logx : bool
        Log-frequency axis (default), with ticks at 0.1, 0.2, 0.5, 1, 2, 5, 10, 20 Hz.

    Returns
    -------
    matplotlib.figure.Figure (closed if written to ``path``)
    """
    fig, axes = plt.subplots(1, len(outputs), figsize=(6.0 * len(outputs), 5.2),
                             constrained_layout=True, squeeze=False)
    fmin = min(float(np.min(c.freq_hz)) for c in curves)
    fmax = max(float(np.max(c.freq_hz)) for c in curves)
    for ax, out in zip(axes[0], outputs, strict=True):
        for b in bands:
            if b.output == out:
                ax.axvspan(b.fmin, b.fmax, color="0.88", zorder=0, label=b.text)
        for i, c in enumerate(curves):
            if out not in c.values:  # a model without this output
                continue
            y = np.asarray(c.values[out], float)
            style = c.style or f"C{i}-"
            ax.plot(c.freq_hz, y, style, lw=1.5, label=f"{c.label}; {_peak_text(c.freq_hz, y)}")
        if logx and fmin > 0:
            ax.set_xscale("log")
            ax.xaxis.set_major_locator(FixedLocator([t for t in LOG_TICKS if fmin <= t <= fmax]))
            ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}"))
            ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlim(fmin, fmax)
        ax.set_ylim(bottom=0)
        ax.set_xlabel("frequency [Hz]" + (" (log scale)" if logx and fmin > 0 else ""))
        ax.set_ylabel(ylabels.get(out, out))
        ax.grid(alpha=0.3, which="both")
        # Below the panel: a legend inside could cover a peak.
        ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.16), frameon=False)
    fig.suptitle(title, fontsize=11)
    if path is None:
        return fig
    save_figure(fig, path, dpi=dpi)
    return fig


def ylabels_of(*models) -> dict[str, str]:
    """Axis labels from the models' own output definitions: the output's description,
    then its formula; where models define an output differently, each model's formula."""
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


def response_figure(series, path: str | Path | None = None, *, title: str | None = None,
                    bands: Sequence[Band] = (), logx: bool = True):
    """Overlay :class:`~seatopt.model.frequency_response.FrequencyResponse` objects.

    Parameters
    ----------
    series : list of (label, FrequencyResponse)
        One line per design of each response.
    """
    curves, outputs, ylabels = [], [], {}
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


def _log_axis(ax, fmin: float, fmax: float) -> None:
    if fmin > 0:
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(FixedLocator([t for t in LOG_TICKS if fmin <= t <= fmax]))
        ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}"))
        ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlim(fmin, fmax)
    ax.set_xlabel("frequency [Hz]" + (" (log scale)" if fmin > 0 else ""))
    ax.grid(alpha=0.3, which="both")


def target_figure(path: str | Path | None, *, curves: Sequence[tuple[str, np.ndarray, np.ndarray,
                  np.ndarray]], target: dict[str, Any], ylabel: str, title: str, dpi: int = 110):
    """A model's curve against a target curve and its range: modulus (and phase, where the
    target has one) over frequency; written atomically as PNG if ``path``.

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
    _log_axis(ax, fmin, fmax)
    ax.set_ylim(bottom=0)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.16), frameon=False)
    if has_phase:
        ax = axes[0, 1]
        ax.plot(tf, target["phase"], "ko", ms=3.5, label=f"{target['label']}: phase")
        for i, (label, f, _, ph) in enumerate(curves):
            ax.plot(f, np.degrees(np.unwrap(np.radians(ph))), f"C{i}-", lw=1.5, label=label)
        _log_axis(ax, fmin, fmax)
        ax.set_ylabel("phase [deg] (a lag is negative)")
        ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.16), frameon=False)
    fig.suptitle(title, fontsize=11)
    if path is None:
        return fig
    save_figure(fig, path, dpi=dpi)
    return fig
