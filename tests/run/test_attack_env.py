"""Attack suite, failing environments: devices and FIFOs as outputs, a full disk, a
file-size limit, stdout on /dev/full or a closed pipe, concurrent runs into one folder,
another code version, damaged seed files. Each gives one line and a non-zero exit (or a
one-line notice and a healed run), no traceback, nothing partial, every finished seed kept.
"""

from __future__ import annotations

import errno
import json
import os
import resource
import shutil
import socket
import stat
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from helpers import assert_error_line
from helpers.attack import CELL, SEEDS, no_partial_files, run_cli, same_results, seatopt_cmd, set_args, small

from seatopt.cli import main
from seatopt.io import provenance
from seatopt.run.lock import locked
from seatopt.run.runner import Job, finished_seeds, run_jobs


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """The shipped cell at a reduced budget, uninterrupted, in-process."""
    root = tmp_path_factory.mktemp("env-ref")
    exps = run_jobs([Job(CELL, overrides=small(root / "runs"), seeds=SEEDS)], workers=1, progress=None)
    return exps[0].folder


def job(out: Path, seeds=SEEDS) -> Job:
    return Job(CELL, overrides=small(out), seeds=tuple(seeds))


def one_line(rc: int, err: str, status: int = 2) -> str:
    return assert_error_line(rc, err, status=status, prefix="seatopt:")  # status 1 and 141 too


# --------------------------------------------------------------------------- outputs that are not files

def _fifo(tmp: Path) -> Path:
    os.mkfifo(tmp / "fifo")
    return tmp / "fifo"


def _sock(tmp: Path) -> Path:
    s = socket.socket(socket.AF_UNIX)
    s.bind(str(tmp / "sock"))
    return tmp / "sock"


def _link_to_null(tmp: Path) -> Path:
    (tmp / "null-link").symlink_to("/dev/null")
    return tmp / "null-link"


def _dir(tmp: Path) -> Path:
    (tmp / "d").mkdir()
    return tmp / "d"


OUTPUTS = {"dev-full": lambda t: Path("/dev/full"), "dev-null": lambda t: Path("/dev/null"),
           "dev-zero": lambda t: Path("/dev/zero"), "fifo": _fifo, "socket": _sock,
           "symlink-to-dev-null": _link_to_null, "directory": _dir}


@pytest.mark.parametrize("what", list(OUTPUTS))
def test_curves_refuses_an_output_that_is_not_a_regular_file(what, tmp_path, capsys):
    target = OUTPUTS[what](tmp_path)
    mode = os.stat(target).st_mode
    rc = main(["curves", "harsha9", "--out", str(target)])
    line = one_line(rc, capsys.readouterr().err)
    assert "regular file" in line or "directory" in line, line
    assert os.stat(target).st_mode == mode, "the output was replaced"
    assert not [p for p in tmp_path.rglob("*.tmp")]


@pytest.mark.parametrize("what", ["dev-null", "fifo", "socket"])
def test_run_refuses_an_output_folder_that_is_not_a_folder(what, tmp_path, capsys):
    target = OUTPUTS[what](tmp_path)
    rc = main(["run", CELL, "--workers", "1", *set_args(target)])
    assert "output folder cannot be written" in one_line(rc, capsys.readouterr().err)
    assert stat.S_ISDIR(os.stat(tmp_path).st_mode) and not stat.S_ISREG(os.stat(target).st_mode)


# --------------------------------------------------------------------------- a full disk

class FullDisk:
    """``os.fsync`` fails with ENOSPC from the n-th call on (what a full disk does to the
    last write of a file)."""

    def __init__(self, monkeypatch, after: int = 0):
        self.calls, self.after = 0, after
        real = os.fsync

        def fsync(fd):
            self.calls += 1
            if self.calls > self.after:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            return real(fd)

        monkeypatch.setattr(os, "fsync", fsync)


def test_curves_on_a_full_disk(tmp_path, capsys, monkeypatch):
    FullDisk(monkeypatch)
    rc = main(["curves", "harsha9", "--out", str(tmp_path / "c.parquet")])
    assert "No space left on device" in one_line(rc, capsys.readouterr().err)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("after", [0, pytest.param(1, marks=pytest.mark.slow), 3,
                                   pytest.param(8, marks=pytest.mark.slow), 9,
                                   pytest.param(10, marks=pytest.mark.slow)])
