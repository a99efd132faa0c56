"""Calibration end to end through the command line (issue 23): ``seatopt target`` makes a
synthetic target, a ``fit`` experiment with occupant parameters as variables calibrates
harsha9 to it, ``seatopt export`` writes the calibrated occupant as a design, and a seat
experiment on ``model: {design: ...}`` optimises the seat on that occupant."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import ROOT, assert_error_line

from seatopt import load_model
from seatopt.cli import main
from seatopt.config.targets import load_target
from seatopt.run.result import load_run

EXPERIMENTS = ROOT / "configs" / "experiments"
CHOSEN = {"k54": 4000.0, "c54": 200.0}  # the synthetic occupant's neck (harsha9: 5123.28, 137.6)


def run_folder(root: Path, name: str) -> Path:
    (folder,) = (root / name).iterdir()
    return folder


def band_rms(model, params: dict, output: str, lo: float, hi: float, df: float) -> float:
    """RMS of |H| over the grid points 0.5 + i df inside [lo, hi], computed here."""
    f = np.round(0.5 + np.arange(int(round((20.0 - 0.5) / df)) + 1) * df, 10)
    f = f[(f >= lo - 1e-9) & (f <= hi + 1e-9)]
    H = model.frequency_response(f, model.params(params), outputs=[output]).response[0, 0]
    return float(np.sqrt(np.mean(np.abs(H) ** 2)))


def test_calibrate_export_and_design_a_seat_on_the_calibrated_occupant(tmp_path, capsys,
                                                                       monkeypatch):
    monkeypatch.chdir(tmp_path)
    # 1. a synthetic target: harsha9's STH with the chosen neck
    args = ["target", "harsha9", "sth", "--out", "targets/sth.csv", "--source", "synthetic"]
    for k, v in CHOSEN.items():
        args += ["--set", f"{k}={v}"]
    assert main(args) == 0
    target = load_target(tmp_path / "targets" / "sth.csv")
    assert target.quantity == "transmissibility" and "k54=4000" in target.source
    # 2. calibrate: the occupant's neck as variables, a fit term
    cal = {"name": "calibrate", "model": {"name": "harsha9"},
           "variables": {k: {"scale": [0.2, 5.0], "integer": False} for k in CHOSEN},
           "objective": {"terms": {"sth_fit": {"output": "sth", "aggregate": "fit",
                                               "target": "../targets/sth.csv"}},
                         "grid": {"fmin": 0.5, "fmax": 20.0, "df": 0.25}},
           "optimizer": {"population": 20, "max_generations": 20, "encoding": "log",
                         "polish": {"method": "orthogonal", "budget": 400}, "seeds": [0]},
           "output": str(tmp_path / "runs")}
    (tmp_path / "experiments").mkdir()
    (tmp_path / "experiments" / "calibrate.yaml").write_text(yaml.safe_dump(cal, sort_keys=False))
    assert main(["run", "experiments/calibrate.yaml"]) == 0
    calibration = run_folder(tmp_path / "runs", "calibrate")
    # 3. export the calibrated occupant as a design
    assert main(["export", str(calibration), "--out", "calibrated.yaml"]) == 0
    design = yaml.safe_load((tmp_path / "calibrated.yaml").read_text())
    assert design["model"] == "harsha9" and set(design["parameters"]) == set(CHOSEN)
    found = {k: design["parameters"][k]["value"] for k in CHOSEN}
    for k, v in CHOSEN.items():
        assert found[k] == pytest.approx(v, rel=0.01), (k, found[k])
    # 4. a seat experiment on the calibrated occupant: the study's cell, a small budget
    seat = {"extends": str(EXPERIMENTS / "harsha9_rms_w0.5.yaml"), "name": "seat_on_calibrated",
            "model": {"design": "../calibrated.yaml"},
            "objective": {"grid": {"fmin": 0.5, "fmax": 20.0, "df": 0.02}},
            "optimizer": {"population": 10, "max_generations": 4, "polish": {"budget": 0},
                          "decompose": {"enabled": False}, "seeds": [0]},
            "output": str(tmp_path / "runs")}
    (tmp_path / "experiments" / "seat.yaml").write_text(yaml.safe_dump(seat, sort_keys=False))
    capsys.readouterr()
    assert main(["run", "experiments/seat.yaml"]) == 0
    assert "seat_on_calibrated" in capsys.readouterr().out
    run = load_run(run_folder(tmp_path / "runs", "seat_on_calibrated"))
    model = load_model("harsha9")
    base = dict(zip(model.param_names, run.experiment.base, strict=True))
    assert {k: base[k] for k in CHOSEN} == found  # the occupant is the calibrated one
    # the run's objective at its optimum, computed here: Eq. 7 on the calibrated occupant
    p = {**found, **run.X}
    y = 0.5 * band_rms(model, p, "sth_x", 1.0, 2.0, 0.02) + 0.5 * band_rms(model, p, "sth", 4.0, 8.0, 0.02)
    assert run.F == pytest.approx(y, rel=1e-9)
    # and the same seat on the nominal occupant is another number: the occupant mattered
    y0 = 0.5 * band_rms(model, run.X, "sth_x", 1.0, 2.0, 0.02) \
        + 0.5 * band_rms(model, run.X, "sth", 4.0, 8.0, 0.02)
    assert abs(y0 - y) > 1e-3 * y


# ---------------------------------------------------------------------------- shipped files

SYNTHETIC = {"k54": 3800.0, "c54": 230.0, "k43": 500000.0, "c43": 11000.0, "k32": 140000.0,
             "c32": 3300.0}  # the parameters configs/targets/harsha9_synthetic_sth.yaml states


def test_the_shipped_synthetic_target_is_what_its_sidecar_says():
    """harsha9's STH at the stated parameters, +-10 % range, recomputed here."""
    target = load_target(ROOT / "configs" / "targets" / "harsha9_synthetic_sth.csv")
    assert target.source.startswith("synthetic, not a measurement")
    for k, v in SYNTHETIC.items():
        assert f"{k}={v:g}" in target.source
    np.testing.assert_array_equal(target.frequency, np.round(0.5 + 0.25 * np.arange(79), 10))
    model = load_model("harsha9")
    H = model.frequency_response(target.frequency, model.params(SYNTHETIC), outputs=["sth"]).response[0, 0]
    np.testing.assert_allclose(target.modulus, np.abs(H), rtol=1e-12)
    np.testing.assert_allclose(target.phase_deg, np.degrees(np.angle(H)), rtol=0, atol=1e-9)
    np.testing.assert_allclose(target.lower, 0.9 * np.abs(H), rtol=1e-12)
    np.testing.assert_allclose(target.upper, 1.1 * np.abs(H), rtol=1e-12)


