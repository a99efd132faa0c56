"""Shared by the attack suite: a shipped cell at a reduced budget, and bitwise comparison
of run folders (every stored number; only wall times and timestamps are left out)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq

from helpers import assert_frames_bitwise_equal

CELL = "headrest10_rms_w0.5"  # a shipped cell (configs/experiments)
SEEDS = (0, 1, 2, 3)
SMALL = {"optimizer.population": 24, "optimizer.max_generations": 20,
         "optimizer.polish.budget": 0, "optimizer.decompose.enabled": False}
WALL = ("wall_s",)  # the only stored columns that are times


def small(out: Path, **extra) -> dict:
    return {"output": str(out), **SMALL, **extra}


def set_args(out: Path, **extra) -> list[str]:
    args = []
    for k, v in small(out, **extra).items():
        args += ["--set", f"{k}={v}"]
    return args


frames_equal = assert_frames_bitwise_equal


def same_results(rdir: Path, ref: Path, by_seed: bool = False) -> None:
    """Every stored number of two run folders equal, bit for bit."""
    assert rdir.name == ref.name, "another run id"
    for name, ignore in (("optima.parquet", WALL), ("history.parquet", ()), ("curves.parquet", ())):
        a, b = pd.read_parquet(rdir / name), pd.read_parquet(ref / name)
        if by_seed:  # seeds run in another order: compare in seed order
            a = a.sort_values(["seed"], kind="stable").reset_index(drop=True)
            b = b.sort_values(["seed"], kind="stable").reset_index(drop=True)
        frames_equal(a, b, ignore)
    ra, rb = (json.loads((d / "run.json").read_text()) for d in (rdir, ref))
    assert ra["run_id"] == rb["run_id"] and ra["config_hash"] == rb["config_hash"]
    assert sorted(ra["seeds"]) == sorted(rb["seeds"])


def no_partial_files(root: Path) -> None:
    """No temporary file, every Parquet file complete, every seed file with its history."""
    for p in root.rglob("*"):
        if p.is_file():
            assert not p.name.endswith(".tmp"), f"temporary file left: {p}"
            if p.suffix == ".parquet":
                pq.read_table(p)
    for seed_file in root.rglob("seeds/seed-[0-9][0-9][0-9][0-9].parquet"):
        assert seed_file.with_suffix(".history.parquet").is_file(), seed_file
    for hist in root.rglob("seeds/*.history.parquet"):
        assert hist.with_name(hist.name.replace(".history", "")).is_file(), f"history alone: {hist}"


def seatopt_cmd(*args: str) -> list[str]:
    return [sys.executable, "-c", "import sys; from seatopt.cli import main; sys.exit(main())", *args]


def run_cli(args: list[str], cwd: Path, timeout: float = 300, **kw) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.run(seatopt_cmd(*args), cwd=cwd, capture_output=True, text=True, timeout=timeout,
                          env=env, **kw)


def tiny_sweep(folder: Path, seeds: str = "[0]", output: Path | None = None) -> Path:
    """Write ``folder/tiny.yaml``: a sweep of two points (``harsha9_rms_w0.5`` at
    ``objective.w1`` 0.2 and 0.7) of ``seeds`` at a tiny budget, into ``output`` (default:
    the sweep's own default, or ``--out``)."""
    experiments = Path(__file__).resolve().parents[2] / "configs" / "experiments"
    sweep = folder / "tiny.yaml"
    sweep.write_text(f"name: tiny\nexperiments: [{experiments}/harsha9_rms_w0.5.yaml]\n"
                     f"axes:\n  objective.w1: [0.2, 0.7]\nseeds: {seeds}\n"
                     + (f"output: {output}\n" if output else "")
                     + "set:\n  optimizer.population: 4\n  optimizer.max_generations: 2\n"
                     "  optimizer.polish.budget: 0\n")
    return sweep


def refused_in(argv: list[str], capsys, folder: Path, *words: str) -> str:
    """``seatopt.cli.main(argv)`` is one user-error line with ``words`` (exit status 2, no
    traceback: :func:`helpers.assert_error_line`) and writes nothing under ``folder``;
    returns the line."""
    from helpers import assert_error_line
    from seatopt.cli import main

    before = set(folder.rglob("*"))
    rc = main(argv)
    out, err = capsys.readouterr()
    line = assert_error_line(rc, err, *words, out=out)
    assert set(folder.rglob("*")) == before, "something was written before the refusal"
    return line
