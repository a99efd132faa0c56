"""Posture as data (issue 23): the backrest recline ``a`` of
``configs/models/harsha9_reclined_backrest.yaml`` as a model parameter (the response's
derivative by the angle against a finite difference), a design variable, a sweep axis
and an occupant override, at small budgets."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import ROOT

from seatopt.design import Problem
from seatopt.design.experiment import load_experiment
from seatopt.model.core import load_model
from seatopt.run.executors import SerialExecutor
from seatopt.run.runner import run_experiment
from seatopt.studies.sweep import run_sweep

EXPERIMENTS = ROOT / "configs" / "experiments"
MODEL = "harsha9_reclined_backrest"
DF = 0.05  # [Hz] a grid coarser than the study's: cheaper evaluations, the same checks
SMALL = {"population": 10, "max_generations": 4, "polish": {"budget": 0},
         "decompose": {"enabled": False}, "seeds": [0]}


def eq7(model, params: dict) -> float:
    """0.5 RMS(sth_x, 1-2 Hz) + 0.5 RMS(sth, 4-8 Hz) on the experiments' grid, here."""
    f = np.round(0.5 + np.arange(int(round(19.5 / DF)) + 1) * DF, 10)
    P = model.params(params)
    y = 0.0
    for out, lo, hi in (("sth_x", 1.0, 2.0), ("sth", 4.0, 8.0)):
        band = f[(f >= lo - 1e-9) & (f <= hi + 1e-9)]
        H = model.frequency_response(band, P, outputs=[out]).response[0, 0]
        y += 0.5 * math.sqrt(np.mean(np.abs(H) ** 2))
    return y


def experiment(folder: Path, **fields) -> Path:
    """The Table 11 cell rms_w0.5 on the reclined-backrest model, a small budget."""
    data = {"extends": str(EXPERIMENTS / "harsha9_rms_w0.5.yaml"), "name": "reclined",
            "model": {"name": MODEL}, "objective": {"grid": {"fmin": 0.5, "fmax": 20.0, "df": DF}},
            "optimizer": SMALL, "output": str(folder / "runs"), **fields}
    path = folder / "reclined.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


# ---------------------------------------------------------------------------- a parameter

def backrest_vectors(a: float) -> dict[str, tuple[dict, dict]]:
    """The backrest elements' delta coefficients and their derivatives by a, by hand from
    the model file's geometry: the normal (cos a, sin a) and the tangent (-sin a, cos a)."""
    c, s = math.cos(a), math.sin(a)
    return {"4h": ({"x4": c, "z4": s, "xb": -c, "z0": -s}, {"x4": -s, "z4": c, "xb": s, "z0": -c}),
            "4v": ({"z4": c, "x4": -s, "z0": -c, "xb": s}, {"z4": -s, "x4": -c, "z0": s, "xb": c})}


def test_the_response_derivative_by_the_recline_angle():
    """d H / d a of both outputs of harsha9_reclined_backrest at a = 0.3 rad: a central
    finite difference of the model's response against the derivative of the direct solve
    A(a) z = B(a) u, written here: dz = A^-1 (dB u - dA z), with dk/da and dc/da of the two
    backrest elements by hand (k (d' d^T + d d'^T) on the coordinates, DOFs and inputs)."""
    model = load_model(MODEL)
    a, h = 0.3, 1e-6
    f = np.array([0.7, 1.5, 3.0, 4.5, 6.0, 9.0, 14.0])
    p = {n: model.nominal[i] for n, i in model.param_index.items()}
    P = model.params({"a": a})
    mats = model.assemble(P)
    M, C, K, Kb, Cb = (np.asarray(getattr(mats, k))[0] for k in ("M", "C", "K", "Kb", "Cb"))
    coords = model.dofs + model.inputs
    n = len(model.dofs)
    dk, dc = np.zeros((len(coords),) * 2), np.zeros((len(coords),) * 2)
    for name, (d, dd) in backrest_vectors(a).items():
        v, dv = np.zeros(len(coords)), np.zeros(len(coords))
        for q, x in d.items():
            v[coords.index(q)] = x
        for q, x in dd.items():
            dv[coords.index(q)] = x
        outer = np.outer(dv, v) + np.outer(v, dv)
        dk += p["k" + name] * outer
        dc += p["c" + name] * outer
    # the input columns move to the right side with a minus sign (M z'' + C z' + K z = Kb u + Cb u')
    dk_dof, dc_dof, dk_in, dc_in = dk[:n, :n], dc[:n, :n], -dk[:n, n:], -dc[:n, n:]
    fd = (model.frequency_response(f, model.params({"a": a + h})).response
          - model.frequency_response(f, model.params({"a": a - h})).response)[0] / (2 * h)
    for o, (out, inp, dof) in enumerate((("sth", "z0", "z5"), ("sth_x", "xb", "x4"))):
        assert model.outputs[o] == out
        u, i = model.inputs.index(inp), model.dofs.index(dof)
        for j, fj in enumerate(f):
            w = 2 * np.pi * fj
            A = K - w**2 * M + 1j * w * C
            z = np.linalg.solve(A, Kb[:, u] + 1j * w * Cb[:, u])
            dz = np.linalg.solve(A, dk_in[:, u] + 1j * w * dc_in[:, u] - (dk_dof + 1j * w * dc_dof) @ z)
            assert fd[o, j] == pytest.approx(dz[i], rel=1e-5, abs=1e-9), (out, fj)
    assert np.abs(fd).max() > 1e-3  # the angle moves both curves


