"""Attack suite, output paths: nothing outside the output folder is ever written. An
``--out`` (or ``output``) that is a dangling symlink or a symlink loop is refused in one
line by every command that would write there, ``validate`` included, before any work and
creating nothing; every name that becomes part of a path (a comfort spec's ``name``, a
run's recorded ``experiment``, an experiment's or sweep's ``name``) is checked as a folder
name, so ``..`` and ``/`` never climb out of the output root.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from helpers import assert_error_line
from helpers.attack import CELL, set_args, small

from seatopt.cli import main
from seatopt.run.runner import run_experiment

ROOT = Path(__file__).resolve().parents[2]


def _dangling(tmp: Path) -> Path:
    (tmp / "out").symlink_to(tmp / "nowhere")
    return tmp / "out"


def _loop(tmp: Path) -> Path:
    (tmp / "out").symlink_to(tmp / "loop")
    (tmp / "loop").symlink_to(tmp / "out")
    return tmp / "out"


def _dangling_on_the_path(tmp: Path) -> Path:
    (tmp / "a").symlink_to(tmp / "nowhere")
    return tmp / "a" / "b"


LINKS = {"dangling": _dangling, "loop": _loop, "dangling-parent": _dangling_on_the_path}


def snapshot(tmp: Path) -> dict[str, tuple]:
    out = {}
    for p in tmp.rglob("*"):
        st = os.lstat(p)
        out[str(p)] = (st.st_mode, st.st_size, st.st_mtime_ns)
    return out


COMMANDS = {
    "validate": lambda o: ["validate", CELL, "--set", f"output={o}"],
    "run": lambda o: ["run", CELL, "--workers", "1", "--seeds", "0:2", *set_args(o)],
    "sweep": lambda o: ["sweep", "w1w2", "--out", str(o), "--workers", "1", "--seeds", "1",
                        "--set", "optimizer.max_generations=2"],
    "table11": lambda o: ["table11", "--seeds", "0:1", "--workers", "1", "--out", str(o),
                          "--runs-root", str(o)],
    "table11-study-folder": lambda o: ["table11", "--seeds", "0:1", "--workers", "1", "--out", str(o),
                                       "--runs-root", str(Path(o).parent / "runs")],
    "ride": lambda o: ["ride", "harsha9", "--comfort", "white_zx", "--duration", "2", "--out", str(o)],
}


@pytest.mark.parametrize("link", list(LINKS))
@pytest.mark.parametrize("command", list(COMMANDS))
def test_an_output_that_is_a_broken_symlink_is_refused_before_any_work(command, link, tmp_path, capsys,
                                                                       monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = LINKS[link](tmp_path)
    before = snapshot(tmp_path)
    rc = main(COMMANDS[command](out))
    line = assert_error_line(rc, capsys.readouterr().err, "output folder cannot be written")
    assert ("dangling" in line) if link.startswith("dangling") else ("symbolic links" in line), line
    assert snapshot(tmp_path) == before, "something was created or changed before the refusal"


# --------------------------------------------------------------------------- names that become paths

def test_a_comfort_spec_name_that_climbs_is_refused(tmp_path, capsys, monkeypatch):
    """Held before this round (checked at ride's default folder); kept as a regression."""
    work = tmp_path / "a" / "b" / "c" / "d"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    spec = (ROOT / "configs" / "comfort" / "white_zx.yaml").read_text()
    lines = [ln if not ln.startswith("name:") else "name: ../../../../esc" for ln in spec.splitlines()]
    (work / "cs.yaml").write_text("\n".join(lines) + "\n")
    rc = main(["ride", "harsha9", "--comfort", "cs.yaml", "--duration", "2"])
    assert_error_line(rc, capsys.readouterr().err, "'../../../../esc'", "cannot name a folder", "--out")
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a", "b", "c", "cs.yaml", "d"]


@pytest.fixture(scope="module")
def stored_run(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("paths-run")
    r = run_experiment(CELL, seeds=[0, 1], overrides=small(root / "runs"), progress=None)
    return r.folder


@pytest.mark.parametrize("name", ["../../../esc", "/tmp/esc", "a/b", "..", ""])
def test_a_run_json_experiment_that_climbs_is_refused_by_ride(name, stored_run, tmp_path, capsys,
                                                             monkeypatch):
    """Held before this round (ride checks the recorded name); kept as a regression."""
    work = tmp_path / "a" / "b" / "c"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    run = tmp_path / "run"
    import shutil

    shutil.copytree(stored_run, run)
    info = json.loads((run / "run.json").read_text())
    info["experiment"] = name
    (run / "run.json").write_text(json.dumps(info))
    rc = main(["ride", str(run), "--comfort", "white_zx", "--duration", "2"])
    assert_error_line(rc, capsys.readouterr().err, "cannot name a folder", "--out")
    assert not (tmp_path / "esc").exists() and not list(work.rglob("*"))


@pytest.mark.parametrize("name", ["../esc", "a/b", ".."])
def test_an_experiment_or_sweep_name_that_climbs_is_refused(name, tmp_path, capsys, monkeypatch):
    """Held before this round (the schemas check ``name``); kept as a regression."""
    monkeypatch.chdir(tmp_path)
    sweep = (ROOT / "configs" / "sweeps" / "w1w2.yaml").read_text().replace("name: w1w2", f"name: '{name}'")
    (tmp_path / "s.yaml").write_text(sweep)
    for argv in (["validate", CELL, "--set", f"name={name}", "--set", "output=runs"],
                 ["sweep", "s.yaml", "--out", "runs", "--seeds", "1"]):
        rc = main(argv)
        assert_error_line(rc, capsys.readouterr().err, "name", "folder")
    assert [p.name for p in tmp_path.rglob("*")] == ["s.yaml"]


@pytest.mark.parametrize("command", [
    ["ride", "harsha9", "--duration", "2", "--out", "a\0b"],
    ["run", CELL, "--seeds", "1", "--out", "a\0b"],
])
def test_a_nul_in_an_output_name_is_one_line(command, tmp_path, capsys, monkeypatch):
    """Issue 25 #8: a NUL in an ``--out`` name (no file name may hold one) is refused in
    one line, before any work; nothing is written."""
    monkeypatch.chdir(tmp_path)
    rc = main(command)
    assert_error_line(rc, capsys.readouterr().err, "NUL character")
    assert list(tmp_path.iterdir()) == []
