"""content_hash reads Arrow buffers with numpy; its digest must equal the
definition it was written with (values through Python), so datasets
written before still verify."""
import hashlib

import numpy as np
import pyarrow as pa
from hypothesis import given, settings
from hypothesis import strategies as st

from qsrsim.sample.dataset import content_hash


def reference_hash(table: pa.Table) -> str:
    """The definition: null mask, then strings joined by \\x1f or fixed-width values."""
    h = hashlib.sha256()
    for name, col in zip(table.column_names, table.columns):
        h.update(name.encode() + b"\0" + str(col.type).encode() + b"\0")
        h.update(np.asarray(col.is_null().to_numpy(zero_copy_only=False), dtype=bool).tobytes())
        if pa.types.is_string(col.type) or pa.types.is_large_string(col.type):
            h.update("\x1f".join(v or "" for v in col.to_pylist()).encode())
        else:
            filled = col.fill_null(False if pa.types.is_boolean(col.type) else 0)
            h.update(np.ascontiguousarray(filled.to_numpy()).tobytes())
    return h.hexdigest()


TYPES = {"i64": (pa.int64(), st.integers(-2**63, 2**63 - 1)),
         "i8": (pa.int8(), st.integers(-128, 127)),
         "i32": (pa.int32(), st.integers(-2**31, 2**31 - 1)),
         "f64": (pa.float64(), st.floats(allow_nan=False)),
         "b": (pa.bool_(), st.booleans()),
         "s": (pa.string(), st.text(max_size=6)),
         "ls": (pa.large_string(), st.text(max_size=4))}


@st.composite
def tables(draw):
    n = draw(st.integers(0, 40))
    cols = {}
    for name, (typ, values) in TYPES.items():
        cols[name] = pa.array(draw(st.lists(st.one_of(st.none(), values), min_size=n,
                                            max_size=n)), type=typ)
    table = pa.table(cols)
    if n and draw(st.booleans()):         # several chunks, and an offset slice
        cut = draw(st.integers(0, n))
        table = pa.concat_tables([table.slice(0, cut), table.slice(cut)])
        start = draw(st.integers(0, n))
        table = table.slice(start, draw(st.integers(0, n - start)))
    return table


@settings(max_examples=150, deadline=None)
@given(tables())
def test_content_hash_equals_its_definition(table):
    assert content_hash(table) == reference_hash(table)


def test_a_changed_value_changes_the_hash():
    t = pa.table({"p1": pa.array(["on(a,b)", None, "off"]), "x": pa.array([1.0, 2.0, None])})
    base = content_hash(t)
    assert content_hash(t.set_column(0, "p1", pa.array(["on(a,b)", "", "off"]))) != base
    assert content_hash(t.set_column(1, "x", pa.array([1.0, 2.0, 0.0]))) != base
    assert content_hash(t.slice(0, 2)) != base
