"""Step 2b: one dataset being labelled, and what it keeps on disk.

A :class:`LabelRun` is one dataset being labelled: it draws every state up
front (the scene's sampler, or a given draw such as one inside a region),
resumes what an interrupted run finished (its identity in the dataset's
metadata must be this run's, :mod:`qsrsim.sample.resume`), cuts the rest
into chunks (:mod:`qsrsim.sample.chunks`) and appends the rows of each
finished chunk to the dataset's part folder; when all are in, it merges
them into the dataset.  An interrupted run keeps every finished batch; the same command
resumes it.  Same seed, same rows, whatever the executor and the number of
workers.  :mod:`qsrsim.sample.sampling` runs the chunks on an executor.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa

from qsrsim.core.errors import InputError
from qsrsim.core.util import output_lock, refuse_overwriting_inputs, write_text_atomic
from qsrsim.describe.example import describe
from qsrsim.sample.chunks import ChunkTask, guided_chunks
from qsrsim.sample.dataset import read_meta, read_verified, rows_to_table, write_table
from qsrsim.sample.dataset import schema as dataset_schema
from qsrsim.sample.limits import Limits, compute_limits
from qsrsim.sample.resume import (
    manifest_identity,
    parts_dir,
    read_parts,
    run_meta,
    same_run,
)
from qsrsim.sample.uncertainty import draw_factors, factor_names
from qsrsim.sample.worker import SceneRef, scene_ref
from qsrsim.world.scene import Scene

#: instances per clingo grounding and per part file
BATCH = 500
#: the most instances one dataset may hold (-n): the sampled states alone
#: take 96 bytes each, and 1e6 instances are about 8 minutes on 2 cores
MAX_INSTANCES = 1_000_000
#: seeds are numpy SeedSequence entropy: non-negative, at most 64 bits
MAX_SEED = 2**64 - 1


@dataclass
class LabelResult:
    """What a finished run reports: where the dataset is, its row counts by
    outcome, how many rows an earlier run had finished, the time taken and
    the limits the states were drawn in."""

    path: Path
    n: int
    desired: int
    undesired: int
    unusable: int
    resumed: int
    seconds: float
    limits: Limits
    #: share of usable rows whose start matches S_init (None: no such column)
    start_match: float | None = None
    #: starts drawn again because their first draw penetrated a solid
    redraws: int = 0


def _check_output(out: Path) -> None:
    """InputError for an output that is a folder or lies in one that cannot
    be created or written."""
    if out.is_dir():
        raise InputError(f"-o {out}: is a directory")
    parent = out.parent if str(out.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"-o {out}: cannot create its folder ({exc.strerror})") from None
    if not os.access(parent, os.W_OK):
        raise InputError(f"-o {out}: folder {parent} is not writable")


def _redraws_of(table: pa.Table) -> int:
    """The redraw count a dataset or part file records in its metadata."""
    md = table.schema.metadata or {}
    try:
        return int(json.loads(md.get(b"qsrsim", b"{}")).get("redraws", 0))
    except (ValueError, TypeError):
        return 0


class LabelRun:
    """One dataset being labelled: what it holds, what is left, where rows go.

    Opening a run checks the output, resumes what an interrupted run of
    the same scene, seed and vocabulary finished (refusing any other run's
    data), and draws every state up front.  :meth:`tasks` cuts the missing
    instances into chunks, :meth:`accept` takes the rows of each finished
    chunk (any order; part files every :data:`BATCH` rows), :meth:`finish`
    merges everything into ``out``.
    :func:`qsrsim.sample.sampling.label_dataset` runs one; a campaign runs
    several on one executor.

    ``description`` is the scene's (described here when None), ``limits``
    those of the description (:func:`~qsrsim.sample.limits.compute_limits`
    of it when None).
    """

    def __init__(self, scene: Scene, n: int, seed: int, out: Path, description=None,
                 fresh: bool = False, keep_extra: bool = False, draw=None,
                 extra_meta: dict | None = None, limits: Limits | None = None):
        check_sampling(n, seed)
        self.t0 = time.perf_counter()
        self.scene, self.seed = scene, seed
        self.out = out = Path(out)
        _check_output(out)
        refuse_overwriting_inputs([("-o", out), ("-o", parts_dir(out))],
                                  getattr(scene, "input_files", ()))   # stand-ins have none
        # ``out`` is locked from here until finish() or close(): a second run on
        # the same output stops at once and touches nothing, even with fresh
        self._locks = contextlib.ExitStack()
        self._locks.enter_context(output_lock(out, "-o"))
        try:
            self._open(scene, n, seed, description, fresh, keep_extra, draw, extra_meta,
                       limits)
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        """Release the output's lock (finish() does so too)."""
        self._locks.close()

    def _open(self, scene, n, seed, description, fresh, keep_extra, draw, extra_meta,
              limits) -> None:
        out = self.out
        self.description = d = description or describe(scene)
        self.limits = compute_limits(d) if limits is None else limits
        meta = run_meta(scene, n, seed, self.limits)
        meta.update(extra_meta or {})
        self.parts = parts = parts_dir(out)
        if fresh:
            out.unlink(missing_ok=True)
            shutil.rmtree(parts, ignore_errors=True)

        done_tables: list[pa.Table] = []
        if out.exists():
            old = read_meta(out)
            same_run(old, meta, out)
            done_tables.append(read_verified(out))
        if parts.exists():
            # a part folder with no part holds nothing to mix with (a run that
            # stopped before its first batch): its manifest is replaced
            vouched = manifest_identity(parts) if any(parts.glob("part-*.parquet")) else {}
            if vouched:
                same_run(vouched, meta, parts)
            # no manifest, or a damaged one: each part's own metadata must match
            done_tables += read_parts(parts, None if vouched else meta)
        parts.mkdir(exist_ok=True)
        write_text_atomic(parts / "manifest.json", json.dumps(meta, sort_keys=True))

        done: set[int] = set()
        for t in done_tables:
            done.update(t.column("instance").to_pylist())
        if done and max(done) >= n and keep_extra:
            n = max(done) + 1
            meta["n"] = n
        elif done and max(done) >= n:
            raise InputError(f"{out}: already holds {len(done)} instances, more than -n {n}; "
                             f"nothing is cut away (use -n {len(done)} or more, another "
                             f"output, or --fresh)")
        self.states = self.limits.sample(n, seed) if draw is None else draw(n, seed)
        # over the limits a penetrating start is drawn again; inside a region
        # it is rejected (an unusable row, topped up by the caller)
        self.redraw = draw is None
        if len(self.states) < n:        # a region the sampler (almost) never reaches
            if not len(self.states):
                raise InputError(f"{out}: the sampler drew no release inside the region "
                                 f"it was asked for ({meta.get('region')})")
            n = len(self.states)
            meta["n"] = n
        self.n, self.meta = n, meta
        self.factors = (draw_factors(scene.uncertainty, seed, range(n))
                        if factor_names(scene.uncertainty) else None)
        self.todo = [i for i in range(n) if i not in done]
        self.resumed = len(done & set(range(n)))
        self._schema = dataset_schema(meta).remove_metadata()
        self._done_tables = done_tables       # verified on reading
        self.redraws = sum(_redraws_of(t) for t in done_tables)
        self._pending_redraws = 0
        self._written: list[pa.Table] = []    # the part files this run wrote
        self._pending: list[pa.Table] = []
        self._pending_rows = 0
        self._received: set[int] = set()
        self.batch = BATCH

    def scene_ref(self, ship_files: bool = False) -> SceneRef:
        """This run's scene, packed for workers."""
        d = self.description
        return scene_ref(self.scene, d.model, d.label_base(), ship_files=ship_files)

    def tasks(self, ref: SceneRef, workers: int, dataset: int = 0) -> list[ChunkTask]:
        """The missing instances as chunks: small enough that every worker
        gets several, large enough that each grounding (in the worker) is
        mostly instances."""
        f = self.factors
        redraw = (self.limits, self.seed) if self.redraw else None
        return [ChunkTask(ref, start, self.states[start:start + count], dataset,
                          None if f is None else f[start:start + count], redraw)
                for start, count in guided_chunks(self.todo, workers)]

    def accept(self, rows: list[dict]) -> None:
        """Rows (dicts) of one finished chunk; see :meth:`accept_table`."""
        self.accept_table(rows_to_table(rows, self.meta).replace_schema_metadata(None))

    def accept_table(self, table: pa.Table, redraws: int = 0) -> None:
        """The rows of one finished chunk (a table of consecutive instances,
        in order); each instance must come exactly once."""
        if not table.num_rows:
            return
        ids = table.column("instance").to_numpy()
        twice = self._received.intersection(ids.tolist())
        if twice:
            raise RuntimeError(f"instances {sorted(twice)[:5]} came back twice from the "
                               "executor")
        self._received.update(ids.tolist())
        self._pending_redraws += int(redraws)
        self._pending.append(table)
        self._pending_rows += table.num_rows
        if self._pending_rows >= self.batch:
            self.flush()

    def flush(self) -> None:
        """Write the rows not yet in a part file (also when interrupted)."""
        if self._pending:
            part = _sorted_concat(self._pending, self._schema)
            _write_part(part, self.parts, {**self.meta, "redraws": self._pending_redraws})
            self.redraws += self._pending_redraws
            self._pending_redraws = 0
            self._written.append(part)
            self._pending, self._pending_rows = [], 0

    def finish(self) -> LabelResult:
        """Merge everything finished, sorted by instance, into ``out`` (atomically),
        and release the lock."""
        try:
            return self._merge()
        finally:
            self.close()

    def _merge(self) -> LabelResult:
        self.flush()
        out, parts, meta = self.out, self.parts, self.meta
        # what was read (and verified) when the run opened, and what this run wrote
        merged = _sorted_concat(self._done_tables + self._written, self._schema)
        got = merged.column("instance").to_numpy()
        if len(got) != self.n or (len(got) and (got[0] != 0 or got[-1] != self.n - 1)):
            raise InputError(f"{out}: the finished run holds {len(got)} instances, not the "
                             f"{self.n} of -n {self.n}; nothing was replaced (the parts in "
                             f"{parts} are kept; rerun the same command to complete them)")
        meta = {**meta, "redraws": self.redraws}
        write_table(merged.replace_schema_metadata(dataset_schema(meta).metadata), out)
        shutil.rmtree(parts, ignore_errors=True)

        labels = np.asarray(merged.column("label").to_numpy(), dtype=float)  # null: nan
        matches = [m for m in merged.column("start_match").to_pylist() if m is not None]
        return LabelResult(path=out, n=len(merged), desired=int(np.sum(labels == 1)),
                           undesired=int(np.sum(labels == 0)),
                           unusable=int(np.sum(np.isnan(labels))), resumed=self.resumed,
                           seconds=time.perf_counter() - self.t0, limits=self.limits,
                           start_match=sum(matches) / len(matches) if matches else None,
                           redraws=self.redraws)


