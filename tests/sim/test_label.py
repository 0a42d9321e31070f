"""Step 2 sampling and labelling: labels, determinism, resume, bad input."""

import os
import signal
import subprocess
import sys

import numpy as np
import pyarrow.parquet as pq
import pytest
from helpers import ROOT, frozen, part_rows, popen_cli, wait_until

from qsrsim.describe.example import describe
from qsrsim.sample.batch_labels import label_batch
from qsrsim.sample.chunks import ChunkTask, simulate_chunk
from qsrsim.sample.dataset import load_training, read_meta
from qsrsim.sample.limits import compute_limits
from qsrsim.sample.sampling import Sampling, label_dataset
from qsrsim.sample.worker import close_worker_scenes, scene_ref

DIE = ROOT / "scenes" / "die_table.toml"


@pytest.fixture(scope="module")
def die_description(die_scene):
    return describe(die_scene)


def test_small_run_has_both_labels(tmp_path, die_scene, die_description):
    out = tmp_path / "d.parquet"
    res = label_dataset(die_scene, 200, 7, 2, out, progress=False, description=die_description)
    assert res.n == 200 and res.desired > 0 and res.undesired > 0
    t = pq.read_table(out)
    assert t.column("instance").to_pylist() == list(range(200))
    rows = t.to_pylist()
    for r in rows:
        if r["label"] == 1:
            assert r["p1"] == "on(die,table)" and r["p3"] == "straight_along_z(die)"
        elif r["label"] == 0:
            assert (r["p1"], r["p3"]) != ("on(die,table)", "straight_along_z(die)")
    meta = read_meta(out)
    assert meta["seed"] == 7 and meta["n"] == 200 and meta["scene"] == "die_table"
    lim = meta["limits"]
    assert lim["yaw"] == pytest.approx([-0.785, 0.785])
    # the table top is 0.75 m high (0.73 + 0.02): the touchdown height of the safe default
    # and its outline, 1.0 x 0.6 m, as inward half-planes (counter-clockwise)
    assert meta["touchdown"] == {"height": 750, "gravity": 9810,
                                 "edges": [[0, 1000, -300000], [-1000, 0, -500000],
                                           [0, -1000, -300000], [1000, 0, -500000]]}
    td = load_training(out)
    X = td.X
    for k, p in enumerate(["x", "y", "z"]):
        assert np.all(X[:, k] >= lim[p][0]) and np.all(X[:, k] <= lim[p][1])


def test_a_sampling_record_labels_what_the_separate_arguments_label(tmp_path, die_scene,
                                                                    die_description):
    """One Sampling record in place of jobs, progress, fresh and executor:
    the same rows; given limits are used as they are; both forms at once
    are refused."""
    d = die_description
    apart, together = tmp_path / "apart.parquet", tmp_path / "together.parquet"
    one = label_dataset(die_scene, 60, 3, 1, apart, progress=False, description=d)
    how = Sampling(1, progress=False, fresh=True)
    two = label_dataset(die_scene, 60, 3, how, together, description=d,
                        limits=compute_limits(d))
    assert (one.desired, one.undesired, one.unusable) == (two.desired, two.undesired,
                                                           two.unusable)
    assert pq.read_table(apart).equals(pq.read_table(together))
    assert (pq.read_schema(apart).metadata[b"qsrsim_sha256"]
            == pq.read_schema(together).metadata[b"qsrsim_sha256"])
    with pytest.raises(TypeError, match="Sampling record"):
        label_dataset(die_scene, 60, 3, how, together, progress=False, description=d)


def test_die_beyond_the_edge_is_undesired_and_centre_desired(die_scene, die_description):
    d = die_description
    base = d.label_base()
    ref = scene_ref(die_scene, d.model, base)
    try:
        beyond = [0.6, 0.0, 0.80] + [0.0] * 9      # 10 cm past the table's edge
        centre = [0.1, -0.1, 0.80] + [0.0] * 9
        res = simulate_chunk(ChunkTask(ref, 0, np.array([beyond, centre])))
    finally:
        close_worker_scenes()
    labels = label_batch(die_scene, base, res)
    assert labels[0]["label"] == 0 and labels[0]["p1"] == "fallen_off(die,table)"
    assert labels[1]["label"] == 1 and labels[1]["p1"] == "on(die,table)"


