"""Interrupted work loses nothing.

A real ``seatopt run`` subprocess is killed with SIGKILL mid-run (after some seeds have
finished, and at a random early moment drawn from the seeded ``kill_times`` fixture); no
file under a final name is half-written, no final file exists, and running the same
command again resumes (finished seeds are skipped) and gives exactly the results of an
uninterrupted run. SIGINT stops with exit status 130 and one line. The multi-process path
(--workers 2) is tested the same way, killing the whole process group, and for what
happens when only the parent dies.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest
from helpers import assert_frames_bitwise_equal, foreground_signals, seatopt_exe

import seatopt
from seatopt.design.experiment import load_experiment
from seatopt.run.runner import Job, finished_seeds, run_jobs

BASE9 = Path(seatopt.__file__).resolve().parent.parent / "configs" / "experiments" / "base" / "harsha9.yaml"
SEEDS = (0, 1, 2, 3)
FINAL = ("optima.parquet", "history.parquet", "curves.parquet", "run.json")
# Small GA budgets whose seeds stop at different generations (46, 60, 91 and 92 with these
# settings), so a run spends a while with some seeds finished and others not. The GA alone:
# a decomposed run (the cells' default) finishes all its seeds together, at its end.
OPTIMIZER = ("optimizer:\n  population: 16\n  max_generations: 200\n  stall_generations: 5\n"
             "  function_tolerance: 1.0e-3\n  polish: {{budget: 0}}\n  decompose: {{enabled: false}}\n"
             "  seeds: [{seeds}]\n")
CELLS = {  # name -> objective: different cells of a multi-cell job (the first two by default)
    "cell_a": "objective: {w1: 0.5, w2: 0.5}\n",
    "cell_b": "objective: {w1: 0.3, w2: 0.7}\n",
    "cell_c": "objective: {aggregate: max, w1: 0.5, w2: 0.5}\n",
}
CELL_SEEDS = (0, 2)  # they stop after 60 and 46 generations


def write_experiment(folder: Path, name: str, output: Path, objective: str = "",
                     seeds: tuple[int, ...] = SEEDS) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.yaml"
    path.write_text(f"extends: {BASE9}\nname: {name}\noutput: {output}\n{objective}"
                    + OPTIMIZER.format(seeds=", ".join(map(str, seeds))))
    return path


def run_dir(config: Path) -> Path:
    return load_experiment(config).run_dir


def seed_files(rdir: Path) -> list[Path]:
    return sorted((rdir / "seeds").glob("seed-[0-9][0-9][0-9][0-9].parquet"))


class Run:
    """A ``seatopt run`` subprocess in its own session; output to files, not pipes (workers
    that outlive the parent would hold pipes open)."""

    def __init__(self, configs: list[Path], workers: int, cwd: Path) -> None:
        tag = time.monotonic_ns()
        self.out, self.err = cwd / f"stdout-{tag}.txt", cwd / f"stderr-{tag}.txt"
        with open(self.out, "w") as out, open(self.err, "w") as err:
            self.proc = subprocess.Popen(
                [seatopt_exe(), "run", *map(str, configs), "--workers", str(workers)],
                cwd=cwd, stdout=out, stderr=err, start_new_session=True,
                preexec_fn=foreground_signals)
        self.pgid = self.proc.pid

    def wait_until(self, predicate, timeout: float = 120.0, what: str = "") -> None:
        t0 = time.monotonic()
        while not predicate():
            assert self.proc.poll() is None, f"the run ended (status {self.proc.returncode}) before {what}"
            assert time.monotonic() - t0 < timeout, f"timed out waiting for {what}"
            time.sleep(0.005)

    def group_alive(self) -> list[int]:
        """Live (non-zombie) processes of the run's process group."""
        alive = []
        for stat in Path("/proc").glob("[0-9]*/stat"):
            try:
                fields = stat.read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[2]) == self.pgid and fields[0] not in ("Z", "X"):
                alive.append(int(stat.parent.name))
        return alive

    def kill_group(self, sig: int = signal.SIGKILL) -> None:
        try:
            os.killpg(self.pgid, sig)
        except ProcessLookupError:
            pass

    def wait(self, timeout: float = 120.0) -> int:
        return self.proc.wait(timeout=timeout)

    @property
    def stdout(self) -> str:
        return self.out.read_text()

    @property
    def stderr(self) -> str:
        return self.err.read_text()


