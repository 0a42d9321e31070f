"""Shapes as triangle meshes: mesh files, trimesh meshes and boxes.

:func:`read_mesh` reads a mesh file (checked, cached); :func:`shape_mesh`
and :func:`body_mesh` build the trimesh mesh of a shape or a body, in the
object's frame.  trimesh is imported on first use (:func:`load_trimesh`):
a scene made of boxes is measured with :func:`box_mesh` and
:func:`boxes_mesh`, the same triangles bit for bit without trimesh.
:class:`Tol` holds the geometric tolerances of the world.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from qsrsim.world.library_logs import quiet_libraries
from qsrsim.world.model import Body, Shape
from qsrsim.world.rotations import euler_to_matrix

if TYPE_CHECKING:
    import trimesh


class Tol:
    """Geometric tolerances, kept in one place."""

    #: cosine above which a surface normal counts as along a local axis
    AXIS_COS = np.cos(np.radians(3.0))
    #: normal z above which a triangle counts as facing up
    UP_COS = np.cos(np.radians(3.0))
    #: heights (m) closer than this belong to one horizontal surface
    HEIGHT = 1e-3
    #: sections used to tessellate round primitives
    SECTIONS = 48


def load_trimesh():
    """The trimesh module, imported on first use: scenes made of boxes never
    need it on the way to a dataset (it takes about half a second to
    import); its log output is quieted first."""
    quiet_libraries()
    import trimesh  # deferred: start-up time
    return trimesh


def read_mesh(path) -> trimesh.Trimesh:
    """A mesh file (OBJ/STL) as a triangle mesh, a fresh copy each call.

    Raises
    ------
    ValueError
        Naming what is wrong: the file does not parse as a mesh, has no
        triangles, has non-finite vertices, or is flat.
    """
    path = Path(path)
    st = path.stat()
    return _read_mesh(str(path), st.st_mtime_ns, st.st_size).copy()


@lru_cache(maxsize=32)
def _read_mesh(path: str, mtime: int, size: int) -> trimesh.Trimesh:
    trimesh = load_trimesh()
    try:
        # trimesh may raise anything on a damaged file (even an ImportError
        # of an optional decoder for binary noise in an .stl)
        mesh = trimesh.load(path, force="mesh")
    except ImportError:   # trimesh guessing a text encoding for binary noise
        raise ValueError("not a readable mesh (neither binary nor text STL/OBJ that "
                         "trimesh can parse)") from None
    except Exception as exc:  # noqa: BLE001 - every failure is the file's
        raise ValueError(f"not a readable mesh ({type(exc).__name__}: "
                         f"{' '.join(str(exc).split())[:120]})") from None
    if (not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0) and size > 0 \
            and path.lower().endswith(".stl"):
        # bytes that decode as text with no facet (whether trimesh can guess
        # a text encoding depends on the optional charset packages installed)
        raise ValueError("not a readable mesh (neither binary nor text STL/OBJ that "
                         "trimesh can parse)")
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ValueError("the mesh has no triangles (empty or not a mesh file)")
    if not np.all(np.isfinite(mesh.vertices)):
        raise ValueError("the mesh has non-finite vertex coordinates")
    if np.min(mesh.extents) <= 0:
        raise ValueError(f"the mesh is flat (extents {np.round(mesh.extents, 6).tolist()}); "
                         "a solid is expected")
    return mesh


def shape_mesh(shape: Shape, placed: bool = True) -> trimesh.Trimesh:
    """Triangle mesh of one shape, in its object's frame when ``placed``."""
    trimesh = load_trimesh()
    if shape.type == "box":
        mesh = trimesh.creation.box(extents=shape.size)
    elif shape.type == "cylinder":
        mesh = trimesh.creation.cylinder(radius=shape.radius, height=shape.length,
                                         sections=Tol.SECTIONS)
    elif shape.type == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=shape.radius)
    elif shape.type == "half_cylinder":
        angles = np.linspace(0.0, np.pi, Tol.SECTIONS // 2 + 1)
        ring = np.column_stack([shape.radius * np.cos(angles), shape.radius * np.sin(angles)])
        h = shape.length / 2.0
        pts = np.vstack([np.column_stack([ring, np.full(len(ring), -h)]),
                         np.column_stack([ring, np.full(len(ring), h)])])
        mesh = trimesh.convex.convex_hull(pts)  # the half slab is convex
    else:
        mesh = read_mesh(shape.file)
        mesh.apply_scale(shape.scale)
    if placed:
        T = np.eye(4)
        T[:3, :3] = euler_to_matrix(shape.rpy)
        T[:3, 3] = shape.offset
        mesh.apply_transform(T)
    return mesh


def body_mesh(body: Body) -> trimesh.Trimesh:
    """All shapes of a body in one mesh (object frame)."""
    return load_trimesh().util.concatenate([shape_mesh(s) for s in body.shapes])


# ----------------------------------------------------------------------
# boxes without trimesh: the same triangles, bit for bit

#: the unit cube of ``trimesh.creation.box`` (corners of [0, 1]^3, its
#: triangles and their normals, in trimesh's order), so that the meshes of
#: boxes (and the markers sampled on them) equal trimesh's exactly; a test
#: compares them with trimesh
_BOX_CORNERS = np.array([[0, 0, 0], [0, 0, 1], [0, 1, 0], [0, 1, 1],
                         [1, 0, 0], [1, 0, 1], [1, 1, 0], [1, 1, 1]], dtype=np.float64)
_BOX_FACES = np.array([[1, 3, 0], [4, 1, 0], [0, 3, 2], [2, 4, 0], [1, 7, 3], [5, 1, 4],
                       [5, 7, 1], [3, 7, 2], [6, 4, 2], [2, 7, 6], [6, 5, 4], [7, 5, 6]],
                      dtype=np.int64)
_BOX_NORMALS = np.array([[-1, 0, 0], [0, -1, 0], [-1, 0, 0], [0, 0, -1], [0, 0, 1],
                         [0, -1, 0], [0, 0, 1], [0, 1, 0], [0, 0, -1], [0, 1, 0],
                         [1, 0, 0], [1, 0, 0]], dtype=np.float64)


@dataclass
class TriangleMesh:
    """The few mesh values the measurements read (a box's, or boxes')."""

    vertices: np.ndarray          # (v, 3) float
    faces: np.ndarray             # (f, 3) int
    face_normals: np.ndarray      # (f, 3) float, unit

    @property
    def triangles(self) -> np.ndarray:
        return self.vertices[self.faces]

    @property
    def area_faces(self) -> np.ndarray:
        """Triangle areas, computed as trimesh computes them."""
        tri = self.triangles
        vectors = tri[:, 1:, :] - tri[:, :2, :]
        crosses = np.cross(vectors[:, 0], vectors[:, 1])
        return np.sqrt((crosses ** 2).sum(axis=1)) / 2.0


def all_boxes(body: Body) -> bool:
    """Whether every shape of ``body`` is a box (no trimesh needed)."""
    return bool(body.shapes) and all(s.type == "box" for s in body.shapes)


def box_mesh(shape: Shape, placed: bool = True) -> TriangleMesh:
    """A box's mesh as :func:`shape_mesh` builds it, without trimesh."""
    vertices = _BOX_CORNERS.copy()
    vertices -= 0.5
    vertices *= np.asarray(shape.size, dtype=np.float64)
    normals = _BOX_NORMALS.copy()
    if placed:
        T = np.eye(4)
        T[:3, :3] = euler_to_matrix(shape.rpy)
        T[:3, 3] = shape.offset
        # as trimesh's apply_transform: no change for (nearly) the identity,
        # else the homogeneous product, and normals turned by the rotation
        if float(np.ptp(T - np.eye(4))) >= 1e-8 and np.abs(T - np.eye(4)).max() >= 1e-8:
            stack = np.column_stack((vertices, np.ones(len(vertices))))
            vertices = np.dot(T, stack.T).T[:, :3]
            if not float(np.ptp(T[:3, :3] - np.eye(3))) < 1e-6:
                turned = normals @ T[:3, :3].T
                normals = turned / np.linalg.norm(turned, axis=1, keepdims=True)
    return TriangleMesh(np.ascontiguousarray(vertices), _BOX_FACES.copy(), normals)


def boxes_mesh(body: Body) -> TriangleMesh:
    """All (box) shapes of a body in one mesh, as :func:`body_mesh` concatenates them."""
    meshes = [box_mesh(s) for s in body.shapes]
    offsets = np.cumsum([0] + [len(m.vertices) for m in meshes[:-1]])
    return TriangleMesh(np.vstack([m.vertices for m in meshes]),
                        np.vstack([m.faces + o for m, o in zip(meshes, offsets)]),
                        np.vstack([m.face_normals for m in meshes]))
