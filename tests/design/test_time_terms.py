"""Time-domain terms (vdv, peak; a_w, seat, travel simulated), the frequency domain's refusal
of models with end stops or friction, and inputs from records and tables in experiments.

Independent references: scipy's ``solve_ivp`` on the two-mass seat written by hand
(``tests/helpers/timedomain.py``), ``scipy.signal.lsim`` of a linear model's state space
under the same record, and numpy on the simulator's histories.
"""

from __future__ import annotations

import json
import textwrap

import numpy as np
import pandas as pd
import pytest
import scipy.signal
from helpers import assert_error_line
from helpers.timedomain import ROUGH, VALUES, reference, write_model

from seatopt.cli import main
from seatopt.comfort import spectra as sp
from seatopt.comfort.metrics import ComfortEvaluator, load_comfort
from seatopt.comfort.records import with_warmup
from seatopt.comfort.ride import synthesise
from seatopt.comfort.weighting import WEIGHTINGS, apply_weighting
from seatopt.design.experiment import load_experiment
from seatopt.design.problem import Problem
from seatopt.errors import ConfigError, ModelError
from seatopt.model.core import load_model
from seatopt.model.timedomain import Channel, simulate

ROAD = {"kind": "iso8608", "road_class": "D", "speed": 20, "vehicle": "golden_car"}
TIME = {"duration": 4, "warmup": 2, "fs": 250}  # small: the tests' budget


