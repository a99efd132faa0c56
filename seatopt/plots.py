"""Figures: transmissibility curves, nominal against optimal (paper Figures 3–8)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display needed
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from seatopt.run.store import atomic_open  # noqa: E402

LABELS = {"sth_x": "horizontal STH$_x$ = |(X8 + l\u0398)/Xb|", "sth": "vertical STH = |X9/Z0|"}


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
