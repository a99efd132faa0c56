"""Attack suite, resource limits: a request that would need unreasonable memory or time
is refused before any work (under 2 s, nothing created), with exit status 2 and one line
naming the limit and the environment variable that lifts it; values that overflow are
refused, never stored wrong.
"""

from __future__ import annotations

import os
import resource
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import assert_error_line, run_quickly
from helpers.attack import seatopt_cmd

import seatopt
from seatopt.config import limits
from seatopt.errors import ConfigError

ROOT = Path(seatopt.__file__).resolve().parent.parent
CELL = "harsha9_rms_w0.5"




def refused(argv: list[str], capsys, tmp_path: Path, *words: str) -> str:
    before = set(tmp_path.rglob("*"))
    try:
        rc = run_quickly(argv)
    except SystemExit as exc:  # argparse: usage line + error line, status 2
        rc = exc.code
        out, err = capsys.readouterr()
        assert rc == 2 and "Traceback" not in err and "error:" in err, err
        return err
    out, err = capsys.readouterr()
    line = assert_error_line(rc, err, *words, out=out)
    assert set(tmp_path.rglob("*")) == before, "something was created before the refusal"
    return line


@pytest.fixture
def cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


# (--set overrides, words in the message): validate and run both refuse them
SET_LIMITS = {
    "df-1e-8": (["objective.grid.df=1e-8"], ["SEATOPT_MAX_GRID_POINTS"]),
    "df-1e-12": (["objective.grid.df=1e-12"], ["SEATOPT_MAX_GRID_POINTS"]),
    "df-denormal": (["objective.grid.df=5e-324"], ["SEATOPT_MAX_GRID_POINTS"]),
    "fmax-1e300": (["objective.grid.fmax=1e300"], ["SEATOPT_MAX_GRID_POINTS", "1e+300 points"]),
    # few points, but omega^2 = (2 pi f)^2 overflows: refused at the field, not by the model
    "fmax-omega-overflow": (["objective.grid.fmin=0", "objective.grid.fmax=1e299",
                             "objective.grid.df=1e298"], ["objective.grid.fmax", "omega^2 overflows"]),
    "population-1e9": (["optimizer.population=1000000000"], ["SEATOPT_MAX_POPULATION", "100000"]),
    "population-1e18": (["optimizer.population=1000000000000000000"], ["SEATOPT_MAX_POPULATION"]),
    "population-float": (["optimizer.population=1e9"], ["integer"]),
    "generations-1e9": (["optimizer.max_generations=1000000000"], ["SEATOPT_MAX_GENERATIONS"]),
    "islands-1e6": (["optimizer.islands.count=1000000"], ["SEATOPT_MAX_ISLANDS"]),
    "polish-1e12": (["optimizer.polish.budget=1000000000000"], ["SEATOPT_MAX_POLISH"]),
    "evaluations": (["optimizer.population=90000", "optimizer.max_generations=900000"],
                    ["SEATOPT_MAX_EVALUATIONS"]),
    "batch": (["optimizer.population=50000"], ["SEATOPT_MAX_BATCH_VALUES"]),
    "seeds-int64": (["optimizer.seeds=[9223372036854775808]"], ["2**63"]),
    "seeds-huge": (["optimizer.seeds=[99999999999999999999999999999]"], ["2**63"]),
    "seeds-negative": (["optimizer.seeds=[-1]"], [">= 0"]),
    "seeds-float": (["optimizer.seeds=[1.5]"], []),
    "bound-1e300": (["variables.k1v.upper=1e300"], ["overflow"]),
    "parameter-1e300": (["model.parameters.k1v=1e300"], ["magnitude"]),
    "parameter-tiny-mass": (["model.parameters.m1=1e-300"], ["magnitude"]),
    "parameter-negative-mass": (["model.parameters.m1=-80"], ["must be > 0"]),
    "alias-bomb": (["objective=[&a [1,1,1,1,1,1,1,1], &b [*a,*a,*a,*a,*a,*a,*a,*a], "
                    "&c [*b,*b,*b,*b,*b,*b,*b,*b], [*c,*c,*c,*c,*c,*c,*c,*c]]"], ["--set", "aliases"]),
    "deep-value": (["description=" + "[" * 3000 + "]" * 3000], ["--set", "nested deeper"]),
    "long-value": (["description=" + "x" * 20000], ["SEATOPT_MAX_SET_CHARS"]),
    "deep-key": (["." .join(["a"] * 100) + "=1"], ["--set"]),
    "empty-key-part": (["optimizer..population=3"], ["--set"]),
    "no-key": (["=3"], ["--set"]),
    "no-equals": (["optimizer.population"], ["--set"]),
    "nul-in-value": (["description=a\x00b"], ["--set", "U+0000"]),
    "escape-in-value": (["description=\x1b[2J"], ["--set", "U+001B"]),
    "python-tag": (["description=!!python/object/apply:os.getcwd []"], ["--set", "tag"]),
    "binary-tag": (["description=!!binary aGk="], ["--set", "tag"]),
    "complex-key": (["objective={[1]: 2}"], ["--set", "key must be plain text"]),
    "nan-weight": (["objective.w1=.nan"], []),
    "inf-tolerance": (["optimizer.function_tolerance=.inf"], []),
    "into-a-scalar": (["name.x=1"], ["non-mapping"]),
}


