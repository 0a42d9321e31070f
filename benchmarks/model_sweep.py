"""The models of pybullet_data as qsrsim scenes, and ``qsrsim describe``
run on each in a child whose time and peak memory are measured, and the
sweep's rules for each outcome.  Used by benchmarks/model_sets.py (the
full sweep, which writes docs/model-sets.md) and tests/sim/test_model_sets.py
(its CI subset).

The model list is built from the files, not by hand:
- URDFs at pybullet_data's top level and one folder down (its object
  folders), and random_urdfs/000-039, kept when pybullet can load them as
  one rigid body (at least one link, every joint fixed);
- the OBJ files those URDFs use for collision, at the URDF's scale;
- top-level OBJ files at most MAX_OBJ_SIZE across.

Each model is object1 over a box table (TABLE_SIZE x TABLE_SIZE), placed
in its own frame (rpy 0) with its lowest point DROP above the middle of
the top; the table resists rolling a little (ROLLING).  A model without an
``<inertial>`` mass gets MASS.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from qsrsim.world.decompose import default_caps

#: the table: a box top TABLE_SIZE m square, its top at TABLE_TOP m
TABLE_SIZE = 1.2
TABLE_TOP = 0.75
#: lowest point of the model above the table top (m), within 2-5 cm
DROP = 0.035
#: s of the example (a model that tips over may take a while to rest)
DURATION = 6.0
#: rolling and spinning friction of the table: a real top resists rolling
#: (pybullet's default, 0, lets a round link roll for ever); the value of
#: pybullet's own examples' contact blocks
ROLLING = 0.002
#: random_urdfs/000 .. RANDOM - 1 (the issue asks for at least 000-019)
RANDOM = 40
#: kg, for models that give no mass
MASS = 0.1
#: top-level OBJ files larger than this (m, largest side) are not objects to release
MAX_OBJ_SIZE = 0.5
#: the machine's guard on every child: address space (bytes); the
#: measured peak must stay within PEAK_LIMIT
GUARD_AS = 3_000_000_000
PEAK_LIMIT = 2 * 1024 ** 3
#: exit 2 is allowed for these reasons only (a pattern of the message each)
REASONS = {
    "moving joints": r"moving joints",
    "no collision geometry": r"no <collision>|no collision|no geometry qsrsim can use",
    "larger than the table": r"far too large|larger than",
    "did not settle": r"did not come to rest|did not go right",
}


def data_path() -> Path:
    import pybullet_data
    return Path(pybullet_data.getDataPath())


@dataclass(frozen=True)
class Model:
    """One model of the sweep: a name (its path in pybullet_data), the file,
    its type (urdf or mesh) and, for a mesh, its scale."""

    name: str
    file: Path
    type: str
    scale: tuple = (1.0, 1.0, 1.0)


def _free_body(root) -> bool:
    return bool(root.findall("link")) and all(
        j.get("type") == "fixed" for j in root.findall("joint"))


def _mesh_uses(urdf: Path, root) -> list[tuple[Path, tuple]]:
    out = []
    for col in root.iter("collision"):
        mesh = col.find("geometry/mesh")
        if mesh is None or not mesh.get("filename"):
            continue
        name = mesh.get("filename")
        if name.startswith("package://"):
            name = name.split("/", 3)[-1]
        f = (urdf.parent / name).resolve()
        if f.suffix.lower() != ".obj" or not f.is_file():
            continue
        scale = tuple(float(v) for v in (mesh.get("scale") or "1 1 1").split())
        out.append((f, scale if len(scale) == 3 else (scale[0],) * 3))
    return out


def models() -> list[Model]:
    """Every model of the sweep, in a fixed order."""
    import trimesh
    d = data_path()
    urdfs = sorted(d.glob("*.urdf")) + sorted(
        p for p in d.glob("*/*.urdf") if p.parent.name != "random_urdfs")
    urdfs += [d / "random_urdfs" / f"{i:03d}" / f"{i:03d}.urdf" for i in range(RANDOM)]
    out, meshes = [], {}
    for u in urdfs:
        try:
            root = ET.parse(u).getroot()
        except ET.ParseError:     # not XML pybullet reads either
            continue
        if not _free_body(root):
            continue
        out.append(Model(str(u.relative_to(d)), u, "urdf"))
        for f, scale in _mesh_uses(u, root):
            meshes.setdefault((f, scale), Model(f"{f.relative_to(d)} (x{scale[0]:g})",
                                                f, "mesh", scale))
    for f in sorted(d.glob("*.obj")):
        if any(k[0] == f.resolve() for k in meshes):
            continue
        try:
            size = float(trimesh.load(f, force="mesh").extents.max())
        except Exception:
            continue
        if size <= MAX_OBJ_SIZE:
            meshes[(f.resolve(), (1.0, 1.0, 1.0))] = Model(str(f.relative_to(d)), f.resolve(),
                                                          "mesh")
    return out + list(meshes.values())


def lowest_point(model: Model) -> float:
    """Lowest z (m) of the model's collision geometry in its own frame."""
    from qsrsim.world.meshes import shape_mesh
    from qsrsim.world.scene import Shape
    if model.type == "mesh":
        shapes = [Shape(type="mesh", file=model.file, scale=model.scale)]
    else:
        from qsrsim.world.urdf import read_urdf
        m = read_urdf(model.file, (1.0, 1.0, 1.0), (0, 0, 0), (0, 0, 0), ("sweep", "file"),
                      rigid=False)
        shapes = [Shape(**{k: v for k, v in s.items() if k != "concave"}) for s in m.shapes]
    return float(min(np.asarray(shape_mesh(s).vertices)[:, 2].min() for s in shapes))


