"""Attack suite, decisions (issue 25 "Done means"): ``export --pick/--index``, ``seatopt
report``, ``seatopt sensitivity`` on hostile expressions, options and tampered run folders.

Each refusal is one ``seatopt: error:`` line, exit 2, no traceback, and nothing is
written. The cases that already held when this suite was written (a pick on a GA run
folder, ``--index`` out of range, ``--samples`` 0 or over the limit, a tolerance of 0,
NaN or 100 %, a damaged ``run.json``/``optima.parquet``/``history.parquet``, a report
``--out`` that is a folder or a symlink loop) are guarded where docs/guide/decisions.md's
promises are tested (``tests/cli/test_cli_decisions.py``, ``tests/studies/test_pick.py``);
the HTML-escaping case below is kept because the guide promises a page with no scripts.
"""

from __future__ import annotations

import contextlib
import io
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import assert_error_line

from seatopt.cli import main
from seatopt.errors import ConfigError
from seatopt.studies.pick import parse_pick, pick_row

SMALL = ["--set", "optimizer.population=8", "--set", "optimizer.max_generations=2"]
HOSTILE = '<script>alert(1)</script> & <img src=x onerror="alert(2)">'


def _one_folder(root: Path) -> Path:
    (exp,) = [p for p in root.iterdir() if p.is_dir()]
    (folder,) = [p for p in exp.iterdir() if p.is_dir()]
    return folder


def _quiet(argv: list[str]) -> int:
    with contextlib.redirect_stdout(io.StringIO()):
        return main(argv)


@pytest.fixture(scope="module")
def ga_run(tmp_path_factory) -> Path:
    """A 2-seed, 8 x 2 harsha9_comfort_roadC run."""
    tmp = tmp_path_factory.mktemp("decisions-run")
    (tmp / "e.yaml").write_text("extends: harsha9_comfort_roadC\nname: decisions\n")
    assert _quiet(["run", str(tmp / "e.yaml"), "--seeds", "2", "--workers", "1", "--out",
                   str(tmp / "runs"), *SMALL]) == 0
    return _one_folder(tmp / "runs")


@pytest.fixture(scope="module")
def front(tmp_path_factory) -> Path:
    """A 1-seed, 8 x 2 headrest10_pareto_comfort_support front."""
    tmp = tmp_path_factory.mktemp("decisions-front")
    assert _quiet(["pareto", "headrest10_pareto_comfort_support", "--seeds", "1", "--out",
                   str(tmp / "runs"), *SMALL]) == 0
    return _one_folder(tmp / "runs")


def _copy(folder: Path, tmp: Path) -> Path:
    return Path(shutil.copytree(folder, tmp / "copy"))


TERMS = ["rms_sth_x", "torso_braking", "k1v"]


def _front() -> pd.DataFrame:
    return pd.DataFrame({"seed": [0, 0], "k1v": [1.0, 2.0], "rms_sth_x": [0.5, 0.4],
                         "torso_braking": [0.01, 0.02]})


# --------------------------------------------------------------------------- --pick


def test_a_keyword_where_a_term_goes_is_one_line(front, tmp_path, capsys):
    # before: KeyError: 'where' (a traceback)
    rc = main(["export", str(front), "--pick", "min where", "--out", str(tmp_path / "p.yaml")])
    assert_error_line(rc, capsys.readouterr().err, "--pick", "position 5", "a term")
    assert not (tmp_path / "p.yaml").exists()


@pytest.mark.parametrize("number", ["1e999", "-1e999", "9" * 400])
def test_a_number_beyond_the_float_range_is_refused(number):
    # before: read as inf, the condition held for every row
    with pytest.raises(ConfigError, match="finite number"):
        parse_pick(f"min rms_sth_x where torso_braking <= {number}", TERMS)


@pytest.mark.parametrize("number", ["\u0661", "\uff10.5", "\u0660.\u0665"])
def test_a_number_in_other_digits_than_ascii_is_refused(number):
    # before: Python's float() read "\u0661" (Arabic-Indic one) as 1 and "\uff10.5" as 0.5
    with pytest.raises(ConfigError, match="a number"):
        parse_pick(f"min rms_sth_x where torso_braking <= {number}", TERMS)


def test_a_unicode_term_is_named_whole():
    # before: "unknown term 'rms_sth_'" for the term typed as rms_sth_é
    with pytest.raises(ConfigError, match="unknown term 'rms_sth_\u00e9'"):
        parse_pick("min rms_sth_\u00e9", TERMS)


@pytest.mark.parametrize("expr", ["(" * 10_000 + "min rms_sth_x" + ")" * 10_000,
                                  "min " + "a" * 100_000,
                                  "min rms_sth_x where " + " and ".join(["torso_braking <= -1"] * 3000)])
