"""Sweeps from YAML: the schema, the points, the executors (a real Dask LocalCluster
included), resume, progress, and ``seatopt collect``."""

from __future__ import annotations

import dataclasses
import json
import os
import pickle
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
import yaml
from helpers import ROOT, seatopt_exe

from seatopt.cli import main
from seatopt.errors import ConfigError
from seatopt.io import provenance
from seatopt.run.executors import DaskExecutor, ProcessExecutor, SerialExecutor, make_executor
from seatopt.run.progress import Progress
from seatopt.run.runner import Job, Unit, finished_seeds, run_jobs, run_unit, split_seeds
from seatopt.studies.sweep import collect, expand, load_sweep, point_name, run_sweep
from seatopt.studies.sweep_spec import Range

EXPERIMENTS = ROOT / "configs" / "experiments"
# A budget small enough for tests; the grid is coarser than the study's, which only makes
# each evaluation cheaper.
SMALL = ("set:\n  optimizer.population: 8\n  optimizer.max_generations: 6\n"
         "  optimizer.polish.budget: 0\n  optimizer.decompose.enabled: false\n  objective.grid.df: 0.02\n")


def write_sweep(folder: Path, body: str, name: str = "small") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / f"{name}.yaml"
    p.write_text(f"name: {name}\n{body}")
    return p


def small_sweep(folder: Path, extra: str = "") -> Path:
    return write_sweep(folder, f"experiments: [{EXPERIMENTS}/harsha9_rms_w0.5.yaml, "
                               f"{EXPERIMENTS}/headrest10_rms_w0.5.yaml]\n"
                               "axes:\n  objective.w1: [0.2, 0.7]\n"
                               f"seeds: [0, 1]\noutput: {folder / 'out'}\n{SMALL}{extra}")


# ---------------------------------------------------------------------------- the schema

