"""One writer per run folder.

Two ``seatopt run`` processes of the same experiment and code share a run folder. Seed
files are written atomically, so they could never tear; but both would compute the same
seeds and race on the assembled files. The first process therefore takes an exclusive
``flock`` on ``<run folder>/.lock`` for the whole run; a second one stops before any work
with a one-line :class:`RunFolderBusyError` (exit status 2) naming the holder's pid; run it
again when the first has finished, and it reuses every seed the first computed. Worker
processes inherit the lock from their parent; it is released (and the file removed) when the run
ends, and released by the kernel when its processes die (a killed run leaves a ``.lock``
file but no lock). A ``.lock`` that is not a regular file (a symlink, a folder, a FIFO) is
refused, never followed or opened, and so is a run folder (or its ``seeds``) that is a
symlink; ``--fresh`` deletes a folder's other files only once its lock is held, so it
never deletes a folder another process is running into.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
from collections.abc import Iterable, Iterator
from pathlib import Path

from seatopt.errors import OutputError, SeatoptError
from seatopt.io import file_problem


class RunFolderBusyError(SeatoptError):
    """Another process is running into the same run folder."""


def _open_lock(path: Path) -> int:
    """Open (creating) a run folder's ``.lock``: only a regular file, never through a symlink.

    A ``.lock`` planted as a link to a file elsewhere would otherwise be truncated and get
    a pid written into it; a FIFO or device is refused before it is opened.
    """
    def refuse(problem: str) -> OutputError:
        return OutputError(f"the run folder's .lock {problem}; nothing was done. Remove it if no "
                           "seatopt process is running here", file=path)

    if problem := file_problem(path, follow=False, allow=("missing",)):
        raise refuse(problem)  # refused without opening (a FIFO or device is never opened)
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK, 0o644)
    except OSError as exc:  # ELOOP: a symlink put there since; EISDIR, ENXIO ...
        raise refuse(f"cannot be opened ({exc.strerror or type(exc).__name__})") from None
    if problem := file_problem(fd):  # a FIFO or device put there since
        os.close(fd)
        raise refuse(problem)
    return fd


def check_not_linked(folder: Path) -> None:
    """Refuse a run folder, or its ``seeds`` folder, that is a symlink; creates nothing.

    seatopt makes these folders itself: one planted as a link to a folder outside the
    output tree would have the run write its lock and seeds there, and ``--fresh`` delete
    what that folder holds.

    Raises
    ------
    OutputError
        ``folder`` or ``folder/seeds`` is a symlink.
    """
    folder = Path(folder)
    for path, what in ((folder, "run folder"), (folder / "seeds", "run folder's seeds folder")):
        if path.is_symlink():
            raise OutputError(f"the {what} is a symlink (to {os.readlink(path)}); seatopt writes "
                              "only into folders it made; nothing was done. Remove the link",
                              file=path)


def _clear(folder: Path, keep: str) -> None:
    """Delete every entry of ``folder`` but ``keep`` (symlinks themselves, not their targets)."""
    for entry in folder.iterdir():
        if entry.name == keep:
            continue
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry)
        else:
            entry.unlink()


@contextlib.contextmanager
def locked(folders: Iterable[Path], fresh: bool = False) -> Iterator[None]:
    """Hold an exclusive lock on every folder (created if needed), or take none.

    Parameters
    ----------
    folders : iterable of Path
        The run folders; each gets a ``.lock`` file holding this process's pid.
    fresh : bool
        Once every lock is held, delete everything else in the folders (``--fresh``): a
        folder another process is running into is never deleted.

    Yields
    ------
    None
        While every lock is held; on exit the locks are released and the files removed.

    Raises
    ------
    RunFolderBusyError
        Another process holds one of the locks; none is held then.
    OutputError
        A ``.lock`` is not a regular file (a symlink, folder, FIFO ...), or a folder is a
        symlink (:func:`check_not_linked`); none is held then.
    """
    held: list[tuple[Path, int]] = []
    try:
        for folder in sorted({Path(f).absolute() for f in folders}):
            check_not_linked(folder)  # before anything is made, written or deleted in it
            folder.mkdir(parents=True, exist_ok=True)
            path = folder / ".lock"
            while True:
                fd = _open_lock(path)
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
        if fresh:
            for path, _ in held:
                _clear(path.parent, keep=path.name)
        yield
    finally:
        for path, fd in held:
            with contextlib.suppress(OSError):
                path.unlink()
            os.close(fd)
