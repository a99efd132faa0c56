"""Where units of work run: this process, a local process pool, or a Dask cluster.

The sweeper (:mod:`seatopt.studies.sweep`) decides *what* to run; an executor decides
*where* (the split of Hydra's Sweeper and Launcher). Every executor has the same small
interface:

``executor.run(tasks, on_event)``
    ``tasks`` is a sequence of ``(fn, args)``; each is called as
    ``fn(*args, report=report)`` somewhere, and ``run`` yields ``(index, result)`` as
    tasks finish, in any order. ``report(event)`` sends a small dict (str, int and
    float values) back to this process, where ``on_event(event)`` receives it while the
    tasks run (progress). An exception in a task is raised from ``run`` after the other
    tasks are stopped; so is Ctrl-C.
``executor.workers``
    How many tasks it runs at once (for splitting work).
``executor.describe()``
    One phrase for log lines (``"2 process(es)"``).

The executors are listed by name in :data:`seatopt.config.registry.EXECUTORS` (``serial``,
``process``, ``dask``), where :func:`make_executor` finds them.

Results must not depend on the executor: a task pins BLAS to one thread wherever it runs
(:func:`seatopt.run.runner.run_seeds`), and the GA's numbers depend on the config and
seed alone.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import queue
import signal
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, CancelledError, ProcessPoolExecutor, wait
from typing import Any, Protocol

from threadpoolctl import threadpool_limits

from seatopt.config.registry import EXECUTORS
from seatopt.errors import ConfigError, SeatoptError

Task = tuple[Callable[..., Any], tuple]
Event = dict[str, Any]
POLL_S = 0.2  # how often the parent looks for finished tasks and progress events


class Executor(Protocol):
    """Runs tasks and relays their progress events (see the module docstring)."""

    workers: int

    def describe(self) -> str:
        """Say where the tasks run, for the run's log line."""

    def run(self, tasks: Sequence[Task], on_event: Callable[[Event], None]) -> Iterator[tuple[int, Any]]:
        """Run ``tasks`` and yield ``(index, result)`` as each finishes, in any order.

        Parameters
        ----------
        tasks : sequence of (callable, tuple)
            ``fn(*args, report=...)`` per task; ``report`` takes a progress event.
        on_event : callable
            Called in this process with every progress event of every task.

        Yields
        ------
        tuple of (int, Any)
            The task's index in ``tasks`` and what it returned.
        """

    def close(self) -> None:
        """Release what the executor holds (a client, a connection)."""


class SerialExecutor:
    """Every task in this process, one after the other."""

    workers = 1

    def describe(self) -> str:
        """Say where the tasks run: this process."""
        return "1 process(es)"

    def run(self, tasks: Sequence[Task], on_event: Callable[[Event], None]) -> Iterator[tuple[int, Any]]:
        """Run ``tasks`` in order, here; see :meth:`Executor.run`."""
        for i, (fn, args) in enumerate(tasks):
            yield i, fn(*args, report=on_event)

    def close(self) -> None:
        """Release nothing: the executor holds nothing."""


# ----------------------------------------------------------------------------- process pool

_QUEUE: Any = None
_PARENT: int | None = None
_LIMITS: Any = None  # kept alive: BLAS stays at one thread for the worker's life


_IN_TASK = False
STOP_WAIT_S = 5.0  # how long a stopping parent waits for its workers to unwind


class _WorkerStopped(BaseException):
    """SIGTERM in a pool worker during a task (the parent stopping its workers)."""


def _on_worker_sigterm(signum: int, frame: object) -> None:
    # In a task, unwind it: every atomic write in progress removes its temporary file and
    # a seed's history is not left without its seed file. Idle: nothing to clean up.
    if _IN_TASK:
        raise _WorkerStopped
    os._exit(128 + signum)


def _pool_task(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """Run a task in a pool worker; a SIGTERM during it exits the worker once it has unwound."""
    global _IN_TASK
    _IN_TASK = True
    try:
        return fn(*args, **kwargs)
    except _WorkerStopped:
        os._exit(128 + signal.SIGTERM)
    finally:
        _IN_TASK = False


def _pool_init(events: Any, parent: int) -> None:
    """Set a pool worker up.

    Ctrl-C is left to the parent, which stops the workers (no traceback per worker) with
    SIGTERM, which unwinds the task in progress (:func:`_pool_task`); BLAS runs one thread
    per process; progress goes to ``events``.
    """
    global _QUEUE, _PARENT, _LIMITS
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _on_worker_sigterm)  # the parent's handler is not ours
    _LIMITS = threadpool_limits(limits=1)
    _QUEUE, _PARENT = events, parent


def _stop(procs: list) -> None:
    """Stop the pool's workers: SIGTERM, then wait for them to unwind and exit.

    The wait is at most :data:`STOP_WAIT_S`; a worker still alive then is killed.
    """
    for proc in procs:
        proc.terminate()
    deadline = time.monotonic() + STOP_WAIT_S
    for proc in procs:
        proc.join(max(0.0, deadline - time.monotonic()))
    for proc in procs:
        if proc.is_alive():
            proc.kill()