def experiment(tmp_path, body: str, name: str = "e.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(body).lstrip("\n"))
    return path


OPTIMIZER = "{population: 8, max_generations: 3, seeds: [0], encoding: linear, polish: {budget: 0}}"


def term(aggregate: str, output: str = "sth", **fields) -> str:
    """A time-domain term's flow mapping under the road of :data:`ROAD` (``TIME`` settings)."""
    items = {"output": output, "aggregate": aggregate, **TIME, **fields}
    return "{" + ", ".join(f"{k}: {v}" for k, v in items.items()) + f", spectrum: {json.dumps(ROAD)}}}"


VDV = term("vdv", weighting="Wk")


def suspension(tmp_path, terms: dict | None = None, constraints: dict | None = None,
               extra: list[str] = (), optimizer: str = OPTIMIZER, combine: str | None = None):
    """An experiment on the shipped suspension seat (spring, damper and friction as
    variables); its first term is on line 9."""
    lines = ["name: susp_test", "model: {name: suspension_seat}", "variables:",
             "  ks: {lower: 3000, upper: 20000}", "  cs: {lower: 100, upper: 2000}",
             "  ffric: {lower: 0, upper: 150}", "objective:", "  terms:"]
    lines += [f"    {n}: {v}" for n, v in (terms or {"head_vdv": VDV}).items()]
    if combine:
        lines.append(f"  combine: {combine}")
    if constraints:
        lines += ["constraints:"] + [f"  {n}: {v}" for n, v in constraints.items()]
    lines += [*extra, f"optimizer: {optimizer}", f"output: {tmp_path / 'runs'}"]
    path = tmp_path / "e.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


# --------------------------------------------------------------------------- refusal

def test_every_frequency_domain_path_refuses_a_model_with_stops_or_friction(tmp_path):
    model = load_model("suspension_seat")
    for call in (lambda: model.frequency_response([1.0, 2.0]),
                 lambda: model._magnitudes([("sth", np.array([1.0, 2.0]))], model.params()),
                 lambda: ComfortEvaluator(model, load_comfort("road_C_20"))):
        with pytest.raises(ModelError) as e:
            call()
        text = str(e.value)
        assert "end stops/friction" in text and "use the time domain" in text and "\n" not in text
        assert "suspension_seat.yaml" in text
    # a frequency-domain term on it is refused where it is written, before any work
    path = suspension(tmp_path, terms={"sth": "{output: sth, band: [4, 8], aggregate: rms}"})
    with pytest.raises(ConfigError) as e:
        load_experiment(path)
    assert e.value.line == 9 and e.value.field == "objective.terms.sth.aggregate"
    assert "would linearise it" in str(e.value)
    # through the command line: one line, exit 2, nothing written
    rc = main(["run", str(path), "--workers", "1"])
    assert rc == 2 and not (tmp_path / "runs").exists()


def test_the_refusal_through_curves_and_comfort_is_one_line(tmp_path, capsys):
    for argv in (["curves", "suspension_seat", "--out", str(tmp_path / "c.csv")],
                 ["comfort", "suspension_seat"]):
        rc = main(argv)
        assert_error_line(rc, capsys.readouterr().err, "suspension_seat", "time domain")
    assert not (tmp_path / "c.csv").exists()


def test_a_comfort_term_on_the_nonlinear_model_is_simulated_not_refused(tmp_path):
    road = json.dumps(ROAD)
    exp = load_experiment(suspension(tmp_path, terms={"head": term("a_w", weighting="Wk")}))
    assert exp.domain("head") == "time" and exp.term_freq == {}
    # the same term on the linear occupant alone stays spectral, and refuses time options
    lin = experiment(tmp_path, f"""
        name: lin
        model: {{name: harsha9}}
        variables: {{k2v: {{lower: 15162, upper: 1516200}}}}
        objective:
          terms:
            head: {{output: sth, aggregate: a_w, weighting: Wk, duration: 30, spectrum: {road}}}
        """, "lin.yaml")
    with pytest.raises(ConfigError) as e:
        load_experiment(lin)
    assert e.value.field == "objective.terms.head.duration" and e.value.line == 6
    assert "time domain" in str(e.value) and "frequency domain" in str(e.value)
    # and a grid option on a simulated term is refused too
    path = suspension(tmp_path, terms={"head": term("a_w", weighting="Wk", fmax=40)})
    with pytest.raises(ConfigError, match="fmax is an option of the frequency domain"):
        load_experiment(path)


# --------------------------------------------------------------------------- values

def test_terms_on_a_record_match_solve_ivp_of_the_true_motion(tmp_path):
    """The two-mass seat (stops and friction) under a measured floor acceleration (offset and
    drift added): head VDV, a_w and the travel peak and RMS of the experiment's terms, against
    solve_ivp driven by the exact floor motion (hand-written equations), within 0.5%."""
    fs, T, warm = 500.0, 20.0, 8.0
    t = np.arange(int(T * fs)) / fs
    pd.DataFrame({"time": t, "az": ROUGH.acc(t) + 0.3 + 0.01 * t}).to_csv(tmp_path / "floor.csv",
                                                                          index=False)
    write_model(tmp_path)
    rec = ("{kind: record, file: floor.csv, time: time, column: az, quantity: acceleration, "
           "highpass: 0.2}")
    opts = f"warmup: {warm}, spectrum: {rec}"
    path = experiment(tmp_path, f"""
        name: twomass_terms
        model: {{name: twomass.yaml}}
        variables: {{cs: {{lower: 100, upper: 1000}}}}
        objective:
          terms:
            vdv: {{output: body, aggregate: vdv, weighting: Wk, {opts}}}
          report:
            a_w: {{output: body, aggregate: a_w, weighting: Wk, {opts}}}
            peak: {{output: travel, aggregate: peak, {opts}}}
            rms: {{output: travel, aggregate: travel, {opts}}}
        """)
    exp = load_experiment(path)
    assert set(exp.domains.values()) == {"time"}  # a record: the time domain (and stops here)
    got = Problem(exp).values(np.array([[VALUES["cs"]]]))
    x0 = [0.0, 0.0, 0.0, 0.0]
    ref = reference(t, ROUGH.disp, ROUGH.vel, x0, VALUES, rtol=1e-8, atol=1e-11)
    nw = int(warm * fs)
    aw = apply_weighting("Wk", ref.acc, fs)[nw:]
    tr = ref.travel[nw:]
    want = {"vdv": float(np.sum(aw**4) / fs) ** 0.25, "a_w": float(np.sqrt(np.mean(aw**2))),
            "peak": float(np.abs(tr).max()), "rms": float(np.sqrt(np.mean(tr**2)))}
    assert want["peak"] > 0.5 * VALUES["stroke"], "the record must drive the seat into a stop"
    for k, v in want.items():
        assert got[k][0] == pytest.approx(v, rel=5e-3), k


def test_a_linear_model_under_a_record_matches_lsim_of_its_state_space(tmp_path):
    """harsha9 (linear) under a record: the simulated a_w and SEAT terms equal scipy.signal
    lsim of the model's state space under the same integrated record, Wk by sosfilt."""
    fs = 400.0
    h = synthesise(sp.RoadSpectrum(**ROAD), 16.0, fs, 3)
    pd.DataFrame({"t": h.t, "z": h.disp}).to_parquet(tmp_path / "floor.parquet")
    rec = "{kind: record, file: floor.parquet, column: z, quantity: displacement, highpass: 0.3}"
    path = experiment(tmp_path, f"""
        name: lin_record
        model: {{name: harsha9}}
        variables: {{k2v: {{lower: 15162, upper: 1516200}}}}
        objective:
          terms:
            head: {{output: sth, aggregate: a_w, weighting: Wk, warmup: 4, spectrum: {rec}}}
          report:
            seat: {{output: sth, aggregate: seat, weighting: Wk, warmup: 4, spectrum: {rec}}}
        """)
    exp = load_experiment(path)
    assert exp.domain("head") == "time" and exp.files  # the record's digest is in the run id
    model = exp.model
    got = Problem(exp).values(np.array([[model.nominal[model.param_index["k2v"]]]]))
    hist, rate, warm, _ = exp.terms["head"].options.history()
    assert rate == fs and warm == 4.0
    mats = model.assemble(model.params())
    M, C, K = mats.M[0], mats.C[0], mats.K[0]
    kb, cb = mats.Kb[0][:, 0], mats.Cb[0][:, 0]
    n = M.shape[0]
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
    B = np.concatenate([np.zeros((n, 2)), np.column_stack([Mi @ kb, Mi @ cb])])
    r = mats.R[0][model.outputs.index("sth")]
    assert not mats.D[0][model.outputs.index("sth")].any()  # an absolute output
    sys = scipy.signal.StateSpace(A, B, (r @ A[n:])[None], (r @ B[n:])[None])  # its acceleration
    x0 = np.concatenate([np.linalg.solve(K, kb * hist.disp[0]), np.linalg.solve(K, kb * hist.vel[0])])
    _, y, _ = scipy.signal.lsim(sys, np.column_stack([hist.disp, hist.vel]), hist.t, X0=x0)
    nw = int(warm * fs)
    aw = scipy.signal.sosfilt(WEIGHTINGS["Wk"].sos(fs), y)[nw:]
    frame = scipy.signal.sosfilt(WEIGHTINGS["Wk"].sos(fs), hist.acc)[nw:]
    a_w = np.sqrt(np.mean(aw**2))
    assert got["head"][0] == pytest.approx(a_w, rel=1e-3)
    assert got["seat"][0] == pytest.approx(a_w / np.sqrt(np.mean(frame**2)), rel=1e-3)


def test_vdv_and_peak_are_the_histories_measures_and_batch_independent(tmp_path):
    path = suspension(tmp_path, constraints={"stroke": term("peak", "susp_travel", max=0.05)})
    exp = load_experiment(path)
    assert exp.units()["head_vdv"] == "m/s^1.75" and exp.units()["stroke"] == "m"
    prob = Problem(exp)
    X = np.array([[450.0, 30.0, 7000.0], [150.0, 0.0, 4000.0], [1800.0, 120.0, 18000.0]])
    vals = prob.values(X)
    # the same numbers from the simulator's histories and numpy
    fs, warm = 250.0, 2.0
    h = with_warmup(synthesise(sp.RoadSpectrum(**ROAD), 4.0, fs, 0), warm, fs)
    res = simulate(exp.model, prob.params(X), {"z0": h}, fs, [
        Channel("head", "acceleration", output="sth", sos=WEIGHTINGS["Wk"].sos(fs)),
        Channel("travel", "displacement", output="susp_travel")], warmup=warm, histories=True)
    a = res.histories["head"]
    np.testing.assert_allclose(vals["head_vdv"], (np.sum(a**4, axis=1) / fs) ** 0.25, rtol=1e-12)
    np.testing.assert_allclose(vals["stroke"], np.abs(res.histories["travel"]).max(axis=1), rtol=1e-12)
    assert vals["stroke"][1] > 0.05 > vals["stroke"][2]  # a soft seat reaches its stops
    # bit for bit alone and in any batch
    for b in range(3):
        one = prob.values(X[b:b + 1])
        assert all(one[k][0] == vals[k][b] for k in vals)
    # a design the simulator cannot take is NaN (penalised), not an error
    bad = prob.values(np.array([[450.0, -5.0, 7000.0]]))
    assert np.isnan(bad["head_vdv"]).all()


# --------------------------------------------------------------------------- optimisers

def test_ga_nsga2_sweep_and_occupants_run_on_time_domain_terms(tmp_path):
    from seatopt.run.runner import run_resolved
    from seatopt.studies.pareto import run_pareto
    from seatopt.studies.sweep import run_sweep

    body = dict(constraints={"stroke": term("peak", "susp_travel", max=0.05)},
                extra=["occupants:", "  reference_body_mass: 78.2", "  masses: [m1, m2, m3, m4, m5]",
                       "  members: {light: {body_mass: 55}, heavy: {body_mass: 98}}"])
    exp = load_experiment(suspension(tmp_path, **body))
    assert set(exp.occupants) == {"light", "heavy"}
    light = exp.occupants["light"]
    i = exp.model.param_index
    assert light[i["ms"]] == exp.base[i["ms"]]  # the seat's mass is not the occupant's
    assert light[i["m2"]] == pytest.approx(exp.base[i["m2"]] * 55 / 78.2)
    (run,) = run_resolved([exp], workers=1, progress=None)
    assert (run.folder / "optima.parquet").exists() and len(run.curves) == 0
    best = run.optima.iloc[0]
    assert np.isfinite(best["objective"]) and "stroke" in run.optima
    # the constraint is the worst occupant's, the objective the mean
    P = Problem(exp).per_occupant(np.array([[best[n] for n in exp.names]]))
    assert best["stroke"] == pytest.approx(P["stroke"].max())
    assert best["head_vdv"] == pytest.approx(P["head_vdv"].mean())

    # NSGA-II on two time-domain objectives
    vec = suspension(tmp_path, terms={"head_vdv": VDV, "stroke": term("peak", "susp_travel")},
                     combine="vector", optimizer="{algorithm: nsga2, population: 8, "
                                                 "max_generations: 3, seeds: [0], encoding: linear}")
    (front,) = [run_pareto(load_experiment(vec), progress=None)]
    assert len(front.front) >= 1 and np.isfinite(front.front[["head_vdv", "stroke"]].to_numpy()).all()

    # a sweep over the stroke limit
    suspension(tmp_path, **body)  # the GA experiment again, for the sweep
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"name: stroke_sweep\nexperiments: [{tmp_path / 'e.yaml'}]\n"
                     "axes:\n  constraints.stroke.max: [0.03, 0.05]\nseeds: [0]\n"
                     f"output: {tmp_path / 'sweeps'}\n")
    res = run_sweep(sweep, workers=1, progress=None)
    assert len(res.table) == 2 and res.table["stroke"].max() <= 0.05 + 1e-12 or \
        not res.table["feasible"].all()


