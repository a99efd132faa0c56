"""One writer per run folder.

Two ``seatopt run`` processes of the same experiment and code share a run folder. Seed
files are written atomically, so they could never tear; but both would compute the same
seeds and race on the assembled files. The first process therefore takes an exclusive
``flock`` on ``<run folder>/.lock`` for the whole run; a second one stops before any work
with a one-line :class:`RunFolderBusyError` (exit status 2) naming the holder's pid; run it
again when the first has finished, and it reuses every seed the first computed. Worker
processes inherit the lock from their parent; it is released (and the file removed) when the run
ends, and released by the kernel when its processes die (a killed run leaves a ``.lock``
file but no lock).
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterable, Iterator
from pathlib import Path

from seatopt.errors import SeatoptError


class RunFolderBusyError(SeatoptError):
    """Another process is running into the same run folder."""


@contextlib.contextmanager
def locked(folders: Iterable[Path]) -> Iterator[None]:
    """Hold an exclusive lock on every folder (created if needed), or take none.

    Parameters
    ----------
    folders : iterable of Path
        The run folders; each gets a ``.lock`` file holding this process's pid.

    Yields
    ------
    None
        While every lock is held; on exit the locks are released and the files removed.

    Raises
    ------
    RunFolderBusyError
        Another process holds one of the locks; none is held then.
    """
    held: list[tuple[Path, int]] = []
    try:
        for folder in sorted({Path(f).absolute() for f in folders}):
            folder.mkdir(parents=True, exist_ok=True)
            path = folder / ".lock"
            while True:
                fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError:
                    holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "unknown"
                    os.close(fd)
                    raise RunFolderBusyError(
                        f"another seatopt process (pid {holder}) is running into this run folder; "
                        "nothing was done here. Run again when it has finished: its seeds are reused",
                        file=folder) from None
                # The holder unlinks the file when it finishes: a lock taken on a file that is
                # no longer (or no longer this one) at the path is no lock; take it again.
                try:
                    same = os.stat(path).st_ino == os.fstat(fd).st_ino
                except FileNotFoundError:
                    same = False
                if same:
                    break
                os.close(fd)
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            held.append((path, fd))
        yield
    finally:
        for path, fd in held:
            with contextlib.suppress(OSError):
                path.unlink()
            os.close(fd)
