"""The worlds of a plan: the objects placed in them and the digest that names them.

A world is the task's world plus the objects placed so far, in order, each
at its rest pose rounded to the vocabulary's units (mm, mrad).  Its digest
names it (``w_`` and 12 hex digits) in ASP and in PDDL, and the world a step
meets is built from the rounded poses, so a world is exactly what its digest
says.
"""

from __future__ import annotations

import hashlib

from qsrsim.core.params import UNIT_SCALE
from qsrsim.describe import schema
from qsrsim.world.measure import SceneModel
from qsrsim.world.rotations import euler_to_quat, matrix_to_euler, quat_to_matrix
from qsrsim.world.scene import Placed


def round_pose(state) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """A rest pose in the vocabulary's units: position (mm), Euler angles (mrad)."""
    pos = tuple(int(round(v * UNIT_SCALE)) for v in state.position)
    rpy = matrix_to_euler(quat_to_matrix(state.orientation))
    return pos, tuple(int(round(v * UNIT_SCALE)) for v in rpy)


def world_digest(task, placed: list[tuple[str, tuple, tuple]]) -> str:
    """The digest (12 hex) of the task's world with ``placed`` = [(object,
    position mm, euler mrad), ...] in placement order."""
    h = hashlib.sha256(task.digest.encode())
    for name, pos, rpy in placed:
        h.update(f"|{name}:{','.join(map(str, pos))}:{','.join(map(str, rpy))}".encode())
    return h.hexdigest()[:12]


def world_name(digest: str) -> str:
    """The name of the world of ``digest`` in ASP and PDDL: ``w_<digest>``."""
    return f"w_{digest}"


def placed_items(task, placed) -> tuple[Placed, ...]:
    """The :class:`Placed` objects of a world (rounded poses, own models)."""
    out = []
    for name, pos, rpy in placed:
        scene = task.pair_scene(name)
        model = SceneModel.from_scene(scene)
        goal = tuple((g.aspect, g.text) for g in task.goals_of(name))
        out.append(Placed(body=task.obj(name).body,
                          position=tuple(v / UNIT_SCALE for v in pos),
                          orientation=tuple(float(q) for q in
                                            euler_to_quat([v / UNIT_SCALE for v in rpy])),
                          model=model, facts=schema.scene_facts(model), goal=goal,
                          consts=dict(scene.consts)))
    return tuple(out)


def listify(v):
    """A tuple as a list (JSON's form of a placement's pose), anything else as is."""
    return list(v) if isinstance(v, tuple) else v


def tuplify(v):
    """A list as a tuple (a placement's pose read back from JSON), anything else as is."""
    return tuple(v) if isinstance(v, list) else v
