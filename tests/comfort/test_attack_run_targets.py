"""``comfort`` and ``ride`` given a tampered run folder: one located line, exit 2, nothing written."""

from __future__ import annotations

import json
import subprocess

import pandas as pd
import pytest
from helpers import assert_error_line, seatopt_exe

CONFIG = {"config": {"model": {"name": "harsha9"}, "variables": {"k1v": {}}}, "experiment": "e"}


def _tamper(folder, case):
    """Write a run folder damaged as ``case``; return the word its error line must name."""
    folder.mkdir()
    pd.DataFrame({"seed": [0], "objective": [1.0], "k1v": [5e4]}).to_parquet(folder / "optima.parquet")
    (folder / "run.json").write_text(json.dumps(CONFIG))
    if case == "run.json not JSON":
        (folder / "run.json").write_text("{not json")
        return "run.json"
    if case == "run.json a list":
        (folder / "run.json").write_text("[1, 2]")
        return "run.json"
    if case == "no variables mapping":
        (folder / "run.json").write_text(json.dumps({**CONFIG, "config": {"model": {"name": "harsha9"}}}))
        return "run.json"
    if case == "optima random bytes":
        (folder / "optima.parquet").write_bytes(b"PAR1" + bytes(range(256)) * 3 + b"PAR1")
        return "optima.parquet"
    assert case == "a variable column missing"
    pd.DataFrame({"seed": [0], "objective": [1.0]}).to_parquet(folder / "optima.parquet")
    return "k1v"


CASES = ["run.json not JSON", "run.json a list", "no variables mapping", "optima random bytes",
         "a variable column missing"]


COMMANDS = [["comfort", "c.parquet"], ["ride", "out", "--duration", "5", "--warmup", "1"]]


@pytest.mark.parametrize("command", COMMANDS, ids=["comfort", "ride"])
@pytest.mark.parametrize("case", CASES)
def test_a_tampered_run_folder_is_one_line(tmp_path, command, case):
    word = _tamper(tmp_path / "run", case)
    out = tmp_path / command[1]  # comfort writes a table file, ride a folder
    res = subprocess.run([seatopt_exe(), command[0], str(tmp_path / "run"), *command[2:], "--out", str(out)],
                         capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert_error_line(res.returncode, res.stderr, word, out=res.stdout)
    assert not out.exists()
