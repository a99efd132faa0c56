"""Issue 25 #7: a table a command writes is in the format its name says, and a name it
cannot write is refused before any work (``collect``, ``comfort --out``, ``compare
--table``)."""

from __future__ import annotations

import pandas as pd
import pytest
from helpers import ROOT, assert_error_line

from seatopt.cli import main

REFERENCE_RUNS = ROOT / "runs" / "reference" / "runs"


def test_collect_writes_csv_under_a_csv_name(tmp_path, capsys):
    out = tmp_path / "all.csv"
    assert main(["collect", str(REFERENCE_RUNS / "harsha9_rms_w0.5"), "--out", str(out)]) == 0
    assert out.read_bytes()[:4] != b"PAR1"  # not Parquet under a .csv name
    table = pd.read_csv(out)
    assert len(table) == 1 and "experiment" in table.columns
    parquet = tmp_path / "all.parquet"
    assert main(["collect", str(REFERENCE_RUNS / "harsha9_rms_w0.5"), "--out", str(parquet)]) == 0
    assert parquet.read_bytes()[:4] == b"PAR1"
    pd.testing.assert_frame_equal(table, pd.read_parquet(parquet), check_dtype=False)


def test_comfort_writes_csv_under_a_csv_name(tmp_path, capsys):
    out = tmp_path / "c.csv"
    assert main(["comfort", "harsha9", "--out", str(out)]) == 0
    table = pd.read_csv(out)
    assert {"measure", "value", "unit"} <= set(table.columns) and len(table) > 3


@pytest.mark.parametrize("argv", [
    ["collect", str(REFERENCE_RUNS), "--out", "{tmp}/all.txt"],
    ["comfort", "harsha9", "--out", "{tmp}/c.txt"],
    ["compare", "harsha9", "--out", "{tmp}/c.png", "--table", "{tmp}/c.txt"],
])
def test_an_unknown_table_suffix_is_refused_before_any_work(argv, tmp_path, capsys):
    argv = [a.format(tmp=tmp_path) for a in argv]
    rc = main(argv)
    assert_error_line(rc, capsys.readouterr().err, "cannot tell the output format", ".txt",
                      ".parquet or .csv")
    assert list(tmp_path.iterdir()) == []  # nothing written, not even compare's figure


@pytest.mark.parametrize("argv", [
    ["collect", str(REFERENCE_RUNS), "--out", "{link}"],
    ["comfort", "harsha9", "--out", "{link}"],
    ["compare", "harsha9", "--out", "{tmp}/c.png", "--table", "{link}"],
    ["export", str(next((REFERENCE_RUNS / "harsha9_rms_w0.5").iterdir())), "--out", "{link}"],
])
def test_an_output_that_is_a_dangling_symlink_is_refused(argv, tmp_path, capsys):
    """A dangling symlink as the output file: the atomic rename would replace the link by a
    file instead of writing where it points; refused in one line before any work, as
    ``report``, ``describe --json`` and ``target`` refuse it."""
    link = tmp_path / ("t.csv" if argv[0] != "export" else "d.yaml")
    link.symlink_to(tmp_path / "nowhere" / "x")
    rc = main([a.format(tmp=tmp_path, link=link) for a in argv])
    assert_error_line(rc, capsys.readouterr().err, "dangling symlink", link.name)
    assert link.is_symlink() and sorted(tmp_path.iterdir()) == [link]
