"""Rows, not waste (issue 21, item 6): a start that penetrates a solid is
drawn again from a stream of its own row, so n rows are n usable starts."""

import pyarrow.parquet as pq
from helpers import MINIMAL_SCENE, run_cli

#: a block of clutter in the middle of the table: the lowest starts over
#: it lie inside it
CLUTTER = """
[[clutter]]
shapes = [ { type = "box", size = [0.4, 0.3, 0.08], offset = [0.0, 0.0, 0.79] } ]
"""


def test_penetrating_starts_are_drawn_again(tmp_path):
    scene = tmp_path / "t.toml"
    scene.write_text(MINIMAL_SCENE + CLUTTER)
    tables = {}
    for jobs in (1, 2):
        out = tmp_path / f"d{jobs}.parquet"
        r = run_cli("label", scene, "-n", 300, "--seed", 3, "--jobs", jobs, "-o", out)
        assert r.returncode == 0, r.stderr
        tables[jobs] = pq.read_table(out)
        assert "penetrating starts drawn again" in r.stdout, r.stdout
    t = tables[1]
    reasons = t.column("reason").to_pylist()
    assert "penetrating" not in reasons and t.num_rows == 300
    # the same rows whatever --jobs (the redraw depends on the row, not the worker)
    cols = ["instance", "x", "y", "z", "roll", "pitch", "yaw", "label", "reason", "p1", "p3"]
    assert t.select(cols).equals(tables[2].select(cols))
    # without the clutter the same seed draws the same first states: rows that
    # did not penetrate are unchanged, the redrawn ones moved
    plain = tmp_path / "plain.toml"
    plain.write_text(MINIMAL_SCENE)
    r = run_cli("label", plain, "-n", 300, "--seed", 3, "--jobs", 1, "-o", tmp_path / "p.parquet")
    assert r.returncode == 0, r.stderr
    p = pq.read_table(tmp_path / "p.parquet")
    same = sum(a == b for a, b in zip(t.column("z").to_pylist(), p.column("z").to_pylist()))
    assert 0 < same < 300
    import json
    meta = json.loads(pq.read_schema(tmp_path / "d1.parquet").metadata[b"qsrsim"])
    assert meta["redraws"] >= 300 - same
