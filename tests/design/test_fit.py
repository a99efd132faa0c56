"""The ``fit`` aggregate: its value against the formula written here, identification of
known parameters by the GA (issue 23's check), what a curve cannot identify, and bad
``fit`` options as one located line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import DATA, assert_error_line

from seatopt.cli import main
from seatopt.config.targets import write_target
from seatopt.design import Problem
from seatopt.design.experiment import load_experiment
from seatopt.errors import ConfigError
from seatopt.model.core import load_model
from seatopt.run.runner import run_experiment

F = np.round(np.arange(0.5, 20.0 + 1e-9, 0.25), 10)  # [Hz] the targets' points

# harsha9's vertical body parameters the identification fits, and the values the target
# is made of (none is harsha9's: k54 5123.28, c54 137.6, k32 177934, c32 4464.47).
TRUE = {"k54": 4000.0, "c54": 200.0, "k32": 120000.0, "c32": 3000.0}
# A small GA and an orthogonal polish: seconds of CPU.
SMALL_FIT = {"population": 40, "max_generations": 40, "encoding": "log",
             "polish": {"method": "orthogonal", "budget": 3000}, "seeds": [0]}


def make_target(model, path: Path, params: dict, output: str, quantity: str, phase=True, **kw):
    """A target table of ``output`` at ``params``, written by the project's writer."""
    H = model.frequency_response(F, model.params(params), outputs=[output]).response[0, 0]
    write_target(path, F, np.abs(H), phase_deg=np.degrees(np.angle(H)) if phase else None,
                 quantity=quantity, unit=model.output_unit(output), output=output,
                 source="synthetic, written by tests/design/test_fit.py", **kw)
    return H


def fit_experiment(folder: Path, model: str, variables: dict, terms: dict, **extra) -> Path:
    data = {"name": "fit", "model": {"name": model}, "variables": variables,
            "objective": {"terms": terms, "grid": {"fmin": 0.5, "fmax": 20.0, "df": 0.25}},
            "optimizer": SMALL_FIT, "output": str(folder / "runs"), **extra}
    path = folder / "fit.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def curve_of(model_name: str, params: dict, output: str) -> np.ndarray:
    model = load_model(model_name)
    return model.frequency_response(F, model.params(params), outputs=[output]).response[0, 0]


# ---------------------------------------------------------------------------- the value

def test_the_fit_value_is_the_formula_written_here(tmp_path):
    """RMS relative modulus error and RMS wrapped phase error [rad], a phase weight, a band,
    and the envelope's half-width as the scale, computed here from direct solves."""
    model = load_model("harsha9")
    T = make_target(model, tmp_path / "t.csv", {"k54": 4000.0}, "sth", "sth")
    write_target(tmp_path / "e.csv", F, np.abs(T) * 1.1, lower=np.abs(T) * 0.8,
                 upper=np.abs(T) * 1.5, quantity="sth", unit="1", source="synthetic, a test")
    terms = {"plain": {"output": "sth", "aggregate": "fit", "target": "t.csv"},
             "modulus_only": {"output": "sth", "aggregate": "fit", "target": "t.csv",
                              "phase_weight": 0, "band": [4.0, 8.0]},
             "weighted": {"output": "sth", "aggregate": "fit", "target": "t.csv", "phase_weight": 2.5},
             "envelope": {"output": "sth", "aggregate": "fit", "target": "e.csv", "scale": "envelope"}}
    exp = load_experiment(fit_experiment(tmp_path, "harsha9",
                                         {"c54": {"lower": 50, "upper": 500, "integer": False}}, terms))
    X = np.array([[137.6], [300.0]])  # harsha9's c54, and another
    got = Problem(exp).values(X)
    band = (F >= 4.0) & (F <= 8.0)
    for row, c in enumerate(X[:, 0]):
        H = direct_sth(model, {"c54": c})
        rel = (np.abs(H) - np.abs(T)) / np.abs(T)
        d = np.angle(H / T)  # in (-pi, pi]
        expected = {"plain": np.sqrt(np.mean(rel**2) + np.mean(d**2)),
                    "modulus_only": np.sqrt(np.mean(rel[band] ** 2)),
                    "weighted": np.sqrt(np.mean(rel**2) + 2.5**2 * np.mean(d**2)),
                    "envelope": np.sqrt(np.mean(((np.abs(H) - 1.1 * np.abs(T)) / (0.35 * np.abs(T))) ** 2))}
        for name, value in expected.items():
            assert got[name][row] == pytest.approx(value, rel=1e-9), name
    assert got["plain"][0] > 0.01 and got["envelope"][0] > 0.1  # not a fit of the target's own model


