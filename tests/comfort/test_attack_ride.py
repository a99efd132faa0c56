"""Attacks on ``seatopt ride``'s options (issue 25, the time-domain surfaces).

Each refusal is one ``seatopt: error:`` line naming the option responsible, exit status 2,
nothing written; a ride whose simulation diverges is refused, never written with NaN.
"""

from __future__ import annotations

import pandas as pd
import pytest
from helpers import ROOT, assert_frames_bitwise_equal
from helpers.attack import refused_in as refused

from seatopt.cli import main

RIDE = ["ride", "suspension_seat", "--road", "D", "--duration", "2", "--warmup", "1"]


@pytest.fixture
def cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


# option values -> the option the one error line must name (and a word of the reason)
NAMED = {
    # the known defect: "--duration: ride: 5e+11 time steps ..." although the warm-up is at fault
    "warmup-1e9": (["--warmup", "1e9"], "--warmup:", "SEATOPT_MAX_TIME_SAMPLES"),
    # was "--duration: the record is too short, found 2.0 s at 1e-300 Hz"
    "fs-1e-300": (["--fs", "1e-300"], "--fs:", "Hz"),
    # was "--duration: ride: 3e+300 time steps ...": the rate alone is too high
    "fs-1e300": (["--fs", "1e300"], "--fs:", "SEATOPT_MAX_TIME_SAMPLES"),
    "duration-1e7": (["--duration", "1e7"], "--duration:", "SEATOPT_MAX_TIME_SAMPLES"),
    # was "--duration: the record is too short": no record here, a synthesised road
    "duration-1e-300": (["--duration", "1e-300"], "--duration:", "samples"),
    "warmup-inf": (["--warmup", "inf"], "--warmup:", "finite"),
    "warmup-nan": (["--warmup", "nan"], "--warmup:", "finite"),
    "warmup-negative": (["--warmup", "-1"], "--warmup:", ">= 0"),
    "duration-0": (["--duration", "0"], "--duration:", "positive"),
    "duration-nan": (["--duration", "nan"], "--duration:", "positive"),
    "fs-0": (["--fs", "0"], "--fs:", "positive"),
    "substeps-0": (["--substeps", "0"], "--substeps:", "1 to 64"),
    "seed-negative": (["--seed", "-1"], "--seed:", ">= 0"),
    "speed-0": (["--speed", "0"], "--speed", "invalid road"),
    "speed-nan": (["--speed", "nan"], "--speed", "invalid road"),
}


@pytest.mark.parametrize("case", list(NAMED))
def test_a_bad_ride_option_is_one_line_naming_that_option(case, capsys, cwd):
    """The option at fault is the one named (``--warmup 1e9`` named ``--duration``)."""
    extra, field, word = NAMED[case]
    refused(RIDE + extra, capsys, cwd, field, word)  # the last --duration given counts


@pytest.mark.parametrize("fs", ["10", "100", "150"])
def test_a_rate_below_the_weighting_range_is_refused(fs, capsys, cwd):
    """A weighted a_w at 10 Hz (Nyquist 5 Hz) was computed and written as a result; ISO
    2631-1 defines Wk on 0.5-80 Hz, so the rate must be at least 160 Hz."""
    refused([*RIDE, "--fs", fs], capsys, cwd, "--fs:", "Wk", "80 Hz", "at least 160 Hz")


def test_the_lowest_rate_that_covers_the_range_runs(capsys, cwd):
    """160 Hz (Nyquist 80 Hz) is accepted: the check refuses no more than it says."""
    assert main([*RIDE, "--fs", "160", "--out", str(cwd / "r")]) == 0
    assert (cwd / "r" / "ride.parquet").is_file()


def test_a_diverging_simulation_is_refused_not_written(capsys, cwd):
    """Stiff stops 1e-12 m apart make the simulation NaN: the ride said "the frame input has
    no power in the simulated history, so SEAT is undefined (a road at a speed --speed so low
    ...)"; it must say the simulation diverged, and write nothing."""
    line = refused([*RIDE, "--fs", "500", "--set", "kstop=1e12", "--set", "stroke=1e-12"],
                   capsys, cwd, "not finite", "diverged", "suspension_seat.yaml")
    assert "--speed" not in line


def test_a_huge_seed_runs_reproducibly(capsys, cwd):
    """``--seed`` beyond 64 bits is a valid numpy seed: held on today's code; kept because the
    README promises a ride reproducible from its seed (the same seed, the same numbers)."""
    argv = [*RIDE, "--fs", "200", "--seed", str(10**30)]
    assert main([*argv, "--out", str(cwd / "a")]) == 0
    assert main([*argv, "--out", str(cwd / "b")]) == 0
    assert_frames_bitwise_equal(pd.read_parquet(cwd / "a" / "ride.parquet"),
                                pd.read_parquet(cwd / "b" / "ride.parquet"))


def test_a_spectrum_band_above_the_nyquist_frequency_is_refused(capsys, cwd):
    """A white input of 1 m/s^2 RMS on 0.5-2000 Hz at 500 Hz: the history silently held only
    the part below 250 Hz (most of the stated power gone) and the ride was written."""
    text = (ROOT / "configs" / "comfort" / "white_zx.yaml").read_text()
    (cwd / "wide.yaml").write_text(text.replace("fmax: 80", "fmax: 2000")
                                   .replace("name: white_zx", "name: wide"))
    argv = ["ride", "harsha9", "--comfort", str(cwd / "wide.yaml"), "--duration", "2",
            "--warmup", "1"]
    refused([*argv, "--fs", "500"], capsys, cwd, "--fs:", "2000 Hz", "at least 4000 Hz")
    assert main([*argv, "--fs", "4000", "--out", str(cwd / "r")]) == 0