def _pool_report(event: Event) -> None:
    """``report`` inside a pool worker: send ``event`` to the parent through the queue.

    A worker whose parent died (killed, out of memory) stops here instead of running on.
    """
    if os.getppid() != _PARENT:
        os._exit(1)
    _QUEUE.put(event)


def _drain(q: Any, on_event: Callable[[Event], None], wait_s: float = 0.0) -> None:
    deadline = time.monotonic() + wait_s
    while True:
        try:
            left = deadline - time.monotonic()
            on_event(q.get(timeout=left) if left > 0 else q.get_nowait())
        except queue.Empty:
            return


class ProcessExecutor:
    """A local pool of processes (all cores by default); nothing to start beforehand."""

    def __init__(self, workers: int | None = None) -> None:
        workers = default_workers() if workers is None else workers
        if workers < 1:
            raise ConfigError("the number of workers must be >= 1", field="--workers", found=str(workers))
        self.workers = workers

    def describe(self) -> str:
        """Say where the tasks run: how many processes."""
        return f"{self.workers} process(es)"

    def run(self, tasks: Sequence[Task], on_event: Callable[[Event], None]) -> Iterator[tuple[int, Any]]:
        """Run ``tasks`` on the pool; see :meth:`Executor.run`.

        On Ctrl-C or an error the workers are stopped at once (:func:`_stop`).
        """
        if not tasks:
            return
        ctx = multiprocessing.get_context()
        events = ctx.Queue()
        pool = ProcessPoolExecutor(max_workers=min(self.workers, len(tasks)), mp_context=ctx,
                                   initializer=_pool_init, initargs=(events, os.getpid()))
        try:
            index = {pool.submit(_pool_task, fn, *args, report=_pool_report): i
                     for i, (fn, args) in enumerate(tasks)}
            pending = set(index)
            while pending:
                finished, pending = wait(pending, timeout=POLL_S, return_when=FIRST_COMPLETED)
                _drain(events, on_event)
                for fut in finished:
                    result = fut.result()
                    _drain(events, on_event, 0.05)  # the task's last events, sent before its result
                    yield index[fut], result
        except BaseException:
            # Ctrl-C or an error: stop the workers now. Finished seeds are already saved
            # atomically; a seed in progress is simply run again next time, and its
            # worker removes what it was writing before it exits.
            _stop(list(getattr(pool, "_processes", {}).values()))
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown()
        events.close()

    def close(self) -> None:
        """Release nothing: each :meth:`run` shuts its own pool down."""


