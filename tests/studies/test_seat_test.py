"""``seatopt seat-test``: the ISO 10326-1 procedure on a model (SEAT per test person, the
damping test), its outputs, and bad specs.

Independent references: the spectral SEAT of a linear seat, ``sqrt(int G |H|^2 |W|^2 df /
int G |W|^2 df)``, with ``H`` from the frequency domain and ``W`` the weighting's magnitude;
the closed-form transmissibility ``|k + i w c| / |k - w^2 m + i w c|`` of a linear mass on a
spring and damper.
"""

from __future__ import annotations

import shutil
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import assert_error_line

from seatopt.cli import main
from seatopt.comfort.spectra import TableSpectrum
from seatopt.comfort.weighting import weighting_magnitude
from seatopt.io import read_metadata
from seatopt.model.core import load_model
from seatopt.studies.seat_test import load_seat_test, run_seat_test, seat_test_id

SHIPPED = Path(__file__).resolve().parents[2] / "configs" / "seat_tests"

# A linear seat (the shipped suspension without its end stops and friction) with the seat
# surface as an output, and its damping-test rig under an inert mass.
LINEAR = """
extends: suspension_seat
name: suspension_seat_linear
elements:
  susp: {k: ks, c: cs, delta: {zs: 1, z0: -1}}
outputs:
  seat_point: {response: {z2: 1}, input: z0}
"""
LINEAR_RIG = """
extends: suspension_seat_inert_mass
name: suspension_seat_linear_rig
elements:
  susp: {k: ks, c: cs, delta: {zs: 1, z0: -1}}
"""
SPEC = """
name: linear_test
model: linear.yaml
input: z0
weighting: Wk
seat_surface: {output: seat_point}
persons:
  reference_body_mass: 78.2
  masses: [m1, m2, m3, m4, m5]
  members: {light: {body_mass: 55}, heavy: {body_mass: 98}}
seat:
  spectrum: {kind: table, file: psd.csv, quantity: acceleration}
  duration: 40
  warmup: 5
  fs: 400
damping:
  model: rig.yaml
  mass_parameter: minert
  mass: 60
  response: {output: seat_pan}
  amplitude: 0.005
  frequencies: {start: 0.8, stop: 2.4, step: 0.4}
  settle: 10
  cycles: 3
  samples_per_cycle: 200
limits: {seat: 0.6, transmissibility: 3.0}
"""


def linear_setup(tmp_path: Path, spec: str = SPEC) -> Path:
    (tmp_path / "linear.yaml").write_text(textwrap.dedent(LINEAR).lstrip())
    (tmp_path / "rig.yaml").write_text(textwrap.dedent(LINEAR_RIG).lstrip())
    shutil.copy(SHIPPED / "illustrative_floor_psd.csv", tmp_path / "psd.csv")
    path = tmp_path / "spec.yaml"
    path.write_text(textwrap.dedent(spec).lstrip())
    return path


def test_seat_of_a_linear_seat_is_the_spectral_seat_and_the_rig_the_closed_form(tmp_path):
    t = load_seat_test(linear_setup(tmp_path))
    res = run_seat_test(t)
    tab = res.table.set_index(["case", "quantity"])["value"]

    # SEAT against the spectral form, per person
    f = np.linspace(0.05, 60, 12000)
    G = TableSpectrum(kind="table", file=str(tmp_path / "psd.csv")).load().acceleration_psd(f)
    W2 = weighting_magnitude("Wk", f) ** 2
    model = load_model(tmp_path / "linear.yaml")
    H = np.abs(model.frequency_response(f, t.persons, outputs=["seat_point"], method="direct")
               .response[:, 0, :])
    floor = np.sqrt(np.trapezoid(G * W2, f))
    for b, case in enumerate(["light (55 kg)", "heavy (98 kg)"]):
        spectral = np.sqrt(np.trapezoid(G * W2 * H[b] ** 2, f)) / floor
        assert tab[(case, "SEAT")] == pytest.approx(spectral, rel=0.01)
        assert tab[(case, "a_w_floor")] == pytest.approx(floor, rel=0.01)
    # the heavy person's segment masses are scaled by 98 / 78.2, the seat's own mass is not
    i = model.param_index
    assert t.persons[1, i["m2"]] == pytest.approx(model.nominal[i["m2"]] * 98 / 78.2)
    assert t.persons[1, i["ms"]] == model.nominal[i["ms"]]

    # the damping test against the closed form of the linear rig (mass ms + 60 kg)
    nom = dict(zip(model.param_names, model.nominal, strict=True))
    m, k, c = nom["ms"] + 60, nom["ks"], nom["cs"]
    w = 2 * np.pi * res.curve["frequency_hz"].to_numpy()
    exact = np.abs(k + 1j * w * c) / np.abs(k - w**2 * m + 1j * w * c)
    np.testing.assert_allclose(res.curve["transmissibility"], exact, rtol=2e-3)
    peak = res.table[res.table.quantity == "peak_transmissibility"].iloc[0]
    assert peak.value == pytest.approx(exact.max(), rel=2e-3) and peak.passed == bool(exact.max() <= 3)
    seat = res.table[res.table.quantity == "SEAT"]
    assert list(seat.passed) == [bool(v <= 0.6) for v in seat.value]
    assert res.passed == all(seat.passed) and peak.passed


