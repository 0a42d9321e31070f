"""Datasets of labelled releases (Parquet) and their metadata.

One row per sampled instance: ``instance`` (int), the twelve parameters in
SI units (columns named as :data:`qsrsim.PARAMETERS`), ``label`` (1 desired,
0 undesired, null when the simulation went wrong), ``reason`` (empty, or
why the instance is unusable: ``penetrating`` at the start, ``nan``,
``escaped``), ``steps`` (physics steps simulated), ``settled`` (came to
rest within the time budget), and the final-state predicates ``p1`` ..
``p5`` as ASP text.  The file's schema metadata key ``qsrsim`` holds a JSON
object: ``scene``, ``scene_hash``, ``vocabulary_hash``, ``seed``, ``n``,
``version``, ``action``, ``object1``, ``object2``, ``label_aspects`` and
``limits`` (parameter -> [lo, hi] in SI units).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from qsrsim.core.errors import InputError
from qsrsim.core.params import ASPECTS, PARAMETERS
from qsrsim.core.util import atomic_output

META_KEY = b"qsrsim"


def schema(meta: dict | None = None) -> pa.Schema:
    """The Arrow schema of a dataset, with ``meta`` attached."""
    fields = [pa.field("instance", pa.int64())]
    fields += [pa.field(p, pa.float64()) for p in PARAMETERS]
    fields += [pa.field("label", pa.int8()), pa.field("reason", pa.string()),
               pa.field("steps", pa.int32()), pa.field("settled", pa.bool_())]
    fields += [pa.field(a, pa.string()) for a in ASPECTS]
    s = pa.schema(fields)
    if meta is not None:
        s = s.with_metadata({META_KEY: json.dumps(meta, sort_keys=True)})
    return s


def rows_to_table(rows: list[dict], meta: dict | None = None) -> pa.Table:
    """Build a table from row dicts (keys as in :func:`schema`)."""
    sch = schema(meta)
    cols = {f.name: [r.get(f.name) for r in rows] for f in sch}
    return pa.Table.from_pydict(cols, schema=sch)


def write_table(table: pa.Table, path: Path) -> None:
    """Write atomically: a temporary file renamed over ``path``."""
    with atomic_output(path) as tmp:
        pq.write_table(table, tmp)


def read_meta(path: Path) -> dict:
    """The ``qsrsim`` metadata of a dataset file."""
    path = Path(path)
    try:
        md = pq.read_schema(path).metadata or {}
    except FileNotFoundError:
        raise InputError(f"{path}: no such dataset") from None
    except (pa.ArrowInvalid, OSError) as exc:
        raise InputError(f"{path}: not a Parquet dataset ({exc})") from None
    if META_KEY not in md:
        raise InputError(f"{path}: not a qsrsim dataset (no 'qsrsim' metadata)")
    try:
        return json.loads(md[META_KEY])
    except json.JSONDecodeError:
        raise InputError(f"{path}: corrupt 'qsrsim' metadata") from None


def read_table(path: Path) -> tuple[pa.Table, dict]:
    """Read a dataset and its metadata, checking the columns."""
    meta = read_meta(path)
    table = pq.read_table(path)
    missing = [f.name for f in schema() if f.name not in table.column_names]
    if missing:
        raise InputError(f"{path}: missing column(s) {', '.join(missing)}")
    return table, meta


@dataclass
class TrainingData:
    """The usable (labelled) rows of a dataset, ready for N-Bins.

    Attributes
    ----------
    X : (n, 12) float
        Parameters in SI units, columns in :data:`qsrsim.PARAMETERS` order.
    y : (n,) int
        Labels 0/1.
    limits : (12, 2) float
        Step-2 limits (SI) the instances were drawn from.
    """

    X: np.ndarray
    y: np.ndarray
    limits: np.ndarray
    action: str
    object1: str
    object2: str
    meta: dict = field(default_factory=dict)
    instances: np.ndarray | None = None


def load_training(path: Path) -> TrainingData:
    """Load the labelled rows of a dataset (rows with a null label dropped)."""
    table, meta = read_table(path)
    label = table.column("label").to_numpy(zero_copy_only=False)
    label = np.asarray(label, dtype=float)
    keep = ~np.isnan(label)
    X = np.column_stack([np.asarray(table.column(p).to_numpy(zero_copy_only=False),
                                    dtype=float) for p in PARAMETERS])[keep]
    try:
        lim = meta["limits"]
        limits = np.array([[float(lim[p][0]), float(lim[p][1])] for p in PARAMETERS])
        action, o1, o2 = meta["action"], meta["object1"], meta["object2"]
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise InputError(f"{path}: metadata lacks {exc}") from None
    ids = np.asarray(table.column("instance").to_numpy(zero_copy_only=False))[keep]
    return TrainingData(X=X, y=label[keep].astype(int), limits=limits,
                        action=action, object1=o1, object2=o2, meta=meta, instances=ids)
