"""Rotations in pybullet's conventions: matrices, quaternions, Euler angles.

Quaternions are (x, y, z, w); Euler angles are pybullet's: extrinsic
rotations about x, then y, then z (roll, pitch, yaw).  Pure numpy.
"""

from __future__ import annotations

import numpy as np


def euler_to_matrix(rpy) -> np.ndarray:
    """Rotation matrix of pybullet Euler angles.

    rpy : (3,) float  roll, pitch, yaw (rad)
    returns : (3, 3) float, ``Rz(yaw) @ Ry(pitch) @ Rx(roll)``
    """
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def quat_to_matrices(q: np.ndarray) -> np.ndarray:
    """Rotation matrices of quaternions (normalised first).

    q : (k, 4) float  x, y, z, w
    returns : (k, 3, 3) float
    """
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    x, y, z, w = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], 1)


def quat_to_matrix(q) -> np.ndarray:
    """Rotation matrix of a quaternion: q (4,) x y z w -> (3, 3)."""
    return quat_to_matrices(np.asarray(q, dtype=float)[None])[0]


def matrices_to_euler(R: np.ndarray) -> np.ndarray:
    """Inverse of :func:`euler_to_matrix` (pitch in [-pi/2, pi/2]).

    R : (k, 3, 3) float
    returns : (k, 3) float roll, pitch, yaw (rad); in gimbal lock the
    rotation about z is all put into yaw
    """
    r20 = R[:, 2, 0]
    pitch = np.arcsin(np.clip(-r20, -1.0, 1.0))
    regular = np.abs(r20) < 1 - 1e-9
    roll = np.where(regular, np.arctan2(R[:, 2, 1], R[:, 2, 2]), 0.0)
    yaw = np.where(regular, np.arctan2(R[:, 1, 0], R[:, 0, 0]),
                   np.arctan2(-R[:, 0, 1], R[:, 1, 1]))
    return np.column_stack([roll, pitch, yaw])


def matrix_to_euler(R) -> np.ndarray:
    """:func:`matrices_to_euler` of one matrix: (3, 3) -> (3,)."""
    return matrices_to_euler(np.asarray(R, dtype=float)[None])[0]


def euler_to_quat(rpy) -> np.ndarray:
    """Quaternion (x, y, z, w) of pybullet Euler angles (as getQuaternionFromEuler)."""
    r, p, y = np.asarray(rpy, dtype=float) / 2.0
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    ])
