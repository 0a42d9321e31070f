"""From a state of the objects to integer measurements (Python measures).

:class:`SceneModel` holds what is measured once per scene (markers, the
surface of object2); :func:`measure` turns one state of object1 into the
integer quantities listed in ``logic/schema.lp``.  Rendering them as ASP
facts is :mod:`qsrsim.schema`'s job.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qsrsim.geometry import (FACE_NORMALS, FACES, Markers, Surface, euler_to_quat,
                             hull_vertices, matrix_to_euler, object1_markers,
                             object2_surface, quat_to_matrix, xy_relation)
from qsrsim.scene import Scene

MM = 1000.0          # m -> mm, rad -> mrad
MM2 = 1_000_000.0    # m^2 -> mm^2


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
    def from_params(cls, params) -> "BodyState":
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

    @classmethod
    def from_scene(cls, scene: Scene) -> "SceneModel":
        markers = object1_markers(scene.object1, scene.marker_seed)
        present = sorted({int(f) for f in markers.faces if f != 6})
        return cls(
            object1=scene.object1.name, object2=scene.object2.name,
            kind=scene.object2.kind, action=scene.action, markers=markers,
            hull_points=hull_vertices(markers.points),
            faces=tuple(FACES[i] for i in present),
            half_size=np.abs(markers.points).max(axis=0),
            surface=object2_surface(scene.object2),
        )

    def world_markers(self, state: BodyState) -> np.ndarray:
        """Object1's markers placed at ``state``: (n, 3) float."""
        R = quat_to_matrix(state.orientation)
        return self.markers.points @ R.T + state.position


def _r(value: float, scale: float = MM) -> int:
    return int(np.round(value * scale))


def _angle(cos_value: float) -> int:
    return _r(float(np.arccos(np.clip(cos_value, -1.0, 1.0))))


def measure(model: SceneModel, state: BodyState) -> dict:
    """Integer measurements of one state (see ``logic/schema.lp``).

    Returns
    -------
    dict
        ``position`` (3,), ``euler`` (3,), ``lowest``, ``highest``,
        ``tilt``, ``tilt_heading``, ``face_angle`` {face: mrad},
        ``lin_vel`` (3,), ``speed``, ``ang_vel`` (3,), ``ang_speed``,
        ``xy`` (area1, area2, overlap, gap, boundary_gap) in mm^2 / mm.
    """
    R = quat_to_matrix(state.orientation)
    hull = model.hull_points @ R.T + state.position
    z_all = model.markers.points @ R[2] + state.position[2]
    axis = R[:, 2]
    horiz = float(np.hypot(axis[0], axis[1]))
    heading = float(np.arctan2(axis[1], axis[0])) if horiz > 1e-9 else 0.0
    area1, area2, overlap, gap, bgap = xy_relation(hull, model.surface.hull)
    return {
        "position": [_r(v) for v in state.position],
        "euler": [_r(v) for v in matrix_to_euler(R)],
        "lowest": _r(z_all.min()),
        "highest": _r(z_all.max()),
        "tilt": _angle(axis[2]),
        "tilt_heading": _r(heading),
        "face_angle": {f: _angle(float(R[2] @ np.array(FACE_NORMALS[f])))
                       for f in model.faces},
        "lin_vel": [_r(v) for v in state.linear],
        "speed": _r(float(np.linalg.norm(state.linear))),
        "ang_vel": [_r(v) for v in state.angular],
        "ang_speed": _r(float(np.linalg.norm(state.angular))),
        "xy": (_r(area1, MM2), _r(area2, MM2), _r(overlap, MM2), _r(gap), _r(bgap)),
    }
