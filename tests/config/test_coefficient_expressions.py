"""Coefficient expressions: the grammar, derived columns, posture angles as parameters."""

from __future__ import annotations

import builtins
import math
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml

import seatopt
from seatopt.config.expr import Expression, Monomial, parse_coefficient
from seatopt.design.experiment import load_experiment
from seatopt.design.problem import Problem
from seatopt.design.separable import output_parameters
from seatopt.errors import ModelError
from seatopt.model.core import load_model

EXPERIMENTS = Path(seatopt.__file__).resolve().parent.parent / "configs" / "experiments"
VALUES = {"k": 40000.0, "m": 12.0, "a": 0.3, "l1": 0.25, "l2": 0.4, "h": 0.3, "d": 0.4}


def response(model, *args, **kw):
    """The complex response (designs, outputs, F) of ``model.frequency_response``."""
    return model.frequency_response(*args, **kw).response


@pytest.mark.parametrize("text, expected", [
    ("k*cos(a)^2", 40000.0 * math.cos(0.3) ** 2),
    ("l1 + l2*sin(a)", 0.25 + 0.4 * math.sin(0.3)),
    ("sqrt(h^2 + d^2)", 0.5),
    ("k - m", 40000.0 - 12.0),
    ("-(k + m)/2", -(40000.0 + 12.0) / 2),
    ("k/(m*(1 + a))", 40000.0 / (12.0 * 1.3)),
    ("a - (l1 - l2)", 0.3 - (0.25 - 0.4)),
    ("h^0.5 * d^-1", math.sqrt(0.3) / 0.4),
    ("2*sin(a)*cos(a) - sin(2*a)", 0.0),
    (" cos( a ) ^ 2 + sin(a)^2 ", 1.0),
])
def test_expressions_evaluate_as_written(text, expected):
    coef = parse_coefficient(text)
    assert isinstance(coef, Expression)
    assert coef.value(VALUES) == pytest.approx(expected, rel=1e-14, abs=1e-12)
    again = parse_coefficient(coef.text)  # the canonical text parses to the same tree
    assert again == coef


@pytest.mark.parametrize("text, const, powers", [
    ("-m5*g*l", -1.0, {"m5": 1, "g": 1, "l": 1}),  # the monomial grammar, as before
    ("0.5*k/m", 0.5, {"k": 1, "m": -1}),
    ("(l)", 1.0, {"l": 1}),  # products of names reduce to monomials
    ("l^2", 1.0, {"l": 2}),
    ("-(k/m)^2", -1.0, {"k": 2, "m": -2}),
    ("k/(2*m)", 0.5, {"k": 1, "m": -1}),
    ("sqrt(4)*k", 2.0, {"k": 1}),  # numbers fold
    ("(1 + 1)", 2.0, {}),
])
def test_monomials_stay_monomials(text, const, powers):
    coef = parse_coefficient(text)
    assert isinstance(coef, Monomial) and coef.const == const and coef.powers == powers


@pytest.mark.parametrize("text, says", [
    ("k**2", "misplaced *"),
    ("k^a", "exponent after ^ must be a number"),
    ("k^2^2", "does not chain"),
    ("exp(a)", "unknown function"),
    ("cos a", "missing * or /"),
    ("sqrt", "needs an argument"),
    ("cos(a", "expected ')'"),
    ("k*(a))", "expected an operator"),
    ("k +", "expected a number"),
    ("sqrt(-1)*k", "not a finite number"),
    ("k/(2 - 2)", "divides by zero"),
    ("__import__('os').system('x')", "cannot parse"),
    ("open(a)", "unknown function"),
    ("k.real + 1", "expected a number"),
    ("(" * 70 + "k" + ")" * 70, "nested deeper than 64"),
    ("k+" * 600 + "k", "at most 1000"),
])
def test_bad_expressions_are_refused_with_a_reason(text, says):
    with pytest.raises(ValueError, match=None) as info:
        parse_coefficient(text)
    assert says in str(info.value)


def test_nothing_is_evaluated_as_code(monkeypatch, tmp_path):
    def boom(*args, **kwargs):
        raise AssertionError("eval/exec called")

    # First, so that importing modules is done (pandas imports pyarrow's pandas layer,
    # by exec, on its first table of names: the test fails alone without this).
    warm = load_model("harsha9_reclined_backrest")
    response(warm, [1.0], warm.params({"a": 0.4}), method="direct")
    monkeypatch.setattr(builtins, "eval", boom)
    monkeypatch.setattr(builtins, "exec", boom)
    assert parse_coefficient("k*cos(a)^2 + sqrt(m)").value(VALUES) > 0
    model = load_model("harsha9_reclined_backrest")  # (the fast path's kernels are generated code)
    assert np.isfinite(response(model, [1.0, 5.0], model.params({"a": 0.4}), method="direct")).all()


