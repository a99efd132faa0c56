"""What a seat engineer reads and touches: result objects, design files, CSV, compare,
figures, help text, readable regression drift."""

from __future__ import annotations

import argparse
import csv
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from helpers import ROOT, assert_error_line, seatopt_exe

import seatopt
from seatopt.cli import build_parser, main
from seatopt.config.overrides import run_name
from seatopt.design.experiment import load_experiment
from seatopt.design.export import load_design
from seatopt.design.problem import Problem
from seatopt.model.core import ParameterRows
from seatopt.run.result import RunResult
from seatopt.run.runner import run_experiment
from seatopt.studies.compare import compare
from seatopt.studies.regression import drift_table, format_drift, model_changes, write_drift

REF_RUN = next((ROOT / "runs" / "reference" / "runs" / "harsha9_rms_w0.5").iterdir())
TINY = {"optimizer.population": 6, "optimizer.max_generations": 3}


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, Path]:
    """Small runs of their own (2 seeds, a tiny budget): these tests do not depend on the
    committed reference, whose drift tests/studies/test_reference.py reports."""
    out = tmp_path_factory.mktemp("runs")
    return {n: run_experiment(n, seeds=[0, 1], out=out, overrides=TINY, progress=None).folder
            for n in ("harsha9_rms_w0.5", "headrest10_rms_w0.5")}


@pytest.fixture(scope="module")
def run9(runs) -> Path:
    return runs["harsha9_rms_w0.5"]


# --------------------------------------------------------------------------- objects

def test_frequency_response_object():
    model = seatopt.load_model("headrest10")
    f = np.linspace(0.1, 20, 300)
    fr = model.frequency_response(f, {"k5h": [4000.0, 8000.0]}, designs=["soft", "stiff"])
    H = model.frequency_response(f, model.params({"k5h": [4000.0, 8000.0]}), method="direct").response
    np.testing.assert_allclose(fr.response, H, rtol=1e-9)
    assert fr.outputs == ["sth", "sth_x"] and fr.designs == ["soft", "stiff"]
    assert fr.units == {"freq_hz": "Hz", "sth": "1", "sth_x": "1"}
    assert fr.labels["sth_x"] == "sth_x = |(x4 + l*theta) / xb|"
    np.testing.assert_array_equal(fr["sth_x"], np.abs(fr.response[:, 1]))
    df = fr.to_pandas()
    assert list(df.columns) == ["design", "freq_hz", "sth", "sth_phase_deg", "sth_x", "sth_x_phase_deg"]
    assert len(df) == 600 and df.attrs["units"]["sth_x_phase_deg"] == "deg"
    soft_phase = np.degrees(np.angle(fr.response[0, 0]))
    np.testing.assert_array_equal(df[df.design == "soft"].sth_phase_deg, soft_phase)
    assert list(fr.to_pandas(phase=False).columns) == ["design", "freq_hz", "sth", "sth_x"]
    np.testing.assert_array_equal(df[df.design == "stiff"].sth_x, np.abs(fr.response[1, 1]))
    pk = fr.peaks()
    i = np.argmax(np.abs(H[0, 0]))
    row = pk[(pk.design == "soft") & (pk.output == "sth")].iloc[0]
    assert row.peak == pytest.approx(abs(H[0, 0, i]), rel=1e-9) and row.freq_hz == f[i]
    assert list(fr.params.columns) == ["k5h"]
    text = repr(fr)
    assert "headrest10" in text and "2 design(s)" in text and "sth_x peak" in text
    with pytest.raises(KeyError, match="outputs are sth, sth_x"):
        fr["sth_y"]


def test_params_keep_names_and_stay_plain_numbers():
    model = seatopt.load_model("harsha9")
    P = model.params({"k1v": np.array([2000.0, 3000.0])})
    assert isinstance(P, np.ndarray) and isinstance(P, ParameterRows) and P.shape == (2, 29)
    np.testing.assert_array_equal(P["k1v"], [2000.0, 3000.0])
    np.testing.assert_array_equal(P["m5"], model.nominal[model.param_index["m5"]])
    assert list(P.to_pandas().columns) == model.param_names
    assert model.params().to_dict()["m4"] == model.nominal[model.param_index["m4"]]
    assert type(P[:, :3]) is np.ndarray  # a slice without all parameters loses the names
    # The numbers are the plain array's: same response with or without names.
    f = np.array([1.0, 4.5, 8.0])
    np.testing.assert_array_equal(model.frequency_response(f, P).response,
                                  model.frequency_response(f, np.asarray(P).copy()).response)
    P["k1v"] = 5000.0
    assert np.all(P[:, model.param_index["k1v"]] == 5000.0)


