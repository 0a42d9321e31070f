"""Chunks of a labelling run, and what a worker does with one.

A :class:`ChunkTask` carries consecutive instances of one dataset and the
scene they belong to (:mod:`qsrsim.sample.worker`).  A worker simulates
them in its world of that scene (built once per scene), draws a start
again when it penetrates a solid (:func:`redraw_seed`), measures the final
states and labels the chunk in one grounding
(:mod:`qsrsim.sample.batch_labels`); :func:`process_chunk` hands the rows
back as one Arrow table.  :data:`WORKER_SIDE` is what executors whose
workers live apart (Dask) need besides these tasks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from qsrsim.core.executor import WorkerSide
from qsrsim.core.params import ASPECTS, PARAMETERS
from qsrsim.core.util import stream_seed
from qsrsim.describe import schema
from qsrsim.sample.batch_labels import Simulated, consecutive_runs, label_batch
from qsrsim.sample.dataset import table_schema
from qsrsim.sample.kept import kept_facts
from qsrsim.sample.limits import Limits
from qsrsim.sample.uncertainty import factor_column, factor_names
from qsrsim.sample.worker import (
    SceneRef,
    client_identity,
    detach_scenes,
    install_scene,
    uninstall_scene,
    worker_scene,
)
from qsrsim.world.measure import measure_table

#: redraws of one penetrating start at most (then the row stays unusable)
MAX_REDRAWS = 100
#: instances per task sent to a worker at most (simulated, then labelled
#: there in one grounding): a grounding has a fixed cost (parsing the
#: vocabulary, the scene's own facts) of about a quarter of a 250-instance one
CHUNK = 1000
#: instances per task at least (the last tasks of a stage): each task pays
#: a grounding's fixed part (some 12-14 ms on the die), so a stage of 1000
#: on 2 workers takes 8 tasks instead of 12 (25 at least), and a worker
#: waits at the end of a stage for at most one such task of the other
MIN_CHUNK = 100


@dataclass
class ChunkTask:
    """Consecutive instances of one dataset, for one worker.

    ``scene`` names (by content digest) and carries the scene the states
    belong to; ``dataset`` tells the client which dataset of a run the rows
    go to (a campaign labels several at once).  Fields added later (such
    as per-instance physics factors) must have defaults.
    """

    scene: SceneRef
    start: int
    states: np.ndarray            # (k, 12) SI, instances start .. start+k-1
    dataset: int = 0
    #: (k, f) physical factors of these instances (domain randomisation,
    #: columns in ``factor_names(scene.uncertainty)`` order), or None
    factors: np.ndarray | None = None
    #: ``(limits, seed)``: a start that penetrates a solid is drawn again
    #: (:func:`redraw_seed`) from these limits; None: it stays unusable
    redraw: tuple[Limits, int] | None = None


@dataclass
class ChunkResult:
    """The labelled rows of one :class:`ChunkTask`, as one Arrow table
    (columns of :func:`qsrsim.sample.dataset.table_schema`, instance order)."""

    dataset: int
    start: int
    table: pa.Table
    #: starts drawn again in this chunk because the first draw penetrated
    redraws: int = 0

    @property
    def rows(self) -> list[dict]:
        """The rows as dicts (column -> value)."""
        return self.table.to_pylist()


def simulate_chunk(task: ChunkTask) -> list[Simulated]:
    """Simulate a chunk in this worker's world of its scene, measure each final state."""
    w = worker_scene(task.scene)
    redrawn: dict[int, tuple] = {}
    if task.factors is None:
        rollouts = [w.sim.release(params) for params in task.states]
    else:                           # each instance in its own drawn physics
        names = factor_names(w.scene.uncertainty)
        rollouts = []
        for params, f in zip(task.states, task.factors):
            w.sim.set_physics(dict(zip(names, f.tolist())))
            rollouts.append(w.sim.release(params))
    if task.redraw is not None:
        limits, seed = task.redraw
        for k, r in enumerate(rollouts):
            if r.reason != "penetrating":
                continue
            for a in range(MAX_REDRAWS):   # a start of its own stream, never this worker's past
                params = limits.sample(1, redraw_seed(seed, task.start + k, a))[0]
                r = w.sim.release(params)
                if r.reason != "penetrating":
                    break
            rollouts[k] = r
            redrawn[k] = (params, a + 1)
    if task.factors is not None:
        w.sim.set_physics(None)
    ok = [task.start + k for k, r in enumerate(rollouts) if r.ok]
    # the final states and the starts, both compact (measured/23), one
    # measurement table each
    finals = iter(schema.measured_rows(
        measure_table(w.model, [r.final for r in rollouts if r.ok]),
        lambda j: schema.term_final(ok[j])))
    starts = iter(schema.measured_rows(
        measure_table(w.model, [r.initial for r in rollouts if r.ok]),
        lambda j: schema.term_initial(ok[j])))
    # the objects earlier releases of a plan left: described in ASP, their
    # holds handed to the labelling grounding
    kept = kept_facts(w.scene, rollouts, task.start) if w.scene.placed else {}
    return [Simulated(task.start + k, r.reason, r.steps, r.settled,
                      facts=kept.get(task.start + k) or None,
                      compact=(next(finals), next(starts)) if r.ok else None,
                      state=redrawn[k][0] if k in redrawn else None,
                      redraws=redrawn[k][1] if k in redrawn else 0)
            for k, r in enumerate(rollouts)]


