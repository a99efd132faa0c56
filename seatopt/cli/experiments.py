"""``seatopt run``, ``validate`` and ``export``: an experiment's runs and their designs.

The commands' bodies import what they run when they run (``# deferred``): ``seatopt
--help`` and the other commands do not load the optimiser, pandas' Parquet or dask.
"""

from __future__ import annotations

import argparse
import warnings
from contextlib import closing

from seatopt.cli.options import add_command, parse_overrides, parse_seeds, run_folder
from seatopt.design.experiment import load_experiment, objective_text
from seatopt.design.terms import unit_suffix
from seatopt.errors import ConfigError
from seatopt.io import check_output_file, provenance
from seatopt.run.executors import make_executor
from seatopt.run.result import RunResult


def cmd_validate(args: argparse.Namespace) -> int:
    """Run ``seatopt validate``: resolve an experiment and print what it is; the exit status."""
    from seatopt.run.runner import check_writable  # deferred: start-up cost (pymoo, numba)

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        exp = load_experiment(args.config, overrides=parse_overrides(args.set))
    check_writable(exp)  # what `run` would refuse, `validate` refuses too (creating nothing)
    for w in caught:
        print(f"warning: {w.message}")
    c = exp.config
    print(f"{exp.source or 'config'}: valid experiment {c.name!r}")
    shown = {k: v for k, v in exp.overrides.items() if k != "output"}
    if shown:
        print("  overrides  " + ", ".join(f"{k}={v}" for k, v in shown.items()))
    print(f"  model      {exp.model.name} ({exp.model.source})")
    print(f"  objective  {objective_text(c.objective)}{unit_suffix(exp.objective_unit)}; "
          f"{len(exp.terms)} term(s), combined as {c.objective.combine}")
    for kind, terms in (("term", exp.terms), ("report", exp.report), ("constraint", exp.constraints)):
        for n, t in terms.items():
            if t.domain == "frequency" and t.band:
                where = f"on {exp.term_freq[n].size} grid points of [{t.band[0]}, {t.band[1]}] Hz"
            elif t.domain == "frequency":  # the aggregate's own frequencies (e.g. comfort terms)
                f = exp.term_freq[n]
                where = f"on {f.size} frequencies of its own, {f[0]:g}-{f[-1]:g} Hz"
            else:
                where = f"under load case {t.load}"
            lim = (f", {t.limit[0]} {t.limit[1]:g}" if t.limit else "" if kind == "report"
                   else f", weight {t.weight:g}")
            print(f"  {kind:10s} {n}: {t.aggregate} of {t.output} {where}{lim} "
                  f"[{exp.units()[n]}]")
    if exp.occupants:
        assert c.occupants is not None  # a resolved experiment's occupants come from its config
        print(f"  occupants  {', '.join(exp.occupants)} ({c.occupants.aggregate})")
    print(f"  variables  {len(exp.names)}:")
    for n, lo, hi, integer in zip(exp.names, exp.lower, exp.upper, exp.integer, strict=True):
        print(f"    {n:6s} [{lo:.15g}, {hi:.15g}]{' integer' if integer else ''}")
    o = c.optimizer
    if o.algorithm == "ga":
        algo = (f"GA ({o.engine}), population {o.population}, <= {o.max_generations} generations, "
                f"stall {o.stall_generations}, tol {o.function_tolerance:g}, islands {o.islands.count}, "
                f"polish {o.polish.method} {o.polish.budget}, decompose {o.decompose.enabled}")
    else:
        algo = f"NSGA-II (pymoo), population {o.population}, all {o.max_generations} generations run"
    print(f"  optimizer  {algo}, {o.encoding} encoding, seeds {o.seeds}")
    print(f"  run folder {exp.run_dir}  (run id = config hash {exp.config_hash} + code "
          f"{provenance.code_identity()['source']})")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    """Run ``seatopt run``: run (or resume) experiments into their run folders; the exit status."""
    from seatopt.run.runner import (  # deferred: start-up cost (pymoo, numba)
        Job,
        check_writable,
        finished_seeds,
        run_resolved,
    )

    seeds = parse_seeds(args.seeds)
    overrides = parse_overrides(args.set)
    if args.out is not None:
        overrides["output"] = args.out
    exps = [Job(c, overrides=overrides or None, seeds=tuple(seeds) if seeds else None).resolve()
            for c in args.config]
    for exp in exps:
        check_writable(exp)
        n = 0 if args.fresh else len(finished_seeds(exp))  # --fresh deletes under the lock
        if n:
            print(f"{exp.config.name}: reused {n} finished seed(s) in {exp.run_dir}; "
                  "--fresh to recompute")
    with closing(make_executor(args.workers, args.scheduler)) as executor:
        results = run_resolved(exps, executor=executor, fresh=args.fresh)
    for r in results:
        y = r.optima["objective"]
        u = unit_suffix(r.experiment.objective_unit)
        feas = (f", {int(r.optima['feasible'].sum())}/{len(y)} seeds feasible"
                if "feasible" in r.optima else "")
        print(f"{r.name}: best {y.min():.5g}{u}, median {y.median():.5g}{u}, worst {y.max():.5g}{u} "
              f"over {len(y)} seeds{feas} -> {r.folder}")
        for line in r.diagnostics.lines():  # active bounds and constraints, flat optima
            print(f"  {line}")
        print(f"  best seed {int(r.best['seed'])}; its design: seatopt export {r.folder} --out best.yaml")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    """Run ``seatopt export``: write a run's optimum or a front's row as a design file; the exit status."""
    from seatopt.studies.pareto import ParetoResult, is_pareto_folder  # deferred: matplotlib, pymoo

    check_output_file(args.out)  # refused before anything is read
    folder = run_folder(args.run)
    if is_pareto_folder(folder):
        if args.seed is not None:
            raise ConfigError("a Pareto front has no best seed: choose a row with --pick or --index",
                              field="--seed", expected='--pick "min TERM where TERM <= VALUE" or --index N')
        if args.pick is None and args.index is None:
            raise ConfigError("which row of the Pareto front? give --pick or --index", field="--pick",
                              expected='e.g. --pick "min rms_sth_x where rms_sth <= 0.7" or --index 0')
        d = ParetoResult.load(folder).design(pick=args.pick, index=args.index)
    else:
        if args.pick is not None or args.index is not None:
            raise ConfigError("--pick and --index choose a row of a Pareto front (seatopt pareto); "
                              "this is a GA run folder: choose a seed with --seed", file=folder,
                              field="--pick" if args.pick is not None else "--index")
        d = RunResult.load(folder).design(args.seed)
    d.write(args.out)
    print(f"wrote {args.out}: {d.description} ({len(d.parameters)} parameters, SI units)")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``run``, ``validate`` and ``export`` to the ``seatopt`` parser."""
    r = add_command(sub, "run", cmd_run, shared=["seeds", "workers", "set", "out", "fresh", "scheduler"],
                    help="run experiment file(s): GA over seeds, results to "
                    "runs/<experiment>/<run-id>/ (finished seeds are reused)", examples=[
                        "seatopt run harsha9_rms_w0.5 --seeds 10",
                        "seatopt run my_experiment.yaml --set objective.w1=0.3 --set objective.w2=0.7",
                        "seatopt run harsha9_rms_w0.5 --out /tmp/runs --fresh"])
    r.add_argument("config", nargs="+", help="experiment name(s) in configs/experiments or "
                   ".yaml path(s), e.g. harsha9_rms_w0.5")

    v = add_command(sub, "validate", cmd_validate, shared=["set"],
                    help="check an experiment file and show what it "
                    "resolves to (creates nothing)", examples=[
                        "seatopt validate harsha9_rms_w0.5",
                        "seatopt validate my_experiment.yaml --set optimizer.population=20"])
    v.add_argument("config", help="experiment name or .yaml path, e.g. harsha9_rms_w0.5")

    e = add_command(sub, "export", cmd_export, help="write a run's optimum, or a row of a Pareto front, as a "
                    "YAML design (variables with units), for curves, describe, compare and "
                    "experiment files", examples=[
                        "seatopt export runs/harsha9_rms_w0.5/f92e4af9003bf3a4 --out best.yaml",
                        "seatopt export harsha9_rms_w0.5 --seed 3 --out seed3.yaml",
                        'seatopt export runs/harsha9_pareto_rms/<run-id> --pick "min rms_sth_x where '
                        'rms_sth <= 0.7" --out pick.yaml',
                        "seatopt export harsha9_pareto_rms --index 0 --out row0.yaml"])
    e.add_argument("run", help="run folder (seatopt run or seatopt pareto), or experiment name "
                   "(its run folder), e.g. runs/harsha9_rms_w0.5/f92e4af9003bf3a4")
    e.add_argument("--seed", type=int, default=None, help="a GA run: which seed's optimum "
                   "(default: the best, feasible first), e.g. --seed 3")
    e.add_argument("--pick", default=None, metavar="EXPR", help="a Pareto run: the row that "
                   "minimises (or maximises) one term subject to bounds on the others, "
                   'e.g. --pick "min rms_sth_x where rms_sth <= 0.7"')
    e.add_argument("--index", type=int, default=None, metavar="N", help="a Pareto run: row N "
                   "of pareto.parquet (0-based, sorted by the first term), e.g. --index 0")
    e.add_argument("--out", required=True, help="the design .yaml to write, e.g. --out best.yaml")