# --------------------------------------------------------------------------- inputs and files

def test_input_files_are_relative_to_the_experiment_and_in_the_run_id(tmp_path):
    sub = tmp_path / "exp"
    sub.mkdir()
    pd.DataFrame({"freq_hz": [0.5, 5.0, 50.0], "psd": [0.1, 0.1, 0.1]}).to_csv(sub / "psd.csv",
                                                                              index=False)
    body = """
        name: table_term
        model: {name: harsha9}
        variables: {k2v: {lower: 15162, upper: 1516200}}
        objective:
          terms:
            head: {output: sth, aggregate: a_w, weighting: Wk, spectrum: {kind: table, file: psd.csv}}
        """
    path = experiment(sub, body)
    exp = load_experiment(path)  # read beside the experiment, whatever the working directory
    assert exp.domain("head") == "frequency" and list(exp.files) == ["objective.terms.head.spectrum"]
    first = exp.hash
    pd.DataFrame({"freq_hz": [0.5, 5.0, 50.0], "psd": [0.2, 0.1, 0.1]}).to_csv(sub / "psd.csv",
                                                                              index=False)
    assert load_experiment(path).hash != first  # another table, another run
    (sub / "psd.csv").unlink()
    with pytest.raises(ConfigError) as e:
        load_experiment(path)
    assert "psd.csv" in str(e.value) and "not found" in str(e.value)


