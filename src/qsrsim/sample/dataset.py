"""Datasets of labelled releases (Parquet) and their metadata.

One row per sampled instance: ``instance`` (int), the twelve parameters in
SI units (columns named as :data:`qsrsim.PARAMETERS`), ``label`` (1 desired,
0 undesired, null when the simulation went wrong), ``reason`` (empty, or
why the instance is unusable: ``penetrating`` at the start, ``nan``,
``escaped``), ``steps`` (physics steps simulated), ``settled`` (came to
rest within the time budget), and the final-state predicates ``p1`` ..
``p5`` as ASP text, and ``start_match`` (the start state holds S_init's
predicate in all five aspects, decided in ASP with the labels; null when
unusable).  The file's schema metadata key ``qsrsim`` holds a JSON
object: ``scene``, ``scene_hash``, ``vocabulary_hash``, ``seed``, ``n``,
``version``, ``action``, ``object1``, ``object2``, ``label_aspects`` and
``limits`` (parameter -> [lo, hi] in SI units).  A scene with
``[uncertainty]`` adds ``uncertainty`` (its factor ranges and noise) to the
metadata and one column per drawn factor (``mass_factor``,
``friction_factor``, ``restitution_factor``, ``support_friction_factor``):
the multiplier that instance was simulated with.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from qsrsim.core.errors import InputError
from qsrsim.core.params import ASPECTS, PARAMETERS
from qsrsim.core.util import atomic_output
from qsrsim.sample.uncertainty import factor_column
from qsrsim.world.scene import FACTORS

META_KEY = b"qsrsim"
#: columns that datasets written before them lack
OPTIONAL_COLUMNS = ("start_match",)


def table_schema(factors=()) -> pa.Schema:
    """The Arrow schema of a dataset's columns (no metadata); ``factors``
    names the drawn physical factors (columns in :data:`FACTORS` order)."""
    fields = [pa.field("instance", pa.int64())]
    fields += [pa.field(p, pa.float64()) for p in PARAMETERS]
    fields += [pa.field("label", pa.int8()), pa.field("reason", pa.string()),
               pa.field("steps", pa.int32()), pa.field("settled", pa.bool_())]
    fields += [pa.field(a, pa.string()) for a in ASPECTS]
    fields += [pa.field("start_match", pa.bool_())]
    # a scene with [uncertainty]: each instance's drawn physical factors
    fields += [pa.field(factor_column(name), pa.float64()) for name in FACTORS if name in factors]
    return pa.schema(fields)


def schema(meta: dict | None = None) -> pa.Schema:
    """The Arrow schema of a dataset, with ``meta`` attached."""
    factors = ((meta or {}).get("uncertainty") or {}).get("factors", {})
    s = table_schema(tuple(factors))
    if meta is not None:
        s = s.with_metadata({META_KEY: json.dumps(meta, sort_keys=True)})
    return s


def rows_to_table(rows: list[dict], meta: dict | None = None) -> pa.Table:
    """Build a table from row dicts (keys as in :func:`schema`)."""
    sch = schema(meta)
    cols = {f.name: [r.get(f.name) for r in rows] for f in sch}
    return pa.Table.from_pydict(cols, schema=sch)


#: schema metadata key of the SHA-256 of a dataset's values
HASH_KEY = b"qsrsim_sha256"


def content_hash(table: pa.Table) -> str:
    """SHA-256 of a table's column names, null masks and values.

    Computed from the values (not the file's bytes), so it survives
    Parquet's choice of pages and compression; any changed value,
    row or column changes it.  Per column it hashes the name and type,
    the null mask (one byte per row), then the values: strings joined by
    ``\\x1f`` (a null as the empty string), other values as their
    fixed-width bytes with nulls as 0 (False).  Read from the Arrow
    buffers with numpy (see :func:`_column_bytes`); columns of other
    layouts go through Python values.
    """
    h = hashlib.sha256()
    for name, col in zip(table.column_names, table.columns):
        h.update(name.encode() + b"\0" + str(col.type).encode() + b"\0")
        arr = col.combine_chunks() if isinstance(col, pa.ChunkedArray) else col
        nulls, values = _column_bytes(arr)
        h.update(nulls)
        h.update(values)
    return h.hexdigest()


def _null_mask(arr: pa.Array) -> np.ndarray:
    n = len(arr)
    if arr.null_count == 0:
        return np.zeros(n, dtype=bool)
    bits = np.unpackbits(np.frombuffer(arr.buffers()[0], dtype=np.uint8), bitorder="little")
    return bits[arr.offset:arr.offset + n] == 0


def _column_bytes(arr: pa.Array) -> tuple[bytes, bytes]:
    """(null mask bytes, value bytes) of one column, as :func:`content_hash` hashes them."""
    n, off, t = len(arr), arr.offset, arr.type
    nulls = _null_mask(arr)
    bufs = arr.buffers()
    if pa.types.is_string(t) or pa.types.is_large_string(t):
        width = np.int64 if pa.types.is_large_string(t) else np.int32
        offsets = np.frombuffer(bufs[1], dtype=width)[off:off + n + 1].astype(np.int64) \
            if n else np.zeros(1, np.int64)
        lengths = np.diff(offsets)
        if nulls.any() and np.any(lengths[nulls] != 0):   # nulls holding bytes: rare
            return nulls.tobytes(), _slow_strings(arr)
        if n == 0:
            return b"", b""
        data = np.frombuffer(bufs[2], dtype=np.uint8) if bufs[2] is not None \
            else np.zeros(0, np.uint8)
        payload = data[offsets[0]:offsets[-1]]
        out = np.empty(len(payload) + n - 1, dtype=np.uint8)
        seps = offsets[1:-1] - offsets[0] + np.arange(n - 1)
        keep = np.ones(len(out), dtype=bool)
        keep[seps] = False
        out[keep] = payload
        out[seps] = 0x1F
        return nulls.tobytes(), out.tobytes()
    if pa.types.is_boolean(t):
        if n == 0:
            return b"", b""
        bits = np.unpackbits(np.frombuffer(bufs[1], dtype=np.uint8), bitorder="little")
        values = bits[off:off + n].astype(bool)
        values[nulls] = False
        return nulls.tobytes(), values.tobytes()
    if pa.types.is_integer(t) or pa.types.is_floating(t):
        dtype = np.dtype(t.to_pandas_dtype())
        values = np.frombuffer(bufs[1], dtype=dtype)[off:off + n].copy() if n \
            else np.zeros(0, dtype)
        values[nulls] = 0
        return nulls.tobytes(), values.tobytes()
    # any other layout: through pyarrow's own conversion
    filled = arr.fill_null(0)
    return nulls.tobytes(), np.ascontiguousarray(filled.to_numpy(zero_copy_only=False)).tobytes()


def _slow_strings(arr: pa.Array) -> bytes:
    return "\x1f".join(v or "" for v in arr.to_pylist()).encode()


def write_table(table: pa.Table, path: Path) -> None:
    """Write atomically: a temporary file renamed over ``path``.

    Every Parquet page carries a CRC checksum, and the schema metadata
    the SHA-256 of the values (:func:`content_hash`); :func:`read_verified`
    checks both.
    """
    md = dict(table.schema.metadata or {})
    md[HASH_KEY] = content_hash(table).encode()
    table = table.replace_schema_metadata(md)
    with atomic_output(path) as tmp:
        pq.write_table(table, tmp, write_page_checksum=True)


def read_verified(path: Path) -> pa.Table:
    """Read a Parquet file, verifying its page checksums and content hash.

    Raises
    ------
    InputError
        When the file is missing, is not Parquet, or was changed after
        it was written (a page checksum or the content hash differs).
    """
    path = Path(path)
    try:
        table = pq.read_table(path, page_checksum_verification=True)
    except FileNotFoundError:
        raise InputError(f"{path}: no such dataset") from None
    except (pa.ArrowException, OSError) as exc:
        raise InputError(f"{path}: corrupt or not a Parquet dataset "
                         f"({' '.join(str(exc).split())[:200]})") from None
    md = table.schema.metadata or {}
    want = md.get(HASH_KEY)
    if want is not None:
        body = table.replace_schema_metadata({k: v for k, v in md.items() if k != HASH_KEY})
        if content_hash(body) != want.decode():
            raise InputError(f"{path}: the dataset's values do not match the content hash "
                             "it was written with (the file was changed or damaged)")
    return table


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
    table = read_verified(path)
    missing = [f.name for f in schema() if f.name not in table.column_names
               and f.name not in OPTIONAL_COLUMNS]
    if missing:
        raise InputError(f"{path}: missing column(s) {', '.join(missing)}")
    for f in schema():
        col = table.column(f.name)
        if col.type != f.type:
            try:
                col = col.cast(f.type)
            except (pa.ArrowInvalid, pa.ArrowNotImplementedError, pa.ArrowTypeError):
                raise InputError(f"{path}: column {f.name!r} holds {col.type} values, "
                                 f"expected {f.type}") from None
            table = table.set_column(table.schema.get_field_index(f.name), f.name, col)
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
    bad_label = ~np.isin(label[keep], (0, 1))
    if bad_label.any():
        raise InputError(f"{path}: instance {int(ids[bad_label][0])}: label "
                         f"{label[keep][bad_label][0]:g} is not 0, 1 or null")
    _check_state_range(path, X, ids, limits)
    return TrainingData(X=X, y=label[keep].astype(int), limits=limits,
                        action=action, object1=o1, object2=o2, meta=meta, instances=ids)


def _check_state_range(path, X: np.ndarray, ids: np.ndarray, limits: np.ndarray) -> None:
    """Every state and limit must be finite and fit clingo's integers in
    integer units (x 1000): ``|v| <= INT_BOUND / 1000``."""
    from qsrsim.core.asp import INT_BOUND  # deferred: start-up time (clingo)
    bound = INT_BOUND / 1000
    bad = ~np.isfinite(X) | (np.abs(X) > bound)
    if bad.any():
        r, c = map(int, np.argwhere(bad)[0])
        raise InputError(f"{path}: instance {int(ids[r])}: {PARAMETERS[c]} = {X[r, c]:g} is not "
                         f"a finite number within [-{bound:g}, {bound:g}] (clingo's 32-bit "
                         "integers, x 1000 in mm, mrad, mm/s, mrad/s)")
    bad = ~np.isfinite(limits) | (np.abs(limits) > bound) | (limits[:, :1] > limits[:, 1:])
    if bad.any():
        r = int(np.argwhere(bad)[0][0])
        raise InputError(f"{path}: metadata limits of {PARAMETERS[r]} {limits[r].tolist()} are "
                         f"not an ordered pair of finite numbers within [-{bound:g}, {bound:g}]")
