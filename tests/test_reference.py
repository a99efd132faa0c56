"""Regression against the committed reference results of `make table11` (runs/reference/).

What fits the test budget is recomputed and compared at stated tolerances; when values
drift the failure prints a table of what moved and by how much. Regenerate the reference
deliberately with `make refresh-reference` (README, "Regression on stored results").
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import seatopt
from seatopt.run.runner import Job, run_seeds
from seatopt.studies.regression import (
    drift_table,
    recompute_curves,
    recompute_metrics,
    resolve_run,
    run_folders,
)

REF = Path(__file__).resolve().parent.parent / "runs" / "reference"
RUNS = run_folders(REF / "runs")
# Same machine kind and pinned versions: recomputation is deterministic up to BLAS rounding.
RTOL_VALUES = 1e-9


def _fail_with(table: pd.DataFrame, what: str) -> None:
    if len(table):
        with pd.option_context("display.width", 200, "display.max_rows", 60):
            pytest.fail(f"{what}: {len(table)} value(s) moved\n{table.to_string()}\n"
                        "If the change is deliberate, run `make refresh-reference` and commit it.")


def test_reference_exists():
    assert (REF / "table11.parquet").is_file(), "runs/reference/table11.parquet is missing"
    assert len(RUNS) >= 10, f"expected the 10 study cells under runs/reference/runs, found {len(RUNS)}"


@pytest.mark.parametrize("run_dir", RUNS, ids=[p.parent.name for p in RUNS])
def test_config_and_model_unchanged(run_dir):
    """run.json's config_hash is the hash of config + model: a drift here means the inputs
    changed. (The run id, the folder's name, also hashes the code: it moves with every
    change of the numerical code, which the recomputations below check instead.)"""
    exp = resolve_run(run_dir)
    stored = json.loads((run_dir / "run.json").read_text())["config_hash"]
    assert exp.config_hash == stored, (
        f"{run_dir.parent.name}: the config or model now hashes to {exp.config_hash}, the reference "
        f"was made with {stored}; results are no longer comparable (make refresh-reference)")


@pytest.mark.parametrize("run_dir", RUNS, ids=[p.parent.name for p in RUNS])
def test_stored_metrics_recompute(run_dir):
    stored = pd.read_parquet(run_dir / "optima.parquet")
    fresh = recompute_metrics(run_dir)
    cols = ["objective", "rms_sth", "max_sth", "rms_sth_x", "max_sth_x"]
    _fail_with(drift_table(stored, fresh, ["seed"], cols, rtol=RTOL_VALUES), run_dir.parent.name)


@pytest.mark.parametrize("run_dir", RUNS, ids=[p.parent.name for p in RUNS])
def test_stored_curves_recompute(run_dir):
    stored = pd.read_parquet(run_dir / "curves.parquet")
    fresh = recompute_curves(run_dir)
    _fail_with(drift_table(stored, fresh, ["design", "seed", "freq_hz"], ["sth", "sth_x"],
                           rtol=RTOL_VALUES, atol=1e-12), run_dir.parent.name)


def test_table11_recomputed_from_stored_optima():
    """Each Table 11 value is the best stored seed's objective, recomputed independently:
    transmissibility through the public API, and the band RMS/max of Eq. 6–8 written here."""
    table = pd.read_parquet(REF / "table11.parquet")
    assert len(table) == 4
    by_name = {p.parent.name: p for p in RUNS}
    for _, row in table.iterrows():
        for side in ("harsha", "headrest"):
            name = row[f"{side}_run"].split("/")[0]
            run_dir = by_name[name]
            cfg = json.loads((run_dir / "run.json").read_text())["config"]
            optima = pd.read_parquet(run_dir / "optima.parquet")
            best = optima.loc[optima["objective"].idxmin()]
            model = seatopt.load_model(cfg["model"]["name"])
            g = cfg["objective"]["grid"]
            freq = g["fmin"] + g["df"] * np.arange(int(round((g["fmax"] - g["fmin"]) / g["df"])) + 1)
            params = {n: float(best[n]) for n in cfg["variables"]}
            df = model.transmissibility(freq, params=params)
            value = 0.0
            for direction, weight in (("horizontal", cfg["objective"]["w1"]),
                                      ("vertical", cfg["objective"]["w2"])):
                band = cfg["objective"]["bands"][direction]
                sel = (df.freq_hz >= band["fmin"] - 1e-9) & (df.freq_hz <= band["fmax"] + 1e-9)
                mag = df.loc[sel, band["output"]].to_numpy()
                agg = np.sqrt(np.mean(mag**2)) if cfg["objective"]["aggregate"] == "rms" else mag.max()
                value += weight * agg
            assert row[side] == pytest.approx(value, rel=1e-9), (row["objective"], side)
        imp = 100 * (row["harsha"] - row["headrest"]) / row["harsha"]
        assert row["improvement_pct"] == pytest.approx(imp, rel=1e-12)


def test_one_cell_end_to_end(tmp_path):
    """Re-run the cheapest stored cell's first seed from scratch and compare its optimum."""
    run_dir = next(p for p in RUNS if p.parent.name == "harsha9_rms_w1")
    info = json.loads((run_dir / "run.json").read_text())
    cfg = dict(info["config"], output=str(tmp_path))
    seed = info["seeds"][0]
    rows = run_seeds(Job(cfg, seeds=(seed,)))
    fresh = pd.DataFrame(rows)
    stored = pd.read_parquet(run_dir / "optima.parquet")
    stored = stored[stored.seed == seed]
    exp = resolve_run(run_dir)
    cols = ["objective", "rms_sth", "max_sth", "rms_sth_x", "max_sth_x", "n_gen", "n_eval", *exp.names]
    _fail_with(drift_table(stored, fresh, ["seed"], cols, rtol=1e-9), "harsha9_rms_w1 re-run")