def test_reprs_say_what_things_are(run9):
    m = seatopt.load_model("harsha9")
    assert repr(m).startswith("Model('harsha9'") and "9 DOFs" in repr(m) and "outputs [sth sth_x]" in repr(m)
    exp = load_experiment("harsha9_max_w0.5")
    text = repr(exp)
    assert "y = 0.5*max(sth_x, 1–2 Hz) + 0.5*max(sth, 4–8 Hz) [1]" in text  # its unit: a transmissibility
    assert "12: c1h c1v" in text and str(exp.run_dir) in text
    r = RunResult.load(run9)
    assert f"best       {r.F:.6g} (seed {int(r.best['seed'])})" in repr(r)


def test_run_result_from_its_folder(run9):
    r = RunResult.load(run9)
    optima = pd.read_parquet(run9 / "optima.parquet")
    assert r.F == optima.objective.min()
    best = optima.loc[optima.objective.idxmin()]
    assert r.X == {n: best[n] for n in r.experiment.names}
    assert r.seeds == optima.seed.tolist() and r.folder == run9
    assert len(r.history) and set(r.curves.design) == {"nominal", "optimum"}
    # Its frequency response at the best optimum is the stored curve.
    fr = r.frequency_response()
    stored = r.curves[(r.curves.design == "optimum") & (r.curves.seed == best.seed)]
    np.testing.assert_allclose(fr.magnitude[1, 1], stored.sth_x, rtol=1e-9)
    np.testing.assert_allclose(fr.magnitude[0, 0], r.curves[r.curves.design == "nominal"].sth,
                               rtol=1e-9)


def test_run_experiment_reuses_announces_and_fresh(tmp_path, capsys):
    cfg = ["harsha9_rms_w1", "--seeds", "1", "--out", str(tmp_path),
           "--set", "optimizer.population=6", "--set", "optimizer.max_generations=3"]
    assert main(["run", *cfg, "--workers", "1"]) == 0
    first = capsys.readouterr().out
    assert "reused" not in first and "seatopt export" in first
    assert main(["run", *cfg, "--workers", "1"]) == 0
    name = run_name("harsha9_rms_w1", {"optimizer.population": 6, "optimizer.max_generations": 3})
    assert f"{name}: reused 1 finished seed(s)" in capsys.readouterr().out
    assert main(["run", *cfg, "--workers", "1", "--fresh"]) == 0
    assert "reused" not in capsys.readouterr().out
    r = run_experiment("harsha9_rms_w1", seeds=[0], out=tmp_path, progress=None,
                       overrides={"optimizer.population": 6, "optimizer.max_generations": 3})
    assert r.reused == 1 and r.folder.parent.parent == tmp_path
    assert r.F == pd.read_parquet(r.folder / "optima.parquet").objective.min()


# --------------------------------------------------------------------------- files

def test_design_export_round_trip(run9, tmp_path, capsys):
    out = tmp_path / "best.yaml"
    assert main(["export", str(run9), "--out", str(out)]) == 0
    d = load_design(out)
    r = RunResult.load(run9)
    assert d.parameters == r.X  # bit for bit through YAML
    assert d.units["k1v"] == "N/m" and d.units["c1v"] == "N*s/m"
    raw = yaml.safe_load(out.read_text())
    assert raw["parameters"]["k1v"]["unit"] == "N/m" and raw["source"]["seed"] == int(r.best["seed"])
    # The design's curves: the model at the design's parameters, computed directly.
    csv_out = tmp_path / "c.csv"
    assert main(["curves", str(out), "--out", str(csv_out)]) == 0
    df = pd.read_csv(csv_out)
    ref = seatopt.load_model("harsha9").frequency_response(df.freq_hz.to_numpy(), r.X,
                                                           method="direct").to_pandas()
    np.testing.assert_allclose(df.sth_x, ref.sth_x, rtol=1e-9)
    capsys.readouterr()
    assert main(["describe", str(out)]) == 0
    text = capsys.readouterr().out
    assert text.startswith(f"design {r.name} seed") and f"k1v={r.X['k1v']:g}" in text


