"""What the commands share: :func:`add_command`, the option blocks and their parsers.

The option blocks are those every command that runs experiments takes (argparse parent
parsers, defined once here, in :data:`BLOCKS`).

``--seeds`` (``seeds``), ``--set FIELD=VALUE`` (``set``), ``--workers`` (``workers``),
``--scheduler`` (``scheduler``), ``--out`` as the root of the run folders (``out``) and
``--fresh`` (``fresh``); ``--set NAME=VALUE`` on a model's parameters (``parameters``). A
command takes them with ``add_command(..., shared=("seeds", "set", ...))``.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from seatopt.config import limits
from seatopt.config.terms import FREQUENCY_EXPECTED, Grid, omega_squared_overflows
from seatopt.config.yamlio import MAX_DEPTH, parse_yaml
from seatopt.design.experiment import load_experiment
from seatopt.errors import ConfigError
from seatopt.run.executors import default_workers


def add_command(sub: argparse._SubParsersAction, name: str, func: Callable[[argparse.Namespace], int],
                *, help: str, examples: Sequence[str], shared: Sequence[str] = (),
                **kwargs: Any) -> argparse.ArgumentParser:
    """Add a subcommand run by ``func`` whose ``--help`` ends with worked examples.

    ``shared`` names the option blocks of :data:`BLOCKS` it takes, in the order of its
    ``--help`` (their parent parsers). Every subcommand is made with this helper, and every
    argument's help says what it is and gives an example (``e.g. ...``);
    ``tests/cli/test_cli_help.py`` checks both.
    """
    epilog = "examples:\n" + "\n".join(f"  {e}" for e in examples)
    p = sub.add_parser(name, help=help, description=help, epilog=epilog,
                       parents=[BLOCKS[b] for b in shared],
                       formatter_class=argparse.RawDescriptionHelpFormatter, **kwargs)
    p.set_defaults(func=func)
    return p


def run_folder(text: str) -> Path:
    """Return the run folder ``text`` names: a folder, or an experiment name (its run folder)."""
    folder = Path(text)
    return folder if folder.is_dir() else load_experiment(text).run_dir


def require(ok: bool, message: str, flag: str, found: object) -> None:
    """Refuse an option's value unless ``ok``: a :class:`ConfigError` on ``flag`` saying ``message``."""
    if not ok:
        raise ConfigError(message, field=flag, found=str(found))


def parse_parameters(items: Sequence[str]) -> dict[str, float]:
    """``--set NAME=VALUE`` on model parameters: ``{name: value [SI]}``, finite numbers."""
    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise ConfigError("--set takes NAME=VALUE", field="--set", found=repr(item))
        try:
            number = float(value)
        except ValueError:
            raise ConfigError(f"--set {name}: not a number", field="--set", expected="a number",
                              found=repr(value)) from None
        if not np.isfinite(number):
            raise ConfigError(f"--set {name}: must be finite", field="--set", found=value)
        out[name.strip()] = number
    return out


def add_grid(p: argparse.ArgumentParser, defaults: Sequence[float], examples: Sequence[float]) -> None:
    """Add ``--fmin``, ``--fmax`` and ``--df`` [Hz] (read by :func:`frequency_grid`) to ``p``."""
    what = {"fmin": "lowest frequency", "fmax": "highest frequency", "df": "frequency step"}
    for (name, text), value, example in zip(what.items(), defaults, examples, strict=True):
        p.add_argument(f"--{name}", type=float, default=value,
                       help=f"{text} [Hz] (default {value:g}), e.g. --{name} {example:g}")


def frequency_grid(fmin: float, fmax: float, df: float) -> np.ndarray:
    """Inclusive grid ``fmin, fmin+df, ..., fmax`` [Hz], validated."""
    if not all(np.isfinite(v) for v in (fmin, fmax, df)):
        raise ConfigError("frequencies must be finite", field="--fmin/--fmax/--df")
    if fmin < 0:
        raise ConfigError("fmin must be >= 0", field="--fmin", found=str(fmin))
    if fmin >= fmax:
        raise ConfigError("fmin must be below fmax", field="--fmin", found=f"{fmin} >= {fmax}")
    if df <= 0:
        raise ConfigError("df must be > 0", field="--df", found=str(df))
    n = (fmax - fmin) / df + 1
    if n > limits.get("grid_points"):
        raise ConfigError(limits.message("grid_points", int(min(n, 1e300))), field="--df", found=str(df))
    if omega_squared_overflows(fmax):
        raise ConfigError("fmax too high: omega^2 overflows", field="--fmax",
                          expected=FREQUENCY_EXPECTED, found=f"{fmax:g} Hz")
    return Grid(fmin=fmin, fmax=fmax, df=df).points()


