"""Time-domain ride simulation: synthesis, ISO 2631-1 history metrics, agreement of the
time-domain a_w with the spectral one, and the ``seatopt ride`` / ``seatopt comfort`` CLI."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import seatopt
from seatopt import load_model
from seatopt.cli import main
from seatopt.comfort import spectra as sp
from seatopt.comfort.metrics import load_comfort
from seatopt.comfort.ride import history_metrics, ride, running_rms, synthesise
from seatopt.io import read_metadata

ROOT = Path(seatopt.__file__).resolve().parent.parent
REFERENCE_RUNS = ROOT / "runs" / "reference" / "runs"


def test_synthesis_reproduces_the_spectrum_exactly():
    road = sp.RoadSpectrum(kind="iso8608", road_class="C", speed=20)
    T, fs = 50.0, 400.0
    h = synthesise(road, T, fs, seed=3)
    n = h.t.size
    f = np.fft.rfftfreq(n, 1 / fs)
    G = road.displacement_psd(f)
    G[0] = G[-1] = 0
    # harmonic superposition: |Z_k| = sqrt(2 G(f_k) df) * n/2 at every bin, random phases
    np.testing.assert_allclose(np.abs(np.fft.rfft(h.disp)), np.sqrt(2 * G / T) * n / 2,
                               rtol=1e-9, atol=1e-12 * np.abs(np.fft.rfft(h.disp)).max())
    assert np.mean(h.disp**2) == pytest.approx(np.sum(G / T), rel=1e-10)
    # velocity and acceleration are the derivatives of the same sum of sinusoids
    Z, jw = np.fft.rfft(h.disp), 2j * np.pi * f
    scale = np.abs(jw**2 * Z).max()
    np.testing.assert_allclose(np.fft.rfft(h.vel), jw * Z, atol=1e-9 * np.abs(jw * Z).max())
    np.testing.assert_allclose(np.fft.rfft(h.acc), jw**2 * Z, atol=1e-9 * scale)
    # seeded and reproducible, bit for bit
    assert np.array_equal(synthesise(road, T, fs, seed=3).disp, h.disp)
    assert not np.array_equal(synthesise(road, T, fs, seed=4).disp, h.disp)


def test_history_metrics_of_a_sinusoid():
    fs, T, A, f0 = 1000.0, 10.0, 1.7, 2.0
    t = np.arange(int(T * fs)) / fs
    m = history_metrics(A * np.sin(2 * np.pi * f0 * t), fs)
    assert m["a_w"] == pytest.approx(A / np.sqrt(2), rel=1e-9)
    assert m["vdv"] == pytest.approx(A * (3 * T / 8) ** 0.25, rel=1e-9)  # int sin^4 = 3T/8
    assert m["mtvv"] == pytest.approx(A / np.sqrt(2), rel=1e-6)  # whole periods in every 1 s window
    assert m["crest_factor"] == pytest.approx(np.sqrt(2), rel=1e-5)
    assert m["category"] == "uncomfortable"  # 1.20 m/s^2
    assert running_rms(np.ones(3000), fs).size == 2001


@pytest.mark.parametrize("model_name, spec_name", [("harsha9", "road_C_20"), ("headrest10", "white_zx")])
def test_time_domain_a_w_agrees_with_the_spectral_a_w(model_name, spec_name):
    """On a 120 s record (1000 Hz, bilinear weighting filters, lsim), every time-domain a_w,
    SEAT and travel RMS is within 0.5% of the spectral value (measured: 0.14% at most) of the same case."""
    model = load_model(model_name)
    spec = load_comfort(spec_name)
    res = ride(model, spec, duration=120.0, fs=1000.0, seed=5, warmup=10.0)
    s = res.summary.set_index("measure")
    for name, m in spec.measures.items():
        td = {"a_w": s.loc[name, "a_w"], "seat": s.loc[name, "seat"], "travel": s.loc[name, "travel_rms"]}
        assert td[m.metric] == pytest.approx(res.spectral[name], rel=0.005), name


def test_same_seed_same_ride_bit_for_bit():
    model, spec = load_model("harsha9"), load_comfort("road_C_20")
    a = ride(model, spec, duration=4.0, fs=500.0, seed=1, warmup=2.0)
    b = ride(model, spec, duration=4.0, fs=500.0, seed=1, warmup=2.0)
    pd.testing.assert_frame_equal(a.histories, b.histories, check_exact=True)


def test_annex_c_category_only_on_the_seat_surface_a_w(tmp_path, capsys):
    """Issue 21 #3 for ride: Annex C applies to the overall value at the seat surface, so the
    head a_w and the SEAT line carry no category, in the summary and in the printout."""
    model, spec = load_model("harsha9"), load_comfort("road_C_20")
    s = ride(model, spec, duration=4.0, fs=500.0, seed=1, warmup=2.0).summary.set_index("measure")
    assert spec.measures["seat_a_w"].location == "seat_surface"
    assert s.loc["seat_a_w", "category"] != ""
    assert s.loc["head_a_w", "category"] == "" and s.loc["seat_seat", "category"] == ""
    assert main(["ride", "harsha9", "--duration", "4", "--fs", "500", "--warmup", "2",
                 "--out", str(tmp_path / "r")]) == 0
    lines = {ln.split()[0]: ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("  ")}
    assert "Annex C" in lines["seat_a_w"]
    assert "Annex C" not in lines["head_a_w"] and "Annex C" not in lines["seat_seat"]


def test_cli_ride_on_a_model_writes_histories_with_units(tmp_path, capsys):
    out = tmp_path / "ride"
    assert main(["ride", "harsha9", "--duration", "6", "--fs", "500", "--warmup", "2",
                 "--road", "D", "--speed", "15", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "class D at 15 m/s" in text and "VDV" in text and "MTVV" in text
    df = pd.read_parquet(out / "ride.parquet")
    meta = read_metadata(out / "ride.parquet")
    assert meta["units"]["t"] == "s" and meta["units"]["head_a_w"] == "m/s^2"
    assert meta["units"]["travel"] == "m" and meta["units"]["z0_road"] == "m"
    assert len(df) == 3000 and (out / "ride.png").stat().st_size > 10_000
    summary = json.loads((out / "ride.json").read_text())["summary"]
    assert {r["measure"] for r in summary} >= {"head_a_w", "seat_seat", "travel"}


def test_cli_ride_and_comfort_on_a_shipped_run(tmp_path, capsys):
    run = next((REFERENCE_RUNS / "headrest10_rms_w0.5").iterdir())
    copy = tmp_path / "run"
    shutil.copytree(run, copy, ignore=shutil.ignore_patterns("seeds"))
    info = json.loads((copy / "run.json").read_text())
    info["model_file"] = "/nonexistent/headrest10.yaml"  # a fresh clone elsewhere: found by name
    (copy / "run.json").write_text(json.dumps(info))
    optima = pd.read_parquet(copy / "optima.parquet")
    best = optima.sort_values(["objective", "seed"]).iloc[0]
    assert main(["comfort", "headrest10", str(copy), "--out", str(tmp_path / "c.parquet"),
                 "--figure", str(tmp_path / "c.png")]) == 0
    text = capsys.readouterr().out
    assert f"seed {int(best.seed)} optimum" in text and "SEAT" in text and "travel" in text
    c = pd.read_parquet(tmp_path / "c.parquet")
    assert set(c.design) == {"headrest10 nominal", f"headrest10_rms_w0.5 seed {int(best.seed)} optimum"}
    assert set(c.unit) == {"m/s^2", "1", "m"} and (tmp_path / "c.png").stat().st_size > 10_000
    # the run's optimum is evaluated: its comfort differs from the nominal seat's
    head = c[c.measure == "head_a_w"].set_index("target").value
    assert head[str(copy)] != pytest.approx(head["headrest10"], rel=0.01)
    P = load_model("headrest10").params({n: best[n] for n in info["config"]["variables"]})
    from seatopt.comfort.metrics import ComfortEvaluator
    expect = ComfortEvaluator(load_model("headrest10"), load_comfort("road_C_20")).evaluate(P)["head_a_w"][0]
    assert head[str(copy)] == pytest.approx(expect, rel=1e-12)
    assert main(["ride", str(copy), "--duration", "3", "--fs", "400", "--warmup", "1",
                 "--out", str(tmp_path / "r")]) == 0
    assert "optimum" in read_metadata(tmp_path / "r" / "ride.parquet")["design"]


@pytest.mark.parametrize("argv, says", [
    (["ride", "harsha9", "--duration", "-1"], "--duration"),
    (["ride", "harsha9", "--comfort", "no_such_spec"], "unknown comfort spec"),
    (["comfort", "no_such_model"], "no_such_model"),
    (["comfort", "harsha9", "--set", "k1v=-5"], "k1v"),
])
def test_cli_bad_input_one_line_exit_2(argv, says, capsys, tmp_path):
    assert main(argv + (["--out", str(tmp_path / "o")] if argv[0] == "ride" else [])) == 2
    err = capsys.readouterr().err.strip()
    assert says in err and len(err.splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_a_run_folder_gives_its_best_feasible_optimum(tmp_path):
    from seatopt.cli.comfort import design_from

    run = tmp_path / "run"
    run.mkdir()
    (run / "run.json").write_text(json.dumps({
        "experiment": "x", "model_file": None,
        "config": {"model": {"name": "harsha9", "parameters": {"k21": 2500.0}}, "variables": {"k2v": {}}}}))
    pd.DataFrame({"seed": [0, 1, 2], "objective": [0.5, 0.7, 0.6], "feasible": [False, True, True],
                  "k2v": [20000.0, 30000.0, 40000.0]}).to_parquet(run / "optima.parquet")
    model, P, label, info = design_from(str(run), {})
    assert label == "x seed 2 optimum" and info["run_seed"] == 2
    row = dict(zip(model.param_names, P[0], strict=True))
    assert row["k2v"] == 40000.0 and row["k21"] == 2500.0  # the optimum on the experiment's base
    _, P1, _, _ = design_from(str(run), {"k1v": 5000.0}, run_seed=0)
    assert dict(zip(model.param_names, P1[0], strict=True))["k2v"] == 20000.0
