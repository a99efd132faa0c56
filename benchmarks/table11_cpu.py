"""CPU time of ``seatopt table11`` in several checkouts, alternating, in one run.

Each tree (a checkout with its own ``.venv``, e.g. ``git worktree add /tmp/base 4187f67 &&
(cd /tmp/base && make install)``) runs ``seatopt table11 --fresh`` into a scratch folder;
its CPU time is ``resource.getrusage(RUSAGE_CHILDREN)`` (user + system) around it, so the
worker processes count too. Give the trees in the order to run them, e.g. alternating::

    python benchmarks/table11_cpu.py /tmp/base . /tmp/base .

Kernels should already be in the disk cache (run each tree once before) so that compile
time is not measured.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import tempfile
import time
from pathlib import Path


def main(argv: list[str] | None = None) -> None:
    """Run ``seatopt table11`` in each tree from the command line and print its CPU time."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("trees", nargs="+", type=Path, help="checkouts with a .venv, in run order")
    a = p.parse_args(argv)
    scratch = Path(tempfile.mkdtemp(prefix="table11_cpu-"))
    try:
        for i, tree in enumerate(a.trees):
            tree = tree.resolve()
            out = scratch / f"out{i}"
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0, load = time.time(), os.getloadavg()[0]
            proc = subprocess.run([str(tree / ".venv" / "bin" / "seatopt"), "table11", "--out", str(out),
                                   "--runs-root", str(out / "runs"), "--fresh"],
                                  cwd=tree, capture_output=True, text=True)
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
            print(f"{i} {tree} rc={proc.returncode} cpu={cpu:.1f}s wall={time.time() - t0:.1f}s "
                  f"load_at_start={load:.1f}", flush=True)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    main()
