"""The pybullet bodies of a scene's solids, and their frames.

:class:`BodyBuilder` is a pybullet client that builds a world from the
solids of a :mod:`qsrsim.world.model` scene: the empty world with its
ground plane, static bodies (one per shape), dynamic bodies (one compound
collision shape, convex parts of a concave mesh, meshes written to
temporary OBJ files) with their inertial frames.  It also converts between
pybullet's base pose, which is the inertial frame, and a body's own frame,
which the release parameters place.  :class:`qsrsim.world.sim.Simulator`
runs releases in such a world.
"""

from __future__ import annotations

import numpy as np

from qsrsim.world._pybullet import Client, pb
from qsrsim.world.measure import BodyState
from qsrsim.world.meshes import shape_mesh
from qsrsim.world.model import Body, Shape
from qsrsim.world.rotations import euler_to_quat, quat_to_matrix


def matrix_to_quat(R: np.ndarray) -> np.ndarray:
    """Quaternion (x, y, z, w) of a rotation matrix.

    Parameters
    ----------
    R : (3, 3) float
        A rotation matrix.

    Returns
    -------
    (4,) float
        Its quaternion, in pybullet's order.
    """
    from scipy.spatial.transform import Rotation  # deferred: start-up time
    return Rotation.from_matrix(R).as_quat()


