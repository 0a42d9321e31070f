"""The executor interface: local pool, scenes shipped to workers by content,
several scenes on one pool, the --jobs bound, Ctrl-C leaving nothing behind."""

import os
import shutil
import signal
import subprocess
import time

import numpy as np
import pyarrow.parquet as pq
import pytest
from helpers import (
    SCENES,
    frozen,
    group_members,
    ignores_sigint,
    part_rows,
    popen_cli,
    run_cli,
    wait_until,
)

import qsrsim
from qsrsim.core.errors import InputError
from qsrsim.core.executor import LocalExecutor, check_jobs, max_jobs
from qsrsim.core.executor_choice import make_executor
from qsrsim.describe.example import describe
from qsrsim.sample.chunks import ChunkTask, process_chunk
from qsrsim.sample.dataset_run import LabelRun
from qsrsim.sample.sampling import label_dataset, run_chunks
from qsrsim.sample.worker import (
    WorkerMismatch,
    close_worker_scenes,
    scene_files,
    scene_ref,
    worker_scene,
)
from qsrsim.world.scene import load_scene

DIE = SCENES / "die_table.toml"


def _square(x):
    return x * x


def _pid(_):
    time.sleep(0.05)
    return os.getpid()


def test_local_map_keeps_order_and_runs_in_workers():
    with LocalExecutor(2) as ex:
        assert list(ex.map(_square, range(30))) == [x * x for x in range(30)]
        assert sorted(ex.map_unordered(_square, range(30))) == sorted(x * x for x in range(30))
        pids = set(ex.map_unordered(_pid, range(8)))
        assert os.getpid() not in pids and 1 <= len(pids) <= 2
        assert ex.submit(_square, 7).result() == 49
    with LocalExecutor(1) as ex:           # one job: the calling process itself
        assert set(ex.map_unordered(_pid, range(3))) == {os.getpid()}


def test_jobs_bound_is_stated_and_enforced(tmp_path):
    bound = max_jobs()
    assert 1 <= bound <= 4 * (os.cpu_count() or 1)
    assert check_jobs(bound) == bound
    with pytest.raises(InputError, match=f"at most {bound}"):
        check_jobs(bound + 1)
    with pytest.raises(InputError, match="--scheduler"):
        make_executor("local", 1, "tcp://127.0.0.1:1")
    out = tmp_path / "x.parquet"
    r = run_cli("label", DIE, "-n", 20, "--jobs", 1000, "-o", out)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "--jobs 1000" in r.stderr and "at most" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not out.exists()
    helptext = run_cli("label", "--help").stdout
    assert "at most 4 per core" in " ".join(helptext.split())


def _mesh_scene(folder):
    """The die scene with a mesh die in meshes/ and an .lp file of its own."""
    import trimesh
    (folder / "meshes").mkdir(parents=True)
    trimesh.creation.box(extents=[0.04, 0.04, 0.04]).export(folder / "meshes" / "die.obj")
    (folder / "mine.lp").write_text("% a user's own rules\nmine(ok).\n")
    text = DIE.read_text()
    text = "\n".join(line for line in text.splitlines()
                     if not line.startswith(("operator", "problem")))
    text = text.replace('shapes = [ { type = "box", size = [0.04, 0.04, 0.04] } ]',
                        'shapes = [ { type = "mesh", file = "meshes/die.obj" } ]')
    text = text.replace('action = "release"', 'action = "release"\nlogic = ["mine.lp"]')
    path = folder / "mesh_die.toml"
    path.write_text(text)
    return path


def test_shipped_scene_needs_none_of_the_clients_files(tmp_path):
    src = tmp_path / "client"
    path = _mesh_scene(src)
    scene = load_scene(path)
    d = describe(scene)
    states = np.array([[0.1, -0.1, 0.80] + [0.0] * 9, [0.6, 0.0, 0.80] + [0.0] * 9])
    files = {p.name for p in scene_files(scene)}
    assert {"mesh_die.toml", "die.obj", "mine.lp"} <= files
    try:
        plain = process_chunk(ChunkTask(scene_ref(scene, d.model, d.label_base()), 0, states))
    finally:
        close_worker_scenes()
    ref = scene_ref(scene, d.model, d.label_base(), ship_files=True)
    originals = {p.name: p.read_bytes() for p in scene_files(scene)}
    shutil.move(src, tmp_path / "gone")    # the worker cannot read the client's files
    try:
        w = worker_scene(ref)
        mesh = w.scene.object1.shapes[0].file
        assert not str(mesh).startswith(str(tmp_path)) and mesh.read_bytes() == originals["die.obj"]
        assert w.scene.logic[0].read_bytes() == originals["mine.lp"]
        assert worker_scene(ref) is w          # built once per digest
        shipped = process_chunk(ChunkTask(ref, 0, states))
    finally:
        close_worker_scenes()
    assert not os.path.exists(w.folder)        # closing removes the shipped files
    assert shipped.rows == plain.rows
    assert [r["label"] for r in shipped.rows] == [1, 0]