def test_experiment_file_takes_a_design(run9, tmp_path):
    d = RunResult.load(run9).design()
    d.write(tmp_path / "seat.yaml")
    (tmp_path / "exp.yaml").write_text(
        "extends: harsha9_rms_w0.5\nname: from_design\nmodel: {design: seat.yaml}\n")
    exp = load_experiment(tmp_path / "exp.yaml")
    for n, v in d.parameters.items():
        assert exp.base[exp.model.param_index[n]] == v
    # The design's values are the experiment's nominal: its objective at the base point is
    # the optimum's.
    obj = Problem(exp)
    y = obj(exp.base[obj.var_index][None, :])[0]
    assert y == pytest.approx(d.source["metrics"]["objective"], rel=1e-12)


def test_bad_design_file_is_one_located_line(run9, tmp_path):
    d = RunResult.load(run9).design()
    p = d.write(tmp_path / "bad.yaml")
    lines = [ln.replace("unit: N/m}", "unit: kN/m}") if ln.strip().startswith("k1v:") else ln
             for ln in p.read_text().splitlines()]
    p.write_text("\n".join(lines) + "\n")
    proc = subprocess.run([seatopt_exe(), "curves", str(p), "--out", str(tmp_path / "c.csv")],
                          capture_output=True, text=True, timeout=120)
    line = assert_error_line(proc.returncode, proc.stderr)
    k1v_line = next(i for i, ln in enumerate(lines, 1) if ln.strip().startswith("k1v:"))
    assert f"bad.yaml:{k1v_line}: parameters.k1v.unit:" in line
    assert "expected N/m, found kN/m" in line


def test_curves_csv_is_csv_and_suffix_decides(tmp_path, capsys):
    out = tmp_path / "c.csv"
    assert main(["curves", "harsha9", "--fmin", "0.1", "--fmax", "1", "--df", "0.1", "--out", str(out)]) == 0
    with out.open(newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["freq_hz", "sth", "sth_phase_deg", "sth_x", "sth_x_phase_deg"] and len(rows) == 11
    ref = seatopt.load_model("harsha9").frequency_response([float(r[0]) for r in rows[1:]]).to_pandas()
    assert [float(r[3]) for r in rows[1:]] == ref.sth_x.tolist()  # full precision in the text
    assert [float(r[4]) for r in rows[1:]] == ref.sth_x_phase_deg.tolist()
    assert not out.read_bytes().startswith(b"PAR1")
    pq_out = tmp_path / "c.parquet"
    assert main(["curves", "harsha9", "--out", str(pq_out)]) == 0
    assert pq_out.read_bytes().startswith(b"PAR1")
    capsys.readouterr()
    assert main(["curves", "harsha9", "--out", str(tmp_path / "c.txt")]) == 2
    err = capsys.readouterr().err
    assert "c.txt" in err and ".parquet or .csv" in err


def test_compare_runs_and_designs(run9, runs, tmp_path, capsys):
    design = RunResult.load(run9).design().write(tmp_path / "best.yaml")
    other = runs["headrest10_rms_w0.5"]
    fig, table = tmp_path / "cmp.png", tmp_path / "cmp.csv"
    assert main(["compare", "harsha9", str(design), str(other), "--out", str(fig),
                 "--table", str(table)]) == 0
    assert fig.read_bytes().startswith(b"\x89PNG")
    t = pd.read_csv(table)
    assert t["item"].tolist()[0] == "harsha9 nominal"
    best_h10 = pd.read_parquet(other / "optima.parquet").objective.min()
    assert t.objective.iloc[2] == pytest.approx(best_h10, rel=1e-12)
    assert t.objective.iloc[1] == pytest.approx(RunResult.load(run9).F, rel=1e-12)
    exp = load_experiment("harsha9_rms_w0.5")
    obj = Problem(exp)
    assert t.objective.iloc[0] == pytest.approx(obj(exp.base[obj.var_index][None])[0], rel=1e-12)
    assert "harsha9 nominal" in capsys.readouterr().out


# --------------------------------------------------------------------------- figures

def test_run_figure_shows_the_whole_range_with_the_models_labels(run9):
    r = RunResult.load(run9)
    fig = r.plot()
    try:
        axes = fig.axes
        labels = {ax.get_ylabel() for ax in axes}
        assert any("sth_x = |x4 / xb|" in t for t in labels)  # harsha9 has no head twist
        assert not any("theta" in t or "\u0398" in t for t in labels)
        for ax in axes:
            assert ax.get_xscale() == "log" and ax.get_xlim() == pytest.approx((0.1, 20))
            texts = [t.get_text() for t in ax.get_legend().get_texts()]
            assert any(f"seed {int(r.best['seed'])}, y = {r.F:.4g}" in t for t in texts)
            assert any("band" in t for t in texts)
        assert "0.5*RMS(sth_x, 1–2 Hz)" in fig._suptitle.get_text()
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)


