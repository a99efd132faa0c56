"""Attack suite, the run folder's lock: a ``.lock`` that is a symlink (to a file, dangling,
to a folder), a folder, a FIFO or a socket is refused in one line without touching what it
points at; ``--fresh`` (``run``, ``run_experiment(fresh=True)``, ``table11``) takes the lock
before it deletes anything, so a busy folder is refused (exit 2) with every file kept; a
run folder (or its ``seeds``) planted as a symlink to a folder elsewhere is refused before
anything is written or deleted there.
"""

from __future__ import annotations

import os
import socket
from pathlib import Path

import pytest
from helpers import assert_error_line
from helpers.attack import CELL, SEEDS, set_args, small

from seatopt.cli import main
from seatopt.config import paths
from seatopt.design.experiment import load_experiment
from seatopt.errors import SeatoptError
from seatopt.run.lock import RunFolderBusyError, locked
from seatopt.run.runner import Job, run_experiment
from seatopt.studies.pareto import pareto
from seatopt.studies.study_spec import load_study


def run_dir(out: Path) -> Path:
    return Job(CELL, overrides=small(out), seeds=SEEDS).resolve().run_dir


def _link_to_file(rdir: Path, tmp: Path) -> Path:
    (tmp / "precious.txt").write_text("precious\n")
    (rdir / ".lock").symlink_to(tmp / "precious.txt")
    return tmp / "precious.txt"


def _dangling(rdir: Path, tmp: Path) -> Path:
    (rdir / ".lock").symlink_to(tmp / "created-elsewhere")
    return tmp / "created-elsewhere"


def _link_to_dir(rdir: Path, tmp: Path) -> Path:
    (tmp / "elsewhere").mkdir()
    (rdir / ".lock").symlink_to(tmp / "elsewhere")
    return tmp / "elsewhere"


def _dir(rdir: Path, tmp: Path) -> Path:
    (rdir / ".lock").mkdir()
    return rdir / ".lock"


def _fifo(rdir: Path, tmp: Path) -> Path:
    os.mkfifo(rdir / ".lock")
    return rdir / ".lock"


def _sock(rdir: Path, tmp: Path) -> Path:
    s = socket.socket(socket.AF_UNIX)
    s.bind(str(rdir / ".lock"))
    s.close()
    return rdir / ".lock"


LOCKS = {"symlink-to-a-file": _link_to_file, "dangling-symlink": _dangling,
         "symlink-to-a-folder": _link_to_dir, "folder": _dir, "fifo": _fifo, "socket": _sock}


def _state(p: Path):
    if not os.path.lexists(p):
        return None
    st = os.lstat(p)
    return (st.st_mode, st.st_size, st.st_mtime_ns, p.read_bytes() if p.is_file() else None)


@pytest.mark.parametrize("what", list(LOCKS))
def test_a_lock_that_is_not_a_regular_file_is_refused_untouched(what, tmp_path):
    rdir = tmp_path / "runs" / "x" / "id"
    rdir.mkdir(parents=True)
    target = LOCKS[what](rdir, tmp_path)
    before = _state(target)
    with pytest.raises(SeatoptError, match=r"\.lock.*not a regular file"), locked([rdir]):
        pytest.fail("the lock was taken")
    assert _state(target) == before, "the lock's target was touched"
    assert os.path.lexists(rdir / ".lock"), "the refused .lock was removed"


@pytest.mark.parametrize("what", ["symlink-to-a-file", "dangling-symlink", "fifo"])
def test_run_refuses_a_lock_that_is_not_a_regular_file(what, tmp_path, capsys):
    rdir = run_dir(tmp_path / "runs")
    rdir.mkdir(parents=True)
    target = LOCKS[what](rdir, tmp_path)
    before = _state(target)
    rc = main(["run", CELL, "--workers", "1", "--seeds", "0:4", *set_args(tmp_path / "runs")])
    assert_error_line(rc, capsys.readouterr().err, ".lock", "not a regular file")
    assert _state(target) == before
    assert not (rdir / "seeds").exists(), "work was done"


# --------------------------------------------------------------------------- --fresh takes the lock first

def _finished(rdir: Path) -> list[Path]:
    """A folder with files an earlier run left (their content does not matter here)."""
    (rdir / "seeds").mkdir(parents=True)
    files = [rdir / "seeds" / "seed-0000.parquet", rdir / "run.json"]
    for f in files:
        f.write_text("kept\n")
    return files