def test_run_on_a_disk_that_fills_up_then_resume(after, tmp_path, capsys, monkeypatch, reference):
    """The disk fills after ``after`` files: during the seeds (0-7: 4 seeds x 2 files,
    history first; after 3 the second seed's history is written and its seed file fails)
    or the assembly (8-10). One line, nothing partial (no history without its seed file),
    no run.json; freed, the rerun completes and equals the uninterrupted run."""
    full = FullDisk(monkeypatch, after)
    rc = main(["run", CELL, "--seeds", "0:4", "--workers", "1", *set_args(tmp_path / "runs")])
    assert "No space left on device" in one_line(rc, capsys.readouterr().err)
    no_partial_files(tmp_path)
    rdir = tmp_path / "runs" / reference.parent.name / reference.name
    assert not (rdir / "run.json").exists()
    assert len(finished_seeds(job(tmp_path / "runs").resolve())) == min(after // 2, 4)
    monkeypatch.setattr(os, "fsync", os.fdatasync)  # space again
    assert full.calls > after
    assert main(["run", CELL, "--seeds", "0:4", "--workers", "1", *set_args(tmp_path / "runs")]) == 0
    capsys.readouterr()
    same_results(rdir, reference)


# --------------------------------------------------------------------------- a file-size limit

def _fsize(limit: int):
    return lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))


def test_curves_beyond_the_file_size_limit(tmp_path):
    proc = subprocess.run(seatopt_cmd("curves", "harsha9", "--out", str(tmp_path / "c.parquet")),
                          cwd=tmp_path, capture_output=True, text=True, timeout=120,
                          preexec_fn=_fsize(4096))
    assert "File too large" in one_line(proc.returncode, proc.stderr)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_run_beyond_the_file_size_limit_then_resume(tmp_path, reference):
    proc = subprocess.run(seatopt_cmd("run", CELL, "--workers", "1", "--seeds", "0:4",
                                      *set_args(tmp_path / "runs")),
                          cwd=tmp_path, capture_output=True, text=True, timeout=300,
                          preexec_fn=_fsize(60_000))  # seed files fit, curves.parquet does not
    assert "File too large" in one_line(proc.returncode, proc.stderr)
    no_partial_files(tmp_path)
    rdir = tmp_path / "runs" / reference.parent.name / reference.name
    assert len(list((rdir / "seeds").glob("seed-????.parquet"))) == 4  # every finished seed kept
    assert not (rdir / "run.json").exists()
    again = run_cli(["run", CELL, "--workers", "1", "--seeds", "0:4", *set_args(tmp_path / "runs")], tmp_path)
    assert again.returncode == 0, again.stderr
    assert "running" not in again.stdout  # nothing recomputed
    same_results(rdir, reference)


# --------------------------------------------------------------------------- stdout that fails

def test_describe_with_stdout_on_dev_full(tmp_path):
    with open("/dev/full", "w") as full:
        proc = subprocess.run(seatopt_cmd("describe", "harsha9"), stdout=full, stderr=subprocess.PIPE,
                              text=True, timeout=120)
    assert "No space left on device" in one_line(proc.returncode, proc.stderr, status=1)


@pytest.mark.slow
def test_run_with_stdout_on_dev_full_keeps_the_finished_seeds(tmp_path, reference):
    with open("/dev/full", "w") as full:
        proc = subprocess.run(seatopt_cmd("run", CELL, "--workers", "1", "--seeds", "0:4",
                                          *set_args(tmp_path / "runs")),
                              stdout=full, stderr=subprocess.PIPE, text=True, timeout=300, cwd=tmp_path)
    one_line(proc.returncode, proc.stderr, status=1)
    no_partial_files(tmp_path)
    rdir = tmp_path / "runs" / reference.parent.name / reference.name
    again = run_cli(["run", CELL, "--workers", "1", "--seeds", "0:4", *set_args(tmp_path / "runs")], tmp_path)
    assert again.returncode == 0, again.stderr
    same_results(rdir, reference)


