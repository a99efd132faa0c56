"""Reliability of one seed: the share of seeds within 1% of the best known value, per cell.

For every cell of the study (Table 11 and the Eq. 8 cells), runs the GA for 20 seeds
(100..119 by default, none of the 5 that ``make table11`` uses) with the cell's own
settings plus any ``--set`` overrides (through :func:`seatopt.optimize.api.minimize`, as
``seatopt run`` does), and compares each seed's result with the best known value
(``configs/studies/best_known.yaml``, or a lower value found here). Budget: every seed's
evaluations are counted (GA, local search, a decomposed run's final check) and reported.

Usage::

    .venv/bin/python benchmarks/reliability.py [--seeds 100:120] [--set optimizer.polish.budget=2000 ...]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from seatopt.design.experiment import load_experiment
from seatopt.design.problem import Problem
from seatopt.optimize.api import minimize
from seatopt.studies.study_spec import load_study

BEST = Path(__file__).resolve().parent.parent / "configs" / "studies" / "best_known.yaml"


def _value(text: str) -> Any:
    return yaml.safe_load(text)


def cell_success(name: str, seeds: list[int], overrides: dict) -> dict:
    """Run one cell for ``seeds`` and measure the share within 1% of the best known value.

    Parameters
    ----------
    name : str
        The experiment.
    seeds : list of int
        The seeds to run.
    overrides : dict
        ``--set`` overrides (dotted field: value).

    Returns
    -------
    dict
        ``success`` (share of seeds), ``median``, ``best``, ``worst`` objective values [-],
        ``max_evals`` (a seed's most evaluations) and ``cpu`` [s].
    """
    exp = load_experiment(name, overrides={**overrides, "optimizer.seeds": seeds})
    t = time.process_time()
    res = minimize(Problem(exp), exp.config.optimizer)
    cpu = time.process_time() - t
    best = yaml.safe_load(BEST.read_text())[name]["value"]
    f = np.array([r.f for r in res])
    best = min(best, float(f.min()))
    return {"success": float(np.mean(f <= 1.01 * best)), "median": float(np.median(f)),
            "best": best, "worst": float(f.max()), "max_evals": int(max(r.n_eval for r in res)),
            "cpu": cpu}


def main(argv: list[str] | None = None) -> None:
    """Run every cell from the command line and print its reliability."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("cells", nargs="*")
    p.add_argument("--seeds", default="100:120")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE")
    a = p.parse_args(argv)
    lo, hi = (int(x) for x in a.seeds.split(":"))
    overrides = {k: _value(v) for k, v in (s.split("=", 1) for s in a.set)}
    cells = a.cells or load_study("table11")[0].experiments()
    print(f"seeds {lo}..{hi - 1}, overrides {overrides}")
    total = 0.0
    for name in cells:
        r = cell_success(name, list(range(lo, hi)), overrides)
        total += r["cpu"]
        print(f"{name:22s} success {r['success']:4.0%}  median {r['median']:.4f}  worst "
              f"{r['worst']:.4f}  best {r['best']:.4f}  evals/seed <= {r['max_evals']}  "
              f"{r['cpu']:.0f} s CPU", flush=True)
    print(f"total {total:.0f} s CPU")


if __name__ == "__main__":
    main()
