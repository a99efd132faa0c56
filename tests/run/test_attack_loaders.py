"""Issue 25 #7, the loaders and the rest of "nonsense is refused, not run": ``export
--seed 99``, a tampered run folder (damaged ``run.json``, a missing variable column or
``history.parquet``) for ``export`` and ``load_run``, the export of a NaN optimum, ride's
``--speed 1e-9``, a white input of ``rms: 1e200``, ``--seeds-per-task 0`` and the
frequency response's labels: one line, exit 2, nothing written; the API raises a
ConfigError (a ValueError) naming the file."""

from __future__ import annotations

import shutil

import numpy as np
import pandas as pd
import pytest
from helpers import ROOT, assert_error_line
from helpers.attack import tiny_sweep

import seatopt
from seatopt.cli import main
from seatopt.errors import SeatoptError

GOOD = next((ROOT / "runs" / "reference" / "runs" / "harsha9_rms_w0.5").iterdir())


@pytest.fixture
def run(tmp_path):
    folder = tmp_path / "runs" / "harsha9_rms_w0.5" / GOOD.name
    shutil.copytree(GOOD, folder)
    return folder


def _tamper(folder, case):
    opt = folder / "optima.parquet"
    if case == "not_json":
        (folder / "run.json").write_text("{not json")
    elif case == "list":
        (folder / "run.json").write_text("[1,2]")
    elif case == "no_config":
        (folder / "run.json").write_text('{"experiment": "harsha9_rms_w0.5"}')
    elif case == "no_variable":
        pd.read_parquet(opt).drop(columns="k1v").to_parquet(opt)
    elif case == "no_history":
        (folder / "history.parquet").unlink()
    elif case == "random_optima":
        opt.write_bytes(np.random.default_rng(1).bytes(600))
    else:
        raise AssertionError(case)
    return {"not_json": "run.json", "list": "run.json", "no_config": "run.json",
            "no_variable": "optima.parquet", "no_history": "history.parquet",
            "random_optima": "optima.parquet"}[case]


CASES = ["not_json", "list", "no_config", "no_variable", "no_history", "random_optima"]


@pytest.mark.parametrize("case", CASES)
def test_load_run_of_a_tampered_folder_is_a_config_error_naming_the_file(case, run):
    name = _tamper(run, case)
    with pytest.raises(SeatoptError) as err:
        seatopt.load_run(run)
    assert isinstance(err.value, ValueError)
    assert str(run / name) in str(err.value)


@pytest.mark.parametrize("case", CASES)
def test_export_of_a_tampered_folder_is_one_line(case, run, tmp_path, capsys):
    name = _tamper(run, case)
    out = tmp_path / "best.yaml"
    rc = main(["export", str(run), "--out", str(out)])
    assert_error_line(rc, capsys.readouterr().err, name)
    assert not out.exists()


def test_export_of_a_seed_the_run_does_not_have_is_one_line(run, tmp_path, capsys):
    out = tmp_path / "best.yaml"
    rc = main(["export", str(run), "--seed", "99", "--out", str(out)])
    assert_error_line(rc, capsys.readouterr().err, "--seed", "99")
    assert not out.exists()


def test_export_of_a_nan_optimum_is_refused(run, tmp_path, capsys):
    opt = run / "optima.parquet"
    df = pd.read_parquet(opt)
    df["k1v"] = np.nan
    df.to_parquet(opt)
    out = tmp_path / "best.yaml"
    rc = main(["export", str(run), "--seed", str(int(df["seed"].iloc[0])), "--out", str(out)])
    assert_error_line(rc, capsys.readouterr().err, "k1v", "finite")
    assert not out.exists()


def test_ride_at_a_speed_that_leaves_no_input_is_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc = main(["ride", "harsha9", "--speed", "1e-9", "--duration", "2", "--out", "r"])
    assert_error_line(rc, capsys.readouterr().err, "--speed")
    assert list(tmp_path.iterdir()) == []


