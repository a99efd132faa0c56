"""Attack suite, occupant models (issue 25 "Done means"): ``describe --json`` of models
whose modes are overdamped or rigid, its output paths, biodynamic outputs of an input that
drives nothing, and ``seatopt target``'s output names.

docs/guide/occupants.md promises valid JSON where "a number that does not apply (the
frequency of an overdamped decay) is null"; JSON has no NaN or Infinity.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from helpers import assert_error_line

from seatopt.cli import main

# one mass on a spring and a damper far above critical (zeta = c / (2 sqrt(k m)) = 50) and
# one free mass (no element): two overdamped decays and a rigid pair
OVERDAMPED = """\
name: over
description: an overdamped oscillator beside a free mass
dofs:
  z1: {kind: translation, direction: vertical, description: "held mass"}
  z2: {kind: translation, direction: vertical, description: "free mass"}
inputs:
  z0: {kind: translation, direction: vertical, description: "base"}
parameters:
  m: {value: 1, kind: mass}
  k: {value: 1, kind: stiffness}
  c: {value: 100, kind: damping}
inertia:
  m_z1: {coefficient: m, of: {z1: 1}}
  m_z2: {coefficient: m, of: {z2: 1}}
elements:
  body: {k: k, c: c, delta: {z1: 1, z0: -1}}
outputs:
  t: {response: {z1: 1}, input: z0}
"""


def _model(tmp: Path, text: str = OVERDAMPED) -> Path:
    path = tmp / "over.yaml"
    path.write_text(text)
    return path


def _no_nan(text: str) -> dict:
    def refuse(token: str):
        raise AssertionError(f"{token} in the JSON")

    return json.loads(text, parse_constant=refuse)


def test_describe_json_of_overdamped_and_rigid_modes_is_valid_and_null_where_nothing_applies(
        tmp_path, capsys):
    # before: an overdamped decay had frequency_hz 0.0 (the guide says null), a rigid
    # motion a decay rate of -0.0
    assert main(["describe", str(_model(tmp_path)), "--json", "-"]) == 0
    data = _no_nan(capsys.readouterr().out)
    modes = data["damped_modes"]
    kinds = sorted(m["kind"] for m in modes)
    assert kinds == ["overdamped", "overdamped", "rigid", "rigid"]
    # the decays are the roots of m s^2 + c s + k = 0, written here
    m, k, c = 1.0, 1.0, 100.0
    roots = sorted((c + s * math.sqrt(c * c - 4 * k * m)) / (2 * m) for s in (-1, 1))
    decays = sorted(x["decay_rate_1_s"] for x in modes if x["kind"] == "overdamped")
    assert decays == pytest.approx(roots, rel=1e-9)
    for x in modes:
        if x["kind"] == "overdamped":
            assert x["frequency_hz"] is None and x["damping_ratio"] == pytest.approx(1.0)
        else:
            assert x["damping_ratio"] is None
            assert math.copysign(1.0, x["decay_rate_1_s"]) == 1.0  # 0.0, not -0.0


@pytest.mark.parametrize("kind", ["dangling", "directory", "loop"])
def test_describe_json_to_a_path_it_cannot_write_is_one_line_and_writes_nothing(kind, tmp_path,
                                                                                capsys):
    # dangling before: the JSON replaced the symlink (exit 0); the other two held
    out = tmp_path / "m.json"
    if kind == "dangling":
        out.symlink_to(tmp_path / "nowhere.json")
    elif kind == "directory":
        out.mkdir()
    else:
        out.symlink_to(out)
    rc = main(["describe", "harsha9", "--json", str(out)])
    assert_error_line(rc, capsys.readouterr().err, "m.json")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.json"]
    assert out.is_symlink() or out.is_dir()


def test_target_to_a_dangling_symlink_is_refused(tmp_path, capsys):
    # before: the table and its sidecar replaced the symlink (exit 0)
    out = tmp_path / "t.csv"
    out.symlink_to(tmp_path / "nowhere.csv")
    rc = main(["target", "harsha9", "sth", "--source", "s", "--out", str(out)])
    assert_error_line(rc, capsys.readouterr().err, "t.csv", "dangling")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]


@pytest.mark.parametrize("kind", ["apparent_mass", "impedance"])
def test_a_biodynamic_output_of_an_input_that_drives_nothing_is_one_located_line(kind, tmp_path,
                                                                                 capsys):
    # held before (a model-file check); kept: the guide says these kinds are computed from
    # the elements attached to the input, so an input with none has no driving-point force
    text = OVERDAMPED.replace('  z0: {kind: translation, direction: vertical, description: "base"}',
                              '  z0: {kind: translation, direction: vertical, description: "base"}\n'
                              '  z9: {kind: translation, direction: vertical, description: "loose"}')
    text += f"  x: {{kind: {kind}, input: z9}}\n"
    rc = main(["curves", str(_model(tmp_path, text)), "--out", str(tmp_path / "c.csv")])
    assert_error_line(rc, capsys.readouterr().err, "over.yaml", "outputs.x.input", "z9")
    assert not (tmp_path / "c.csv").exists()


def test_describe_json_of_an_unstable_model_is_valid_and_says_unstable(tmp_path, capsys):
    # held before; kept: the guide's schema (kind, null where nothing applies, no NaN). A
    # negative stiffness (0 - k) pushes the held mass away: one real root s > 0 of
    # m s^2 + c s - k = 0, a growth rate the JSON gives as a negative decay rate
    model = _model(tmp_path, OVERDAMPED.replace("body: {k: k,", "body: {k: 0 - k,"))
    assert main(["describe", str(model), "--json", "-"]) == 0
    modes = _no_nan(capsys.readouterr().out)["damped_modes"]
    unstable = [m for m in modes if m["kind"] == "unstable"]
    m, k, c = 1.0, 1.0, 100.0
    growth = (-c + math.sqrt(c * c + 4 * k * m)) / (2 * m)
    assert len(unstable) == 1 and unstable[0]["decay_rate_1_s"] == pytest.approx(-growth, rel=1e-9)


def test_a_design_file_value_the_model_cannot_hold_is_located_in_the_file(tmp_path, capsys):
    # before: "seatopt: error: k1v: parameter k1v must be 0 or of magnitude 1e-12 to 1e+12
    # in SI units ..., found 1e+300" (no file, no line)
    d = tmp_path / "d.yaml"
    d.write_text("seatopt_design: 1\nmodel: harsha9\nparameters:\n  k2v: {value: 20000, unit: N/m}\n"
                 "  k1v: {value: 1.0e+300, unit: N/m}\n")
    rc = main(["describe", str(d)])
    assert_error_line(rc, capsys.readouterr().err, "d.yaml:5", "parameters.k1v", "1e+300")