@pytest.mark.parametrize("case", list(SET_LIMITS))
@pytest.mark.parametrize("command", ["validate", "run"])
def test_set_values_beyond_limits_are_refused(command, case, cwd, capsys):
    sets, words = SET_LIMITS[case]
    argv = [command, CELL, "--set", f"output={cwd / 'runs'}"]
    for s in sets:
        argv += ["--set", s]
    if command == "run":
        argv += ["--workers", "1"]
    refused(argv, capsys, cwd, *words)


SEEDS = {
    "200 million": ("200000000", ["SEATOPT_MAX_SEEDS", "200000000"]),
    "range of 1e12": ("0:1000000000000", ["SEATOPT_MAX_SEEDS"]),
    "int64 max as N": ("9223372036854775807", ["SEATOPT_MAX_SEEDS"]),
    "beyond int64 as N": ("9223372036854775808", ["2**63"]),
    "beyond int64 in a range": ("9223372036854775807:9223372036854775809", ["2**63"]),
    "beyond int64 in a list": ("1,99999999999999999999", ["2**63"]),
    "empty range": ("5:5", ["no seed"]),
    "reversed range": ("5:2", ["no seed"]),
    "zero": ("0", ["no seed"]),
    "negative N": ("-3", ["no seed"]),
    "negative in a list": ("-1,2", ["2**63"]),
    "three colons": ("1:2:3", ["--seeds"]),
    "open range": ("3:", ["--seeds"]),
    "not a number": ("ten", ["--seeds"]),
    "float": ("1e3", ["--seeds"]),
    "duplicate": ("1,1", ["twice"]),
    "long list": (",".join(map(str, range(100001))), ["SEATOPT_MAX_SEEDS"]),
}


@pytest.mark.parametrize("case", list(SEEDS))
def test_seed_selections_beyond_limits_are_refused(case, cwd, capsys):
    text, words = SEEDS[case]
    refused(["run", CELL, "--seeds", text, "--workers", "1", "--set", f"output={cwd / 'runs'}"],
            capsys, cwd, *words)


def test_seeds_within_the_limit_but_too_many_evaluations_are_refused(cwd, capsys):
    refused(["run", CELL, "--seeds", "90000", "--workers", "1", "--set", f"output={cwd / 'runs'}"],
            capsys, cwd, "SEATOPT_MAX_")


@pytest.mark.parametrize("workers", ["0", "-1", "100000", "two"])
def test_worker_counts_beyond_limits_are_refused(workers, cwd, capsys):
    err = refused(["run", CELL, "--workers", workers, "--set", f"output={cwd / 'runs'}"], capsys, cwd)
    assert "--workers" in err


CURVES = {
    "df-1e-9": (["--df", "1e-9"], ["SEATOPT_MAX_GRID_POINTS"]),
    "fmax-1e300": (["--fmax", "1e300"], ["SEATOPT_MAX_GRID_POINTS", "1e+300 points"]),
    "df-nan": (["--df", "nan"], ["finite"]),
    "k-1e300": (["--set", "k1v=1e300"], ["magnitude"]),
    "k-1e13": (["--set", "k1v=1e13"], ["magnitude"]),
    "mass-negative": (["--set", "m1=-1"], ["must be > 0"]),
    "mass-zero": (["--set", "m4=0"], ["must be > 0"]),
    "k-negative": (["--set", "k1v=-1"], [">= 0"]),
    "k-inf": (["--set", "k1v=inf"], ["finite"]),
    "k-overflow-literal": (["--set", "k1v=1e999"], ["finite"]),
}


@pytest.mark.parametrize("case", list(CURVES))
def test_curves_requests_beyond_limits_are_refused(case, cwd, capsys):
    args, words = CURVES[case]
    refused(["curves", "harsha9", *args, "--out", str(cwd / "c.parquet")], capsys, cwd, *words)


