"""The batched time-domain simulator against independent integrations written here.

Independent references: scipy's ``solve_ivp`` (DOP853, tight tolerances) on equations of
motion written by hand in ``tests/helpers/timedomain.py`` (not the project's matrices), the spectral
comfort metrics for a linear model, energy conservation, and the closed-form steady state of
a ramp into a stop.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
import scipy.integrate
from helpers.timedomain import ROUGH, VALUES, MultiSine, element_force, reference, write_model

from seatopt.comfort import spectra as sp
from seatopt.comfort.metrics import ComfortEvaluator, ComfortSpec
from seatopt.comfort.records import RecordInput, load_record, with_warmup
from seatopt.comfort.ride import synthesise
from seatopt.comfort.weighting import WEIGHTINGS, apply_weighting
from seatopt.config.base import validate
from seatopt.config.expr import Expression, parse_coefficient
from seatopt.errors import ModelError
from seatopt.model.core import load_model
from seatopt.model.timedomain import Channel, discretise, simulate


def history(sig, fs: float, T: float) -> SimpleNamespace:
    t = np.arange(int(round(T * fs))) / fs
    return SimpleNamespace(t=t, disp=sig.disp(t), vel=sig.vel(t), acc=sig.acc(t))


def measures(acc: np.ndarray, travel: np.ndarray, fs: float, nw: int) -> dict[str, float]:
    """a_w (Wk), VDV and travel RMS and peak after ``nw`` warm-up samples."""
    aw = apply_weighting("Wk", acc, fs)[nw:]
    tr = travel[nw:]
    return {"a_w": float(np.sqrt(np.mean(aw**2))), "vdv": float(np.sum(aw**4) / fs) ** 0.25,
            "travel_rms": float(np.sqrt(np.mean(tr**2))), "travel_peak": float(np.abs(tr).max())}


CHANNELS = [Channel("acc", "acceleration", output="body"),
            Channel("travel", "deflection", element="susp"),
            Channel("force", "force", element="susp")]


def assert_close(mine: dict, ref: dict, rtol: float) -> None:
    for k in ref:
        assert mine[k] == pytest.approx(ref[k], rel=rtol), (k, mine[k], ref[k])


# --------------------------------------------------------------------------- vs solve_ivp

@pytest.mark.parametrize("values", [{}, {"ff": 0.0}, {"kstop": 0.0, "cstop": 0.0, "vf": 0.002}],
                         ids=["stops+friction", "stops", "friction"])
def test_displacement_record_matches_solve_ivp(tmp_path, values):
    fs, T, warm = 500.0, 8.0, 2.0
    v = {**VALUES, **values}
    model = load_model(write_model(tmp_path, values))
    h = history(ROUGH, fs, T)
    res = simulate(model, None, {"z0": h}, fs, CHANNELS, histories=True)
    # the simulator starts at rest on the frame: zs = zb = z0(0), rates z0'(0)
    x0 = [h.disp[0], h.disp[0], h.vel[0], h.vel[0]]
    ref = reference(h.t, ROUGH.disp, ROUGH.vel, x0, v, rtol=1e-8, atol=1e-11)
    nw = int(warm * fs)
    mine = measures(res.histories["acc"][0], res.histories["travel"][0], fs, nw)
    theirs = measures(ref.acc, ref.travel, fs, nw)
    if values.get("kstop", 1) != 0:
        assert theirs["travel_peak"] > 0.5 * v["stroke"] * 1.1, "the input must reach the stops"
    assert_close(mine, theirs, 5e-3)
    # far tighter in fact (the integrator's error, not the test's tolerance, is what is shown)
    assert_close(mine, theirs, 2e-3)
    assert res.unconverged[0] == 0 and res.refined_steps[0] > 0


def test_acceleration_record_matches_solve_ivp_on_the_true_motion(tmp_path):
    """A measured acceleration (with an offset and a drift) integrated by the records module,
    then simulated, against solve_ivp driven by the exact floor displacement."""
    import pandas as pd

    fs, T, warm = 500.0, 20.0, 8.0
    t = np.arange(int(T * fs)) / fs
    pd.DataFrame({"time": t, "az": ROUGH.acc(t) + 0.3 + 0.01 * t}).to_csv(tmp_path / "floor.csv",
                                                                          index=False)
    spec = validate(RecordInput, {"kind": "record", "file": "floor.csv", "time": "time",
                                  "column": "az", "quantity": "acceleration", "highpass": 0.2},
                    file=None)
    h = load_record(spec, tmp_path, warmup=warm)
    model = load_model(write_model(tmp_path))
    res = simulate(model, None, {"z0": h}, fs, CHANNELS, histories=True)
    x0 = [h.disp[0], h.disp[0], h.vel[0], h.vel[0]]  # the same start (its transient is warm-up)
    ref = reference(t, ROUGH.disp, ROUGH.vel, x0, VALUES, rtol=1e-8, atol=1e-11)
    nw = int(warm * fs)
    assert_close(measures(res.histories["acc"][0], res.histories["travel"][0], fs, nw),
                 measures(ref.acc, ref.travel, fs, nw), 5e-3)


def test_suspension_seat_matches_solve_ivp():
    """The shipped suspension seat: M, C, K assembled, the stop and friction forces written
    here, under a floor motion that drives it into both stops: a_w of the head, VDV and the
    suspension travel within 0.5%."""
    model = load_model("suspension_seat")
    fs, T, warm = 500.0, 8.0, 2.0
    floor = MultiSine((0.9, 1.6, 3.1, 6.7), (0.05, 0.03, 0.004, 0.0008), (0.0, 1.3, 0.4, 2.2))
    h = history(floor, fs, T)
    chans = [Channel("head", "acceleration", output="sth"),
             Channel("travel", "displacement", output="susp_travel")]
    res = simulate(model, None, {"z0": h}, fs, chans, histories=True)
    mats = model.assemble()
    keep = [model.dofs.index(d) for d in res.info["dofs"]]
    ix = np.ix_(keep, keep)
    M, C, K = mats.M[0][ix], mats.C[0][ix], mats.K[0][ix]
    kb, cb = mats.Kb[0][keep, 0], mats.Cb[0][keep, 0]
    m_inv = np.linalg.inv(M)
    n = len(keep)
    zs, z5 = res.info["dofs"].index("zs"), res.info["dofs"].index("z5")
    P = dict(zip(model.param_names, model.nominal, strict=True))
    lo, hi = -P["stroke"] / 2, P["stroke"] / 2

    def force(d, r):
        return element_force(d, r, lo, hi, P["kstop"], P["cstop"], P["ffric"], P["vfric"])

    def rhs(tt, x):
        q, w = x[:n], x[n:]
        z0, w0 = floor.disp(tt), floor.vel(tt)
        g = np.zeros(n)
        g[zs] = force(q[zs] - z0, w[zs] - w0)
        return np.concatenate([w, m_inv @ (kb * z0 + cb * w0 - C @ w - K @ q - g)])

    x0 = np.concatenate([np.linalg.solve(K, kb * h.disp[0]), np.linalg.solve(K, kb * h.vel[0])])
    sol = scipy.integrate.solve_ivp(rhs, (0, h.t[-1]), x0, method="DOP853", t_eval=h.t,
                                    rtol=1e-8, atol=1e-11)
    assert sol.success
    acc = np.array([rhs(tt, sol.y[:, i])[n + z5] for i, tt in enumerate(h.t)])
    travel = sol.y[zs] - h.disp
    nw = int(warm * fs)
    theirs = measures(acc, travel, fs, nw)
    assert np.abs(travel).max() > hi and -np.abs(travel).max() < lo, "it must reach the stops"
    assert (travel > hi).any() and (travel < lo).any(), "both stops"
    assert_close(measures(res.histories["head"][0], res.histories["travel"][0], fs, nw), theirs,
                 5e-3)


# --------------------------------------------------------------------------- frequency domain

def test_linear_model_time_domain_a_w_equals_the_spectral_a_w():
    """harsha9 (linear) under a white floor acceleration: the weighted RMS of one period of
    the simulated periodic steady state equals the spectral a_w within 1%."""
    model = load_model("harsha9")
    spectrum = {"kind": "white", "fmin": 0.5, "fmax": 40.0, "rms": 1.0}
    spec = validate(ComfortSpec, {"input": {"z0": spectrum}, "grid": {
        "fmin": 0.1, "fmax": 80, "points_per_decade": 400}, "measures": {
        "head": {"metric": "a_w", "output": "sth", "weighting": "Wk"},
        "travel": {"metric": "travel", "of": {"z2": 1, "z0": -1}}}}, file=None)
    spectral = ComfortEvaluator(model, spec).evaluate()
    fs, T, warm = 1000.0, 60.0, 10.0
    white = validate(sp.WhiteSpectrum, spectrum, file=None)
    h = with_warmup(synthesise(white, T, fs, seed=7), warm, fs)
    res = simulate(model, None, {"z0": h}, fs, [
        Channel("head", "acceleration", output="sth", sos=WEIGHTINGS["Wk"].sos(fs)),
        Channel("travel", "displacement", of={"z2": 1, "z0": -1})], warmup=warm)
    assert res.t.size == int(T * fs)
    assert res.rms["head"][0] == pytest.approx(spectral["head"][0], rel=1e-2)
    assert res.rms["travel"][0] == pytest.approx(spectral["travel"][0], rel=1e-2)


def test_channel_filter_equals_apply_weighting():
    model = load_model("suspension_seat")
    fs = 500.0
    h = history(ROUGH, fs, 4.0)
    res = simulate(model, None, {"z0": h}, fs, [
        Channel("raw", "acceleration", output="sth"),
        Channel("wk", "acceleration", output="sth", sos=WEIGHTINGS["Wk"].sos(fs))], histories=True)
    np.testing.assert_allclose(res.histories["wk"][0], apply_weighting("Wk", res.histories["raw"][0], fs),
                               rtol=0, atol=1e-12 * np.abs(res.histories["wk"]).max())
    aw = res.histories["wk"][0]
    assert res.rms["wk"][0] == pytest.approx(np.sqrt(np.mean(aw**2)), rel=1e-12)
    assert res.vdv["wk"][0] == pytest.approx((np.sum(aw**4) / fs) ** 0.25, rel=1e-12)
    assert res.peak("wk")[0] == np.abs(aw).max()


# --------------------------------------------------------------------------- energy

CONSERVATIVE = """\
name: conservative
dofs:
  zs: {kind: translation, direction: vertical}
  zb: {kind: translation, direction: vertical}