def status_every(seconds: float, *args: str) -> list[str]:
    """The command, its plain status lines every ``seconds`` (seatopt.run.progress.STATUS_EVERY_S)."""
    return [sys.executable, "-c", f"import sys; import seatopt.run.progress as p; "
            f"p.STATUS_EVERY_S = {seconds}; from seatopt.cli import main; sys.exit(main())", *args]


@pytest.mark.parametrize("first", ["seed-line", "status-line"])
@pytest.mark.parametrize("workers", ["1", pytest.param("2", marks=pytest.mark.slow)])
def test_a_closed_pipe_keeps_every_finished_seed(workers, first, tmp_path):
    """Output read up to its first line, then the pipe closed (``| head -1``): the run
    stops with one line and status 141, nothing partial; every seed that finished is kept
    and is not run again by the rerun, which completes.

    The first write into the closed pipe is a seed's line, or a status line: left to the
    clock (a status line every 30 s), a run slowed by load past 30 s before its seeds
    finished failed on the status line, with no seed finished (the test flaked). Each
    order is now chosen by the status lines' interval: never, or at once."""
    other = CELL.replace("headrest10", "harsha9")
    args = ["run", CELL, *([other] if workers == "2" else []), "--workers", workers, "--seeds", "0:4",
            *set_args(tmp_path / "runs", **{"optimizer.max_generations": 40})]
    cmd = status_every(1e9 if first == "seed-line" else 0.0, *args)
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    line = proc.stdout.readline()
    assert line.startswith(b"running")
    proc.stdout.close()
    err = proc.stderr.read().decode()
    rc = proc.wait(timeout=300)
    assert "broken pipe" in one_line(rc, err, status=141)
    no_partial_files(tmp_path)
    rdir = Job(CELL, overrides=small(tmp_path / "runs", **{"optimizer.max_generations": 40}),
               seeds=SEEDS).resolve().run_dir
    kept = {p: p.stat().st_mtime_ns for p in (rdir / "seeds").glob("*.parquet")} if rdir.exists() else {}
    if workers == "1":
        # The four seeds stop together (generation 40): the pipe fails on the first one's
        # message, and the other three, finished beside it, must be kept too. A status
        # line fails at the first generation, before any seed has finished.
        assert len(kept) == (8 if first == "seed-line" else 0), sorted(p.name for p in kept)
    again = run_cli(args, tmp_path)
    assert again.returncode == 0, again.stderr
    if workers == "1" and first == "seed-line":
        assert "running" not in again.stdout, again.stdout  # nothing to recompute
    for p, mtime in kept.items():
        assert p.stat().st_mtime_ns == mtime, f"{p.name} was recomputed although it had finished"


# --------------------------------------------------------------------------- concurrent runs

def test_a_run_into_a_busy_folder_stops_before_any_work(tmp_path, capsys, reference):
    rdir = tmp_path / "runs" / reference.parent.name / reference.name
    with locked([rdir]):
        rc = main(["run", CELL, "--workers", "1", "--seeds", "0:4", *set_args(tmp_path / "runs")])
        line = one_line(rc, capsys.readouterr().err)
    assert f"pid {os.getpid()}" in line and "nothing was done" in line
    assert not (rdir / "seeds").exists()
    assert main(["run", CELL, "--workers", "1", "--seeds", "0:4", *set_args(tmp_path / "runs")]) == 0
    capsys.readouterr()
    assert not (rdir / ".lock").exists()
    same_results(rdir, reference)


def test_a_stale_lock_file_of_a_killed_run_does_not_block(tmp_path, capsys, reference):
    rdir = tmp_path / "runs" / reference.parent.name / reference.name
    rdir.mkdir(parents=True)
    (rdir / ".lock").write_text("12345\n")  # left by a SIGKILLed run: a file, no lock
    assert main(["run", CELL, "--workers", "1", "--seeds", "0:4", *set_args(tmp_path / "runs")]) == 0
    capsys.readouterr()
    same_results(rdir, reference)


