"""One pybullet world holding a whole task: every surface, the clutter and
every object to place.

A plan is executed in it from the start: every object waits parked (its
collisions off) until its release; then it is put at its release state
and the world steps until everything released so far is at rest.  The
objects released before stay where they are, dynamic, so a later release
may push them.  Used by the verification of a plan and its recording.
"""

from __future__ import annotations

import math

import numpy as np

from qsrsim.world._pybullet import Client, pb
from qsrsim.world.measure import BodyState
from qsrsim.world.rotations import euler_to_quat
from qsrsim.world.sim import ESCAPE_DISTANCE, Simulator, max_speeds2


class PlanWorld(Simulator):
    """The world of a :class:`qsrsim.world.task.Task` (DIRECT client)."""

    def __init__(self, task):        # noqa: D107 -- builds its own world
        self.task = task
        self.physics = task.physics
        Client.__init__(self, prefix="qsrsim-mesh-")
        self._empty_world(task.physics)
        c = self.client
        self.surface_ids = {s.name: self._static_body(s) for s in task.surfaces}
        for body in task.clutter:
            self._static_body(body)
        self.frames: dict[str, tuple] = {}
        for o in task.objects:
            bid = self._dynamic_body(o.body)
            self.frames[o.body.name] = (bid, self._com, self._com_R, self._offset)
        self.base = {o.body.name: (o.body.mass, tuple(pb.getDynamicsInfo(
            self.frames[o.body.name][0], -1, physicsClientId=c)[2]), o.body.friction,
            o.body.restitution) for o in task.objects}
        self.released: list[str] = []
        self.start()
        self.drop_mesh_files()

    def _use(self, name: str) -> int:
        bid, self._com, self._com_R, self._offset = self.frames[name]
        self.object1 = bid
        return bid

    def start(self) -> None:
        """Every object parked again (the world before the plan's first release)."""
        c = self.client
        for k, (bid, *_) in enumerate(self.frames.values()):
            pb.setCollisionFilterGroupMask(bid, -1, 0, 0, physicsClientId=c)
            pb.resetBasePositionAndOrientation(bid, [50.0 + 2 * k, 50.0, 1.0], [0, 0, 0, 1],
                                               physicsClientId=c)
            pb.resetBaseVelocity(bid, [0, 0, 0], [0, 0, 0], physicsClientId=c)
        self.released = []

    def set_factors(self, factors: dict[str, dict]) -> None:
        """Physical factors per object (``mass``, ``friction``, ``restitution``)
        and ``support_friction`` (key ``""``) for the next releases."""
        c = self.client
        for name, (mass, inertia, friction, restitution) in self.base.items():
            f = factors.get(name, {})
            pb.changeDynamics(self.frames[name][0], -1, physicsClientId=c,
                              mass=mass * f.get("mass", 1.0),
                              localInertiaDiagonal=[v * f.get("mass", 1.0) for v in inertia],
                              lateralFriction=friction * f.get("friction", 1.0),
                              restitution=min(1.0, restitution * f.get("restitution", 1.0)))
        sf = factors.get("", {}).get("support_friction", 1.0)
        for s in self.task.surfaces:
            for bid in self.surface_ids[s.name]:
                pb.changeDynamics(bid, -1, lateralFriction=s.friction * sf, physicsClientId=c)

    def states(self) -> dict[str, BodyState]:
        """The current state of every released object (own frames)."""
        out = {}
        for name in self.released:
            bid = self._use(name)
            pos, orn = pb.getBasePositionAndOrientation(bid, physicsClientId=self.client)
            lin, ang = pb.getBaseVelocity(bid, physicsClientId=self.client)
            out[name] = self._to_frame(pos, orn, lin, ang)
        return out

    def release_object(self, name: str, params, record: bool = False, check_rest: int = 4):
        """Release ``name`` at ``params`` (12 SI numbers) and step until every
        released object is at rest (or the physics budget is spent).

        Returns ``(steps, settled, trajectories)``: trajectories maps each
        released object to ``(times, positions, orientations)`` when
        ``record`` (else empty)."""
        ph, c = self.physics, self.client
        bid = self._use(name)
        pb.setCollisionFilterGroupMask(bid, -1, 1, -1, physicsClientId=c)
        v = np.asarray(params, dtype=float)
        self._reset(v, euler_to_quat(v[3:6]))
        if name not in self.released:
            self.released.append(name)
        ids = [self.frames[n] for n in self.released]
        max_steps = int(round(ph.max_duration / ph.time_step))
        need = max(1, int(np.ceil(ph.rest_time / (ph.time_step * check_rest))))
        rest2, spin2 = ph.rest_speed ** 2, ph.rest_spin ** 2
        traj = {n: ([], [], []) for n in self.released} if record else {}

        def snap(t):
            for n, (b, com, com_R, off) in zip(self.released, ids):
                self._com, self._com_R, self._offset = com, com_R, off
                pos, orn = self._frame_pose(*pb.getBasePositionAndOrientation(
                    b, physicsClientId=c))
                traj[n][0].append(t)
                traj[n][1].append(pos)
                traj[n][2].append(orn)

        if record:
            snap(0.0)
        steps, calm, settled = 0, 0, False
        while steps < max_steps:
            pb.stepSimulation(physicsClientId=c)
            steps += 1
            if record:
                snap(steps * ph.time_step)
            if steps % check_rest:
                continue
            l2, a2 = max_speeds2([b for b, *_ in ids], c)
            far = any(math.dist(pb.getBasePositionAndOrientation(b, physicsClientId=c)[0],
                                (0, 0, 0)) > ESCAPE_DISTANCE for b, *_ in ids)
            if l2 != l2 or a2 != a2 or far:
                break
            if l2 < rest2 and a2 < spin2:
                calm += 1
                if calm >= need:
                    settled = True
                    break
            else:
                calm = 0
        out = {n: tuple(np.asarray(a, dtype=float) for a in t) for n, t in traj.items()}
        return steps, settled, out
