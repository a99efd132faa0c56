"""Where seatopt looks for named model and experiment files."""

from __future__ import annotations

import os
from pathlib import Path

from seatopt.errors import ConfigError

PACKAGE = Path(__file__).resolve().parent.parent  # the seatopt package folder


def config_dirs(kind: str) -> list[Path]:
    """Folders searched, in order, for ``configs/<kind>/<name>.yaml``.

    ``$SEATOPT_CONFIG_PATH`` (``os.pathsep``-separated roots) first, then ``./configs``,
    then the files shipped with the package (the wheel's copy, or the source tree's).
    """
    roots = [Path(p) for p in os.environ.get("SEATOPT_CONFIG_PATH", "").split(os.pathsep) if p]
    roots += [Path.cwd() / "configs", PACKAGE / "_configs", PACKAGE.parent / "configs"]
    seen: list[Path] = []
    for root in roots:
        d = (root / kind).resolve()
        if d not in seen and d.is_dir():
            seen.append(d)
    return seen


def looks_like_path(name: str) -> bool:
    """Tell whether ``name`` is a file path rather than a bare config name."""
    return name.endswith((".yaml", ".yml")) or os.sep in name or "/" in name


def resolve(name_or_path: str | Path, kind: str) -> Path:
    """Find the file of a config name (``harsha9``) or path.

    Parameters
    ----------
    name_or_path : str or Path
        A bare name, searched for in :func:`config_dirs`, or a path, returned as it is.
    kind : str
        The folder under ``configs/``: ``models``, ``experiments``, ``studies``, ``sweeps``,
        ``comfort``.

    Returns
    -------
    Path
        The file.

    Raises
    ------
    ConfigError
        No file of that name; the message lists the known names.
    """
    text = str(name_or_path)
    if isinstance(name_or_path, Path) or looks_like_path(text):
        return Path(text)
    for found in (d / f"{text}{ext}" for d in config_dirs(kind) for ext in (".yaml", ".yml")):
        if found.is_file():
            return found
    known = available(kind)
    raise ConfigError(
        f"unknown {kind[:-1]} name {text!r}",
        expected=f"one of {', '.join(known)} or a path to a .yaml file" if known else "a path",
    )


def available(kind: str) -> list[str]:
    """Names of the shipped and local configs of ``kind``."""
    return sorted({p.stem for d in config_dirs(kind) for p in d.glob("*.y*ml")})
