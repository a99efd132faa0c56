"""Attack suite, silent damage: bytes changed inside a Parquet page, where the file still
reads. Parquet keeps no page checksum unless asked, so a few flipped bytes in the page
holding a column's values read back, without error, as other numbers. seatopt writes a
CRC-32 with every page and verifies it on every read of a file it wrote
(:func:`seatopt.io.read_parquet`): a damaged assembled file (``optima``, ``curves``,
``history``) is then refused by ``load_run`` in one line and rebuilt, bit for bit, from the
intact seed files by the rerun; a damaged seed file is set aside and its seed recomputed.

The damaged bytes are found, not guessed: the file's metadata gives the byte range of
the column's dictionary page (which holds a dictionary-encoded column's values; its data
pages hold indices into it), and the bytes changed are those of one stored value inside
that page. Also: a sweep point's assembled ``optima.parquet`` under random bytes is
rebuilt from the point's seed files by the rerun of the sweep (issue 25 #6, for sweeps);
a flipped value in a Pareto front is refused and the front computed again; ``collect``
skips a run folder with a flipped value, in one line.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from helpers import assert_frames_bitwise_equal
from helpers.attack import tiny_sweep

import seatopt
from seatopt.cli import main
from seatopt.design.experiment import load_experiment
from seatopt.errors import ConfigError
from seatopt.studies.pareto import ParetoResult, pareto
from seatopt.studies.sweep import run_sweep

TINY = {"optimizer.max_generations": 2, "optimizer.population": 4, "optimizer.polish.budget": 0}
FILES = ("optima", "history", "curves")


def run(out: Path) -> seatopt.RunResult:
    return seatopt.run_experiment("harsha9_rms_w0.5", out=out, progress=None, overrides=TINY,
                                  seeds=[0, 1])


@pytest.fixture(scope="module")
def undamaged(tmp_path_factory):
    """A finished run: its folder, its tables and the bytes of every Parquet file."""
    r = run(tmp_path_factory.mktemp("undamaged"))
    return r, {p.relative_to(r.folder): p.read_bytes() for p in r.folder.rglob("*.parquet")}


def flip_a_stored_value(path: Path, column: str) -> tuple[float, float]:
    """Change two bytes of one stored float of ``column`` inside its page; the file still reads.

    Returns the value before and after, as pyarrow reads it without verifying checksums.
    """
    meta = pq.ParquetFile(path).metadata
    index = meta.schema.to_arrow_schema().get_field_index(column)
    assert meta.num_row_groups == 1 and index >= 0
    chunk = meta.row_group(0).column(index)
    # pyarrow dictionary-encodes the column: its distinct values are the payload of the
    # dictionary page, the chunk's first page, which ends where the first data page begins
    # (the data pages hold indices into it, and min/max statistics in their headers).
    assert chunk.has_dictionary_page
    start, end = chunk.dictionary_page_offset, chunk.data_page_offset
    data = bytearray(path.read_bytes())
    values = pq.read_table(path, columns=[column]).column(0).to_numpy()
    for v in values:  # a value stored verbatim (a literal of the page's compression), once
        raw = np.float64(v).tobytes()
        at = data.find(raw, start, end)
        if at >= 0 and data.find(raw, at + 1, end) < 0:
            break
    else:
        raise AssertionError(f"no value of {column} found verbatim in its dictionary page")
    data[at + 4:at + 6] = bytes(b ^ 0x5A for b in data[at + 4:at + 6])  # mid-mantissa bytes
    path.write_bytes(bytes(data))
    after = pq.read_table(path, columns=[column]).column(0).to_numpy()  # no verification
    changed = np.flatnonzero(after != values)
    assert len(changed) >= 1, "the flip changed no value"
    return float(values[changed[0]]), float(after[changed[0]])


COLUMNS = {"optima": "objective", "history": "best", "curves": "sth"}


@pytest.mark.parametrize("name", FILES)
def test_a_flipped_value_in_an_assembled_file_is_refused_and_rebuilt(name, undamaged, tmp_path):
    r, files = undamaged
    folder = tmp_path / r.folder.relative_to(r.folder.parents[1])
    shutil.copytree(r.folder, folder)  # the undamaged run, copied
    path = folder / f"{name}.parquet"
    before, after = flip_a_stored_value(path, COLUMNS[name])
    assert before != after
    try:
        seatopt.load_run(folder)
    except ConfigError as exc:  # one line naming the file, not other numbers
        assert exc.file == str(path) and "checksum" in exc.message, exc
    else:
        pytest.fail(f"{path.name} read back without error, {before!r} now {after!r}")
    again = run(tmp_path)
    assert again.folder == folder and again.reused == 2  # nothing recomputed
    for rel, data in files.items():
        assert (folder / rel).read_bytes() == data, f"{rel} is not rebuilt bit for bit"
    for n in FILES:
        assert_frames_bitwise_equal(getattr(again, n), getattr(r, n))


@pytest.mark.parametrize("which", ["seed", "history"])
def test_a_flipped_value_in_a_seed_file_recomputes_the_seed(which, undamaged, tmp_path):
    r, files = undamaged
    first = run(tmp_path)
    seed_file = first.folder / "seeds" / "seed-0001.parquet"
    path = seed_file.with_suffix(".history.parquet") if which == "history" else seed_file
    flip_a_stored_value(path, "best" if which == "history" else "objective")
    notices: list[str] = []
    again = seatopt.run_experiment("harsha9_rms_w0.5", out=tmp_path, progress=notices.append,
                                   overrides=TINY, seeds=[0, 1])
    assert again.reused == 1  # seed 0 kept, seed 1 recomputed
    assert any("damaged seed file seed-0001.parquet" in m for m in notices), notices
    assert (path.parent / f"{path.name}.damaged").is_file()
    for n in FILES:  # the recomputed seed took another wall time
        assert_frames_bitwise_equal(getattr(again, n), getattr(r, n),
                                    ignore=("wall_s",) if n == "optima" else ())


def test_a_damaged_sweep_point_is_rebuilt_from_its_seed_files(tmp_path):
    sweep = tiny_sweep(tmp_path, seeds="[0, 1]", output=tmp_path / "out")
    first = run_sweep(sweep, progress=None)
    point = first.runs[1].folder
    kept = {p: p.read_bytes() for p in point.rglob("*.parquet")}
    path = point / "optima.parquet"
    data = bytearray(path.read_bytes())
    data[4:604] = np.random.default_rng(25).bytes(600)  # over its pages, after the magic
    path.write_bytes(bytes(data))
    again = run_sweep(sweep, progress=None)
    assert [r.reused for r in again.runs] == [2, 2]  # no seed recomputed
    for p, b in kept.items():
        assert p.read_bytes() == b, f"{p.relative_to(tmp_path)} is not rebuilt bit for bit"
    assert_frames_bitwise_equal(again.runs[1].optima, first.runs[1].optima)
    assert_frames_bitwise_equal(pd.read_parquet(first.folder / "sweep.parquet"), first.table)
    assert_frames_bitwise_equal(again.table, first.table)


def test_a_flipped_value_in_a_pareto_front_is_refused_and_the_front_computed_again(tmp_path):
    exp = load_experiment("harsha9_pareto_rms", overrides={
        "optimizer.population": 8, "optimizer.max_generations": 2, "output": str(tmp_path)})
    (first,) = pareto([exp], progress=None)
    path = first.folder / "pareto.parquet"
    kept = path.read_bytes()
    before, after = flip_a_stored_value(path, "rms_sth")
    try:
        ParetoResult.load(first.folder)
    except ConfigError as exc:  # one line naming the file, not other numbers
        assert exc.file == str(path) and "checksum" in exc.message, exc
    else:
        pytest.fail(f"{path.name} read back without error, {before!r} now {after!r}")
    lines: list[str] = []
    (again,) = pareto([exp], progress=lines.append)
    assert any("checksum" in m and "the front is computed again" in m for m in lines), lines
    assert path.read_bytes() == kept
    assert_frames_bitwise_equal(again.front, first.front)


def test_collect_skips_a_run_folder_with_a_flipped_value(undamaged, tmp_path, capsys):
    """``collect`` tabulated the other number silently; it now skips the folder, one line."""
    r, _ = undamaged
    good, bad = (tmp_path / "runs" / kind / r.folder.name for kind in ("good", "bad"))
    shutil.copytree(r.folder, good)
    shutil.copytree(r.folder, bad)
    flip_a_stored_value(bad / "optima.parquet", "objective")
    rc = main(["collect", str(tmp_path / "runs"), "--out", str(tmp_path / "all.csv")])
    cap = capsys.readouterr()
    assert rc == 0 and "Traceback" not in cap.out + cap.err, cap.err
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("seatopt: warning: skipped"), lines
    assert str(bad) in lines[0] and "checksum" in lines[0]
    assert pd.read_csv(tmp_path / "all.csv")["run_dir"].tolist() == [str(good)]