def default_workers() -> int:
    """Count the cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


# ----------------------------------------------------------------------------- Dask

def _dask_call(fn: Callable[..., Any], args: tuple, topic: str) -> Any:
    """Run a task on a Dask worker.

    BLAS runs at one thread for the worker's life; progress events go to the client
    through the scheduler's event log (``Worker.log_event``).
    """
    global _LIMITS
    from distributed import get_worker

    if _LIMITS is None:
        _LIMITS = threadpool_limits(limits=1)
    worker = get_worker()
    return fn(*args, report=lambda event: worker.log_event(topic, event))


class DaskExecutor:
    """Tasks on a running Dask distributed cluster (``dask scheduler`` + ``dask worker``).

    Parameters
    ----------
    address : str
        The scheduler's address, e.g. ``tcp://127.0.0.1:8786``.
    timeout : float
        Seconds to wait for the scheduler [s].

    The workers need seatopt installed (the same version) and must see this machine's
    files at the same paths (run folders are written by the workers and read here).
    """

    def __init__(self, address: str, timeout: float = 10.0) -> None:
        from distributed import Client

        self.address = address
        # The scheduler's faults are this executor's one-line errors: distributed, tornado
        # and asyncio log them as tracebacks on stderr (a lost connection, its retries).
        names = [n for n in (*_QUIET, *logging.root.manager.loggerDict) if n.split(".")[0] in _QUIET]
        self._levels = {n: logging.getLogger(n).level for n in names}  # dask sets some children's
        for n in names:
            logging.getLogger(n).setLevel(logging.CRITICAL + 1)
        # A scheduler is asked who it is first, the whole exchange under one deadline: a port
        # that accepts and never answers would hang a Client for ever, and a Client that
        # failed to connect spends 20 s closing itself.
        try:
            _probe_scheduler(address, timeout)
            try:
                self.client = Client(address, timeout=timeout, set_as_default=False)
                self.workers = max(1, sum(self.client.nthreads().values()))
            except Exception as exc:  # OSError, TimeoutError: the scheduler went away since
                raise _unreachable(address, exc) from None
        except BaseException:
            self._restore()
            raise

    def describe(self) -> str:
        """Say where the tasks run: the scheduler, its workers and threads."""
        n = len(self.client.nthreads())
        return f"the Dask scheduler {self.address} ({n} worker(s), {self.workers} thread(s))"

    def run(self, tasks: Sequence[Task], on_event: Callable[[Event], None]) -> Iterator[tuple[int, Any]]:
        """Run ``tasks`` on the cluster; see :meth:`Executor.run`.

        On Ctrl-C or an error the futures are cancelled.
        """
        if not tasks:
            return
        topic = f"seatopt-progress-{uuid.uuid4().hex}"
        events: queue.SimpleQueue = queue.SimpleQueue()
        self.client.subscribe_topic(topic, lambda ev: events.put(ev[1]))
        futures = [self.client.submit(_dask_call, fn, args, topic, pure=False,
                                      key=f"seatopt-{topic[-8:]}-{i}")
                   for i, (fn, args) in enumerate(tasks)]
        try:
            pending = dict(enumerate(futures))
            while pending:
                _drain(events, on_event)
                finished = [i for i, f in pending.items() if f.done()]
                for i in finished:
                    future = pending.pop(i)
                    if future.status == "cancelled" or self.client.status != "running":
                        raise self._lost(future)
                    try:
                        result = future.result()
                    except (CancelledError, OSError) as exc:  # FutureCancelledError, CommClosedError
                        if future.status == "error" and self.client.status == "running":
                            raise  # the task's own error
                        raise self._lost(future) from exc
                    _drain(events, on_event, 0.05)
                    yield i, result
                if pending and not finished:
                    if self.client.status != "running":
                        raise self._lost(None)
                    time.sleep(POLL_S)
        except BaseException:
            if self.client.status == "running":  # a lost scheduler cancels nothing more
                with contextlib.suppress(Exception):
                    self.client.cancel(futures)
            raise
        finally:
            if self.client.status == "running":
                with contextlib.suppress(Exception):
                    self.client.unsubscribe_topic(topic)

    def _lost(self, future: Any) -> SeatoptError:
        """Return the one-line error of a scheduler lost mid-run (finished seeds are on disk)."""
        reason = ""
        if future is not None:
            with contextlib.suppress(Exception):
                exc = future.exception(timeout=0)
                reason = f" ({exc.__class__.__name__})" if exc is not None else ""
        return SeatoptError(f"lost the Dask scheduler at {self.address!r} during the run{reason}; the "
                            "seeds that finished are kept: run again (with a running scheduler) to "
                            "resume", field="--scheduler")

    def close(self) -> None:
        """Close the client's connection to the scheduler (at once if it is gone)."""
        lost = self.client.status != "running"
        with contextlib.suppress(Exception):
            self.client.close(timeout=0.1 if lost else 2)
        if not lost:  # a lost client's thread goes on logging its failed reconnects: stay quiet
            self._restore()

    def _restore(self) -> None:
        for n, level in self._levels.items():
            logging.getLogger(n).setLevel(level)


_QUIET = ("distributed", "tornado", "asyncio")  # loggers silenced while a DaskExecutor is open


def _unreachable(address: str, exc: BaseException | None) -> ConfigError:
    text = str(exc).splitlines()[0] if exc is not None and str(exc) else "no answer"
    return ConfigError(f"cannot reach the Dask scheduler at {address!r} "
                       f"({exc.__class__.__name__ if exc is not None else 'TimeoutError'}: {text})",
                       field="--scheduler",
                       expected="the address of a running `dask scheduler`, e.g. tcp://127.0.0.1:8786")


def _probe_scheduler(address: str, timeout: float) -> None:
    """Ask the scheduler at ``address`` for its identity within ``timeout`` seconds [s].

    Raises
    ------
    ConfigError
        A malformed address, nothing listening, or no scheduler's answer in time (a port
        that accepts and never answers included).
    """
    import asyncio

    from distributed.comm import connect

    async def ask() -> None:
        comm = await connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity", "reply": True})
            reply = await comm.read()
        finally:
            comm.abort()
        if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
            raise ValueError(f"it answered, but not as a Dask scheduler: {str(reply)[:80]!r}")

    try:
        asyncio.run(asyncio.wait_for(ask(), timeout))
    except Exception as exc:  # OSError, TimeoutError, ValueError for a malformed address ...
        raise _unreachable(address, exc) from None


def make_executor(workers: int | None = None, scheduler: str | None = None) -> Executor:
    """Make the executor the command line asks for.

    Parameters
    ----------
    workers : int, optional
        Processes of a local pool; all cores when None; one runs serially here.
    scheduler : str, optional
        The address of a Dask scheduler; it wins over ``workers``.

    Returns
    -------
    Executor
        A :class:`DaskExecutor`, :class:`ProcessExecutor` or :class:`SerialExecutor`
        (through :data:`~seatopt.config.registry.EXECUTORS`).

    Raises
    ------
    ConfigError
        ``workers`` < 1, or the scheduler cannot be reached.
    """
    if scheduler:
        return EXECUTORS["dask"](scheduler)
    workers = default_workers() if workers is None else workers
    # workers < 1: refused by the process executor
    return EXECUTORS["serial"]() if workers == 1 else EXECUTORS["process"](workers)
