"""``seatopt bench``: the evaluation-speed figures.

``curves``, ``describe`` and ``target`` have their own modules.
"""

from __future__ import annotations

import argparse

from seatopt.cli.options import add_command


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``bench`` to the ``seatopt`` parser."""
    def run_bench(args: argparse.Namespace) -> int:
        from seatopt.bench import frequency  # deferred: it may re-execute itself to pin BLAS to one thread

        return frequency.main(args.args)

    # Its options belong to seatopt.bench.frequency's own parser: prefix_chars="\0" passes them on.
    b = add_command(sub, "bench", run_bench, add_help=False, prefix_chars="\0",
                    help="print evaluation-speed figures (options: seatopt bench --help)",
                    examples=["seatopt bench", "seatopt bench --help"])
    b.add_argument("args", nargs="*", help="options of seatopt bench, e.g. --help")

