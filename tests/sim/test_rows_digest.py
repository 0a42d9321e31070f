"""Regression guard of issue 16: the die dataset's rows do not change.

The digest was computed with the code of branch ``try-all`` before the
speed work (issue 16), from the Parquet table's values (not the file's
bytes, which carry metadata such as the writer's version).
"""
import hashlib
import subprocess
import sys

import pyarrow.parquet as pq
from helpers import ROOT

COLUMNS = ("x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz", "wx", "wy", "wz",
           "label", "reason", "steps", "settled", "p1", "p2", "p3", "p4", "p5",
           "start_match")

#: die_table, -n 300 --seed 0, computed on try-all (fd8441b)
DIE_300_SEED_0 = "ff34c49e571a4622aaceff41bf62c9e32e127c14283b1aa21caea66cef97f799"


def _value(v) -> str:
    if isinstance(v, float):
        return v.hex()             # exact: every bit of the double
    return repr(v)                 # ints, bools, strings, None


def rows_digest(table) -> str:
    """SHA-256 of the rows' values, one line per row in instance order."""
    table = table.sort_by("instance")
    cols = [table.column(c).to_pylist() for c in COLUMNS]
    h = hashlib.sha256()
    for row in zip(*cols):
        h.update(("\t".join(map(_value, row)) + "\n").encode())
    return h.hexdigest()


def test_die_rows_identical_to_before_issue_16(tmp_path):
    out = tmp_path / "d.parquet"
    r = subprocess.run([sys.executable, "-m", "qsrsim", "label",
                        str(ROOT / "scenes" / "die_table.toml"), "-n", "300",
                        "--seed", "0", "--jobs", "2", "-o", str(out)],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    table = pq.read_table(out)
    assert table.num_rows == 300
    assert rows_digest(table) == DIE_300_SEED_0