def test_reference_curves_start_at_0_1_hz():
    c = pd.read_parquet(REF_RUN / "curves.parquet")
    assert c.freq_hz.min() == pytest.approx(0.1) and c.freq_hz.max() == pytest.approx(20.0)


# --------------------------------------------------------------------------- help

def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def test_every_subcommand_and_argument_has_help_with_an_example():
    parser = build_parser()
    missing = []
    for name, sub in _subparsers(parser).items():
        if f"seatopt {name}" not in (sub.epilog or "") or "examples:" not in sub.epilog:
            missing.append(f"{name}: no 'examples:' epilog with 'seatopt {name} ...'")
        for a in sub._actions:
            if isinstance(a, argparse._HelpAction):
                continue
            if not a.help or "e.g." not in a.help:
                missing.append(f"{name} {'/'.join(a.option_strings) or a.dest}: help without 'e.g.'")
    assert not missing, "\n".join(missing)


def test_help_prints_examples(capsys):
    with pytest.raises(SystemExit):
        main(["compare", "--help"])
    assert "examples:\n  seatopt compare harsha9 best.yaml" in capsys.readouterr().out


# --------------------------------------------------------------------------- drift

def test_drift_text_is_short_and_names_the_full_table(tmp_path):
    f = np.arange(0.1, 20, 0.01)
    stored = pd.DataFrame({"seed": 0, "freq_hz": f, "sth": np.ones_like(f)})
    fresh = stored.assign(sth=stored.sth * (1 + 1e-3 * np.sin(f)))
    t = drift_table(stored, fresh, ["seed", "freq_hz"], ["sth"], rtol=1e-9)
    t.insert(0, "run", "cell")
    full = write_drift(t, tmp_path / "d.csv")
    text = format_drift(t, "curves", full=full, max_rows=20)
    assert len(text.splitlines()) < 30 and str(full) in text
    assert text.splitlines()[0] == f"curves: {len(t)} value(s) moved"
    assert len(pd.read_csv(full)) == len(t) > 1000
    top = t.iloc[t.rel_change.abs().argmax()]
    assert f"{top.freq_hz:.6g}" in text.splitlines()[1]  # where it moved most


def test_model_changes_say_which_field_moved(run9, tmp_path):
    run = tmp_path / "runs" / run9.parent.name / run9.name
    run.mkdir(parents=True)
    info = json.loads((run9 / "run.json").read_text())
    assert model_changes(run9) == []
    info["model_spec"]["parameters"]["m4"]["value"] = 19.0
    (run / "run.json").write_text(json.dumps(info))
    shutil.copy(run9 / "optima.parquet", run)
    model = seatopt.load_model("harsha9")
    m4 = float(model.nominal[model.param_index["m4"]])
    assert model_changes(run) == [f"parameters.m4.value: 19.0 -> {m4!r}"]


