"""Resource limits: what a config or command line may ask for before any work starts.

Each limit has a default that is far above what the study needs and far below what
would exhaust a workstation, and an environment variable that lifts it
(``SEATOPT_MAX_<NAME>``, e.g. ``SEATOPT_MAX_POPULATION=200000``). A request beyond a
limit is a :class:`~seatopt.errors.ConfigError` (exit status 2) that names the limit
and the variable.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator

from seatopt.errors import ConfigError

# name: (default, what it bounds)
DEFAULTS: dict[str, tuple[int, str]] = {
    "grid_points": (200_000, "points of one frequency grid (an objective's: the grid check uses "
                    "10x; a comfort spec's)"),
    "population": (100_000, "GA population"),
    "generations": (1_000_000, "GA max_generations"),
    "seeds": (100_000, "seeds in one run"),
    "evaluations": (2_000_000_000, "population x max_generations x seeds of one run"),
    "batch_values": (100_000_000, "seeds x population x band (or target) points evaluated per "
                     "generation"),
    "islands": (10_000, "GA islands"),
    "polish": (100_000_000, "polish evaluations per seed"),
    "workers": (1024, "worker processes"),
    "yaml_bytes": (4_000_000, "bytes of one YAML file"),
    "record_samples": (20_000_000, "samples of one measured input record (as read and as simulated)"),
    "set_chars": (10_000, "characters of one --set value"),
    "samples": (1_000_000, "Monte Carlo samples of one tolerance study"),
    "time_samples": (5_000_000, "time steps of one simulated history ((warm-up + duration) x "
                     "rate x substeps: ride, time-domain terms, seat tests)"),
    "table_rows": (1_000_000, "rows of one table (an input PSD, a target curve)"),
    "sweep_points": (100_000, "points of one sweep (base experiments x the axes' values)"),
}
INT64_MAX = 2**63 - 1


def env(name: str) -> str:
    """Return the environment variable that lifts limit ``name``."""
    return f"SEATOPT_MAX_{name.upper()}"


_lifted = 0


@contextlib.contextmanager
def lifted() -> Iterator[None]:
    """Lift the work limits inside (file and ``--set`` sizes still apply).

    For configs derived from one already checked: the grid check's ten times finer grid
    evaluates one design at a time.
    """
    global _lifted
    _lifted += 1
    try:
        yield
    finally:
        _lifted -= 1


def get(name: str) -> int:
    """Return the current value of limit ``name``.

    Parameters
    ----------
    name : str
        A key of :data:`DEFAULTS`.

    Returns
    -------
    int
        The environment variable :func:`env` names, else the default.

    Raises
    ------
    ConfigError
        The variable is not a whole number >= 1.
    """
    if _lifted and name not in ("yaml_bytes", "set_chars"):
        return 2**62
    default, _ = DEFAULTS[name]
    text = os.environ.get(env(name))
    if text is None or not text.strip():
        return default
    try:
        value = int(text)
    except ValueError:
        raise ConfigError(f"{env(name)} must be a whole number", field=env(name), found=repr(text)) from None
    if value < 1:
        raise ConfigError(f"{env(name)} must be >= 1", field=env(name), found=repr(text))
    return value


def message(name: str, value: int | float | str) -> str:
    """Return ``"... exceeds the limit N ... SEATOPT_MAX_X=N"`` for ``value`` of limit ``name``."""
    what = DEFAULTS[name][1]
    if isinstance(value, int | float) and abs(value) >= 1e15:  # 1e+300, not 301 digits
        value = f"{float(value):.3g}"
    return (f"{value} {what} exceeds the limit {get(name)} (a resource limit; lift it with "
            f"the environment variable {env(name)}=N)")


def check(name: str, value: int | float) -> None:
    """Raise ValueError (for a pydantic validator) if ``value`` exceeds limit ``name``."""
    if value > get(name):
        raise ValueError(message(name, value))