def test_two_concurrent_runs_of_one_experiment_never_mix(tmp_path, reference):
    """Started together: one runs, the other refuses in one line (or, started after the
    first finished, reuses its seeds). The folder then equals the uninterrupted run."""
    args = ["run", CELL, "--workers", "1", "--seeds", "0:4", *set_args(tmp_path / "runs")]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    procs = [subprocess.Popen(seatopt_cmd(*args), cwd=tmp_path, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, env=env) for _ in range(2)]
    results = [(p.wait(timeout=300), *p.communicate()) for p in procs]
    codes = sorted(r[0] for r in results)
    assert codes[0] == 0, results
    for rc, _out, err in results:
        assert "Traceback" not in err
        if rc:
            assert rc == 2 and "another seatopt process" in one_line(rc, err), err
    rdir = tmp_path / "runs" / reference.parent.name / reference.name
    same_results(rdir, reference)
    no_partial_files(tmp_path)


@pytest.mark.slow
def test_concurrent_runs_of_different_experiments_share_an_output_root(tmp_path, reference):
    other = CELL.replace("headrest10", "harsha9")
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    procs = [subprocess.Popen(seatopt_cmd("run", c, "--workers", "1", "--seeds", "0:4",
                                          *set_args(tmp_path / "runs")),
                              cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              env=env)
             for c in (CELL, other)]
    for p in procs:
        assert p.wait(timeout=300) == 0, p.communicate()[1]
    same_results(tmp_path / "runs" / reference.parent.name / reference.name, reference)


# --------------------------------------------------------------------------- code identity

def test_other_code_gives_a_new_run_folder_and_keeps_the_old(tmp_path, capsys, monkeypatch, reference):
    out = tmp_path / "runs"
    shutil.copytree(reference.parent.parent, out)
    old = out / reference.parent.name / reference.name
    stamps = {p: p.stat().st_mtime_ns for p in old.rglob("*")}
    upgraded = {**provenance.code_identity(), "source": "0123456789abcdef"}
    monkeypatch.setattr(provenance, "code_identity", lambda: upgraded)
    exp = job(out).resolve()
    assert exp.hash != reference.name
    assert exp.config_hash == json.loads((old / "run.json").read_text())["config_hash"]
    # seeds of the old code copied into the new folder are not reused
    shutil.copytree(old / "seeds", exp.run_dir / "seeds")
    progress: list[str] = []
    run_jobs([job(out)], workers=1, progress=progress.append)
    notices = [m for m in progress if m.startswith("notice:")]
    assert len(notices) == 4 and all("another run id" in m for m in notices), progress
    assert any("running 4 seed(s)" in m for m in progress)
    assert {p: p.stat().st_mtime_ns for p in old.rglob("*")} == stamps, "the old run folder changed"
    run = json.loads((exp.run_dir / "run.json").read_text())
    assert run["code"] == upgraded and run["run_id"] == exp.hash


@pytest.mark.parametrize("part", ["python", "numpy", "scipy", "pymoo", "cma", "seatopt", "source"])
def test_every_part_of_the_code_identity_moves_the_run_id(part, tmp_path, monkeypatch):
    base = job(tmp_path).resolve().hash
    ident = {**provenance.code_identity(), part: "other"}
    monkeypatch.setattr(provenance, "code_identity", lambda: ident)
    assert job(tmp_path).resolve().hash != base


def test_the_source_hash_covers_the_numerical_code():
    files = {p.relative_to(provenance.PACKAGE).as_posix()
             for sub in provenance.NUMERIC_SUBPACKAGES for p in (provenance.PACKAGE / sub).rglob("*.py")}
    for f in ("model/core.py", "model/response.py", "optimize/ga.py", "design/problem.py", "run/runner.py"):
        assert f in files
    assert "cli.py" not in files and "plots.py" not in files


# --------------------------------------------------------------------------- damaged seed files

def _truncate_half(p: Path) -> None:
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])


def _empty(p: Path) -> None:
    p.write_bytes(b"")