def test_run_fresh_into_a_busy_folder_deletes_nothing(tmp_path, capsys):
    rdir = run_dir(tmp_path / "runs")
    files = _finished(rdir)
    with locked([rdir]):
        rc = main(["run", CELL, "--fresh", "--workers", "1", "--seeds", "0:4",
                   *set_args(tmp_path / "runs")])
        line = assert_error_line(rc, capsys.readouterr().err, "another seatopt process")
        assert f"pid {os.getpid()}" in line
        assert (rdir / ".lock").is_file(), "the holder's lock was deleted"
        assert all(f.read_text() == "kept\n" for f in files), "a busy folder was deleted"


def test_run_experiment_fresh_into_a_busy_folder_deletes_nothing(tmp_path):
    rdir = run_dir(tmp_path / "runs")
    files = _finished(rdir)
    with locked([rdir]):
        with pytest.raises(RunFolderBusyError):
            run_experiment(CELL, seeds=SEEDS, overrides=small(tmp_path / "runs"), fresh=True,
                           progress=None)
        assert (rdir / ".lock").is_file()
        assert all(f.read_text() == "kept\n" for f in files)


def test_table11_fresh_into_a_busy_folder_deletes_nothing(tmp_path, capsys):
    study, _ = load_study("table11")
    name = study.experiments()[0]
    rdir = Job(str(paths.resolve(name, "experiments")), overrides={"output": str(tmp_path / "runs")},
               seeds=(0,)).resolve().run_dir
    files = _finished(rdir)
    with locked([rdir]):
        rc = main(["table11", "--fresh", "--seeds", "0:1", "--workers", "1",
                   "--runs-root", str(tmp_path / "runs"), "--out", str(tmp_path / "study")])
        assert_error_line(rc, capsys.readouterr().err, "another seatopt process")
        assert all(f.read_text() == "kept\n" for f in files)
    assert not (tmp_path / "study").exists()


def test_fresh_keeps_the_lock_and_recomputes(tmp_path, capsys):
    """Not busy: --fresh deletes the old files under the lock (none survives) and runs."""
    rdir = run_dir(tmp_path / "runs")
    (rdir / "seeds").mkdir(parents=True)
    (rdir / "seeds" / "stale.txt").write_text("old\n")
    rc = main(["run", CELL, "--fresh", "--workers", "1", "--seeds", "0:4", *set_args(tmp_path / "runs")])
    assert rc == 0, capsys.readouterr().err
    assert not (rdir / "seeds" / "stale.txt").exists()
    assert len(list((rdir / "seeds").glob("seed-*.history.parquet"))) == 4
    assert not (rdir / ".lock").exists()


# --------------------------------------------------------------------------- a symlinked run folder

def _tree(p: Path) -> dict[str, tuple]:
    return {str(f.relative_to(p)): _state(f) for f in sorted(p.rglob("*"))}


@pytest.mark.parametrize("where", ["run-folder", "seeds-folder"])
@pytest.mark.parametrize("fresh", [False, True], ids=["resume", "fresh"])
def test_a_symlinked_run_folder_is_refused_before_anything_is_written(where, fresh, tmp_path, capsys):
    """``runs/<experiment>/<id>`` (or its ``seeds``) planted as a symlink to a folder outside
    the output tree: followed, the run wrote its lock and seeds there, and ``--fresh``
    deleted what the folder held."""
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "precious.txt").write_text("precious\n")
    rdir = run_dir(tmp_path / "runs")
    if where == "run-folder":
        rdir.parent.mkdir(parents=True)
        rdir.symlink_to(outside)
    else:
        rdir.mkdir(parents=True)
        (rdir / "seeds").symlink_to(outside)
    before = _tree(outside)
    rc = main(["run", CELL, "--workers", "1", "--seeds", "0:4", *set_args(tmp_path / "runs"),
               *(["--fresh"] if fresh else [])])
    assert_error_line(rc, capsys.readouterr().err, "symlink", str(outside))
    assert _tree(outside) == before, "the folder outside the output tree was touched"


def test_a_symlinked_run_folder_is_refused_by_every_writer(tmp_path):
    """The lock (every run, sweep and table11 takes it) and the API refuse it too."""
    outside = tmp_path / "outside"
    outside.mkdir()
    rdir = run_dir(tmp_path / "runs")
    rdir.parent.mkdir(parents=True)
    rdir.symlink_to(outside)
    with pytest.raises(SeatoptError, match="symlink"), locked([rdir], fresh=True):
        pytest.fail("the lock was taken")
    with pytest.raises(SeatoptError, match="symlink"):
        run_experiment(CELL, seeds=SEEDS, overrides=small(tmp_path / "runs"), progress=None)
    front = load_experiment("harsha9_pareto_rms", overrides={"output": str(tmp_path / "runs")})
    front.run_dir.parent.mkdir(parents=True)
    front.run_dir.symlink_to(outside)
    with pytest.raises(SeatoptError, match="symlink"):
        pareto([front], progress=None)
    assert list(outside.iterdir()) == []