def _workers(text: str) -> int:
    """``--workers``: a whole number from 1 to the limit ``workers``."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if not 1 <= n <= limits.get("workers"):
        raise argparse.ArgumentTypeError(
            f"{n} is outside 1 .. {limits.get('workers')} (lift the limit with "
            f"{limits.env('workers')}=N)")
    return n


def _seed_number(text: str) -> int:
    value = int(text)
    if not 0 <= value <= limits.INT64_MAX:
        raise ConfigError("a seed must lie in 0 .. 2**63 - 1 (stored as int64)",
                          field="--seeds", found=text.strip())
    return value


def parse_seeds(text: str | None) -> list[int] | None:
    """Read ``--seeds``: ``N`` (0..N-1), ``A:B`` or a comma list.

    Refused before any list is built when it selects more seeds than the limit ``seeds``.
    """
    if text is None:
        return None
    cap = limits.get("seeds")
    try:
        if ":" in text:
            a, b = (_seed_number(x) if x.strip() else None for x in text.split(":"))
            if a is None or b is None:
                raise ValueError
            count, make = b - a, lambda: list(range(a, b))
        elif "," in text or text.strip().startswith("["):
            parts = [x for x in text.strip().strip("[]").split(",") if x.strip()]
            count, make = len(parts), lambda: [_seed_number(x) for x in parts]
        else:
            n = int(text)
            if n > limits.INT64_MAX:
                raise ConfigError("N must be at most 2**63 - 1", field="--seeds", found=text)
            count, make = n, lambda: list(range(n))
        if count > cap:
            raise ConfigError(f"selects {count} seeds; the limit is {cap} (a resource limit; "
                              f"lift it with the environment variable {limits.env('seeds')}=N)",
                              field="--seeds", found=repr(text))
        seeds = make()
    except ValueError as exc:
        if isinstance(exc, ConfigError):
            raise
        raise ConfigError("--seeds takes N (0..N-1), A:B or a comma list", field="--seeds",
                          found=repr(text)[:80]) from None
    if not seeds:
        raise ConfigError("--seeds selects no seed", field="--seeds", found=repr(text))
    if len(set(seeds)) != len(seeds):
        raise ConfigError("--seeds lists a seed twice", field="--seeds", found=repr(text)[:80])
    return seeds


def parse_overrides(items: list[str]) -> dict:
    """Read ``--set FIELD=VALUE`` on config fields: ``{dotted field: value}``.

    Each value is read as YAML under the rules of a file (YAML 1.2, no aliases, no tags).
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError("--set takes FIELD=VALUE (e.g. objective.w1=0.3)", field="--set",
                              found=repr(item)[:80])
        parts = key.split(".")
        if len(parts) > MAX_DEPTH or not all(p.strip() for p in parts):
            raise ConfigError(f"--set {key[:40]}: not a dotted field path of at most {MAX_DEPTH} names",
                              field="--set", expected="e.g. objective.w1", found=repr(key)[:80])
        cap = limits.get("set_chars")
        if len(value) > cap:
            raise ConfigError(f"--set {key}: the value has {len(value)} characters; the limit is {cap} "
                              f"(lift it with the environment variable {limits.env('set_chars')}=N)",
                              field="--set")
        if not value.strip():
            out[key] = None
            continue
        try:
            out[key], _ = parse_yaml(value, "--set")
        except ConfigError as exc:  # same rules as a file: YAML 1.2, no aliases, no tags
            raise ConfigError(f"--set {key}: the value is not valid here ({exc.message})",
                              field="--set", found=repr(value)[:80]) from None
    return out


# --------------------------------------------------------------------------- option blocks

def _block(*flags: str, **kwargs: Any) -> argparse.ArgumentParser:
    """Make a parent parser holding one option."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument(*flags, **kwargs)
    return p


CORES = default_workers()
# The option blocks a command names in add_command(shared=...), each one parent parser.
BLOCKS = {
    "seeds": _block("--seeds", help="N (seeds 0..N-1), A:B or a comma list, instead of the file's "
                    "seeds, e.g. --seeds 10 or --seeds 3,7"),
    "set": _block("--set", action="append", default=[], metavar="FIELD=VALUE",
                  help="override a config field (repeatable), e.g. --set objective.w1=0.3"),
    "workers": _block("--workers", type=_workers, default=CORES,
                      help=f"local processes (default: all cores, {CORES}); 1 runs in this process, "
                      "e.g. --workers 2"),
    "scheduler": _block("--scheduler", metavar="ADDRESS", help="run on a running Dask scheduler "
                        "instead of local processes, e.g. --scheduler tcp://127.0.0.1:8786"),
    "out": _block("--out", default=None, help="where the run folders go (default: the file's "
                  "output, runs; a sweep's: runs/sweeps), e.g. --out /tmp/runs"),
    "fresh": _block("--fresh", action="store_true", help="delete the run folder(s) first and "
                    "recompute every seed (default: reuse finished seeds), e.g. --fresh"),
    "parameters": _block("--set", action="append", default=[], metavar="NAME=VALUE",
                         help="override a model parameter in SI units (repeatable), e.g. --set k5h=8000"),
}
