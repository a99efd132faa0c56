"""``seatopt target``: write a target curve (table and sidecar) from one output of a model.

The model may be a design's. It serves a synthetic calibration: the worked example of
docs/guide/occupants.md, or an identification check of a model's parameters.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from seatopt.cli.options import add_command, add_grid, frequency_grid, parse_parameters, require
from seatopt.config.targets import write_target
from seatopt.design.export import resolve_design
from seatopt.errors import ConfigError
from seatopt.io import check_output_file


def cmd_target(args: argparse.Namespace) -> int:
    """Run ``seatopt target``: write one output's curve as a target table and sidecar; the exit status."""
    for out in (args.out, Path(args.out).with_suffix(".yaml")):  # the table and its sidecar
        check_output_file(out)
    model, params, label = resolve_design(args.model)
    params = {**params, **parse_parameters(args.set)}
    if args.output not in model.output_kinds:
        raise ConfigError(f"model {model.name!r} has no output {args.output!r}", field="output",
                          expected=f"one of {', '.join(model.output_names)}")
    require(0 <= args.envelope < 1, "--envelope is a fraction of the modulus in [0, 1)", "--envelope",
            args.envelope)
    if not args.source.strip():
        raise ConfigError("--source must say where the curve comes from", field="--source")
    f = frequency_grid(args.fmin, args.fmax, args.df)
    fr = model.frequency_response(f, params or None, outputs=[args.output])
    mod, phase = fr.magnitude[0, 0], fr.phase_deg[0, 0]
    if not (np.isfinite(mod).all() and (mod > 0).all()):
        raise ConfigError(f"output {args.output} is not finite and > 0 on the grid: no target",
                          field="output", expected="a grid where the output is finite and non-zero")
    kind, unit = model.output_kinds[args.output], model.output_unit(args.output)
    quantity = kind if kind != "response" else "transmissibility" if unit == "1" else "response"
    overrides = ", ".join(f"{k}={v:g}" for k, v in sorted(params.items())) or "nominal parameters"
    e = args.envelope
    target = write_target(
        args.out, f, mod, phase_deg=None if args.no_phase else phase,
        lower=mod * (1 - e) if e else None, upper=mod * (1 + e) if e else None,
        quantity=quantity, unit=unit, description=args.description, output=args.output,
        source=f"{args.source} (computed by seatopt target from {label}, output {args.output}, "
               f"{overrides}" + (f"; range +-{100 * e:g} % of the modulus" if e else "") + ")")
    print(f"wrote {args.out} and {target.file.with_suffix('.yaml').name}: {target!r}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``target`` to the ``seatopt`` parser."""
    t = add_command(sub, "target", cmd_target, shared=["parameters"],
                    help="write a target curve (table and .yaml sidecar) from one output of a model "
                    "or design: a synthetic target for a calibration", examples=[
                        "seatopt target harsha9 sth --set k54=4000 --set c54=300 --fmin 0.5 "
                        "--fmax 20 --df 0.25 --source 'synthetic' --out t.csv",
                        "seatopt target fairley_griffin1989_sdof apparent_mass --envelope 0.1 "
                        "--source 'synthetic' --out am.parquet"])
    t.add_argument("model", help="model name, model .yaml or design .yaml, e.g. harsha9")
    t.add_argument("output", help="the output whose modulus and phase become the target, e.g. sth")
    t.add_argument("--out", required=True, help="the table, .csv or .parquet (its sidecar goes "
                   "beside it, .yaml), e.g. --out targets/sth.csv")
    t.add_argument("--source", required=True, help="where the curve comes from, said in the "
                   "sidecar (the command adds the model and parameters), e.g. --source synthetic")
    add_grid(t, (0.5, 20.0, 0.25), examples=(0.5, 20, 0.5))
    t.add_argument("--envelope", type=float, default=0.0, help="a range of +- this fraction of "
                   "the modulus as lower/upper columns (default 0: none), e.g. --envelope 0.1")
    t.add_argument("--no-phase", action="store_true", help="leave the phase column out, "
                   "e.g. --no-phase")
    t.add_argument("--description", default="", help="a description for the sidecar, "
                   "e.g. --description 'a stiffer neck'")