def test_a_white_input_whose_level_overflows_is_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    spec = tmp_path / "w.yaml"
    spec.write_text("name: w\ninput:\n  z0: {kind: white, fmin: 0.5, fmax: 80, rms: 1e200}\n"
                    "grid: {fmin: 0.1, fmax: 80, points_per_decade: 20}\n"
                    "measures:\n  head_a_w: {metric: a_w, output: sth, weighting: Wk}\n")
    for command in (["comfort", "harsha9", "--comfort", "w.yaml"],
                    ["ride", "harsha9", "--comfort", "w.yaml", "--duration", "2", "--out", "r"]):
        rc = main(command)
        assert_error_line(rc, capsys.readouterr().err, "w.yaml", "rms")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["w.yaml"]


def test_seeds_per_task_zero_is_refused_before_any_folder(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc = main(["sweep", "w1w2", "--seeds-per-task", "0", "--out", str(tmp_path / "s")])
    assert_error_line(rc, capsys.readouterr().err, "--seeds-per-task", "0")
    assert list(tmp_path.iterdir()) == []


def test_frequency_response_refuses_labels_that_do_not_match_the_designs():
    m = seatopt.load_model("harsha9")
    with pytest.raises(SeatoptError, match="2-D|shape"):
        m.frequency_response(np.ones((2, 3)))
    with pytest.raises(SeatoptError, match="label"):
        m.frequency_response([1.0, 2.0], designs=["a", "b", "c"])


def test_a_sweep_range_step_of_5e_324_is_one_line(tmp_path, capsys):
    text = (ROOT / "configs" / "sweeps" / "w1w2.yaml").read_text()
    assert "step: 0.1}" in text
    sweep = tmp_path / "sw.yaml"
    sweep.write_text(text.replace("step: 0.1}", "step: 5e-324}"))
    rc = main(["sweep", str(sweep), "--out", str(tmp_path / "s")])
    assert_error_line(rc, capsys.readouterr().err, "sw.yaml", "step")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sw.yaml"]


def test_a_replay_of_a_published_optimum_with_a_negative_stiffness_is_one_line(tmp_path, capsys):
    """The study's ``paper_optima`` are checked as ``curves --set k1v=-5`` checks a value."""
    import signal

    study = (ROOT / "configs" / "studies" / "table11.yaml").read_text()
    assert "values: {k1v: 116486," in study
    (tmp_path / "t.yaml").write_text(study.replace("values: {k1v: 116486,", "values: {k1v: -5,", 1))
    for extra in ("best_known.yaml",):
        if (ROOT / "configs" / "studies" / extra).is_file():
            shutil.copy(ROOT / "configs" / "studies" / extra, tmp_path / extra)
    replay = (ROOT / "configs" / "studies" / "replay.yaml").read_text()
    assert "\nstudy: table11\n" in replay
    cfg = tmp_path / "r.yaml"
    cfg.write_text(replay.replace("\nstudy: table11\n", f"\nstudy: {tmp_path / 't.yaml'}\n")
                   .replace("our_optima: runs/", f"our_optima: {ROOT}/runs/"))

    def on_alarm(signum, frame):
        raise TimeoutError("the replay ran (k1v: -5 was not refused)")
    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(60)
    try:
        rc = main(["replay", "--config", str(cfg), "--out", str(tmp_path / "out"), "--quiet"])
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    assert_error_line(rc, capsys.readouterr().err, "t.yaml", "k1v", ">= 0")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("field, value", [("name", "mine"), ("output", "elsewhere"),
                                          ("optimizer.seeds", "[7]"), ("description", "x")])
def test_sweep_set_of_a_field_the_sweep_sets_itself_is_one_line(field, value, tmp_path, capsys,
                                                                monkeypatch):
    """``sweep --set name=mine`` was ignored: every point's experiment is named by the sweep
    (its folder ``<experiment>__<field>_<value>``), under the sweep's folder (``--out``), with
    the sweep's seeds. Refused as the sweep file's ``set:`` refuses them."""
    monkeypatch.chdir(tmp_path)
    tiny_sweep(tmp_path)
    rc = main(["sweep", "tiny.yaml", "--workers", "1", "--set", f"{field}={value}", "--out", "s"])
    assert_error_line(rc, capsys.readouterr().err, f"--set {field}", "the sweep")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tiny.yaml"]