class BodyBuilder(Client):
    """A pybullet DIRECT client that builds bodies from a scene's solids.

    The last dynamic body built leaves its frame in ``_com`` (centre of mass
    in the body's frame), ``_com_R`` (principal axes in the body's frame)
    and ``_offset`` (whether the two frames differ); the frame conversions
    use the frame stored there.
    """

    def _empty_world(self, physics) -> None:
        """Reset the client to an empty world: gravity, the engine's fixed
        step and solver settings of ``physics``, and the ground plane
        (``self.ground``)."""
        c = self.client
        pb.resetSimulation(physicsClientId=c)
        pb.setGravity(0, 0, physics.gravity, physicsClientId=c)
        pb.setPhysicsEngineParameter(fixedTimeStep=physics.time_step,
                                     numSolverIterations=physics.solver_iterations,
                                     numSubSteps=0, deterministicOverlappingPairs=1,
                                     physicsClientId=c)
        plane = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c)
        self.ground = pb.createMultiBody(0, plane, physicsClientId=c)
        pb.changeDynamics(self.ground, -1, lateralFriction=1.0, restitution=1.0,
                          physicsClientId=c)

    # -- building ------------------------------------------------------
    def _mesh_file(self, shape: Shape) -> str:
        return self.mesh_file(shape_mesh(shape, placed=False))

    def _collision(self, shape: Shape, static: bool) -> int:
        c = self.client
        pos, orn = list(shape.offset), list(euler_to_quat(shape.rpy))
        if shape.type == "box":
            return pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[s / 2 for s in shape.size],
                                           collisionFramePosition=pos,
                                           collisionFrameOrientation=orn, physicsClientId=c)
        if shape.type == "sphere":
            return pb.createCollisionShape(pb.GEOM_SPHERE, radius=shape.radius,
                                           collisionFramePosition=pos,
                                           collisionFrameOrientation=orn, physicsClientId=c)
        if shape.type == "cylinder":
            return pb.createCollisionShape(pb.GEOM_CYLINDER, radius=shape.radius,
                                           height=shape.length, collisionFramePosition=pos,
                                           collisionFrameOrientation=orn, physicsClientId=c)
        flags = pb.GEOM_FORCE_CONCAVE_TRIMESH if (static and shape.concave) else 0
        return pb.createCollisionShape(pb.GEOM_MESH, fileName=self._mesh_file(shape),
                                       flags=flags, collisionFramePosition=pos,
                                       collisionFrameOrientation=orn, physicsClientId=c)

    def _static_body(self, body: Body) -> list[int]:
        """Each shape of a static body becomes a static pybullet body."""
        ids = []
        for shape in body.shapes:
            col = self._collision(shape, static=True)
            bid = pb.createMultiBody(0, col, physicsClientId=self.client)
            pb.changeDynamics(bid, -1, lateralFriction=body.friction,
                              restitution=body.restitution,
                              rollingFriction=body.rolling_friction,
                              spinningFriction=body.spinning_friction,
                              physicsClientId=self.client)
            ids.append(bid)
        return ids

    def _dynamic_body(self, body: Body) -> int:
        c = self.client
        entries = []        # (type, radius, half extents, length, file, pos, orn)
        for s in body.shapes:
            pos, orn = list(s.offset), list(euler_to_quat(s.rpy))
            if s.type == "mesh" and s.parts:   # a concave mesh: its convex parts
                import trimesh  # deferred: start-up time
                for pv in s.parts:
                    hull = trimesh.convex.convex_hull(pv)
                    entries.append((pb.GEOM_MESH, 0.0, [0, 0, 0], 0.0,
                                    self.mesh_file(hull), pos, orn))
            elif s.type in ("box", "sphere", "cylinder"):
                entries.append(({"box": pb.GEOM_BOX, "sphere": pb.GEOM_SPHERE,
                                 "cylinder": pb.GEOM_CYLINDER}[s.type], s.radius or 0.0,
                                [v / 2 for v in s.size] if s.size else [0.0, 0.0, 0.0],
                                s.length or 0.0, "", pos, orn))
            else:
                entries.append((pb.GEOM_MESH, 0.0, [0, 0, 0], 0.0, self._mesh_file(s), pos, orn))
        if len(body.shapes) == 1 and len(entries) == 1:
            col = self._collision(body.shapes[0], static=False)
        else:
            types, radii, halves, lengths, files, poss, orns = map(list, zip(*entries))
            col = pb.createCollisionShapeArray(
                shapeTypes=types, radii=radii, halfExtents=halves, lengths=lengths,
                fileNames=files, meshScales=[[1, 1, 1]] * len(types),
                collisionFramePositions=poss, collisionFrameOrientations=orns,
                physicsClientId=c)
        if col < 0:
            raise RuntimeError(f"pybullet could not build object1 {body.name!r}")
        inertial = body.inertial
        kw = {}
        self._com = np.zeros(3)          # centre of mass in object1's frame
        self._com_R = np.eye(3)          # principal axes in object1's frame
        diag = None
        if inertial is not None and not inertial.default:
            diag, self._com_R = inertial.principal()
            self._com = np.asarray(inertial.center, dtype=float)
            kw = dict(baseInertialFramePosition=self._com.tolist(),
                      baseInertialFrameOrientation=matrix_to_quat(self._com_R).tolist())
        self._offset = bool(np.any(self._com) or not np.allclose(self._com_R, np.eye(3)))
        bid = pb.createMultiBody(body.mass, col, basePosition=[0, 0, 10], physicsClientId=c,
                                 **kw)
        pb.changeDynamics(bid, -1, lateralFriction=body.friction, restitution=body.restitution,
                          rollingFriction=body.rolling_friction,
                          spinningFriction=body.spinning_friction,
                          linearDamping=0.0, angularDamping=0.0, physicsClientId=c)
        if diag is not None:
            pb.changeDynamics(bid, -1, localInertiaDiagonal=diag.tolist(), physicsClientId=c)
        return bid

    # -- frames: pybullet's base pose is the inertial frame (the centre of
    # mass on the principal axes); the release parameters place object1's
    # own frame.  Velocities are those of object1's frame origin.
    def _to_frame(self, pos, orn, lin, ang) -> BodyState:
        pos, orn = np.asarray(pos, float), np.asarray(orn, float)
        lin, ang = np.asarray(lin, float), np.asarray(ang, float)
        if not self._offset:
            return BodyState(pos, orn, lin, ang)
        Rc = quat_to_matrix(orn)
        R = Rc @ self._com_R.T
        origin = pos - R @ self._com
        return BodyState(origin, matrix_to_quat(R), lin + np.cross(ang, origin - pos), ang)

    def _frame_pose(self, pos, orn):
        """Object1's frame pose from pybullet's base pose (for recordings)."""
        if not self._offset:
            return pos, orn
        Rc = quat_to_matrix(orn)
        R = Rc @ self._com_R.T
        return tuple((np.asarray(pos) - R @ self._com).tolist()), tuple(matrix_to_quat(R).tolist())
