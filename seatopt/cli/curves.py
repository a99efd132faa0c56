"""``seatopt curves``: a model's or a design's curves (modulus and phase of every output).

With ``--target``, also how far one output sits from a target curve and where it leaves
the target's range.
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

from seatopt.cli.options import add_command, add_grid, frequency_grid, parse_parameters
from seatopt.config.base import LocatedError
from seatopt.config.targets import QUANTITIES, Target, load_target
from seatopt.design.export import resolve_design
from seatopt.design.fit import FitOptions, envelope_excursions, fit_error, prepare
from seatopt.errors import ConfigError, ModelError, SeatoptWarning
from seatopt.io import provenance, write_table
from seatopt.model.core import Model
from seatopt.run.result import CURVE_GRID


def target_output(model: Model, target: Target, name: str | None) -> str:
    """Return the output a target is compared with.

    ``name``; else the sidecar's ``output``, or the output named like the target's
    quantity, when the model has it; else the only output of the target's kind and unit.
    """
    if name is not None:
        if name not in model.output_kinds:
            raise ConfigError(f"model {model.name!r} has no output {name!r}", field="--output",
                              expected=f"one of {', '.join(model.output_names)}")
        return name
    for named in (target.output, target.quantity):
        if named in model.output_kinds:
            return named
    fits = [o for o in model.output_names if model.output_kinds[o] == target.kind
            and model.output_unit(o) == target.unit]
    if len(fits) == 1:
        return fits[0]
    raise ConfigError(f"which output of {model.name!r} is the target's {target.quantity} "
                      f"[{target.unit}]? " + (f"candidates: {', '.join(fits)}" if fits else
                                              f"the model has no output of kind {target.kind!r} "
                                              f"in {target.unit!r}"),
                      field="--output", expected="--output NAME")


def compare_target(model: Model, params: dict[str, float], label: str, target: Target,
                   output: str, fine: np.ndarray, plot: str | None) -> list[str]:
    """Return the lines ``curves --target`` prints, and draw the figure if ``plot``.

    The lines are the fit (as the ``fit`` aggregate computes it) and, with an envelope,
    where the output leaves the range.
    """
    try:  # the same checks as a term's; here about --output, not a config field
        opts = prepare(FitOptions(target=str(target.file)), model, output)
    except LocatedError as err:
        raise ConfigError(str(err), file=target.file, field="--output", found=err.found) from None
    at = model.frequency_response(target.frequency, params or None, outputs=[output])
    H = at.response[0, 0]
    u = model.output_unit(output)
    fit = float(fit_error(H[None, :], target.frequency, opts)[0])
    rel = np.abs(H) / target.modulus - 1
    lines = [f"target {target.file}: {target.quantity} [{target.unit}], {target.frequency.size} "
             f"points {target.frequency[0]:g}-{target.frequency[-1]:g} Hz; source: {target.source}",
             f"{label}, output {output} at the target's frequencies: fit {fit:.4g} (aggregate fit, "
             f"scale modulus, phase weight {opts.weight_of_phase:g}); modulus error RMS "
             f"{100 * np.sqrt(np.mean(rel**2)):.1f} %, largest {100 * rel[np.argmax(np.abs(rel))]:+.1f} % "
             f"at {target.frequency[np.argmax(np.abs(rel))]:g} Hz"]
    if target.phase_deg is not None:
        d = np.degrees(np.angle(H * np.exp(-1j * np.radians(target.phase_deg))))
        k = int(np.argmax(np.abs(d)))
        lines.append(f"  phase error RMS {np.sqrt(np.mean(d**2)):.1f} deg, largest {d[k]:+.1f} deg "
                     f"at {target.frequency[k]:g} Hz")
    exc = envelope_excursions(target, np.abs(H)) if target.has_envelope else None
    if exc is not None:
        lines += exc.text(u).splitlines()
    else:
        lines.append("the target has no lower/upper range: no excursion to report")
    if plot:
        from seatopt.plots import target_figure  # deferred: matplotlib's start-up, for --plot only

        fr = model.frequency_response(fine, params or None, outputs=[output])
        phase = fr.phase_deg[0, 0]
        tgt = {"label": f"target ({target.file.name})", "frequency": target.frequency,
               "modulus": target.modulus, "lower": target.lower, "upper": target.upper,
               "model_at_points": np.abs(H),
               "outside": None if exc is None else ((np.abs(H) > target.upper)
                                                     | (np.abs(H) < target.lower))}
        if target.phase_deg is not None:  # shown on the model's branch (phase modulo 360 deg)
            ref = np.interp(target.frequency, fine, np.degrees(np.unwrap(np.radians(phase))))
            tgt["phase"] = target.phase_deg + 360 * np.round((ref - target.phase_deg) / 360)
        target_figure(plot, curves=[(label, fine, fr.magnitude[0, 0], phase)], target=tgt,
                      ylabel=f"{model.output_label(output)}" + ("" if u == "1" else f" [{u}]"),
                      title=f"{label}: {output} against {target.file.name} (fit {fit:.3g})")
        lines.append(f"wrote {plot}")
    return lines


def cmd_curves(args: argparse.Namespace) -> int:
    """Run ``seatopt curves``: write a design's curves and/or compare one with a target; the exit status."""
    model, params, label = resolve_design(args.model)
    params = {**params, **parse_parameters(args.set)}
    if args.out is None and args.target is None:
        raise ConfigError("curves writes --out FILE, or compares with --target FILE; give one",
                          field="--out", expected="e.g. --out curves.csv")
    target = load_target(args.target) if args.target else None
    output = target_output(model, target, args.output) if target is not None else None
    f = frequency_grid(args.fmin, args.fmax, args.df)
    with np.errstate(all="ignore"):  # a singular design is reported below, in one line
        fr = model.frequency_response(f, params or None, designs=[label])
    df = fr.to_pandas().drop(columns="design")  # one design: the file is its curves
    bad = ~np.isfinite(df[fr.outputs].to_numpy()).all(axis=1)
    if bad.any():  # a singular system (e.g. no spring holds a mass): refuse, never store it
        raise ModelError(f"the response is not finite at {int(bad.sum())} of {bad.size} frequencies "
                         f"(first {df.freq_hz[bad].iloc[0]:g} Hz): the system is singular there",
                         file=model.source, expected="a design whose masses are held by springs")
    if "unstable" in model.damped_modes(params or None).kinds[0]:  # the modes `describe` lists
        warnings.warn(f"{label}{' with the --set values' if args.set else ''} is unstable (a damped "
                      "mode grows: Re(lambda) > 0): its curves are not a steady-state response",
                      SeatoptWarning, stacklevel=1)
    if args.out is not None:
        write_table(df, args.out, units=df.attrs["units"], metadata={
            "model": model.name, "model_file": str(model.source), "overrides": params,
            "design": label, **provenance.record()})
        peaks = ", ".join(f"{o} max {df[o].max():.4g}{'' if fr.units[o] == '1' else ' ' + fr.units[o]} "
                          f"at {df.freq_hz[df[o].idxmax()]:.3f} Hz" for o in fr.outputs)
        print(f"wrote {args.out}: {len(df)} frequencies, modulus and phase [deg] of every output; {peaks}")
    if target is not None:
        assert output is not None  # chosen with the target above
        print("\n".join(compare_target(model, params, label, target, output, f, args.plot)))
    elif args.plot:
        from seatopt.plots import response_figure  # deferred: matplotlib's start-up, for --plot only

        response_figure([(label, fr)], args.plot, title=f"{label}: modulus of every output")
        print(f"wrote {args.plot}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``curves`` to the ``seatopt`` parser."""
    g = CURVE_GRID
    c = add_command(sub, "curves", cmd_curves, shared=["parameters"],
                    help="write a model's or design's curves (modulus and phase of every output; "
                    "CSV or Parquet, from the --out suffix); with --target, compare one output "
                    "with a target curve and say where it leaves the target's range", examples=[
                        "seatopt curves harsha9 --out c.csv",
                        "seatopt curves headrest10 --set k5h=8000 --out c.parquet --plot c.png",
                        "seatopt curves best.yaml --fmin 0.1 --fmax 20 --df 0.005 --out best.csv",
                        "seatopt curves harsha9 --target configs/targets/harsha9_synthetic_sth.csv "
                        "--plot fit.png"])
    c.add_argument("model", help="model name, model .yaml or design .yaml (seatopt export), "
                   "e.g. harsha9 or best.yaml")
    add_grid(c, (g.fmin, g.fmax, g.df), examples=(0.5, 30, 0.005))
    c.add_argument("--out", default=None, help="output file; .csv writes CSV, .parquet "
                   "Parquet with units; columns freq_hz, then per output <output> (modulus) and "
                   "<output>_phase_deg, e.g. --out curves.csv")
    c.add_argument("--plot", default=None, help="also draw the curves (with --target: the output "
                   "against the target and its range) to this PNG, e.g. --plot curves.png")
    c.add_argument("--target", default=None, help="a target table (.csv or .parquet with its .yaml "
                   "sidecar, docs/guide/occupants.md): print the fit and the frequency intervals "
                   "outside its range, e.g. --target configs/targets/harsha9_synthetic_sth.csv")
    c.add_argument("--output", default=None, help="the output compared with --target (default: the "
                   f"one named like the target's quantity, {', '.join(QUANTITIES)}, or the only "
                   "one of its kind and unit), e.g. --output sth")