def test_a_design_file_reads_back_what_was_written_even_number_like_text():
    """A run id of digits and one 'e' is a number to YAML 1.2: the design file quotes it."""
    from seatopt.config.yamlio import parse_yaml
    from seatopt.design.export import Design

    d = Design("harsha9", {"k1v": 6413.0}, {"k1v": "N/m"}, {"run_id": "123456e78901", "seed": 0})
    data, _ = parse_yaml(d.to_yaml())
    assert data["source"]["run_id"] == "123456e78901"
    assert data["parameters"]["k1v"] == {"value": 6413, "unit": "N/m"}


def test_repr_and_objective_text_of_terms_and_vector_objectives():
    from seatopt.design.experiment import objective_text

    pareto = seatopt.load_experiment("harsha9_pareto_rms")
    assert objective_text(pareto.config.objective) == "minimise (RMS(sth_x, 1–2 Hz), RMS(sth, 4–8 Hz))"
    assert "minimise (" in repr(pareto)
    paper = seatopt.load_experiment("harsha9_rms_w0.3")
    assert (objective_text(paper.config.objective)
            == "y = 0.3*RMS(sth_x, 1–2 Hz) + 0.7*RMS(sth, 4–8 Hz)")


# --------------------------------------------------------------------------- file references

def test_a_model_file_beside_an_experiment_in_another_folder_runs_and_exports(tmp_path, monkeypatch):
    """Issue 21 #1: an experiment in a folder of its own names its own model file; run from
    elsewhere it finishes (every stage resolves the file relative to the experiment), and
    the exported design names the model relative to the design file, never by an absolute
    path, so it is read from any folder."""
    mine = tmp_path / "project"
    mine.mkdir()
    shutil.copy(ROOT / "configs" / "models" / "harsha9.yaml", mine / "my_seat.yaml")
    (mine / "exp.yaml").write_text(
        "extends: harsha9_rms_w1\nname: my_seat_rms\nmodel: {name: my_seat.yaml}\n"
        "optimizer: {population: 6, max_generations: 3, polish: {budget: 0}, decompose: {enabled: false},\n"
        "            seeds: [0]}\n"
        "objective: {grid: {df: 0.02}}\n")
    monkeypatch.chdir(tmp_path)  # neither the repository nor the experiment's folder
    assert main(["run", "project/exp.yaml", "--workers", "1", "--out", "runs"]) == 0
    (run,) = (tmp_path / "runs" / "my_seat_rms").iterdir()
    r = RunResult.load(run)
    assert r.experiment.model.source == (mine / "my_seat.yaml").resolve()
    (tmp_path / "designs").mkdir()
    assert main(["export", str(run), "--out", "designs/best.yaml"]) == 0
    text = (tmp_path / "designs" / "best.yaml").read_text()
    raw = yaml.safe_load(text)
    assert raw["model"] == "../project/my_seat.yaml"
    assert raw["source"]["run"] == f"../runs/my_seat_rms/{run.name}"
    assert str(tmp_path) not in text  # nothing of this machine's folders
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    d = load_design("../designs/best.yaml")
    assert d.parameters == r.X and Path(d.model) == (mine / "my_seat.yaml").resolve()
    assert main(["curves", "../designs/best.yaml", "--out", "c.csv"]) == 0
    table, items = compare(["../designs/best.yaml"])  # the design finds its run again
    assert items[0].experiment is not None and table["objective"].iloc[0] == pytest.approx(r.F, rel=1e-12)


# --------------------------------------------------------------------------- the override rule

