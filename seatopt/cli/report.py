"""``seatopt report``: the one-page design report of a run folder or a Pareto front.

The report is :mod:`seatopt.studies.report`'s, with the sensitivity of the folder's
``sensitivity.parquet`` when ``seatopt sensitivity`` wrote one.

The command's body imports the report when it runs (``# deferred``): ``seatopt --help`` and
the other commands do not load matplotlib or the optimiser.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from seatopt.cli.options import add_command, run_folder
from seatopt.errors import ConfigError
from seatopt.io import check_output_file


def cmd_report(args: argparse.Namespace) -> int:
    """Run ``seatopt report``: write the HTML report of a run or a front row; the exit status."""
    from seatopt.run.result import RunResult  # deferred: the optimiser's start-up
    from seatopt.studies.pareto import ParetoResult, is_pareto_folder  # deferred: matplotlib
    from seatopt.studies.report import (  # deferred: matplotlib's start-up
        report_data_from_front,
        report_data_from_run,
        write_report,
    )
    from seatopt.studies.sensitivity import FILES, SensitivityResult  # deferred: matplotlib

    folder = run_folder(args.run)
    out = Path(args.out) if args.out else folder / "report.html"
    check_output_file(out)  # nothing is computed for an output that cannot be written
    pareto = is_pareto_folder(folder)
    if pareto and args.seed is not None:
        raise ConfigError("a Pareto front has no seeds to choose from: --pick or --index", field="--seed")
    if not pareto and (args.pick is not None or args.index is not None):
        raise ConfigError("--pick and --index choose a row of a Pareto front; this is a GA run folder: "
                          "--seed", file=folder, field="--pick" if args.pick is not None else "--index")
    sens_file = folder / FILES[0]
    sens = SensitivityResult.read(sens_file) if sens_file.is_file() else None
    if pareto:
        data = report_data_from_front(ParetoResult.load(folder), pick=args.pick, index=args.index,
                                      sensitivity=sens)
    else:
        data = report_data_from_run(RunResult.load(folder), seed=args.seed, sensitivity=sens)
    write_report(data, out)
    shown = any(t.title.startswith("Tolerance") for t in data.tables)
    hint = ("" if shown else " (none for this design in the folder: seatopt sensitivity "
            + ("--design <the row exported> --out <this folder>)" if pareto else "RUN)"))
    print(f"wrote {out}: {data.subtitle}; {'with' if shown else 'without'} sensitivity{hint}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``report`` to the ``seatopt`` parser."""
    r = add_command(sub, "report", cmd_report, help="a one-page, self-contained HTML design report of a run "
                    "(or a Pareto front): design, curves, comfort, constraints, sensitivity, provenance",
                    examples=["seatopt report runs/harsha9_comfort_roadC/<run-id>",
                              "seatopt report harsha9_comfort_roadC --seed 2 --out seed2.html",
                              'seatopt report runs/harsha9_pareto_rms/<run-id> --pick "min rms_sth_x '
                              'where rms_sth <= 0.7" --out pick.html'])
    r.add_argument("run", metavar="RUN", help="a run folder (seatopt run or seatopt pareto) or an "
                   "experiment name (its run folder), e.g. runs/harsha9_comfort_roadC/<run-id>")
    r.add_argument("--out", default=None, help="the .html file (default: report.html in the run "
                   "folder), e.g. --out report.html")
    r.add_argument("--seed", type=int, default=None, help="a GA run: this seed's optimum (default: "
                   "the best, feasible first), e.g. --seed 2")
    r.add_argument("--pick", default=None, metavar="EXPR", help="a Pareto run: the row this picks "
                   '(default: the compromise row), e.g. --pick "min rms_sth_x where rms_sth <= 0.7"')
    r.add_argument("--index", type=int, default=None, metavar="N", help="a Pareto run: row N of "
                   "pareto.parquet, e.g. --index 0")
