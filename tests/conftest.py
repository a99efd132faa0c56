"""Fixtures shared by every test folder (the layout: tests/README.md).

Plain values and functions that test modules need when they are imported (the seat
variables in parametrize lists, ``random_designs``, ``assert_error_line``, the repository
paths) are in the package ``tests/helpers/``, imported as ``from helpers import ...``: pytest
documents conftest.py as a file it loads, not a module to import (a second conftest.py in
a subfolder would replace this one under the module name ``conftest``).

``make test`` runs the suite on both cores (pytest-xdist, ``-n 2 --dist loadgroup``);
:func:`pytest_collection_modifyitems` keeps some files' tests on one worker, in order
(:data:`ONE_WORKER`; tests/README.md says why).
"""

from __future__ import annotations

import os
import random
import zlib
from pathlib import Path

import pytest

KILL_SEED = "SEATOPT_TEST_KILL_SEED"  # the environment variable that draws other kill times

# Files whose tests run on one pytest-xdist worker, one after another, under
# ``--dist loadgroup`` (an ``xdist_group`` mark; without xdist the mark does nothing).
# "timing": tests that kill a run (and its pool of worker processes) at a moment drawn
# from ``kill_times`` or at its first seed file, start a Dask cluster or scheduler, or
# bound a wall time; run one at a time they never compete with each other's worker pools.
# The others: files with a module-scoped fixture that runs the optimiser (a reference run,
# a sweep); on one worker it is computed once, not once per worker.
ONE_WORKER = {
    "run/test_interrupt.py": "timing",
    "run/test_attack_resume.py": "timing",
    "run/test_attack_env.py": "timing",
    "run/test_attack_dask.py": "timing",
    "studies/test_sweep.py": "timing",
    "cli/test_outputs.py": "outputs",  # runs: two cells, each run in full
    "cli/test_cli_decisions.py": "decisions",  # comfort_run, front: a run and a Pareto front
    "cli/test_attack_paths.py": "attack_paths",  # stored_run
    "run/test_pipeline.py": "pipeline",  # run: the cell end to end
    "run/test_attack_heal.py": "attack_heal",  # finished
    "studies/test_replay.py": "replay",  # small_run
    "studies/test_report.py": "report",  # comfort_report
    "studies/test_reference.py": "reference",  # recomputed: the reference cells evaluated again
}


@pytest.fixture
def kill_times(request) -> random.Random:
    """The random stream an interrupt test draws the moments at which it kills a run from.

    Seeded by the test's name (function and parameters, not its file), so every run of the
    suite kills at the same moments and a failure replays; ``SEATOPT_TEST_KILL_SEED=<int>``
    draws other moments. The seed is printed, and pytest shows it with a failing test.
    """
    given = os.environ.get(KILL_SEED)
    seed = int(given) if given else zlib.crc32(request.node.name.encode())
    print(f"kill times: seed {seed} ({KILL_SEED}={seed} draws them again)")
    return random.Random(seed)


def pytest_collection_modifyitems(config, items) -> None:
    """Mark the tests of each file in :data:`ONE_WORKER` with its ``xdist_group``."""
    tests = Path(__file__).parent
    for item in items:
        try:
            rel = item.path.relative_to(tests).as_posix()
        except ValueError:  # a test outside tests/ (not collected by default)
            continue
        group = ONE_WORKER.get(rel)
        if group is not None:
            item.add_marker(pytest.mark.xdist_group(group))
