"""Attack suite, target curves (issue 25 "Done means"): a target table and its sidecar
(``seatopt curves --target``, the ``fit`` aggregate, ``seatopt target``) that are damaged,
of the wrong kind of file or hold nonsense are one located ``seatopt: error:`` line, exit
2, no traceback, and nothing is written before the check.

The cases that already held when this suite was written (random bytes, an empty or
header-only table, NaN, negative or non-increasing frequencies, a modulus <= 0, an
inverted envelope, a missing sidecar, a unit that is not the quantity's, rows over the
``table_rows`` limit) are guarded in ``tests/config/test_targets.py`` and by the
parametrised case below, since docs/guide/occupants.md promises each of them.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from helpers import assert_error_line, run_quickly

from seatopt.cli import main
from seatopt.config.targets import load_target
from seatopt.errors import ConfigError

SIDECAR = "seatopt_target: 1\nquantity: sth\nunit: '1'\nsource: test\n"
GOOD = "frequency,modulus,phase\n1,1.1,-5\n2,1.5,-20\n4,2.0,-60\n"


def _target(tmp: Path, table: str | None = GOOD, name: str = "t.csv") -> Path:
    path = tmp / name
    if table is not None:
        path.write_text(table)
    path.with_suffix(".yaml").write_text(SIDECAR)
    return path


def _curves(path: Path, capsys, *words: str) -> str:
    rc = run_quickly(["curves", "harsha9", "--target", str(path)], seconds=20)
    return assert_error_line(rc, capsys.readouterr().err, *words)


@pytest.mark.parametrize("table, words", [
    ("frequency,modulus\n-1,1\n2,1.5\n", ("frequency", ":2:", "negative")),
    ("frequency,modulus\n2,1\n1,1.5\n", ("frequency", ":3:", "strictly increasing")),
    ("frequency,modulus\n1,0\n2,1.5\n", ("modulus", ":2:", "> 0")),
    ("frequency,modulus,lower,upper\n1,1,1.2,0.8\n2,1.5,1,2\n", ("lower", ":2:", "envelope")),
], ids=["negative-frequency", "unsorted", "zero-modulus", "inverted-envelope"])
def test_a_curve_the_guide_says_is_refused_is_one_located_line(table, words, tmp_path, capsys):
    # docs/guide/occupants.md: "a frequency that does not increase, a modulus <= 0 ... is
    # one line naming the file, the column and the CSV line" (held before this suite)
    _curves(_target(tmp_path, table), capsys, "t.csv", *words)


@pytest.mark.parametrize("kind", ["fifo", "directory", "symlink-loop", "device"])
def test_a_table_that_is_not_a_regular_file_is_named_as_such(kind, tmp_path, capsys):
    # before: "the target table does not exist" for a table that exists (a FIFO, a folder)
    path = _target(tmp_path, None)
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "directory":
        path.mkdir()
    elif kind == "symlink-loop":
        path.symlink_to(path)
    else:
        path.symlink_to("/dev/zero")
    line = _curves(path, capsys, "t.csv", "not a regular file")
    assert "does not exist" not in line


def test_a_sidecar_that_is_a_fifo_is_not_read_and_named_as_such(tmp_path, capsys):
    path = tmp_path / "t.csv"
    path.write_text(GOOD)
    os.mkfifo(tmp_path / "t.yaml")
    line = _curves(path, capsys, "t.yaml", "not a regular file")
    assert "does not exist" not in line


def test_a_nested_parquet_column_is_one_line(tmp_path, capsys):
    # before: TypeError: only 0-dimensional arrays can be converted to Python scalars
    path = _target(tmp_path, None, "t.parquet")
    pq.write_table(pa.table({"frequency": [[1.0], [2.0]], "modulus": [1.0, 1.5]}), path)
    _curves(path, capsys, "t.parquet", "frequency", "not a number")


def test_a_boolean_parquet_column_is_not_a_modulus(tmp_path, capsys):
    # before: a column of True read as a modulus of 1 (the CSV's "True" is refused)
    path = _target(tmp_path, None, "t.parquet")
    pq.write_table(pa.table({"frequency": [1.0, 2.0], "modulus": [True, True]}), path)
    _curves(path, capsys, "t.parquet", "modulus", "not a number")


def test_a_subnormal_modulus_is_refused(tmp_path, capsys):
    # before: accepted; its relative error overflowed (RuntimeWarning lines on stderr)
    _curves(_target(tmp_path, "frequency,modulus\n1,1e-320\n2,1.5\n"), capsys, "modulus", ":2:",
            "subnormal")


@pytest.mark.parametrize("phase", ["1e300", "-40000"])
def test_a_phase_beyond_a_hundred_turns_is_refused(phase, tmp_path, capsys):
    # before: accepted; 1e300 degrees has no value modulo 360 (its last bit is 1e284 degrees)
    _curves(_target(tmp_path, f"frequency,modulus,phase\n1,1,{phase}\n2,1.5,-20\n"), capsys,
            "phase", ":2:", "36000")


def test_a_wide_phase_within_the_bound_is_read(tmp_path):
    target = load_target(_target(tmp_path, "frequency,modulus,phase\n1,1,-1620\n2,1.5,-20\n"))
    assert target.phase_deg is not None and target.phase_deg[0] == -1620.0


def test_the_fit_of_a_tiny_modulus_does_not_overflow(tmp_path):
    # before: RuntimeWarning: overflow encountered in square, and a fit of inf
    from seatopt.design.fit import FitOptions, fit_error

    opts = FitOptions(target=str(_target(tmp_path, "frequency,modulus\n1,1e-300\n2,1.5\n")))
    opts._target = load_target(opts.target)
    values = np.array([[1.0 + 0j, 1.5 + 0j]])
    with np.errstate(all="raise"):
        fit = fit_error(values, np.array([1.0, 2.0]), opts)
    # the relative errors are (1 - 1e-300) / 1e-300 and 0: the RMS is 1e300 / sqrt(2)
    assert np.isfinite(fit).all() and fit[0] == pytest.approx(1e300 / np.sqrt(2), rel=1e-12)


def test_a_fit_term_with_an_empty_target_is_one_line(tmp_path, capsys):
    # before: ValueError: PosixPath('.') has an empty name (a traceback)
    e = tmp_path / "e.yaml"
    e.write_text("extends: harsha9_fit_synthetic\nname: x\nobjective:\n  terms:\n"
                 "    sth_fit: {output: sth, aggregate: fit, target: ''}\n")
    rc = main(["validate", str(e)])
    assert_error_line(rc, capsys.readouterr().err, "e.yaml", "target")


def test_a_fit_term_whose_target_is_a_folder_says_so(tmp_path, capsys):
    (tmp_path / "t.csv").mkdir()
    e = tmp_path / "e.yaml"
    e.write_text("extends: harsha9_fit_synthetic\nname: x\nobjective:\n  terms:\n"
                 "    sth_fit: {output: sth, aggregate: fit, target: t.csv}\n")
    rc = main(["validate", str(e)])
    line = assert_error_line(rc, capsys.readouterr().err, "e.yaml", "target", "not a regular file")
    assert "does not exist" not in line


@pytest.mark.parametrize("sidecar", ["loop", "directory"])
def test_target_writes_nothing_when_the_sidecar_cannot_be_written(sidecar, tmp_path, capsys):
    # before: the table t.csv was written, then the sidecar refused: a table without sidecar
    side = tmp_path / "t.yaml"
    if sidecar == "loop":
        side.symlink_to(side)
    else:
        side.mkdir()
    rc = main(["target", "harsha9", "sth", "--source", "s", "--out", str(tmp_path / "t.csv")])
    assert_error_line(rc, capsys.readouterr().err, "t.yaml")
    assert not (tmp_path / "t.csv").exists()


def test_load_target_api_error_is_a_config_error(tmp_path):
    path = _target(tmp_path, None)
    path.mkdir()
    with pytest.raises(ConfigError, match="not a regular file"):
        load_target(path)


def test_a_fit_target_of_more_points_than_a_grid_may_hold_is_refused_before_any_work(
        tmp_path, capsys, monkeypatch):
    # before: MemoryError traceback, "Unable to allocate 33.5 GiB for an array with shape
    # (500, 900000, 5)" (a 900,000-point target under the table_rows limit; the term's
    # points are the target's, which the grid_points limit did not bound)
    monkeypatch.setenv("SEATOPT_MAX_GRID_POINTS", "2000")
    f = np.linspace(0.5, 20.0, 2001)
    _target(tmp_path, "frequency,modulus\n" + "".join(f"{float(x)!r},1\n" for x in f))
    e = tmp_path / "e.yaml"
    e.write_text("extends: harsha9_fit_synthetic\nname: x\nobjective:\n  terms:\n"
                 "    sth_fit: {output: sth, aggregate: fit, target: t.csv}\n")
    rc = main(["validate", str(e), "--set", f"output={tmp_path / 'runs'}"])
    assert_error_line(rc, capsys.readouterr().err, "e.yaml", "target", "2001",
                      "SEATOPT_MAX_GRID_POINTS")
    assert not (tmp_path / "runs").exists()


def test_curves_target_against_an_output_of_another_kind_is_one_line(tmp_path, capsys):
    # before: a traceback ending in seatopt.config.base.LocatedError: the target is a
    # transmissibility curve ...; output 'apparent_mass' is of kind 'apparent_mass'
    rc = main(["curves", "fairley_griffin1989_sdof", "--target", str(_target(tmp_path)),
               "--output", "apparent_mass"])
    assert_error_line(rc, capsys.readouterr().err, "t.csv", "--output", "apparent_mass")


@pytest.mark.parametrize("case", ["nan", "unsorted", "lengths"])
def test_write_target_checks_the_curve_before_writing_anything(case, tmp_path):
    # before: a NaN or unsorted curve was written, then refused on the read-back (both files
    # left on disk); columns of unequal length were a pandas ValueError
    from seatopt.config.targets import write_target

    f, m = {"nan": ([1.0, 2.0], [1.0, np.nan]), "unsorted": ([2.0, 1.0], [1.0, 1.5]),
            "lengths": ([1.0, 2.0], [1.0])}[case]
    with pytest.raises(ConfigError):
        write_target(tmp_path / "t.csv", f, m, quantity="sth", unit="1", source="s")
    assert list(tmp_path.iterdir()) == []
