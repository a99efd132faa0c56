"""Attack suite, Dask: a scheduler that cannot be used is one ``seatopt: error:`` line,
at once (within the connection timeout), exit status 2, nothing created. Real processes:
a socket server that accepts and never answers, a malformed address, a real
``dask scheduler`` and ``dask worker`` killed by the test mid-run (the seeds that finished
are kept, and the rerun resumes from them).
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import assert_error_line
from helpers.attack import CELL, run_cli, seatopt_cmd, set_args

pytest.importorskip("distributed")

DASK = str(Path(sys.executable).parent / "dask")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def silent_port(tmp_path):
    """A real process listening on 127.0.0.1 that accepts every connection and never answers."""
    code = ("import socket, sys\ns = socket.socket(); s.bind(('127.0.0.1', 0)); s.listen(64)\n"
            "print(s.getsockname()[1], flush=True)\nheld = []\nwhile True:\n    held.append(s.accept()[0])\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        yield int(proc.stdout.readline())
    finally:
        proc.kill()
        proc.wait(timeout=10)


def test_a_port_that_accepts_and_never_answers_is_one_line_within_the_timeout(silent_port, tmp_path):
    t0 = time.monotonic()
    r = run_cli(["run", CELL, "--seeds", "0:2", "--scheduler", f"tcp://127.0.0.1:{silent_port}",
                 *set_args(tmp_path / "runs")], tmp_path, timeout=90)
    assert_error_line(r.returncode, r.stderr, "--scheduler", "cannot reach the Dask scheduler", out=r.stdout)
    assert time.monotonic() - t0 < 45, "the connection timeout did not hold after TCP connected"
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize("address", ["bogus", "tcp://", "tcp://127.0.0.1:notaport", "inproc://x"])
def test_a_malformed_scheduler_address_is_one_line_at_once(address, tmp_path):
    """No traceback from the client's clean-up, no 20 s spent in it."""
    t0 = time.monotonic()
    r = run_cli(["run", CELL, "--seeds", "0:2", "--scheduler", address, *set_args(tmp_path / "runs")],
                tmp_path, timeout=90)
    assert_error_line(r.returncode, r.stderr, "--scheduler", out=r.stdout)
    assert time.monotonic() - t0 < 15 + 10, f"took {time.monotonic() - t0:.0f} s"
    assert not (tmp_path / "runs").exists()


# --------------------------------------------------------------------------- a scheduler killed mid-run

def _start(args: list[str], cwd: Path, log: Path) -> subprocess.Popen:
    return subprocess.Popen(args, cwd=cwd, stdout=open(log, "w"), stderr=subprocess.STDOUT,
                            start_new_session=True)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)


def _sweep(tmp: Path) -> Path:
    (tmp / "s.yaml").write_text(
        f"name: killed\nexperiments: [{CELL}]\naxes:\n  objective.w1: [0.3, 0.7]\nseeds: [0, 1]\n"
        f"set: {{optimizer.population: 24, optimizer.max_generations: 150, optimizer.polish.budget: 0,\n"
        "      optimizer.decompose.enabled: false, optimizer.stall_generations: 1000}\n")
    return tmp / "s.yaml"


@pytest.mark.slow
def test_a_scheduler_killed_mid_run_is_one_line_and_the_rerun_resumes(tmp_path):
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    env_cwd = tmp_path
    sched = _start([DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                   env_cwd, tmp_path / "scheduler.log")
    worker = None
    try:
        worker = _start([DASK, "worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard"],
                        env_cwd, tmp_path / "worker.log")
        sweep = _sweep(tmp_path)
        args = ["sweep", str(sweep), "--out", str(tmp_path / "runs"), "--seeds-per-task", "1"]
        run = subprocess.Popen(seatopt_cmd(*args, "--scheduler", address), cwd=tmp_path,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env={**os.environ, "PYTHONUNBUFFERED": "1"})
        deadline = time.monotonic() + 240
        seeds: list[Path] = []
        while time.monotonic() < deadline and run.poll() is None:
            seeds = sorted((tmp_path / "runs").rglob("seeds/seed-*.history.parquet"))
            if seeds:
                break
            time.sleep(0.2)
        assert seeds, f"no seed finished in time: {(tmp_path / 'worker.log').read_text()[-2000:]}"
        _stop(sched)  # mid-run: one unit of four finished, the others pending
        t0 = time.monotonic()
        out, err = run.communicate(timeout=120)
        assert time.monotonic() - t0 < 60, "the run did not stop soon after the scheduler died"
        line = assert_error_line(run.returncode, err, "--scheduler", "lost the Dask scheduler", out=out)
        assert "run again" in line
    finally:
        _stop(sched)
        if worker is not None:
            _stop(worker)
    kept = {p: p.stat().st_mtime_ns for p in (tmp_path / "runs").rglob("seeds/seed-*.parquet")}
    assert kept, "the finished seeds were not kept"
    assert not list((tmp_path / "runs").rglob("*.tmp"))
    again = run_cli([*args, "--workers", "1"], tmp_path, timeout=600)
    assert again.returncode == 0, again.stderr[-2000:]
    assert "reusing" in again.stdout + again.stderr, again.stdout
    for p, mtime in kept.items():
        assert p.stat().st_mtime_ns == mtime, f"{p.name} was recomputed although it had finished"
    assert len(list((tmp_path / "runs").rglob("seeds/seed-*.history.parquet"))) == 4
