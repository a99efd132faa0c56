"""Helpers shared by the test modules of every folder (``from helpers import ...``; the
pytest option ``pythonpath = ["tests"]`` in pyproject.toml makes this package importable):
repository paths, the seat's design variables, random seat designs, the one-line user-error
check, CLI runners and bitwise frame comparison. ``helpers.attack`` holds the attack suite's
reduced cell and run-folder comparison, ``helpers.timedomain`` the time-domain tests'
two-mass seat. Fixtures are in ``tests/conftest.py``."""

from __future__ import annotations

import functools
import importlib
import pkgutil
import shutil
import signal
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]  # the repository
DATA = ROOT / "tests" / "data"  # the tests' own data files

# The seat's design variables (paper Tables 4 and 5): springs and dampers of the cushion
# (1), the pan (2) and the backrest (4), vertical and horizontal; the headrest (5) in the
# 10-DOF model.
SEAT9 = ["k1v", "k1h", "k2v", "k2h", "k4v", "k4h", "c1v", "c1h", "c2v", "c2h", "c4v", "c4h"]
SEAT10 = SEAT9 + ["k5v", "k5h", "c5v", "c5h"]


def seat_names(model) -> list[str]:
    """The seat variables of ``model``: :data:`SEAT10` if it has the head twist theta (the
    headrest model and its variants), else :data:`SEAT9`."""
    return SEAT10 if "theta" in model.dofs else SEAT9


def random_designs(model, n: int, seed: int, corners: bool = False) -> np.ndarray:
    """``n`` parameter rows of ``model``: the seat springs and dampers log-uniform in
    [0.1, 10] x nominal (one ``(n, n_seat)`` draw of ``default_rng(seed)``), everything else
    nominal; ``corners`` appends the all-0.1x and all-10x rows."""
    rng = np.random.default_rng(seed)
    names = seat_names(model)
    scale = 10.0 ** rng.uniform(-1, 1, (n, len(names)))
    if corners:
        scale = np.vstack([scale, np.full(len(names), 0.1), np.full(len(names), 10.0)])
    nominal = np.array([model.nominal[model.param_index[k]] for k in names])
    return model.params({k: nominal[i] * scale[:, i] for i, k in enumerate(names)})