def _flip_middle(p: Path) -> None:
    b = bytearray(p.read_bytes())
    for i in range(len(b) // 4, 3 * len(b) // 4):
        b[i] ^= 0xFF
    p.write_bytes(bytes(b))


def _garbage(p: Path) -> None:
    p.write_bytes(os.urandom(p.stat().st_size))


def _altered_number(p: Path) -> None:
    """Still a valid Parquet file with the original metadata, one number changed."""
    t = pq.read_table(p)
    df = t.to_pandas()
    col = "objective" if "objective" in df else "best"
    df.loc[0, col] = df.loc[0, col] * (1 + 1e-15) + 1e-300
    table = pa.Table.from_pandas(df, preserve_index=False)
    pq.write_table(table.replace_schema_metadata(t.schema.metadata), p)


def _no_metadata(p: Path) -> None:
    pq.write_table(pq.read_table(p).replace_schema_metadata({}), p)


def _other_seed(p: Path) -> None:
    src = p.with_name(p.name.replace("0001", "0000"))
    shutil.copy(src, p)


def _directory(p: Path) -> None:
    p.unlink()
    p.mkdir()


DAMAGE = {"truncated": _truncate_half, "empty": _empty, "flipped-bytes": _flip_middle,
          "random-bytes": _garbage, "altered-number": _altered_number, "no-metadata": _no_metadata,
          "another-seeds-file": _other_seed}


FAST_DAMAGE = ("truncated", "altered-number", "another-seeds-file")


@pytest.mark.parametrize("which", ["seed", pytest.param("history", marks=pytest.mark.slow)])
@pytest.mark.parametrize("damage", [d if d in FAST_DAMAGE else pytest.param(d, marks=pytest.mark.slow)
                                    for d in DAMAGE])
def test_a_damaged_seed_file_heals(damage, which, tmp_path, reference):
    out = tmp_path / "runs"
    shutil.copytree(reference.parent.parent, out)
    rdir = out / reference.parent.name / reference.name
    target = rdir / "seeds" / ("seed-0001.parquet" if which == "seed" else "seed-0001.history.parquet")
    DAMAGE[damage](target)
    progress: list[str] = []
    run_jobs([job(out)], workers=1, progress=progress.append)
    notices = [m for m in progress if m.startswith("notice:")]
    assert len(notices) == 1 and "seed 1: damaged seed file seed-0001.parquet" in notices[0], progress
    assert any("running 1 seed(s)" in m for m in progress), progress
    same_results(rdir, reference)
    progress.clear()
    run_jobs([job(out)], workers=1, progress=progress.append)
    assert progress == [], "a healed run was healed again"


def test_a_damaged_seed_file_heals_from_the_cli_with_one_notice(tmp_path, capsys, reference):
    out = tmp_path / "runs"
    shutil.copytree(reference.parent.parent, out)
    rdir = out / reference.parent.name / reference.name
    _truncate_half(rdir / "seeds" / "seed-0002.parquet")
    for _ in range(2):  # the damage is reported once, not on every rerun
        assert main(["run", CELL, "--workers", "1", "--seeds", "0:4", *set_args(out)]) == 0
    out_text, err = capsys.readouterr()
    assert out_text.count("notice:") == 1 and "Traceback" not in out_text + err
    assert (rdir / "seeds" / "seed-0002.parquet.damaged").is_file()  # set aside, not deleted
    same_results(rdir, reference)


def test_a_seed_file_replaced_by_a_directory(tmp_path, capsys, reference):
    out = tmp_path / "runs"
    shutil.copytree(reference.parent.parent, out)
    rdir = out / reference.parent.name / reference.name
    _directory(rdir / "seeds" / "seed-0003.parquet")
    rc = main(["run", CELL, "--workers", "1", "--seeds", "0:4", *set_args(out)])
    out_text, err = capsys.readouterr()
    assert "Traceback" not in err
    if rc:  # the atomic rename cannot replace a directory: one line, exit 2
        one_line(rc, err)
    else:
        same_results(rdir, reference)


def test_heal_sets_aside_files_of_the_current_seeds_only(tmp_path, reference):
    out = tmp_path / "runs"
    shutil.copytree(reference.parent.parent, out)
    rdir = out / reference.parent.name / reference.name
    _truncate_half(rdir / "seeds" / "seed-0003.parquet")
    run_jobs([job(out, seeds=(0, 1))], workers=1, progress=None)
    assert (rdir / "seeds" / "seed-0003.parquet").is_file()  # not part of this run: untouched
    assert pd.read_parquet(rdir / "optima.parquet")["seed"].tolist() == [0, 1]
