"""Object2's concerned surface and the xy relations of object1 to it.

:func:`object2_surface` finds a support's top, or a container's rim,
floor and open interior, and puts markers on their boundaries;
:func:`xy_relations` measures the xy hulls of object1's states against
it (areas and gaps, with shapely).  Nothing here decides a qualitative
predicate: :mod:`qsrsim.world.measure` turns the numbers into integer
facts for the ASP vocabulary.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import MultiPoint, Polygon
from shapely.ops import unary_union

from qsrsim.core.errors import InputError
from qsrsim.world.markers import Markers
from qsrsim.world.meshes import Tol, all_boxes, body_mesh, boxes_mesh
from qsrsim.world.model import Body


class GeometryError(InputError, ValueError):
    """A scene's objects cannot be measured (no top surface, no floor)."""


def _up_surfaces(mesh) -> dict[float, shapely.Geometry]:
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
    hull: shapely.Polygon
    outline: shapely.Polygon | None = None
    interior: shapely.Polygon | None = None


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


def container_interior(mesh, floor: float, floor_geom) -> shapely.Polygon | None:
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
    mesh = boxes_mesh(body) if all_boxes(body) else body_mesh(body)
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


def xy_relations(points: np.ndarray, other: shapely.Polygon) -> np.ndarray:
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
