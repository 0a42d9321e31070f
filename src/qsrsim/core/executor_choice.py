"""The executor a command asks for by name: ``--executor`` and ``--scheduler``.

:mod:`qsrsim.core.executor` defines the interface and the local pool,
:mod:`qsrsim.core.dask_executor` the Dask cluster; this module alone knows
both, so that neither of them has to know the other.
"""

from __future__ import annotations

from qsrsim.core.errors import InputError
from qsrsim.core.executor import Executor, LocalExecutor, WorkerSide

#: the names ``--executor`` accepts
EXECUTORS = ("local", "dask")


def make_executor(kind: str | None = None, jobs: int = 1,
                  scheduler: str | None = None, side: WorkerSide | None = None) -> Executor:
    """The executor named on the command line.

    Parameters
    ----------
    kind : str, optional
        "local" (a process pool of ``jobs``) or "dask" (a local Dask cluster
        of ``jobs`` workers, or the running cluster at ``scheduler``).  None
        means "dask" when a ``scheduler`` is given, else "local".
    jobs : int
        Worker processes.
    scheduler : str, optional
        Address of a running Dask scheduler.
    side : WorkerSide, optional
        What workers apart from this process need (see
        :class:`~qsrsim.core.executor.WorkerSide`).

    Returns
    -------
    Executor
        Not yet started; use it as a context manager.
    """
    if kind is None:
        kind = "dask" if scheduler is not None else "local"
    if kind not in EXECUTORS:
        raise InputError(f"--executor {kind!r}: expected one of {', '.join(EXECUTORS)}")
    if scheduler is not None and kind == "local":
        raise InputError(f"--scheduler {scheduler}: a scheduler is a Dask cluster's; "
                         "use it with --executor dask (or leave --executor out)")
    if kind == "local":
        return LocalExecutor(jobs)
    from qsrsim.core.dask_executor import DaskExecutor  # deferred: dask, optional and heavy
    return DaskExecutor(jobs=jobs, scheduler=scheduler, side=side)
