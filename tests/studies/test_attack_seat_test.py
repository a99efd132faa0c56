"""Attacks on ``seatopt seat-test`` specs (issue 25, the time-domain surfaces).

The shipped example, shortened (4 s of floor input, a three-point damping sweep), with one
field made hostile: each is one located ``seatopt: error:`` line (file, field, line), exit
status 2, nothing written; a diverging simulation is refused, never written as NaN.
"""

from __future__ import annotations

import copy
import shutil

import numpy as np
import pytest
import yaml
from helpers import ROOT
from helpers.attack import refused_in as refused

SHIPPED = ROOT / "configs" / "seat_tests"
MODELS = ROOT / "configs" / "models"


def short_spec() -> dict:
    d = yaml.safe_load((SHIPPED / "suspension_seat_example.yaml").read_text())
    d["model"] = str(MODELS / "suspension_seat.yaml")
    d["seat"].update(duration=4, warmup=1)
    d["damping"].update(model=str(MODELS / "suspension_seat_inert_mass.yaml"), settle=2, cycles=2,
                        samples_per_cycle=50, frequencies={"start": 1.0, "stop": 2.0, "step": 0.5})
    return d


def write_spec(tmp_path, **changes) -> str:
    """The short spec with ``changes`` ({"damping.mass": 1e300}) in ``tmp_path/spec.yaml``."""
    d = copy.deepcopy(short_spec())
    for key, value in changes.items():
        *parents, last = key.split(".")
        node = d
        for p in parents:
            node = node[p]
        node[last] = value
    shutil.copy(SHIPPED / "illustrative_floor_psd.csv", tmp_path / "illustrative_floor_psd.csv")
    (tmp_path / "spec.yaml").write_text(yaml.safe_dump(d))
    return str(tmp_path / "spec.yaml")


@pytest.fixture
def cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


HOSTILE = {
    # were "m1: parameter m1 must be 0 or of magnitude 1e-12 to 1e+12 ...": the model's
    # parameter, not the spec's field that set it
    "body mass 1e300": ({"persons.members": {"giant": {"body_mass": 1e300}}},
                        "spec.yaml:", "persons.members.giant.body_mass", "giant"),
    "reference mass 1e-300": ({"persons.reference_body_mass": 1e-300},
                              "spec.yaml:", "persons.members.", "body_mass"),
    "inert mass 1e300": ({"damping.mass": 1e300}, "spec.yaml:", "damping.mass", "minert"),
    # was three stderr lines: two RuntimeWarnings and "simulate: input 'z0' acc must be a 1-D
    # array of finite numbers" (no file, no field)
    "sweep at 1e300 Hz": ({"damping.frequencies": {"start": 1e300, "stop": 2e300, "step": 1e299}},
                          "spec.yaml:", "damping.frequencies.stop", "floating-point"),
    # ran and wrote a SEAT weighted by Wk at a rate whose Nyquist frequency is 50 Hz
    "seat rate 100 Hz": ({"seat.fs": 100}, "spec.yaml:", "seat.fs", "Wk", "at least 160 Hz"),
    # held on today's code; kept: the README's promise of one located line for a bad spec
    "sweep reversed": ({"damping.frequencies": {"start": 3, "stop": 0.5, "step": 0.1}},
                       "damping.frequencies", "stop must be greater than start"),
    "one point": ({"damping.frequencies": {"start": 1, "stop": 1, "step": 0.1}},
                  "damping.frequencies", "stop must be greater than start"),
    "10^300 points": ({"damping.frequencies": {"start": 1, "stop": 2, "step": 1e-300}},
                      "damping.frequencies", "more than 1000"),
    "amplitude 0": ({"damping.amplitude": 0}, "damping.amplitude", "greater than 0"),
    "amplitude negative": ({"damping.amplitude": -0.01}, "damping.amplitude", "greater than 0"),
    "amplitude huge": ({"damping.amplitude": 1e9}, "damping.amplitude", "less than or equal"),
    "unknown test": ({"tests": ["vibration"]}, "tests", "unknown key"),
    "unknown weighting": ({"weighting": "Wz"}, "unknown weighting"),
}


