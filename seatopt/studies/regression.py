"""Compare results with stored (reference) results, and say what moved.

Used by the test suite against ``runs/reference/`` and available to users who gate their
own changes on stored Parquet results.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from seatopt.design.experiment import Resolved, load_experiment
from seatopt.design.problem import Problem
from seatopt.run.runner import curves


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


def resolve_run(run_dir: str | Path) -> Resolved:
    """The experiment of a stored run folder, rebuilt from its ``run.json``."""
    info = json.loads((Path(run_dir) / "run.json").read_text())
    cfg = dict(info["config"])
    cfg["output"] = str(Path(run_dir).parent.parent)
    return load_experiment(cfg)


def recompute_metrics(run_dir: str | Path) -> pd.DataFrame:
    """Objective and band metrics recomputed from the stored optimal variables."""
    run_dir = Path(run_dir)
    exp = resolve_run(run_dir)
    optima = pd.read_parquet(run_dir / "optima.parquet")
    obj = Problem(exp)
    X = optima[exp.names].to_numpy(float)
    m = obj.metrics(X)
    out = pd.DataFrame({"seed": optima["seed"], **m})
    out["objective"] = obj.combine(m)
    return out


def recompute_curves(run_dir: str | Path) -> pd.DataFrame:
    """The stored curves recomputed from the stored optimal variables."""
    run_dir = Path(run_dir)
    return curves(resolve_run(run_dir), pd.read_parquet(run_dir / "optima.parquet"))


def run_folders(root: str | Path) -> list[Path]:
    """Every complete run folder (one with ``run.json``) under ``root``."""
    return sorted(p.parent for p in Path(root).rglob("run.json"))
