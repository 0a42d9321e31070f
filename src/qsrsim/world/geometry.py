"""Shapes, surface markers and xy-projection measurements (pure numpy).

A *marker* is a point on an object's surface with a face label from
``FACES`` (the paper's set D).  Object1 gets random surface points;
object2 gets points on the boundary of its concerned surface (a support's
top, a container's rim and floor).  Nothing here decides a qualitative
predicate: functions return numbers that :mod:`qsrsim.world.measure` turns into
integer facts for the ASP vocabulary.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import MultiPoint, Polygon
from shapely.ops import unary_union

from functools import lru_cache
from pathlib import Path

from qsrsim.core.errors import InputError
from qsrsim.world.scene import Body, Shape


class GeometryError(InputError, ValueError):
    """A scene's objects cannot be measured (no top surface, no floor)."""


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


FACES = ("top", "bottom", "front", "back", "left", "right", "none")
#: outward unit normal of each named face in object1's local frame
FACE_NORMALS = {
    "top": (0.0, 0.0, 1.0), "bottom": (0.0, 0.0, -1.0),
    "front": (1.0, 0.0, 0.0), "back": (-1.0, 0.0, 0.0),
    "left": (0.0, 1.0, 0.0), "right": (0.0, -1.0, 0.0),
}
_AXES = np.array([FACE_NORMALS[f] for f in FACES[:6]])


# ----------------------------------------------------------------------
# rotations (pybullet conventions: quaternion x, y, z, w; Euler = extrinsic
# rotations about x, then y, then z)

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


# ----------------------------------------------------------------------
# shapes as meshes

#: loggers of the model-file libraries: their parser messages ("Unsupported
#: version '0.0' ... Using different parsing approach.", a missing
#: material) say nothing a user of qsrsim can act on, and qsrsim reports
#: what matters about a model as its own one-line errors and warnings
LIBRARY_LOGGERS = ("yourdfpy", "trimesh", "lxml")


def quiet_libraries() -> None:
    """Keep the log output of the model-file libraries off the terminal."""
    import logging
    for name in LIBRARY_LOGGERS:
        logger = logging.getLogger(name)
        if not logger.handlers:
            logger.addHandler(logging.NullHandler())
        logger.propagate = False


def _trimesh():
    """trimesh, imported on first use: scenes made of boxes never need it
    on the way to a dataset (it takes about half a second to import)."""
    quiet_libraries()
    import trimesh
    return trimesh


def read_mesh(path) -> "trimesh.Trimesh":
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
def _read_mesh(path: str, mtime: int, size: int) -> "trimesh.Trimesh":
    trimesh = _trimesh()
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


def shape_mesh(shape: Shape, placed: bool = True) -> "trimesh.Trimesh":
    """Triangle mesh of one shape, in its object's frame when ``placed``."""
    trimesh = _trimesh()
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


def body_mesh(body: Body) -> "trimesh.Trimesh":
    """All shapes of a body in one mesh (object frame)."""
    return _trimesh().util.concatenate([shape_mesh(s) for s in body.shapes])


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


def _box_mesh(shape: Shape, placed: bool = True) -> TriangleMesh:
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


def _boxes_mesh(body: Body) -> TriangleMesh:
    """All (box) shapes of a body in one mesh, as :func:`body_mesh` concatenates them."""
    meshes = [_box_mesh(s) for s in body.shapes]
    offsets = np.cumsum([0] + [len(m.vertices) for m in meshes[:-1]])
    return TriangleMesh(np.vstack([m.vertices for m in meshes]),
                        np.vstack([m.faces + o for m, o in zip(meshes, offsets)]),
                        np.vstack([m.face_normals for m in meshes]))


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
        raw = _box_mesh(shape, placed=False) if boxes else shape_mesh(shape, placed=False)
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
        points, tri = _sample_surface(_boxes_mesh(body), body.markers, seed)
    else:
        mesh = _trimesh().util.concatenate(meshes)
        points, tri = _trimesh().sample.sample_surface(mesh, body.markers, seed=seed)
    points, faces = np.asarray(points, dtype=float), face_label[tri]
    # The corners of boxes are markers too (label none: a corner faces no
    # single axis), so that the lowest point of a box is measured exactly.
    corners = [(_box_mesh(s) if boxes else shape_mesh(s)).vertices
               for s in body.shapes if s.type == "box"]
    if corners:
        corners = np.vstack(corners)
        points = np.vstack([points, corners])
        faces = np.concatenate([faces, np.full(len(corners), 6)])
    return Markers(points=points, faces=faces)


def _up_surfaces(mesh) -> dict[float, "shapely.Geometry"]:
    """Upward-facing horizontal surfaces of a mesh, grouped by height.

    returns : {height (m): union of the xy projections of its triangles}
    """
    up = mesh.face_normals[:, 2] > Tol.UP_COS
    tris = mesh.triangles[up]
    if len(tris) == 0:
        return {}
    heights = tris[:, :, 2].mean(axis=1)
    order = np.argsort(-heights)
    groups: dict[float, list] = {}
    current = None
    for i in order:
        h = heights[i]
        if current is None or current - h > Tol.HEIGHT:
            current = h
            groups[current] = []
        groups[current].append(Polygon(tris[i][:, :2]))
    # grown by 1 nm to fuse triangles that share an edge up to rounding,
    # then shrunk back; mitred joins keep the corners (round ones cost about
    # 2.5 ms per triangle and differ by some 1e-11 m)
    return {h: shapely.buffer(unary_union(shapely.buffer(polys, 1e-9, join_style="mitre")),
                              -1e-9, join_style="mitre")
            for h, polys in groups.items()}


