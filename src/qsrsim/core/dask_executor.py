"""The Dask implementation of :class:`qsrsim.core.executor.Executor`.

Needs the optional extra ``qsrsim[dask]`` (``distributed``).  Without a
scheduler address it starts a local cluster of ``jobs`` worker processes
(one thread each) for the executor's lifetime; with ``tcp://HOST:PORT`` it
connects to a running cluster (``dask scheduler`` + ``dask worker``) and
leaves it running.

Scenes travel with the bytes of every file they refer to
(:attr:`ships_files`), so workers need no access to the client's disk.
Each scene goes to every worker once, as a worker plugin (also given to
workers that join later, or replace a lost one); its tasks carry only the
scene's digest.  Results are gathered as they finish, in the background.
Every worker must run the client's qsrsim version and vocabulary; one that
does not is refused before any work is sent (and again by each task, for
workers that join later).  When a worker is lost, the scheduler runs its
tasks again on another one; each task's result is still yielded exactly
once.
"""

from __future__ import annotations

import logging
import warnings

from qsrsim.core.errors import InputError
from qsrsim.core.executor import Executor, WorkerSide, check_jobs

#: seconds to wait for a scheduler to answer, and for a first worker
CONNECT_TIMEOUT = 20


#: Dask settings of the local cluster, whose scheduler and nannies share the
#: client's process and the workers' cores.  Dask's defaults serve its
#: dashboard, which the local cluster does not start: a profiler thread in
#: each worker sampling the running task's stack every 10 ms, the event
#: loops' watchdog every 20 ms, memory checks every 100 ms, system metrics
#: every 500 ms.  Measured idle on 2 cores (10 s, a cluster of 2 workers):
#: the client process used 0.67-0.79 s of CPU and the workers 0.94-1.02 s
#: with the defaults, 0.13 s and 0.10-0.12 s with these (docs/decisions.md).
LOCAL_CONFIG = {"distributed.worker.profile.enabled": False,
                "distributed.admin.tick.interval": "1s",
                "distributed.worker.memory.monitor-interval": "1s",
                "distributed.admin.system-monitor.interval": "5s"}


try:           # the optional extra: without it DaskExecutor says what to install
    from distributed.diagnostics.plugin import WorkerPlugin as _WorkerPlugin
except ImportError:  # pragma: no cover - exercised only without qsrsim[dask]
    _WorkerPlugin = object


class PayloadPlugin(_WorkerPlugin):
    """A worker plugin holding one payload (e.g. a scene), handed to
    ``install(key, payload, name)`` in each worker at setup and to
    ``uninstall(key, name)`` at teardown (the callables of a
    :class:`~qsrsim.core.executor.WorkerSide`).  The scheduler keeps it for
    workers that join later."""

    def __init__(self, key: str, payload: bytes, name: str, install, uninstall):
        self.key, self.payload, self.name = key, payload, name
        self.install, self.uninstall = install, uninstall

    def setup(self, worker=None):
        self.install(self.key, self.payload, self.name)

    def teardown(self, worker=None):
        self.uninstall(self.key, self.name)