def redraw_seed(seed: int, instance: int, attempt: int) -> int:
    """Seed of the ``attempt``-th redraw of ``instance``'s start: a function of
    the dataset's seed and the row alone (any worker, any executor)."""
    return stream_seed(seed, 5, instance, attempt)


def process_chunk(task: ChunkTask) -> ChunkResult:
    """Simulate a chunk and label it in one grounding: its dataset rows.

    Labelling runs in the worker, so the parent only collects rows: on two
    cores a parent grounding would take its time from the simulations.
    The rows travel as one Arrow table (columns, not dicts: cheap to build,
    to pickle and to append to a part file).
    """
    results = simulate_chunk(task)
    w = worker_scene(task.scene)
    labels = label_batch(w.scene, w.base, results)
    states = task.states
    if any(r.state is not None for r in results):
        states = np.array(states, dtype=float, copy=True)
        for r in results:
            if r.state is not None:
                states[r.instance - task.start] = r.state
    return ChunkResult(task.dataset, task.start,
                       chunk_table(states, results, labels, task.start, task.factors,
                                   factor_names(w.scene.uncertainty)),
                       redraws=sum(r.redraws for r in results))


def chunk_table(states: np.ndarray, results: list[Simulated], labels: dict[int, dict],
                start: int = 0, factors: np.ndarray | None = None, names=()) -> pa.Table:
    """Dataset rows of simulated instances, as a table of
    :func:`~qsrsim.sample.dataset.table_schema` (no metadata).

    ``states[i - start]`` is instance i's state (and ``factors[i - start]``
    its physical factors, columns ``names``).  A usable instance that the
    grounding gave no label is ``undescribed`` (never silently labelled).
    """
    ids = np.fromiter((r.instance for r in results), dtype=np.int64, count=len(results))
    rows = ids - start
    st = np.asarray(states, dtype=float).reshape(-1, len(PARAMETERS))[rows]
    reason, label_ = [], []
    preds = {a: [] for a in ASPECTS}
    match = []
    for r in results:
        got = labels.get(r.instance, {}) if not r.reason else {}
        if r.reason or "label" not in got:
            reason.append(r.reason or "undescribed")
            label_.append(None)
            match.append(None)
            for a in ASPECTS:
                preds[a].append(None)
        else:
            reason.append("")
            label_.append(got["label"])
            match.append(got.get("start_match"))
            for a in ASPECTS:
                preds[a].append(got.get(a))
    cols = {"instance": _numeric(ids, pa.int64())}
    cols.update((p, _numeric(st[:, j], pa.float64())) for j, p in enumerate(PARAMETERS))
    cols.update(label=label_, reason=reason, steps=[r.steps for r in results],
                settled=[r.settled for r in results], **preds, start_match=match)
    if factors is not None:
        f = np.asarray(factors, dtype=float)[rows]
        cols.update((factor_column(n), _numeric(f[:, k], pa.float64()))
                    for k, n in enumerate(names))
    sch = table_schema(names if factors is not None else ())
    return pa.Table.from_pydict({f.name: cols[f.name] for f in sch}, schema=sch)


def _numeric(values: np.ndarray, type_: pa.DataType) -> pa.Array:
    """A numpy column (no nulls) as an Arrow array of ``type_``, sharing a
    contiguous copy's buffer.  (``pa.array`` of an ndarray would first import
    numpy.ma, some 20 ms in every worker process.)"""
    v = np.ascontiguousarray(values, dtype=type_.to_pandas_dtype())
    return pa.Array.from_buffers(type_, len(v), [None, pa.py_buffer(v)])


def guided_chunks(indices: list[int], workers: int) -> list[tuple[int, int]]:
    """Runs of consecutive indices cut into tasks: (start, length).

    Guided sizes: each task takes half of the remaining instances' share
    per worker, between :data:`MIN_CHUNK` and :data:`CHUNK`.  Large tasks
    first (few groundings, each mostly instances), then smaller and
    smaller ones, so that the workers finish at about the same time.  Each
    task costs one grounding's fixed part (parsing the vocabulary and
    grounding its scene rules, some 12-14 ms), so the halving (11 tasks
    for 3000 instances on 2 workers; a third would give 15) and the floor of
    :data:`MIN_CHUNK` are a compromise between that cost and the workers'
    idle time at the end.  The rows do not
    depend on the cut (a release does not depend on what its world
    simulated before).
    """
    remaining = len(indices)
    per = 2 * max(1, workers)
    out = []
    for first, last in consecutive_runs(indices):
        start = first
        while start <= last:
            size = max(MIN_CHUNK, min(CHUNK, -(-remaining // per)))
            count = min(size, last + 1 - start)
            out.append((start, count))
            start += count
            remaining -= count
    return out


def preload() -> None:
    """Import what chunks need (pybullet, clingo, ...) once, at a worker's start.

    Unpickling this function on a worker imports this module, and with it
    the labelling, the datasets' columns and the limits; the simulator is
    the one thing left to import."""
    import qsrsim.world.sim  # noqa: F401  deferred: pybullet, which a Dask client need not have


#: what workers apart from the client (Dask) need besides the tasks: checked
#: to run the client's version and vocabulary, the scenes sent once to each
WORKER_SIDE = WorkerSide(identity=client_identity, preload=preload, detach=detach_scenes,
                         install=install_scene, uninstall=uninstall_scene)