def test_a_singular_response_is_not_stored(cwd, capsys):
    """All springs and dampers at zero: at 0 Hz the system is singular (nothing holds the
    masses); curves refuses to store a non-finite curve, in one line (no numpy warnings)."""
    zero = [a for n in ("k1v", "c1v", "k1h", "c1h", "k2v", "c2v", "k2h", "c2h", "k4v", "c4v",
                        "k4h", "c4h", "k21", "c21", "k32", "c32", "k42", "c42", "k43", "c43",
                        "k54", "c54", "k34", "c34") for a in ("--set", f"{n}=0")]
    refused(["curves", "harsha9", "--fmin", "0", "--fmax", "1", *zero, "--out", str(cwd / "c.parquet")],
            capsys, cwd, "not finite at 1 of 101")


def test_a_limit_can_be_lifted_by_its_variable(cwd, capsys, monkeypatch):
    argv = ["validate", CELL, "--set", "optimizer.max_generations=2000000", "--set", f"output={cwd}"]
    refused(argv, capsys, cwd, "SEATOPT_MAX_GENERATIONS")
    monkeypatch.setenv("SEATOPT_MAX_GENERATIONS", "3000000")
    assert run_quickly(argv) == 0, capsys.readouterr().err
    capsys.readouterr()


@pytest.mark.parametrize("value", ["many", "0", "-5", "1.5"])
def test_a_bad_limit_variable_is_a_user_error(value, cwd, capsys, monkeypatch):
    monkeypatch.setenv("SEATOPT_MAX_POPULATION", value)
    refused(["validate", CELL, "--set", f"output={cwd}"], capsys, cwd, "SEATOPT_MAX_POPULATION")


def test_the_api_applies_the_same_limits(tmp_path):
    from seatopt.errors import ConfigError
    from seatopt.run.runner import Job, run_jobs

    with pytest.raises(ConfigError, match="SEATOPT_MAX_SEEDS"):
        run_jobs([Job(CELL, overrides={"output": str(tmp_path)}, seeds=tuple(range(100001)))])
    with pytest.raises(ConfigError, match="2\\*\\*63"):
        run_jobs([Job(CELL, overrides={"output": str(tmp_path)}, seeds=(2**64,))])
    assert not any(tmp_path.iterdir())


def test_the_grid_check_of_a_config_within_the_limits_is_not_refused():
    """The grid check evaluates each optimum on a grid ten times finer: derived from a
    checked config, it is not held to the limits (one design at a time)."""
    from seatopt.design.experiment import load_experiment

    exp = load_experiment(CELL, overrides={"objective.grid.df": 1e-4, "optimizer.population": 200})
    assert exp.freq.size == 195_001
    fine = exp.with_grid(df=exp.config.objective.grid.df / 10)
    assert fine.freq.size == 1_950_001 and fine.term_freq["rms_sth"].size == 400_001
    assert exp.freq.size == 195_001  # a new object: the experiment itself is unchanged



# --------------------------------------------------------------------------- sizes a file or flag sets
# Requests that, unchecked, allocate before anything refuses them: run in a child process
# whose address space is capped (3 GiB), so that an unchecked request ends there, in a
# MemoryError traceback, rather than on the machine.

def capped(argv: list[str], cwd: Path, **env: str) -> subprocess.CompletedProcess:
    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))

    return subprocess.run(seatopt_cmd(*argv), cwd=cwd, capture_output=True, text=True, timeout=120,
                          preexec_fn=cap, env={**os.environ, **env})


def comfort_spec(tmp: Path, grid: str) -> Path:
    text = (ROOT / "configs" / "comfort" / "white_zx.yaml").read_text()
    lines = [grid if ln.startswith("grid:") else ln for ln in text.splitlines()]
    (tmp / "cs.yaml").write_text("\n".join(lines) + "\n")
    return tmp / "cs.yaml"


def big_sweep(tmp: Path) -> Path:
    """10^4 x 10^4 values, within the per-axis limit: 10^8 points."""
    (tmp / "big.yaml").write_text(
        "name: big\nexperiments: [harsha9_rms_w0.5]\naxes:\n"
        "  objective.w1: {from: 0, to: 0.9999, step: 0.0001}\n"
        "  optimizer.population: {from: 10, to: 10009, step: 1}\n")
    return tmp / "big.yaml"


SIZES = {  # name: (argv of a temporary folder, words of the error line)
    "sweep-1e8-points": (lambda t: ["sweep", str(big_sweep(t)), "--out", str(t / "runs"), "--seeds", "1"],
                         ["SEATOPT_MAX_SWEEP_POINTS", "100000000"]),
    "comfort-points-per-decade-1e9": (
        lambda t: ["comfort", "harsha9", "--comfort",
                   str(comfort_spec(t, "grid: {fmin: 0.1, fmax: 80, points_per_decade: 1000000000}"))],
        ["cs.yaml", "points_per_decade", "SEATOPT_MAX_GRID_POINTS"]),
    "ride-points-per-decade-1e9": (
        lambda t: ["ride", "harsha9", "--duration", "2", "--comfort",
                   str(comfort_spec(t, "grid: {fmin: 0.1, fmax: 80, points_per_decade: 1000000000}"))],
        ["points_per_decade", "SEATOPT_MAX_GRID_POINTS"]),
    "comfort-term-600-decades": (
        lambda t: ["validate", "harsha9_comfort_roadC", "--set", "objective.terms.head_a_w.fmin=1e-300",
                   "--set", "objective.terms.head_a_w.fmax=1e300",
                   "--set", "objective.terms.head_a_w.points_per_decade=100000"],
        ["points_per_decade", "SEATOPT_MAX_GRID_POINTS"]),
}