def test_range_values_are_counted_in_whole_steps_and_rounded():
    r = Range.model_validate({"from": 0, "to": 1, "step": 0.1})
    assert r.values() == [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
    assert 0.3 in r.values() and 0.1 * 3 != 0.3  # no 0.30000000000000004
    assert Range.model_validate({"from": 50, "to": 150, "step": 25}).values() == [50, 75, 100, 125, 150]
    assert all(isinstance(v, int) for v in Range.model_validate({"from": 1, "to": 3, "step": 1}).values())
    assert Range.model_validate({"from": 0.5, "to": 0.5, "step": 0.1}).values() == [0.5]


@pytest.mark.parametrize("axes, message, field", [
    ("{objective.w1: {from: 0, to: 1.05, step: 0.1}}", "not a whole number of steps", "axes.objective.w1"),
    ("{objective.w1: {from: 1, to: 0, step: 0.1}}", "must not be below", "axes.objective.w1"),
    ("{objective.w1: {from: 0, to: 1, step: 0}}", "greater than 0", "axes.objective.w1.step"),
    ("{objective.w1: {from: 0, to: 1}}", "required key is missing", "axes.objective.w1.step"),
    ("{objective.w1: []}", "at least one value", "axes.objective.w1"),
    ("{objective.w1: 0.5}", "a list of values or {from, to, step}", "axes.objective.w1"),
    ("{name: [a, b]}", "cannot be swept", "axes.name"),
    ("{optimizer.seeds: [[1], [2]]}", "cannot be swept", "axes.optimizer.seeds"),
    ("{'objective..w1': [1]}", "not a dotted field path", "axes.objective..w1"),
])
def test_bad_axes_are_located(tmp_path, axes, message, field):
    f = write_sweep(tmp_path, f"experiments: [harsha9_rms_w0.5]\naxes: {axes}\n")
    with pytest.raises(ConfigError) as exc:
        load_sweep(f)
    assert message in exc.value.message
    assert exc.value.field == field and exc.value.file == str(f) and exc.value.line == 3


def test_unknown_keys_and_zip_lengths(tmp_path):
    f = write_sweep(tmp_path, "experiments: [harsha9_rms_w0.5]\naxes: {objective.w1: [0.1]}\ncolour: red\n")
    with pytest.raises(ConfigError, match="unknown key.*allowed here: axes") as exc:
        load_sweep(f)
    assert (exc.value.field, exc.value.line) == ("colour", 4)
    f = write_sweep(tmp_path, "experiments: [harsha9_rms_w0.5]\nmode: zip\naxes:\n"
                              "  objective.w1: [0.1, 0.2]\n  optimizer.population: [10, 20, 30]\n")
    with pytest.raises(ConfigError, match="one length") as exc:
        load_sweep(f)
    assert (exc.value.field, exc.value.line) == ("axes.optimizer.population", 6)


def test_a_bad_sweep_file_on_the_command_line_is_one_line_and_status_2(tmp_path, capsys):
    f = write_sweep(tmp_path, "experiments: [harsha9_rms_w0.5]\n"
                              "axes: {objective.w1: {from: 0, to: 1, step: 0.3}}\n")
    assert main(["sweep", str(f), "--workers", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert err.startswith(f"seatopt: error: {f}:3: axes.objective.w1: range: to - from = 1 is not a whole")
    f = write_sweep(tmp_path, "experiments: [no_such_experiment]\naxes: {objective.w1: [0.1]}\n")
    assert main(["sweep", str(f), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert f"{f}:2: experiments.0: unknown experiment name 'no_such_experiment'" in err


def test_sweep_extends_a_base_sweep(tmp_path):
    base = write_sweep(tmp_path, "experiments: [harsha9_rms_w0.5]\naxes: {objective.w1: [0.1, 0.9]}\n"
                                 "set: {optimizer.population: 10}\n", name="base")
    f = write_sweep(tmp_path, f"extends: {base.name}\naxes: {{optimizer.max_generations: [5, 6]}}\n"
                              "set: {optimizer.stall_generations: 3}\n")
    sweep, _, lines = load_sweep(f)
    assert list(sweep.axes) == ["objective.w1", "optimizer.max_generations"]
    assert sweep.set == {"optimizer.population": 10, "optimizer.stall_generations": 3}
    assert lines[("axes", "objective.w1")][0] == str(base)


# ---------------------------------------------------------------------------- the points

def points_of(tmp_path, body: str, overrides=None):
    sweep, file, lines = load_sweep(write_sweep(tmp_path, body))
    return sweep, expand(sweep, file, lines, overrides=overrides, out=tmp_path / "out")


def test_sweeping_w1_alone_sets_w2_and_names_say_which_point(tmp_path):
    _, pts = points_of(tmp_path, "experiments: [harsha9_rms_w0.5, headrest10_rms_w0.5]\n"
                                 "axes: {objective.w1: {from: 0, to: 1, step: 0.1}}\n")
    assert len(pts) == 22
    for p in pts:
        assert p.values["objective.w2"] == float(f"{1 - p.values['objective.w1']:.12g}")
        assert p.overrides["objective.w2"] + p.overrides["objective.w1"] == 1.0
    names = [p.name for p in pts]
    assert len(set(names)) == 22
    assert "harsha9_rms_w0.5__objective.w1_0.3" in names and "headrest10_rms_w0.5__objective.w1_1" in names
    # w2 follows only when it is neither an axis nor set
    _, pts = points_of(tmp_path, "experiments: [harsha9_rms_w0.5]\naxes: {objective.w1: [0.3]}\n"
                                 "set: {objective.w2: 0.7}\n")
    assert pts[0].values == {"objective.w1": 0.3}
    _, pts = points_of(tmp_path, "experiments: [harsha9_rms_w0.5]\nmode: zip\n"
                                 "axes: {objective.w2: [0.25, 0.5], objective.w1: [0.75, 0.5]}\n")
    assert [p.values for p in pts] == [{"objective.w2": 0.25, "objective.w1": 0.75},
                                       {"objective.w2": 0.5, "objective.w1": 0.5}]


def test_product_and_zip(tmp_path):
    body = "experiments: [harsha9_rms_w0.5]\naxes:\n  objective.w1: [0.1, 0.5, 0.9]\n" \
           "  optimizer.population: [20, 40, 60]\n"
    _, pts = points_of(tmp_path, body)
    assert len(pts) == 9
    _, pts = points_of(tmp_path, body + "mode: zip\n")
    assert [(p.values["objective.w1"], p.values["optimizer.population"]) for p in pts] == \
        [(0.1, 20), (0.5, 40), (0.9, 60)]


def test_point_names_are_safe_folder_names():
    assert point_name("e", {"model.name": "../x/y.yaml"}) == "e__model.name_.._x_y.yaml"
    assert point_name("e", {"variables.k1v": {"scale": [0.1, 10]}}) == "e__variables.k1v_scale-0.1-10"
    long = point_name("e", {f"model.parameters.m{i}": 12345.678 for i in range(30)})
    assert len(long) <= 150 and "/" not in long


def test_other_fields_resolve_at_every_point(tmp_path):
    """Axes over bounds' scale, bands, the model variant, a model parameter (occupant
    mass) and optimizer settings: every point resolves to what it says."""
    body = ("experiments: [harsha9_rms_w0.5]\nmode: zip\naxes:\n"
            "  variables.k1v: [{scale: [0.5, 2]}, {scale: [0.1, 10]}]\n"
            "  objective.bands.vertical.fmax: [8, 10]\n"
            "  model.name: [harsha9, harsha9_vertical_links]\n"
            "  model.parameters.m4: [20, 30.5]\n"
            "  optimizer.population: [20, 40]\n")
    sweep, file, lines = load_sweep(write_sweep(tmp_path, body))
    pts = expand(sweep, file, lines, out=tmp_path / "out")
    exps = [Job(str(p.base_file), p.overrides).resolve() for p in pts]
    for p, e in zip(pts, exps, strict=True):
        nominal = e.model.nominal[e.model.param_index["k1v"]]
        scale = p.values["variables.k1v"]["scale"]
        i = e.names.index("k1v")
        assert (e.lower[i], e.upper[i]) == (np.ceil(scale[0] * nominal), np.floor(scale[1] * nominal))
        assert e.terms["rms_sth"].band == (4.0, p.values["objective.bands.vertical.fmax"])
        assert e.model.name == p.values["model.name"]
        assert e.base[e.model.param_index["m4"]] == p.values["model.parameters.m4"]
        assert e.config.optimizer.population == p.values["optimizer.population"]
        assert e.run_dir.parent.name == p.name
    assert exps[0].hash != exps[1].hash


def test_a_bad_value_at_a_point_is_reported_against_the_sweep_file(tmp_path):
    f = write_sweep(tmp_path, "experiments: [harsha9_rms_w0.5]\naxes:\n  objective.w1: [0.5, 1.5]\n")
    with pytest.raises(ConfigError) as exc:
        run_sweep(f, progress=None)
    e = exc.value
    assert (e.file, e.line, e.field) == (str(f), 4, "axes.objective.w1")
    assert "at the point objective.w1=1.5" in e.message
    assert not (tmp_path / "runs").exists()  # nothing started
    with pytest.raises(ConfigError, match="this field is an axis") as exc:
        run_sweep(f, overrides={"objective.w1": 0.3}, progress=None)
    with pytest.raises(ConfigError, match="greater than or equal to 2") as exc:
        run_sweep(f, overrides={"optimizer.population": 1}, progress=None)
    assert exc.value.field == "--set optimizer.population"


# ---------------------------------------------------------------------------- executors

def _square(x: int, *, report) -> int:
    report({"key": x, "done": x})
    return x * x


def _fail(x: int, *, report) -> int:
    raise ValueError(f"task {x} failed")


@pytest.mark.parametrize("make", [SerialExecutor, lambda: ProcessExecutor(2)])
def test_local_executors_run_tasks_and_relay_events(make):
    ex = make()
    events: list[dict] = []
    out = dict(ex.run([(_square, (i,)) for i in range(5)], events.append))
    assert out == {i: i * i for i in range(5)}
    assert sorted(e["key"] for e in events) == list(range(5))
    with pytest.raises(ValueError, match="failed"):
        list(ex.run([(_fail, (1,))], events.append))


def test_make_executor_and_an_unreachable_scheduler():
    assert isinstance(make_executor(1), SerialExecutor)
    assert isinstance(make_executor(3), ProcessExecutor) and make_executor(3).workers == 3
    with pytest.raises(ConfigError, match="workers must be >= 1"):
        make_executor(0)
    t0 = time.monotonic()
    with pytest.raises(ConfigError, match="cannot reach the Dask scheduler") as exc:
        DaskExecutor("tcp://127.0.0.1:1", timeout=2)
    assert exc.value.field == "--scheduler" and time.monotonic() - t0 < 30


def test_split_seeds():
    assert split_seeds([0, 1, 2, 3, 4], 2) == [(0, 1, 2), (3, 4)] or \
        split_seeds([0, 1, 2, 3, 4], 2) == [(0, 1), (2, 3, 4)]
    assert split_seeds([0, 1, 2], 10) == [(0,), (1,), (2,)]
    assert split_seeds([7], 1) == [(7,)]


@pytest.fixture(scope="module")
def serial_sweep(tmp_path_factory) -> Path:
    """The reference: the small sweep, serial, in this process."""
    root = tmp_path_factory.mktemp("serial")
    return run_sweep(small_sweep(root), executor=SerialExecutor(), progress=None).folder


def point_optima(folder: Path) -> dict[str, pd.DataFrame]:
    out = {}
    for p in sorted(folder.glob("*/*/optima.parquet")):
        out[p.parent.parent.name] = pd.read_parquet(p).drop(columns="wall_s")
    return out


def assert_same_sweep(a: Path, b: Path) -> None:
    """Number for number: the sweep tables and every point's optima and history."""
    pd.testing.assert_frame_equal(pd.read_parquet(a / "sweep.parquet"), pd.read_parquet(b / "sweep.parquet"),
                                  check_exact=True)
    oa, ob = point_optima(a), point_optima(b)
    assert oa.keys() == ob.keys() and len(oa) == 4
    for k in oa:
        pd.testing.assert_frame_equal(oa[k], ob[k], check_exact=True)
    for h in sorted(a.glob("*/*/history.parquet")):
        pd.testing.assert_frame_equal(pd.read_parquet(h), pd.read_parquet(b / h.relative_to(a)),
                                      check_exact=True)


def test_the_sweep_result_is_what_was_computed(serial_sweep, tmp_path):
    """run_sweep returns its table and the points' runs as computed (not read back)."""
    res = run_sweep(small_sweep(tmp_path), executor=SerialExecutor(), progress=None)
    pd.testing.assert_frame_equal(res.table, pd.read_parquet(serial_sweep / "sweep.parquet"),
                                  check_exact=True)
    assert [r.folder.relative_to(res.folder).as_posix() for r in res.runs] == res.table["run_dir"].tolist()
    assert [p.name for p in res.points] == res.table["point"].tolist()
    assert res.table.attrs["units"]["objective.w1"] == "1" and res.table.attrs["units"]["k1v"] == "N/m"
    assert res.report == (res.folder / "sweep.md").read_text()


def test_the_sweep_outputs(serial_sweep):
    t = pd.read_parquet(serial_sweep / "sweep.parquet")
    assert len(t) == 4
    assert list(t.columns[:4]) == ["objective.w1", "objective.w2", "experiment", "point"]
    assert t["experiment"].tolist() == ["harsha9_rms_w0.5"] * 2 + ["headrest10_rms_w0.5"] * 2
    assert t["objective.w1"].tolist() == [0.2, 0.7, 0.2, 0.7]
    assert t["objective.w2"].tolist() == [0.8, 0.3, 0.8, 0.3]
    for col in ("model", "best", "median", "best_seed", "rms_sth", "max_sth", "rms_sth_x", "max_sth_x",
                "k1v", "k5h", "run_dir"):
        assert col in t.columns, col
    assert t.loc[t.model == "harsha9", "k5h"].isna().all()
    assert t.loc[t.model == "headrest10", "k5h"].notna().all()
    for _, r in t.iterrows():
        optima = pd.read_parquet(serial_sweep / r.run_dir / "optima.parquet")
        assert r.best == optima.objective.min() and r["median"] == optima.objective.median()
        best = optima.loc[optima.objective.idxmin()]
        assert r.best_seed == best.seed and r.k1v == best.k1v and r.rms_sth == best.rms_sth
        # the objective is the weighted sum of the band RMS values of the best seed
        assert r.best == pytest.approx(r["objective.w1"] * r.rms_sth_x + r["objective.w2"] * r.rms_sth,
                                       rel=1e-12)
        run = json.loads((serial_sweep / r.run_dir / "run.json").read_text())
        assert run["config"]["objective"]["terms"]["rms_sth_x"]["weight"] == r["objective.w1"]
        assert run["experiment"] == r.point and run["overrides"]["objective.w1"] == r["objective.w1"]
    schema = pq.read_schema(serial_sweep / "sweep.parquet")
    assert schema.field("k1v").metadata[b"unit"] == b"N/m"
    assert schema.field("objective.w1").metadata[b"unit"] == b"1"
    meta = json.loads(schema.metadata[b"seatopt"])
    assert meta["axes"] == ["objective.w1"] and len(meta["run_ids"]) == 4
    md = (serial_sweep / "sweep.md").read_text()
    assert "## harsha9_rms_w0.5 (harsha9)" in md and "| 0.7 | 0.3 |" in md
    png = (serial_sweep / "sweep.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000


def test_the_figure_and_table_say_which_points_are_not_a_trade_off(tmp_path, monkeypatch):
    # w1 = 0 and 0.5 on harsha9, decomposed: at w1 = 0 the horizontal term has weight 0 and
    # the horizontal variables are idle (held at their nominal values)
    import seatopt.plots

    figures = []
    save = seatopt.plots.save_figure
    monkeypatch.setattr(seatopt.plots, "save_figure", lambda fig, path, **kw: (
        figures.append(fig), save(fig, path, **kw))[1])
    body = (f"experiments: [{EXPERIMENTS}/harsha9_rms_w0.5.yaml]\naxes:\n  objective.w1: [0, 0.5]\n"
            f"seeds: [0, 1]\noutput: {tmp_path / 'out'}\n"
            "set:\n  optimizer.population: 8\n  optimizer.max_generations: 4\n"
            "  optimizer.polish.budget: 0\n  objective.grid.df: 0.02\n")
    res = run_sweep(write_sweep(tmp_path, body, "ends"), executor=SerialExecutor(), progress=None)
    (fig,) = figures
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert len(panels) == 3  # the objective, rms_sth_x, rms_sth
    for ax in panels:
        for line in ax.get_lines():
            if len(line.get_xdata()) > 1:
                assert line.get_linestyle() == "None", "optima of different problems joined by a line"
    # the term panels name the quantity and the unit; the model file's description follows
    desc = yaml.safe_load((ROOT / "configs" / "models" / "harsha9.yaml").read_text())["outputs"]
    ylabel = {ax.get_title().split()[0]: ax.get_ylabel() for ax in panels[1:]}
    assert ylabel["rms_sth_x"] == f"RMS(sth_x, 1–2 Hz) [1]\n{desc['sth_x']['description']}"
    assert ylabel["rms_sth"].startswith("RMS(sth, 4–8 Hz) [1]\n")
    assert panels[0].get_ylabel() == "objective at the optimum (best of 2 seeds) [1]"
    # hollow (not optimised) exactly where the weight is 0: rms_sth_x at w1 = 0
    hollow = {(ax.get_title().split()[0], float(x)) for ax in panels[1:] for line in ax.get_lines()
              if line.get_markerfacecolor() == "none" for x in line.get_xdata()}
    assert hollow == {("rms_sth_x", 0.0)}
    # the table marks the same value and the variables the point held at nominal
    md = res.report
    t = res.table.set_index("objective.w1")

    def _num(v: float) -> str:  # as sweep.md prints a number
        return f"{v:.4g}"

    assert f"| 0 | 1 | {_num(t.loc[0, 'best'])} | {_num(t.loc[0, 'median'])} | " \
           f"{_num(t.loc[0, 'rms_sth_x'])}\\* | {_num(t.loc[0, 'rms_sth'])} |" in md
    assert f"| {_num(t.loc[0.5, 'rms_sth_x'])} | {_num(t.loc[0.5, 'rms_sth'])} |" in md
    idle = json.loads((res.folder / t.loc[0, "run_dir"] / "run.json").read_text())["decomposition"]["idle"]
    assert sorted(idle) == ["c1h", "c2h", "c4h", "k1h", "k2h", "k4h"]
    design = next(ln for ln in md.splitlines() if ln.startswith("| 0 | 1 | ") and "\\*" in ln
                  and ln.count("|") == 15)
    assert design.count("\\*") == 6


def test_process_pool_gives_the_serial_numbers(serial_sweep, tmp_path):
    folder = run_sweep(small_sweep(tmp_path), executor=ProcessExecutor(2), seeds_per_unit=1,
                       progress=None).folder
    assert_same_sweep(folder, serial_sweep)


def test_dask_local_cluster_gives_the_serial_numbers(serial_sweep, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, worker_dashboard_address=None) as cluster:
        ex = DaskExecutor(cluster.scheduler_address)
        try:
            assert ex.workers == 2 and "2 worker(s)" in ex.describe()
            lines: list[str] = []
            folder = run_sweep(small_sweep(tmp_path), executor=ex, progress=lines.append).folder
            assert any("on the Dask scheduler tcp://127.0.0.1:" in m for m in lines)
            assert sum(" seed " in m and ": y = " in m for m in lines) == 8  # relayed from the workers
            # an error in a task comes back as the error
            with pytest.raises(ValueError, match="task 3 failed"):
                list(ex.run([(_fail, (3,))], lambda e: None))
        finally:
            ex.close()
        # `seatopt run --scheduler`: the same numbers as the sweep's point
        sets = ["optimizer.population=8", "optimizer.max_generations=6", "optimizer.polish.budget=0",
                "optimizer.decompose.enabled=false", "objective.grid.df=0.02",
                "objective.w1=0.2", "objective.w2=0.8", f"output={tmp_path / 'run'}"]
        assert main(["run", f"{EXPERIMENTS}/harsha9_rms_w0.5.yaml", "--scheduler", cluster.scheduler_address,
                     "--seeds", "2", *[a for s in sets for a in ("--set", s)]]) == 0
    (run_dir,) = (tmp_path / "run").glob("harsha9_rms_w0.5__*/*")  # named after its overrides
    point = serial_sweep / "harsha9_rms_w0.5__objective.w1_0.2"
    (point_dir,) = point.iterdir()
    a = pd.read_parquet(run_dir / "optima.parquet").drop(columns=["wall_s", "experiment", "run_id"])
    b = pd.read_parquet(point_dir / "optima.parquet").drop(columns=["wall_s", "experiment", "run_id"])
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert_same_sweep(folder, serial_sweep)


def test_a_unit_carries_its_resolved_experiment_and_a_worker_of_other_code_refuses(tmp_path):
    """A worker receives the resolved experiment itself (frozen, pickled by the pool), never
    a path to read again; one whose code identity differs from the parent's refuses."""
    exp = Job("harsha9_rms_w0.5", {"output": str(tmp_path), "optimizer.max_generations": 2}, (0,)).resolve()
    with pytest.raises(dataclasses.FrozenInstanceError):
        exp.config = exp.config  # frozen: a variant is a new object (with_seeds, with_grid)
    back = pickle.loads(pickle.dumps(Unit(exp, exp.run_dir.absolute(), provenance.code_identity(), 0)))
    assert back.exp.hash == exp.hash and back.exp.names == exp.names
    np.testing.assert_array_equal(back.exp.term_freq["rms_sth"], exp.term_freq["rms_sth"])
    other = {**provenance.code_identity(), "source": "0123456789abcdef"}
    with pytest.raises(ConfigError, match="other code than the process.*source differ"):
        run_unit(Unit(exp, exp.run_dir.absolute(), other, 0), lambda e: None)
    assert not exp.run_dir.exists()


# ---------------------------------------------------------------------------- resume

def test_an_interrupted_sweep_resumes_and_a_finished_one_reruns_in_seconds(serial_sweep, tmp_path):
    f = small_sweep(tmp_path)
    folder = tmp_path / "out" / "small"
    # Run for real in a subprocess and kill it (with its workers) once a seed is saved.
    with open(tmp_path / "log.txt", "w") as log:
        proc = subprocess.Popen([seatopt_exe(), "sweep", str(f), "--workers", "2", "--seeds-per-task", "1"],
                                cwd=tmp_path, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        t0 = time.monotonic()
        while not list(folder.glob("*/*/seeds/seed-[0-9][0-9][0-9][0-9].parquet")):
            assert proc.poll() is None, (tmp_path / "log.txt").read_text()
            assert time.monotonic() - t0 < 120
            time.sleep(0.005)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    assert not (folder / "sweep.parquet").exists()
    done = sorted(folder.glob("*/*/seeds/seed-[0-9][0-9][0-9][0-9].parquet"))
    stamps = {p: p.stat().st_mtime_ns for p in done}
    assert 1 <= len(done) <= 8

    lines: list[str] = []
    run_sweep(f, executor=ProcessExecutor(2), progress=lines.append)
    assert f"and {len(done)} finished seed(s); {8 - len(done)} seed(s) to run" in lines[0]
    assert {p: p.stat().st_mtime_ns for p in done} == stamps  # reused, not recomputed
    log = (tmp_path / "log.txt").read_text()
    assert "running 8 seed(s) of 4 point(s) in 8 unit(s) on 2 process(es)" in log and "\r" not in log
    assert sum(": y = " in m for m in lines) == 8 - len(done)
    assert_same_sweep(folder, serial_sweep)

    # finished: nothing runs, nothing is rewritten but the sweep's own tables
    before = {p: p.stat().st_mtime_ns for p in folder.glob("*/*/*") if p.is_file()}
    t0 = time.monotonic()
    proc = subprocess.run([seatopt_exe(), "sweep", str(f)], cwd=tmp_path, capture_output=True, text=True,
                          timeout=120)
    wall = time.monotonic() - t0
    assert proc.returncode == 0, proc.stderr
    assert "reused 4 complete point(s) and 8 finished seed(s); 0 seed(s) to run" in proc.stdout
    assert "running" not in proc.stdout
    assert "\r" not in proc.stdout + proc.stderr  # not a terminal: plain lines, no live bar
    assert {p: p.stat().st_mtime_ns for p in folder.glob("*/*/*") if p.is_file()} == before
    assert wall < 30, f"a finished sweep took {wall:.1f} s"
    assert_same_sweep(folder, serial_sweep)


def test_more_seeds_later_reuse_the_first_ones(serial_sweep, tmp_path):
    f = small_sweep(tmp_path)
    first = run_sweep(f, seeds=[0], executor=SerialExecutor(), progress=None).folder
    stamps = {p: p.stat().st_mtime_ns for p in first.glob("*/*/seeds/*")}
    lines: list[str] = []
    run_sweep(f, seeds=[0, 1], executor=SerialExecutor(), progress=lines.append)
    assert "reused 0 complete point(s) and 4 finished seed(s); 4 seed(s) to run" in lines[0]
    assert all(p.stat().st_mtime_ns == s for p, s in stamps.items())
    assert_same_sweep(first, serial_sweep)


# ---------------------------------------------------------------------------- progress

def test_progress_is_reported_per_generation(tmp_path):
    job = Job("harsha9_rms_w0.5", {"output": str(tmp_path), "optimizer.population": 8,
                                   "optimizer.max_generations": 12, "objective.grid.df": 0.02,
                                   "optimizer.polish.budget": 0, "optimizer.decompose.enabled": False},
              (0, 1))
    exp = job.resolve()
    events: list[dict] = []
    import seatopt.run.runner as runner

    old, runner.REPORT_EVERY_S = runner.REPORT_EVERY_S, 0.0
    try:
        got = run_unit(Unit(exp, exp.run_dir.absolute(), provenance.code_identity(), 7), events.append)
        assert sorted(got.rows) == sorted(got.histories) == [0, 1] and got.counts.designs > 0
    finally:
        runner.REPORT_EVERY_S = old
    done = [e["done"] for e in events if "done" in e]
    assert len(done) >= 12 and done == sorted(done) and done[-1] == 2 * 12
    assert all(e["key"] == 7 for e in events)
    assert sum("msg" in e for e in events) == 2 and sorted(finished_seeds(exp)) == [0, 1]


def test_progress_lines_live_and_plain(capsys):
    lines: list[str] = []
    p = Progress(100, emit=lines.append, live=False, interval=0.0, desc="2 point(s)")
    p.update("a", 2, "points 0/2")  # 2%: compiling may dominate, no extrapolated time left
    assert lines.pop(0).endswith("elapsed, time left not yet known, points 0/2")
    p.update("a", 30, "points 0/2")
    p.update("a", 20)  # never goes back
    p.message("  a seed 0: y = 1")
    p.close()
    assert lines[0].startswith("2 point(s):  30% of 100 seed-generations") and "left, points 0/2" in lines[0]
    assert lines[-1] == "  a seed 0: y = 1" and p.n == 30
    p = Progress(100, emit=print, live=True, desc="GA")
    p.update("a", 50)
    p.message("hello")
    p.close()
    out = capsys.readouterr()
    assert "hello" in out.out and "GA:" in out.err and "/100 seed-generations" in out.err


# ---------------------------------------------------------------------------- collect

def test_collect_gathers_a_sweep_and_hand_made_runs(serial_sweep, tmp_path, capsys):
    t = collect([serial_sweep])
    assert len(t) == 4  # the overridden fields first: the axes and the sweep's set
    assert set(t.columns[:7]) == {"objective.w1", "objective.w2", "objective.grid.df",
                                  "optimizer.population", "optimizer.max_generations",
                                  "optimizer.polish.budget", "optimizer.decompose.enabled"}
    s = pd.read_parquet(serial_sweep / "sweep.parquet")
    assert sorted(t["best"]) == sorted(s["best"])
    # a hand-made loop: one experiment, --set, all in one folder
    runs = tmp_path / "loop"
    for w1 in (0.25, 0.75):
        assert main(["run", "harsha9_rms_w0.5", "--workers", "1", "--seeds", "1",
                     "--set", f"objective.w1={w1}", "--set", f"objective.w2={1 - w1}",
                     "--set", "optimizer.population=8", "--set", "optimizer.max_generations=4",
                     "--set", f"output={runs}"]) == 0
    out = tmp_path / "c.parquet"
    assert main(["collect", str(runs), "--out", str(out)]) == 0
    c = pd.read_parquet(out)
    assert sorted(c["objective.w1"]) == [0.25, 0.75] and set(c["optimizer.population"]) == {8}
    # each run is named after its overrides, so that the two are told apart by name too
    assert c["experiment"].str.startswith("harsha9_rms_w0.5__objective.w1_").all()
    assert c["experiment"].nunique() == c["run_dir"].nunique() == 2
    assert main(["collect", str(tmp_path / "nothing-here"), "--out", str(out)]) == 2
    assert "no such folder" in capsys.readouterr().err


def test_collect_finds_overrides_of_runs_without_a_record(tmp_path):
    """Runs made before run.json recorded overrides: compared with their config file."""
    (exp,) = run_jobs([Job("harsha9_rms_w0.5", {"output": str(tmp_path), "optimizer.population": 8,
                                                "optimizer.max_generations": 3}, (0,))], progress=None)
    rj = json.loads((exp.folder / "run.json").read_text())
    del rj["overrides"]
    (exp.folder / "run.json").write_text(json.dumps(rj))
    t = collect([tmp_path])
    assert t.loc[0, "optimizer.population"] == 8 and t.loc[0, "optimizer.max_generations"] == 3
    assert "output" not in t.columns and "name" not in t.columns


# ---------------------------------------------------------------------------- why w1 hardly matters

@pytest.mark.parametrize("name", ["harsha9_rms_w0.5", "headrest10_rms_w0.5"])
def test_vertical_and_horizontal_metrics_depend_on_disjoint_seat_variables(name):
    """What the README's reading of the w1/w2 sweep rests on: STH depends on the seat's
    vertical variables (*v) alone and STH_x on the horizontal ones (*h) alone, so
    w1 * f_h(x_h) + w2 * f_v(x_v) has the same minimiser for every 0 < w1 < 1."""
    from seatopt.design.experiment import load_experiment
    from seatopt.design.problem import Problem

    exp = load_experiment(name)
    prob = Problem(exp)
    rng = np.random.default_rng(0)

    def designs() -> np.ndarray:
        return np.round(np.exp(rng.uniform(np.log(exp.lower), np.log(exp.upper), (40, len(exp.names)))))

    h = [i for i, n in enumerate(exp.names) if n.endswith("h")]
    v = [i for i, n in enumerate(exp.names) if n.endswith("v")]
    assert sorted(h + v) == list(range(len(exp.names)))
    X = designs()
    base = prob.metrics(X)
    for moved, same, changed in ((h, "sth", "sth_x"), (v, "sth_x", "sth")):
        Y = X.copy()
        Y[:, moved] = designs()[:, moved]
        m = prob.metrics(Y)
        for agg in ("rms", "max"):
            np.testing.assert_allclose(m[f"{agg}_{same}"], base[f"{agg}_{same}"], rtol=1e-12, atol=0)
            assert np.all(np.abs(m[f"{agg}_{changed}"] / base[f"{agg}_{changed}"] - 1) > 1e-6)


def test_a_wildcard_sweeps_the_bounds_scale_of_every_variable(tmp_path):
    sweep, file, lines = load_sweep(write_sweep(tmp_path, "experiments: [headrest10_rms_w0.5]\n"
                                                          "axes:\n  variables.*: [{scale: [0.5, 2]}]\n"))
    (p,) = expand(sweep, file, lines, out=tmp_path / "out")
    assert p.name == "headrest10_rms_w0.5__variables.all_scale-0.5-2"
    e = Job(str(p.base_file), p.overrides).resolve()
    nominal = e.base[[e.model.param_index[n] for n in e.names]]
    assert len(e.names) == 16
    np.testing.assert_array_equal(e.lower, np.ceil(0.5 * nominal))
    np.testing.assert_array_equal(e.upper, np.floor(2 * nominal))
    f = write_sweep(tmp_path, "experiments: [harsha9_rms_w0.5]\naxes:\n  variables.*: [{scale: [2, 1]}]\n")
    with pytest.raises(ConfigError, match="at the point variables.*=.*must be below") as exc:
        run_sweep(f, progress=None)
    assert (exc.value.field, exc.value.line) == ("axes.variables.*", 4)
    f = write_sweep(tmp_path, "experiments: [harsha9_rms_w0.5]\naxes:\n  model.parameters.*.x: [1]\n")
    with pytest.raises(ConfigError, match="matches no field") as exc:
        load_sweep(f) and run_sweep(f, progress=None)
    assert exc.value.field == "axes.model.parameters.*.x"


def test_points_that_would_share_a_folder_are_refused(tmp_path):
    f = write_sweep(tmp_path, "experiments: [harsha9_rms_w0.5]\naxes:\n  model.name: [a/b, a_b]\n")
    with pytest.raises(ConfigError, match="two points get the folder name") as exc:
        run_sweep(f, progress=None)
    assert exc.value.field == "axes" and exc.value.line == 3
    f = write_sweep(tmp_path, f"experiments: [harsha9_rms_w0.5, {EXPERIMENTS}/harsha9_rms_w0.5.yaml]\n"
                              "axes: {objective.w1: [0.1]}\n")
    with pytest.raises(ConfigError, match="two points get the folder name"):
        run_sweep(f, progress=None)
