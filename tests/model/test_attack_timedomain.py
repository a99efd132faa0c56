"""Attacks on end stops, friction and the time-domain terms through the shipped suspension
seat experiment (issue 25, the time-domain surfaces).

Hostile ``--set`` values on ``suspension_seat_vdv`` through ``seatopt validate`` and
``seatopt run``: each is one located ``seatopt: error:`` line naming the field, exit
status 2, before any work (no run folder made).
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers.attack import refused_in as refused

from seatopt.model.core import load_model

EXP = "suspension_seat_vdv"
SHORT = ["--seeds", "1", "--workers", "1", "--set", "optimizer.population=4",
         "--set", "optimizer.max_generations=1", "--set", "optimizer.polish.budget=0"]


@pytest.fixture
def cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


FIXED = {
    # were accepted: the run finished with every design inadmissible ("travel margin nan m")
    "stop limit 0": ("model.parameters.stroke=0", "--set model.parameters.stroke",
                     "elements.susp.stops.upper", "lower < upper", "every design"),
    "stroke negative": ("model.parameters.stroke=-1", "--set model.parameters.stroke",
                        "lower < upper"),
    "friction velocity 0": ("model.parameters.vfric=0", "--set model.parameters.vfric",
                            "elements.susp.friction.velocity", "> 0", "every design"),
}


@pytest.mark.parametrize("command", ["validate", "run"])
@pytest.mark.parametrize("case", list(FIXED))
def test_fixed_parameters_that_make_every_design_inadmissible_are_refused(case, command, capsys,
                                                                          cwd):
    setting, *words = FIXED[case]
    extra = SHORT + ["--out", str(cwd / "runs")] if command == "run" else []
    refused([command, EXP, "--set", setting, *extra], capsys, cwd, "suspension_seat_vdv.yaml",
            *words)


def test_variables_that_reach_an_admissible_part_are_not_refused():
    """The refusal is for parts no variable moves: a stroke that is a variable in [-0.1, 0.1]
    (inadmissible below 0, admissible above) is left to the optimiser's penalty; a fixed
    stroke of 0 is refused; a variable friction force from 0 (admissible: >= 0) is fine."""
    m = load_model("suspension_seat")
    base = m.params({"stroke": 0.0})[0]
    assert m.fixed_nonlinear_problem(base, ["stroke"], [-0.1], [0.1]) is None
    found = m.fixed_nonlinear_problem(base, ["ffric"], [0.0], [150.0])
    assert found is not None and found[:3] == ("susp", "stops", "upper")
    assert m.fixed_nonlinear_problem(m.params()[0], ["ffric"], [0.0], [150.0]) is None
    # the check reads the parts as the simulator does: this design's stops are inadmissible
    assert not m.nonlinear_parts(base[None, :], check=False).admissible[0]
    assert np.isfinite(m.params()[0]).all()


TERMS = {
    # was accepted and run: a VDV weighted by Wk at a rate whose Nyquist frequency is 50 Hz
    "rate 100 Hz": ("objective.terms.head_vdv.fs=100", "objective.terms.head_vdv.fs",
                    "Wk", "at least 160 Hz"),
    # was "--set objective.terms.head_vdv.duration: ... time steps ...": the warm-up's fault
    "warm-up 1e9 s": ("objective.terms.head_vdv.warmup=1e9", "objective.terms.head_vdv.warmup",
                      "SEATOPT_MAX_TIME_SAMPLES"),
    # was "seatopt: error: duration: the record is too short" after "running 1 seed(s)":
    # no file, no term, and the run had started
    # was accepted: the history dropped everything above 250 Hz of a 0.5-2000 Hz white input
    "band above Nyquist": ("objective.terms.head_vdv.spectrum={kind: white, fmin: 0.5, "
                           "fmax: 2000, rms: 1}", "objective.terms.head_vdv.fs", "2000 Hz",
                           "at least 4000 Hz"),
    "duration 1e-300 s": ("objective.terms.head_vdv.duration=1e-300",
                          "objective.terms.head_vdv.duration", "0 samples"),
}


@pytest.mark.parametrize("command", ["validate", "run"])
@pytest.mark.parametrize("case", list(TERMS))
def test_time_settings_of_a_term_are_refused_naming_the_field(case, command, capsys, cwd):
    setting, *words = TERMS[case]
    extra = SHORT + ["--out", str(cwd / "runs")] if command == "run" else []
    refused([command, EXP, "--set", setting, *extra], capsys, cwd, "suspension_seat_vdv.yaml",
            *words)


@pytest.mark.parametrize("command", ["curves", "comfort"])
def test_the_frequency_domain_refuses_the_nonlinear_seat_in_one_line(command, capsys, cwd):
    """Held on today's code; kept: the README promises that the frequency-domain paths refuse
    a model with stops or friction in one line (a hostile --set does not change that)."""
    argv = [command, "suspension_seat", "--set", "stroke=0.2", "--set", "ffric=1e6"]
    if command == "curves":
        argv += ["--out", str(cwd / "c.csv")]
    refused(argv, capsys, cwd, "suspension_seat.yaml", "end stops/friction", "time domain")
