"""Pareto fronts by NSGA-II (seatopt.optimize.nsga2, `seatopt pareto`): the front file
holds non-dominated integer designs with their terms and constraints, recomputed here
independently; the slow test compares the front with the weighted-sum optima of the GA
(two independent methods: NSGA-II is never seeded with the GA's optima)."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pandas as pd
import pytest
from helpers import seatopt_exe
from helpers.design import sag_by_hand, torso_by_hand

from seatopt.design.experiment import load_experiment
from seatopt.design.problem import Problem
from seatopt.optimize.nsga2 import non_dominated
from seatopt.studies.pareto import REFERENCE, weighted_sum_optima


def brute_force_non_dominated(F: np.ndarray) -> np.ndarray:
    keep = []
    for i in range(len(F)):
        dominated = np.any(np.all(F <= F[i], axis=1) & np.any(F < F[i], axis=1))
        duplicate_before = np.any(np.all(F[:i] == F[i], axis=1))
        if not dominated and not duplicate_before:
            keep.append(i)
    return np.array(keep, int)


@pytest.mark.parametrize("n_obj", [2, 3])
def test_non_dominated_matches_brute_force(n_obj):
    rng = np.random.default_rng(n_obj)
    F = np.round(rng.random((400, n_obj)) * 20) / 20  # ties and duplicates on purpose
    np.testing.assert_array_equal(non_dominated(F), brute_force_non_dominated(F))


def _band_rms(exp, P, output, band):
    f = exp.freq[(exp.freq >= band[0] - 1e-9) & (exp.freq <= band[1] + 1e-9)]
    H = np.abs(exp.model.frequency_response(f, P, outputs=[output], method="direct").response[:, 0])
    return np.sqrt(np.mean(H**2, axis=1))


def _run(args, tmp_path):
    out = subprocess.run([seatopt_exe(), "pareto", *args, "--out", str(tmp_path)], capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return out


def test_pareto_writes_the_front_with_every_variable_term_and_constraint(tmp_path):
    small = ["--set", "optimizer.population=24", "--set", "optimizer.max_generations=8", "--seeds", "2"]
    out = _run(["harsha9_pareto_rms", "headrest10_pareto_rms_seat", *small], tmp_path)
    assert "non-dominated design(s)" in out.stdout
    for name in ("harsha9_pareto_rms", "headrest10_pareto_rms_seat"):
        (d,) = tmp_path.glob(f"{name}__*/*")  # named after the overridden budget
        exp = load_experiment(name)
        front = pd.read_parquet(d / "pareto.parquet")
        assert (d / "pareto.png").stat().st_size > 10_000
        info = json.loads((d / "pareto.json").read_text())
        assert info["seeds"] == [0, 1] and info["front"] == len(front) and info["run_id"] == d.name
        # 8 generations asked, 8 run (pymoo's own counter says 9): at most population x 8
        # distinct designs evaluated (duplicates are eliminated before evaluation)
        for s in info["per_seed"]:
            assert s["n_gen"] == 8 and 24 < s["n_eval"] <= 24 * 8
        terms = ["rms_sth_x", "rms_sth"]
        cons = ["sag", "torso_braking"] if name.endswith("seat") else []
        assert {"seed", *exp.names, *terms, *cons, "feasible"} <= set(front.columns)
        assert len(front) >= 1 and front["feasible"].all()
        X = front[exp.names].to_numpy(float)
        np.testing.assert_array_equal(X, np.round(X))
        assert np.all(X >= exp.lower) and np.all(X <= exp.upper)
        F = front[terms].to_numpy()
        assert len(brute_force_non_dominated(F)) == len(F), "a stored design is dominated"
        # The terms, recomputed by a direct complex solve and the RMS of Eq. 6 written here.
        P = Problem(exp).params(X)
        np.testing.assert_allclose(front["rms_sth_x"], _band_rms(exp, P, "sth_x", (1, 2)), rtol=1e-8)
        np.testing.assert_allclose(front["rms_sth"], _band_rms(exp, P, "sth", (4, 8)), rtol=1e-8)
        for i in range(len(X)):  # the limits, by the hand-written static solve
            p = dict(zip(exp.model.param_names, P[i], strict=True))
            if cons:
                assert abs(sag_by_hand(p, True)) <= 0.030 and abs(torso_by_hand(p, True)) <= 0.050
                assert front["sag"][i] == pytest.approx(abs(sag_by_hand(p, True)), rel=1e-9)


def test_the_same_seed_gives_the_same_front(tmp_path):
    small = ["--set", "optimizer.population=16", "--set", "optimizer.max_generations=5", "--seeds", "1"]
    _run(["harsha9_pareto_rms", *small], tmp_path / "a")
    _run(["harsha9_pareto_rms", *small], tmp_path / "b")
    a, b = (pd.read_parquet(next((tmp_path / k).glob("harsha9_pareto_rms__*/*")) / "pareto.parquet")
            for k in "ab")
    pd.testing.assert_frame_equal(a, b)


def test_a_scalar_objective_is_refused_by_pareto(tmp_path):
    out = subprocess.run([seatopt_exe(), "pareto", "harsha9_rms_w0.5", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "objective.combine" in out.stderr and "Traceback" not in out.stderr


def test_a_vector_objective_is_refused_by_run(tmp_path):
    out = subprocess.run([seatopt_exe(), "run", "harsha9_pareto_rms", "--set", f"output={tmp_path}"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "seatopt pareto" in out.stderr and "Traceback" not in out.stderr


def test_weighted_sum_optima_are_the_stored_table11_rms_cells():
    df = weighted_sum_optima(load_experiment("headrest10_pareto_rms"))
    assert sorted(df["experiment"]) == ["headrest10_rms_w0.3", "headrest10_rms_w0.5", "headrest10_rms_w1"]
    for _, r in df.iterrows():
        assert r["objective"] == pytest.approx(r["w1"] * r["rms_sth_x"] + r["w2"] * r["rms_sth"], rel=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("model", ["harsha9", "headrest10"])
def test_front_agrees_with_the_weighted_sum_optima_within_1_percent(tmp_path, model):
    """At the shipped budget (population 200, 300 generations, 2 seeds): for each stored
    Table 11 RMS weighting, min over the front of w1*RMS(STH_x) + w2*RMS(STH) is within 1%
    of the GA's weighted-sum optimum (and not better by more than 1% either)."""
    _run([f"{model}_pareto_rms"], tmp_path)
    (d,) = (tmp_path / f"{model}_pareto_rms").iterdir()
    front = pd.read_parquet(d / "pareto.parquet")
    ws = weighted_sum_optima(load_experiment(f"{model}_pareto_rms"), reference=REFERENCE)
    assert len(ws) == 3
    gaps = {}
    for _, r in ws.iterrows():
        best = float((r["w1"] * front["rms_sth_x"] + r["w2"] * front["rms_sth"]).min())
        gaps[r["w1"]] = (best - r["objective"]) / r["objective"]
    print(model, gaps)
    assert all(abs(g) <= 0.01 for g in gaps.values()), gaps