# --------------------------------------------------------------------------- in a model

INCLINED = """\
    name: inclined
    description: a mass on a spring and damper inclined by a from the vertical (vertical part k cos(a)^2)
    dofs: {z: {kind: translation, direction: vertical}}
    inputs: {z0: {kind: translation, direction: vertical}}
    parameters:
      m: {value: 50.0, kind: mass}
      k: {value: 40000.0, kind: stiffness}
      c: {value: 700.0, kind: damping}
      a: {value: 0.35, kind: angle}
    inertia: {m: {coefficient: m, of: {z: 1}}}
    elements: {s: {k: "__K__", c: "__C__", delta: {z: 1, z0: -1}}}
    outputs: {t: {response: {z: 1}, input: z0}}
    """


def inclined(tmp_path, k="k*cos(a)^2", c="c*cos(a)^2", name="inclined") -> object:
    path = tmp_path / f"{name}.yaml"
    path.write_text(textwrap.dedent(INCLINED).replace("__K__", k).replace("__C__", c))
    return load_model(path)


def folded(tmp_path, a: float):
    """The same model with the angle folded into numbers by hand."""
    return inclined(tmp_path, f"{40000.0 * math.cos(a) ** 2!r}", f"{700.0 * math.cos(a) ** 2!r}",
                    name=f"folded_{a!r}".replace(".", "_"))


def test_the_angle_as_a_parameter_matches_the_angle_folded_by_hand(tmp_path):
    model = inclined(tmp_path)
    assert [e.text for e, _ in model.derived] == ["k*cos(a)^2", "c*cos(a)^2"]
    f = np.linspace(0.5, 20.0, 40)
    for a in (0.0, 0.35, 1.1):
        H = response(model, f, model.params({"a": a}), method="direct")
        np.testing.assert_allclose(H, response(folded(tmp_path, a), f, method="direct"), rtol=1e-13)


def test_the_response_derivative_by_the_angle(tmp_path):
    """d|H|/da through the parameter = a finite difference of hand-folded models = the closed form."""
    model = inclined(tmp_path)
    f = np.array([1.0, 3.0, 4.5, 6.0, 10.0])
    w = 2 * np.pi * f
    a, h = 0.35, 1e-5
    fd_param = (response(model, f, model.params({"a": a + h}), method="direct")
                - response(model, f, model.params({"a": a - h}), method="direct"))[0, 0] / (2 * h)
    fd_hand = (response(folded(tmp_path, a + h), f, method="direct")
               - response(folded(tmp_path, a - h), f, method="direct"))[0, 0] / (2 * h)
    m, k, c = 50.0, 40000.0, 700.0
    kv, cv, dk = k * math.cos(a) ** 2, c * math.cos(a) ** 2, -2 * math.sin(a) * math.cos(a)
    num, den = kv + 1j * w * cv, kv - w**2 * m + 1j * w * cv
    # H = num / den; d num/da = d den/da = (k + j w c) dk
    exact = (k + 1j * w * c) * dk * (den - num) / den**2
    np.testing.assert_allclose(fd_param, fd_hand, rtol=1e-6)
    np.testing.assert_allclose(fd_param, exact, rtol=1e-6)


def test_reclined_backrest_at_zero_is_harsha9_and_couples_the_directions_beyond():
    reclined, base = load_model("harsha9_reclined_backrest"), load_model("harsha9")
    for key in ("M", "C", "K", "Kb", "Cb"):
        np.testing.assert_array_equal(getattr(reclined.assemble(), key), getattr(base.assemble(), key))
    f = np.linspace(0.5, 20.0, 60)
    np.testing.assert_allclose(response(reclined, f), response(base, f), rtol=1e-12)
    assert len(reclined.blocks) == 1 and len(base.blocks) == 2
    K = reclined.assemble(reclined.params({"a": 0.3})).K[0]
    z4, x4 = reclined.dofs.index("z4"), reclined.dofs.index("x4")
    p = {n: q.value for n, q in reclined.spec.parameters.items()}
    # torso's vertical-horizontal coupling: (k4h - k4v) sin(a) cos(a)
    assert K[z4, x4] == pytest.approx((p["k4h"] - p["k4v"]) * math.sin(0.3) * math.cos(0.3), rel=1e-12)
    deps = output_parameters(reclined)
    assert deps["sth"][reclined.param_index["a"]] and deps["sth_x"][reclined.param_index["a"]]
    assert not output_parameters(base)["sth"][base.param_index["k4h"]]