@pytest.mark.parametrize("bad, field, says", [
    ("{output: sth, aggregate: vdv, spectrum: ROAD}", "weighting", "required key is missing"),
    ("{output: sth, aggregate: vdv, weighting: Wk, spectrum: {kind: bumpy}}", "spectrum.kind",
     "unknown input kind 'bumpy'"),
    ("{output: sth, aggregate: vdv, weighting: Wk, spectrum: {kind: iso8608, road_class: Q, speed: 20}}",
     "spectrum.road_class", "road_class"),
    ("{output: sth, aggregate: vdv, weighting: Wk, band: [1, 2], spectrum: ROAD}", "band",
     "time-domain simulation"),
    ("{output: sth, aggregate: peak, weighting: Wk, spectrum: ROAD}", "", "quantity: acceleration"),
    ("{output: sth, aggregate: vdv, weighting: Wk, duration: 1e7, spectrum: ROAD}", "duration",
     "SEATOPT_MAX_TIME_SAMPLES"),
    ("{output: sth, aggregate: vdv, weighting: Wk, warmup: 1e9, spectrum: ROAD}", "duration",
     "SEATOPT_MAX_TIME_SAMPLES"),
    ("{output: sth, aggregate: vdv, weighting: Wk, seed: -1, spectrum: ROAD}", "seed", "0"),
    ("{output: sth, aggregate: vdv, weighting: Wk, duration: 10, spectrum: {kind: record, file: f.csv, "
     "column: a, quantity: acceleration}}", "duration", "own length"),
    ("{output: sth, aggregate: vdv, weighting: Wk, spectrum: {kind: record, file: nope.csv, "
     "column: a, quantity: acceleration}}", "file", "does not exist"),
])
def test_bad_time_domain_options_are_one_located_line(tmp_path, capsys, bad, field, says):
    pd.DataFrame({"t": np.arange(2000) / 100, "a": np.zeros(2000)}).to_csv(tmp_path / "f.csv", index=False)
    path = suspension(tmp_path, terms={"head_vdv": bad.replace("ROAD", json.dumps(ROAD))})
    rc = main(["validate", str(path)])
    line = assert_error_line(rc, capsys.readouterr().err, says)
    assert field in line and ("e.yaml" in line or "nope.csv" in line)
    assert not (tmp_path / "runs").exists()


