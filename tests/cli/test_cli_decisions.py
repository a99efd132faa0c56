"""What a design decision needs, from the command line: the run summary's bounds and flat
optima, ``seatopt sensitivity``, ``seatopt export --pick/--index`` on a Pareto front,
``seatopt comfort``'s a_v and A(8), ``seatopt report`` on both kinds of run folder.

Every number is checked against a computation written here (bounds from their definition,
the Monte Carlo's broken share by a direct count, the picked row by pandas, a_v and A(8)
by their formulas with the factors typed in from the standard and the directive)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import ROOT, assert_error_line

from seatopt.cli import main
from seatopt.design.export import load_design
from seatopt.design.problem import Problem
from seatopt.run.result import RunResult
from seatopt.studies.pareto import ParetoResult

SMALL_RUN = ["--set", "optimizer.population=20", "--set", "optimizer.max_generations=12"]
SMALL_FRONT = ["--set", "optimizer.population=20", "--set", "optimizer.max_generations=8"]


def _one_folder(root: Path, name: str) -> Path:
    (folder,) = [p for p in (root / name).iterdir() if p.is_dir()]
    return folder


@pytest.fixture(scope="module")
def comfort_run(tmp_path_factory):
    """A reduced harsha9_comfort_roadC run (2 seeds) through `seatopt run`, and its summary."""
    import contextlib
    import io

    out = tmp_path_factory.mktemp("decisions")
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["run", "harsha9_comfort_roadC", "--seeds", "2", "--workers", "1",
                     "--out", str(out / "runs"), *SMALL_RUN]) == 0
    name = "harsha9_comfort_roadC__optimizer.max_generations_12__optimizer.population_20"
    return _one_folder(out / "runs", name), buf.getvalue(), out


@pytest.fixture(scope="module")
def front(tmp_path_factory):
    """A reduced harsha9_pareto_rms front (1 seed) through `seatopt pareto`."""
    import contextlib
    import io

    out = tmp_path_factory.mktemp("front")
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["pareto", "harsha9_pareto_rms", "--seeds", "1", "--out", str(out / "runs"),
                     *SMALL_FRONT]) == 0
    name = "harsha9_pareto_rms__optimizer.max_generations_8__optimizer.population_20"
    return _one_folder(out / "runs", name), out


# --------------------------------------------------------------------------- bounds, flat optima

def test_optima_flag_bounds_and_the_summary_names_them(comfort_run):
    folder, printed, _ = comfort_run
    optima = pd.read_parquet(folder / "optima.parquet")
    r = RunResult.load(folder)
    exp = r.experiment
    for j, n in enumerate(exp.names):
        lo, hi, x = exp.lower[j], exp.upper[j], optima[n].to_numpy(float)
        tol = 1e-3 * math.log(hi / lo)  # 0.1% of the log span (docs/guide/run-folders.md)
        want = np.where((x == lo) | (np.abs(np.log(x / lo)) <= tol), "lower",
                        np.where((x == hi) | (np.abs(np.log(hi / x)) <= tol), "upper", ""))
        assert optima[f"{n}_at_bound"].tolist() == want.tolist(), n
    # the summary prints the diagnostics of RunResult, which names every active bound
    for line in r.diagnostics.lines():
        assert f"  {line}" in printed
    best = optima.iloc[int(np.flatnonzero(optima["seed"] == r.diagnostics.best_seed)[0])]
    named = {n for n in exp.names if best[f"{n}_at_bound"]}
    assert set(r.diagnostics.active_bounds) == named
    assert "active constraints:" in printed and "travel" in printed


# --------------------------------------------------------------------------- sensitivity

def test_sensitivity_of_a_run_reproducible_and_broken_share_counted(comfort_run, capsys):
    folder, _, tmp = comfort_run
    a, b, c = (tmp / f"sens_{k}" for k in "abc")
    for out, seed in ((a, 3), (b, 3), (c, 4)):
        assert main(["sensitivity", str(folder), "--samples", "400", "--seed", str(seed),
                     "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "step h = 0.001" in text and "tolerance ±10%" in text and "broken in" in text
    fa, fb, fc = (pd.read_parquet(p / "sensitivity.parquet") for p in (a, b, c))
    pd.testing.assert_frame_equal(fa, fb, check_exact=True)  # same seed: the same numbers
    assert not fa[fa["table"] == "tolerance"]["mean"].equals(fc[fc["table"] == "tolerance"]["mean"])
    assert (a / "tornado.png").stat().st_size > 10_000
    # the broken share against a direct count: the samples drawn here, the constraint here
    r = RunResult.load(folder)
    exp = r.experiment
    x = r.best[exp.names].to_numpy(float)
    u = np.random.default_rng(3).uniform(-1.0, 1.0, size=(400, x.size))
    travel = Problem(exp).values(x * (1 + 0.1 * u), ["travel"])["travel"]
    tol = fa[fa["table"] == "tolerance"].set_index("quantity")
    assert tol.loc["travel", "share_broken"] == np.mean(travel > 0.002)
    assert tol.loc["travel", "p50"] == pytest.approx(np.percentile(travel, 50), rel=1e-12)
    # the elasticity of travel to k2v against a central difference written here
    e = fa[(fa["table"] == "elasticity") & (fa["quantity"] == "travel")].set_index("variable")
    j = exp.names.index("k2v")
    xm, xp = x.copy(), x.copy()
    xm[j] *= math.exp(-1e-3)
    xp[j] *= math.exp(1e-3)
    t = Problem(exp).values(np.vstack([x, xm, xp]), ["travel"])["travel"]
    assert e.loc["k2v", "elasticity"] == pytest.approx((t[2] - t[1]) / (2e-3 * t[0]), rel=1e-9)


def test_sensitivity_of_a_design_file_and_the_report_shows_it(comfort_run, capsys):
    folder, _, tmp = comfort_run
    design = tmp / "best.yaml"
    assert main(["export", str(folder), "--out", str(design)]) == 0
    assert main(["sensitivity", "--design", str(design), "--experiment", "harsha9_comfort_roadC",
                 "--samples", "50", "--out", str(tmp / "sens_design")]) == 0
    assert "sensitivity of" in capsys.readouterr().out
    # into the run folder (the default), then the report reads it
    assert main(["sensitivity", str(folder), "--samples", "100"]) == 0
    assert (folder / "sensitivity.parquet").is_file()
    out = tmp / "report.html"
    assert main(["report", str(folder), "--out", str(out)]) == 0
    assert "with sensitivity" in capsys.readouterr().out
    page = out.read_text(encoding="utf-8")
    assert "Tolerance ±10% (uniform, 100 samples, seed 0)" in page and "e(objective)" in page


@pytest.mark.parametrize("args, words", [
    (["--tolerance", "1.5"], ["--tolerance", "0 < t < 1"]),
    (["--samples", "0"], ["--samples"]),
    (["--samples", "5000000"], ["SEATOPT_MAX_SAMPLES"]),
    (["--run-seed", "9"], ["--run-seed", "no seed 9"]),
    (["--experiment", "harsha9_comfort_roadC"], ["--experiment goes with --design"]),
])
def test_sensitivity_bad_input_one_line_nothing_written(comfort_run, capsys, args, words):
    folder, _, tmp = comfort_run
    out = tmp / "never"
    rc = main(["sensitivity", str(folder), "--out", str(out), *args])
    assert_error_line(rc, capsys.readouterr().err, *words)
    assert not out.exists()


def test_sensitivity_needs_one_target_and_a_writable_folder(comfort_run, capsys, tmp_path):
    folder, _, _ = comfort_run
    assert_error_line(main(["sensitivity"]), capsys.readouterr().err, "RUN/--design")
    blocker = tmp_path / "file"
    blocker.write_text("x")
    rc = main(["sensitivity", str(folder), "--out", str(blocker / "sub")])
    assert_error_line(rc, capsys.readouterr().err, "is not a folder")
    assert not (blocker.parent / "sub").exists()


# --------------------------------------------------------------------------- picking

def test_export_pick_and_index_on_a_front(front, capsys, tmp_path):
    folder, _ = front
    f = pd.read_parquet(folder / "pareto.parquet")
    bound = float(f["rms_sth"].median())
    ok = f[f["rms_sth"] <= bound]
    want = ok.index[np.argmin(ok["rms_sth_x"].to_numpy())]  # first minimum in the front's order
    out = tmp_path / "pick.yaml"
    assert main(["export", str(folder), "--pick", f"min rms_sth_x where rms_sth <= {bound!r}",
                 "--out", str(out)]) == 0
    d = load_design(out)
    exp = ParetoResult.load(folder).experiment
    for n in exp.names:
        assert d.parameters[n] == f.loc[want, n]
    assert d.source["front_row"] == int(want)
    assert d.source["terms"]["rms_sth_x"] == {"value": float(f.loc[want, "rms_sth_x"]), "unit": "1"}
    assert "front row" in d.label
    assert main(["export", str(folder), "--index", "-1", "--out", str(tmp_path / "last.yaml")]) == 0
    assert load_design(tmp_path / "last.yaml").source["front_row"] == len(f) - 1
    capsys.readouterr()


@pytest.mark.parametrize("args, words", [
    (["--pick", "min rms_sth_x wher rms_sth <= 1"], ["--pick", "position 15", "'where'"]),
    (["--pick", "min nothing"], ["unknown term 'nothing'"]),
    (["--pick", "min rms_sth_x where rms_sth <= 1e-9"], ["no design of the front meets"]),
    (["--index", "999"], ["--index", "no design 999"]),
    ([], ["give --pick or --index"]),
    (["--seed", "0"], ["--seed", "no best seed"]),
])
def test_export_bad_pick_one_line_nothing_written(front, capsys, tmp_path, args, words):
    folder, _ = front
    out = tmp_path / "d.yaml"
    rc = main(["export", str(folder), *args, "--out", str(out)])
    assert_error_line(rc, capsys.readouterr().err, *words)
    assert not out.exists()


def test_pick_on_a_ga_run_is_refused(comfort_run, capsys, tmp_path):
    folder, _, _ = comfort_run
    rc = main(["export", str(folder), "--pick", "min objective", "--out", str(tmp_path / "d.yaml")])
    assert_error_line(rc, capsys.readouterr().err, "--pick", "GA run folder")


def test_front_report_compare_and_figure(front, capsys, tmp_path):
    folder, _ = front
    out = tmp_path / "front.html"
    pick = "min rms_sth where rms_sth_x <= 10"
    assert main(["report", str(folder), "--pick", pick, "--out", str(out)]) == 0
    page = out.read_text(encoding="utf-8")
    f = pd.read_parquet(folder / "pareto.parquet")
    row = f.iloc[int(np.argmin(f["rms_sth"].to_numpy()))]
    shown = {col: float(v) for v, col in re.findall(r'data-value="([^"]*)" data-optima="([^"]*)"', page)}
    assert {"rms_sth", "rms_sth_x", "k1v"} <= set(shown)
    assert all(shown[c] == float(row[c]) for c in shown)  # every number copied from the front
    assert page.count("<img") == 2  # the curves and the front
    assert main(["compare", str(folder), "harsha9"]) == 0
    assert "front row" in capsys.readouterr().out


def test_pareto_figure_title_names_only_what_it_draws(monkeypatch, tmp_path):
    import seatopt.plots as plots
    from seatopt.studies.pareto import pareto_figure

    titles = []

    def keep(fig, path, **kw):
        titles.append(fig._suptitle.get_text())
        return Path(path)

    monkeypatch.setattr(plots, "save_figure", keep)
    df = pd.DataFrame({"a": [1.0, 2.0], "b": [2.0, 1.0]})
    none = pd.DataFrame(columns=["source", "experiment", "w1", "w2", "objective", "a", "b"])
    some = pd.DataFrame({"source": ["GA run"], "experiment": ["e"], "w1": [0.5], "w2": [0.5],
                         "objective": [1.0], "a": [1.5], "b": [1.5]})
    pareto_figure(tmp_path / "p.png", [("m", df, ["a", "b"])], [("e", none)], {},
                  nominal=[("m", {"a": 3.0, "b": 3.0})])
    pareto_figure(tmp_path / "p.png", [("m", df, ["a", "b"])], [("e", some)], {}, nominal=None)
    assert titles == ["Pareto front (NSGA-II) with the nominal seat",
                      "Pareto front (NSGA-II) with the weighted-sum optima (GA)"]


# --------------------------------------------------------------------------- comfort

K_COMFORT = {("seat_surface", "x"): 1.0, ("seat_surface", "z"): 1.0,  # ISO 2631-1:1997 8.2.2
             ("backrest", "x"): 0.80}


def test_comfort_total_value_a8_and_categories_at_the_seat_surface_only(capsys, tmp_path):
    out = tmp_path / "c.parquet"
    assert main(["comfort", "harsha9", "--comfort", "white_zx", "--hours", "3", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    t = pd.read_parquet(out).set_index("measure")
    ax, az, bx = (float(t.loc[n, "value"]) for n in ("seat_x_a_w", "seat_a_w", "back_x_a_w"))
    kx, kz = K_COMFORT["seat_surface", "x"], K_COMFORT["seat_surface", "z"]
    seat_av = math.sqrt((kx * ax) ** 2 + (kz * az) ** 2)
    assert t.loc["seat_surface_a_v", "value"] == pytest.approx(seat_av, rel=1e-12)
    assert t.loc["backrest_a_v", "value"] == pytest.approx(0.80 * bx, rel=1e-12)
    a8 = max(1.4 * ax, az) * math.sqrt(3 / 8)  # Directive 2002/44/EC, Annex B.1; no y axis here
    assert t.loc["A(8)", "value"] == pytest.approx(a8, rel=1e-12)
    # a category on the seat-surface a_v alone, in the table and in the text
    assert t.loc["seat_surface_a_v", "category"] != ""
    assert (t.drop(index="seat_surface_a_v")["category"] == "").all()
    lines = [ln for ln in text.splitlines() if "Annex C" in ln]
    assert len(lines) == 2 and lines[0].lstrip().startswith("seat surface")
    assert "carry none" in lines[1]
    assert "uncomfortable" not in "".join(ln for ln in text.splitlines() if ln.lstrip().startswith("head"))
    assert "Directive 2002/44/EC" in text and "Eq. (10)" in text


def test_comfort_of_a_design_file_and_of_a_model_with_other_names(comfort_run, capsys):
    folder, _, tmp = comfort_run
    design = tmp / "best_for_comfort.yaml"
    assert main(["export", str(folder), "--out", str(design)]) == 0
    assert main(["comfort", str(design)]) == 0
    text = capsys.readouterr().out
    assert "seed" in text.splitlines()[0] and "a_v" in text
    my4dof = ROOT / "docs" / "examples" / "my4dof.yaml"
    rc = main(["comfort", str(my4dof)])
    assert_error_line(rc, capsys.readouterr().err, "comfort spec of its own", "docs/guide/comfort.md",
                      "A comfort spec for your own model")
    guide = (ROOT / "docs" / "guide" / "comfort.md").read_text()
    assert guide.count("## A comfort spec for your own model") == 1


@pytest.mark.parametrize("hours", ["0", "25", "nan"])
def test_comfort_bad_hours(capsys, tmp_path, hours):
    out = tmp_path / "c.parquet"
    rc = main(["comfort", "harsha9", "--hours", hours, "--out", str(out)])
    assert_error_line(rc, capsys.readouterr().err, "--hours")
    assert not out.exists()


# --------------------------------------------------------------------------- report

def test_report_bad_input_one_line_nothing_written(comfort_run, front, capsys, tmp_path):
    folder, _, _ = comfort_run
    pfolder, _ = front
    out = tmp_path / "r.html"
    for argv, words in (([str(folder), "--seed", "9"], ["--seed", "no seed 9"]),
                        ([str(folder), "--index", "0"], ["--index", "GA run folder"]),
                        ([str(pfolder), "--seed", "0"], ["--seed"]),
                        ([str(pfolder), "--pick", "max"], ["--pick"]),
                        ([str(tmp_path)], ["not a finished run folder"])):
        rc = main(["report", *argv, "--out", str(out)])
        assert_error_line(rc, capsys.readouterr().err, *words)
        assert not out.exists()