class DaskExecutor(Executor):
    """Run tasks on a Dask cluster.

    Parameters
    ----------
    jobs : int
        Worker processes of the local cluster started when no ``scheduler``
        is given (bounded like ``--jobs``).
    scheduler : str, optional
        Address of a running scheduler, ``tcp://HOST:PORT``.
    side : WorkerSide, optional
        What the workers need besides the tasks, from the side that makes
        them (the sampling side's is :data:`qsrsim.sample.chunks.WORKER_SIDE`):
        the identity every worker must share with the client, what to
        import at start-up, and the payloads to send once.  Without it,
        tasks travel whole and no worker is checked.
    """

    kind = "dask"
    ships_files = True

    def __init__(self, jobs: int = 1, scheduler: str | None = None,
                 side: WorkerSide | None = None):
        try:
            import distributed  # deferred: dask, optional and heavy
        except ImportError:
            raise InputError("--executor dask: the package 'distributed' is not installed "
                             "(pip install 'qsrsim[dask]')") from None
        self.scheduler, self.side = scheduler, side
        self.cluster = None
        self.client = None
        self._installed: dict[str, str] = {}     # scene digest -> plugin name
        try:
            if scheduler is None:
                check_jobs(jobs)
                import dask  # deferred: dask, optional and heavy
                with warnings.catch_warnings(), dask.config.set(LOCAL_CONFIG):
                    # the scheduler's HTTP server says so when 8787 is taken (it
                    # takes another port): not the user's concern; the nannies
                    # hand the settings to their worker processes
                    warnings.filterwarnings("ignore", message="Port .* is already in use")
                    self.cluster = distributed.LocalCluster(
                        n_workers=jobs, threads_per_worker=1, processes=True,
                        dashboard_address=None, silence_logs=logging.ERROR)
                self.client = distributed.Client(self.cluster)
            else:
                if not scheduler.startswith(("tcp://", "tls://", "inproc://", "ws://",
                                             "wss://", "ucx://")):
                    raise InputError(f"--scheduler {scheduler!r}: expected an address "
                                     "such as tcp://HOST:PORT")
                try:
                    self.client = distributed.Client(scheduler, timeout=CONNECT_TIMEOUT)
                except (OSError, TimeoutError, ValueError) as exc:
                    raise InputError(f"--scheduler {scheduler}: cannot connect "
                                     f"({exc.__class__.__name__}: {exc})") from None
                try:
                    self.client.wait_for_workers(1, timeout=CONNECT_TIMEOUT)
                except (TimeoutError, OSError):
                    raise InputError(f"--scheduler {scheduler}: no worker joined within "
                                     f"{CONNECT_TIMEOUT} s (start some with "
                                     f"'dask worker {scheduler}')") from None
            self.check_workers()
            if side is not None and side.preload is not None:
                self.client.run(side.preload)
        except BaseException:
            self.close()
            raise

    def check_workers(self) -> None:
        """Refuse the cluster if a worker's identity (qsrsim version and
        vocabulary) is not the client's."""
        if self.side is None:
            return
        mine = tuple(self.side.identity())
        for address, theirs in sorted(self.client.run(self.side.identity).items()):
            theirs = tuple(theirs)
            if theirs != mine:
                raise InputError(
                    f"Dask worker {address} runs qsrsim {theirs[0]} with vocabulary "
                    f"{theirs[1][:12]}, this client qsrsim {mine[0]} with vocabulary "
                    f"{mine[1][:12]}; refusing it (install the same qsrsim on every worker)")

    @property
    def workers(self) -> int:
        info = self.client.scheduler_info(n_workers=-1)["workers"]
        return max(1, sum(int(w.get("nthreads", 1)) for w in info.values()))

    def _send_scenes(self, tasks: list) -> list:
        """``tasks`` with their payloads (scenes) named by key only; each one
        not yet on the cluster is installed on every worker (a worker plugin,
        kept by the scheduler for workers that join later)."""
        side = self.side
        if side is None:
            return tasks
        payloads: dict[str, bytes] = {}
        light = [side.detach(task, payloads) for task in tasks]
        for key, payload in payloads.items():
            if key not in self._installed:
                name = f"qsrsim-scene-{key[:16]}-{self.client.id}"
                plugin = PayloadPlugin(key, payload, name, side.install, side.uninstall)
                self.client.register_plugin(plugin, name=name)
                self._installed[key] = name
        return light

    def map_unordered(self, fn, tasks):
        from distributed import as_completed  # deferred: dask, optional and heavy
        tasks = list(tasks)
        if not tasks:
            return
        futures = self.client.map(fn, self._send_scenes(tasks), pure=False)
        finished = False
        try:
            # results are fetched in the background as tasks finish, not one
            # round trip per result from this thread
            for future, result in as_completed(futures, with_results=True):
                future.release()
                yield result
            finished = True
        finally:
            if not finished:
                self.client.cancel(futures)

    def submit(self, fn, *args):
        """A Dask future of ``fn(*args)`` (``.result()`` waits for it)."""
        return self.client.submit(fn, *self._send_scenes(list(args)), pure=False)

    def describe(self) -> str:
        where = self.scheduler or "a local cluster"
        return f"dask executor on {where}, {self.workers} worker thread(s)"

    def close(self) -> None:
        client, self.client = self.client, None
        cluster, self.cluster = self.cluster, None
        installed, self._installed = self._installed, {}
        if client is not None and cluster is None:
            # a running cluster outlives us: take our scenes off its workers
            for name in installed.values():
                try:
                    client.unregister_worker_plugin(name)
                except Exception:  # noqa: BLE001 - the cluster may be gone already
                    pass
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