@pytest.mark.parametrize("case", list(HOSTILE))
def test_a_hostile_spec_is_one_located_line(case, capsys, cwd):
    changes, *words = HOSTILE[case]
    refused(["seat-test", write_spec(cwd, **changes)], capsys, cwd, *words)


def test_a_diverging_seat_is_refused_and_nothing_written(capsys, cwd):
    """Stiff end stops 1e-12 m apart make the simulation NaN: it wrote seat_test.parquet
    with NaN values marked FAIL, then ended in a matplotlib traceback ("Axis limits cannot be
    NaN or Inf"). It must be one line naming the design, and nothing written."""
    (cwd / "diverging.yaml").write_text(
        f"extends: {MODELS / 'suspension_seat.yaml'}\nname: diverging_seat\nparameters:\n"
        "  kstop: {value: 1.0e12, kind: stiffness}\n  stroke: {value: 1.0e-12, kind: length}\n")
    refused(["seat-test", write_spec(cwd), "--design", str(cwd / "diverging.yaml"),
             "--out", str(cwd / "out")], capsys, cwd, "diverging.yaml", "not finite", "diverged")


def test_an_output_folder_that_is_a_file_is_refused_before_the_simulations(capsys, cwd,
                                                                           monkeypatch):
    """``--out`` naming a file was refused only after both tests had been simulated."""
    import seatopt.studies.seat_test as st

    def not_called(*a, **k):
        raise AssertionError("the seat test was simulated before --out was checked")

    spec = write_spec(cwd)
    (cwd / "afile").write_text("precious\n")
    monkeypatch.setattr(st, "simulate", not_called)
    refused(["seat-test", spec, "--out", str(cwd / "afile")], capsys, cwd, "afile", "is a file")
    assert (cwd / "afile").read_text() == "precious\n"


@pytest.mark.parametrize("c", [50.0, 150.0, 450.0])  # damping ratios 0.035, 0.10, 0.31
def test_the_peak_frequency_is_refined_beyond_the_grid_step(c):
    """The damping test's peak frequency was the grid's (up to half a step off). Against the
    closed form ``|k + i w c| / |k - w^2 m + i w c|`` (m 75 kg, k 7000 N/m) and its peak
    found by scipy to 1e-10 Hz: the refined frequency lies within 0.25 steps on grids of
    0.05 and 0.2 Hz at eight offsets, and closer on average than the grid's own."""
    from scipy.optimize import minimize_scalar

    from seatopt.studies.seat_test import peak_frequency

    def closed_form(f):
        w = 2 * np.pi * f
        return np.abs(7000 + 1j * w * c) / np.abs(7000 - w**2 * 75 + 1j * w * c)

    true = minimize_scalar(lambda f: -closed_form(f), bounds=(0.5, 3.0), method="bounded",
                           options={"xatol": 1e-10}).x
    for step in (0.05, 0.2):
        refined, grid = [], []
        for offset in np.linspace(0, step, 8, endpoint=False):
            f = 0.6 + offset + step * np.arange(int(2.0 / step))
            y = closed_form(f)
            refined.append(abs(peak_frequency(f, y) - true) / step)
            grid.append(abs(f[np.argmax(y)] - true) / step)
        assert max(refined) < 0.25, (step, refined)
        assert np.mean(refined) < np.mean(grid), (step, refined, grid)
    # at an end of the grid, and on a flat top, the grid's own frequency
    f = np.array([1.0, 1.5, 2.0])
    assert peak_frequency(f, np.array([3.0, 2.0, 1.0])) == 1.0
    assert peak_frequency(f, np.array([1.0, 1.0, 1.0])) == 1.0