def test_the_shipped_example_end_to_end(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["seat-test", "suspension_seat_example"]) == 0
    out = capsys.readouterr().out
    (folder,) = (tmp_path / "runs" / "seat_test" / "suspension_seat_example").iterdir()
    t = load_seat_test("suspension_seat_example")
    assert folder.name == seat_test_id(t)  # the content hash
    names = {p.name for p in folder.iterdir()}
    assert {"seat_test.parquet", "damping.parquet", "seat_test.md", "seat_test.json",
            "seat_test.png"} <= names
    tab = pd.read_parquet(folder / "seat_test.parquet")
    seat = tab[tab.quantity == "SEAT"]
    assert list(seat.case) == ["light (55 kg)", "heavy (98 kg)"]
    # SEAT is the ratio of the two weighted RMS values the table reports
    for case in seat.case:
        v = tab[tab.case == case].set_index("quantity")["value"]
        assert v["SEAT"] == pytest.approx(v["a_w_seat"] / v["a_w_floor"], rel=1e-12)
    curve = pd.read_parquet(folder / "damping.parquet")
    units = read_metadata(folder / "damping.parquet")
    assert "Hz" in str(units) and len(curve) == 51
    peak = tab[tab.quantity == "peak_transmissibility"].iloc[0]
    assert peak.value == curve.transmissibility.max() and peak.value > 1
    # friction and stops: the nonlinear seat's peak lies below the linear rig's at this amplitude
    rig = load_model("suspension_seat_inert_mass")
    nom = dict(zip(rig.param_names, rig.nominal, strict=True))
    m, k, c = nom["ms"] + 75, nom["ks"], nom["cs"]
    w = 2 * np.pi * curve.frequency_hz.to_numpy()
    linear = np.abs(k + 1j * w * c) / np.abs(k - w**2 * m + 1j * w * c)
    assert peak.value < linear.max()
    md = (folder / "seat_test.md").read_text()
    assert "| seat | light (55 kg) | SEAT |" in md and ("PASS" in md.splitlines()[0])
    assert "illustrative" in md and "result: PASS" in out
    # a second run with another limit is another folder
    spec = tmp_path / "other.yaml"
    spec.write_text((SHIPPED / "suspension_seat_example.yaml").read_text()
                    .replace("  seat: 1.0", "  seat: 0.6"))
    shutil.copy(SHIPPED / "illustrative_floor_psd.csv", tmp_path)
    assert main(["seat-test", str(spec)]) == 0
    assert "result: FAIL" in capsys.readouterr().out
    assert len(list((tmp_path / "runs" / "seat_test" / "suspension_seat_example").iterdir())) == 2


@pytest.mark.parametrize("old, new, words", [
    ("weighting: Wk", "weighting: Wk\ncolour: red", ["spec.yaml:5", "colour"]),
    ("masses: [m1, m2, m3, m4, m5]", "masses: [m1, k1v]", ["spec.yaml:8", "persons.masses.1",
                                                         "not a mass parameter"]),
    ("input: z0", "input: z9", ["spec.yaml:3", "no input 'z9'"]),
    ("file: psd.csv", "file: missing.csv", ["missing.csv", "not found"]),
    ("{output: seat_point}", "{output: head}", ["spec.yaml:5", "no output 'head'"]),
    ("mass_parameter: minert", "mass_parameter: ks", ["spec.yaml:17", "damping.mass_parameter"]),
    ("mass: 60", "mass: -60", ["spec.yaml:18", "damping.mass"]),
    ("stop: 2.4", "stop: 0.5", ["damping.frequencies", "stop must be greater"]),
    ("limits: {seat: 0.6, transmissibility: 3.0}", "limits: {}", ["limits", "at least one limit"]),
    ("duration: 40", "duration: 1e9", ["spec.yaml", "seat", "SEATOPT_MAX"]),
    ("model: linear.yaml", "model: nowhere.yaml", ["nowhere.yaml"]),
])
def test_a_bad_spec_is_one_located_line(tmp_path, capsys, old, new, words):
    path = linear_setup(tmp_path)
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new))
    rc = main(["seat-test", str(path), "--out", str(tmp_path / "out")])
    cap = capsys.readouterr()
    assert_error_line(rc, cap.err, *words, out=cap.out)
    assert not (tmp_path / "out").exists()


def test_a_design_file_replaces_the_spec_model_in_both_tests(tmp_path):
    path = linear_setup(tmp_path)
    design = tmp_path / "best.yaml"
    design.write_text(f"seatopt_design: 1\nmodel: {tmp_path / 'linear.yaml'}\nparameters:\n"
                      "  ks: {value: 4000, unit: N/m}\n  cs: {value: 900, unit: N*s/m}\n")
    t = load_seat_test(path, design=str(design))
    i, r = t.model.param_index, t.rig.param_index
    assert (t.persons[:, i["ks"]] == 4000).all() and (t.persons[:, i["cs"]] == 900).all()
    # the rig takes the design's suspension and the spec's inert mass
    assert t.rig_row[0, r["ks"]] == 4000 and t.rig_row[0, r["cs"]] == 900
    assert t.rig_row[0, r["minert"]] == 60
    assert seat_test_id(t) != seat_test_id(load_seat_test(path))