def test_a_huge_expression_gives_a_short_line(expr):
    # before: the error quoted the whole expression (20,000 to 100,000 characters)
    with pytest.raises(ConfigError) as e:
        pick_row(_front(), expr, terms=TERMS)
    text = str(e.value)
    assert "\n" not in text and len(text) < 600, len(text)
    assert "characters" in text


def test_a_long_but_sound_expression_is_read_without_recursion():
    expr = "min rms_sth_x where " + " and ".join(["torso_braking <= 1"] * 5000)
    assert pick_row(_front(), expr, terms=TERMS).name == 1


# --------------------------------------------------------------------------- damaged fronts


@pytest.mark.parametrize(("command", "column"), [
    ("export", "k1v"), ("export", "seed"), ("export", "rms_sth_x"), ("report", "k1v"),
    ("report", "torso_braking"), ("report", "seed")])
def test_a_front_without_a_column_is_one_line(command, column, front, tmp_path, capsys):
    # before: KeyError: 'k1v' (export), KeyError: "['k1v'] not in index" (report)
    folder = _copy(front, tmp_path)
    table = pd.read_parquet(folder / "pareto.parquet").drop(columns=[column])
    table.to_parquet(folder / "pareto.parquet")
    out = tmp_path / ("r.html" if command == "report" else "r.yaml")
    rc = main([command, str(folder), "--index", "0", "--out", str(out)])
    assert_error_line(rc, capsys.readouterr().err, "no column", column, "pareto.parquet")
    assert not out.exists()


# --------------------------------------------------------------------------- run folders


@pytest.mark.parametrize("command", ["report", "sensitivity"])
def test_a_run_with_no_optima_rows_is_one_line(command, ga_run, tmp_path, capsys):
    # before: IndexError: single positional indexer is out-of-bounds
    folder = _copy(ga_run, tmp_path)
    table = pd.read_parquet(folder / "optima.parquet")
    table.iloc[:0].to_parquet(folder / "optima.parquet")
    extra = ["--out", str(tmp_path / "r.html")] if command == "report" else \
        ["--samples", "10", "--out", str(tmp_path / "s")]
    rc = main([command, str(folder), *extra])
    assert_error_line(rc, capsys.readouterr().err, "optima", "no rows")
    assert not (tmp_path / "r.html").exists() and not (tmp_path / "s").exists()


def test_sensitivity_of_a_tampered_optimum_names_the_table(ga_run, tmp_path, capsys):
    # before: "k1v: parameter k1v of design 0 must be a finite number" (no file)
    folder = _copy(ga_run, tmp_path)
    table = pd.read_parquet(folder / "optima.parquet")
    table["k1v"] = np.nan
    table.to_parquet(folder / "optima.parquet")
    rc = main(["sensitivity", str(folder), "--samples", "10", "--out", str(tmp_path / "s")])
    assert_error_line(rc, capsys.readouterr().err, "optima.parquet", "k1v", "nan")


@pytest.mark.parametrize("seed", ["-1", str(2**70)])
def test_a_monte_carlo_seed_out_of_range_is_one_line(seed, ga_run, tmp_path, capsys):
    # before: ValueError: expected non-negative integer; OverflowError: Python int too large
    rc = main(["sensitivity", str(ga_run), "--samples", "10", "--seed", seed,
               "--out", str(tmp_path / "s")])
    assert_error_line(rc, capsys.readouterr().err, "--seed", "0 .. 2**63 - 1")
    assert not (tmp_path / "s").exists()


def test_the_sensitivity_api_refuses_a_negative_seed():
    from seatopt.studies.sensitivity import check_options

    with pytest.raises(ConfigError, match="seed"):
        check_options(tolerance=0.1, samples=10, seed=-1)


# --------------------------------------------------------------------------- report


def test_a_report_out_that_is_a_dangling_symlink_is_refused(ga_run, tmp_path, capsys):
    # before: the page replaced the symlink (written, exit 0)
    out = tmp_path / "r.html"
    out.symlink_to(tmp_path / "nowhere.html")
    rc = main(["report", str(ga_run), "--out", str(out)])
    assert_error_line(rc, capsys.readouterr().err, "r.html", "dangling")
    assert out.is_symlink() and sorted(p.name for p in tmp_path.iterdir()) == ["r.html"]


def test_the_report_escapes_hostile_text_in_a_tampered_run_json(ga_run, tmp_path):
    # held before: docs/guide/decisions.md promises a page with "no scripts"; the strings a
    # run.json carries into the page's provenance are escaped
    import json

    folder = _copy(ga_run, tmp_path)
    info = json.loads((folder / "run.json").read_text())
    info.update(run_id=HOSTILE, git_commit=HOSTILE)
    (folder / "run.json").write_text(json.dumps(info))
    out = tmp_path / "r.html"
    assert _quiet(["report", str(folder), "--out", str(out)]) == 0
    page = out.read_text(encoding="utf-8")
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in page  # shown, as text
    assert "<script" not in page.lower()
    assert page.count("<img") == page.count("<figure>")  # the figures' images only
    assert "onerror=\"" not in page  # no attribute: the text is escaped (&quot;)