def assert_error_line(rc: int, err: str, *words: str, out: str = "", status: int = 2,
                      prefix: str = "seatopt: error:") -> str:
    """A user error as the CLI reports it: exit status ``status`` (2), no traceback on
    stdout (``out``) or stderr (``err``), and exactly one line on stderr that starts with
    ``prefix`` and contains each of ``words``; returns that line."""
    assert "Traceback" not in out + err, out + err
    assert rc == status, f"exit status {rc}, expected {status}; stderr: {err!r}"
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got {lines!r}"
    assert lines[0].startswith(prefix), lines[0]
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def foreground_signals() -> None:
    """``preexec_fn`` of a subprocess that a test sends SIGINT: SIGINT and SIGQUIT as a
    terminal's foreground job has them. A shell starts background jobs (``make test &``,
    ``nohup``) with both ignored, an ignored disposition is inherited through exec, and
    Python then installs no Ctrl-C handler: the test's signal would be lost (the run exited
    0; found running the suite in the background)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGQUIT, signal.SIG_DFL)


def seatopt_exe() -> str:
    """The installed ``seatopt`` console script (beside this interpreter, else on PATH)."""
    exe = Path(sys.executable).parent / "seatopt"
    if exe.exists():
        return str(exe)
    found = shutil.which("seatopt")
    assert found, "the seatopt console script is not installed"
    return found


def shipped_model_changed(name: str, what: str) -> str:
    """The failure message of a test that checks a value shipped in a model file.

    Such a test fails when someone edits the model file: say so, so that it is not read as
    a bug in the numerics.
    """
    return (f"{what}: the shipped model file configs/models/{name}.yaml (or a file it extends) "
            "changed; if that is deliberate, update this test's expected value")


def assert_frames_bitwise_equal(a: pd.DataFrame, b: pd.DataFrame, ignore=()) -> None:
    """Same columns, rows and every float to the last bit (``ignore``: e.g. wall times)."""
    a, b = a.drop(columns=list(ignore)), b.drop(columns=list(ignore))
    assert list(a.columns) == list(b.columns)
    assert len(a) == len(b)
    for col in a.columns:
        x, y = a[col].to_numpy(), b[col].to_numpy()
        if x.dtype.kind == "f":
            assert y.dtype == x.dtype and np.array_equal(x.view(np.uint64), y.view(np.uint64)), col
        else:
            assert x.tolist() == y.tolist(), col


class _Alarm(Exception):  # noqa: N818 - a timer signal, not an error
    pass


@functools.cache
def import_seatopt() -> None:
    """Import every module of seatopt once in this process (its ``__main__`` modules aside).

    The commands import most of the package on first use (about 2 s under load); a test
    that bounds a command's time measures the command, not the first import, whichever
    test a pytest-xdist worker happens to run first."""
    import seatopt

    for info in pkgutil.walk_packages(seatopt.__path__, "seatopt."):
        if not info.name.endswith(".__main__"):
            importlib.import_module(info.name)


def run_quickly(argv: list[str], seconds: float = 2.0, hang: float = 10.0) -> int:
    """``seatopt.cli.main(argv)`` in this process, failing the test if it uses more than
    ``seconds`` of CPU time, or blocks for more than ``hang`` x ``seconds`` of wall time
    (a hang on a FIFO or device is a failure, not a stuck suite).

    The bound is on this process's CPU time (``ITIMER_PROF``), not on the wall clock: on a
    machine shared with other work (two pytest-xdist workers, other jobs) a command's wall
    time is several times its CPU time, and a wall bound of 2 s failed at random; a command
    blocked on a read uses no CPU, so the wall bound catches it. The package is imported
    before the clocks start (:func:`import_seatopt`).
    """
    from seatopt.cli import main

    import_seatopt()

    def on_alarm(signum, frame):
        raise _Alarm

    old = {sig: signal.signal(sig, on_alarm) for sig in (signal.SIGPROF, signal.SIGALRM)}
    signal.setitimer(signal.ITIMER_PROF, seconds)
    signal.setitimer(signal.ITIMER_REAL, hang * seconds)
    try:
        return main(argv)
    except _Alarm:
        pass  # failed below, outside this handler: pytest cannot format the interrupted frames
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0)
        signal.setitimer(signal.ITIMER_REAL, 0)
        for sig, handler in old.items():
            signal.signal(sig, handler)
    pytest.fail(f"seatopt {' '.join(argv)[:100]} used more than {seconds} s of CPU time "
                f"or blocked for {hang * seconds:g} s")


def ga_config(base=None, **fields):
    """A GA optimizer config: ``base``'s (default: the defaults) with ``fields`` changed; a
    nested block given as a mapping merges into the base's (``polish={"budget": 200}``)."""
    from seatopt.config.optimizer import GA

    data = base.model_dump() if base is not None else {}
    for k, v in fields.items():
        data[k] = {**data.get(k, {}), **v} if isinstance(v, dict) else v
    return GA.model_validate(data)


def run_ga(objective, lower, upper, integer, opt, seeds=None, **callbacks):
    """The GA of ``opt`` (through :func:`seatopt.optimize.api.minimize`) on a bare batch
    objective within bounds, for ``seeds`` (default: the config's); ``callbacks`` are
    ``on_generation`` / ``on_seed_done``."""
    from seatopt.optimize.api import Callbacks, SearchSpace, minimize

    return minimize(SearchSpace(objective, lower, upper, integer), opt, seeds, Callbacks(**callbacks))


def band_magnitudes(model, bands: dict, P=None, **kw) -> dict:
    """``|H|`` of each output on its own frequencies, keyed by output, through the
    optimiser's magnitude path (``Model._magnitudes``, what the design problem calls)."""
    return dict(zip(bands, model._magnitudes(list(bands.items()), P, **kw), strict=True))
