"""Attacks on record files (issue 25, the time-domain surfaces): hostile CSV and Parquet
records, and a record named where no regular file is.

Each is one ConfigError line naming the file and the field (through ``seatopt ride``: one
``seatopt: error:`` line, exit status 2, nothing written); a FIFO or a device is never
opened (the test fails rather than hangs if it were).
"""

from __future__ import annotations

import os
import signal

import numpy as np
import pandas as pd
import pytest
from helpers import assert_error_line

from seatopt.cli import main
from seatopt.comfort.records import RecordInput, load_record
from seatopt.config.base import validate
from seatopt.errors import ConfigError

FS = 500.0
T = np.arange(5000) / FS  # 10 s
X = np.sin(2 * np.pi * 3.0 * T)


def spec(file: str, **kw) -> RecordInput:
    return validate(RecordInput, {"kind": "record", "file": file, "column": "x",
                                  "quantity": "acceleration", **kw}, file=None)


def csv(tmp_path, name, t=T, x=X):
    pd.DataFrame({"t": t, "x": x}).to_csv(tmp_path / name, index=False)
    return name


class _Alarm(Exception):  # noqa: N818 - a timer signal, not an error
    pass


def refused(tmp_path, name, *words, field=None, **kw) -> str:
    """load_record of ``name`` raises one ConfigError line with ``words``, within 5 s."""
    def on_alarm(signum, frame):
        raise _Alarm

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(5)
    try:
        with pytest.raises(ConfigError) as e:
            load_record(spec(name, **{k: v for k, v in kw.items() if k not in ("fs", "warmup",
                                                                             "weightings")}),
                        tmp_path, **{k: v for k, v in kw.items() if k in ("fs", "warmup",
                                                                        "weightings")})
    except _Alarm:
        pytest.fail(f"reading {name!r} hung")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    text = str(e.value)
    assert "\n" not in text, text
    for w in words:
        assert w in text, (w, text)
    if field is not None:
        assert e.value.field == field, text
    return text


def test_random_bytes_and_empty_files_are_one_line(tmp_path):
    """Held on today's code; kept: the README's promise that a bad file is one line."""
    for name, data in (("rand.csv", os.urandom(600)), ("rand.parquet", os.urandom(600)),
                       ("empty.csv", b""), ("empty.parquet", b"")):
        (tmp_path / name).write_bytes(data)
        refused(tmp_path, name, "cannot read the record", name)


def test_a_header_only_record_is_refused(tmp_path):
    (tmp_path / "hdr.csv").write_text("t,x\n")
    refused(tmp_path, "hdr.csv", "0 row(s)", field="time")
    pd.DataFrame({"t": [], "x": []}).to_parquet(tmp_path / "hdr.parquet")
    refused(tmp_path, "hdr.parquet", "0 row(s)", field="time")


def test_errors_print_plain_numbers_not_numpy_reprs(tmp_path):
    """Were "data row 11 (np.float64(0.018) s) follows np.float64(0.018) s" and "data row 4
    holds np.float64(nan)" (numpy 2's repr in a user's error line)."""
    text = refused(tmp_path, csv(tmp_path, "dup.csv", t=np.r_[T[:10], T[9], T[11:]]),
                   "time must increase strictly", "(0.018 s) follows 0.018 s", field="time")
    assert "np." not in text
    pd.DataFrame({"t": T, "x": np.where(np.arange(T.size) == 3, np.nan, X)}).to_parquet(
        tmp_path / "nan.parquet")
    text = refused(tmp_path, "nan.parquet", "data row 4 holds nan", field="column")
    assert "np." not in text
    text = refused(tmp_path, csv(tmp_path, "rev.csv", t=T[::-1]), "time must increase strictly")
    assert "np." not in text


def test_a_repeated_column_name_is_ambiguous(tmp_path):
    """``t,x,x`` read the first ``x`` (pandas renames the second ``x.1``) without a word."""
    body = "".join(f"{a!r},{b!r},{-b!r}\n" for a, b in zip(T, X, strict=True))
    (tmp_path / "twice.csv").write_text("t,x,x\n" + body)
    refused(tmp_path, "twice.csv", "column 'x' appears 2 times", "twice.csv", field="column")


