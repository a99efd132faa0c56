"""Progress of GA runs: done, left and time left, updated per generation (tqdm).

Work is counted in *seed-generations*: a seed with a budget of ``max_generations`` is that
many; a seed that stops early (stall) counts its whole budget as done when it stops. On a
terminal a live line on stderr shows it; elsewhere (CI, a log file) the messages are
printed as they come and a plain status line every ``interval`` seconds
(:data:`STATUS_EVERY_S`).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Hashable

from tqdm import tqdm

BAR = ("{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} seed-generations "
       "[{elapsed}<{remaining}]{postfix}")
_COUNTS = "{desc}: {percentage:3.0f}% of {total_fmt} seed-generations, {elapsed} elapsed, "
PLAIN = _COUNTS + "{remaining} left{postfix}"
STATUS_EVERY_S = 30.0  # seconds between plain status lines, by default [s]
# Before this share is done the time left is not extrapolated: the first generations of a
# new model include compiling its kernels (tens of seconds), which a linear estimate would
# spread over the whole run (an estimate of hours for a run of a minute).
EARLY_SHARE = 0.05
EARLY = _COUNTS + "time left not yet known{postfix}"


class Progress:
    """Done/left/ETA of a batch of units of work.

    Parameters
    ----------
    total : int
        Seed-generations to run.
    emit : callable, optional
        Where message and status lines go (``print``); None shows nothing.
    live : bool
        A live tqdm line on stderr (for a terminal) instead of status lines.
    interval : float, optional
        Seconds between status lines when not live [s]; default :data:`STATUS_EVERY_S`.
    desc : str
        The line's label.
    """

    def __init__(self, total: int, *, emit: Callable[[str], None] | None, live: bool,
                 interval: float | None = None, desc: str = "GA") -> None:
        self.total, self.emit, self.desc = max(int(total), 0), emit, desc
        self.interval = STATUS_EVERY_S if interval is None else interval
        self.done: dict[Hashable, int] = {}
        self.t0 = self._last = time.monotonic()
        self.postfix = ""
        self.bar: tqdm | None = None
        if live and emit is not None:
            tqdm.monitor_interval = 0  # no monitor thread (it would be forked into workers)
            self.bar = tqdm(total=self.total, file=sys.stderr, desc=desc, bar_format=BAR,
                            dynamic_ncols=True, smoothing=0.05, mininterval=0.5)

    @property
    def n(self) -> int:
        """Seed-generations done, over every unit."""
        return sum(self.done.values())

    def update(self, key: Hashable, done: int, postfix: str | None = None) -> None:
        """Record that unit ``key`` has ``done`` seed-generations done.

        Parameters
        ----------
        key : hashable
            The unit (a seed of a run).
        done : int
            Its seed-generations done, cumulative; a lower count than before is ignored.
        postfix : str, optional
            New text after the counts.
        """
        old = self.done.get(key, 0)
        if done > old:
            self.done[key] = done
            if self.bar is not None:
                self.bar.update(done - old)
        if postfix is not None:
            self.set_postfix(postfix)
        if self.bar is None and self.emit and time.monotonic() - self._last >= self.interval:
            self.status()

    def set_postfix(self, text: str) -> None:
        """Set the text shown after the counts."""
        self.postfix = text
        if self.bar is not None:
            self.bar.set_postfix_str(text, refresh=False)

    def status(self) -> None:
        """Print a plain status line now."""
        self._last = time.monotonic()
        if self.emit:
            n = min(self.n, self.total)
            early = n < EARLY_SHARE * self.total
            self.emit(tqdm.format_meter(n, self.total, time.monotonic() - self.t0,
                                        prefix=self.desc, bar_format=EARLY if early else PLAIN,
                                        postfix=self.postfix or None))

    def message(self, text: str) -> None:
        """Print a line of its own (a finished seed), above the live line."""
        if self.emit is None:
            return
        if self.bar is not None:
            self.bar.write(text, file=sys.stdout)
        else:
            self.emit(text)

    def close(self) -> None:
        """Close the live line, if any."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None
