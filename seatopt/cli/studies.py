"""``seatopt sweep``, ``collect``, ``pareto``, ``compare``, ``table11`` and ``replay``.

The studies built from runs.

The commands' bodies import the study they run when they run (``# deferred``): ``seatopt
--help`` and the other commands do not load matplotlib, dask or the studies.
"""

from __future__ import annotations

import argparse
import sys
from contextlib import closing

import pandas as pd

from seatopt.cli.options import add_command, parse_overrides, parse_seeds
from seatopt.design.experiment import load_experiment
from seatopt.errors import ConfigError
from seatopt.io import check_table_path, provenance, write_table
from seatopt.run.executors import make_executor


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run ``seatopt sweep``: every point of a sweep file, then its table and figure; the exit status."""
    from seatopt.run.runner import check_seeds_per_unit  # deferred: start-up cost (pymoo, numba)
    from seatopt.studies.sweep import (  # deferred: start-up cost (matplotlib, pymoo, numba)
        load_sweep,
        run_sweep,
    )

    check_seeds_per_unit(args.seeds_per_task)  # before any folder is made
    load_sweep(args.file)  # a bad file fails before anything starts (a scheduler included)
    seeds = parse_seeds(args.seeds)
    with closing(make_executor(args.workers, args.scheduler)) as executor:
        result = run_sweep(args.file, seeds=seeds, overrides=parse_overrides(args.set), out=args.out,
                           executor=executor, seeds_per_unit=args.seeds_per_task)
    table = result.table
    print(result.report.split("\n## ", 1)[0].strip())
    terms = [n for r in result.runs for n in r.experiment.terms]
    show = [*[p for p in result.points[0].values], "experiment", "best", "median", *terms]
    print(table[[c for c in dict.fromkeys(show) if c in table.columns]].to_string(index=False))
    return 0


def warn(line: str) -> None:
    """Print a notice on stderr, ``seatopt: warning: <line>``, one line."""
    print(f"seatopt: warning: {line}", file=sys.stderr)


def cmd_collect(args: argparse.Namespace) -> int:
    """Run ``seatopt collect``: write one row per finished run folder to a table; the exit status."""
    from seatopt.studies.sweep import collect  # deferred: start-up cost (matplotlib, pymoo, numba)

    check_table_path(args.out)  # .parquet or .csv, before any folder is read
    table = collect(args.dirs, skip=warn)
    if table.empty:
        raise ConfigError("no finished run folder (run.json beside optima.parquet) under "
                          + ", ".join(args.dirs), field="DIR")
    write_table(table, args.out, metadata={"collected_from": args.dirs, **provenance.record()})
    print(f"wrote {args.out}: {len(table)} run(s)")
    return 0


def cmd_pareto(args: argparse.Namespace) -> int:
    """Run ``seatopt pareto``: the Pareto fronts of vector-objective experiments; the exit status."""
    from seatopt.run.runner import check_writable  # deferred: start-up cost (pymoo, numba)
    from seatopt.studies.pareto import pareto  # deferred: start-up cost (matplotlib, pymoo, numba)

    seeds = parse_seeds(args.seeds)
    overrides = parse_overrides(args.set)
    if seeds:
        overrides["optimizer.seeds"] = seeds
    if args.out:
        overrides["output"] = args.out
    exps = [load_experiment(c, overrides=overrides) for c in args.config]
    for e in exps:  # everything checked before anything runs
        check_writable(e)
    for r in pareto(exps, progress=print, skip=warn):
        print(f"{r.folder}: {len(r.front)} non-dominated design(s) -> pareto.parquet, pareto.png")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    """Run ``seatopt compare``: curves and metrics of runs, designs and models; the exit status."""
    from seatopt.studies.compare import compare  # deferred: start-up cost (matplotlib, pymoo, numba)

    if args.table:
        check_table_path(args.table, "--table")  # refused before the figure is written
    table, _ = compare(args.items, experiment=args.experiment, figure=args.out)
    with pd.option_context("display.width", 200, "display.max_columns", 30):
        print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    if args.out:
        print(f"wrote {args.out}")
    if args.table:
        write_table(table, args.table, units=table.attrs["units"])
        print(f"wrote {args.table}")
    return 0


def cmd_table11(args: argparse.Namespace) -> int:
    """Run ``seatopt table11``: reproduce the study's Table 11; the exit status."""
    from seatopt.studies.table11 import run_study  # deferred: start-up cost (matplotlib, pymoo, numba)

    run_study(args.study, out=args.out, runs_root=args.runs_root, seeds=parse_seeds(args.seeds),
              workers=args.workers, fresh=args.fresh)
    print(f"\nwrote {args.out}/ (table11.parquet, optima.parquet, replay.parquet, table11.md, figures)")
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    """Run ``seatopt replay``: the paper's optima under every reading, ranked; the exit status."""
    from seatopt.studies.replay import run_replay  # deferred: start-up cost (matplotlib, pymoo, numba)

    out = run_replay(args.config, out=args.out, our_optima=args.optima,
                     progress=None if args.quiet else print)
    print(f"\nwrote {out}/ (replay.parquet, ranking.parquet, claims.parquet, "
          "disagreements.parquet, local.parquet, replay.md)")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add the study commands to the ``seatopt`` parser."""
    w = add_command(sub, "sweep", cmd_sweep, shared=["seeds", "set", "out", "workers", "scheduler"],
                    help="run a sweep file: every point a run folder, then "
                    "sweep.parquet, sweep.md and sweep.png", examples=[
                        "seatopt sweep w1w2",
                        "seatopt sweep w1w2 --set optimizer.max_generations=20 --seeds 2",
                        "seatopt sweep configs/sweeps/w1w2.yaml --scheduler tcp://127.0.0.1:8786"])
    w.add_argument("file", help="sweep name in configs/sweeps or .yaml path, e.g. w1w2")
    w.add_argument("--seeds-per-task", type=int, default=None, metavar="N",
                   help="seeds per unit of work (default: split to keep every worker busy), "
                   "e.g. --seeds-per-task 1")

    c = add_command(sub, "collect", cmd_collect, help="gather the optima of run folders into one Parquet "
                    "table, with their overridden fields", examples=[
                        "seatopt collect runs/ --out all.parquet",
                        "seatopt collect runs/harsha9_rms_w0.5 /tmp/loop --out loop.parquet"])
    c.add_argument("dirs", nargs="+", metavar="DIR", help="folders searched for run folders, "
                   "e.g. runs/")
    c.add_argument("--out", required=True, help="output .parquet file, e.g. --out all.parquet")

    p = add_command(sub, "pareto", cmd_pareto, shared=["seeds", "out", "set"],
                    help="Pareto front(s) of multi-objective experiment(s) by "
                    "NSGA-II -> pareto.parquet, pareto.png in the run folder", examples=[
                        "seatopt pareto harsha9_pareto_rms headrest10_pareto_rms",
                        "seatopt pareto headrest10_pareto_rms_seat --seeds 2 "
                        "--set optimizer.max_generations=50"])
    p.add_argument("config", nargs="+", help="experiment name(s) or .yaml path(s) with "
                   "combine: vector, e.g. harsha9_pareto_rms")

    k = add_command(sub, "compare", cmd_compare, help="overlay designs or runs: curves figure (0.1-20 Hz) "
                    "and a metrics table", examples=[
                        "seatopt compare harsha9 best.yaml --out compare.png",
                        "seatopt compare runs/harsha9_rms_w0.5/<id> runs/headrest10_rms_w0.5/<id> "
                        "--out compare.png --table compare.csv",
                        "seatopt compare harsha9 best.yaml --experiment harsha9_rms_w0.5"])
    k.add_argument("items", nargs="+", help="run folders (best seed), design .yaml files or "
                   "model names (nominal), e.g. harsha9 best.yaml")
    k.add_argument("--experiment", default=None, help="evaluate every item's objective and "
                   "stored metrics under this experiment (default: each item's own), "
                   "e.g. --experiment harsha9_rms_w0.5")
    k.add_argument("--out", default=None, help="the overlaid curves as PNG, e.g. --out compare.png")
    k.add_argument("--table", default=None, help="the metrics table as .csv or .parquet, "
                   "e.g. --table compare.csv")

    t = add_command(sub, "table11", cmd_table11, shared=["seeds", "workers", "fresh"],
                    help="reproduce the study's Table 11 (all cells, both "
                    "models), its tables, report and figures", examples=[
                        "seatopt table11",
                        "seatopt table11 --seeds 100:120 --out /tmp/rel20 --runs-root /tmp/rel20/runs"])
    t.add_argument("--study", default="table11", help="study name in configs/studies or "
                   "file (default table11), e.g. --study table11")
    t.add_argument("--out", default="runs/table11", help="study output folder (default "
                   "runs/table11), e.g. --out /tmp/study")
    t.add_argument("--runs-root", default=None, help="where run folders go (default: each "
                   "experiment's output, runs), e.g. --runs-root /tmp/study/runs")

    rp = add_command(sub, "replay", cmd_replay, help="the paper's optima under every reading, ranked "
                     "against its reported values -> runs/replay/", examples=[
                         "seatopt replay",
                         "seatopt replay --config my_replay.yaml --out /tmp/r "
                         "--optima runs/table11/optima.parquet"])
    rp.add_argument("--config", default="replay", help="replay config name or file (default "
                    "replay), e.g. --config my_replay.yaml")
    rp.add_argument("--out", default="runs/replay", help="output folder (default runs/replay), "
                    "e.g. --out /tmp/replay")
    rp.add_argument("--optima", default=None,
                    help="our optima.parquet (default: the config's, runs/reference/optima.parquet), "
                    "e.g. --optima runs/table11/optima.parquet")
    rp.add_argument("--quiet", action="store_true", help="do not print the report, e.g. --quiet")