def _boundary_points(geom, n: int, z: float) -> np.ndarray:
    """``n`` points on the outer boundary of ``geom`` at height ``z``.

    The ring's corners come first (so the hull of the markers is the hull
    of the surface), the rest evenly spaced along the ring.

    returns : (n, 3) float
    """
    if geom.geom_type == "MultiPolygon":
        geom = max(geom.geoms, key=lambda g: g.area)
    ring = geom.exterior.simplify(1e-6)
    corners = np.array(ring.coords[:-1])
    if len(corners) >= n:
        pts = corners[np.linspace(0, len(corners) - 1, n).astype(int)]
    else:
        d = np.linspace(0.0, ring.length, n - len(corners), endpoint=False)
        spaced = np.array([ring.interpolate(t).coords[0] for t in d])
        pts = np.vstack([corners, spaced])
    return np.column_stack([pts, np.full(len(pts), z)])


@dataclass(frozen=True)
class Surface:
    """Object2's concerned surface, measured once per scene model.

    markers : boundary markers (world frame)
    height : top surface height (support) or rim height (container), m
    floor : inner floor height of a container (None for a support), m
    hull : shapely Polygon, convex hull of the xy projection of the rim/top
    outline : shapely Polygon, the real xy outline of a support's top (holes
        filled), or of a container's rim hull
    interior : shapely Polygon, a container's free floor: the floor's outline
        less the xy projections of the walls above it (what is open between
        floor and rim), or None
    """

    markers: Markers
    height: float
    floor: float | None
    hull: "shapely.Polygon"
    outline: "shapely.Polygon | None" = None
    interior: "shapely.Polygon | None" = None


#: a triangle whose normal's z exceeds this faces up enough to be floor
FLOOR_COS = 0.5
#: height (m) above the lowest inner point still counted as a curved floor
FLOOR_BAND = 0.005


def _container_surfaces(body: Body, mesh, surfaces: dict):
    """Rim height and outline, floor height and outline of a container.

    The rim is the highest upward-facing face set when it lies at the top
    of the container (the tops of its walls); otherwise (walls with no
    flat top, a bowl's edge) it is the top of the mesh, its outline the
    hull of the vertices there.  The floor is the largest upward-facing
    face set below the rim inside the rim's outline; a curved one (a bowl)
    is the upward-facing surface within FLOOR_BAND of the lowest inner
    point.  Raises GeometryError naming what is missing.
    """
    zmax = float(mesh.vertices[:, 2].max())
    heights = sorted(surfaces, reverse=True)
    if heights and zmax - heights[0] <= 2 * Tol.HEIGHT:
        top_h, top = heights[0], surfaces[heights[0]]
        below = heights[1:]
    else:
        near = mesh.vertices[mesh.vertices[:, 2] >= zmax - 2 * Tol.HEIGHT][:, :2]
        top_h, top = zmax, MultiPoint(near).convex_hull
        below = heights
        if top.geom_type != "Polygon":
            raise GeometryError(f"container {body.name!r}: its top edge has no area in xy, so "
                             "no rim can be found")
    rim_hull = MultiPoint(np.asarray(
        top.exterior.coords if top.geom_type == "Polygon" else
        [c for g in top.geoms for c in g.exterior.coords])).convex_hull
    inside = [h for h in below if h < top_h - Tol.HEIGHT
              and surfaces[h].intersection(rim_hull).area > 0.25 * surfaces[h].area]
    if inside:
        floor = max(inside, key=lambda h: surfaces[h].area)
        return top_h, top, floor, surfaces[floor]
    # a curved floor: the lowest upward-facing triangles inside the rim
    up = mesh.face_normals[:, 2] > FLOOR_COS
    tris = mesh.triangles[up]
    if len(tris):
        centre = tris.mean(axis=1)
        import shapely
        keep = shapely.contains_xy(rim_hull, centre[:, 0], centre[:, 1]) \
            & (centre[:, 2] < top_h - 2 * FLOOR_BAND)
        tris = tris[keep]
    if len(tris) == 0:
        raise GeometryError(f"container {body.name!r} has no floor below its rim (expected "
                            "upward-facing inner surface below the top of its walls; "
                            "or use kind = \"support\")")
    low = tris[:, :, 2].min()
    band = tris[tris[:, :, 2].max(axis=1) <= low + FLOOR_BAND]
    if len(band) == 0:
        band = tris[np.argsort(tris[:, :, 2].mean(axis=1))[:1]]
    geom = MultiPoint(band[:, :, :2].reshape(-1, 2)).convex_hull
    if geom.geom_type != "Polygon":
        geom = geom.buffer(1e-3)
    return top_h, top, float(low), geom