def test_w1_alone_on_the_command_line_sets_w2_and_names_the_run(tmp_path, capsys):
    """Issue 21 #6: ``--set objective.w1=0.3`` alone is a valid experiment (w2 = 0.7, as a
    sweep of w1 sets it) in validate and run, and the run is filed and titled under what
    was overridden, not as the unmodified experiment."""
    name = "harsha9_rms_w0.5__objective.w1_0.3"
    assert main(["validate", "harsha9_rms_w0.5", "--set", "objective.w1=0.3",
                 "--set", f"output={tmp_path}"]) == 0
    out = capsys.readouterr().out
    assert "overrides  objective.w1=0.3, objective.w2=0.7" in out and f"{tmp_path}/{name}/" in out
    assert "y = 0.3*RMS(sth_x, 1–2 Hz) + 0.7*RMS(sth, 4–8 Hz)" in out
    assert main(["run", "harsha9_rms_w0.5", "--seeds", "1", "--workers", "1", "--set", "objective.w1=0.3",
                 "--set", "optimizer.population=6", "--set", "optimizer.max_generations=3",
                 "--set", "optimizer.polish.budget=0", "--set", "optimizer.decompose.enabled=false",
                 "--set", f"output={tmp_path}"]) == 0
    (run,) = tmp_path.glob(f"{name}__*/*")
    r = RunResult.load(run)
    assert [t.weight for t in r.experiment.terms.values()] == [0.3, 0.7]
    assert r.info["overrides"]["objective.w2"] == 0.7 and r.name == run.parent.name
    fig = r.plot()
    try:
        assert fig._suptitle.get_text().startswith(f"{r.name}: y = 0.3*RMS")
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)
    capsys.readouterr()
    rc = main(["validate", "harsha9_rms_w0.5", "--set", "objective.w1=1.5"])
    line = assert_error_line(rc, capsys.readouterr().err)
    assert "harsha9_rms_w0.5.yaml: --set objective.w1: Input should be less than or equal to 1" in line
    assert ".yaml:" not in line.split("--set")[0].split("harsha9_rms_w0.5.yaml")[1]  # no line number


# --------------------------------------------------------------------------- bands only where defined

def test_no_band_is_shaded_for_an_experiment_that_defines_none(tmp_path):
    """Issue 21 #4: a comfort run (terms on their own frequencies) and a comfort figure
    shade nothing; a paper-form run shades exactly its two terms' bands."""
    import matplotlib.pyplot as plt

    from seatopt.comfort.figures import transmissibility_figure

    def spans(fig) -> list[tuple[float, float]]:
        return sorted((round(p.get_x(), 6), round(p.get_x() + p.get_width(), 6))
                      for ax in fig.axes for p in ax.patches)

    comfort = run_experiment("harsha9_comfort_roadC", seeds=[0], out=tmp_path, progress=None,
                             overrides={"optimizer.population": 6, "optimizer.max_generations": 2})
    fig = comfort.plot()
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None] + fig.legends
    assert legends  # the curves are labelled somewhere: the check below reads real legends
    assert spans(fig) == [] and not any("band" in t.get_text() for leg in legends
                                        for t in leg.get_texts())
    plt.close(fig)
    model = seatopt.load_model("harsha9")
    transmissibility_figure(tmp_path / "t.png", [("nominal", model, model.params())])
    assert (tmp_path / "t.png").stat().st_size > 10_000
    paper = run_experiment("harsha9_rms_w0.5", seeds=[0], out=tmp_path, progress=None, overrides=TINY)
    fig = paper.plot()
    assert spans(fig) == [(1.0, 2.0), (4.0, 8.0)]
    plt.close(fig)


def test_an_outputs_unit_is_its_response_over_its_input():
    """One lookup for every output's unit (curves, responses, terms): a displacement over
    a displacement is 1, an angle over a displacement rad/m; a static term's is the
    output's own (rad); a comfort aggregate's is its own (m/s^2)."""
    m = seatopt.load_model("headrest10").with_outputs({"twist": {"response": {"theta": 1}, "input": "xb"}})
    assert [m.output_unit(o) for o in ("sth", "sth_x", "twist")] == ["1", "1", "rad/m"]
    assert m.output_unit("twist", static=True) == "rad" and m.output_unit("sth", static=True) == "m"
    fr = m.frequency_response([1.0, 2.0], outputs=["twist", "sth"])
    assert fr.units == {"freq_hz": "Hz", "twist": "rad/m", "sth": "1"}
    assert fr.to_pandas().attrs["units"]["twist"] == "rad/m"
    exp = load_experiment("harsha9_comfort_roadC")
    assert exp.units()["head_a_w"] == "m/s^2" and exp.units()["seat_seat"] == "1"
    assert exp.objective_unit == "m/s^2" and load_experiment("harsha9_rms_w0.5").objective_unit == "1"
