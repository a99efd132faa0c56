"""Figures: transmissibility curves, nominal against optimal (paper Figures 3–8)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from seatopt.run.store import atomic_open  # noqa: E402

LABELS = {"sth_x": "horizontal STH$_x$ = |(X8 + l\u0398)/Xb|", "sth": "vertical STH = |X9/Z0|"}


def _clusters(x, y, labels: list, table: pd.DataFrame, aggregate: str) -> list:
    """Consecutive points closer than 1.5% of the plot's span, merged under one label
    (``0.1–0.9``), so that nearly equal optima do not print their labels on each other."""
    span_x = np.ptp(table[f"{aggregate}_sth"]) or 1.0
    span_y = np.ptp(table[f"{aggregate}_sth_x"]) or 1.0
    groups: list = []
    for xv, yv, w in zip(x, y, labels, strict=True):
        if groups:
            (x0, y0), ws = groups[-1]
            if abs(xv - x0) < 0.015 * span_x and abs(yv - y0) < 0.015 * span_y:
                ws.append(w)
                continue
        groups.append(((xv, yv), [w]))
    return groups


def sweep_figure(path: Path, table: pd.DataFrame, axes: list[str], *, aggregate: str = "rms",
                 title: str = "") -> Path:
    """A sweep's optima: metrics against the first axis, one line per base experiment
    (and per value of the other axes). When ``objective.w1`` is an axis, the left panel is
    the trade-off between the horizontal and the vertical metric, each point labelled with
    its w1; otherwise it is the best objective.

    Parameters
    ----------
    path : Path
        The PNG to write (atomically).
    table : DataFrame
        ``sweep.parquet``'s rows: the axes' columns, ``experiment``, ``best``, and the
        ``rms_*`` / ``max_*`` metrics.
    axes : list of str
        The swept fields, in the sweep file's order.
    aggregate : str
        Which metrics to show, ``rms`` or ``max``.
    """
    x_field = "objective.w1" if "objective.w1" in axes else axes[0]
    others = [a for a in axes if a != x_field]
    metrics = sorted(c for c in table.columns if c.startswith(f"{aggregate}_"))
    numeric = pd.api.types.is_numeric_dtype(table[x_field])
    levels = {v: i for i, v in enumerate(dict.fromkeys(table[x_field]))}
    fig, axs = plt.subplots(1, 2, figsize=(12, 4.8), constrained_layout=True)
    tradeoff = x_field == "objective.w1" and {f"{aggregate}_sth", f"{aggregate}_sth_x"} <= set(metrics)
    keys = ["experiment", *others]
    for n, (key, g) in enumerate(table.groupby(keys, sort=False)):
        key = key if isinstance(key, tuple) else (key,)
        label = ", ".join([str(key[0]), *(f"{a}={v}" for a, v in zip(others, key[1:], strict=True))])
        color = f"C{n % 10}"
        x = g[x_field].to_numpy(float) if numeric else g[x_field].map(levels).to_numpy(float)
        if tradeoff:
            h, v = g[f"{aggregate}_sth_x"].to_numpy(), g[f"{aggregate}_sth"].to_numpy()
            axs[0].plot(v, h, "o-", color=color, label=label, ms=4, lw=1.2)
            for (xv, yv), ws in _clusters(v, h, g[x_field].tolist(), table, aggregate):
                text = f"{ws[0]:g}" if len(ws) == 1 else f"{ws[0]:g}\u2013{ws[-1]:g}"
                axs[0].annotate(text, (xv, yv), textcoords="offset points", xytext=(4, 3),
                                fontsize=7, color=color)
        else:
            axs[0].plot(x, g["best"], "o-", color=color, label=label, ms=4)
        for m, style in zip(metrics, ("-", "--", ":", "-."), strict=False):
            axs[1].plot(x, g[m], style, marker="o", ms=3, color=color, label=f"{m} {label}")
    if tradeoff:
        axs[0].set_xlabel(f"{aggregate.upper()}(STH), vertical")
        axs[0].set_ylabel(f"{aggregate.upper()}(STH$_x$), horizontal")
        axs[0].set_title("trade-off of the optima (labels: w1)")
    else:
        axs[0].set_xlabel(x_field)
        axs[0].set_ylabel("best objective over seeds")
    axs[1].set_xlabel(x_field)
    axs[1].set_ylabel("at the optimum (best seed)")
    if not numeric:
        for ax in axs[1:] if tradeoff else axs:
            ax.set_xticks(list(levels.values()), [str(v) for v in levels], rotation=20, fontsize=7)
    for ax in axs:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title)
    try:
        with atomic_open(path, "wb") as fh:
            fig.savefig(fh, dpi=110, format="png")
    finally:
        plt.close(fig)
    return path


def curves_figure(path: Path, title: str, series: list[tuple[str, pd.DataFrame, str]],
                  bands: dict[str, tuple[float, float]]) -> Path:
    """Two panels (STH_x, STH) against frequency; one line per (label, curves, style).

    Parameters
    ----------
    path : Path
        The PNG to write (atomically).
    series : list of (label, DataFrame with freq_hz, sth, sth_x, matplotlib style)
    bands : dict
        Output name -> (fmin, fmax) [Hz], shaded.
    """
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    for ax, out in zip(axes, ("sth_x", "sth"), strict=True):
        for label, df, style in series:
            ax.plot(df["freq_hz"], df[out], style, label=label, lw=1.6)
        if out in bands:
            ax.axvspan(*bands[out], color="0.9", zorder=0, label="objective band")
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(LABELS[out])
        ax.set_xlim(df["freq_hz"].min(), df["freq_hz"].max())
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    try:
        with atomic_open(path, "wb") as fh:
            fig.savefig(fh, dpi=110, format="png")
    finally:
        plt.close(fig)
    return path