@pytest.mark.parametrize("case", list(SIZES))
def test_sizes_a_file_sets_are_refused_before_allocating(case, tmp_path):
    argv, words = SIZES[case]
    argv = argv(tmp_path)
    before = set(tmp_path.rglob("*"))
    r = capped(argv, tmp_path)
    assert_error_line(r.returncode, r.stderr, *words, out=r.stdout)
    assert set(tmp_path.rglob("*")) == before, "something was created before the refusal"


RIDE = {"duration-1e7": ["--duration", "1e7"], "warmup-1e9": ["--duration", "2", "--warmup", "1e9"]}


@pytest.mark.parametrize("case", list(RIDE))
def test_ride_histories_beyond_the_limit_are_refused(case, cwd, capsys):
    """Held before this round (``time_samples``); kept as a regression."""
    refused(["ride", "harsha9", "--comfort", "white_zx", *RIDE[case]], capsys, cwd,
            "SEATOPT_MAX_TIME_SAMPLES")


def test_sensitivity_samples_beyond_the_limit_are_refused(cwd, capsys):
    """Held before this round; kept as a regression."""
    refused(["sensitivity", "--design", "nosuch.yaml", "--experiment", CELL, "--samples", "1000000000"],
            capsys, cwd, "--samples", "SEATOPT_MAX_SAMPLES")


def _psd_table(tmp: Path, suffix: str, rows: int) -> Path:
    f = np.linspace(0.5, 80, rows)
    path = tmp / f"psd{suffix}"
    df = pd.DataFrame({"freq_hz": f, "psd": np.full(rows, 1e-3)})
    df.to_parquet(path) if suffix == ".parquet" else df.to_csv(path, index=False)
    return path


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_a_psd_table_beyond_the_row_limit_is_refused_unread(suffix, tmp_path, monkeypatch):
    """The rows are counted (a Parquet file: its metadata) before the table is read whole."""
    from seatopt.comfort.spectra import TableSpectrum

    path = _psd_table(tmp_path, suffix, 50)
    monkeypatch.setenv("SEATOPT_MAX_TABLE_ROWS", "20")
    for reader in ("read_parquet", "read_csv"):
        monkeypatch.setattr(pd, reader, lambda *a, **k: pytest.fail("the table was read whole"))
    spec = TableSpectrum(kind="table", file=path.name)
    with pytest.raises(ConfigError, match="50 rows.*SEATOPT_MAX_TABLE_ROWS"):
        spec.load(tmp_path)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_a_target_table_beyond_the_row_limit_is_refused_unread(suffix, tmp_path, monkeypatch):
    from seatopt.config.targets import load_target, write_target

    path = tmp_path / f"t{suffix}"
    write_target(path, np.linspace(0.5, 20, 50), np.ones(50), quantity="sth", unit="1", source="test")
    monkeypatch.setenv("SEATOPT_MAX_TABLE_ROWS", "20")
    for reader in ("read_parquet", "read_csv"):
        monkeypatch.setattr(pd, reader, lambda *a, **k: pytest.fail("the table was read whole"))
    with pytest.raises(ConfigError, match="50 rows.*SEATOPT_MAX_TABLE_ROWS"):
        load_target(path)


# --------------------------------------------------------------------------- bad limit variables

@pytest.mark.parametrize("value", ["abc", "1"])
def test_bad_limit_variables_break_no_command_at_import(value, tmp_path):
    """Every SEATOPT_MAX_* at once set to garbage, or to 1 (below the default curve grid):
    ``--version`` and ``--help`` still work; the limit is refused where it applies."""
    env = {limits.env(name): value for name in limits.DEFAULTS}
    for argv in (["--version"], ["run", "--help"]):
        r = capped(argv, tmp_path, **env)
        assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr[-2000:]


@pytest.mark.parametrize("value", ["abc", "10"])
def test_a_bad_grid_limit_is_refused_where_it_applies(value, cwd, capsys, monkeypatch):
    monkeypatch.setenv("SEATOPT_MAX_GRID_POINTS", value)
    for argv in (["validate", CELL], ["curves", "harsha9", "--out", "c.csv"]):
        refused(argv, capsys, cwd, "SEATOPT_MAX_GRID_POINTS")