@pytest.mark.parametrize("kind", ["directory", "fifo", "device", "loop", "dangling"])
def test_a_record_that_is_no_regular_file_is_named_for_what_it_is(tmp_path, kind):
    """A directory, a FIFO, /dev/zero, a symlink loop, a dangling symlink: named (before:
    "record file not found", untrue: the name exists); never opened (a FIFO would hang)."""
    path = tmp_path / "rec.csv"
    if kind == "directory":
        path.mkdir()
    elif kind == "fifo":
        os.mkfifo(path)
    elif kind == "device":
        path.symlink_to("/dev/zero")
    elif kind == "loop":
        path.symlink_to("rec.csv")
    else:
        path.symlink_to(tmp_path / "nothing.csv")
    words = {"directory": "a directory", "fifo": "a FIFO", "device": "a device",
             "loop": "a symlink loop", "dangling": "a dangling symlink"}[kind]
    refused(tmp_path, "rec.csv", words, "not a regular file", field="file")
    with pytest.raises(ConfigError, match="not a regular file"):
        spec("rec.csv").prepare(tmp_path)


def test_a_record_below_the_weighting_range_is_refused(tmp_path):
    """A 100 Hz record (Nyquist 50 Hz) was weighted by Wk and its a_w written; resampling it
    to 500 Hz adds nothing above 50 Hz, so its own rate is what is checked."""
    name = csv(tmp_path, "slow.csv", t=np.arange(2000) / 100.0, x=X[:2000])
    for fs in (None, 500.0):
        refused(tmp_path, name, "100 Hz", "Wk", "at least 160 Hz", field="time", fs=fs,
                weightings=("Wk",))
    assert load_record(spec(name), tmp_path).fs == pytest.approx(100.0)  # unweighted (a travel): accepted


def test_a_high_pass_above_the_nyquist_frequency_is_refused(tmp_path):
    """Time stamps in microseconds read as seconds (a rate of 0.0005 Hz): the 0.1 Hz
    high-pass removed everything and a zero history (|acc| 2e-13) went on as a record."""
    refused(tmp_path, csv(tmp_path, "us.csv", t=T * 1e6), "high-pass", "Nyquist",
            field="highpass")
    refused(tmp_path, csv(tmp_path, "hp.csv"), "high-pass at 300 Hz", field="highpass",
            highpass=300.0)


def test_a_scale_that_overflows_the_values_is_refused(tmp_path):
    """``scale: 1e308`` on values of 10: inf samples were integrated into a NaN history."""
    refused(tmp_path, csv(tmp_path, "big.csv", x=10 * X), "floating-point range",
            field="scale", scale=1e308)


def test_a_file_name_with_a_newline_gives_one_line(tmp_path):
    """Held on today's code (issue 25 #8 escaped it); kept: the README's one-line errors."""
    name = "new\nline.csv"
    csv(tmp_path, name, t=T[:3], x=X[:3])
    refused(tmp_path, name, "too short", r"new\nline.csv", warmup=1.0)


def test_a_bad_record_through_ride_is_one_line_and_writes_nothing(tmp_path, monkeypatch, capsys):
    """The CLI path of the same checks: a comfort spec whose input is a 100 Hz record."""
    monkeypatch.chdir(tmp_path)
    csv(tmp_path, "slow.csv", t=np.arange(3000) / 100.0, x=np.sin(np.arange(3000) * 0.2))
    (tmp_path / "rec.yaml").write_text(
        "name: rec\n"
        "input:\n  z0: {kind: record, file: slow.csv, time: t, column: x, "
        "quantity: acceleration}\n"
        "measures:\n  seat: {metric: a_w, weighting: Wk, of: {z2: 1}}\n")
    before = set(tmp_path.rglob("*"))
    rc = main(["ride", "suspension_seat", "--comfort", str(tmp_path / "rec.yaml"), "--warmup", "2"])
    out, err = capsys.readouterr()
    assert_error_line(rc, err, "slow.csv", "time", "at least 160 Hz", out=out)
    assert set(tmp_path.rglob("*")) == before


def test_a_record_shorter_than_the_warm_up_names_the_warm_up(tmp_path, monkeypatch, capsys):
    """``ride --warmup 20`` on a 10 s record said "r.csv: column: the record lasts 10 s, too
    short for the warm-up of 20 s": the field named was the column, not the warm-up."""
    refused(tmp_path, csv(tmp_path, "r.csv"), "lasts 10 s", "warm-up of 20 s", field="warmup",
            warmup=20.0)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "rec.yaml").write_text(
        "name: rec\ninput:\n  z0: {kind: record, file: r.csv, time: t, column: x, "
        "quantity: acceleration}\nmeasures:\n  seat: {metric: a_w, weighting: Wk, of: {z2: 1}}\n")
    rc = main(["ride", "suspension_seat", "--comfort", str(tmp_path / "rec.yaml"), "--warmup", "1e9"])
    out, err = capsys.readouterr()
    assert_error_line(rc, err, "r.csv: warmup:", "warm-up of 1e+09 s", out=out)