def urdf_mass(model: Model) -> float:
    if model.type != "urdf":
        return 0.0
    root = ET.parse(model.file).getroot()
    return sum(float(m.get("value") or 0) for m in root.iter("mass"))


def scene_text(model: Model, z: float) -> str:
    """The scene of one model over the table, its origin at height ``z``."""
    file = str(model.file).replace("\\", "/")
    if model.type == "urdf":
        shape = f'{{ type = "urdf", file = "{file}" }}'
    else:
        shape = (f'{{ type = "mesh", file = "{file}", scale = '
                 f'[{model.scale[0]!r}, {model.scale[1]!r}, {model.scale[2]!r}] }}')
    mass = "" if urdf_mass(model) > 0 else f"mass = {MASS}\n"
    name = re.sub(r"[^a-z0-9_]", "_", model.name.lower())
    top = (f'{{ type = "box", size = [{TABLE_SIZE}, {TABLE_SIZE}, 0.04], '
           f'offset = [0, 0, {TABLE_TOP - 0.02}] }}')
    return f'''name = "m_{name}"
[object1]
name = "model"
{mass}shapes = [ {shape} ]
[object2]
name = "table"
rolling_friction = {ROLLING}
spinning_friction = {ROLLING}
shapes = [ {top} ]
[example]
z = {z!r}
duration = {DURATION}
'''


@dataclass
class Outcome:
    model: str
    code: int
    seconds: float
    peak: int                 # bytes, ru_maxrss of the child (and its children)
    stdout: str
    stderr: str
    reason: str = ""          # for exit 2: the REASONS key its message matches

    @property
    def json(self) -> dict:
        import json
        try:
            return json.loads(self.stdout)
        except ValueError:
            return {}


def run_describe(scene: Path, limit_s: float, env: dict | None = None) -> Outcome:
    """``qsrsim describe --json SCENE`` in a child under the machine's guard
    (``GUARD_AS``), killed after ``limit_s``; its exit, time and peak memory
    (``os.wait4``: the largest resident set of the child and its children)."""
    def guard():
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (GUARD_AS, GUARD_AS))
    start = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "qsrsim", "describe", "--json", str(scene)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=guard, env=env, start_new_session=True)
    killer = threading.Timer(limit_s, lambda: os.killpg(proc.pid, signal.SIGKILL))
    killer.start()
    out, err = [], []
    readers = [threading.Thread(target=lambda s, b: b.append(s.read()), args=(proc.stdout, out)),
               threading.Thread(target=lambda s, b: b.append(s.read()), args=(proc.stderr, err))]
    for t in readers:
        t.start()
    _, status, usage = os.wait4(proc.pid, 0)
    killer.cancel()
    for t in readers:
        t.join()
    proc.returncode = os.waitstatus_to_exitcode(status)
    seconds = time.monotonic() - start
    o = Outcome(scene.stem, proc.returncode, seconds, usage.ru_maxrss * 1024,
                "".join(out), "".join(err))
    if o.code == 2:
        for reason, pattern in REASONS.items():
            if re.search(pattern, o.stderr):
                o.reason = reason
                break
    return o


def prepare(model: Model, folder: Path) -> Path:
    """Write the scene of ``model`` into ``folder``; its path."""
    try:
        z = TABLE_TOP + DROP - lowest_point(model)
    except Exception:       # no geometry to place by: qsrsim says what is wrong
        z = TABLE_TOP + 0.1
    name = re.sub(r"[^A-Za-z0-9_.-]", "_", model.name)
    path = folder / f"{name}.toml"
    path.write_text(scene_text(model, z))
    return path


def check(outcome: Outcome, limit_s: float) -> str:
    """'' when the outcome meets the sweep's rules, else what is wrong."""
    problems = []
    if outcome.seconds > limit_s:
        problems.append(f"took {outcome.seconds:.1f} s > {limit_s:g} s")
    if outcome.peak > PEAK_LIMIT:
        problems.append(f"peak {outcome.peak / 2 ** 20:.0f} MB > 2 GB")
    if outcome.code == 2:
        lines = outcome.stderr.strip().splitlines()
        errors = [x for x in lines if x.startswith("qsrsim describe: error:")]
        if len(errors) != 1 or not outcome.reason:
            problems.append(f"exit 2 for no listed reason: {outcome.stderr.strip()[:300]}")
    elif outcome.code != 0:
        problems.append(f"exit {outcome.code}: {outcome.stderr.strip()[-300:]}")
    # every line on the terminal is qsrsim's own
    foreign = [x for x in outcome.stderr.splitlines() if x and not x.startswith("qsrsim")]
    if foreign:
        problems.append(f"third-party output: {foreign[0][:200]}")
    return "; ".join(problems)


def sweep(selected, folder: Path):
    """Describe each model of ``selected`` (scenes written into ``folder``)
    under the time limit of the decomposition cap plus 30 s; returns the
    outcomes and one line per outcome that breaks the rules."""
    limit_s = default_caps().time_s + 30
    outcomes, bad = [], []
    for model in selected:
        o = run_describe(prepare(model, folder), limit_s)
        o.model = model.name
        outcomes.append(o)
        why = check(o, limit_s)
        if why:
            bad.append(f"{model.name}: {why}")
    return outcomes, bad
