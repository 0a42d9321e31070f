"""The pybullet world of a scene and releases of object1 in it.

One :class:`Simulator` owns one pybullet client (DIRECT mode, no GUI) and
builds the world once (with :class:`qsrsim.world.bullet_bodies.BodyBuilder`):
the ground plane, object2 (static), the clutter of the model update when
asked for, and object1.  :meth:`Simulator.release` resets object1 to a
12-parameter state, steps at a fixed time step until object1 has settled
or the time budget is spent, and returns the initial and final states as a
:class:`qsrsim.world.release_record.Rollout`.  The same state gives the same
result whatever was simulated before (checked by the tests).  A built
world can be handed on to the next job of the same scene (the spare world).
"""

from __future__ import annotations

import hashlib
import math
import pickle
import threading

import numpy as np

from qsrsim.world._pybullet import pb
from qsrsim.world.bullet_bodies import BodyBuilder, matrix_to_quat
from qsrsim.world.measure import BodyState
from qsrsim.world.model import FACTORS, Scene
from qsrsim.world.release_record import Rollout
from qsrsim.world.rotations import euler_to_matrix, euler_to_quat, quat_to_matrix

__all__ = ["ESCAPE_DISTANCE", "PENETRATION", "Rollout", "Simulator", "close_spare",
           "keep_spare", "max_speeds2", "take_spare"]

#: an object farther than this from the origin (m) has been shot away
ESCAPE_DISTANCE = 20.0
#: interpenetration deeper than this (m) at the start makes a state unusable
PENETRATION = 1e-3

#: this thread's spare world (see keep_spare): (key of its scene, Simulator)
_SPARE = threading.local()


def max_speeds2(bodies, client: int) -> tuple[float, float]:
    """The largest squared linear (m²/s²) and angular (rad²/s²) speed of
    the pybullet bodies ``bodies``; nan as soon as one is nan (a blown-up
    simulation), which the rest checks test with ``v != v``."""
    l2 = a2 = 0.0
    for b in bodies:
        lin, ang = pb.getBaseVelocity(b, physicsClientId=client)
        v = lin[0] * lin[0] + lin[1] * lin[1] + lin[2] * lin[2]
        w = ang[0] * ang[0] + ang[1] * ang[1] + ang[2] * ang[2]
        if v != v or v > l2:     # a nan stays: v > nan is false
            l2 = v
        if w != w or w > a2:
            a2 = w
    return l2, a2


