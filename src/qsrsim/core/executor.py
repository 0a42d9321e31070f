"""One interface for running work in parallel: map a function over tasks.

``label``, ``run``, ``evaluate`` and ``campaign`` hand their work to an
:class:`Executor`: chunks of releases to simulate and label, or model
selections to fit.  The executor only moves tasks and results; it knows
nothing of scenes.  What a worker must build once (a ``Simulator`` per
scene) travels inside the tasks, named by a content digest, and is cached
by the worker (see :mod:`qsrsim.sample.worker`), so the chunks of several
scenes can share one pool.  Workers that live apart get what they need
besides the tasks through a :class:`WorkerSide` that the sampling side
hands over.

Implementations
---------------
:class:`LocalExecutor`
    This machine: ``jobs`` forked worker processes (a
    :class:`multiprocessing.Pool`), or the calling process itself when
    ``jobs == 1``.
:class:`qsrsim.core.dask_executor.DaskExecutor`
    A Dask cluster (optional extra ``qsrsim[dask]``): a local one of
    ``jobs`` worker processes, or a running one at ``tcp://HOST:PORT``.

:func:`qsrsim.core.executor_choice.make_executor` picks one of them by the
name given on the command line; this module knows none but its own.

Both are context managers; leaving the block stops every process they
started.  Ctrl-C in the parent stops the workers quietly (they ignore
SIGINT; the parent terminates them), so the command prints one
"interrupted" line and leaves no process behind.
"""

from __future__ import annotations

import gc
import os
import signal
import threading
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future
from dataclasses import dataclass

from qsrsim.core.errors import InputError

#: resident memory one worker process may need (measured: about 37 MB for
#: the die scene; the margin covers meshes and larger groundings)
WORKER_MEMORY = 60 * 2**20
#: at most this many worker processes per core (they are CPU bound)
JOBS_PER_CORE = 4

TERMINATE_WAIT = 20.0
"""Seconds :meth:`LocalExecutor._terminate` gives ``Pool.terminate`` before
it kills the workers itself."""


