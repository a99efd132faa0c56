"""Compare results with stored (reference) results, and say what moved.

Used by the test suite against ``runs/reference/`` and available to users who gate their
own changes on stored Parquet results.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from seatopt.design.problem import Problem
from seatopt.io import read_parquet, write_text
from seatopt.run.result import resolve_run
from seatopt.run.runner import curves

__all__ = ["curves", "drift_table", "format_drift", "model_changes", "peak_moves", "recompute_curves",
           "recompute_metrics", "resolve_run", "run_folders", "write_drift"]


def drift_table(stored: pd.DataFrame, fresh: pd.DataFrame, keys: Sequence[str],
                columns: Sequence[str], *, rtol: float, atol: float = 0.0) -> pd.DataFrame:
    """Rows and columns where ``fresh`` differs from ``stored`` beyond the tolerance.

    Returns
    -------
    DataFrame
        One row per moved value: the keys, ``column``, ``stored``, ``fresh``,
        ``abs_change``, ``rel_change``. Empty when nothing moved. Rows present on one side
        only are reported with NaN on the other.
    """
    merged = stored[list(keys) + list(columns)].merge(
        fresh[list(keys) + list(columns)], on=list(keys), how="outer", suffixes=("_stored", "_fresh"),
        indicator=True)
    out = []
    for c in columns:
        a, b = merged[f"{c}_stored"], merged[f"{c}_fresh"]
        if pd.api.types.is_numeric_dtype(a) and pd.api.types.is_numeric_dtype(b):
            av, bv = a.to_numpy(float), b.to_numpy(float)
            moved = ~np.isclose(bv, av, rtol=rtol, atol=atol, equal_nan=True)
        else:
            moved = (a.astype(str) != b.astype(str)).to_numpy()
        moved |= (merged["_merge"] != "both").to_numpy()
        for i in np.flatnonzero(moved):
            sa, sb = merged[f"{c}_stored"].iloc[i], merged[f"{c}_fresh"].iloc[i]
            row = {k: merged[k].iloc[i] for k in keys}
            try:
                d = float(sb) - float(sa)
                rel = d / abs(float(sa)) if float(sa) != 0 else np.inf
            except (TypeError, ValueError):
                d = rel = np.nan
            out.append({**row, "column": c, "stored": sa, "fresh": sb, "abs_change": d,
                        "rel_change": rel})
    return pd.DataFrame(out, columns=list(keys) + ["column", "stored", "fresh", "abs_change",
                                                   "rel_change"])


def recompute_metrics(run_dir: str | Path) -> pd.DataFrame:
    """Recompute the objective and stored metrics from a stored run's optimal variables.

    The run is a stored one, read back.
    """
    run_dir = Path(run_dir)
    exp = resolve_run(run_dir)
    optima = read_parquet(run_dir / "optima.parquet")
    obj = Problem(exp)
    X = optima[exp.names].to_numpy(float)
    m = obj.metrics(X)
    out = pd.DataFrame({"seed": optima["seed"], **m})
    out["objective"] = obj.combine(m)
    return out


def recompute_curves(run_dir: str | Path) -> pd.DataFrame:
    """Recompute the stored curves from the stored optimal variables."""
    run_dir = Path(run_dir)
    return curves(resolve_run(run_dir), read_parquet(run_dir / "optima.parquet"))


def run_folders(root: str | Path) -> list[Path]:
    """Every complete run folder (one with ``run.json``) under ``root``."""
    return sorted(p.parent for p in Path(root).rglob("run.json"))


# --------------------------------------------------------------------------- readable drift

MAX_ROWS = 15  # rows of a drift table printed; the full table goes to a file


def _flatten(obj: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(obj, dict):
        out: dict[str, Any] = {}
        for k, v in obj.items():
            out.update(_flatten(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    return {prefix: obj}


def model_changes(run_dir: str | Path) -> list[str]:
    """List what differs between the model a stored run was made with and the model file now.

    Compares the model specification recorded in the run's ``run.json`` (``model_spec``)
    with the current file, field by field: ``["parameters.m4.value: 20 -> 21"]``. Empty
    when they agree; one explanatory entry when the run recorded no specification.
    """
    run_dir = Path(run_dir)
    info = json.loads((run_dir / "run.json").read_text())
    if "model_spec" not in info:
        return ["(the run records no model specification to compare with)"]
    exp = resolve_run(run_dir)
    old = _flatten(info["model_spec"])
    new = _flatten(exp.model.spec.model_dump(mode="json"))
    out = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key, "(absent)"), new.get(key, "(absent)")
        if a != b:
            out.append(f"{key}: {a} -> {b}")
    return out


def drift_dir(default: str | Path) -> Path:
    """Folder for full drift tables: ``$SEATOPT_DRIFT_DIR`` or ``default``."""
    return Path(os.environ.get("SEATOPT_DRIFT_DIR") or default)


def _num(v: Any) -> str:
    try:
        x = float(v)
    except (TypeError, ValueError):
        return str(v)
    return f"{x:.6g}" if np.isfinite(x) else str(x)


def _pct(v: float) -> str:
    return f"{100 * v:+.3g}%" if np.isfinite(v) else "new/removed"


def write_drift(table: pd.DataFrame, path: str | Path) -> Path:
    """Write a full drift table as CSV (atomically) and return its path."""
    return write_text(path, table.to_csv(index=False))


def format_drift(table: pd.DataFrame, what: str, *, group: Sequence[str] = ("run", "column"),
                 full: Path | None = None, max_rows: int = MAX_ROWS) -> str:
    """Write a drift table as text a person reads.

    A summary line per group, then the rows that moved most (at most ``max_rows``), then
    where the full table is.

    Parameters
    ----------
    table : DataFrame
        Rows of :func:`drift_table` (with extra key columns such as ``run``).
    what : str
        What was compared (first line).
    group : sequence of str
        Columns to summarise by (one line per group: count and largest change).
    full : Path, optional
        Where the full table was written (named in the text).
    """
    if not len(table):
        return f"{what}: nothing moved"
    t = table.copy()
    t["_size"] = t["rel_change"].abs().astype(float).fillna(np.inf)
    group = [g for g in group if g in t.columns]
    lines = [f"{what}: {len(t)} value(s) moved"]
    for key, g in (t.groupby(group, sort=True) if group else [(("all",), t)]):
        top = g.loc[g["_size"].idxmax()]
        where = ", ".join(f"{k}={_num(top[k])}" for k in t.columns
                          if k not in (*group, "stored", "fresh", "abs_change", "rel_change",
                                       "_size"))
        label = " ".join(map(str, key if isinstance(key, tuple) else (key,)))
        lines.append(f"  {label}: {len(g)} moved, most {_num(top['stored'])} -> {_num(top['fresh'])} "
                     f"({_pct(top['rel_change'])}) at {where}")
    shown = t.sort_values("_size", ascending=False, kind="stable").head(max_rows).drop(columns="_size")
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        body = shown.to_string(index=False, float_format=lambda v: f"{v:.6g}")
    lines.append(f"largest {len(shown)} of {len(t)} changes:")
    lines += ["  " + s for s in body.splitlines()]
    if full is not None:
        lines.append(f"full table ({len(t)} rows): {full}")
    return "\n".join(lines)


def curve_peaks(curves_df: pd.DataFrame, outputs: Sequence[str]) -> pd.DataFrame:
    """Peak value and frequency of each stored curve (design, seed, output)."""
    rows = []
    for (design, seed), g in curves_df.groupby(["design", "seed"], sort=True):
        for o in outputs:
            i = g[o].to_numpy().argmax()
            rows.append({"design": design, "seed": seed, "output": o, "peak": float(g[o].iloc[i]),
                         "peak_hz": float(g["freq_hz"].iloc[i])})
    return pd.DataFrame(rows)


def peak_moves(stored: pd.DataFrame, fresh: pd.DataFrame, outputs: Sequence[str], *,
               rtol: float) -> list[str]:
    """One line per curve whose peak moved: ``nominal sth: 2.31 at 4.52 Hz -> 2.28 at 4.47 Hz``."""
    a, b = curve_peaks(stored, outputs), curve_peaks(fresh, outputs)
    m = a.merge(b, on=["design", "seed", "output"], suffixes=("_s", "_f"))
    moved = ~np.isclose(m.peak_f, m.peak_s, rtol=rtol, atol=0) | ~np.isclose(
        m.peak_hz_f, m.peak_hz_s, rtol=0, atol=1e-9)
    return [f"{r.design}{'' if r.seed < 0 else f' seed {r.seed}'} {r.output}: peak {r.peak_s:.4g} at "
            f"{r.peak_hz_s:.3f} Hz -> {r.peak_f:.4g} at {r.peak_hz_f:.3f} Hz"
            for r in m[moved].itertuples()]