def test_a_sweep_table_under_the_runs_folder_is_drawn_as_weighted_sum_optima(tmp_path):
    """The w1/w2 sweep's sweep.parquet (one row per point: model, objective.w1, the band
    metrics) is picked up for the same model only."""
    rows = pd.DataFrame({"model": ["harsha9", "headrest10", "headrest10"], "experiment": ["a", "b", "b"],
                         "objective.w1": [0.2, 0.2, 0.6], "best": [0.5, 0.3, 0.2],
                         "rms_sth_x": [0.1, 0.2, 0.18], "rms_sth": [0.6, 0.26, 0.27]})
    (tmp_path / "sweeps" / "w1w2").mkdir(parents=True)
    rows.to_parquet(tmp_path / "sweeps" / "w1w2" / "sweep.parquet")
    df = weighted_sum_optima(load_experiment("headrest10_pareto_rms"), runs_root=tmp_path)
    sweep = df[df.source == "w1/w2 sweep (GA)"]
    assert sweep["w1"].tolist() == [0.2, 0.6] and sweep["w2"].tolist() == pytest.approx([0.8, 0.4])
    assert sweep["rms_sth_x"].tolist() == [0.2, 0.18]
    assert (df.source == "Table 11 (GA)").sum() == 3


def test_comfort_against_support_is_a_real_trade_off(tmp_path):
    small = ["--set", "optimizer.population=24", "--set", "optimizer.max_generations=10", "--seeds", "1"]
    _run(["headrest10_pareto_comfort_support", *small], tmp_path)
    (d,) = tmp_path.glob("headrest10_pareto_comfort_support__*/*")
    front = pd.read_parquet(d / "pareto.parquet").sort_values("rms_sth_x")
    assert len(front) >= 5
    assert np.all(np.diff(front["torso_braking"].to_numpy()) < 0)  # better comfort, less support
    exp = load_experiment("headrest10_pareto_comfort_support")
    P = Problem(exp).params(front[exp.names].to_numpy(float))
    for i in range(len(front)):
        p = dict(zip(exp.model.param_names, P[i], strict=True))
        assert front["torso_braking"].iloc[i] == pytest.approx(abs(torso_by_hand(p, True)), rel=1e-9)
