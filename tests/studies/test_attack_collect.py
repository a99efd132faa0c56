"""Issue 25 #5: ``collect`` and ``pareto`` survive a damaged tree of run folders.

A bad folder (its ``run.json`` not JSON, not a mapping, a device or a FIFO; its
``optima.parquet`` random bytes, empty, without an objective or too long) is skipped with
one notice line naming it; nothing left is one error line; a FIFO or device is never
opened; a very deep tree is walked without recursion."""

from __future__ import annotations

import os
import shutil
import signal

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from helpers import ROOT, assert_error_line

from seatopt.cli import main
from seatopt.studies.pareto import weighted_sum_optima

GOOD = next((ROOT / "runs" / "reference" / "runs" / "harsha9_rms_w0.5").iterdir())


def _tree(tmp_path):
    """A runs folder with one intact run folder (a copy of a reference cell)."""
    root = tmp_path / "runs"
    shutil.copytree(GOOD, root / "good" / GOOD.name)
    return root


def _bad(root, name):
    """A copy of the good run folder under ``bad_<name>``, to be damaged."""
    folder = root / f"bad_{name}" / GOOD.name
    shutil.copytree(GOOD, folder)
    return folder


def _damage(folder, case):
    rj, opt = folder / "run.json", folder / "optima.parquet"
    if case == "not_json":
        rj.write_text("{not json")
    elif case == "list":
        rj.write_text("[1,2]")
    elif case == "no_config":
        rj.write_text('{"experiment": "x"}')
    elif case == "dev_zero":
        rj.unlink()
        rj.symlink_to("/dev/zero")
    elif case == "fifo":
        rj.unlink()
        os.mkfifo(rj)
    elif case == "random_bytes":
        opt.write_bytes(np.random.default_rng(0).bytes(600))
    elif case == "empty":
        opt.write_bytes(b"")
    elif case == "no_objective":
        pd.read_parquet(opt).drop(columns="objective").to_parquet(opt)
    elif case == "no_rows":
        pd.read_parquet(opt).iloc[:0].to_parquet(opt)
    elif case == "huge":  # 10^8 rows, written in row groups of one repeated value
        schema = pa.schema([("objective", pa.float64())])
        chunk = pa.table({"objective": np.zeros(10_000_000)}, schema=schema)
        with pq.ParquetWriter(opt, schema, compression="zstd") as w:
            for _ in range(10):
                w.write_table(chunk)
    else:
        raise AssertionError(case)


CASES = ["not_json", "list", "no_config", "dev_zero", "fifo", "random_bytes", "empty",
         "no_objective", "no_rows", "huge"]


@pytest.fixture
def alarm():
    """Fail (instead of hanging) after 20 s: a FIFO read blocks for ever."""
    def on_alarm(signum, frame):
        raise TimeoutError("hung (a FIFO or device was opened)")
    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(20)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


@pytest.mark.parametrize("case", CASES)
def test_collect_skips_a_damaged_folder_with_one_notice(case, tmp_path, capsys, alarm):
    root = _tree(tmp_path)
    bad = _bad(root, case)
    _damage(bad, case)
    out = tmp_path / "all.csv"
    rc = main(["collect", str(root), "--out", str(out)])
    cap = capsys.readouterr()
    assert "Traceback" not in cap.out + cap.err
    assert rc == 0, cap.err
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("seatopt: warning: skipped"), lines
    assert str(bad) in lines[0]
    table = pd.read_csv(out)
    assert len(table) == 1 and table["run_dir"].iloc[0] == str(root / "good" / GOOD.name)


@pytest.mark.parametrize("case", ["not_json", "fifo", "random_bytes"])
def test_collect_with_nothing_left_is_one_error_line(case, tmp_path, capsys, alarm):
    root = tmp_path / "runs"
    bad = _bad(root, case)
    _damage(bad, case)
    out = tmp_path / "all.parquet"
    rc = main(["collect", str(root), "--out", str(out)])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert lines[0].startswith("seatopt: warning: skipped") and str(bad) in lines[0]
    assert_error_line(rc, "\n".join(lines[1:]), "no finished run folder")
    assert not out.exists()


def test_collect_walks_a_tree_1100_levels_deep(tmp_path, capsys):
    root = _tree(tmp_path)
    cwd = os.getcwd()  # 1,100 levels of "d/" in steps: one path that long exceeds PATH_MAX
    os.chdir(root)
    try:
        for _ in range(11):
            os.makedirs(os.path.join(*["d"] * 100), exist_ok=True)
            os.chdir(os.path.join(*["d"] * 100))
    finally:
        os.chdir(cwd)
    out = tmp_path / "all.parquet"
    try:
        rc = main(["collect", str(root), "--out", str(out)])
    finally:
        _remove_deep(root)  # pytest's clean-up of tmp_path recurses: it would fail on this tree
    cap = capsys.readouterr()
    assert "Traceback" not in cap.out + cap.err and "RecursionError" not in cap.err
    assert rc == 0, cap.err
    assert len(pd.read_parquet(out)) == 1


def _remove_deep(root):
    """Remove the chain ``root/d/d/...`` bottom up, without recursion."""
    cwd, depth = os.getcwd(), 0
    os.chdir(root)
    try:
        while os.path.isdir("d"):
            os.chdir("d")
            depth += 1
        for _ in range(depth):
            os.chdir("..")
            os.rmdir("d")
    finally:
        os.chdir(cwd)


@pytest.mark.parametrize("case", ["not_json", "list", "dev_zero", "fifo", "random_bytes",
                                  "no_objective", "huge"])
def test_pareto_weighted_sum_optima_skip_a_damaged_folder(case, tmp_path, alarm):
    """``pareto`` draws the weighted-sum optima it finds under the runs folder: a damaged
    run folder there is left out, the intact ones are drawn."""
    from seatopt.design.experiment import load_experiment

    root = _tree(tmp_path)
    _damage(_bad(root, case), case)
    exp = load_experiment("harsha9_pareto_rms")
    empty = tmp_path / "no_reference"
    empty.mkdir()
    notes: list[str] = []
    rows = weighted_sum_optima(exp, reference=empty, runs_root=root, skip=notes.append)
    assert len(rows) == 1 and rows["source"].iloc[0] == "GA run"
    assert len(notes) == 1 and f"bad_{case}" in notes[0]
