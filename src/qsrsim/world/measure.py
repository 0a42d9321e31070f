"""From a state of the objects to integer measurements (Python measures).

:class:`SceneModel` holds what is measured once per scene (markers, the
surface of object2); :func:`measure` turns one state of object1 into the
integer quantities listed in ``logic/schema.lp``.  Rendering them as ASP
facts is :mod:`qsrsim.describe.schema`'s job.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from qsrsim.core.errors import SceneError
from qsrsim.core.params import AREA_SCALE, UNIT_SCALE
from qsrsim.world.markers import FACE_NORMALS, FACES, Markers, hull_vertices, object1_markers
from qsrsim.world.meshes import body_mesh, box_mesh
from qsrsim.world.model import Scene
from qsrsim.world.rotations import (
    euler_to_quat,
    matrices_to_euler,
    matrix_to_euler,
    quat_to_matrices,
    quat_to_matrix,
)
from qsrsim.world.surfaces import Surface, object2_surface, xy_relations

#: the six local axes, named by their faces (the order of measured/23)
AXIS_FACES = FACES[:6]


@dataclass(frozen=True)
class BodyState:
    """Pose and velocities of object1 (world frame, SI units).

    position : (3,) float m; orientation : (4,) float quaternion x, y, z, w;
    linear : (3,) float m/s; angular : (3,) float rad/s
    """

    position: np.ndarray
    orientation: np.ndarray
    linear: np.ndarray
    angular: np.ndarray

    @classmethod
    def from_params(cls, params) -> BodyState:
        """State of a release vector (x y z roll pitch yaw vx vy vz wx wy wz)."""
        v = np.asarray(params, dtype=float)
        if v.shape != (12,):
            raise ValueError(f"a release state has 12 parameters, got shape {v.shape}")
        return cls(v[0:3].copy(), euler_to_quat(v[3:6]), v[6:9].copy(), v[9:12].copy())

    def params(self) -> np.ndarray:
        """The 12-parameter vector of this state (Euler angles from the quaternion)."""
        rpy = matrix_to_euler(quat_to_matrix(self.orientation))
        return np.concatenate([self.position, rpy, self.linear, self.angular])

    def is_finite(self) -> bool:
        return bool(np.all(np.isfinite(np.concatenate(
            [self.position, self.orientation, self.linear, self.angular]))))


@dataclass(frozen=True)
class SceneModel:
    """Markers and surface data of a scene, computed once."""

    object1: str
    object2: str
    kind: str
    action: str
    markers: Markers            # object1, object frame
    hull_points: np.ndarray     # (k, 3) 3-D hull vertices of the markers
    faces: tuple[str, ...]      # faces present among object1's markers
    half_size: np.ndarray       # (3,) half extents of the markers, local axes
    surface: Surface            # object2
    radius_range: tuple = (0.0, 0.0)   # min, max hull vertex distance from its centroid (m)

    @property
    def face_axes(self) -> np.ndarray:
        """(k, 3) local outward normals of :attr:`faces`."""
        return _face_axes(self.faces)

    @classmethod
    def from_scene(cls, scene: Scene) -> SceneModel:
        markers = object1_markers(scene.object1, scene.marker_seed)
        try:
            surface = object2_surface(scene.object2)
        except ValueError as exc:
            raise SceneError(scene.path, "object2.shapes", str(exc)) from None
        present = sorted({int(f) for f in markers.faces if f != 6})
        return cls(
            object1=scene.object1.name, object2=scene.object2.name,
            kind=scene.object2.kind, action=scene.action, markers=markers,
            hull_points=_hull_points(scene.object1, markers),
            faces=tuple(FACES[i] for i in present),
            half_size=np.abs(markers.points).max(axis=0),
            surface=surface,
            radius_range=_radius_range(scene.object1),
        )

    def world_markers(self, state: BodyState) -> np.ndarray:
        """Object1's markers placed at ``state``: (n, 3) float."""
        R = quat_to_matrix(state.orientation)
        return self.markers.points @ R.T + state.position


def _single_box(body) -> bool:
    return len(body.shapes) == 1 and body.shapes[0].type == "box"


def _hull_points(body, markers: Markers) -> np.ndarray:
    """The 3-D hull vertices of object1's markers.  Of a single box they are
    its eight corners, the last markers (qhull lists a 3-D hull's vertices
    in input order; a test checks the shortcut against it)."""
    if _single_box(body):
        return markers.points[-8:]
    return hull_vertices(markers.points)


def _radius_range(body) -> tuple[float, float]:
    """Smallest and largest distance (m) of the vertices of object1's convex
    hull from the hull's centroid (equal for a sphere and a box)."""
    if _single_box(body):
        corners = box_mesh(body.shapes[0]).vertices
        r = np.linalg.norm(corners - corners.mean(axis=0), axis=1)
        return float(r.min()), float(r.max())
    hull = body_mesh(body).convex_hull
    r = np.linalg.norm(hull.vertices - hull.center_mass, axis=1)
    return float(r.min()), float(r.max())


