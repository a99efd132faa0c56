"""``seatopt sensitivity``: elasticities and the tolerance Monte Carlo of a design.

The design is a run's optimum or a design file (:mod:`seatopt.studies.sensitivity`).

The command's body imports the study when it runs (``# deferred``): ``seatopt --help`` and
the other commands do not load matplotlib or the optimiser.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from seatopt.cli.options import add_command, run_folder
from seatopt.design.experiment import load_experiment
from seatopt.design.export import load_design
from seatopt.errors import ConfigError
from seatopt.io import check_output_folder, provenance

if TYPE_CHECKING:
    from seatopt.design.experiment import Resolved
    from seatopt.studies.sensitivity import SensitivityResult


def _target(args: argparse.Namespace) -> tuple[Resolved, np.ndarray, str, Path, dict[str, str]]:
    """Find what the study is of: ``(experiment, design vector, label, default output folder, of)``.

    Everything is read and checked, nothing written; ``of`` says what the design is.
    """
    from seatopt.run.result import RunResult, resolve_run  # deferred: the optimiser's start-up
    from seatopt.studies.pareto import is_pareto_folder  # deferred: matplotlib's start-up
    from seatopt.studies.sensitivity import design_point, run_design  # deferred: matplotlib

    if (args.run is None) == (args.design is None):
        raise ConfigError("give a run folder (or experiment name) or --design FILE, one of them",
                          field="RUN/--design", expected="seatopt sensitivity RUN or "
                          "seatopt sensitivity --design best.yaml --experiment E")
    if args.run is not None:
        if args.experiment is not None:
            raise ConfigError("--experiment goes with --design; a run folder names its own",
                              field="--experiment")
        folder = run_folder(args.run)
        if is_pareto_folder(folder):
            raise ConfigError("a Pareto front has no one optimum: export a row (seatopt export RUN "
                              "--pick EXPR --out d.yaml), then --design d.yaml", file=folder,
                              expected="a GA run folder")
        run = RunResult.load(folder)
        exp, x, label = run_design(run, args.run_seed)
        return exp, x, label, folder, {"run": str(folder), "run_id": run.info.get("run_id", "")}
    if args.run_seed is not None:
        raise ConfigError("--run-seed chooses a run's optimum; a design file is one design",
                          field="--run-seed")
    design = load_design(args.design)
    if args.experiment is not None:
        exp = load_experiment(args.experiment)
    else:  # the run (or Pareto front) the design came from, when that folder is still there
        origin = Path(str(design.source.get("run", "")))
        if origin.name and not origin.is_absolute():
            assert design.file is not None  # load_design records the file it read
            origin = design.file.parent / origin
        if origin.name and (origin / "run.json").is_file():
            exp = resolve_run(origin)
        elif origin.name and is_pareto_folder(origin):
            exp = resolve_run(origin, "pareto.json")
        else:
            raise ConfigError("which experiment? the design names no run folder that still exists",
                              file=design.file, field="--experiment",
                              expected="--experiment NAME (its objective and constraints are evaluated)")
    x, label = design_point(design, exp)
    out = Path("runs") / "sensitivity" / f"{exp.config.name}_{Path(args.design).stem}"
    return exp, x, label, out, {"design": str(args.design), "experiment": exp.config.name}


def _print(result: SensitivityResult, files: list[Path]) -> None:
    e, t, u = result.elasticity, result.tolerance, result.units

    def unit(q: str) -> str:
        v = u.get(q, "")
        return f" {v}" if v and v not in ("1", "mixed") else ""

    step = float(e["step"].iloc[0])
    quantities = list(dict.fromkeys(e["quantity"]))
    print(f"sensitivity of {result.label}")
    print("elasticities d ln y / d ln x at the design (central differences in log space, "
          f"step h = {step:g}):")
    width = max(len(n) for n in result.names)
    cols = [f"{q[:14]:>14s}" for q in quantities]
    print(f"  {'variable':{width + 14}s}  " + "  ".join(cols))
    for j, n in enumerate(result.names):
        vals = []
        for q in quantities:
            r = e[(e["quantity"] == q) & (e["variable"] == n)].iloc[0]
            vals.append(f"{r.elasticity:14.4g}" if np.isfinite(r.elasticity) else f"{'–':>14s}")
        x = f"{result.x[j]:.6g}{unit(n)}"
        print(f"  {n:{width}s} {x:>13s}  " + "  ".join(vals))
    tol, samples, seed = float(t["tolerance"].iloc[0]), int(t["samples"].iloc[0]), int(t["seed"].iloc[0])
    print(f"tolerance ±{tol:.0%}: every variable uniform within x (1 ± {tol:g}), independent, "
          f"{samples} samples, seed {seed}:")
    for r in t.itertuples():
        if r.quantity == "any constraint":
            print(f"  {'any constraint':14s} broken in {r.share_broken:.1%} of the samples")
            continue
        broken = f"; broken in {r.share_broken:.1%} of the samples" if r.kind == "constraint" else ""
        print(f"  {r.quantity:14s} nominal {r.nominal:.4g}{unit(r.quantity)}, mean {r.mean:.4g}, "
              f"p5 {r.p5:.4g}, p50 {r.p50:.4g}, p95 {r.p95:.4g}{unit(r.quantity)}{broken}")
    print("wrote " + ", ".join(str(f) for f in files))


def cmd_sensitivity(args: argparse.Namespace) -> int:
    """Run ``seatopt sensitivity``: the study, its files and a printed summary; the exit status."""
    from seatopt.studies.sensitivity import FILES, check_options, study, write_outputs  # deferred: matplotlib

    check_options(tolerance=args.tolerance, samples=args.samples, step=args.step, seed=args.seed)
    exp, x, label, default_out, of = _target(args)
    out = Path(args.out) if args.out else default_out
    check_output_folder(out, FILES)  # before any work: nothing is written on a bad folder
    result = study(exp, x, label=label, tolerance=args.tolerance, samples=args.samples,
                   seed=args.seed, step=args.step)
    files = write_outputs(result, out, metadata={**of, "experiment": exp.config.name,
                                                  **provenance.record()})
    _print(result, files)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``sensitivity`` to the ``seatopt`` parser."""
    s = add_command(sub, "sensitivity", cmd_sensitivity, help="elasticities and a ±tolerance "
                    "Monte Carlo of a run's optimum or a design: sensitivity.parquet and tornado.png",
                    examples=[
                        "seatopt sensitivity runs/harsha9_comfort_roadC/<run-id>",
                        "seatopt sensitivity harsha9_comfort_roadC --tolerance 0.05 --samples 2000 --seed 1",
                        "seatopt sensitivity --design best.yaml --experiment harsha9_comfort_roadC "
                        "--out /tmp/sens"])
    s.add_argument("run", nargs="?", default=None, metavar="RUN",
                   help="a GA run folder, or an experiment name (its run folder); its best "
                   "optimum, e.g. runs/harsha9_comfort_roadC/<run-id>")
    s.add_argument("--design", default=None, metavar="FILE", help="a design file (seatopt export) "
                   "instead of a run, e.g. --design best.yaml")
    s.add_argument("--experiment", default=None, help="with --design: the experiment whose objective "
                   "and constraints are evaluated (default: the run the design came from), "
                   "e.g. --experiment harsha9_comfort_roadC")
    s.add_argument("--run-seed", type=int, default=None, help="a run: this seed's optimum instead "
                   "of the best, e.g. --run-seed 2")
    s.add_argument("--tolerance", type=float, default=0.1, help="relative manufacturing tolerance "
                   "t: every variable within x (1 ± t) (default 0.1), e.g. --tolerance 0.05")
    s.add_argument("--samples", type=int, default=1000, help="Monte Carlo samples (default 1000), "
                   "e.g. --samples 5000")
    s.add_argument("--seed", type=int, default=0, help="seed of the Monte Carlo stream (default 0), "
                   "e.g. --seed 1")
    s.add_argument("--step", type=float, default=1e-3, help="log-space step h of the central "
                   "differences (default 0.001), e.g. --step 0.01")
    s.add_argument("--out", default=None, help="output folder (default: the run folder; a design: "
                   "runs/sensitivity/<experiment>_<design>), e.g. --out /tmp/sens")