def available_memory() -> int | None:
    """Bytes of memory available to new processes (MemAvailable), or None."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, AttributeError):
        return None


def max_jobs() -> int:
    """The most worker processes this machine is allowed to start now:
    ``min(4 x cores, available memory / 60 MB)``, at least 1."""
    bound = JOBS_PER_CORE * (os.cpu_count() or 1)
    memory = available_memory()
    if memory is not None:
        bound = min(bound, memory // WORKER_MEMORY)
    return max(1, int(bound))


JOBS_HELP = ("worker processes (default: all cores; at most 4 per core and one per "
             "60 MB of available memory)")


def check_jobs(jobs: int) -> int:
    """``jobs`` if this machine can run that many workers, else InputError."""
    if isinstance(jobs, bool) or not isinstance(jobs, int):
        raise InputError(f"--jobs {jobs!r}: expected a whole number")
    if jobs <= 0:
        raise InputError(f"--jobs {jobs}: must be positive")
    bound = max_jobs()
    if jobs > bound:
        memory = available_memory()
        mem = f"{memory / 2**30:.1f} GiB" if memory is not None else "unknown memory"
        raise InputError(f"--jobs {jobs}: more workers than this machine can run; at most "
                         f"{bound} here ({JOBS_PER_CORE} per core of {os.cpu_count() or 1}, "
                         f"one per {WORKER_MEMORY // 2**20} MB of the {mem} available)")
    return jobs


@dataclass(frozen=True)
class WorkerSide:
    """What workers need besides the tasks, handed to an executor by the side
    that makes the tasks (the sampling side's: ``qsrsim.sample.chunks``), so
    the executor itself knows nothing of scenes.  Executors whose workers
    live apart (Dask) use it; the local pool's forked workers need none.

    identity : ``() -> tuple``, run on every worker; a worker whose answer
        is not the client's is refused.
    preload : ``() -> None`` run once on every worker (imports), or None.
    detach : ``(task, found) -> task`` without its payloads, each added to
        ``found`` (key -> bytes); sent once to every worker, to
    install : ``(key, payload, holder)``, and taken back with
    uninstall : ``(key, holder)``.
    """

    identity: Callable[[], tuple]
    preload: Callable[[], None] | None
    detach: Callable[[object, dict], object]
    install: Callable[[str, bytes, str], None]
    uninstall: Callable[[str, str], None]


class Executor(ABC):
    """Runs ``fn(task)`` for many tasks, somewhere, and hands back results.

    ``fn`` and the tasks must be picklable (module-level functions,
    dataclasses, numpy arrays).  Each task's result is yielded exactly
    once, even when a worker is lost on the way.
    """

    #: name given on the command line (``--executor``)
    kind: str = ""
    #: whether workers may run on other machines: then tasks must carry
    #: file contents, not paths
    ships_files: bool = False

    @property
    @abstractmethod
    def workers(self) -> int:
        """How many tasks run at the same time (used to size chunks)."""

    @abstractmethod
    def map_unordered(self, fn: Callable, tasks: Iterable) -> Iterator:
        """``fn(task)`` for every task, yielded as each finishes."""

    def map(self, fn: Callable, tasks: Iterable) -> Iterator:
        """``fn(task)`` for every task, yielded in the order of ``tasks``."""
        ready: dict[int, object] = {}
        wanted = 0
        for i, result in self.map_unordered(_Indexed(fn), list(enumerate(tasks))):
            ready[i] = result
            while wanted in ready:
                yield ready.pop(wanted)
                wanted += 1

    def submit(self, fn: Callable, *args):
        """Run ``fn(*args)`` on a worker: a future (``.result()``)."""
        future: Future = Future()
        try:
            (result,) = list(self.map_unordered(_Star(fn), [args]))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller
            future.set_exception(exc)
        else:
            future.set_result(result)
        return future

    def close(self) -> None:  # noqa: B027 - a hook: an executor that starts nothing keeps it
        """Stop every process this executor started."""

    def describe(self) -> str:
        """One line for logs: kind and workers."""
        return f"{self.kind} executor, {self.workers} worker(s)"

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class _Indexed:
    """``(i, task) -> (i, fn(task))``: lets :meth:`Executor.map` restore order."""

    def __init__(self, fn):
        self.fn = fn

    def __call__(self, item):
        i, task = item
        return i, self.fn(task)


class _Star:
    def __init__(self, fn):
        self.fn = fn

    def __call__(self, args):
        return self.fn(*args)


#: called when an in-process executor closes: what workers cached (simulators)
#: is released in the calling process too (see :func:`on_close_in_process`)
_IN_PROCESS_CLEANUP: list[Callable[[], None]] = []


def on_close_in_process(fn: Callable[[], None]) -> None:
    """Register ``fn`` to release worker caches after in-process work."""
    if fn not in _IN_PROCESS_CLEANUP:
        _IN_PROCESS_CLEANUP.append(fn)


#: called in the parent once a local pool has forked its workers: what the
#: workers took with them (a spare simulator, some 38 MB) is released here
_AFTER_FORK: list[Callable[[], None]] = []


def after_workers_forked(fn: Callable[[], None]) -> None:
    """Register ``fn`` to run in the parent after a pool forked its workers."""
    if fn not in _AFTER_FORK:
        _AFTER_FORK.append(fn)


def _quiet_worker() -> None:
    """Pool initializer: the parent alone answers Ctrl-C (it terminates us).

    The objects inherited from the parent are moved out of the garbage
    collector's reach (``gc.freeze``): its collections then scan only what
    the worker makes, and do not touch (and so copy) the shared pages.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    gc.freeze()


class _HeldInterrupt:
    """A SIGINT handler that only notes the signal (see ``LocalExecutor._start``)."""

    def __init__(self):
        self.caught = False

    def __call__(self, signum, frame) -> None:
        self.caught = True


class LocalExecutor(Executor):
    """``jobs`` worker processes on this machine (fork where available).

    With ``jobs == 1`` the tasks run in the calling process.  The pool is
    started on first use and kept until :meth:`close`, so successive maps
    (the growing test pool of ``evaluate``, the datasets of a campaign)
    reuse its workers and their cached simulators.
    """

    kind = "local"

    def __init__(self, jobs: int = 1):
        self.jobs = check_jobs(jobs)
        self._pool = None

    @property
    def workers(self) -> int:
        return self.jobs

    def _start(self):
        if self._pool is None:
            import multiprocessing as mp  # deferred: start-up time (none with jobs == 1)
            method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
            # while the workers are forked, a Ctrl-C is held, not raised: a
            # child forked before its initializer ran only notes it (no
            # traceback from a half-started worker), and the parent acts on
            # it once its own handler is back (ignoring it instead would
            # lose a Ctrl-C that landed in this window)
            held = _HeldInterrupt()
            previous = signal.signal(signal.SIGINT, held)
            try:
                self._pool = mp.get_context(method).Pool(self.jobs, initializer=_quiet_worker)
            finally:
                signal.signal(signal.SIGINT, previous)
            if held.caught:
                signal.raise_signal(signal.SIGINT)   # as if it came now
            if method == "fork":
                for fn in _AFTER_FORK:
                    fn()
        return self._pool

    def map_unordered(self, fn, tasks):
        tasks = list(tasks)
        if not tasks:
            return
        if self.jobs == 1:
            for t in tasks:
                yield fn(t)
            return
        finished = False
        try:
            yield from self._start().imap_unordered(fn, tasks, chunksize=1)
            finished = True
        finally:
            if not finished:   # an error, Ctrl-C, or the caller stopped early
                self._terminate()

    def _terminate(self) -> None:
        """Stop the pool at once (an error, Ctrl-C, an early stop).

        ``Pool.terminate`` can deadlock: its sentinel for the result
        handler needs the result pipe's write lock, which a worker holds
        while it is blocked writing a result larger than the pipe once the
        handler has stopped reading.  It runs in a daemon thread for at
        most :data:`TERMINATE_WAIT` seconds; after that the workers are
        killed and the pool's threads are left behind (daemon threads, so
        the process can still exit)."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        stopper = threading.Thread(target=pool.terminate, daemon=True,
                                   name="qsrsim-pool-terminate")
        stopper.start()
        stopper.join(TERMINATE_WAIT)
        if not stopper.is_alive():
            pool.join()
            return
        for w in list(getattr(pool, "_pool", ())):
            if w.exitcode is None:
                w.kill()
        for w in list(getattr(pool, "_pool", ())):
            w.join(5)

    def close(self) -> None:
        pool, self._pool = self._pool, None
        if pool is not None:
            pool.close()
            pool.join()
        if self.jobs == 1:
            for fn in _IN_PROCESS_CLEANUP:
                fn()