class Simulator(BodyBuilder):
    """A pybullet DIRECT client holding one scene's world.

    Parameters
    ----------
    scene : Scene
    updated : bool
        Include the ``[[clutter]]`` solids (the model update).  The example
        simulation uses the scene as it was (False); sampling uses the
        updated model (True).
    """

    def __init__(self, scene: Scene, updated: bool = True):
        self.scene = scene
        self.updated = updated
        self.physics = scene.physics
        super().__init__(prefix="qsrsim-mesh-")
        self._empty_world(scene.physics)
        c = self.client
        self.object2_ids = self._static_body(scene.object2)
        self.clutter_ids = []
        if updated:
            for body in scene.clutter:
                self.clutter_ids += self._static_body(body)
        #: the placed objects' bodies and frames (id, com, com_R, offset)
        self.placed: list[tuple] = []
        if updated:
            for item in scene.placed:
                bid = self._dynamic_body(item.body)
                self.placed.append((bid, self._com, self._com_R, self._offset))
        self.object1 = self._dynamic_body(scene.object1)
        self._physics_now: dict = {}
        inertia = pb.getDynamicsInfo(self.object1, -1, physicsClientId=c)[2]
        self._physics_base = {"mass": scene.object1.mass, "inertia": tuple(inertia),
                              "friction": scene.object1.friction,
                              "restitution": scene.object1.restitution,
                              "support_friction": scene.object2.friction}
        self.drop_mesh_files()

    # -- uncertain physics ---------------------------------------------
    def set_physics(self, factors: dict | None = None) -> None:
        """Scale the scene's physical values for the next releases.

        ``factors`` maps names of :data:`qsrsim.world.scene.FACTORS` to
        multipliers: ``mass`` scales object1's mass and its inertia (the same
        shape of uniform density), ``friction`` and ``restitution`` object1's
        lateral friction and restitution (restitution capped at 1),
        ``support_friction`` the lateral friction of object2's shapes.  A
        name left out means 1; ``None`` or ``{}`` restores the scene's values.
        Only values that change are sent to pybullet.
        """
        want = {k: float(v) for k, v in (factors or {}).items() if float(v) != 1.0}
        unknown = sorted(set(want) - set(FACTORS))
        if unknown:
            raise ValueError(f"unknown physical factor(s) {unknown}")
        if want == self._physics_now:
            return
        base, c = self._physics_base, self.client
        f = {k: want.get(k, 1.0) for k in FACTORS}
        old = {k: self._physics_now.get(k, 1.0) for k in f}
        args = {}
        if f["mass"] != old["mass"]:
            args["mass"] = base["mass"] * f["mass"]
            args["localInertiaDiagonal"] = [v * f["mass"] for v in base["inertia"]]
        if f["friction"] != old["friction"]:
            args["lateralFriction"] = base["friction"] * f["friction"]
        if f["restitution"] != old["restitution"]:
            args["restitution"] = min(1.0, base["restitution"] * f["restitution"])
        if args:
            pb.changeDynamics(self.object1, -1, physicsClientId=c, **args)
        if f["support_friction"] != old["support_friction"]:
            for bid in self.object2_ids:
                pb.changeDynamics(bid, -1, physicsClientId=c,
                                  lateralFriction=base["support_friction"]
                                  * f["support_friction"])
        self._physics_now = want

    # -- running -------------------------------------------------------
    def state(self) -> BodyState:
        """Object1's current state."""
        c = self.client
        pos, orn = pb.getBasePositionAndOrientation(self.object1, physicsClientId=c)
        lin, ang = pb.getBaseVelocity(self.object1, physicsClientId=c)
        return self._to_frame(pos, orn, lin, ang)

    def reset(self, params) -> None:
        """Put object1 at a release state (12 parameters, SI)."""
        v = np.asarray(params, dtype=float)
        self._reset(v, euler_to_quat(v[3:6]))

    def _reset(self, v: np.ndarray, quat: np.ndarray) -> None:
        """:meth:`reset` with the orientation ``quat`` of ``v[3:6]`` already computed."""
        c = self.client
        pos, orn, lin = v[0:3], quat, v[6:9]
        if self._offset:
            R = euler_to_matrix(v[3:6])
            com = pos + R @ self._com
            lin = lin + np.cross(v[9:12], com - pos)
            pos, orn = com, matrix_to_quat(R @ self._com_R)
        pb.resetBasePositionAndOrientation(self.object1, pos.tolist(), orn.tolist(),
                                           physicsClientId=c)
        pb.resetBaseVelocity(self.object1, lin.tolist(), v[9:12].tolist(),
                             physicsClientId=c)

    def penetration(self) -> float:
        """Deepest interpenetration (m, >= 0) of object1 with anything now."""
        c = self.client
        pb.performCollisionDetection(physicsClientId=c)
        depth = 0.0
        for cp in pb.getContactPoints(bodyA=self.object1, physicsClientId=c):
            depth = max(depth, -cp[8])
        return depth

    def release(self, params, duration: float | None = None,
                record: bool = False, check_rest: int = 4) -> Rollout:
        """Release object1 at ``params`` and simulate until it settles.

        Parameters
        ----------
        params : (12,) float
            x y z roll pitch yaw vx vy vz wx wy wz (SI).
        duration : float, optional
            Simulated seconds at most (default: the scene's physics budget).
        record : bool
            Keep the pose at every physics step (for recordings).
        check_rest : int
            Test for rest every this many steps.
        """
        ph = self.physics
        c = self.client
        obj = self.object1
        duration = ph.max_duration if duration is None else duration
        v = np.asarray(params, dtype=float)
        initial = BodyState.from_params(v)
        self._reset_placed()
        self._reset(v, initial.orientation)
        # the quaternion of finite angles is finite: the state is finite
        # when its parameters are
        if not np.isfinite(v).all():
            return Rollout(initial, initial, 0, False, "nan")
        if self.penetration() > PENETRATION:
            return Rollout(initial, initial, 0, False, "penetrating")
        max_steps = int(round(duration / ph.time_step))
        need = max(1, int(np.ceil(ph.rest_time / (ph.time_step * check_rest))))
        rest2, spin2 = ph.rest_speed ** 2, ph.rest_spin ** 2
        calm = 0
        times, poses, orns = [], [], []
        frame = self._frame_pose
        if record:
            pos, orn = frame(*pb.getBasePositionAndOrientation(obj, physicsClientId=c))
            times.append(0.0)
            poses.append(pos)
            orns.append(orn)
        steps, settled, reason = 0, False, ""
        bodies = [obj] + [other[0] for other in self.placed]
        step = pb.stepSimulation
        while steps < max_steps:
            step(physicsClientId=c)
            steps += 1
            if record:
                pos, orn = frame(*pb.getBasePositionAndOrientation(obj, physicsClientId=c))
                times.append(steps * ph.time_step)
                poses.append(pos)
                orns.append(orn)
            if steps % check_rest == 0:
                # the world is at rest when object1 and every placed object are
                l2, a2 = max_speeds2(bodies, c)
                if l2 != l2 or a2 != a2:
                    reason = "nan"
                    break
                if l2 < rest2 and a2 < spin2:
                    calm += 1
                    if calm >= need:
                        settled = True
                        break
                else:
                    calm = 0
                    pos, _ = pb.getBasePositionAndOrientation(obj, physicsClientId=c)
                    if pos[0] * pos[0] + pos[1] * pos[1] + pos[2] * pos[2] > ESCAPE_DISTANCE ** 2:
                        reason = "escaped"
                        break
        pos, orn = pb.getBasePositionAndOrientation(obj, physicsClientId=c)
        lin, ang = pb.getBaseVelocity(obj, physicsClientId=c)
        if not reason and not all(map(math.isfinite, (*pos, *orn, *lin, *ang))):
            reason = "nan"
        final = self._to_frame(pos, orn, lin, ang)
        traj = None
        if record:
            traj = (np.array(times), np.array(poses), np.array(orns))
        return Rollout(initial, final, steps, settled, reason, traj,
                       others=self.placed_states())

    # -- placed objects -------------------------------------
    def _reset_placed(self) -> None:
        """Put every placed object back at its rest pose, at rest."""
        c = self.client
        for item, (bid, com, com_R, offset) in zip(self.scene.placed, self.placed):
            pos = np.asarray(item.position, dtype=float)
            orn = np.asarray(item.orientation, dtype=float)
            if offset:
                R = quat_to_matrix(orn)
                pos, orn = pos + R @ com, matrix_to_quat(R @ com_R)
            pb.resetBasePositionAndOrientation(bid, pos.tolist(), orn.tolist(),
                                               physicsClientId=c)
            pb.resetBaseVelocity(bid, [0, 0, 0], [0, 0, 0], physicsClientId=c)

    def placed_states(self) -> tuple:
        """The placed objects' current states (their own frames)."""
        out = []
        saved = self._com, self._com_R, self._offset
        try:
            for bid, com, com_R, offset in self.placed:
                self._com, self._com_R, self._offset = com, com_R, offset
                pos, orn = pb.getBasePositionAndOrientation(bid, physicsClientId=self.client)
                lin, ang = pb.getBaseVelocity(bid, physicsClientId=self.client)
                out.append(self._to_frame(pos, orn, lin, ang))
        finally:
            self._com, self._com_R, self._offset = saved
        return tuple(out)


