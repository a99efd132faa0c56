"""``seatopt describe``: what a model or a design is, as text or (``--json``) data.

Its DOFs, elements, outputs, natural frequencies, damped modes, M and K; ``--json``
writes them as data for scripts.
"""

from __future__ import annotations

import argparse
import json

from seatopt.cli.options import add_command
from seatopt.design.export import resolve_design
from seatopt.io import check_output_file, write_json


def cmd_describe(args: argparse.Namespace) -> int:
    """Run ``seatopt describe``: print (or write as JSON) a model's or design's summary; the exit status."""
    if args.json not in (None, "-"):
        check_output_file(args.json)  # before the model is read
    model, params, label = resolve_design(args.model)
    if args.json is not None:
        data = {**model.summary(params or None), "design": {"label": label, "parameters": params}}
        if args.json == "-":
            print(json.dumps(data, indent=2))
        else:
            write_json(args.json, data, sort_keys=False)
            print(f"wrote {args.json}: {model.name}, {len(model.dofs)} DOFs, "
                  f"{len(data['damped_modes'])} damped modes")
        return 0
    if params:
        print(f"design {label}: " + ", ".join(f"{k}={v:g}" for k, v in sorted(params.items())))
    print(model.describe(params or None))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``describe`` to the ``seatopt`` parser."""
    d = add_command(sub, "describe", cmd_describe, help="print a model's DOFs, elements, outputs, undamped "
                    "natural frequencies, damped modes (frequency, damping ratio, shape), M and K "
                    "(at a design's parameters for a design file)",
                    examples=["seatopt describe harsha9", "seatopt describe best.yaml",
                              "seatopt describe harsha9 --json harsha9.json",
                              "seatopt describe fairley_griffin1989_sdof --json -"])
    d.add_argument("model", help="model name, model .yaml or design .yaml, e.g. headrest10")
    d.add_argument("--json", default=None, metavar="FILE",
                   help="write the summary and the damped modes as JSON to FILE instead of the "
                   "text ('-': to standard output; schema in docs/guide/occupants.md), "
                   "e.g. --json model.json")