inputs:
  z0: {kind: translation, direction: vertical}
parameters:
  ms: {value: 20, kind: mass}
  mb: {value: 60, kind: mass}
  ks: {value: 8000, kind: stiffness}
  kb: {value: 60000, kind: stiffness}
  kstop: {value: 200000, kind: stiffness}
inertia:
  ms: {coefficient: ms, of: {zs: 1}}
  mb: {coefficient: mb, of: {zb: 1}}
elements:
  susp: {k: ks, delta: {zs: 1, z0: -1}, stops: {lower: -0.02, upper: 0.02, k: kstop}}
  cush: {k: kb, delta: {zb: 1, zs: -1}}
stiffness:
  extra: {coefficient: 1000, of: {zb: 1}, description: "a stiffness term beside the elements"}
outputs:
  body: {response: {zb: 1}, input: z0}
"""


def energy_error(model, fs: float, kstop: float = 200000.0) -> tuple[float, int]:
    """Largest relative change of the total energy over 20 s of free motion released
    from 8 cm (four times the stops' clearance), and the number of contact changes."""
    N = int(20 * fs)
    u = np.zeros(N)
    u[0] = 0.08  # the frame starts displaced (the seat at rest on it), then is still at 0
    chans = ([Channel(f"q{d}", "displacement", of={d: 1}) for d in ("zs", "zb")]
             + [Channel(f"v{d}", "velocity", of={d: 1}) for d in ("zs", "zb")]
             + [Channel("d", "deflection", element="susp")])
    r = simulate(model, None, {"z0": SimpleNamespace(disp=u, vel=np.zeros(N), acc=np.zeros(N))},
                 fs, chans, histories=True)
    H = {k: v[0, 1:] for k, v in r.histories.items()}  # from the first sample of still input
    d = H["d"]
    p = np.where(d > 0.02, d - 0.02, np.where(d < -0.02, d + 0.02, 0.0))
    E = (0.5 * 20 * H["vzs"] ** 2 + 0.5 * 60 * H["vzb"] ** 2 + 0.5 * 8000 * H["qzs"] ** 2
         + 0.5 * 60000 * (H["qzb"] - H["qzs"]) ** 2 + 0.5 * 1000 * H["qzb"] ** 2
         + 0.5 * kstop * p**2)
    return float(np.abs(E / E[0] - 1).max()), int(r.refined_steps[0])


def test_energy_is_conserved_without_input_damping_and_friction(tmp_path):
    (tmp_path / "c.yaml").write_text(CONSERVATIVE)
    model = load_model(tmp_path / "c.yaml")
    err_1k, contacts = energy_error(model, 1000.0)
    err_2k, _ = energy_error(model, 2000.0)
    assert contacts > 500  # the stops are hit hundreds of times
    # the integrator's stated accuracy: second order in the step, about 1e-3 at 1 ms here
    assert err_1k < 2e-3
    assert err_2k < err_1k / 3


def test_a_linear_free_oscillation_keeps_its_energy_to_rounding(tmp_path):
    """Without stops the discretisation is exact: energy to ~1e-12 over 20 s."""
    (tmp_path / "c.yaml").write_text(CONSERVATIVE.replace("kstop: {value: 200000", "kstop: {value: 0"))
    err, _ = energy_error(load_model(tmp_path / "c.yaml"), 500.0, kstop=0.0)
    assert err < 1e-10


# --------------------------------------------------------------------------- stops: ramp

RAMP = """\
name: ramp
dofs:
  z: {kind: translation, direction: vertical}
inputs:
  u: {kind: translation, direction: vertical}
parameters:
  m: {value: 1.0, kind: mass}
  k2: {value: 100.0, kind: stiffness}
  c2: {value: 20.0, kind: damping}
  ks: {value: 900.0, kind: stiffness}
  cs: {value: CS, kind: damping}
inertia:
  m: {coefficient: m, of: {z: 1}}
elements:
  pull: {k: k2, c: c2, delta: {z: 1, u: -1}, description: "drags the mass along the ramp"}
  stop: {delta: {z: 1}, stops: {lower: -0.01, upper: 0.01, k: ks, c: cs},
         description: "stops only, to the fixed ground"}
outputs:
  z: {response: {z: 1}, input: u}
"""


@pytest.mark.parametrize("cs", [0.0, 10.0])
def test_slow_ramp_beyond_the_stop_gives_the_static_stop_force(tmp_path, cs):
    """u = v t drags the mass into the upper stop (U = 0.01 m). In contact the steady state
    is q = a + b t with b = k2 v / (k2 + ks), a = (ks U + c2 (v - b) - cs b) / (k2 + ks);
    the stop's force is ks (q - U) + cs b. The exact discretisation with first-order hold
    reproduces this affine solution to rounding once the entry transient has died out."""
    (tmp_path / "r.yaml").write_text(RAMP.replace("CS", repr(cs)))
    model = load_model(tmp_path / "r.yaml")
    fs, T, vel = 200.0, 8.0, 0.01
    t = np.arange(int(T * fs)) / fs
    h = SimpleNamespace(disp=vel * t, vel=np.full(t.size, vel), acc=np.zeros(t.size))
    res = simulate(model, None, {"u": h}, fs, [Channel("z", "displacement", output="z"),
                                               Channel("f", "force", element="stop")],
                   histories=True)
    k2, c2, ks, U = 100.0, 20.0, 900.0, 0.01
    b = k2 * vel / (k2 + ks)
    a = (ks * U + c2 * (vel - b) - cs * b) / (k2 + ks)
    late = t > 5.0  # contact starts near 1.1 s; its transient decays as exp(-15 t)
    q = res.histories["z"][0][late]
    f = res.histories["f"][0][late]
    np.testing.assert_allclose(q, a + b * t[late], rtol=1e-11)
    np.testing.assert_allclose(f, ks * (a + b * t[late] - U) + cs * b, rtol=1e-9)
    if cs == 0:  # the static stop force: ks times the penetration
        np.testing.assert_allclose(f, ks * (q - U), rtol=1e-9)
    assert (res.histories["z"][0][t < 1.0] < U).all()  # and none before contact
    assert (res.histories["f"][0][t < 1.0] == 0).all()


# --------------------------------------------------------------------------- determinism

def test_a_design_is_bit_for_bit_the_same_alone_and_in_batches():
    model = load_model("suspension_seat")
    rng = np.random.default_rng(5)
    P = model.params({"ks": rng.uniform(3000, 20000, 64), "cs": rng.uniform(100, 2000, 64),
                      "ffric": rng.uniform(0, 100, 64), "stroke": rng.uniform(0.05, 0.12, 64),
                      "c1h": np.r_[0.0, rng.uniform(5, 30, 63)]})
    fs = 250.0
    road = sp.RoadSpectrum(kind="iso8608", road_class="E", speed=15, vehicle="golden_car")
    h = synthesise(road, 6.0, fs, seed=1)
    # "mix" looks at the fore-aft block through a coefficient that is 0 for design 0 alone:
    # what is simulated follows the model's structure, never the batch's values
    chans = [Channel("head", "acceleration", output="sth", sos=WEIGHTINGS["Wk"].sos(fs)),
             Channel("travel", "deflection", element="susp"),
             Channel("mix", "displacement", of={"z5": 1, "x1": "c1h/14"})]
    runs = {B: simulate(model, P[:B], {"z0": h}, fs, chans, warmup=1.0, histories=True)
            for B in (1, 2, 7, 64)}
    runs["shifted"] = simulate(model, np.concatenate([P[5:9], P[:1]]), {"z0": h}, fs, chans,
                               warmup=1.0, histories=True)
    alone = runs[1]
    assert alone.refined_steps[0] > 0  # it hits the stops
    for key, r in runs.items():
        b = 4 if key == "shifted" else 0
        assert r.info["dofs"] == alone.info["dofs"]
        for c in ("head", "travel", "mix"):
            assert np.array_equal(r.histories[c][b].view(np.uint64),
                                  alone.histories[c][0].view(np.uint64)), (key, c)
            for stat in ("rms", "vdv", "maximum", "minimum"):
                assert getattr(r, stat)[c][b] == getattr(alone, stat)[c][0], (key, c, stat)


def test_a_combination_with_an_expression_coefficient_is_simulated():
    # sqrt(ks)/sqrt(ks) is exactly 1 for every ks > 0: the channel is z5's displacement
    # (an Expression coefficient once raised AttributeError in the channel rows)
    assert isinstance(parse_coefficient("sqrt(ks)/sqrt(ks)"), Expression)
    model = load_model("suspension_seat")
    P = model.params({"ks": np.array([5000.0, 12000.0])})
    fs = 250.0
    road = sp.RoadSpectrum(kind="iso8608", road_class="D", speed=15, vehicle="golden_car")
    h = synthesise(road, 4.0, fs, seed=2)
    chans = [Channel("one", "displacement", of={"z5": 1}),
             Channel("expr", "displacement", of={"z5": "sqrt(ks)/sqrt(ks)"}),
             Channel("half", "displacement", of={"z5": "0.5*sqrt(ks)/sqrt(ks)"})]
    r = simulate(model, P, {"z0": h}, fs, chans, warmup=1.0, histories=True)
    assert np.all(r.rms["one"] > 0)
    np.testing.assert_array_equal(r.histories["expr"], r.histories["one"])
    np.testing.assert_allclose(r.histories["half"], 0.5 * r.histories["one"], rtol=1e-15, atol=0)


# --------------------------------------------------------------------------- API and checks

def test_discretise_matches_a_quadrature_of_the_convolution():
    rng = np.random.default_rng(0)
    F = rng.normal(size=(4, 4)) - 2 * np.eye(4)
    Bz = rng.normal(size=(4, 2))
    h = 0.05
    phi, P0, P1 = discretise(F, Bz, h)
    s = np.linspace(0, h, 201)
    import scipy.linalg

    w, V = np.linalg.eig(F)  # e^{F t} = V e^{w t} V^-1, independent of expm
    Vi = np.linalg.inv(V)
    kern = np.array([(V * np.exp(w * (h - si))) @ Vi @ Bz for si in s]).real  # (S, 4, 2)
    G1 = scipy.integrate.simpson(kern * (s / h)[:, None, None], x=s, axis=0)
    G0 = scipy.integrate.simpson(kern, x=s, axis=0)
    np.testing.assert_allclose(phi, scipy.linalg.expm(F * h), rtol=1e-12)
    np.testing.assert_allclose(P1, G1, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(P0, G0 - G1, rtol=1e-9, atol=1e-12)


def test_inadmissible_designs_are_nan_on_the_optimiser_path_and_refused_otherwise():
    model = load_model("suspension_seat")
    P = model.params({"vfric": [0.02, -0.01, 0.02], "stroke": [0.1, 0.1, -0.1]}, check=False)
    parts = model.nonlinear_parts(P, check=False)
    assert parts.admissible.tolist() == [True, False, False]
    h = history(ROUGH, 200.0, 3.0)
    chans = [Channel("head", "acceleration", output="sth")]
    res = simulate(model, P, {"z0": h}, 200.0, chans, check=False, histories=True)
    assert np.isfinite(res.rms["head"][0]) and np.isnan(res.rms["head"][1:]).all()
    assert np.isfinite(res.histories["head"][0]).all() and np.isnan(res.histories["head"][1:]).all()
    assert res.admissible.tolist() == [True, False, False]
    with pytest.raises(ModelError, match="design 1: a friction velocity must be > 0") as e:
        simulate(model, P, {"z0": h}, 200.0, chans)
    assert "elements.susp.friction.velocity" in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(ModelError, match="lower < upper"):
        model.nonlinear_parts(P[2:])


def test_bad_channels_and_histories_are_one_line_model_errors():
    model = load_model("suspension_seat")
    h = history(ROUGH, 200.0, 2.0)
    cases = [
        ([Channel("x", "jerk", output="sth")], {"z0": h}, "unknown quantity"),
        ([Channel("x", "acceleration", output="nope")], {"z0": h}, "no output 'nope'"),
        ([Channel("x", "force", element="2v")], {"z0": h}, "has no stops or friction"),
        ([Channel("x", "deflection", element="zz")], {"z0": h}, "no element 'zz'"),
        ([Channel("x", "displacement", of={"q9": 1})], {"z0": h}, "neither a DOF nor an input"),
        ([Channel("x", "acceleration", output="sth")], {"yy": h}, "no input"),
        ([Channel("x", "acceleration", output="sth")],
         {"z0": SimpleNamespace(disp=h.disp, vel=h.vel, acc=h.acc[:-1])}, "one length"),
        ([Channel("x", "acceleration", output="sth")],
         {"z0": SimpleNamespace(disp=h.disp * np.nan, vel=h.vel, acc=h.acc)}, "finite"),
    ]
    for chans, inputs, says in cases:
        with pytest.raises(ModelError, match=says) as e:
            simulate(model, None, inputs, 200.0, chans)
        assert "\n" not in str(e.value)
    with pytest.raises(ModelError, match="too short for the warm-up"):
        simulate(model, None, {"z0": h}, 200.0, [Channel("x", "acceleration", output="sth")],
                 warmup=2.0)


def test_default_channels_record_every_output_and_nonlinear_element():
    from seatopt.model.timedomain import default_channels

    model = load_model("suspension_seat")
    h = history(ROUGH, 200.0, 3.0)
    chans = default_channels(model, WEIGHTINGS["Wk"].sos(200.0))
    res = simulate(model, None, {"z0": h}, 200.0, chans, histories=True)
    assert set(res.channels) == {f"{o}.{q}" for o in model.outputs for q in ("disp", "acc")} | {
        "susp.deflection", "susp.force"}
    # travel as an output and as the element's deflection: the same history
    np.testing.assert_allclose(res.histories["susp_travel.disp"], res.histories["susp.deflection"],
                               rtol=0, atol=1e-15)
    assert res.units["sth.acc"] == "m/s^2" and res.units["susp.force"] == "N"
    # the fore-aft block is still (no xb input): its outputs are exactly zero
    assert not res.histories["sth_x.disp"].any() and "x4" in res.info["dofs"]
