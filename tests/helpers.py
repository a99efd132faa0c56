"""Helpers shared by several test modules."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path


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