def direct_sth(model, params: dict) -> np.ndarray:
    """harsha9's vertical STH z5/z0 by a direct complex solve of its matrices, written here:
    (K - w^2 M + j w C) z = (Kb + j w Cb) z0."""
    a = model.assemble(model.params(params))
    M, C, K, Kb, Cb = (np.asarray(getattr(a, k))[0] for k in ("M", "C", "K", "Kb", "Cb"))
    i0, i5 = model.inputs.index("z0"), model.dofs.index("z5")
    out = []
    for f in F:
        w = 2 * np.pi * f
        z = np.linalg.solve(K - w**2 * M + 1j * w * C, Kb[:, i0] + 1j * w * Cb[:, i0])
        out.append(z[i5])
    return np.array(out)


# ---------------------------------------------------------------------------- identification

def test_the_ga_identifies_harsha9s_neck_and_pelvis_from_its_sth(tmp_path):
    """Issue 23's check: a target made from harsha9 at chosen parameters (TRUE), a fit from
    others (the GA's random start in [0.2, 5] x harsha9's values): the curve within 1 % at
    every target point and each identifiable parameter within 5 %.

    The four are identifiable from the STH (modulus and phase, 0.5-20 Hz): the Jacobian of
    (log|H|, arg H) by their logarithms has full rank, condition number about 11. Not
    identifiable, and so not fitted: the lumbar spine k42 (the next test)."""
    target = tmp_path / "sth.csv"
    T = make_target(load_model("harsha9"), target, TRUE, "sth", "sth")
    variables = {n: {"scale": [0.2, 5.0], "integer": False} for n in TRUE}
    path = fit_experiment(tmp_path, "harsha9", variables,
                          {"sth_fit": {"output": "sth", "aggregate": "fit", "target": "sth.csv"}})
    res = run_experiment(path, progress=None)
    fitted = res.X
    H = curve_of("harsha9", fitted, "sth")
    assert np.max(np.abs(H / T - 1)) < 0.01, np.max(np.abs(H / T - 1))
    for name, value in TRUE.items():
        assert fitted[name] == pytest.approx(value, rel=0.05), (name, fitted[name])
    assert res.F < 1e-3


def test_what_harsha9s_sth_identifies_and_what_not():
    """What "identifiable within 5 % from a curve within 1 %" means here: a 5 % change of
    each fitted parameter moves the STH by more than 1 % somewhere (so a fit within 1 %
    holds it within 5 %), while the lumbar spine k42 (7.6 kN/m, beside the viscera-torso
    link k43 of 749 kN/m between the torso and the pelvis) can be halved or raised by half
    and the STH moves by less than 1 % everywhere: not identifiable, so not fitted. Nor can
    the STH tell a uniform scale of every mass, stiffness and damping of the occupant and
    the seat (identical curves below), which is why a calibration holds the seat, or the
    masses, fixed."""
    model = load_model("harsha9")
    T = curve_of("harsha9", TRUE, "sth")

    def moves(changes: dict) -> float:
        return float(np.max(np.abs(curve_of("harsha9", {**TRUE, **changes}, "sth") / T - 1)))

    for name, value in TRUE.items():
        assert min(moves({name: value * 0.95}), moves({name: value * 1.05})) > 0.011, name
    assert max(moves({"k42": 7628.02 * 0.5}), moves({"k42": 7628.02 * 1.5})) < 0.009
    kinds = {"mass", "stiffness", "damping"}
    scaled = {n: 3.0 * model.nominal[i] for n, i in model.param_index.items()
              if model.spec.parameters[n].kind in kinds}
    scaled.update({n: 3.0 * v for n, v in TRUE.items()})
    np.testing.assert_allclose(curve_of("harsha9", scaled, "sth"), T, rtol=1e-10)


OSCILLATOR = ((DATA / "oscillator1.yaml").read_text()
              + '  am: {kind: apparent_mass, input: z0, description: "apparent mass at the base"}\n')


def oscillator(folder: Path) -> str:
    path = folder / "oscillator.yaml"
    path.write_text(OSCILLATOR.replace("name: oscillator1", "name: oscillator"))
    return str(path)