def test_worker_of_another_version_refuses(monkeypatch, die_scene):
    d = describe(die_scene)
    ref = scene_ref(die_scene, d.model, d.label_base())
    monkeypatch.setattr(qsrsim, "__version__", "0.0.0-other")
    with pytest.raises(WorkerMismatch, match="0.0.0-other"):
        worker_scene(ref)


def test_two_scenes_share_one_pool_same_rows(tmp_path):
    scenes = [load_scene(DIE), load_scene(SCENES / "carton_table.toml")]
    descriptions = [describe(s) for s in scenes]
    alone = [label_dataset(s, 120, 4, 1, tmp_path / f"alone-{s.name}.parquet", progress=False,
                           description=d) for s, d in zip(scenes, descriptions)]
    runs = [LabelRun(s, 120, 4, tmp_path / f"shared-{s.name}.parquet", description=d)
            for s, d in zip(scenes, descriptions)]
    with LocalExecutor(2) as ex:
        run_chunks(ex, runs, progress=False)
    shared = [r.finish() for r in runs]
    for a, b in zip(alone, shared):
        assert pq.read_table(a.path).equals(pq.read_table(b.path))
        assert b.n == 120 and b.desired + b.undesired + b.unusable == 120


#: instances of the interrupted run: its first part file comes after 1000 of
#: them (its first chunk), and the other 19000 take many seconds however fast
#: the machine (some 20 s at 1000 instances/s, 75 s at the 255 measured on
#: this 2-core machine under load)
CTRL_C_N = 20000


def stacks_of_hung_group(p) -> str:
    """Abort every process of ``p``'s group (started with PYTHONFAULTHANDLER,
    so each prints its threads' stacks first) and return what they wrote."""
    members = group_members(p.pid)
    for pid in members:
        try:
            os.kill(pid, signal.SIGABRT)
        except ProcessLookupError:
            pass
    try:
        _, err = p.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        _, err = p.communicate()
    return f"processes {members}\n{err}"


def test_ctrl_c_stops_quietly_and_leaves_no_process(tmp_path):
    out = tmp_path / "c.parquet"
    parts = tmp_path / "c.parquet.parts"
    # PYTHONFAULTHANDLER: a SIGABRT makes each process print its threads' stacks
    p = popen_cli("label", DIE, "-n", CTRL_C_N, "--seed", "2", "--jobs", "2", "-o", out,
                  env={**os.environ, "PYTHONFAULTHANDLER": "1"})
    wait_until(lambda: any(parts.glob("part-*.parquet")), p, "a first part file")
    # the run is stopped while the signal is sent, so it lands on a run shown
    # to be still working: alive, no output, rows left to simulate (issue 24)
    with frozen(p):
        workers = [m for m in group_members(p.pid) if m != p.pid]
        assert workers, "no worker processes seen"
        assert p.poll() is None and not out.exists() and part_rows(parts) < CTRL_C_N
        assert not ignores_sigint(p.pid), "the run would not see the signal"
        os.killpg(p.pid, signal.SIGINT)        # what Ctrl-C in a terminal does
    # generous waits: one whole-suite run on a 2-core machine loaded by two
    # other suites and a benchmark failed here (its output was not kept, and
    # a process of the run was still alive after it); 60 s for the exit and
    # 5 s for the group to empty were the likeliest culprits
    try:
        _, err = p.communicate(timeout=180)
    except subprocess.TimeoutExpired:
        pytest.fail("no exit within 180 s of Ctrl-C; the stacks of its processes:\n"
                    + stacks_of_hung_group(p))
    assert p.returncode == 130, err
    assert err.strip().splitlines() == ["qsrsim label: interrupted"], err
    deadline = time.monotonic() + 60
    while group_members(p.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert group_members(p.pid) == []
    assert not out.exists()
    assert 1000 <= part_rows(parts) < CTRL_C_N     # finished rows were kept for the rerun


def test_ctrl_c_while_the_workers_start_is_not_lost(monkeypatch):
    """A Ctrl-C that lands while the pool forks its workers stops the map and
    the workers (issue 24: it was ignored there, and the run went on)."""
    import multiprocessing.context as mpc
    real, started = mpc.BaseContext.Pool, []

    def pool_then_ctrl_c(self, *args, **kwargs):
        pool = real(self, *args, **kwargs)
        started.extend(w.pid for w in pool._pool)
        os.kill(os.getpid(), signal.SIGINT)    # before the parent's handler is back
        return pool

    monkeypatch.setattr(mpc.BaseContext, "Pool", pool_then_ctrl_c)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with LocalExecutor(2) as ex:
            with pytest.raises(KeyboardInterrupt):
                list(ex.map_unordered(_square, range(4)))
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, previous)
    assert len(started) == 2 and not any(os.path.exists(f"/proc/{w}") for w in started)
