"""``seatopt bench``'s time-domain line: its format, and the simulator's agreement with
``solve_ivp`` on it (an accuracy check; speed is measured by ``seatopt bench``, not here)."""

from __future__ import annotations

import re

from seatopt.bench import frequency, timedomain

LINE = re.compile(r"^bench timedomain suspension_seat designs=(\d+) seconds=(\S+) steps_per_s=(\S+) "
                  r"ratio_vs_solve_ivp=(\S+) max_rel_diff=(\S+)$")


def test_the_timedomain_line_and_its_accuracy():
    line = timedomain.bench_timedomain(designs=1, repeats=1)
    m = LINE.match(line)
    assert m, line
    designs, seconds, steps, ratio, diff = m.groups()
    assert int(designs) == 1 and float(seconds) > 0 and float(steps) > 0 and float(ratio) > 0
    assert float(diff) <= 1e-3  # the head a_w of the simulator against solve_ivp


def test_the_bench_options_name_the_repeats():
    p = frequency.build_parser()
    args = p.parse_args([])
    assert args.repeats == 2 and args.timedomain_designs == 2
    assert p.parse_args(["--repeats", "3", "--timedomain-designs", "0"]).timedomain_designs == 0
