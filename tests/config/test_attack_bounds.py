"""Attack suite, derived bounds: a design variable whose bounds, as the GA sees them (a
``scale`` times the nominal value, an integer's rounded), or an occupant whose body mass
scales a segment mass, would reach a parameter beyond the admissible magnitudes (0, or
1e-12 to 1e12 in SI units) is refused by ``validate`` and ``run`` in one located line,
before anything is written; before, validate passed it and the run ended in an
unlocated line about "design 1" after its first seed.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from helpers import assert_error_line

from seatopt.cli import main
from seatopt.design.experiment import load_experiment

# harsha9's pelvis cushion spring k2v is 151625 N/m, its upper torso m4 20 kg
SMALL = {"name": "bounds", "model": {"name": "harsha9"},
         "objective": {"w1": 0.5, "w2": 0.5,
                       "bands": {"horizontal": {"output": "sth_x", "fmin": 1.0, "fmax": 2.0},
                                 "vertical": {"output": "sth", "fmin": 4.0, "fmax": 8.0}},
                       "grid": {"fmin": 0.5, "fmax": 20.0, "df": 0.05}},
         "optimizer": {"population": 10, "max_generations": 3, "seeds": [0], "encoding": "linear"}}
OCCUPANT = {"reference_body_mass": 78.2, "members": {"big": {"body_mass": 78.2}}}

# case: (variables, occupants, field, words of the line)
REFUSED = {
    "scale-upper": ({"k2v": {"scale": [0.5, 1.0e9]}}, None, "variables.k2v",
                    ["upper bound 1.51625e+14 (scale 1e+09 x nominal 151625) exceeds 1e+12 (SI)"]),
    "scale-upper-with-occupants": ({"k2v": {"scale": [0.5, 1.0e9]}}, OCCUPANT, "variables.k2v",
                                   ["upper bound 1.51625e+14", "exceeds 1e+12"]),
    "scale-lower": ({"k2v": {"scale": [1.0e-20, 1], "integer": False}}, None, "variables.k2v",
                    ["lower bound 1.51625e-15 (scale 1e-20 x nominal 151625) is below 1e-12 (SI)"]),
    "scale-both-tiny": ({"k2v": {"scale": [1.0e-20, 1.0e-18], "integer": False}}, None,
                        "variables.k2v", ["lower bound 1.51625e-15", "below 1e-12"]),
    "explicit-lower": ({"c1v": {"lower": 1.0e-20, "upper": 1000, "integer": False}}, None,
                       "variables.c1v", ["lower bound 1e-20 is below 1e-12 (SI) and not 0"]),
    "explicit-upper-tiny": ({"c1v": {"lower": 0, "upper": 1.0e-14, "integer": False}}, None,
                            "variables.c1v", ["upper bound 1e-14 is below 1e-12"]),
    "body-mass": ({"k2v": {"lower": 1600, "upper": 160000}},
                  {"reference_body_mass": 78.2, "members": {"big": {"body_mass": 1.0e14}}},
                  "occupants.members.big.body_mass",
                  ["parameter m1 scaled by body_mass / reference_body_mass", "1e+12"]),
    "body-mass-tiny": ({"k2v": {"lower": 1600, "upper": 160000}},
                       {"reference_body_mass": 78.2, "members": {"small": {"body_mass": 1.0e-300}}},
                       "occupants.members.small.body_mass", ["parameter m1", "magnitude"]),
}


def experiment(folder: Path, variables: dict, occupants: dict | None) -> Path:
    data = {**SMALL, "variables": variables, "output": str(folder / "runs")}
    if occupants is not None:
        data["occupants"] = occupants
    path = folder / "e.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.parametrize("case", list(REFUSED))
@pytest.mark.parametrize("command", ["validate", "run"])
def test_derived_bounds_beyond_the_magnitudes_are_refused(command, case, tmp_path, capsys):
    variables, occupants, field, words = REFUSED[case]
    path = experiment(tmp_path, variables, occupants)
    argv = [command, str(path)] + (["--workers", "1"] if command == "run" else [])
    rc = main(argv)
    out, err = capsys.readouterr()
    line = assert_error_line(rc, err, f"{path}:", f": {field}: ", *words, out=out)
    assert "design 1" not in line
    assert not (tmp_path / "runs").exists(), "the run started"


@pytest.mark.parametrize("variables, occupants", [
    ({"k2v": {"scale": [0.5, 6.0e6]}}, None),  # 9.1e11 N/m: inside
    ({"k2v": {"scale": [1.0e-20, 1]}}, None),  # integer: the lower bound rounds up to 1 N/m
    ({"k2v": {"scale": [0, 2]}}, None),  # a bound of 0 is admissible
    ({"c1v": {"lower": 0, "upper": 1000, "integer": False}}, None),
    ({"k2v": {"lower": 1600, "upper": 160000}},
     {"reference_body_mass": 78.2, "members": {"big": {"body_mass": 1.0e12}}}),  # m4 2.6e11 kg
    ({"m1": {"lower": 1, "upper": 30}},  # a design variable is not scaled by body_mass
     {"reference_body_mass": 78.2, "masses": ["m1"], "members": {"big": {"body_mass": 1.0e14}}}),
])
def test_bounds_just_inside_the_magnitudes_pass(variables, occupants, tmp_path):
    exp = load_experiment(experiment(tmp_path, variables, occupants))
    assert exp.upper.max() <= 1e12 and exp.lower.min() >= 0


@pytest.mark.parametrize("model, variable, nominal", [
    ({"name": "harsha9", "parameters": {"k2v": 0.0}}, "k2v", "0"),  # [0, 0]: nothing to search
    ({"name": "harsha9_reclined_backrest", "parameters": {"a": -0.2}}, "a", "-0.2"),  # inverted
])
def test_a_scale_of_a_nominal_that_is_not_positive_is_refused(model, variable, nominal, tmp_path,
                                                              capsys):
    data = {**SMALL, "model": model, "output": str(tmp_path / "runs"),
            "variables": {variable: {"scale": [0.5, 2.0], "integer": False}}}
    path = tmp_path / "e.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    rc = main(["validate", str(path)])
    out, err = capsys.readouterr()
    assert_error_line(rc, err, f"{path}:", f": variables.{variable}: ", "scale",
                      f"nominal value {nominal}", "lower and upper", out=out)