def test_the_worked_example_calibrates_at_a_small_budget(tmp_path, capsys):
    """configs/experiments/harsha9_fit_synthetic.yaml as shipped, a tenth of its budget:
    the curve within 1 % of the target (nominal harsha9 is 22 % RMS from it) and the
    neck, the best identified pair, within 5 % of the stated values."""
    args = ["run", "harsha9_fit_synthetic", "--out", str(tmp_path), "--seeds", "1", "--workers", "1",
            "--set", "optimizer.population=20", "--set", "optimizer.max_generations=10",
            "--set", "optimizer.polish.budget=1500"]
    assert main(args) == 0
    out = capsys.readouterr().out
    (folder,) = tmp_path.glob("harsha9_fit_synthetic*/*/")
    run = load_run(folder)
    assert "active bounds (best seed 0): none" in out
    model = load_model("harsha9")
    target = load_target(ROOT / "configs" / "targets" / "harsha9_synthetic_sth.csv")
    T = target.modulus * np.exp(1j * np.radians(target.phase_deg))
    H = model.frequency_response(target.frequency, model.params(run.X), outputs=["sth"]).response[0, 0]
    assert np.max(np.abs(H / T - 1)) < 0.01
    H0 = model.frequency_response(target.frequency, outputs=["sth"]).response[0, 0]
    assert np.sqrt(np.mean((np.abs(H0) / target.modulus - 1) ** 2)) > 0.2
    for k in ("k54", "c54"):
        assert run.X[k] == pytest.approx(SYNTHETIC[k], rel=0.05), k


def test_the_iso5982_template_says_which_file_is_missing(capsys):
    """No ISO 5982:2001 values ship: the template stops with one line naming the file, its
    columns and where the values come from."""
    assert not (ROOT / "configs" / "targets" / "iso5982_2001_sth.csv").exists()
    header = (ROOT / "configs" / "targets" / "iso5982_2001_sth.template.csv").read_text()
    assert header == "frequency,modulus,phase,lower,upper\n"
    side = yaml.safe_load((ROOT / "configs" / "targets" / "iso5982_2001_sth.template.yaml").read_text())
    assert side["quantity"] == "sth" and side["unit"] == "1"
    rc = main(["validate", "harsha9_fit_iso5982"])
    captured = capsys.readouterr()
    assert_error_line(rc, captured.err, "harsha9_fit_iso5982.yaml", "objective.terms.sth_fit.target",
                      "iso5982_2001_sth.csv does not exist", "frequency [Hz], modulus",
                      "ISO 5982:2001", out=captured.out)
