"""The Dask executor on a real local cluster of two worker processes:
same rows as the local pool, a worker killed mid-run, workers refused."""

import functools
import logging
import os
import signal
import time

import pyarrow.parquet as pq
import pytest
from helpers import SCENES, frozen, popen_cli, run_cli, wait_until

import qsrsim
from qsrsim.core.errors import InputError
from qsrsim.sample.chunks import WORKER_SIDE

distributed = pytest.importorskip("distributed")

DIE = SCENES / "die_table.toml"


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, silence_logs=logging.ERROR) as c:
        yield c


def test_label_on_dask_gives_the_local_rows(tmp_path, cluster):
    local, remote = tmp_path / "local.parquet", tmp_path / "dask.parquet"
    a = run_cli("label", DIE, "-n", 300, "--seed", 3, "--jobs", 2, "-o", local)
    b = run_cli("label", DIE, "-n", 300, "--seed", 3, "--scheduler",
                cluster.scheduler_address, "-o", remote)
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    assert pq.read_table(local).equals(pq.read_table(remote))
    from qsrsim.core.dask_executor import DaskExecutor
    with DaskExecutor(scheduler=cluster.scheduler_address, side=WORKER_SIDE) as ex:
        # leaves the cluster running
        assert ex.workers == 2
        assert list(ex.map(abs, [-3, 2, -1, 7])) == [3, 2, 1, 7]
        assert ex.submit(abs, -5).result() == 5
    assert len(cluster.scheduler_info["workers"]) == 2


def test_killed_worker_chunks_redone_exactly_once(tmp_path, cluster):
    out, parts = tmp_path / "k.parquet", tmp_path / "k.parquet.parts"
    with distributed.Client(cluster) as client:
        pids = client.run(os.getpid)
        p = popen_cli("label", DIE, "-n", "1500", "--seed", "6", "--scheduler",
                      cluster.scheduler_address, "-o", out)
        wait_until(lambda: any(parts.glob("part-*.parquet")), p, "a first part file", 180)
        # the client is stopped, so it fetches no result meanwhile: the worker
        # killed is one running a chunk the client has not got (issue 24)
        with frozen(p):
            busy = sorted(w for w, keys in client.processing().items() if keys)
            assert busy and not out.exists(), "no chunk left to lose"
            os.kill(pids[busy[0]], signal.SIGKILL)     # a worker lost mid-run
    stdout, stderr = p.communicate(timeout=300)
    assert p.returncode == 0, stderr
    assert "1500 instances (0 resumed)" in stdout
    t = pq.read_table(out)
    assert t.column("instance").to_pylist() == list(range(1500))
    local = tmp_path / "local.parquet"
    assert run_cli("label", DIE, "-n", 1500, "--seed", 6, "--jobs", 2,
                   "-o", local).returncode == 0
    assert pq.read_table(local).equals(t)


def test_worker_of_another_version_is_refused(tmp_path, cluster):
    from qsrsim.core.dask_executor import DaskExecutor
    with distributed.Client(cluster) as client:
        client.wait_for_workers(2, timeout=60)
        client.run(functools.partial(setattr, qsrsim, "__version__", "0.0.0-other"))
        try:
            with pytest.raises(InputError, match="0.0.0-other.*refusing"):
                DaskExecutor(scheduler=cluster.scheduler_address, side=WORKER_SIDE)
            r = run_cli("label", DIE, "-n", 20, "--scheduler", cluster.scheduler_address,
                        "-o", tmp_path / "x.parquet")
            assert r.returncode == 2 and "0.0.0-other" in r.stderr
            assert "Traceback" not in r.stderr and not (tmp_path / "x.parquet").exists()
        finally:
            client.run(functools.partial(setattr, qsrsim, "__version__", qsrsim.__version__))


def test_bad_scheduler_is_one_line(tmp_path):
    r = run_cli("label", DIE, "-n", 20, "--scheduler", "nowhere:1", "-o",
                tmp_path / "x.parquet")
    assert r.returncode == 2 and "--scheduler 'nowhere:1'" in r.stderr
    assert "Traceback" not in r.stderr


def test_scene_goes_to_each_worker_once_also_to_a_worker_joining_later(cluster):
    """Tasks carry the scene's digest only; the payload is installed on every
    worker (a worker plugin), including one that joins after the start."""
    import operator

    from qsrsim.core.dask_executor import DaskExecutor
    from qsrsim.describe.example import describe
    from qsrsim.sample.chunks import ChunkTask, process_chunk
    from qsrsim.sample.limits import compute_limits
    from qsrsim.sample.worker import scene_ref
    from qsrsim.world.scene import load_scene

    scene = load_scene(DIE)
    d = describe(scene)
    ref = scene_ref(scene, d.model, d.label_base(), ship_files=True)
    states = compute_limits(d).sample(40, 5)
    tasks = [ChunkTask(ref, k, states[k:k + 10]) for k in range(0, 40, 10)]

    def installed():
        from qsrsim.sample import worker
        return sorted(worker._INSTALLED)

    with DaskExecutor(scheduler=cluster.scheduler_address, side=WORKER_SIDE) as ex:
        # what a worker receives: the reference without its payload
        assert list(ex.map(operator.attrgetter("scene.payload"), tasks)) == [b""] * 4
        assert all(v == [ref.digest] for v in ex.client.run(installed).values())
        rows = [r for res in ex.map(process_chunk, tasks) for r in res.rows]
        assert [r["instance"] for r in rows] == list(range(40))
        cluster.scale(3)
        try:
            ex.client.wait_for_workers(3, timeout=120)
            assert all(v == [ref.digest] for v in ex.client.run(installed).values())
            assert len(ex.client.run(installed)) == 3
        finally:
            cluster.scale(2)
            ex.client.wait_for_workers(2, timeout=60)
    # closed: a running cluster keeps none of this client's scenes
    with distributed.Client(cluster) as client:
        deadline = time.time() + 30
        while time.time() < deadline and any(client.run(installed).values()):
            time.sleep(0.2)
        assert not any(client.run(installed).values())


def test_detach_scenes_and_install_by_hand(tmp_path):
    """Hand-worked: a task in a tuple loses its scene's payload, which comes
    back from what the process installed; without it, a clear error."""
    from qsrsim.sample import worker
    from qsrsim.sample.chunks import ChunkTask
    from qsrsim.sample.worker import (
        SceneRef,
        detach_scenes,
        install_scene,
        uninstall_scene,
        worker_scene,
    )

    ref = SceneRef("ab" * 32, b"payload-bytes")
    task = ChunkTask(ref, 7, __import__("numpy").zeros((1, 12)))
    found: dict = {}
    light = detach_scenes((3, task), found)
    assert found == {ref.digest: b"payload-bytes"}
    assert light[0] == 3 and light[1].scene == SceneRef(ref.digest, b"")
    assert light[1].start == 7 and task.scene is ref          # the original is untouched
    assert detach_scenes(light, {}) == light                  # nothing left to detach
    with pytest.raises(RuntimeError, match="was not installed"):
        worker_scene(light[1].scene)
    install_scene(ref.digest, b"x", "a")
    install_scene(ref.digest, b"x", "b")
    uninstall_scene(ref.digest, "a")
    assert worker._INSTALLED[ref.digest] == b"x"              # still held by "b"
    uninstall_scene(ref.digest, "b")
    assert ref.digest not in worker._INSTALLED
