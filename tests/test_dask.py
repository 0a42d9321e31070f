"""The Dask executor on a real local cluster of two worker processes:
same rows as the local pool, a worker killed mid-run, workers refused."""

import functools
import logging
import os
import signal
import subprocess
import sys
import time

import pyarrow.parquet as pq
import pytest
from conftest import ROOT, SCENES, run_cli

import qsrsim
from qsrsim.core.errors import InputError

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
    with DaskExecutor(scheduler=cluster.scheduler_address) as ex:   # leaves the cluster running
        assert ex.workers == 2
        assert list(ex.map(abs, [-3, 2, -1, 7])) == [3, 2, 1, 7]
        assert ex.submit(abs, -5).result() == 5
    assert len(cluster.scheduler_info["workers"]) == 2


def test_killed_worker_chunks_redone_exactly_once(tmp_path, cluster):
    out, parts = tmp_path / "k.parquet", tmp_path / "k.parquet.parts"
    with distributed.Client(cluster) as client:
        pids = client.run(os.getpid)
    cmd = [sys.executable, "-m", "qsrsim", "label", str(DIE), "-n", "1500", "--seed", "6",
           "--scheduler", cluster.scheduler_address, "-o", str(out)]
    p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    deadline = time.time() + 180
    while time.time() < deadline and not list(parts.glob("part-*.parquet")):
        time.sleep(0.05)
    assert p.poll() is None and not out.exists(), "the run finished before the kill"
    os.kill(sorted(pids.values())[0], signal.SIGKILL)     # a worker lost mid-run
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
                DaskExecutor(scheduler=cluster.scheduler_address)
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
