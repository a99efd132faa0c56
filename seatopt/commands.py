"""CLI commands for experiments and studies: ``run``, ``validate``, ``pareto``, ``table11``."""

from __future__ import annotations

import argparse
import os
import warnings

from seatopt.errors import ConfigError


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _seeds(text: str | None) -> list[int] | None:
    if text is None:
        return None
    try:
        if ":" in text:
            a, b = text.split(":")
            seeds = list(range(int(a), int(b)))
        elif "," in text or text.strip().startswith("["):
            seeds = [int(x) for x in text.strip("[]").split(",") if x.strip()]
        else:
            seeds = list(range(int(text)))
    except ValueError:
        raise ConfigError("--seeds takes N (0..N-1), A:B or a comma list", field="--seeds",
                          found=repr(text)) from None
    if not seeds:
        raise ConfigError("--seeds selects no seed", field="--seeds", found=repr(text))
    return seeds


def _overrides(items: list[str]) -> dict:
    import yaml

    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ConfigError("--set takes FIELD=VALUE (e.g. objective.w1=0.3)", field="--set",
                              found=repr(item))
        try:
            out[key.strip()] = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            raise ConfigError(f"--set {key}: the value is not valid YAML ({exc.__class__.__name__})",
                              field="--set", found=repr(value)) from None
    return out


def cmd_validate(args: argparse.Namespace) -> int:
    from seatopt.design.experiment import load_experiment
    from seatopt.run.runner import check_writable

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        exp = load_experiment(args.config, overrides=_overrides(args.set))
    check_writable(exp)  # what `run` would refuse, `validate` refuses too (creating nothing)
    for w in caught:
        print(f"warning: {w.message}")
    c = exp.config
    print(f"{exp.source or 'config'}: valid experiment {c.name!r}")
    print(f"  model      {exp.model.name} ({exp.model.source})")
    if c.objective.is_sugar:
        print(f"  objective  {c.objective.aggregate}, w1 (horizontal) = {c.objective.w1}, "
              f"w2 (vertical) = {c.objective.w2}")
        for d, b in c.objective.bands.items():
            print(f"  band       {d}: {b.output} on [{b.fmin}, {b.fmax}] Hz, "
                  f"{exp.band_index[d].size} grid points (df = {c.objective.grid.df} Hz)")
    else:
        print(f"  objective  {len(exp.terms)} term(s), combined as {c.objective.combine}")
    for kind, terms in (("term", exp.terms if not c.objective.is_sugar else {}),
                        ("constraint", exp.constraints)):
        for n, t in terms.items():
            where = (f"on {exp.term_freq[n].size} grid points of [{t.band[0]}, {t.band[1]}] Hz"
                     if t.domain == "frequency" and t.band else f"under load case {t.load}")
            lim = f", {t.limit[0]} {t.limit[1]:g}" if t.limit else f", weight {t.weight:g}"
            print(f"  {kind:10s} {n}: {t.aggregate} of {t.output} {where}{lim}")
    if exp.occupants:
        print(f"  occupants  {', '.join(exp.occupants)} ({c.occupants.aggregate})")
    print(f"  variables  {len(exp.names)}:")
    for n, lo, hi, integer in zip(exp.names, exp.lower, exp.upper, exp.integer, strict=True):
        print(f"    {n:6s} [{lo:.15g}, {hi:.15g}]{' integer' if integer else ''}")
    o = c.optimizer
    algo = f"GA ({o.engine})" if o.algorithm == "ga" else "NSGA-II (pymoo), all generations run"
    print(f"  optimizer  {algo}, population {o.population}, <= {o.max_generations} "
          f"generations, stall {o.stall_generations}, tol {o.function_tolerance:g}, "
          f"{o.encoding} encoding, islands {o.islands}, seeds {o.seeds}")
    print(f"  run folder {exp.run_dir}  (config hash {exp.hash})")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    import pandas as pd

    from seatopt.run.runner import Job, run_jobs

    seeds = _seeds(args.seeds)
    jobs = [Job(c, overrides=_overrides(args.set), seeds=tuple(seeds) if seeds else None)
            for c in args.config]
    for exp in run_jobs(jobs, workers=args.workers):
        optima = pd.read_parquet(exp.run_dir / "optima.parquet")
        y = optima["objective"]
        feas = (f", {int(optima['feasible'].sum())}/{len(y)} seeds feasible"
                if "feasible" in optima else "")
        print(f"{exp.config.name}: best {y.min():.5g}, median {y.median():.5g}, worst {y.max():.5g} "
              f"over {len(y)} seeds{feas} -> {exp.run_dir}")
    return 0


def cmd_table11(args: argparse.Namespace) -> int:
    from seatopt.studies.table11 import run_study

    run_study(args.study, out=args.out, runs_root=args.runs_root, seeds=_seeds(args.seeds),
              workers=args.workers, fresh=args.fresh)
    print(f"\nwrote {args.out}/ (table11.parquet, optima.parquet, replay.parquet, table11.md, figures)")
    return 0


def cmd_pareto(args: argparse.Namespace) -> int:
    from seatopt.design.experiment import load_experiment
    from seatopt.run.runner import check_writable
    from seatopt.studies.pareto import pareto

    seeds = _seeds(args.seeds)
    overrides = _overrides(args.set)
    if seeds:
        overrides["optimizer.seeds"] = seeds
    if args.out:
        overrides["output"] = args.out
    exps = [load_experiment(c, overrides=overrides) for c in args.config]
    for e in exps:  # everything checked before anything runs
        check_writable(e)
    for d in pareto(exps, progress=print):
        front = __import__("pandas").read_parquet(d / "pareto.parquet")
        print(f"{d}: {len(front)} non-dominated design(s) -> pareto.parquet, pareto.png")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add the experiment commands to the ``seatopt`` parser."""
    r = sub.add_parser("run", help="run experiment file(s): GA over seeds, results to runs/")
    r.add_argument("config", nargs="+", help="experiment name or .yaml path")
    r.add_argument("--seeds", help="N (0..N-1), A:B or a comma list; default: the file's")
    r.add_argument("--workers", type=int, default=default_workers(), help="processes (all cores)")
    r.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override a config field, e.g. objective.w1=0.3 (repeatable)")
    r.set_defaults(func=cmd_run)

    v = sub.add_parser("validate", help="check an experiment file and show what it resolves to")
    v.add_argument("config")
    v.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE")
    v.set_defaults(func=cmd_validate)

    p = sub.add_parser("pareto", help="Pareto front(s) of multi-objective experiment(s) by NSGA-II")
    p.add_argument("config", nargs="+", help="experiment name(s) or .yaml path(s) (combine: vector)")
    p.add_argument("--seeds", help="N (0..N-1), A:B or a comma list; default: the file's")
    p.add_argument("--out", default=None, help="folder for the run folders (default: the file's output)")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override a config field, e.g. optimizer.max_generations=50 (repeatable)")
    p.set_defaults(func=cmd_pareto)

    t = sub.add_parser("table11", help="reproduce the study's Table 11 (all cells, both models)")
    t.add_argument("--study", default="table11", help="study name or file (table11)")
    t.add_argument("--out", default="runs/table11", help="study output folder")
    t.add_argument("--runs-root", default=None, help="where run folders go (default: runs)")
    t.add_argument("--seeds", help="override every cell's seeds (N, A:B or list)")
    t.add_argument("--workers", type=int, default=default_workers(), help="processes (all cores)")
    t.add_argument("--fresh", action="store_true", help="discard finished runs; do not resume")
    t.set_defaults(func=cmd_table11)
