"""A scene without ``[uncertainty]`` labels exactly the rows it did before
domain randomisation existed.

The digest below is that of die_table, n = 40, seed 7, every column of
every row, serialised as sorted-key JSON (floats as Python's repr, so
bit-exact).  It was first computed on main (b356304) before the uncertainty
code was written (43ac44d6...).  Issue 11 then changed the rows on purpose
(starts inside S_init's velocity bands and the support's outline, the
``start_match`` column), so the digest was computed again with issue 11's
code alone (branch ``real`` at 46171f7, no uncertainty code in it): the
integrated code gives exactly those rows.
"""

import hashlib
import json

import pyarrow.parquet as pq
import pytest
from helpers import SCENES

from qsrsim.sample.sampling import label_dataset
from qsrsim.world.scene import load_scene

DIE_ROWS_N40_SEED7 = "a2590887849e6a7668726fb6a2ab47f2cf29c5ff287f13f9b89fcba8305e6511"
COLUMNS = ['instance', 'x', 'y', 'z', 'roll', 'pitch', 'yaw', 'vx', 'vy', 'vz', 'wx', 'wy',
           'wz', 'label', 'reason', 'steps', 'settled', 'p1', 'p2', 'p3', 'p4', 'p5', 'start_match']


def _digest(rows: list[dict]) -> str:
    text = json.dumps(rows, sort_keys=True, separators=(",", ":"), default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


@pytest.mark.parametrize("jobs", [1, 2])
def test_scene_without_uncertainty_gives_todays_rows(tmp_path, jobs):
    scene = load_scene(SCENES / "die_table.toml")
    out = tmp_path / "die.parquet"
    label_dataset(scene, 40, 7, jobs, out, progress=False)
    table = pq.read_table(out)
    assert table.column_names == COLUMNS          # no factor columns
    assert _digest(table.to_pylist()) == DIE_ROWS_N40_SEED7
