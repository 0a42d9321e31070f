"""A scene without ``[uncertainty]`` labels exactly the rows it did before
domain randomisation existed.

The digest below was computed on main (b356304) before the uncertainty
code was written: die_table, n = 40, seed 7, every column of every row,
serialised as sorted-key JSON (floats as Python's repr, so bit-exact).
"""

import hashlib
import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from qsrsim.sample.label import label_dataset
from qsrsim.world.scene import load_scene

SCENES = Path(__file__).resolve().parents[1] / "scenes"

DIE_ROWS_N40_SEED7 = "43ac44d6a6863242e0f30e447396d036d65b058a5aa0c2ea5c07bbde89255089"
COLUMNS = ['instance', 'x', 'y', 'z', 'roll', 'pitch', 'yaw', 'vx', 'vy', 'vz', 'wx', 'wy',
           'wz', 'label', 'reason', 'steps', 'settled', 'p1', 'p2', 'p3', 'p4', 'p5']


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
