"""CLI commands for experiments and studies: ``run``, ``validate``, ``table11``."""

from __future__ import annotations

import argparse
import os
import warnings

from seatopt.config import limits
from seatopt.errors import ConfigError


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _workers(text: str) -> int:
    """``--workers``: a whole number from 1 to the limit ``workers``."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if not 1 <= n <= limits.get("workers"):
        raise argparse.ArgumentTypeError(
            f"{n} is outside 1 .. {limits.get('workers')} (lift the limit with "
            f"{limits.env('workers')}=N)")
    return n


def _seed_number(text: str) -> int:
    value = int(text)
    if not 0 <= value <= limits.INT64_MAX:
        raise ConfigError("a seed must lie in 0 .. 2**63 - 1 (stored as int64)",
                          field="--seeds", found=text.strip())
    return value


def _seeds(text: str | None) -> list[int] | None:
    """``N`` (0..N-1), ``A:B`` or a comma list, refused before any list is built when it
    selects more seeds than the limit ``seeds``."""
    if text is None:
        return None
    cap = limits.get("seeds")
    try:
        if ":" in text:
            a, b = (_seed_number(x) if x.strip() else None for x in text.split(":"))
            if a is None or b is None:
                raise ValueError
            count, make = b - a, lambda: list(range(a, b))
        elif "," in text or text.strip().startswith("["):
            parts = [x for x in text.strip().strip("[]").split(",") if x.strip()]
            count, make = len(parts), lambda: [_seed_number(x) for x in parts]
        else:
            n = int(text)
            if n > limits.INT64_MAX:
                raise ConfigError("N must be at most 2**63 - 1", field="--seeds", found=text)
            count, make = n, lambda: list(range(n))
        if count > cap:
            raise ConfigError(f"selects {count} seeds; the limit is {cap} (a resource limit; "
                              f"lift it with the environment variable {limits.env('seeds')}=N)",
                              field="--seeds", found=repr(text))
        seeds = make()
    except ValueError as exc:
        if isinstance(exc, ConfigError):
            raise
        raise ConfigError("--seeds takes N (0..N-1), A:B or a comma list", field="--seeds",
                          found=repr(text)[:80]) from None
    if not seeds:
        raise ConfigError("--seeds selects no seed", field="--seeds", found=repr(text))
    if len(set(seeds)) != len(seeds):
        raise ConfigError("--seeds lists a seed twice", field="--seeds", found=repr(text)[:80])
    return seeds


def _overrides(items: list[str]) -> dict:
    from seatopt.config.yamlio import MAX_DEPTH, parse_yaml

    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError("--set takes FIELD=VALUE (e.g. objective.w1=0.3)", field="--set",
                              found=repr(item)[:80])
        parts = key.split(".")
        if len(parts) > MAX_DEPTH or not all(p.strip() for p in parts):
            raise ConfigError(f"--set {key[:40]}: not a dotted field path of at most {MAX_DEPTH} names",
                              field="--set", expected="e.g. objective.w1", found=repr(key)[:80])
        cap = limits.get("set_chars")
        if len(value) > cap:
            raise ConfigError(f"--set {key}: the value has {len(value)} characters; the limit is {cap} "
                              f"(lift it with the environment variable {limits.env('set_chars')}=N)",
                              field="--set")
        if not value.strip():
            out[key] = None
            continue
        try:
            out[key], _ = parse_yaml(value, "--set")
        except ConfigError as exc:  # same rules as a file: YAML 1.2, no aliases, no tags
            raise ConfigError(f"--set {key}: the value is not valid here ({exc.message})",
                              field="--set", found=repr(value)[:80]) from None
    return out


def cmd_validate(args: argparse.Namespace) -> int:
    from seatopt.design.experiment import load_experiment
    from seatopt.run import provenance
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
    print(f"  objective  {c.objective.aggregate}, w1 (horizontal) = {c.objective.w1}, "
          f"w2 (vertical) = {c.objective.w2}")
    for d, b in c.objective.bands.items():
        print(f"  band       {d}: {b.output} on [{b.fmin}, {b.fmax}] Hz, "
              f"{exp.band_index[d].size} grid points (df = {c.objective.grid.df} Hz)")
    print(f"  variables  {len(exp.names)}:")
    for n, lo, hi, integer in zip(exp.names, exp.lower, exp.upper, exp.integer, strict=True):
        print(f"    {n:6s} [{lo:.15g}, {hi:.15g}]{' integer' if integer else ''}")
    o = c.optimizer
    print(f"  optimizer  GA ({o.engine}), population {o.population}, <= {o.max_generations} "
          f"generations, stall {o.stall_generations}, tol {o.function_tolerance:g}, "
          f"{o.encoding} encoding, islands {o.islands}, seeds {o.seeds}")
    print(f"  run folder {exp.run_dir}  (run id = config hash {exp.config_hash} + code "
          f"{provenance.code_identity()['source']})")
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
        print(f"{exp.config.name}: best {y.min():.5g}, median {y.median():.5g}, worst {y.max():.5g} "
              f"over {len(y)} seeds -> {exp.run_dir}")
    return 0


def cmd_table11(args: argparse.Namespace) -> int:
    from seatopt.studies.table11 import run_study

    run_study(args.study, out=args.out, runs_root=args.runs_root, seeds=_seeds(args.seeds),
              workers=args.workers, fresh=args.fresh)
    print(f"\nwrote {args.out}/ (table11.parquet, optima.parquet, replay.parquet, table11.md, figures)")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add the experiment commands to the ``seatopt`` parser."""
    r = sub.add_parser("run", help="run experiment file(s): GA over seeds, results to runs/")
    r.add_argument("config", nargs="+", help="experiment name or .yaml path")
    r.add_argument("--seeds", help="N (0..N-1), A:B or a comma list; default: the file's")
    r.add_argument("--workers", type=_workers, default=default_workers(), help="processes (all cores)")
    r.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override a config field, e.g. objective.w1=0.3 (repeatable)")
    r.set_defaults(func=cmd_run)

    v = sub.add_parser("validate", help="check an experiment file and show what it resolves to")
    v.add_argument("config")
    v.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE")
    v.set_defaults(func=cmd_validate)

    t = sub.add_parser("table11", help="reproduce the study's Table 11 (all cells, both models)")
    t.add_argument("--study", default="table11", help="study name or file (table11)")
    t.add_argument("--out", default="runs/table11", help="study output folder")
    t.add_argument("--runs-root", default=None, help="where run folders go (default: runs)")
    t.add_argument("--seeds", help="override every cell's seeds (N, A:B or list)")
    t.add_argument("--workers", type=_workers, default=default_workers(), help="processes (all cores)")
    t.add_argument("--fresh", action="store_true", help="discard finished runs; do not resume")
    t.set_defaults(func=cmd_table11)
