"""Surface markers of the objects, with face labels.

A *marker* is a point on an object's surface with a face label from
:data:`FACES` (the paper's set D).  Object1 gets random surface points
(:func:`object1_markers`); :func:`hull_vertices` keeps those that span
its convex hull.  Object2's markers lie on the boundary of its concerned
surface (:mod:`qsrsim.world.surfaces`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qsrsim.world.meshes import (
    Tol,
    TriangleMesh,
    all_boxes,
    box_mesh,
    boxes_mesh,
    load_trimesh,
    shape_mesh,
)
from qsrsim.world.model import Body, Shape
from qsrsim.world.rotations import euler_to_matrix

FACES = ("top", "bottom", "front", "back", "left", "right", "none")
#: outward unit normal of each named face in object1's local frame
FACE_NORMALS = {
    "top": (0.0, 0.0, 1.0), "bottom": (0.0, 0.0, -1.0),
    "front": (1.0, 0.0, 0.0), "back": (-1.0, 0.0, 0.0),
    "left": (0.0, 1.0, 0.0), "right": (0.0, -1.0, 0.0),
}
_AXES = np.array([FACE_NORMALS[f] for f in FACES[:6]])


def _local_face_labels(shape: Shape, normals: np.ndarray) -> np.ndarray:
    """Face label index (into FACES) of triangles, in the shape's own frame.

    normals : (k, 3) float  unit triangle normals (unplaced shape)
    returns : (k,) int; 6 ('none') for curved surface
    """
    k = len(normals)
    none = np.full(k, 6)
    if shape.type == "sphere":
        return none
    if shape.type in ("cylinder", "half_cylinder"):
        labels = none.copy()
        labels[normals[:, 2] > Tol.AXIS_COS] = 0
        labels[normals[:, 2] < -Tol.AXIS_COS] = 1
        if shape.type == "half_cylinder":
            labels[normals[:, 1] < -Tol.AXIS_COS] = 5  # the flat side faces -y
        return labels
    dots = normals @ _AXES.T  # box and mesh: by normal direction
    best = np.argmax(dots, axis=1)
    return np.where(dots[np.arange(k), best] > Tol.AXIS_COS, best, 6)


def _sample_surface(mesh: TriangleMesh, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Points drawn uniformly on a mesh's surface: the draws of
    ``trimesh.sample.sample_surface`` (same generator, same arithmetic)."""
    weight_cum = np.cumsum(mesh.area_faces)
    random = np.random.default_rng(seed).random
    face_pick = random(count) * weight_cum[-1]
    face_index = np.searchsorted(weight_cum, face_pick)
    tri_origins = mesh.vertices[mesh.faces[:, 0]]
    tri_vectors = mesh.vertices[mesh.faces[:, 1:]].copy()
    tri_vectors -= np.tile(tri_origins, (1, 2)).reshape((-1, 2, 3))
    tri_origins = tri_origins[face_index]
    tri_vectors = tri_vectors[face_index]
    lengths = random((len(tri_vectors), 2, 1))
    lengths[lengths.sum(axis=1).reshape(-1) > 1.0] -= 1.0
    lengths = np.abs(lengths)
    return (tri_vectors * lengths).sum(axis=1) + tri_origins, face_index


@dataclass(frozen=True)
class Markers:
    """Marker points with face labels.

    points : (n, 3) float, object frame for object1, world for object2
    faces : (n,) int, indices into :data:`FACES`
    """

    points: np.ndarray
    faces: np.ndarray

    def face_names(self) -> list[str]:
        return [FACES[i] for i in self.faces]


def object1_markers(body: Body, seed: int) -> Markers:
    """Surface markers of a released object (object frame).

    ``body.markers`` points are drawn uniformly over the surface of all
    shapes (seeded); each gets the label of the local axis its surface
    normal points along (after the shape's ``rpy``), or ``none`` on curved
    surface.  The eight corners of each box are added with label ``none``.
    """
    boxes = all_boxes(body)
    meshes, labels = [], []
    for shape in body.shapes:
        raw = box_mesh(shape, placed=False) if boxes else shape_mesh(shape, placed=False)
        local = _local_face_labels(shape, raw.face_normals)
        R = euler_to_matrix(shape.rpy)
        normals = raw.face_normals @ R.T
        dots = normals @ _AXES.T
        best = np.argmax(dots, axis=1)
        aligned = dots[np.arange(len(best)), best] > Tol.AXIS_COS
        labels.append(np.where((local != 6) & aligned, best, 6))
        if not boxes:
            meshes.append(shape_mesh(shape))
    face_label = np.concatenate(labels)
    if boxes:
        points, tri = _sample_surface(boxes_mesh(body), body.markers, seed)
    else:
        mesh = load_trimesh().util.concatenate(meshes)
        points, tri = load_trimesh().sample.sample_surface(mesh, body.markers, seed=seed)
    points, faces = np.asarray(points, dtype=float), face_label[tri]
    # The corners of boxes are markers too (label none: a corner faces no
    # single axis), so that the lowest point of a box is measured exactly.
    corners = [(box_mesh(s) if boxes else shape_mesh(s)).vertices
               for s in body.shapes if s.type == "box"]
    if corners:
        corners = np.vstack(corners)
        points = np.vstack([points, corners])
        faces = np.concatenate([faces, np.full(len(corners), 6)])
    return Markers(points=points, faces=faces)


def hull_vertices(points: np.ndarray) -> np.ndarray:
    """Vertices of the 3-D convex hull of marker points.

    The xy projection of a rotated point set has the same convex hull as
    the projection of its 3-D hull vertices, so states are measured with
    these few points only.

    points : (n, 3) float
    returns : (k, 3) float, k <= n
    """
    try:
        from scipy.spatial import ConvexHull  # deferred: start-up time
        return points[ConvexHull(points).vertices]
    except Exception:  # flat or degenerate marker sets
        return points
