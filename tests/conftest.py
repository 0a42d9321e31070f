import os
import signal
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCENES = ROOT / "scenes"


def run_cli(*args, cwd=None, timeout=600, input=None):
    """Run ``python -m qsrsim ARGS``; returns the CompletedProcess."""
    env = dict(os.environ)
    env.setdefault("PYTHONUNBUFFERED", "1")
    return subprocess.run([sys.executable, "-m", "qsrsim", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd or ROOT,
                          timeout=timeout, env=env, input=input)


def popen_cli(*args, env=None):
    """Start ``python -m qsrsim ARGS`` in a session (process group) of its own,
    as a terminal starts a foreground job: its SIGINT is not ignored, even
    when this test session was started with SIGINT ignored (a background
    job of a script), which a child would inherit and keep."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return subprocess.Popen([sys.executable, "-m", "qsrsim", *map(str, args)], cwd=ROOT,
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, start_new_session=True)
    finally:
        signal.signal(signal.SIGINT, previous)


def part_rows(parts):
    """Rows in the part files of an unfinished run's ``.parts`` folder."""
    import pyarrow.parquet as pq
    return sum(pq.read_metadata(f).num_rows for f in parts.glob("part-*.parquet"))


def _stat(pid):
    """Fields of /proc/PID/stat after the command name (state first), or None."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            stat = f.read()
    except OSError:
        return None
    return stat[stat.rindex(")") + 2:].split()


def group_members(pgid):
    """Live processes (not zombies) of process group ``pgid``."""
    members = []
    for entry in os.listdir("/proc"):
        fields = _stat(entry) if entry.isdigit() else None
        if fields and int(fields[2]) == pgid and fields[0] != "Z":
            members.append(int(entry))
    return members


def ignores_sigint(pid):
    """Whether process ``pid`` ignores SIGINT (its SigIgn mask in /proc)."""
    with open(f"/proc/{pid}/status") as f:
        mask = next(int(line.split()[1], 16) for line in f if line.startswith("SigIgn:"))
    return bool(mask & (1 << (signal.SIGINT - 1)))


def wait_until(ready, proc, what, seconds=120):
    """Poll ``ready()`` until true while ``proc`` still runs; fail, naming
    ``what``, when it ends first or after ``seconds``."""
    t = time.monotonic()
    while not ready():
        assert proc.poll() is None, f"the run ended before {what}: {proc.communicate()}"
        assert time.monotonic() - t < seconds, f"no {what} after {seconds} s"
        time.sleep(0.02)


@contextmanager
def frozen(proc):
    """Stop the process group of ``proc`` (started by :func:`popen_cli`) and wait
    until every member is stopped: inside the block the run cannot move on,
    so what the test sees there (files, processes) is what a signal sent
    there meets.  Leaving the block continues them; an error kills them."""
    os.killpg(proc.pid, signal.SIGSTOP)
    try:
        t = time.monotonic()
        while any((_stat(m) or ["T"])[0] not in "TtZ" for m in group_members(proc.pid)):
            assert time.monotonic() - t < 30, "the run did not stop"
            time.sleep(0.01)
        yield
    except BaseException:
        _signal_group(proc, signal.SIGKILL)
        raise
    finally:
        _signal_group(proc, signal.SIGCONT)


def _signal_group(proc, sig):
    try:
        os.killpg(proc.pid, sig)
    except ProcessLookupError:   # every member gone (a test killed them)
        pass


@pytest.fixture
def cli():
    return run_cli


@pytest.fixture(scope="session")
def die_scene():
    from qsrsim.world.scene import load_scene
    return load_scene(SCENES / "die_table.toml")


#: the smallest valid scene file (a die over a table top), for tests to extend
MINIMAL_SCENE = """
name = "t"
[object1]
name = "die"
mass = 0.02
shapes = [ { type = "box", size = [0.04, 0.04, 0.04] } ]
[object2]
name = "table"
shapes = [ { type = "box", size = [1.0, 0.6, 0.04], offset = [0.0, 0.0, 0.73] } ]
[example]
z = 0.8
"""


@pytest.fixture(autouse=True, scope="session")
def _caches_under_tmp(tmp_path_factory):
    """Every cache the tests fill goes to folders of the session, not ~/.cache:
    CoACD's results (``QSRSIM_CACHE``) and the PDDL grammar's analysis
    (``XDG_CACHE_HOME``); child processes inherit both."""
    os.environ["QSRSIM_CACHE"] = str(tmp_path_factory.mktemp("qsrsim-cache"))
    os.environ["XDG_CACHE_HOME"] = str(tmp_path_factory.mktemp("xdg-cache"))
    yield