# ---------------------------------------------------------------------------- a design variable

def test_the_recline_angle_as_a_design_variable(tmp_path):
    variables = {"k4h": {"lower": 230, "upper": 23000},
                 "a": {"lower": 0.02, "upper": 0.5, "integer": False}}
    path = experiment(tmp_path, variables=variables, model={"name": MODEL, "parameters": {"a": 0.1}})
    data = yaml.safe_load(path.read_text())
    data["remove"] = {"variables": [v for v in yaml.safe_load(
        (EXPERIMENTS / "base" / "harsha9.yaml").read_text())["variables"] if v != "k4h"]}
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    exp = load_experiment(path)
    assert exp.names == ["a", "k4h"] and exp.base[exp.model.param_index["a"]] == 0.1
    res = run_experiment(path, progress=None)
    model = load_model(MODEL)
    assert 0.02 <= res.X["a"] <= 0.5
    assert res.F == pytest.approx(eq7(model, res.X), rel=1e-9)
    # the angle is a variable like the others: the objective moves with it
    prob = Problem(exp)
    y = prob(np.array([[0.0, res.X["k4h"]], [0.4, res.X["k4h"]]]))
    assert y[0] == pytest.approx(eq7(model, {"a": 0.0, "k4h": res.X["k4h"]}), rel=1e-9)
    assert y[1] == pytest.approx(eq7(model, {"a": 0.4, "k4h": res.X["k4h"]}), rel=1e-9)
    assert abs(y[1] - y[0]) > 1e-3 * y[0]


# ---------------------------------------------------------------------------- a sweep axis

def test_the_recline_angle_as_a_sweep_axis(tmp_path):
    base = experiment(tmp_path)
    sweep = tmp_path / "recline.yaml"
    sweep.write_text(yaml.safe_dump({"name": "recline", "experiments": [str(base)],
                                     "axes": {"model.parameters.a": [0.0, 0.25]},
                                     "output": str(tmp_path / "sweeps")}, sort_keys=False))
    res = run_sweep(sweep, executor=SerialExecutor(), progress=None)
    t = res.table
    assert t["model.parameters.a"].tolist() == [0.0, 0.25]
    model = load_model(MODEL)
    seat = list(yaml.safe_load((EXPERIMENTS / "base" / "harsha9.yaml").read_text())["variables"])
    for (_, row), run in zip(t.iterrows(), res.runs, strict=True):
        a = row["model.parameters.a"]
        assert run.experiment.base[model.param_index["a"]] == a  # the point's model
        x = {v: float(row[v]) for v in seat}
        assert row["best"] == pytest.approx(eq7(model, {"a": a, **x}), rel=1e-9)
    assert t["best"].iloc[0] != t["best"].iloc[1]


# ---------------------------------------------------------------------------- an occupant override

def test_the_recline_angle_as_an_occupant_override(tmp_path):
    occupants = {"aggregate": "mean", "members": {"upright": {"parameters": {"a": 0.0}},
                                                  "reclined": {"parameters": {"a": 0.35}}}}
    exp = load_experiment(experiment(tmp_path, occupants=occupants))
    prob = Problem(exp)
    model = load_model(MODEL)
    X = np.array([[model.nominal[model.param_index[n]] for n in exp.names]]) * 1.3
    x = dict(zip(exp.names, X[0], strict=True))
    per = {a: eq7(model, {"a": a, **x}) for a in (0.0, 0.35)}
    assert prob(X)[0] == pytest.approx((per[0.0] + per[0.35]) / 2, rel=1e-9)
    assert abs(per[0.35] - per[0.0]) > 1e-3 * per[0.0]
