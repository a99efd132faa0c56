"""What every output records so that a number can be traced: versions, commit, hashes."""

from __future__ import annotations

import hashlib
import platform
import subprocess
import sys
from datetime import UTC, datetime
from functools import cache
from importlib import metadata
from pathlib import Path
from typing import Any

PACKAGE = Path(__file__).resolve().parent.parent  # the seatopt package folder
PACKAGES = ("seatopt", "numpy", "scipy", "pydantic", "pyyaml", "pymoo", "cma", "pandas", "pyarrow", "numba",
            "llvmlite")


@cache
def versions() -> dict[str, str]:
    """Python and the installed versions of the packages results depend on."""
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


@cache
def git_commit() -> str:
    """Return the source tree's commit, with ``-dirty`` when it has uncommitted changes."""
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=PACKAGE, capture_output=True,
                              text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=PACKAGE, capture_output=True, text=True, timeout=10).stdout
        return head + ("-dirty" if dirty.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


# What computes the numbers stored in a run folder: these subpackages of seatopt (writing
# and hashing them, reading and validating configs, the model and its response, the comfort
# weightings, spectra and aggregates, the design problem, the GA, the run folder's rows and
# grid check), and these distributions. The CLI,
# plots, benchmarks and study reports are left out: they present numbers, they do not make them.
NUMERIC_SUBPACKAGES = ("io", "config", "model", "comfort", "design", "optimize", "run")
NUMERIC_DISTRIBUTIONS = ("seatopt", "numpy", "scipy", "pymoo", "cma")


@cache
def source_hash() -> str:
    """Hash the numerical source files (:data:`NUMERIC_SUBPACKAGES`) by SHA-256 (hex, 16 characters).

    Each file enters by its path relative to the package and its content.
    """
    h = hashlib.sha256()
    for sub in NUMERIC_SUBPACKAGES:
        for f in sorted((PACKAGE / sub).rglob("*.py")):
            h.update(f.relative_to(PACKAGE).as_posix().encode() + b"\0")
            h.update(f.read_bytes() + b"\0")
    return h.hexdigest()[:16]


@cache
def code_identity() -> dict[str, str]:
    """Identify the code behind a number.

    Python, the versions of :data:`NUMERIC_DISTRIBUTIONS` and the hash of the numerical
    source files. It is part of every run id, so a run folder never holds seeds of two
    code versions.
    """
    v = versions()
    return {"python": v["python"], **{n: v[n] for n in NUMERIC_DISTRIBUTIONS},
            "source": source_hash()}


def now() -> str:
    """Return the current UTC time, ISO 8601."""
    return datetime.now(UTC).isoformat(timespec="seconds")


def record() -> dict[str, Any]:
    """Return the provenance block stored in every output."""
    return {
        "versions": versions(),
        "git_commit": git_commit(),
        "code": code_identity(),
        "platform": platform.platform(),
        "argv": sys.argv,
    }