def _run(*args, **kw):
    return subprocess.run([sys.executable, "-m", "qsrsim", *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT, **kw)


def test_same_seed_same_rows_whatever_jobs(tmp_path):
    a, b = tmp_path / "a.parquet", tmp_path / "b.parquet"
    ra = _run("label", DIE, "-n", 300, "--seed", 3, "--jobs", 1, "-o", a)
    rb = _run("label", DIE, "-n", 300, "--seed", 3, "--jobs", 2, "-o", b)
    assert ra.returncode == 0 and rb.returncode == 0, ra.stderr + rb.stderr
    ta, tb = pq.read_table(a), pq.read_table(b)
    assert ta.num_rows == 300
    assert ta.equals(tb)


def test_resume_after_kill(tmp_path):
    out = tmp_path / "r.parquet"
    parts = tmp_path / "r.parquet.parts"
    args = ["label", DIE, "-n", 1500, "--seed", 5, "--jobs", 2, "-o", out]
    p = popen_cli(*args)
    wait_until(lambda: any(parts.glob("part-*.parquet")), p, "a first part file")
    with frozen(p):            # killed while shown to be unfinished (issue 24)
        assert not out.exists(), "the run finished before it could be killed"
        finished = part_rows(parts)
        assert 0 < finished < 1500
        os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    assert part_rows(parts) == finished
    r = _run(*args)
    assert r.returncode == 0, r.stderr
    assert f"({finished} resumed)" in r.stdout
    t = pq.read_table(out)
    assert t.column("instance").to_pylist() == list(range(1500))  # complete, no duplicates
    assert not parts.exists()
    fresh = tmp_path / "fresh.parquet"
    assert _run("label", DIE, "-n", 1500, "--seed", 5, "--jobs", 2, "-o", fresh).returncode == 0
    assert pq.read_table(fresh).equals(t)


@pytest.mark.parametrize("args,words", [
    (["-n", "0"], "-n 0"),
    (["-n", "-5"], "-n -5"),
    (["--jobs", "0"], "--jobs 0"),
])
def test_bad_numbers(tmp_path, args, words):
    r = _run("label", DIE, *args, "-o", tmp_path / "x.parquet")
    assert r.returncode == 2 and words in r.stderr and "Traceback" not in r.stderr


def test_unwritable_output_and_bad_scene(tmp_path):
    (tmp_path / "file").write_text("keep me")
    r = _run("label", DIE, "-n", "10", "-o", tmp_path / "file" / "x.parquet")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert (tmp_path / "file").read_text() == "keep me"
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n[object1]\nname='die'\n")
    r = _run("label", bad, "-n", "10", "-o", tmp_path / "y.parquet")
    assert r.returncode == 2 and str(bad) in r.stderr and "Traceback" not in r.stderr


def test_resume_onto_other_seed_refused(tmp_path):
    out = tmp_path / "d.parquet"
    assert _run("label", DIE, "-n", 50, "--seed", 1, "-o", out).returncode == 0
    before = out.read_bytes()
    r = _run("label", DIE, "-n", 50, "--seed", 2, "-o", out)
    assert r.returncode == 2 and "seed 1" in r.stderr and "Traceback" not in r.stderr
    assert out.read_bytes() == before
    other = tmp_path / "other.toml"
    text = "\n".join(l for l in DIE.read_text().splitlines()
                     if not l.startswith(("operator", "problem")))
    other.write_text(text.replace("z = 0.80", "z = 0.81"))
    r = _run("label", other, "-n", 50, "--seed", 1, "-o", out)
    assert r.returncode == 2 and "another scene" in r.stderr
    assert out.read_bytes() == before
    r = _run("label", DIE, "-n", 30, "--seed", 2, "--fresh", "-o", out)  # start over on purpose
    assert r.returncode == 0 and "(0 resumed)" in r.stdout
    assert read_meta(out)["seed"] == 2 and pq.read_table(out).num_rows == 30


def test_extending_a_finished_dataset(tmp_path):
    out = tmp_path / "d.parquet"
    assert _run("label", DIE, "-n", 40, "--seed", 1, "-o", out).returncode == 0
    first = pq.read_table(out)
    r = _run("label", DIE, "-n", 60, "--seed", 1, "-o", out)
    assert r.returncode == 0 and "(40 resumed)" in r.stdout
    t = pq.read_table(out)
    assert t.num_rows == 60 and t.slice(0, 40).equals(first)
    before = out.read_bytes()
    r = _run("label", DIE, "-n", 20, "--seed", 1, "-o", out)   # never shrinks a dataset
    assert r.returncode == 2 and "more than -n 20" in r.stderr and "Traceback" not in r.stderr
    assert out.read_bytes() == before


def _blocked(tmp_path, size, name):
    """The die scene with a block of clutter of ``size`` (m) on the table's middle."""
    text = "\n".join(l for l in DIE.read_text().splitlines()
                     if not l.startswith(("operator", "problem")))
    text += f"""
[[clutter]]
name = "block"
shapes = [ {{ type = "box", size = {list(size)}, offset = [0.0, 0.0, 0.9] }} ]
"""
    scene_file = tmp_path / f"{name}.toml"
    scene_file.write_text(text)
    return scene_file


def test_unusable_instances_kept_with_reason_not_labelled(tmp_path):
    # a 30 cm block over the whole table: every start 1-10 cm above the top,
    # and every redraw of it, lies inside the block
    out = tmp_path / "b.parquet"
    r = _run("label", _blocked(tmp_path, (1.2, 0.8, 0.3), "covered"), "-n", 20, "--seed", 2,
             "-o", out)
    assert r.returncode == 0, r.stderr
    rows = pq.read_table(out).to_pylist()
    assert rows and all(row["reason"] == "penetrating" for row in rows)
    assert all(row["label"] is None and row["p1"] is None for row in rows)
    assert len(load_training(out).y) == 0


def test_penetrating_starts_drawn_again_outside_the_block(tmp_path):
    # a 30 cm block on the table: releases 1-10 cm above the top over it start
    # inside it, and are drawn again until they do not
    out = tmp_path / "b.parquet"
    r = _run("label", _blocked(tmp_path, (0.4, 0.3, 0.3), "blocked"), "-n", 200, "--seed", 2,
             "-o", out)
    assert r.returncode == 0, r.stderr
    assert "penetrating starts drawn again" in r.stdout
    rows = pq.read_table(out).to_pylist()
    assert all(row["reason"] == "" for row in rows)
    for row in rows:  # no start lies inside the block's footprint now
        assert abs(row["x"]) > 0.2 - 0.03 or abs(row["y"]) > 0.15 - 0.03
    assert all(row["label"] in (0, 1) for row in rows)


def test_progress_bar_on_a_terminal_only(tmp_path):
    import pty
    quiet = _run("label", DIE, "-n", 60, "-o", tmp_path / "q.parquet")
    assert quiet.returncode == 0 and quiet.stderr == ""          # not a tty: no bar
    master, slave = pty.openpty()
    p = subprocess.Popen([sys.executable, "-m", "qsrsim", "label", str(DIE), "-n", "60",
                          "-o", str(tmp_path / "t.parquet")], cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=slave)
    os.close(slave)
    p.wait(timeout=120)
    seen = b""
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:
            break
        if not chunk:
            break
        seen += chunk
    os.close(master)
    text = seen.decode(errors="replace")
    assert p.returncode == 0
    assert "60/60" in text and "inst/s" in text   # count, rate (and ETA) of tqdm
