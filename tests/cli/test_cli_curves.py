"""The `seatopt curves` and `seatopt describe` commands, in-process and as a real subprocess."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
import scipy.linalg
from helpers import assert_error_line, seatopt_exe, shipped_model_changed

from seatopt import load_model
from seatopt.cli import main


def default_grid() -> np.ndarray:
    """The CLI's documented default grid: 0.1 to 20 Hz in 0.01 Hz steps."""
    return np.round(np.arange(10, 2001) * 0.01, 10)


def check_curves_file(path: Path, model_name: str, params: dict | None = None) -> pd.DataFrame:
    df = pd.read_parquet(path)
    assert list(df.columns) == ["freq_hz", "sth", "sth_phase_deg", "sth_x", "sth_x_phase_deg"]
    np.testing.assert_allclose(df.freq_hz, default_grid(), rtol=0, atol=1e-9)
    ref = load_model(model_name).frequency_response(df.freq_hz.to_numpy(), params).to_pandas()
    for col in ("sth", "sth_x"):
        np.testing.assert_allclose(df[col], ref[col], rtol=1e-12, atol=0)
    schema = pq.read_schema(path)
    assert schema.field("freq_hz").metadata == {b"unit": b"Hz"}
    assert schema.field("sth").metadata == {b"unit": b"1"}
    assert schema.field("sth_x").metadata == {b"unit": b"1"}
    assert schema.field("sth_phase_deg").metadata == {b"unit": b"deg"}
    meta = json.loads(schema.metadata[b"seatopt"])
    assert meta["model"] == model_name
    assert meta["units"] == {"freq_hz": "Hz", "sth": "1", "sth_phase_deg": "deg", "sth_x": "1",
                             "sth_x_phase_deg": "deg"}
    return df


def test_curves_in_process(tmp_path, capsys):
    out = tmp_path / "X.parquet"
    assert main(["curves", "headrest10", "--out", str(out)]) == 0
    df = check_curves_file(out, "headrest10")
    # The curves are physical: near 1 at the low end, a vertical peak near 8.4 Hz.
    assert df.sth.iloc[0] == pytest.approx(1.0, abs=0.05)
    peak = df.freq_hz[df.sth.idxmax()]
    assert 8.0 < peak < 8.8, shipped_model_changed("headrest10", f"vertical peak at {peak:.2f} Hz")
    printed = capsys.readouterr().out
    assert str(out) in printed and "1991 frequencies" in printed


def test_curves_set_changes_sth_x(tmp_path):
    base, stiff = tmp_path / "base.parquet", tmp_path / "stiff.parquet"
    assert main(["curves", "headrest10", "--out", str(base)]) == 0
    assert main(["curves", "headrest10", "--set", "k5h=8000", "--out", str(stiff)]) == 0
    a = pd.read_parquet(base)
    b = check_curves_file(stiff, "headrest10", {"k5h": 8000.0})
    assert np.max(np.abs(a.sth_x - b.sth_x) / a.sth_x) > 0.01
    np.testing.assert_allclose(a.sth, b.sth, rtol=1e-12)  # k5h is horizontal: STH is untouched
    meta = json.loads(pq.read_schema(stiff).metadata[b"seatopt"])
    assert meta["overrides"] == {"k5h": 8000.0}


def test_curves_grid_options(tmp_path):
    out = tmp_path / "g.parquet"
    assert main(["curves", "harsha9", "--fmin", "1", "--fmax", "2", "--df", "0.25", "--out", str(out)]) == 0
    df = pd.read_parquet(out)
    np.testing.assert_allclose(df.freq_hz, [1.0, 1.25, 1.5, 1.75, 2.0], rtol=0, atol=1e-12)
    ref = load_model("harsha9").frequency_response(df.freq_hz.to_numpy()).to_pandas()
    np.testing.assert_allclose(df.sth_x, ref.sth_x, rtol=1e-12)


def test_curves_subprocess(tmp_path):
    out = tmp_path / "X.parquet"
    proc = subprocess.run([seatopt_exe(), "curves", "headrest10", "--out", str(out)],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    check_curves_file(out, "headrest10")
    assert not list(tmp_path.glob("*.tmp"))  # written atomically, no leftovers


def test_describe(capsys):
    assert main(["describe", "harsha9"]) == 0
    text = capsys.readouterr().out
    model = load_model("harsha9")
    for dof in ("z1", "x1", "z2", "x2", "z3", "x3", "z4", "x4", "z5"):
        assert f"\n  {dof} " in text
    mats = model.assemble()
    lam = scipy.linalg.eigh(mats.K[0], mats.M[0], eigvals_only=True)
    fn = np.sqrt(lam) / (2 * np.pi)
    assert ", ".join(f"{x:.3f}" for x in fn) in text
    assert "\nM:\n" in text and "\nK:\n" in text
    # M[x4, x4] = m4 + m5 (the head rides on the torso); K[z1, z1] = k1v + k21; values read
    # from the model file, printed as the 6 significant digits describe uses.
    p = {n: model.nominal[i] for n, i in model.param_index.items()}
    m_block = text.split("\nM:\n")[1].split("\nK:\n")[0]
    row_x4 = next(line for line in m_block.splitlines() if line.startswith("x4"))
    assert f"{p['m4'] + p['m5']:.6g}" in row_x4.split()
    k_block = text.split("\nK:\n")[1]
    row_z1 = next(line for line in k_block.splitlines() if line.startswith("z1"))
    assert row_z1.split()[1] == f"{p['k1v'] + p['k21']:.6g}"


def test_bad_model_name_in_process(tmp_path, capsys):
    out = tmp_path / "X.parquet"
    rc = main(["curves", "no_such_model", "--out", str(out)])
    assert_error_line(rc, capsys.readouterr().err, "no_such_model")
    assert not out.exists()
    assert_error_line(main(["describe", "no_such_model"]), capsys.readouterr().err)


def test_bad_set_in_process(tmp_path, capsys):
    out = tmp_path / "X.parquet"
    for bad in (["--set", "k5h=8000"], ["--set", "k1v=abc"], ["--set", "k1v"], ["--set", "k1v=-5"]):
        rc = main(["curves", "harsha9", *bad, "--out", str(out)])
        assert_error_line(rc, capsys.readouterr().err)
    assert not out.exists()


def test_bad_model_name_subprocess(tmp_path):
    proc = subprocess.run([seatopt_exe(), "curves", "no_such_model", "--out", str(tmp_path / "X.parquet")],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert_error_line(proc.returncode, proc.stderr, "no_such_model")
    assert proc.stdout == ""
