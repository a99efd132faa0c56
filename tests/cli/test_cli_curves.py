"""The `seatopt curves` and `seatopt describe` commands, in-process and as a real subprocess."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
import scipy.linalg
from helpers import ROOT, assert_error_line, seatopt_exe, shipped_model_changed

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


# ---------------------------------------------------------------------------- phase, --target, --json, target

SYNTHETIC_TARGET = ROOT / "configs" / "targets" / "harsha9_synthetic_sth.csv"


def test_curves_phase_is_the_direct_solves(tmp_path):
    """sth_phase_deg in the CSV = arg of z5/z0 from (K - w^2 M + j w C) z = (Kb + j w Cb) z0."""
    out = tmp_path / "c.csv"
    assert main(["curves", "harsha9", "--fmin", "0.5", "--fmax", "20", "--df", "0.5", "--out", str(out)]) == 0
    df = pd.read_csv(out)
    model = load_model("harsha9")
    a = model.assemble()
    i0, i5 = model.inputs.index("z0"), model.dofs.index("z5")
    for f, phase, modulus in zip(df.freq_hz, df.sth_phase_deg, df.sth, strict=True):
        w = 2 * np.pi * f
        z = np.linalg.solve(a.K[0] - w**2 * a.M[0] + 1j * w * a.C[0],
                            a.Kb[0][:, i0] + 1j * w * a.Cb[0][:, i0])
        assert phase == pytest.approx(np.degrees(np.angle(z[i5])), abs=1e-9)
        assert modulus == pytest.approx(abs(z[i5]), rel=1e-12)


def test_curves_target_prints_the_fit_and_where_the_model_leaves_the_range(tmp_path, capsys):
    from seatopt.config.targets import load_target

    png = tmp_path / "t.png"
    assert main(["curves", "harsha9", "--target", str(SYNTHETIC_TARGET), "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    t = load_target(SYNTHETIC_TARGET)
    model = load_model("harsha9")
    H = model.frequency_response(t.frequency, outputs=["sth"]).response[0, 0]
    rel = np.abs(H) / t.modulus - 1
    d = np.angle(H * np.exp(-1j * np.radians(t.phase_deg)))
    fit = np.sqrt(np.mean(rel**2) + np.mean(d**2))
    assert f"fit {fit:.4g} " in text and f"modulus error RMS {100 * np.sqrt(np.mean(rel**2)):.1f} %" in text
    # the runs of consecutive target points above or below the range, found here
    side = np.where(np.abs(H) > t.upper, 1, np.where(np.abs(H) < t.lower, -1, 0))
    runs, start = [], None
    for i in range(side.size + 1):
        s = side[i] if i < side.size else 0
        if start is not None and s != side[start]:
            runs.append((t.frequency[start], t.frequency[i - 1], "above" if side[start] > 0 else "below"))
            start = None
        if start is None and s != 0:
            start = i
    assert len(runs) >= 2
    for a, b, where in runs:
        span = f"{a:g} Hz" if a == b else f"{a:g}-{b:g} Hz"
        assert f"  {span}: {where} the range" in text
    assert f"outside the target's range at {int((side != 0).sum())} of {side.size} target points" in text
    assert png.stat().st_size > 10_000


def test_describe_json_is_the_summary_with_the_damped_modes(tmp_path):
    out = tmp_path / "d.json"
    assert main(["describe", "harsha9_reclined_backrest", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["seatopt_describe"] == 1 and data["model"] == "harsha9_reclined_backrest"
    assert {p["name"]: p["unit"] for p in data["parameters"]}["a"] == "rad"
    assert {e["name"]: e["delta"] for e in data["elements"]}["4h"]["x4"] == "cos(a)"
    model = load_model("harsha9_reclined_backrest")
    a = model.assemble()
    n = len(model.dofs)
    state = np.block([[np.zeros((n, n)), np.eye(n)],
                      [-np.linalg.solve(a.M[0], a.K[0]), -np.linalg.solve(a.M[0], a.C[0])]])
    lam = scipy.linalg.eigvals(state)
    under = lam[lam.imag > 1e-9]
    fd = np.sort(under.imag / (2 * np.pi))
    modes = [m for m in data["damped_modes"] if m["kind"] == "underdamped"]
    np.testing.assert_allclose(sorted(m["frequency_hz"] for m in modes), fd, rtol=1e-8)
    for m in modes:
        assert max(s["magnitude"] for s in m["shape"].values()) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(data["undamped_natural_frequencies_hz"],
                               np.sqrt(scipy.linalg.eigh(a.K[0], a.M[0], eigvals_only=True)) / (2 * np.pi),
                               rtol=1e-9)


@pytest.mark.parametrize("args, words", [
    (["harsha9", "nosuch", "--source", "s"], ("output:", "no output 'nosuch'")),
    (["harsha9", "sth", "--source", "s", "--envelope", "1.5"], ("--envelope", "[0, 1)")),
    (["harsha9", "sth", "--source", " "], ("--source",)),
])
def test_bad_target_command_options_are_one_line(tmp_path, capsys, args, words):
    out = tmp_path / "t.csv"
    rc = main(["target", *args, "--out", str(out)])
    captured = capsys.readouterr()
    assert_error_line(rc, captured.err, *words, out=captured.out)
    assert not out.exists()


# --------------------------------------------------------------------------- stdout closed or gone

def _closed_stdout() -> None:
    """``preexec_fn``: the command starts with its stdout closed, as after ``>&-``."""
    os.close(1)


@pytest.mark.parametrize("args", [["--json", "-"], []], ids=["json", "text"])
def test_describe_with_stdout_closed_is_an_output_error(args):
    # before: exit status 0 and nothing written anywhere (Python's sys.stdout is None
    # then, and print() to None writes nothing); now as stdout on /dev/full: one line,
    # status 1 (tests/run/test_attack_env.py)
    proc = subprocess.run([seatopt_exe(), "describe", "harsha9", *args], preexec_fn=_closed_stdout,
                          stderr=subprocess.PIPE, text=True, timeout=120)
    assert_error_line(proc.returncode, proc.stderr, "cannot write the output",
                      "standard output is closed", status=1)


def test_describe_json_into_a_closed_pipe_is_a_broken_pipe():
    # the reader is gone before the first byte (``| head -c 10`` that exits at once):
    # the broken-pipe line and status 141, as `run`'s closed-pipe test. (A reader that
    # takes 10 bytes and leaves after the whole 26 kB fitted into the pipe's buffer sees
    # exit 0: every byte was written.)
    read, write = os.pipe()
    os.close(read)
    try:
        proc = subprocess.run([seatopt_exe(), "describe", "harsha9", "--json", "-"], stdout=write,
                              stderr=subprocess.PIPE, text=True, timeout=120)
    finally:
        os.close(write)
    assert "broken pipe" in assert_error_line(proc.returncode, proc.stderr, status=141,
                                              prefix="seatopt:")


# --------------------------------------------------------------------------- frequencies too high

def test_curves_refuses_an_fmax_whose_omega_squared_overflows(tmp_path, capsys):
    # before: "the response is not finite at 11 of 11 frequencies ...: the system is
    # singular there"; (2 pi f)^2 overflows to inf above about 2.1e153 Hz
    out = tmp_path / "c.csv"
    rc = main(["curves", "harsha9", "--fmin", "0", "--fmax", "1e299", "--df", "1e298", "--out", str(out)])
    line = assert_error_line(rc, capsys.readouterr().err, "--fmax", "(2 pi f)^2", "finite", "1e+299")
    assert "singular" not in line
    assert not out.exists()


def test_curves_takes_the_highest_fmax_whose_omega_squared_is_finite(tmp_path):
    # the bound is where the float overflows, not a rounded number: just below it, the
    # curves are computed (a transmissibility of 0 there)
    top = float(np.sqrt(np.finfo(float).max) / (2 * np.pi) * (1 - 1e-12))
    assert np.isfinite((2 * np.pi * top) ** 2)
    out = tmp_path / "c.csv"
    assert main(["curves", "harsha9", "--fmin", str(top / 2), "--fmax", repr(top), "--df", repr(top / 2),
                 "--out", str(out)]) == 0
    assert len(pd.read_csv(out)) == 2


def test_the_api_refuses_a_frequency_whose_omega_squared_overflows():
    from seatopt.errors import ModelError

    model = load_model("harsha9")
    with pytest.raises(ModelError, match=r"\(2 pi f\)\^2") as err:
        model.frequency_response([1.0, 3e153])
    assert "3e+153" in str(err.value)


# --------------------------------------------------------------------------- unstable designs

UNSTABLE = """\
name: spring
description: a mass on a spring whose stiffness s*k can be made negative
dofs:
  z1: {kind: translation, direction: vertical, description: "mass"}
