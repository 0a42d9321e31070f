"""Plain helpers that tests in every folder share: the repository's paths,
the command line in a child process, process groups, the die world of the
ASP tests, a scene model of one body, a scene and a task with an input of
every kind (:func:`keyed_world`), and rerun recordings read back.

``[tool.pytest.ini_options] pythonpath`` puts tests/ on ``sys.path``, so a
test in any subfolder writes ``from helpers import run_cli``.  Fixtures and
hooks stay in conftest.py; nothing here is a fixture.
"""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from qsrsim import PARAMETERS
from qsrsim.core.params import UNIT_SCALE
from qsrsim.learn.asp_numbers import ASP_VALUE_BOUND
from qsrsim.learn.box_fit import int_limits
from qsrsim.world.measure import SceneModel
from qsrsim.world.model import Body, Example, Physics, Scene, Shape

#: the repository's root folder, and folders in it
ROOT = Path(__file__).resolve().parent.parent
SCENES = ROOT / "scenes"
TESTS = ROOT / "tests"
#: the data files of the tests (URDFs, old encodings, PDDL golden files)
DATA = TESTS / "data"
#: the golden ASP instances of tests/asp/test_vocabulary.py
GOLDEN = TESTS / "golden"


# ------------------------------------------------------- the command line
def run_cli(*args, cwd=None, timeout=600, input=None):
    """Run ``python -m qsrsim ARGS``; returns the CompletedProcess."""
    env = dict(os.environ)
    env.setdefault("PYTHONUNBUFFERED", "1")
    return subprocess.run([sys.executable, "-m", "qsrsim", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd or ROOT,
                          timeout=timeout, env=env, input=input)


def cli(*args):
    """Run ``python -m qsrsim ARGS`` in the repository, unbuffered, for at
    most 120 s; returns the CompletedProcess."""
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.run([sys.executable, "-m", "qsrsim", *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT, env=env, timeout=120)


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
    import pyarrow.parquet as pq  # deferred: only the resume tests read parts
    return sum(pq.read_metadata(f).num_rows for f in parts.glob("part-*.parquet"))


# -------------------------------------------------------- process groups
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


# ----------------------------------------------------------------- scenes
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

#: a 4 cm die of 20 g
CUBE = Body(name="die", shapes=(Shape("box", size=(0.04, 0.04, 0.04)),), mass=0.02)


def model_for(body=CUBE, table=None):
    """The measured scene model of ``body`` over ``table`` (default: a
    1.0 x 0.6 m table top at 0.75 m)."""
    table = table or Body(name="table", shapes=(Shape("box", size=(1.0, 0.6, 0.04),
                                                      offset=(0, 0, 0.73)),))
    sc = Scene(path=None, name="t", action="release", object1=body, object2=table,
               clutter=(), example=Example((0.0,) * 12), physics=Physics())
    return SceneModel.from_scene(sc)


# ------------------------------------- a scene and a task of every input kind
def box_obj(sx: float, sy: float, sz: float) -> str:
    """An OBJ box of extents sx, sy, sz about the origin, faces outwards."""
    vs = [(x * sx / 2, y * sy / 2, z * sz / 2) for x in (-1, 1) for y in (-1, 1)
          for z in (-1, 1)]
    faces = [(1, 2, 4), (1, 4, 3), (5, 8, 6), (5, 7, 8), (1, 5, 6), (1, 6, 2),
             (3, 8, 7), (3, 4, 8), (1, 3, 7), (1, 7, 5), (2, 8, 4), (2, 6, 8)]
    return ("".join(f"v {x:g} {y:g} {z:g}\n" for x, y, z in vs)
            + "".join(f"f {a} {b} {c}\n" for a, b, c in faces))


KEYED_SCENE = """name = "keyed"
logic = ["mine.lp"]

[consts]
my_tol = 3

[object1]
name = "cube"
mass = 0.05
friction = 0.6
shapes = [ { type = "urdf", file = "cube.urdf" } ]

[object2]
name = "slab"
shapes = [ { type = "mesh", file = "slab.obj", offset = [0.0, 0.0, 0.73] } ]

[example]
z = 0.8
"""
KEYED_TASK = """name = "tiny"
goal = ["on(cube,table)", "on(die,table)"]
k = 1

[[surface]]
name = "table"
shapes = [ { type = "box", size = [1.0, 0.6, 0.04], offset = [0.0, 0.0, 0.73] } ]

[[object]]
name = "cube"
target = "table"
mass = 0.05
shapes = [ { type = "urdf", file = "cube.urdf" } ]
[object.example]
x = -0.2
z = 0.8

[[object]]
name = "die"
target = "table"
mass = 0.02
shapes = [ { type = "box", size = [0.04, 0.04, 0.04] } ]
[object.example]
x = 0.2
z = 0.8
"""
KEYED_URDF = """<?xml version="1.0"?>
<robot name="cube">
  <link name="base">
    <collision>
      <origin xyz="0 0 0"/>
      <geometry><mesh filename="cube.obj"/></geometry>
    </collision>
  </link>
</robot>
"""
#: one edit of each kind of input: kind -> (file, text before, text after);
#: the scene reads all but the task file, the task the task file, the URDF
#: and the mesh under it
KEYED_EDITS = {
    "scene file": ("keyed.toml", "friction = 0.6", "friction = 0.5"),
    "task file": ("tiny.toml", "mass = 0.02", "mass = 0.03"),
    "URDF": ("cube.urdf", '<origin xyz="0 0 0"/>', '<origin xyz="0 0 0.001"/>'),
    "mesh under the URDF": ("cube.obj", "0.02", "0.0205"),
    "mesh": ("slab.obj", "0.3", "0.31"),
    "logic file": ("mine.lp", "my_tol_is(my_tol).", "my_tol_is(my_tol).  % edited"),
    "const": ("keyed.toml", "my_tol = 3", "my_tol = 4"),
}
SCENE_INPUTS = ("scene file", "URDF", "mesh under the URDF", "mesh", "logic file", "const")
TASK_INPUTS = ("task file", "URDF", "mesh under the URDF")


def keyed_world(folder: Path) -> tuple[Path, Path]:
    """Write ``keyed.toml`` (a scene) and ``tiny.toml`` (a task of two
    objects) into ``folder`` with every kind of input of
    :data:`KEYED_EDITS`: a URDF naming a mesh, a mesh, a logic file and
    a const; returns (scene, task)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "cube.obj").write_text(box_obj(0.04, 0.04, 0.04))
    (folder / "slab.obj").write_text(box_obj(1.0, 0.6, 0.04))
    (folder / "cube.urdf").write_text(KEYED_URDF)
    (folder / "mine.lp").write_text("#const my_tol = 3.\nmy_tol_is(my_tol).\n")
    (folder / "keyed.toml").write_text(KEYED_SCENE)
    (folder / "tiny.toml").write_text(KEYED_TASK)
    return folder / "keyed.toml", folder / "tiny.toml"


@contextmanager
def edited(folder: Path, kind: str):
    """The input of ``kind`` (:data:`KEYED_EDITS`) edited, then put back."""
    name, old, new = KEYED_EDITS[kind]
    path = folder / name
    before = path.read_text()
    assert old in before, (kind, name)
    path.write_text(before.replace(old, new))
    try:
        yield path
    finally:
        path.write_text(before)


# ------------------------------------------ the die world of the ASP tests
KEY = "release,die,table"

# Step-2-like limits of a 4 cm die over a 1.0 x 0.6 m table top at 0.75 m (SI).
LIMITS = {
    "x": (-0.45, 0.45), "y": (-0.25, 0.25), "z": (0.77, 0.95),
    "roll": (-math.pi / 16, math.pi / 16), "pitch": (-math.pi / 16, math.pi / 16),
    "yaw": (-math.pi / 4, math.pi / 4),
    "vx": (-0.05, 0.05), "vy": (-0.05, 0.05), "vz": (-0.05, 0.05),
    "wx": (-0.1, 0.1), "wy": (-0.1, 0.1), "wz": (-0.1, 0.1),
}
LIM = np.array([LIMITS[p] for p in PARAMETERS])
LIM_INT = int_limits(LIM * UNIT_SCALE)


def synthetic(n=1500, seed=7):
    """Releases that fail near the table edge, or high up and tilted."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(LIM[:, 0], LIM[:, 1], size=(n, 12))
    tilt = np.hypot(X[:, 3], X[:, 4])
    fail = (np.abs(X[:, 0]) > 0.40) | (np.abs(X[:, 1]) > 0.21) \
        | ((X[:, 2] > 0.88) & (tilt > 0.12))
    flip = rng.random(n) < 0.03                      # simulation noise
    y = np.where(fail ^ flip, 0, 1)
    return X, y


def uniform_mm(lim, n, seed):
    """(n, 12) int64: states drawn uniformly inside ``lim`` ((12, 2) SI),
    in the integer units of the safe boxes (mm, mrad, mm/s, mrad/s)."""
    rng = np.random.default_rng(seed)
    return np.rint(rng.uniform(lim[:, 0], lim[:, 1], size=(n, 12)) * UNIT_SCALE).astype(np.int64)


def world(n, seed):
    """Releases of a die-like scene: failures near the edges, or high and tilted
    (deterministic outcomes, so boxes of pure success exist)."""
    X = uniform_mm(LIM, n, seed)
    fail = (np.abs(X[:, 0]) > 380) | (np.abs(X[:, 1]) > 200) \
        | ((X[:, 2] > 880) & (np.abs(X[:, 3]) > 120))
    return X, np.where(fail, 0, 1)


def edge_states(result, rng, n):
    """Integer states at bin edges, box edges, the limits and far outside."""
    sb = result.safe_model()
    edges = [sorted({v for e in result.edges[f] for v in (math.floor(e), math.ceil(e),
                                                          math.ceil(e) - 1)}
                    | {int(b[f][0]) - 1 for b in sb.boxes} | {int(b[f][0]) for b in sb.boxes}
                    | {int(b[f][1]) for b in sb.boxes} | {int(b[f][1]) + 1 for b in sb.boxes})
             for f in range(12)]
    out = np.rint(rng.uniform(LIM_INT[:, 0], LIM_INT[:, 1], size=(n, 12)))
    for row in out:
        for f in rng.choice(12, size=rng.integers(1, 13), replace=False):
            row[f] = rng.choice(edges[f])
        if rng.random() < 0.15:                       # far out of range
            f = rng.integers(12)
            row[f] = rng.choice([-1, 1]) * rng.integers(1, ASP_VALUE_BOUND)
    return out.astype(np.int64)


def python_allowed(result, X, mode):
    """Rows of ``X`` that the Python model of ``result`` allows in ``mode``."""
    return (result.predict_safe(X) if mode == "safe" else result.predict_paper(X)).astype(bool)


def plain_clingo_allowed(lp, X, key, mode, folder) -> set[int]:
    """Rows of ``X`` that ``python -m clingo logic/allowed.lp RESULTS.lp
    candidates.lp -c allowed_mode=MODE`` allows (candidate_state/6 facts)."""
    cand = folder / "candidates.lp"
    cand.write_text("".join(f"candidate_state({k},{key},{p},{int(v)}).\n"
                            for k, row in enumerate(X) for p, v in zip(PARAMETERS, row)))
    proc = subprocess.run([sys.executable, "-m", "clingo", "logic/allowed.lp", str(lp),
                           str(cand), "-c", f"allowed_mode={mode}", "--outf=0", "-V0"],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode in (0, 10, 30) and "SATISFIABLE" in proc.stdout, proc.stderr
    return {int(m) for m in re.findall(r"candidate_allowed\((\d+),", proc.stdout)}


def assert_plain_clingo_agrees(result, lp, X, key, mode, folder) -> None:
    """Plain clingo on ``lp`` allows exactly the rows of ``X`` that the
    Python model allows in ``mode``, and both answers occur."""
    got = plain_clingo_allowed(lp, X, key, mode, folder)
    expected = python_allowed(result, X, mode)
    assert 50 < expected.sum() < len(X) - 50          # both answers occur
    assert got == set(np.flatnonzero(expected).tolist())


# ------------------------------------------------------ rerun recordings
RERUN = Path(sys.executable).with_name("rerun")


def rrd_verify(path) -> subprocess.CompletedProcess:
    """``rerun rrd verify PATH`` (the installed command, else the module)."""
    cmd = [str(RERUN)] if RERUN.exists() else [sys.executable, "-m", "rerun"]
    return subprocess.run([*cmd, "rrd", "verify", str(path)], capture_output=True,
                          text=True, timeout=120)


def read_rrd(path) -> dict[str, list]:
    """Chunks of the recording store of ``path`` by entity path (rerun's reader)."""
    from rerun.chunk import RrdReader  # deferred: rerun is heavy, only record tests use it
    reader = RrdReader(path)
    stores = reader.recordings()
    assert len(stores) == 1 and stores[0].application_id == "qsrsim"
    out: dict[str, list] = {}
    for chunk in reader.stream(store=stores[0]):
        out.setdefault(chunk.entity_path.lstrip("/"), []).append(chunk)
    return out


def column(chunks, name, static=None) -> list:
    """The values of column ``name`` over ``chunks`` (static ones only, or
    temporal ones only, when ``static`` says so); sim_time in ns."""
    values = []
    for ch in chunks:
        if static is not None and ch.is_static != static:
            continue
        batch = ch.to_record_batch()
        if name in batch.schema.names:
            col = batch.column(name)
            if name == "sim_time":
                col = col.cast("int64")  # ns
            values += col.to_pylist()
    return values
