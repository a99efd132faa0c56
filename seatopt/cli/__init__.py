"""The ``seatopt`` command line: a thin layer over the Python API.

One module per command group (:data:`GROUPS`): :mod:`~seatopt.cli.curves`,
:mod:`~seatopt.cli.describe`, :mod:`~seatopt.cli.target` (one command each: a model's
curves and targets, its description), :mod:`~seatopt.cli.models` (bench),
:mod:`~seatopt.cli.experiments` (run, validate, export),
:mod:`~seatopt.cli.studies` (sweep, collect, pareto, compare, table11, replay),
:mod:`~seatopt.cli.comfort` (ride, comfort), :mod:`~seatopt.cli.seat_test`, :mod:`~seatopt.cli.sensitivity`,
:mod:`~seatopt.cli.report`; the options they share are defined once, as parent parsers, in
:mod:`~seatopt.cli.options`.

User errors (:class:`~seatopt.errors.SeatoptError`) print one line and exit with status
2; Ctrl-C prints one line and exits with status 130.
"""

from __future__ import annotations

import argparse
import errno
import io
import os
import signal
import sys
import warnings
from collections.abc import Callable, Sequence
from importlib import metadata
from types import FrameType
from typing import Any

from seatopt.cli import (
    comfort,
    curves,
    describe,
    experiments,
    models,
    report,
    seat_test,
    sensitivity,
    studies,
    target,
)
from seatopt.errors import SeatoptError, SeatoptWarning, one_line

DESCRIPTION = "seatopt: vehicle seat design on lumped-parameter seated-occupant models."
# The command groups, one module each, in the order of `seatopt --help`.
GROUPS = (curves, describe, target, models, experiments, studies, comfort, seat_test, sensitivity,
          report)


def build_parser() -> argparse.ArgumentParser:
    """Return the ``seatopt`` parser, with the commands of every module of :data:`GROUPS`."""
    p = argparse.ArgumentParser(
        prog="seatopt", description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  seatopt describe harsha9\n  seatopt run harsha9_rms_w0.5 --seeds 5\n"
        "  seatopt export runs/harsha9_rms_w0.5/<run-id> --out best.yaml\n"
        "  seatopt compare harsha9 best.yaml --out compare.png\n\n"
        "Run 'seatopt <command> --help' for a command's options and examples.")
    p.add_argument("--version", action="version", version=f"seatopt {metadata.version('seatopt')}",
                   help="print the version and exit, e.g. seatopt --version")
    sub = p.add_subparsers(dest="command", required=True, metavar="command")

    for group in GROUPS:
        group.register(sub)
    return p


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that it unwinds like Ctrl-C.

    Temporary files are removed and the workers stopped; finished seeds are kept.
    """


def _raise_terminated(signum: int, frame: object) -> None:
    raise Terminated


def _on_sigterm() -> Callable[[int, FrameType | None], Any] | int | None:
    """Turn SIGTERM into :class:`Terminated` (main thread only); returns the old handler."""
    try:
        return signal.signal(signal.SIGTERM, _raise_terminated)
    except ValueError:  # not the main thread (an embedding application)
        return None


_OUTPUT_ERRNOS = {errno.ENOSPC, errno.EFBIG, errno.EPIPE, errno.EIO, errno.EDQUOT, errno.EBADF}


class _ClosedStdout(io.TextIOBase):
    """``sys.stdout`` of a command started with stdout closed (``>&-``): every write fails.

    Python sets ``sys.stdout`` to None then, and ``print`` to None writes nothing: the
    output would be lost with exit status 0. A write here is an output error instead,
    as on a full disk.
    """

    def write(self, text: str) -> int:
        raise OSError(errno.EBADF, "standard output is closed")


def _quiet_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's final flush cannot fail again."""
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def _say(line: str) -> None:
    try:
        print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def _notices() -> Callable[..., None]:
    """Return a ``warnings.showwarning`` that prints a :class:`SeatoptWarning` once, as one line.

    ``seatopt: warning: <message>`` on stderr, without the source path and line Python's
    own format shows; other warnings are shown as Python shows them.
    """
    shown: set[str] = set()
    python = warnings.showwarning

    def show(message: Warning | str, category: type[Warning], filename: str, lineno: int,
             file: Any = None, line: str | None = None) -> None:
        if not issubclass(category, SeatoptWarning):
            python(message, category, filename, lineno, file, line)
            return
        text = f"seatopt: warning: {one_line(str(message))}"
        if text not in shown:
            shown.add(text)
            print(text, file=sys.stderr)
    return show


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``seatopt`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    previous = _on_sigterm()
    closed = sys.stdout is None
    if closed:
        sys.stdout = _ClosedStdout()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always", SeatoptWarning)  # each shown once, by _notices
            warnings.showwarning = _notices()
            return int(args.func(args) or 0)
    except Terminated:
        _say("seatopt: terminated (SIGTERM); finished results are kept, run again to resume")
        return 143
    except SeatoptError as err:
        print(f"seatopt: error: {err}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into `head` and closed
        _quiet_stdout()
        _say("seatopt: output closed (broken pipe); finished results are kept, run again to resume")
        return 141
    except OSError as exc:
        if exc.errno not in _OUTPUT_ERRNOS:
            raise
        _quiet_stdout()  # stdout on a full disk or /dev/full
        _say(f"seatopt: error: cannot write the output ({exc.strerror}); finished results are kept")
        return 1
    except KeyboardInterrupt:
        print("seatopt: interrupted; finished results are kept, run again to resume",
              file=sys.stderr)
        return 130
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        if closed:
            sys.stdout = None


if __name__ == "__main__":
    sys.exit(main())
