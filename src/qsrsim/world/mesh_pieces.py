"""The convex pieces a mesh is made of, and the mass properties of their union.

Object sets often ship a concave object as a set of convex hulls (OBJ
objects or groups, or connected components): :func:`convex_pieces` finds
them, so that the mesh is its own decomposition.  Such pieces may
overlap; :func:`union_mass_properties` counts each point of their union
once.
"""

from __future__ import annotations

import numpy as np

from qsrsim.world.meshes import load_trimesh, shape_mesh

#: a watertight mesh filling less than this share of its convex hull is concave
CONCAVE_FILL = 0.98


#: a piece of a mesh is convex when none of its vertices and triangle
#: centres lies deeper below its convex hull's surface than this share of
#: the piece's largest side (and, when it is watertight, it fills at least
#: CONCAVE_FILL of its hull)
PIECE_TOL = 0.01
#: a mesh of more pieces than this is not a set of hulls (a scene's
#: thousands of triangles soups): it is not split
MAX_PIECES = 256


def _hull_depth(points: np.ndarray) -> tuple[float, float]:
    """Deepest distance (m) of ``points`` below their convex hull's surface,
    and the hull's largest side; (inf, 0) when they span no volume."""
    from scipy.spatial import ConvexHull  # deferred: start-up time
    try:
        hull = ConvexHull(points)
    except Exception:    # flat or too few points
        return float("inf"), 0.0
    planes = hull.equations          # n . x + d <= 0 inside
    depth = -(points @ planes[:, :3].T + planes[:, 3]).max(axis=1)
    return float(depth.max()), float(np.ptp(points, axis=0).max())


def _piece_is_convex(piece) -> bool | None:
    """Whether a piece (trimesh) is convex within PIECE_TOL; None when it
    spans no volume."""
    points = np.vstack([piece.vertices, piece.triangles_center])
    depth, side = _hull_depth(points)
    if side == 0.0 or not np.isfinite(depth):
        return None
    if depth > PIECE_TOL * side:
        return False
    if piece.is_watertight and abs(piece.volume) < CONCAVE_FILL * piece.convex_hull.volume:
        return False
    return True


def _file_pieces(shape) -> list:
    """A mesh file's objects/groups (scaled trimeshes), [] for one."""
    trimesh = load_trimesh()
    if shape.file.suffix.lower() != ".obj":
        return []
    try:
        loaded = trimesh.load(str(shape.file), split_objects=True, split_groups=True,
                              group_material=False, skip_materials=True)
    except Exception:
        return []
    if not isinstance(loaded, trimesh.Scene) or not 2 <= len(loaded.geometry) <= MAX_PIECES:
        return []
    pieces = [g for g in loaded.dump() if len(g.faces)]
    for g in pieces:
        g.apply_scale(shape.scale)
    return pieces


def convex_pieces(shape) -> tuple | None:
    """The convex pieces a mesh file is made of, or None.

    Pieces are the file's objects/groups (OBJ ``o``/``g``), else its
    connected components; they count when there are at least two and each
    is convex within PIECE_TOL (see :func:`_hull_depth`).  Pieces that
    span no volume (a stray flat triangle) are left out.
    """
    candidates = [_file_pieces(shape)]
    mesh = shape_mesh(shape, placed=False)
    labels = load_trimesh().graph.connected_component_labels(mesh.face_adjacency,
                                                          node_count=len(mesh.faces))
    if 2 <= int(labels.max()) + 1 <= MAX_PIECES:
        candidates.append(list(mesh.split(only_watertight=False)))
    for pieces in candidates:
        if len(pieces) < 2:
            continue
        kept = []
        for piece in pieces:
            convex = _piece_is_convex(piece)
            if convex is False:
                kept = None
                break
            if convex:
                kept.append(np.asarray(piece.vertices, float))
        if kept and len(kept) >= 2:
            return tuple(kept)
    return None


#: voxels along the largest side when the union of pieces cannot be built
VOXELS = 120


def union_mass_properties(parts) -> tuple[float, np.ndarray, np.ndarray]:
    """Volume, centre and inertia (density 1, about the centre) of the union
    of convex parts, each point counted once where parts overlap.

    The union is a boolean of the parts' hulls (manifold3d, through
    trimesh); when that fails, a voxel grid of VOXELS cells along the
    largest side stands in (error of the order of one cell).
    """
    trimesh = load_trimesh()
    hulls = [trimesh.convex.convex_hull(p) for p in parts]
    try:
        union = trimesh.boolean.union(hulls, engine="manifold")
        if union.is_watertight and union.volume > 0:
            mp = union.mass_properties
            return float(mp["volume"]), np.asarray(mp["center_mass"]), \
                np.asarray(mp["inertia"])
    except Exception:   # manifold3d missing or a degenerate hull
        pass
    return _voxel_mass_properties(hulls)


def _voxel_mass_properties(hulls) -> tuple[float, np.ndarray, np.ndarray]:
    lo = np.min([h.bounds[0] for h in hulls], axis=0)
    hi = np.max([h.bounds[1] for h in hulls], axis=0)
    pitch = float((hi - lo).max()) / VOXELS
    axes = [lo[k] + pitch * (np.arange(max(int(np.ceil((hi[k] - lo[k]) / pitch)), 1)) + 0.5)
            for k in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    inside = np.zeros(len(grid), bool)
    for h in hulls:
        eq = np.column_stack([h.face_normals, -(h.face_normals * h.triangles[:, 0]).sum(1)])
        inside |= (grid @ eq[:, :3].T + eq[:, 3]).max(axis=1) <= 0
    pts = grid[inside]
    cell = pitch ** 3
    V = cell * len(pts)
    C = pts.mean(axis=0)
    d = pts - C
    second = cell * (d.T @ d) + V * pitch ** 2 / 12 * np.eye(3)   # each cell's own
    return V, C, np.trace(second) * np.eye(3) - second