def _sorted_concat(tables: list[pa.Table], target: pa.Schema) -> pa.Table:
    """Tables of rows as one table of ``target``'s columns, sorted by instance,
    each instance once (the first table holding it wins).

    Chunks of a run hold disjoint ranges: then the tables are only put in
    order of their first instance and concatenated (no Arrow compute).
    """
    shaped = []
    for t in tables:
        if t.num_rows == 0:
            continue
        t = t.select(target.names)
        if t.schema.remove_metadata() != target:
            t = t.cast(target)
        shaped.append(t.replace_schema_metadata(None))
    if not shaped:
        return target.empty_table()
    firsts = [t.column("instance")[0].as_py() for t in shaped]
    order = sorted(range(len(shaped)), key=lambda k: firsts[k])
    merged = pa.concat_tables([shaped[k] for k in order])
    ids = merged.column("instance").to_numpy()
    if len(ids) < 2 or np.all(ids[1:] > ids[:-1]):
        return merged.combine_chunks()
    # overlapping tables (a resumed run whose parts repeat rows of its output)
    whole = pa.concat_tables(shaped)          # input order: earlier tables win
    ids = whole.column("instance").to_numpy()
    idx = np.lexsort((np.arange(len(ids)), ids))
    first = np.concatenate([[True], ids[idx][1:] != ids[idx][:-1]])
    return whole.take(pa.array(idx[first])).combine_chunks()


def check_sampling(n: int, seed: int, jobs: int | None = None) -> None:
    """InputError for an ``-n``, ``--seed`` or ``--jobs`` out of range."""
    if not 0 < n <= MAX_INSTANCES:
        raise InputError(f"-n {n}: the number of instances must be between 1 and "
                         f"{MAX_INSTANCES}")
    if not 0 <= seed <= MAX_SEED:
        raise InputError(f"--seed {seed}: must be an integer between 0 and 2**64-1")
    if jobs is not None and jobs <= 0:
        raise InputError(f"--jobs {jobs}: must be positive")


def _write_part(table: pa.Table, parts: Path, meta: dict) -> None:
    """Write ``table`` as the part file named by its first instance."""
    first = table.column("instance")[0].as_py()
    write_table(table.replace_schema_metadata(dataset_schema(meta).metadata),
                parts / f"part-{first:09d}.parquet")