# ----------------------------------------------------------------------
# a world built for one job handed on to the next (the example's world to
# the first chunks of the same scene): building one costs some 80 ms of
# pybullet (client, ground plane), a large share of a short command

def _scene_key(scene: Scene) -> str:
    return hashlib.sha256(pickle.dumps(scene, protocol=5)).hexdigest()


def keep_spare(sim: Simulator) -> bool:
    """Keep ``sim`` open as this thread's spare world, for :func:`take_spare`.

    Only a world with the scene's own physics and without clutter (the
    example's world then equals the sampling one) is kept; the spare kept
    before is closed.  A forked worker inherits the spare with the rest of
    the process.  Returns whether ``sim`` was kept (else the caller closes
    it).
    """
    if sim.scene.clutter or sim.scene.placed or sim._physics_now or sim.client is None:
        return False
    old = getattr(_SPARE, "world", None)
    _SPARE.world = (_scene_key(sim.scene), sim)
    if old is not None and old[1] is not sim:
        old[1].close()
    return True


def take_spare(scene: Scene) -> Simulator | None:
    """This thread's spare world if it is one of ``scene`` (with ``scene``'s
    clutter, none), else None.  The world is handed over: the caller owns
    it.  Releases do not depend on what the world simulated before."""
    spare = getattr(_SPARE, "world", None)
    if spare is None or scene.clutter or scene.placed or spare[1].client is None:
        return None
    if spare[0] != _scene_key(scene):
        return None
    _SPARE.world = None
    sim = spare[1]
    sim.updated = True
    return sim


def close_spare() -> None:
    """Close this thread's spare world, if any."""
    spare = getattr(_SPARE, "world", None)
    _SPARE.world = None
    if spare is not None:
        spare[1].close()