def test_a_comfort_spec_with_a_record_rides_and_refuses_the_spectral_path(tmp_path, capsys):
    fs = 200.0
    t = np.arange(int(30 * fs)) / fs
    pd.DataFrame({"t": t, "az": ROUGH.acc(t)}).to_csv(tmp_path / "floor.csv", index=False)
    (tmp_path / "rec.yaml").write_text(textwrap.dedent("""
        name: floor_record
        input:
          z0: {kind: record, file: floor.csv, column: az, quantity: acceleration}
        measures:
          head_a_w: {metric: a_w, output: sth, weighting: Wk}
          head_seat: {metric: seat, output: sth, weighting: Wk}
          travel: {metric: travel, output: susp_travel}
        """))
    out = tmp_path / "ride"
    assert main(["ride", "suspension_seat", "--comfort", str(tmp_path / "rec.yaml"),
                 "--warmup", "10", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "20 s at 200 Hz after a 10 s warm-up" in text and "compiled simulator" in text
    df = pd.read_parquet(out / "ride.parquet")
    assert len(df) == 4000 and {"susp_deflection", "susp_force"} <= set(df.columns)
    s = pd.read_parquet(out / "summary.parquet").set_index("measure")
    assert s.loc["head_seat", "seat"] == pytest.approx(
        s.loc["head_a_w", "a_w"] / np.sqrt(np.mean(df["head_seat_frame"] ** 2)))
    # a duration beside a record, and the spectral comfort command, are refused
    rc = main(["ride", "suspension_seat", "--comfort", str(tmp_path / "rec.yaml"), "--duration", "5",
               "--out", str(tmp_path / "r2")])
    assert_error_line(rc, capsys.readouterr().err, "own length", "--duration")
    rc = main(["comfort", "harsha9", "--comfort", str(tmp_path / "rec.yaml")])
    assert_error_line(rc, capsys.readouterr().err, "record", "seatopt ride")
    assert not (tmp_path / "r2").exists()
