"""``seatopt ride`` and ``seatopt comfort``: ride comfort of a model, a design or a run's optimum."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from seatopt.cli.options import add_command, parse_parameters, require
from seatopt.comfort import spectra as sp
from seatopt.comfort.exposure import (
    T0_HOURS,
    WBV_LIMITS,
    DailyExposureValue,
    TotalValue,
    overall_values,
)
from seatopt.comfort.metrics import ComfortEvaluator, ComfortSpec, comfort_categories, load_comfort
from seatopt.config.base import folder_name
from seatopt.design.diagnostics import best_position
from seatopt.design.export import resolve_design
from seatopt.errors import ConfigError
from seatopt.io import (
    check_output_folder,
    check_table_path,
    config_hash,
    provenance,
    write_json,
    write_parquet,
    write_table,
)
from seatopt.model.core import Model, load_model
from seatopt.run.stored import read_record, read_table


def design_from(target: str, sets: dict[str, float], run_seed: int | None = None
                ) -> tuple[Model, np.ndarray, str, dict[str, Any]]:
    """Return ``(model, parameter row (1, P), label, info)`` of a model, a design or a run.

    ``target`` is a model name/path, a design file (``seatopt export``) or a run folder.

    A run folder (holding ``run.json`` and ``optima.parquet``) gives its model with the
    experiment's parameter overrides and the optimum of its best seed (feasible first, then
    lowest objective, then lowest seed), or of ``run_seed``. ``sets`` overrides parameters on top.
    """
    folder = Path(target)
    if folder.is_dir():
        run_json, optima_file = folder / "run.json", folder / "optima.parquet"
        if not (run_json.is_file() and optima_file.is_file()):
            raise ConfigError("not a finished run folder (no run.json and optima.parquet)", file=folder)
        run = read_record(run_json)  # one located line if damaged; a FIFO is not opened
        cfg = run["config"]
        if not (isinstance(cfg.get("model"), dict) and isinstance(cfg.get("variables"), dict)
                and isinstance(run.get("experiment"), str)):
            raise ConfigError("the run's config has no model and variables mappings, or no experiment",
                              file=run_json, expected="the run record seatopt wrote")
        model_file = Path(run.get("model_file") or "")
        model = load_model(model_file if model_file.is_file() else cfg["model"].get("name", ""))
        optima = read_table(optima_file, ["seed", "objective", *cfg["variables"]], limit=False)
        if run_seed is None:  # a feasible seed first (constrained runs), then the lowest objective
            best = optima.iloc[best_position(optima)]
        else:
            if run_seed not in set(optima["seed"]):
                raise ConfigError(f"the run has no seed {run_seed}", field="--run-seed",
                                  expected=f"one of {sorted(optima['seed'].tolist())}")
            best = optima[optima["seed"] == run_seed].iloc[0]
        params = {**cfg["model"].get("parameters", {}),
                  **{n: float(best[n]) for n in cfg["variables"]}, **sets}
        label = f"{run['experiment']} seed {int(best['seed'])} optimum"
        info = {"run": str(folder), "experiment": run["experiment"], "run_seed": int(best["seed"]),
                "objective": float(best["objective"])}
    else:  # a model name or file, or a design file (seatopt export)
        model, design, label = resolve_design(target)
        params = {**design, **sets}
        if sets:
            label = f"{label} with {sets}"
        info = {"design_file": str(target)} if design else {}
    P = model.params(params or None)
    return model, P, label, {**info, "parameters": dict(
        zip(model.param_names, P[0].tolist(), strict=True))}


def spec_from(args: argparse.Namespace, model: Model) -> ComfortSpec:
    """Return the comfort spec named by ``--comfort``, with ``--road/--speed/--vehicle`` applied.

    The road replaces the input of the model's vertical input.
    """
    spec = load_comfort(args.comfort)
    if args.road is None and args.speed is None and args.vehicle is None:
        return spec
    vertical = [u for u, c in model.spec.inputs.items() if c.direction == "vertical"]
    if len(vertical) != 1:
        raise ConfigError(f"model {model.name!r} has no single vertical input for --road",
                          found=str(vertical))
    u = vertical[0]
    old = spec.input.get(u)
    base = old if isinstance(old, sp.RoadSpectrum) else None
    road_class = args.road or (base.road_class if base else "C")
    data: dict[str, Any] = {"kind": "iso8608", "road_class": road_class,
                            "speed": args.speed if args.speed is not None else (base.speed if base else 20.0),
                            "vehicle": args.vehicle or (base.vehicle if base else "golden_car")}
    try:
        road = sp.RoadSpectrum.model_validate(data)
    except Exception as exc:
        raise ConfigError(f"invalid road ({exc.__class__.__name__})", field="--road/--speed/--vehicle",
                          found=str(data)) from None
    name = f"road_{road.road_class}_{road.speed:g}" + ("_frame" if road.quarter_car is None else "")
    return spec.model_copy(update={"input": {**spec.input, u: road}, "name": name})


def _common(p: argparse.ArgumentParser, many: bool = False) -> None:
    p.add_argument("target", metavar="MODEL|DESIGN|RUN", nargs="+" if many else None,
                   help="model name or .yaml, a design .yaml (seatopt export), or a run folder "
                   "(runs/<experiment>/<run-id>): its best seed's optimum"
                   + ("; several give one report" if many else "")
                   + ", e.g. headrest10, best.yaml or runs/headrest10_comfort_roadC/<run-id>")
    p.add_argument("--comfort", default="road_C_20", help="comfort spec in configs/comfort or a "
                   ".yaml (inputs, grid, measures); default road_C_20, e.g. --comfort white_zx")
    p.add_argument("--road", choices=list("ABCDEFGH"),
                   help="ISO 8608 road class on the model's vertical input (replaces the spec's), "
                   "e.g. --road C")
    p.add_argument("--speed", type=float, help="vehicle speed [m/s] for --road (default 20), e.g. --speed 25")
    p.add_argument("--vehicle", choices=["golden_car", "none"],
                   help="road through the Golden Car quarter vehicle (default) or on the frame as is, "
                   "e.g. --vehicle none")
    p.add_argument("--run-seed", type=int, help="for a RUN: this seed's optimum instead of the best, "
                   "e.g. --run-seed 3")


def ride_id(model: Model, P: np.ndarray, spec: ComfortSpec, args: argparse.Namespace) -> str:
    """Return the content hash of a ride (two rides that could differ never share a folder).

    It hashes the model, the design's parameters, the comfort spec and its input files'
    content, the time settings and the code.
    """
    files = {u: getattr(s, "_digest", None) for u, s in spec.input.items()}
    return config_hash({"model_spec": model.spec.model_dump(mode="json"),
                        "parameters": [float(v).hex() for v in P[0]],
                        "comfort": spec.model_dump(mode="json"),
                        "files": {u: d for u, d in files.items() if d},
                        "duration": args.duration, "fs": args.fs, "warmup": args.warmup,
                        "seed": args.seed, "substeps": args.substeps,
                        "code": provenance.code_identity()})


def cmd_ride(args: argparse.Namespace) -> int:
    """Run ``seatopt ride``: simulate a ride, write its histories, summary and figure; the exit status."""
    from seatopt.comfort.figures import ride_figure  # deferred: matplotlib's start-up
    from seatopt.comfort.ride import HISTORY_UNITS, ride  # deferred: scipy.signal's start-up (0.6 s)

    for flag in ("--duration", "--fs"):
        v = getattr(args, flag[2:])
        require(v is None or (np.isfinite(v) and v > 0), f"{flag} must be a positive number", flag, v)
    require(np.isfinite(args.warmup) and args.warmup >= 0, "--warmup must be a finite number >= 0",
            "--warmup", args.warmup)
    require(1 <= args.substeps <= 64, "--substeps must be a whole number from 1 to 64", "--substeps",
            args.substeps)
    require(args.seed >= 0, "--seed must be >= 0", "--seed", args.seed)
    model, P, label, info = design_from(args.target, parse_parameters(args.set), args.run_seed)
    spec = spec_from(args, model)
    stem = info.get("experiment", model.name)  # a run: its experiment's name
    if args.out:
        out = Path(args.out)
    else:
        for what, name in (("the model or experiment name", stem), ("the comfort spec's name", spec.name)):
            try:
                folder_name(name)
            except ValueError as exc:
                raise ConfigError(f"{what} {name!r} cannot name a folder ({exc}); give --out",
                                  field="--out") from None
        out = Path("runs/ride") / f"{stem}_{spec.name}" / ride_id(model, P, spec, args)
    check_output_folder(out, ("ride.parquet", "summary.parquet", "ride.json", "ride.png"))
    res = ride(model, spec, P, duration=args.duration, fs=args.fs, seed=args.seed,
               warmup=args.warmup, substeps=args.substeps)
    meta = {"model": model.name, "model_file": str(model.source), "design": label, **info,
            "comfort": spec.model_dump(mode="json"), **res.info, **provenance.record()}
    write_parquet(res.histories, out / "ride.parquet", units=res.units, metadata=meta)
    units = {c: HISTORY_UNITS.get(c, "") for c in res.summary.columns if c in HISTORY_UNITS}
    units["spectral"] = "see metric: a_w m/s^2, seat 1, travel m"
    write_parquet(res.summary, out / "summary.parquet", units=units, metadata=meta)
    write_json(out / "ride.json", {**meta, "summary": res.summary.to_dict(orient="records")})
    ev = ComfortEvaluator(model, spec) if res.info["method"] == "lsim" else None
    span = res.info["duration_s"]
    ride_figure(out / "ride.png", res, ev, P,
                f"{label}: {'; '.join(res.info['inputs'].values())}, {span:g} s evaluated, "
                f"seed {args.seed}", model=model)
    how = ("compiled simulator (end stops/friction or a record)" if res.info["method"] == "simulate"
           else "linear state space (scipy lsim)")
    print(f"{label}; {'; '.join(f'{u}: {d}' for u, d in res.info['inputs'].items())}")
    print(f"{span:g} s at {res.info['fs_hz']:g} Hz after a {res.info['warmup_s']:g} s warm-up, "
          f"seed {args.seed}; {how}")
    _print_summary(res.summary)
    print(f"wrote {out}/ (ride.parquet, summary.parquet, ride.json, ride.png)")
    return 0


def _print_summary(s: pd.DataFrame) -> None:
    def spectral(v: float, scale: float = 1.0) -> str:
        return f" (spectral {v * scale:.4g})" if np.isfinite(v) else ""

    for _, r in s.iterrows():
        if r.metric == "travel":
            print(f"  {r.measure:14s} travel RMS {r.travel_rms * 1e3:.4g} mm"
                  f"{spectral(r.spectral, 1e3)}, max {r.travel_max * 1e3:.4g} mm")
            continue
        extra = f", SEAT {r.seat:.4g}{spectral(r.spectral)}" if r.metric == "seat" else \
            spectral(r.spectral)
        print(f"  {r.measure:14s} a_w {r.a_w:.4g} m/s^2{extra}, VDV {r.vdv:.4g} m/s^1.75, "
              f"MTVV {r.mtvv:.4g} m/s^2, crest {r.crest_factor:.3g}"
              + (f": {r.category} (ISO 2631-1 Annex C)" if r.category else ""))


_PLACES = {"seat_surface": "seat surface", "backrest": "backrest"}
SOURCES = ("a_v = sqrt(sum_i (k_i a_wi)^2): ISO 2631-1:1997 Eq. (10), comfort factors of 8.2.2 (seat "
           "surface k = 1, 1, 1; backrest x 0.8, y 0.5, z 0.4); A(8) = max(1.4 a_wx, 1.4 a_wy, a_wz) "
           "sqrt(T / 8 h): Directive 2002/44/EC, Annex, Part B, point 1; action value 0.5 m/s^2, limit "
           "value 1.15 m/s^2: Article 3(2)")


def _overall_lines(tv: list[TotalValue], exposure: DailyExposureValue | None, notes: list[str],
                   hours: float) -> list[str]:
    """Return the a_v and A(8) lines of ``seatopt comfort`` (their sources: :data:`SOURCES`)."""
    out = []
    for t in tv:
        axes = ", ".join(f"{k:g}*a_w{a} = {k * v:.4g}" for a, (_, v, k, _) in t.axes.items())
        missing = [a for a in "xyz" if a not in t.axes]
        if missing:
            axes += f"; {', '.join(missing)} not in the spec"
        cat = ""
        if t.category:
            cats = comfort_categories(t.a_v)
            cat = f": {t.category} (ISO 2631-1 Annex C" + (f"; also {cats[0]})" if len(cats) > 1 else ")")
        out.append(f"  {_PLACES[t.location]:14s} a_v {t.a_v:.4g} m/s^2 ({axes}){cat}")
    if exposure is not None:
        e, lim = exposure, exposure.limits
        axes = ", ".join(f"{k:g}*a_w{a} = {k * v:.4g}" for a, (_, v, k) in e.axes.items())
        out.append(f"  {'A(8)':14s} {e.a8:.4g} m/s^2 for {hours:g} h a day, dominant axis {e.dominant} "
                   f"({axes}): {e.zone} (action {lim.a8_action:g}, limit {lim.a8_limit:g} m/s^2)")
    out.extend(f"  note: {n}" for n in notes)
    return out


def cmd_comfort(args: argparse.Namespace) -> int:
    """Run ``seatopt comfort``: print (and write) the spectral comfort metrics; the exit status."""
    require(np.isfinite(args.hours) and 0 < args.hours <= 24,
            "the daily exposure time must lie in 0 < T <= 24 h", "--hours", args.hours)
    if args.out:
        check_table_path(args.out)  # .parquet or .csv, before anything is computed
    sets = parse_parameters(args.set)
    rows, curves, printed = [], [], []
    for target in args.target:  # everything is computed before anything is printed or written
        model, P, label, info = design_from(target, sets, args.run_seed)
        spec = spec_from(args, model)
        ev = ComfortEvaluator(model, spec)
        vals = {k: float(v[0]) for k, v in ev.evaluate(P).items()}
        lines = [f"{label}; {'; '.join(f'{u}: {s.describe()}' for u, s in spec.input.items())}"]
        for w in sorted({m.weighting for m in spec.measures.values() if m.weighting}):
            lines.append("  frame " + ", ".join(f"{u} a_w ({w}) {v:.4g} m/s^2"
                                                for u, v in ev.input_a_w(w).items()))
        for name, m in spec.measures.items():
            v = vals[name]
            where = f" at the {m.location.replace('_', ' ')}" + (f", {m.axis}" if m.axis else "") \
                if m.location else ""
            if m.metric == "a_w":
                lines.append(f"  {name:14s} a_w {v:.4g} m/s^2 ({m.weighting}){where}")
            elif m.metric == "seat":
                lines.append(f"  {name:14s} SEAT {v:.4g} ({m.weighting}){where}")
            else:
                lines.append(f"  {name:14s} travel RMS {v * 1e3:.4g} mm")
            rows.append({"target": target, "design": label, "model": model.name, "measure": name,
                         "metric": m.metric, "value": v, "unit": m.unit, "weighting": m.weighting or "",
                         "location": m.location or "", "axis": m.axis or "", "category": ""})
        tv, exposure, notes = overall_values(spec.measures, vals, hours=args.hours)
        lines += _overall_lines(tv, exposure, notes, args.hours)
        for t in tv:
            rows.append({"target": target, "design": label, "model": model.name,
                         "measure": f"{t.location}_a_v", "metric": "a_v", "value": t.a_v, "unit": "m/s^2",
                         "weighting": "+".join(w for *_, w in t.axes.values()), "location": t.location,
                         "axis": "".join(t.axes), "category": t.category})
        if exposure is not None:
            rows.append({"target": target, "design": label, "model": model.name, "measure": "A(8)",
                         "metric": "A(8)", "value": exposure.a8, "unit": "m/s^2", "weighting": "",
                         "location": "seat_surface", "axis": exposure.dominant, "category": ""})
        elif not tv:
            lines.append("  a_v, A(8): the spec gives no seat-surface or backrest a_w with its axis "
                         "(location:, axis:), docs/guide/comfort.md")
        printed.append(lines)
        curves.append((label, model, P))
    for lines in printed:
        print("\n".join(lines))
    print(f"sources: {SOURCES}")
    print("ISO 2631-1 Annex C categories are given only for the seat-surface a_v (the overall value "
          "at the seat surface): the head, backrest, SEAT and travel lines carry none.")
    if args.out:
        write_table(pd.DataFrame(rows), args.out, units={"value": "see the unit column"},
                    metadata={"targets": args.target, "comfort": args.comfort, "hours": args.hours,
                              "exposure_values": WBV_LIMITS.__dict__, **provenance.record()})
        print(f"wrote {args.out}")
    if args.figure:
        from seatopt.comfort.figures import transmissibility_figure  # deferred: matplotlib's start-up

        transmissibility_figure(Path(args.figure), curves, fmin=0.1, fmax=20.0)
        print(f"wrote {args.figure}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``ride`` and ``comfort`` to the ``seatopt`` parser."""
    r = add_command(sub, "ride", cmd_ride, shared=["parameters"],
                    help="time-domain ride simulation: a_w, VDV, MTVV, crest "
                    "factor, comfort category, travel; histories to Parquet and a figure "
                    "(end stops, friction and records by the compiled simulator)", examples=[
                        "seatopt ride headrest10 --road C --speed 20 --duration 60",
                        "seatopt ride suspension_seat --road D --duration 20 --fs 500",
                        "seatopt ride best.yaml --comfort my_record.yaml",
                        "seatopt ride runs/headrest10_comfort_roadC/<run-id> --seed 1 --out /tmp/ride"])
    _common(r)
    r.add_argument("--duration", type=float, default=None, help="evaluated length [s] after the "
                   "warm-up (60; a record: its own), e.g. --duration 120")
    r.add_argument("--fs", type=float, default=None, help="sampling rate [Hz] (1000; a record: its "
                   "own), e.g. --fs 500")
    r.add_argument("--warmup", type=float, default=10.0, help="simulated and discarded lead-in [s] "
                   "(10; a record's own start), e.g. --warmup 5")
    r.add_argument("--seed", type=int, default=0, help="seed of the input's random phases (0), e.g. --seed 1")
    r.add_argument("--substeps", type=int, default=1, help="integration steps per sample of the "
                   "compiled simulator (1), e.g. --substeps 2")
    r.add_argument("--out", help="output folder (default runs/ride/<model or experiment>_<comfort "
                   "spec>/<content hash>), e.g. --out /tmp/ride")

    c = add_command(sub, "comfort", cmd_comfort, shared=["parameters"], help="spectral comfort "
                    "metrics (a_w, SEAT, travel, category) of a model, a design or a run's optimum",
                    examples=[
                        "seatopt comfort harsha9 headrest10",
                        "seatopt comfort runs/harsha9_comfort_roadC/<run-id> --road D --out c.parquet"])
    _common(c, many=True)
    c.add_argument("--hours", type=float, default=T0_HOURS, help="daily exposure time [h] of A(8) "
                   "(default 8), e.g. --hours 4")
    c.add_argument("--out", help="write the metrics to this .parquet file, e.g. --out comfort.parquet")
    c.add_argument("--figure", help="write the designs' transmissibility curves on 0.1-20 Hz to this PNG, "
                   "e.g. --figure comfort.png")