@pytest.mark.parametrize("output, quantity, identified", [
    ("t", "transmissibility", ("k/m", "c/m")),
    ("am", "apparent_mass", ("m", "k", "c", "k/m", "c/m")),
])
def test_a_transmissibility_identifies_ratios_and_an_apparent_mass_the_mass(tmp_path, output,
                                                                           quantity, identified):
    """A 1-DOF base-excited oscillator (m, k, c): its transmissibility (k + j w c) /
    (k - w^2 m + j w c) depends on k/m and c/m only, so a fit of m, k and c to it recovers
    the curve and the two ratios, not m; its apparent mass m (k + j w c) / (k - w^2 m +
    j w c) fixes m as well."""
    model = load_model(oscillator(tmp_path))
    true = {"m": 2.5, "k": 1000.0, "c": 7.0}  # the file's values are 2, 800 and 5
    T = make_target(model, tmp_path / "t.csv", true, output, quantity)
    w = 2 * np.pi * F
    by_hand = (true["k"] + 1j * w * true["c"]) / (true["k"] - w**2 * true["m"] + 1j * w * true["c"])
    np.testing.assert_allclose(T, by_hand * (true["m"] if output == "am" else 1.0), rtol=1e-10)
    variables = {n: {"scale": [0.1, 10.0], "integer": False} for n in true}
    path = fit_experiment(tmp_path, str(tmp_path / "oscillator.yaml"), variables,
                          {"fit": {"output": output, "aggregate": "fit", "target": "t.csv"}})
    fitted = run_experiment(path, progress=None).X
    H = model.frequency_response(F, model.params(fitted), outputs=[output]).response[0, 0]
    assert np.max(np.abs(H / T - 1)) < 0.01
    value = {**fitted, "k/m": fitted["k"] / fitted["m"], "c/m": fitted["c"] / fitted["m"]}
    truth = {**true, "k/m": true["k"] / true["m"], "c/m": true["c"] / true["m"]}
    for name in identified:
        assert value[name] == pytest.approx(truth[name], rel=0.05), name
    if output == "t":  # m itself is not identified: any m gives the same curve
        for lam in (0.3, 4.0):
            scaled = model.params({n: lam * v for n, v in true.items()})
            np.testing.assert_allclose(model.frequency_response(F, scaled, outputs=["t"]).response[0, 0],
                                       T, rtol=1e-12)


# ---------------------------------------------------------------------------- bad options

@pytest.mark.parametrize("term, field, says", [
    ({"phase_weight": 1.0, "target": "nophase.csv"}, "phase_weight", "no phase column"),
    ({"scale": "envelope"}, "scale", "needs the target's lower and upper"),
    ({"scale": "width"}, "scale", "modulus"),
    ({"phase_weight": -1}, "phase_weight", "greater than or equal to 0"),
    ({"tolerance": 0.1}, "tolerance", "unknown key"),
    ({"target": "missing.csv", "source": "ISO 5982:2001"}, "target", "ISO 5982:2001"),
    ({"target": "am.csv"}, "target", "apparent_mass"),
])
def test_bad_fit_options_are_one_located_line(tmp_path, capsys, term, field, says):
    model = load_model("harsha9")
    make_target(model, tmp_path / "t.csv", {}, "sth", "sth")
    make_target(model, tmp_path / "nophase.csv", {}, "sth", "sth", phase=False)
    one = load_model(oscillator(tmp_path))
    make_target(one, tmp_path / "am.csv", {}, "am", "apparent_mass")
    path = fit_experiment(tmp_path, "harsha9", {"c54": {"lower": 50, "upper": 500}},
                          {"sth_fit": {"output": "sth", "aggregate": "fit", "target": "t.csv", **term}})
    rc = main(["validate", str(path)])
    out, err = capsys.readouterr()
    line = assert_error_line(rc, err, "fit.yaml", says, out=out)
    assert f"objective.terms.sth_fit.{field}" in line, line


# ---------------------------------------------------------------------------- batch limit

@pytest.mark.parametrize("band", [None, [1.0, 2.0]])
def test_a_fits_target_points_count_towards_the_batch_values_limit(tmp_path, capsys, monkeypatch,
                                                                   band):
    """A fit is evaluated at its target's points (inside its band), not at the grid's: a
    generation evaluates seeds x population x those points, which SEATOPT_MAX_BATCH_VALUES
    bounds. Before, a fit without a band counted no point, one with a band the grid's
    (5 points of [1, 2] Hz at df 0.25 Hz against the target's 102)."""
    f = np.linspace(0.5, 20.0, 2000)  # [Hz] a target far denser than the grid
    write_target(tmp_path / "dense.csv", f, np.ones_like(f), quantity="sth", unit="1",
                 output="sth", source="synthetic, written by tests/design/test_fit.py")
    points = f.size if band is None else int(np.count_nonzero((f >= band[0]) & (f <= band[1])))
    term = {"output": "sth", "aggregate": "fit", "target": "dense.csv"}
    if band is not None:
        term["band"] = band
    path = fit_experiment(tmp_path, "harsha9", {"c54": {"lower": 50, "upper": 500}},
                          {"sth_fit": term}, optimizer={**SMALL_FIT, "population": 10, "seeds": [0, 1]})
    values = 2 * 10 * points
    monkeypatch.setenv("SEATOPT_MAX_BATCH_VALUES", str(values - 1))
    rc = main(["validate", str(path)])
    out, err = capsys.readouterr()
    assert_error_line(rc, err, "fit.yaml", "optimizer.population", f"{values} seeds x population",
                      f"exceeds the limit {values - 1}", "SEATOPT_MAX_BATCH_VALUES", out=out)
    monkeypatch.setenv("SEATOPT_MAX_BATCH_VALUES", str(values))
    assert main(["validate", str(path)]) == 0
    exp = load_experiment(path)
    assert exp.term_freq["sth_fit"].size == points
    with pytest.raises(ConfigError, match=f"{3 * 10 * points} seeds x population"):
        exp.with_seeds([0, 1, 2])  # the variant repeats the count with the target's points
