"""The shipped time-domain experiment ``suspension_seat_vdv``: the suspension's spring,
damper and friction for minimum head VDV on a class D road, the travel peak inside the
stroke. A small budget in the default suite (serial and parallel runs identical), the
file's full budget as a slow test.

The nominal seat's VDV and travel are computed here independently of the optimiser's path:
the simulator on the nominal parameters under the same road, the VDV from numpy on the
weighted head history.
"""

from __future__ import annotations

import subprocess

import numpy as np
import pandas as pd
import pytest
from helpers import assert_frames_bitwise_equal, seatopt_exe

from seatopt.cli import main
from seatopt.comfort import spectra as sp
from seatopt.comfort.history import synthesise
from seatopt.comfort.records import with_warmup
from seatopt.comfort.weighting import WEIGHTINGS
from seatopt.design.experiment import load_experiment
from seatopt.model.core import load_model
from seatopt.model.timedomain import Channel, simulate

SMALL = ["--set", "optimizer.population=6", "--set", "optimizer.max_generations=2",
         "--set", "optimizer.polish.budget=0"]
STROKE = 0.05  # [m] half the shipped seat's stroke: its end stops at +-50 mm


def nominal_seat() -> tuple[float, float]:
    """Head VDV [m/s^1.75] and travel peak [m] of the nominal seat on the experiment's road
    (class D, 20 m/s, Golden Car; 20 s after a 5 s warm-up at 500 Hz, seed 0)."""
    model = load_model("suspension_seat")
    road = sp.RoadSpectrum(kind="iso8608", road_class="D", speed=20, vehicle="golden_car")
    fs, warm = 500.0, 5.0
    h = with_warmup(synthesise(road, 20.0, fs, 0), warm, fs)
    res = simulate(model, model.params(), {"z0": h}, fs, [
        Channel("head", "acceleration", output="sth", sos=WEIGHTINGS["Wk"].sos(fs)),
        Channel("travel", "displacement", output="susp_travel")], warmup=warm, histories=True)
    head, travel = res.histories["head"][0], res.histories["travel"][0]
    return float((np.sum(head**4) / fs) ** 0.25), float(np.abs(travel).max())


def check_run(folder) -> pd.DataFrame:
    optima = pd.read_parquet(folder / "optima.parquet")
    vdv, travel = nominal_seat()
    assert travel > STROKE  # the nominal seat strikes its end stops on this road
    assert optima["feasible"].all() and (optima["travel"] <= STROKE).all()
    assert (optima["objective"] < vdv).all() and np.allclose(optima["objective"], optima["head_vdv"])
    # the optimum's constraint value is its simulated travel peak (one design, rechecked)
    exp = load_experiment("suspension_seat_vdv")
    best = optima.sort_values("objective").iloc[0]
    model = load_model("suspension_seat")
    P = model.params({n: float(best[n]) for n in exp.names})
    fs = 500.0
    road = sp.RoadSpectrum(kind="iso8608", road_class="D", speed=20, vehicle="golden_car")
    h = with_warmup(synthesise(road, 20.0, fs, 0), 5.0, fs)
    res = simulate(model, P, {"z0": h}, fs, [Channel("t", "displacement", output="susp_travel")],
                   warmup=5.0)
    assert res.peak("t")[0] == pytest.approx(best["travel"], rel=1e-12)
    return optima


def test_the_shipped_experiment_at_a_small_budget_serial_and_parallel(tmp_path):
    assert main(["run", "suspension_seat_vdv", "--seeds", "2", "--workers", "1",
                 "--out", str(tmp_path / "w1"), *SMALL]) == 0
    proc = subprocess.run([seatopt_exe(), "run", "suspension_seat_vdv", "--seeds", "2", "--workers",
                           "2", "--out", str(tmp_path / "w2"), *SMALL], capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    (a,) = (tmp_path / "w1").glob("suspension_seat_vdv*/*")  # named after the overrides
    (b,) = (tmp_path / "w2").glob("suspension_seat_vdv*/*")
    assert a.name == b.name
    check_run(a)
    assert_frames_bitwise_equal(pd.read_parquet(a / "optima.parquet"),
                                pd.read_parquet(b / "optima.parquet"), ignore=("wall_s",))
    assert_frames_bitwise_equal(pd.read_parquet(a / "history.parquet"),
                                pd.read_parquet(b / "history.parquet"))


@pytest.mark.slow
def test_the_shipped_experiment_at_its_full_budget(tmp_path):
    assert main(["run", "suspension_seat_vdv", "--seeds", "1", "--workers", "1",
                 "--out", str(tmp_path)]) == 0
    (folder,) = (tmp_path / "suspension_seat_vdv").iterdir()
    optima = check_run(folder)
    vdv, _ = nominal_seat()
    assert optima["objective"].iloc[0] < 0.8 * vdv  # a clear improvement, not a rounding
