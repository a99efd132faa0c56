"""Issue 25 #6: assembled files heal like seed files. After 600 random bytes over the end
of a finished run's ``optima.parquet``, ``curves.parquet`` or ``history.parquet`` (its
footer: the file cannot be read), the rerun rebuilds them from the intact seed files, bit
for bit (every rerun ended in ArrowInvalid). Bytes changed inside a data page, where the
file still reads, are not detected: the assembled files carry no checksum."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from helpers import assert_frames_bitwise_equal

import seatopt

TINY = {"optimizer.max_generations": 2, "optimizer.population": 4, "optimizer.polish.budget": 0}


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("heal")
    r = seatopt.run_experiment("harsha9_rms_w0.5", out=out, progress=None, overrides=TINY,
                               seeds=[0, 1])
    frames = {n: pd.read_parquet(r.folder / f"{n}.parquet") for n in ("optima", "history", "curves")}
    return out, r.folder, frames


@pytest.mark.parametrize("name", ["optima", "curves", "history"])
def test_a_damaged_assembled_file_is_rebuilt_from_the_seed_files(name, finished):
    out, folder, frames = finished
    path = folder / f"{name}.parquet"
    data = bytearray(path.read_bytes())
    data[-600:] = np.random.default_rng(600).bytes(600)  # over the footer: unreadable
    path.write_bytes(bytes(data))
    r = seatopt.run_experiment("harsha9_rms_w0.5", out=out, progress=None, overrides=TINY,
                               seeds=[0, 1])
    assert r.folder == folder and r.reused == 2  # nothing recomputed
    for n, df in frames.items():
        assert_frames_bitwise_equal(pd.read_parquet(folder / f"{n}.parquet"), df)
    assert_frames_bitwise_equal(getattr(r, name), frames[name])
