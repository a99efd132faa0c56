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