def container_interior(mesh, floor: float, floor_geom) -> "shapely.Polygon | None":
    """The open part of a container's floor (xy, m), see :class:`Surface`.

    The walls are the triangles that face sideways or down (normal z below
    FLOOR_COS) and reach higher than 2 mm above the floor; what of the
    floor's outline their xy projections leave free is the interior (its
    largest piece).  Walls that lean inwards thus narrow it to their
    overhang; walls that lean outwards leave the floor whole.
    """
    tris = mesh.triangles
    wall = (mesh.face_normals[:, 2] < FLOOR_COS) & (tris[:, :, 2].max(axis=1) > floor + 2e-3)
    walls = [Polygon(t[:, :2]) for t in tris[wall]]
    walls = [w for w in walls if w.is_valid and w.area > 0]
    free = floor_geom if not walls else floor_geom.difference(
        unary_union(shapely.buffer(walls, 1e-9, join_style="mitre")))
    if free.is_empty:
        return None
    if free.geom_type == "MultiPolygon" or free.geom_type == "GeometryCollection":
        polys = [g for g in getattr(free, "geoms", []) if g.geom_type == "Polygon"]
        if not polys:
            return None
        free = max(polys, key=lambda g: g.area)
    return free if free.geom_type == "Polygon" and free.area > 0 else None


def object2_surface(body: Body) -> Surface:
    """Markers on the boundary of object2's concerned surface (world frame).

    A support's surface is its highest upward-facing face set (a table
    top).  A container's rim and floor: see :func:`_container_surfaces`.
    """
    mesh = _boxes_mesh(body) if all_boxes(body) else body_mesh(body)
    surfaces = _up_surfaces(mesh)
    n = body.markers
    if body.kind == "container":
        top_h, top, floor, floor_geom = _container_surfaces(body, mesh, surfaces)
        n_rim = n // 2
        rim = _boundary_points(top, n_rim, top_h)
        fl = _boundary_points(floor_geom, n - n_rim, floor)
        markers = Markers(points=np.vstack([rim, fl]),
                          faces=np.concatenate([np.zeros(n_rim, int), np.ones(n - n_rim, int)]))
        pts = rim
        interior = container_interior(mesh, floor, floor_geom)
    else:
        interior = None
        if not surfaces:
            raise GeometryError(f"object2 {body.name!r} has no upward-facing surface "
                                "(nothing to release over; check its shapes and their rpy)")
        top_h = max(surfaces)
        top = surfaces[top_h]
        pts = _boundary_points(top, n, top_h)
        markers = Markers(points=pts, faces=np.zeros(n, dtype=int))
        floor = None
    hull = MultiPoint(pts[:, :2]).convex_hull
    outline = hull
    if body.kind == "support":
        biggest = max(top.geoms, key=lambda g: g.area) if top.geom_type == "MultiPolygon" else top
        outline = Polygon(biggest.exterior)
    return Surface(markers=markers, height=float(top_h), floor=floor, hull=hull,
                   outline=outline, interior=interior)


# ----------------------------------------------------------------------
# measurements of xy projections

def hull_vertices(points: np.ndarray) -> np.ndarray:
    """Vertices of the 3-D convex hull of marker points.

    The xy projection of a rotated point set has the same convex hull as
    the projection of its 3-D hull vertices, so states are measured with
    these few points only.

    points : (n, 3) float
    returns : (k, 3) float, k <= n
    """
    try:
        from scipy.spatial import ConvexHull
        return points[ConvexHull(points).vertices]
    except Exception:  # flat or degenerate marker sets
        return points


def xy_relations(points: np.ndarray, other: "shapely.Polygon") -> np.ndarray:
    """Areas and distances between the xy hull of each point set and ``other``.

    Vectorised with shapely's array functions.  A hull strictly inside
    ``other`` (``contains_properly``, on ``other`` prepared) overlaps it by
    its own area: shapely's intersection would return the same polygon,
    whose area differs from the hull's by rounding only (below 1e-18 m^2
    on the die's starts), so only the other hulls are intersected.

    points : (k, n, 2) float  x, y of object1's hull points, per state
    other : shapely Polygon  object2's xy hull
    returns : (k, 5) float  area of the hull, area of ``other``, overlap
        area, gap between the hulls, gap between their boundaries (m, m^2)
    """
    k = points.shape[0]
    hulls = shapely.convex_hull(shapely.multipoints(points))
    out = np.empty((k, 5))
    out[:, 0] = shapely.area(hulls)
    out[:, 1] = other.area
    shapely.prepare(other)
    inside = shapely.contains_properly(other, hulls)
    out[:, 2] = out[:, 0]
    if not inside.all():
        out[~inside, 2] = shapely.area(shapely.intersection(hulls[~inside], other))
    out[:, 3] = shapely.distance(hulls, other)
    polygon = shapely.get_type_id(hulls) == 3
    rims = np.where(polygon, shapely.boundary(hulls), hulls)  # a flat hull is its own rim
    out[:, 4] = shapely.distance(rims, other.exterior)
    return out
