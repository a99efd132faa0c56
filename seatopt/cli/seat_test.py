"""``seatopt seat-test``: the ISO 10326-1 laboratory procedure (SEAT, damping test) on a model."""

from __future__ import annotations

import argparse
from pathlib import Path

from seatopt.cli.options import add_command
from seatopt.io import check_output_folder
from seatopt.studies.seat_test import (
    OUTPUTS,
    load_seat_test,
    run_seat_test,
    seat_test_id,
    write_seat_test,
)


def cmd_seat_test(args: argparse.Namespace) -> int:
    """Run ``seatopt seat-test``: resolve the spec, run both tests, write and print the table."""
    t = load_seat_test(args.spec, design=args.design)
    out = Path(args.out) if args.out else Path("runs/seat_test") / t.spec.name / seat_test_id(t)
    check_output_folder(out, OUTPUTS)  # before the simulations
    res = run_seat_test(t)
    names = write_seat_test(out, t, res)
    print(f"seat test {t.spec.name}: {t.label}; input {t.spec.input}: {res.info['input']}")
    for r in res.table.itertuples():
        verdict = "" if r.passed is None else (f"  <= {r.limit:.4g}: " + ("pass" if r.passed else "FAIL"))
        print(f"  {r.test:8s} {r.case:28s} {r.quantity:22s} {r.value:.4g} {r.unit}{verdict}")
    print(f"result: {'PASS' if res.passed else 'FAIL'} (limits of the spec)")
    print(f"wrote {out}/ ({', '.join(names)})")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``seat-test`` to the ``seatopt`` parser."""
    p = add_command(sub, "seat-test", cmd_seat_test, help="seat test on a model (ISO 10326-1 "
                    "procedure): SEAT per test person and the damping test with an inert mass, "
                    "simulated in the time domain; pass/fail against the spec's limits", examples=[
                        "seatopt seat-test suspension_seat_example",
                        "seatopt seat-test my_test.yaml --design best.yaml --out /tmp/seat_test"])
    p.add_argument("spec", metavar="SPEC", help="seat-test spec in configs/seat_tests or a .yaml "
                   "(model, input, persons, seat input, damping test, limits), e.g. "
                   "suspension_seat_example")
    p.add_argument("--design", help="test this model or design file (seatopt export) instead of the "
                   "spec's model, e.g. --design best.yaml")
    p.add_argument("--out", help="output folder (default runs/seat_test/<spec name>/<content hash>), "
                   "e.g. --out /tmp/seat_test")
