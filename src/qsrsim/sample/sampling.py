"""Step 2b on an executor: label a dataset, several runs, or given states.

How the work runs travels as one :class:`Sampling` record (worker
processes or an executor, the progress bar, whether to start afresh, where
the layers above log), from the pipeline down to :func:`label_dataset`.
:func:`label_dataset` opens a :class:`~qsrsim.sample.dataset_run.LabelRun`
and maps :func:`~qsrsim.sample.chunks.process_chunk` over its chunks on a
local process pool or on the given executor (:mod:`qsrsim.core.executor`);
:func:`run_chunks` does so for several runs at once, :func:`label_states`
for states outside a dataset.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from qsrsim.core.executor import Executor, LocalExecutor, check_jobs
from qsrsim.sample.chunks import ChunkTask, guided_chunks, process_chunk
from qsrsim.sample.dataset_run import LabelResult, LabelRun, check_sampling
from qsrsim.sample.limits import Limits
from qsrsim.sample.worker import scene_ref
from qsrsim.world.scene import Scene


@dataclass(frozen=True)
class Sampling:
    """How sampled releases are simulated and labelled (not what is sampled).

    Attributes
    ----------
    jobs : int
        Worker processes of the local pool used when no ``executor`` is given.
    executor : Executor, optional
        Where the chunks run instead (it stays open).
    progress : bool, optional
        Show a progress bar; None: when standard error is a terminal.
    fresh : bool
        Discard what an output (and its part folder) held and start over.
    log : callable
        ``log(line)`` for the progress lines of the steps that sample (the
        pipeline's); :func:`label_dataset` itself writes none.
    """

    jobs: int
    executor: Executor | None = None
    progress: bool | None = None
    fresh: bool = False
    log: Callable[[str], None] = print


def as_sampling(jobs: int | Sampling, executor: Executor | None = None,
                progress: bool | None = None, fresh: bool = False) -> Sampling:
    """``jobs`` when it is a :class:`Sampling` record already, else the
    record of these separate arguments (the older call form).

    Raises
    ------
    TypeError
        When a record comes with any of the separate arguments too.
    """
    if isinstance(jobs, Sampling):
        if executor is not None or progress is not None or fresh:
            raise TypeError("executor, progress and fresh belong in the Sampling record "
                            "when one is given")
        return jobs
    return Sampling(jobs, executor=executor, progress=progress, fresh=fresh)


class _NoBar:
    """The progress bar when none is shown (tqdm is not even imported)."""

    def update(self, n: int = 1) -> None:
        pass

    def close(self) -> None:
        pass


def _progress(total: int, initial: int, enabled: bool | None):
    """A tqdm bar on standard error, or one that shows nothing."""
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return _NoBar()
    from tqdm import tqdm  # deferred: start-up time (only a shown bar needs it)
    try:
        width, height = os.get_terminal_size(sys.stderr.fileno())
    except (OSError, ValueError):
        width = height = 0
    # a terminal of unknown size reports 0 x 0, which would hide tqdm's bar
    return tqdm(total=total, initial=initial, unit="inst", disable=not enabled,
                desc="simulating", smoothing=0.1, file=sys.stderr,
                ncols=width if width >= 40 else 80, nrows=height if height > 0 else 24)



def run_chunks(executor: Executor, runs: list[LabelRun], progress: bool | None = None) -> None:
    """Simulate and label the missing chunks of several runs on one executor.

    All runs' chunks are scheduled at once (scene by scene); each run keeps
    its part files up to date, so an interrupted call loses at most the
    rows of the chunks in flight.
    """
    tasks = []
    for k, run in enumerate(runs):
        if run.todo:
            tasks += run.tasks(run.scene_ref(executor.ships_files), executor.workers, k)
    total = sum(r.n for r in runs)
    bar = _progress(total, sum(r.resumed for r in runs), progress)
    try:
        for res in executor.map_unordered(process_chunk, tasks):
            runs[res.dataset].accept_table(res.table, res.redraws)
            bar.update(res.table.num_rows)
    finally:
        try:
            for run in runs:
                run.flush()     # Ctrl-C or an error: keep every finished row
        finally:
            bar.close()


def label_dataset(scene: Scene, n: int, seed: int, jobs: int | Sampling, out: Path,
                  progress: bool | None = None, description=None,
                  fresh: bool = False, keep_extra: bool = False,
                  executor: Executor | None = None, draw=None,
                  extra_meta: dict | None = None, limits: Limits | None = None) -> LabelResult:
    """Sample, simulate and label ``n`` releases of ``scene`` into ``out``.

    Resumes a run interrupted earlier (same scene, seed, vocabulary);
    extends a finished dataset when ``n`` grew.  ``fresh`` discards what
    ``out`` (and its part folder) held and starts over.  A dataset holding
    more than ``n`` instances is an error, unless ``keep_extra`` (then it is
    kept whole: the first ``n`` instances are there).  The chunks run on
    ``executor`` when given (it stays open), else on a local pool of
    ``jobs`` processes.  ``jobs`` may be a :class:`Sampling` record instead,
    which then holds ``progress``, ``fresh`` and ``executor`` too.
    ``draw`` (``(n, seed) -> (n, 12)`` SI states, row i the same for any
    n > i) replaces the sampler, e.g. to draw inside a region;
    ``extra_meta`` joins the dataset's metadata (its ``region`` key its
    identity).  ``description`` and ``limits``: see
    :class:`~qsrsim.sample.dataset_run.LabelRun`.
    """
    how = as_sampling(jobs, executor, progress, fresh)
    check_sampling(n, seed)
    if how.executor is None:
        check_jobs(how.jobs)
    run = LabelRun(scene, n, seed, out, description=description, fresh=how.fresh,
                   keep_extra=keep_extra, draw=draw, extra_meta=extra_meta, limits=limits)
    try:
        if run.todo:
            if how.executor is not None:
                run_chunks(how.executor, [run], how.progress)
            else:
                with LocalExecutor(how.jobs) as ex:
                    run_chunks(ex, [run], how.progress)
        return run.finish()
    finally:
        run.close()


def label_states(scene: Scene, description, states: np.ndarray, jobs: int | Sampling,
                 factors: np.ndarray | None = None,
                 executor: Executor | None = None) -> list[dict]:
    """Simulate and label given states (outside a dataset), in parallel.

    Row ``i`` (a dataset row, see :mod:`qsrsim.sample.dataset`) is state
    ``i`` released with the physical factors ``factors[i]`` (columns in
    :func:`~qsrsim.sample.uncertainty.factor_names` order of the scene), or
    with the scene's own physics when ``factors`` is None.  The chunks run
    on ``executor`` when given, else on a local pool of ``jobs`` processes
    (``jobs`` may be a :class:`Sampling` record holding the executor).
    """
    how = as_sampling(jobs, executor)
    states = np.asarray(states, dtype=float)
    if not len(states):
        return []

    def run(ex: Executor) -> list[dict]:
        ref = scene_ref(scene, description.model, description.label_base(),
                        ship_files=ex.ships_files)
        tasks = [ChunkTask(ref, start, states[start:start + count], 0,
                           None if factors is None else factors[start:start + count])
                 for start, count in guided_chunks(list(range(len(states))), ex.workers)]
        return [r for res in ex.map_unordered(process_chunk, tasks) for r in res.rows]

    if how.executor is not None:
        rows = run(how.executor)
    else:
        check_jobs(how.jobs)
        with LocalExecutor(how.jobs) as ex:
            rows = run(ex)
    return sorted(rows, key=lambda r: r["instance"])