@pytest.fixture
def runs():
    """Start runs; whatever is left of their process groups is killed at the end."""
    started: list[Run] = []

    def start(configs, workers, cwd) -> Run:
        r = Run(list(configs), workers, cwd)
        started.append(r)
        return r

    yield start
    for r in started:
        if r.proc.poll() is None or r.group_alive():
            r.kill_group()
        r.proc.wait(timeout=30)


def rerun(configs: list[Path], workers: int, cwd: Path) -> subprocess.CompletedProcess:
    proc = subprocess.run([seatopt_exe(), "run", *map(str, configs), "--workers", str(workers)], cwd=cwd,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    return proc


def check_nothing_half_written(root: Path) -> None:
    """Every file under a final name is complete; temporary files are '.<name>.<x>.tmp'."""
    for p in root.rglob("*"):
        if not p.is_file():
            continue
        if p.name.startswith("."):
            # a temporary file of store.py, or (killed within microseconds) the probe of
            # runner.check_writable
            # or the run folder's lock (seatopt.run.lock)
            assert p.name.endswith(".tmp") or p.name.startswith(".write-test-") or p.name == ".lock", \
                f"unexpected file {p}"
            continue
        assert not p.name.endswith(".tmp"), p
        if p.suffix == ".parquet":
            pq.read_table(p)  # raises on a truncated file
        elif p.suffix == ".json":
            json.loads(p.read_text())
        else:
            pytest.fail(f"unexpected file {p}")
    for seed_file in root.rglob("seeds/seed-[0-9][0-9][0-9][0-9].parquet"):
        assert seed_file.with_suffix(".history.parquet").is_file(), f"{seed_file} without its history"


def check_not_finished(rdir: Path) -> None:
    for name in FINAL:
        assert not (rdir / name).exists(), f"{name} exists although the run was killed before the end"



def assert_same_results(rdir: Path, ref: Path) -> None:
    assert rdir.name == ref.name  # the same run id (config hash)
    assert_frames_bitwise_equal(pd.read_parquet(rdir / "optima.parquet"),
                                pd.read_parquet(ref / "optima.parquet"), ignore=("wall_s",))
    for name in ("history.parquet", "curves.parquet"):
        assert_frames_bitwise_equal(pd.read_parquet(rdir / name), pd.read_parquet(ref / name))
    run = json.loads((rdir / "run.json").read_text())
    assert run["seeds"] == json.loads((ref / "run.json").read_text())["seeds"]


# ---------------------------------------------------------------------- references

@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """The uninterrupted single-experiment run, in-process."""
    root = tmp_path_factory.mktemp("reference")
    config = write_experiment(root, "small", root / "out")
    run = run_jobs([Job(str(config))], workers=1, progress=None)[0]
    assert len(pd.read_parquet(run.folder / "optima.parquet")) == len(SEEDS)
    return run.folder


@pytest.fixture(scope="module")
def cell_reference(tmp_path_factory) -> dict[str, Path]:
    """The uninterrupted multi-cell run, in-process and serial."""
    root = tmp_path_factory.mktemp("cells-reference")
    configs = write_cells(root)
    runs = run_jobs([Job(str(c)) for c in configs], workers=1, progress=None)
    return {r.name: r.folder for r in runs}


# ---------------------------------------------------------------------- SIGKILL, one process

def test_sigkill_after_some_seeds_then_resume(tmp_path, runs, reference):
    config = write_experiment(tmp_path, "small", tmp_path / "out")
    rdir = run_dir(config)
    run = runs([config], 1, tmp_path)
    run.wait_until(lambda: seed_files(rdir), what="the first seed file")
    assert not (rdir / "optima.parquet").exists()
    run.kill_group(signal.SIGKILL)
    assert run.wait() == -signal.SIGKILL
    assert "Traceback" not in run.stderr

    check_not_finished(rdir)
    check_nothing_half_written(tmp_path / "out")
    done = seed_files(rdir)
    assert 1 <= len(done) <= len(SEEDS)
    exp = load_experiment(config)
    assert sorted(finished_seeds(exp)) == sorted(int(p.stem.split("-")[1]) for p in done)
    stamps = {p: (p.stat().st_ino, p.stat().st_mtime_ns) for p in done}

    proc = rerun([config], 1, tmp_path)
    left = len(SEEDS) - len(done)
    if left:
        assert f"running {left} seed(s) of 1 experiment(s)" in proc.stdout
    else:
        assert "running" not in proc.stdout
    for p, stamp in stamps.items():  # finished seeds were skipped, not recomputed
        assert (p.stat().st_ino, p.stat().st_mtime_ns) == stamp, f"{p.name} was rewritten"
    check_nothing_half_written(tmp_path / "out")
    assert_same_results(rdir, reference)


def test_sigkill_at_a_random_early_moment_then_resume(tmp_path, runs, reference, kill_times):
    # Early: within the subprocess's start-up and first seeds. The whole run lasts only
    # 1.3-1.5 s on this machine, so a later moment may find it finished; 0.7 s keeps a margin.
    delay = kill_times.uniform(0.05, 0.7)
    print(f"killing after {delay:.3f} s")  # shown on failure, to reproduce
    config = write_experiment(tmp_path, "small", tmp_path / "out")
    rdir = run_dir(config)
    run = runs([config], 1, tmp_path)
    time.sleep(delay)
    assert run.proc.poll() is None, "the run ended before it was killed"
    run.kill_group(signal.SIGKILL)
    assert run.wait() == -signal.SIGKILL

    if len(seed_files(rdir)) < len(SEEDS):  # killed before the last seed: nothing final yet
        check_not_finished(rdir)
    if (tmp_path / "out").exists():
        check_nothing_half_written(tmp_path / "out")
    run_jobs([Job(str(config))], workers=1, progress=None)  # the rerun, in-process
    check_nothing_half_written(tmp_path / "out")
    assert_same_results(rdir, reference)


@pytest.mark.slow
def test_repeated_random_sigkills_then_resume(tmp_path, runs, reference, kill_times):
    """Kill, restart, kill again at random moments; the last run completes equal."""
    config = write_experiment(tmp_path, "small", tmp_path / "out")
    rdir = run_dir(config)
    for _ in range(4):
        delay = kill_times.uniform(0.5, 4.0)
        print(f"killing after {delay:.3f} s")
        run = runs([config], 1, tmp_path)
        time.sleep(delay)
        if run.proc.poll() is not None:
            break  # finished before the kill: nothing left to interrupt
        run.kill_group(signal.SIGKILL)
        run.wait()
        check_nothing_half_written(tmp_path / "out")
        if len(seed_files(rdir)) < len(SEEDS):
            check_not_finished(rdir)
    rerun([config], 1, tmp_path)
    check_nothing_half_written(tmp_path / "out")
    assert_same_results(rdir, reference)


def test_a_second_resume_does_not_recompute(tmp_path, reference):
    """A finished run run again recomputes nothing and gives the same results."""
    config = write_experiment(tmp_path, "small", tmp_path / "out")
    rdir = run_dir(config)
    shutil.copytree(reference / "seeds", rdir / "seeds")
    stamps = {p: p.stat().st_mtime_ns for p in (rdir / "seeds").iterdir()}
    progress: list[str] = []
    run_jobs([Job(str(config))], workers=1, progress=progress.append)
    assert not any("running" in m for m in progress)
    assert {p: p.stat().st_mtime_ns for p in (rdir / "seeds").iterdir()} == stamps
    assert_same_results(rdir, reference)


# ---------------------------------------------------------------------- what counts as finished

def test_seed_files_of_another_config_are_not_reused(tmp_path, reference):
    config = tmp_path / "other.yaml"
    text = write_experiment(tmp_path, "small", tmp_path / "out").read_text()
    config.write_text(text.replace("function_tolerance: 1.0e-3", "function_tolerance: 2.0e-3"))
    exp = load_experiment(config)
    assert exp.hash != reference.name
    shutil.copytree(reference / "seeds", exp.run_dir / "seeds")  # under the other config's run id
    assert finished_seeds(exp) == {}


def test_a_seed_file_under_another_seed_number_is_not_reused(tmp_path, reference):
    config = write_experiment(tmp_path, "small", tmp_path / "out", seeds=(5,))
    exp = load_experiment(config)
    assert exp.hash == reference.name
    (exp.run_dir / "seeds").mkdir(parents=True)
    for suffix in (".parquet", ".history.parquet"):
        shutil.copy(reference / "seeds" / f"seed-0000{suffix}", exp.run_dir / "seeds" / f"seed-0005{suffix}")
    assert finished_seeds(exp) == {}


def test_damaged_or_partial_seed_files_are_recomputed(tmp_path, reference):
    """A truncated seed file, a seed file without its history and a leftover temporary file
    (what a killed writer leaves) are not taken as finished; the rerun fixes them."""
    config = write_experiment(tmp_path, "small", tmp_path / "out")
    exp = load_experiment(config)
    seeds = exp.run_dir / "seeds"
    shutil.copytree(reference / "seeds", seeds)
    damaged = seeds / "seed-0001.parquet"
    damaged.write_bytes(damaged.read_bytes()[: damaged.stat().st_size // 2])
    (seeds / "seed-0002.history.parquet").unlink()
    (seeds / ".seed-0003.parquet.abc123.tmp").write_bytes(b"PAR1 half a file")
    (seeds / "seed-0003.parquet").unlink()
    assert sorted(finished_seeds(exp)) == [0]
    progress: list[str] = []
    run_jobs([Job(str(config))], workers=1, progress=progress.append)
    assert any("running 3 seed(s)" in m for m in progress)
    assert_same_results(exp.run_dir, reference)


# ---------------------------------------------------------------------- SIGINT

# A second experiment with a budget of seconds, run after "small" by the same process: the
# Ctrl-C below always lands while work is left, however fast the evaluator (a run that
# ended before the signal would exit 0 and test nothing).
SLOW = ("optimizer:\n  population: 200\n  max_generations: 400\n  stall_generations: 400\n"
        "  seeds: [0, 1]\n")


def test_sigint_stops_with_one_line_and_keeps_finished_seeds(tmp_path, runs):
    config = write_experiment(tmp_path, "small", tmp_path / "out")
    slow = tmp_path / "slow.yaml"
    slow.write_text(f"extends: {BASE9}\nname: slow\noutput: {tmp_path / 'out'}\n{SLOW}")
    rdir = run_dir(config)
    run = runs([config, slow], 1, tmp_path)
    run.wait_until(lambda: seed_files(rdir), what="the first seed file")
    kept = seed_files(rdir)
    run.kill_group(signal.SIGINT)  # what Ctrl-C in a terminal does
    assert run.wait() == 130, (run.stdout, run.stderr)
    check_not_finished(run_dir(slow))
    err = run.stderr
    assert "Traceback" not in err + run.stdout
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("seatopt: interrupted"), err
    for p in kept:
        assert p.is_file() and p.with_suffix(".history.parquet").is_file()
    assert set(kept) <= set(finished_seeds(load_experiment(config)).values())
    check_nothing_half_written(tmp_path / "out")
    if len(seed_files(rdir)) < len(SEEDS):
        check_not_finished(rdir)


# ---------------------------------------------------------------------- several processes

def write_cells(folder: Path, n: int = 2) -> list[Path]:
    return [write_experiment(folder, name, folder / "out", obj, seeds=CELL_SEEDS)
            for name, obj in list(CELLS.items())[:n]]


def any_seed_file(configs: list[Path]):
    dirs = [run_dir(c) for c in configs]
    return lambda: any(seed_files(d) for d in dirs)


def test_sigkill_of_the_process_group_with_two_workers_then_resume(tmp_path, runs, cell_reference):
    configs = write_cells(tmp_path)
    run = runs(configs, 2, tmp_path)
    run.wait_until(any_seed_file(configs), what="the first seed file")
    run.kill_group(signal.SIGKILL)
    assert run.wait() == -signal.SIGKILL
    for c in configs:
        check_not_finished(run_dir(c))
    check_nothing_half_written(tmp_path / "out")

    rerun(configs, 2, tmp_path)
    check_nothing_half_written(tmp_path / "out")
    for c in configs:  # parallel, interrupted and resumed == serial, uninterrupted
        rdir = run_dir(c)
        assert_same_results(rdir, cell_reference[rdir.parent.name])


def test_workers_do_not_outlive_a_killed_parent(tmp_path, runs):
    configs = write_cells(tmp_path)
    run = runs(configs, 2, tmp_path)
    run.wait_until(any_seed_file(configs), what="the first seed file")
    assert len(run.group_alive()) >= 2  # the parent and its workers
    run.proc.send_signal(signal.SIGKILL)  # the parent alone (an OOM kill, `kill -9 <pid>`)
    assert run.wait() == -signal.SIGKILL
    t0 = time.monotonic()
    while run.group_alive() and time.monotonic() - t0 < 3:
        time.sleep(0.1)
    assert run.group_alive() == [], "worker processes outlived the killed parent"


@pytest.mark.slow
def test_sigint_of_the_process_group_with_two_workers(tmp_path, runs):
    configs = write_cells(tmp_path)
    run = runs(configs, 2, tmp_path)
    run.wait_until(any_seed_file(configs), what="the first seed file")
    run.kill_group(signal.SIGINT)  # Ctrl-C: the whole foreground group gets SIGINT
    assert run.wait() == 130
    assert "Traceback" not in run.stderr + run.stdout
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("seatopt: interrupted"), run.stderr
    check_nothing_half_written(tmp_path / "out")
    t0 = time.monotonic()
    while run.group_alive() and time.monotonic() - t0 < 10:
        time.sleep(0.1)
    assert run.group_alive() == []


@pytest.mark.slow
def test_sigint_of_the_parent_with_two_workers_stops_the_work(tmp_path, runs):
    configs = write_cells(tmp_path, 3)  # the third is queued in the pool when the first seeds end
    run = runs(configs, 2, tmp_path)
    run.wait_until(any_seed_file(configs), what="the first seed file")
    run.proc.send_signal(signal.SIGINT)
    assert run.wait() == 130
    assert "Traceback" not in run.stderr
    finished = [len(seed_files(run_dir(c))) for c in configs]
    assert sum(finished) < len(CELL_SEEDS) * len(configs), f"all cells ran to the end: {finished}"


# ------------------------------------------------------------------ a worker stopped mid-write

def _write_slowly(path: str, report) -> None:
    """A pool task caught inside an atomic write: it says so, then waits to be stopped."""
    from seatopt.io import atomic_open

    with atomic_open(path) as fh:
        fh.write(b"partial")
        report({"writing": os.getpid()})
        time.sleep(60)


class _StopNow(Exception):  # noqa: N818 - a control-flow signal, not an error
    pass


def test_a_worker_stopped_inside_an_atomic_write_leaves_no_temporary_file(tmp_path):
    """The parent stops its workers (Ctrl-C, an error, a closed pipe) with SIGTERM; a worker
    in the middle of writing a seed file unwinds, its temporary file is removed, and it has
    exited when ``run`` raises (found as a ``.seed-0002.parquet.*.tmp`` left by
    test_a_closed_pipe_keeps_every_finished_seed with 2 workers)."""
    from seatopt.run.executors import ProcessExecutor

    target = tmp_path / "seeds" / "seed-0000.parquet"
    pids = []

    def on_event(event):
        if "writing" in event:
            pids.append(event["writing"])
            raise _StopNow

    with pytest.raises(_StopNow):
        for _ in ProcessExecutor(1).run([(_write_slowly, (str(target),))], on_event):
            pass
    assert pids
    assert not target.exists()
    assert not list(target.parent.iterdir()), "temporary file left"
    with pytest.raises(ProcessLookupError):  # the worker has exited (and was reaped)
        os.kill(pids[0], 0)