def test_a_pick_on_a_front_without_a_finite_value_of_its_term_says_so():
    # before: "no design of the front meets  (pick 'min rms_sth_x'); on the front: " (blank)
    f = _front().assign(rms_sth_x=np.nan)
    with pytest.raises(ConfigError, match="no design of the front has a finite rms_sth_x"):
        pick_row(f, "min rms_sth_x", terms=TERMS)


# --------------------------------------------------------------------------- exposure (API)


@pytest.mark.parametrize("bad", [np.nan, -0.5, np.inf])
def test_the_overall_value_refuses_a_weighted_acceleration_that_is_not_one(bad):
    # before: NaN gave NaN, -0.5 counted as +0.5 (squared), inf gave inf
    from seatopt.comfort.exposure import vibration_total_value

    with pytest.raises(ConfigError, match="finite and >= 0"):
        vibration_total_value({"x": bad, "z": 1.0})


@pytest.mark.parametrize("bad", [np.nan, -0.5])
def test_the_exposure_zone_of_nan_or_a_negative_a8_is_refused(bad):
    # before: NaN and -0.5 m/s^2 were placed "below the action value"
    from seatopt.comfort.exposure import exposure_zone

    with pytest.raises(ConfigError, match="finite and >= 0"):
        exposure_zone([0.6, bad])


@pytest.mark.parametrize("bad", [[-1.0, 0.5], [np.nan, 0.5]])
def test_combining_a_day_refuses_a_negative_or_nan_partial(bad):
    # before: -1 counted as +1 (squared) and NaN gave NaN
    from seatopt.comfort.exposure import combined_daily_exposure

    with pytest.raises(ConfigError, match="finite and >= 0"):
        combined_daily_exposure(bad)


def test_combining_large_partials_does_not_overflow():
    # before: RuntimeWarning: overflow encountered in square, and inf
    from seatopt.comfort.exposure import combined_daily_exposure

    with np.errstate(all="raise"):
        a8 = combined_daily_exposure([3e200, 4e200])
    assert a8 == pytest.approx(5e200, rel=1e-15)
    assert combined_daily_exposure([0.3, 0.4]) == pytest.approx(0.5, rel=1e-15)
    assert combined_daily_exposure([0.0, 0.0]) == 0.0


def test_a_daily_exposure_longer_than_a_day_is_refused():
    # before: daily_exposure(1, 0, 0, 1e300) = 4.9e149 m/s^2 (the command line bounds 24 h)
    from seatopt.comfort.exposure import daily_exposure

    with pytest.raises(ConfigError, match="24 h"):
        daily_exposure(1.0, 0.0, 0.0, 25.0)
    assert daily_exposure(0.0, 0.0, 1.0, 8.0) == 1.0 and daily_exposure(1.0, 0.0, 0.0, 2.0) == 0.7


# --------------------------------------------------------------------------- sensitivity (API)


@pytest.fixture(scope="module")
def comfort_exp():
    from seatopt.design.experiment import load_experiment

    exp = load_experiment("harsha9_comfort_roadC")
    return exp, np.array([exp.base[exp.model.param_index[n]] for n in exp.names])


@pytest.mark.parametrize("case", ["short", "2-d", "negative damper", "nan"])
def test_study_refuses_a_design_vector_it_cannot_evaluate(case, comfort_exp):
    # before: ValueError "6 names for 2 variables" (short, 2-d; not a SeatoptError), a study
    # of a negative damper that ran (negative damper), "design 0" without a name (nan)
    from seatopt.errors import SeatoptError
    from seatopt.studies.sensitivity import study

    exp, x0 = comfort_exp
    x = {"short": x0[:2], "2-d": np.vstack([x0, x0]), "negative damper": np.r_[-1.0, x0[1:]],
         "nan": np.r_[np.nan, x0[1:]]}[case]
    with pytest.raises(SeatoptError) as e:
        study(exp, x, samples=10)
    assert "\n" not in str(e.value)
    if case in ("negative damper", "nan"):
        assert exp.names[0] in str(e.value)


@pytest.mark.parametrize("samples", [10.5, True, "10"])
def test_study_refuses_a_sample_count_that_is_not_a_whole_number(samples, comfort_exp):
    # before: TypeError: 'float' object cannot be interpreted as an integer (and for True)
    from seatopt.studies.sensitivity import study

    exp, x0 = comfort_exp
    with pytest.raises(ConfigError, match="samples"):
        study(exp, x0, samples=samples)


@pytest.mark.parametrize("index", [1.5, True, "1"])
def test_pick_index_refuses_a_position_that_is_not_a_whole_number(index):
    # before: TypeError from iloc (1.5, "1"), and True taken as row 1
    from seatopt.studies.pick import pick_index

    with pytest.raises(ConfigError, match="--index"):
        pick_index(_front(), index)