def test_not_finite_at_the_nominal_parameters_is_one_file_line_error(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("extends: harsha9_reclined_backrest\nname: bad\nparameters:\n  a: 0.9\n"
                    "elements:\n  4h: {k: k4h*sqrt(0.5 - a), c: c4h, delta: {x4: 1, xb: -1}}\n")
    with pytest.raises(ModelError) as info:
        load_model(path)
    err = info.value
    assert err.line == 6 and err.field == "elements.4h.k" and str(path) in str(err)
    assert "'k4h*sqrt(0.5 - a)' is not finite at the nominal parameters" in str(err)
    path.write_text(path.read_text().replace("0.5 - a", "0.5 - b"))
    with pytest.raises(ModelError, match=r"undefined parameter\(s\) \['b'\]"):
        load_model(path)


def _domain_model(tmp_path) -> Path:
    path = tmp_path / "domain.yaml"
    path.write_text("extends: harsha9_reclined_backrest\nname: domain\n"
                    "elements:\n  4h: {k: k4h*sqrt(cos(2*a)), c: c4h, delta: {x4: 1, xb: -1}}\n")
    return path


def test_a_design_outside_an_expressions_domain(tmp_path):
    model = load_model(_domain_model(tmp_path))
    P = model.params({"a": [0.2, 1.0]})  # cos(2) < 0: no square root
    with pytest.raises(ModelError) as info:
        model.assemble(P)
    assert info.value.field == "elements.4h.k" and "design 1" in str(info.value) and "a=1" in str(info.value)
    f = np.linspace(1.0, 2.0, 11)
    mags = model._magnitudes([("sth_x", f)], P)[0]  # the optimiser's path: no exception
    assert np.isfinite(mags[0]).all() and not np.isfinite(mags[1]).any()


def test_the_angle_is_a_design_variable_and_an_override(tmp_path):
    data = yaml.safe_load((EXPERIMENTS / "base" / "harsha9.yaml").read_text())
    data.update({"name": "reclined", "output": str(tmp_path / "runs")})
    data["objective"]["aggregate"] = "rms"
    data["model"] = {"name": str(_domain_model(tmp_path)), "parameters": {"a": 0.1}}
    angle = {"lower": 0.05, "upper": 1.2, "integer": False}
    data["variables"] = {"k1v": data["variables"]["k1v"], "a": angle}
    path = tmp_path / "exp.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    exp = load_experiment(path)
    assert exp.base[exp.model.param_index["a"]] == 0.1  # the override
    prob = Problem(exp)
    X = np.array([[{"k1v": 16000.0, "a": a}[n] for n in exp.names] for a in (0.1, 0.5, 1.0)])
    assert np.array_equal(prob.params(X)[:, exp.model.param_index["a"]], [0.1, 0.5, 1.0])
    y = prob(X)  # cos(2 a) < 0 for a = 1: not finite, penalised by the optimiser
    assert np.isfinite(y[:2]).all() and y[0] != y[1] and not np.isfinite(y[2])


def test_output_coefficients_may_be_expressions(tmp_path):
    from seatopt.comfort.metrics import _monomial_values

    path = tmp_path / "out.yaml"
    path.write_text("extends: harsha9_reclined_backrest\nname: out\noutputs:\n"
                    "  along: {response: {z4: cos(a), x4: -sin(a)}, input: z0}\n"
                    "  z4o: {response: {z4: 1}, input: z0}\n  x4o: {response: {x4: 1}, input: z0}\n")
    model = load_model(path)
    a = np.array([0.0, 0.3])
    P = model.params({"a": a})
    f = np.linspace(1.0, 10.0, 10)
    along, z4, x4 = response(model, f, P, method="direct", outputs=["along", "z4o", "x4o"]).transpose(1, 0, 2)
    np.testing.assert_allclose(along, np.cos(a)[:, None] * z4 - np.sin(a)[:, None] * x4, rtol=1e-12)
    coef = parse_coefficient("-sin(a)")  # the comfort evaluator's path for output coefficients
    np.testing.assert_allclose(_monomial_values(coef, P, model.param_index), -np.sin(a))