@lru_cache(maxsize=16)
def _face_axes(faces: tuple[str, ...]) -> np.ndarray:
    return np.array([FACE_NORMALS[f] for f in faces], dtype=float).reshape(-1, 3)


#: the columns of :func:`measure_table`, in order: mm, mrad, mm/s, mrad/s,
#: and mm^2 for the three areas (``angle_<face>``: each local axis, named
#: by its face, to world +z)
MEASURE_COLUMNS = ("x", "y", "z", "roll", "pitch", "yaw", "lowest", "highest", "tilt",
                   "tilt_heading", *(f"angle_{f}" for f in AXIS_FACES),
                   "vx", "vy", "vz", "speed", "wx", "wy", "wz", "ang_speed",
                   "area1", "area2", "overlap", "gap", "boundary_gap")


def measure_table(model: SceneModel, states) -> np.ndarray:
    """Integer measurements of many states at once (see ``logic/schema.lp``).

    Vectorised over the states: numpy for the poses, shapely's array
    functions for the xy hulls.

    states : sequence of BodyState (k of them)
    returns : (k, len(MEASURE_COLUMNS)) int64, columns :data:`MEASURE_COLUMNS`
    """
    states = list(states)
    if not states:
        return np.zeros((0, len(MEASURE_COLUMNS)), dtype=np.int64)
    pos = np.array([s.position for s in states], dtype=float)
    R = quat_to_matrices(np.array([s.orientation for s in states], dtype=float))
    lin = np.array([s.linear for s in states], dtype=float)
    ang = np.array([s.angular for s in states], dtype=float)
    z = np.einsum("nj,kj->kn", model.markers.points, R[:, 2, :]) + pos[:, 2:3]
    axis = R[:, :, 2]                                     # local +z in the world
    heading = np.where(np.hypot(axis[:, 0], axis[:, 1]) > 1e-9,
                       np.arctan2(axis[:, 1], axis[:, 0]), 0.0)
    face_cos = R[:, 2, :] @ _face_axes(AXIS_FACES).T      # (k, 6): every local axis
    v = np.column_stack([
        pos, matrices_to_euler(R), z.min(axis=1), z.max(axis=1),
        np.arccos(np.clip(axis[:, 2], -1.0, 1.0)), heading,
        np.arccos(np.clip(face_cos, -1.0, 1.0)),
        lin, np.linalg.norm(lin, axis=1), ang, np.linalg.norm(ang, axis=1),
    ])
    hull_xy = (np.einsum("nj,kij->kni", model.hull_points, R) + pos[:, None, :])[:, :, :2]
    xy = xy_relations(hull_xy, model.surface.hull) * _XY_SCALE
    return np.rint(np.column_stack([v * UNIT_SCALE, xy])).astype(np.int64)


#: scale of xy_relations' columns to integers: mm^2 for areas, mm for gaps
_XY_SCALE = np.array([AREA_SCALE, AREA_SCALE, AREA_SCALE, UNIT_SCALE, UNIT_SCALE])


def row_measurement(row) -> dict:
    """One row of :func:`measure_table` as the dict of :func:`measure_batch`."""
    row = [int(v) for v in row]
    f = 10 + len(AXIS_FACES)
    return {
        "position": row[0:3], "euler": row[3:6], "lowest": row[6], "highest": row[7],
        "tilt": row[8], "tilt_heading": row[9],
        "face_angle": dict(zip(AXIS_FACES, row[10:f])),
        "lin_vel": row[f:f + 3], "speed": row[f + 3], "ang_vel": row[f + 4:f + 7],
        "ang_speed": row[f + 7], "xy": tuple(row[f + 8:f + 13]),
    }


def measure_batch(model: SceneModel, states) -> list[dict]:
    """Integer measurements of many states at once, a dict per state.

    Each dict has ``position`` (3,), ``euler`` (3,), ``lowest``,
    ``highest``, ``tilt``, ``tilt_heading``, ``face_angle`` {face: mrad}
    (the angle of each of the six local axes, named by its face, to world
    +z, whether or not a flat face lies there), ``lin_vel`` (3,),
    ``speed``, ``ang_vel`` (3,), ``ang_speed`` and ``xy`` (area1, area2,
    overlap, gap, boundary_gap) in mm^2 / mm: the columns of
    :func:`measure_table`.
    """
    return [row_measurement(row) for row in measure_table(model, states).tolist()]


def measure(model: SceneModel, state: BodyState) -> dict:
    """Integer measurements of one state (see :func:`measure_batch`)."""
    return measure_batch(model, [state])[0]