inputs:
  z0: {kind: translation, direction: vertical, description: "base"}
parameters:
  m: {value: 1, kind: mass}
  k: {value: 1000, kind: stiffness}
  s: {value: 1, kind: dimensionless, description: "sign of the spring"}
  c: {value: 10, kind: damping}
inertia:
  m_z1: {coefficient: m, of: {z1: 1}}
elements:
  body: {k: s*k, c: c, delta: {z1: 1, z0: -1}}
outputs:
  t: {response: {z1: 1}, input: z0}
"""


@pytest.mark.parametrize("model, sets", [
    ("file", ["s=-1"]),  # the spring pushes the mass away: m x'' + c x' - k x = 0 grows
    ("headrest10", ["kr=1", "k5h=0", "c5h=0"]),  # a neck too weak for the head against gravity
], ids=["negative-spring", "headrest10-weak-neck"])
def test_curves_of_an_unstable_design_says_so_in_one_line(model, sets, tmp_path, capsys):
    if model == "file":
        (tmp_path / "spring.yaml").write_text(UNSTABLE)
        model = str(tmp_path / "spring.yaml")
    out = tmp_path / "c.csv"
    rc = main(["curves", model, *[a for s in sets for a in ("--set", s)], "--out", str(out)])
    captured = capsys.readouterr()
    assert rc == 0 and out.exists() and captured.out.startswith(f"wrote {out}")
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("seatopt: warning:"), lines
    assert "unstable" in lines[0] and "steady-state" in lines[0]


def test_curves_of_the_spring_with_its_sign_kept_says_nothing_the_roots_are_stable(tmp_path, capsys):
    # independent: the roots of m s^2 + c s + s*k, stable for s = 1, one > 0 for s = -1
    assert np.all(np.roots([1, 10, 1000]).real < 0) and np.roots([1, 10, -1000]).real.max() > 0
    (tmp_path / "spring.yaml").write_text(UNSTABLE)
    assert main(["curves", str(tmp_path / "spring.yaml"), "--out", str(tmp_path / "c.csv")]) == 0
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("model", ["harsha9", "headrest10"])
def test_curves_of_a_shipped_model_says_nothing_about_stability(model, tmp_path, capsys):
    assert main(["curves", model, "--out", str(tmp_path / "c.csv")]) == 0
    assert capsys.readouterr().err == ""
