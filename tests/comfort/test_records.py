"""Inputs from measured records: integration with drift removal, resampling, bad records."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from seatopt.comfort.records import (
    TIME_TOLERANCE,
    RecordInput,
    highpass_gain,
    load_record,
    with_warmup,
)
from seatopt.comfort.ride import synthesise
from seatopt.comfort.spectra import WhiteSpectrum
from seatopt.config.base import Strict, validate
from seatopt.config.registry import InputSpec
from seatopt.errors import ConfigError

F = np.array([0.7, 1.9, 4.3, 11.0])  # Hz
A = np.array([0.02, 0.01, 0.002, 0.0003])  # m
PH = np.array([0.1, 2.0, 1.0, 0.5])


def sines(t: np.ndarray, derivative: int, gain: np.ndarray | None = None) -> np.ndarray:
    """d^k/dt^k of sum A_i sin(2 pi F_i t + PH_i), each term scaled by ``gain``."""
    w = 2 * np.pi * F
    g = np.ones_like(F) if gain is None else gain
    return (g * A * w**derivative * np.sin(w * t[:, None] + PH + derivative * np.pi / 2)).sum(-1)


def write(tmp_path, t, x, name="rec.csv", **cols) -> str:
    df = pd.DataFrame({"t": t, "x": x, **cols})
    if name.endswith(".parquet"):
        df.to_parquet(tmp_path / name)
    else:
        df.to_csv(tmp_path / name, index=False)
    return name


def spec(file: str, **kw) -> RecordInput:
    return validate(RecordInput, {"kind": "record", "file": file, "column": "x",
                                  "quantity": "acceleration", **kw}, file=None)


FS, T = 500.0, 80.0
TIME = np.arange(int(FS * T)) / FS


def away(t: np.ndarray) -> np.ndarray:
    """Distance of each time [s] from the nearer end of the record."""
    return np.minimum(t, T - t)


@pytest.mark.parametrize("quantity,derivative,tol", [
    ("acceleration", 2, 5e-4), ("velocity", 1, 3e-3), ("displacement", 0, 3e-3)])
def test_a_multisine_record_integrates_to_its_known_motion(tmp_path, quantity, derivative, tol):
    """Away from the ends, the three histories equal the known multi-sine's, each component
    scaled by the high-pass gain (what the drift removal is documented to do): within
    ``tol`` of the largest value at 2 / highpass (20 s) from either end, 5e-4 from an
    acceleration, 3e-3 from a velocity or a displacement (their central differences lose
    (2 pi f / fs)^2 / 6 at f: 1.2e-3 at 11 Hz); from an acceleration, 1e-5 at 3 / highpass."""
    t = TIME
    x = sines(t, derivative)
    if quantity == "acceleration":
        x = x + 0.05 + 0.001 * t  # an offset and a drift, as an accelerometer has
    h = load_record(spec(write(tmp_path, t, x), quantity=quantity), tmp_path, warmup=5.0)
    G = highpass_gain(F, 0.1)
    for k, got in ((0, h.disp), (1, h.vel), (2, h.acc)):
        want = sines(h.t, k, G)
        err = np.abs(got - want) / np.abs(want).max()
        assert err[away(h.t) >= 20].max() < tol, (quantity, k)
        if quantity == "acceleration":
            assert err[away(h.t) >= 30].max() < 1e-5, k
    assert h.t[1] == pytest.approx(1 / FS) and h.t.size == t.size


def test_the_high_pass_removes_the_drift_as_its_gain_says(tmp_path):
    """A 0.02 Hz swell of 0.5 m and a constant offset in the acceleration: the displacement
    keeps the swell scaled by the gain at 0.02 Hz (1/626), the multi-sine as before."""
    swell = 0.5 * np.sin(2 * np.pi * 0.02 * TIME)
    x = sines(TIME, 2) + 2.0 - (2 * np.pi * 0.02) ** 2 * swell
    h = load_record(spec(write(tmp_path, TIME, x)), tmp_path)
    assert highpass_gain(np.array([0.02, 0.05, 0.1, 0.2, 0.4]), 0.1) == pytest.approx(
        [1 / 626, 1 / 17, 0.5, 16 / 17, 256 / 257])
    g = highpass_gain(np.array([0.02]), 0.1)[0]
    want = sines(h.t, 0, highpass_gain(F, 0.1)) + g * 0.5 * np.sin(2 * np.pi * 0.02 * h.t)
    err = np.abs(h.disp - want)[away(h.t) >= 30].max()
    assert err < 1e-5 * np.abs(want).max()
    assert g * 0.5 < 1e-3  # of half a metre of swell, under a millimetre is left


@pytest.mark.parametrize("fs_out", [1000.0, 400.0, 750.0])
def test_resampling_is_band_limited_interpolation(tmp_path, fs_out):
    """Within 3e-5 of the largest value 30 s from the ends (a band-limited interpolation
    carries the record's end steps' broadband content, which decays slowly: 1/t)."""
    h = load_record(spec(write(tmp_path, TIME, sines(TIME, 2))), tmp_path, fs=fs_out)
    assert h.t[1] == pytest.approx(1 / fs_out)
    assert h.t[-1] <= TIME[-1] + 1e-12
    G = highpass_gain(F, 0.1)
    for k, got in ((0, h.disp), (2, h.acc)):
        want = sines(h.t, k, G)
        assert np.abs(got - want)[away(h.t) >= 30].max() < 3e-5 * np.abs(want).max()


def test_parquet_records_scale_and_relative_paths(tmp_path):
    sub = tmp_path / "data"
    sub.mkdir()
    write(sub, TIME, sines(TIME, 2) / 9.80665, name="floor.parquet")
    h = load_record(spec("data/floor.parquet", scale=9.80665), tmp_path)  # resolved on base
    want = sines(h.t, 0, highpass_gain(F, 0.1))
    assert np.abs(h.disp - want)[away(h.t) >= 30].max() < 1e-5 * np.abs(want).max()
    with pytest.raises(ConfigError, match="does not exist"):
        load_record(spec("data/floor.parquet"), sub)  # relative to the naming file's folder


def test_the_record_kind_validates_as_an_input_spec():
    class Holder(Strict):
        input: dict[str, InputSpec]

    h = validate(Holder, {"input": {"z0": {"kind": "record", "file": "f.csv", "column": "a",
                                            "quantity": "velocity"},
                                    "xb": {"kind": "white", "rms": 1.0}}}, file=None)
    assert isinstance(h.input["z0"], RecordInput) and h.input["z0"].highpass == 0.1
    assert isinstance(h.input["xb"], WhiteSpectrum)


def test_with_warmup_prepends_the_periodic_continuation():
    white = WhiteSpectrum(kind="white", fmin=1, fmax=20, rms=1.0)
    h = synthesise(white, 4.0, 100.0, seed=1)
    w = with_warmup(h, 1.0, 100.0)
    assert w.t.size == 500 and np.array_equal(w.acc[100:], h.acc)
    assert np.array_equal(w.disp[:100], h.disp[-100:])


# --------------------------------------------------------------------------- bad records

def one_line(exc: ConfigError, *words: str) -> None:
    text = str(exc)
    assert "\n" not in text
    for w in words:
        assert w in text, (w, text)


BAD = {
    "non-monotonic": (lambda t, x: (np.r_[t[:5], t[4], t[6:]], x), "time must increase strictly"),
    "nan": (lambda t, x: (t, np.where(np.arange(t.size) == 7, np.nan, x)), "finite numbers"),
    "inf": (lambda t, x: (t, np.where(np.arange(t.size) == 7, np.inf, x)), "finite numbers"),
    "single row": (lambda t, x: (t[:1], x[:1]), "at least two"),
    "uneven": (lambda t, x: (t + np.where(np.arange(t.size) == 9, 0.02 / FS, 0), x),
               "uneven sampling"),
    "short": (lambda t, x: (t[: int(5.5 * FS)], x[: int(5.5 * FS)]), "too short for the warm-up"),
}


@pytest.mark.parametrize("case", BAD, ids=list(BAD))
def test_a_bad_record_is_one_line_naming_the_file_and_column(tmp_path, case):
    make, says = BAD[case]
    t, x = make(TIME[:5000], sines(TIME[:5000], 2))
    with pytest.raises(ConfigError) as e:
        load_record(spec(write(tmp_path, t, x)), tmp_path, warmup=5.0)
    one_line(e.value, says, "rec.csv")
    field = ("time" if case in ("non-monotonic", "uneven", "single row") else
             "warmup" if case == "short" else "column")
    assert e.value.field == field


def test_sampling_within_the_stated_tolerance_is_accepted(tmp_path):
    t = TIME[:5000] + np.where(np.arange(5000) == 9, 0.5 * TIME_TOLERANCE / FS, 0)
    h = load_record(spec(write(tmp_path, t, sines(t, 2))), tmp_path)
    assert h.t.size == 5000


def test_missing_column_unknown_quantity_missing_file_and_too_large(tmp_path, monkeypatch):
    name = write(tmp_path, TIME[:2000], sines(TIME[:2000], 2))
    with pytest.raises(ConfigError) as e:
        load_record(spec(name, column="az"), tmp_path)
    one_line(e.value, "column 'az' is missing", "rec.csv", "columns t, x")
    with pytest.raises(ConfigError) as e:
        load_record(spec(name, time="time_s"), tmp_path)
    one_line(e.value, "column 'time_s' is missing")
    with pytest.raises(ConfigError) as e:
        spec(name, quantity="jerk")
    one_line(e.value, "quantity", "acceleration")
    with pytest.raises(ConfigError) as e:
        load_record(spec("nope.csv"), tmp_path)
    one_line(e.value, "record file does not exist", "nope.csv")
    monkeypatch.setenv("SEATOPT_MAX_RECORD_SAMPLES", "1000")
    with pytest.raises(ConfigError) as e:
        load_record(spec(name), tmp_path)
    one_line(e.value, "exceeds the limit 1000", "SEATOPT_MAX_RECORD_SAMPLES", "rec.csv")
    monkeypatch.setenv("SEATOPT_MAX_RECORD_SAMPLES", "3000")
    with pytest.raises(ConfigError) as e:  # the resampled history counts too
        load_record(spec(name), tmp_path, fs=2 * FS)
    one_line(e.value, "exceeds the limit 3000")


def test_text_in_a_number_column_and_an_impossible_rate(tmp_path):
    df = pd.DataFrame({"t": TIME[:2000], "x": sines(TIME[:2000], 2).astype(object)})
    df.loc[11, "x"] = "n/a?"
    df.to_csv(tmp_path / "text.csv", index=False)
    with pytest.raises(ConfigError) as e:
        load_record(spec("text.csv"), tmp_path)
    one_line(e.value, "data row 12 (line 13)", "'n/a?'", "text.csv")
    name = write(tmp_path, TIME[:2000], sines(TIME[:2000], 2))
    with pytest.raises(ConfigError) as e:
        load_record(spec(name), tmp_path, fs=500.0 * np.pi)
    one_line(e.value, "cannot resample")
