"""Step 2a: limits of the release parameters, decided in ASP.

``logic/limits.lp`` maps the predicates of S_init (and scene extents) to
``limit(Param, Lo, Hi)`` in integer units; this module runs it and
converts the result to SI units for sampling.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import MultiPoint
from shapely.geometry.polygon import orient

from qsrsim.core import asp
from qsrsim.core.errors import InputError
from qsrsim.core.params import PARAMETERS, UNIT_SCALE
from qsrsim.describe.vocabulary import BOUND_FILES
from qsrsim.world.meshes import shape_mesh
from qsrsim.world.touchdown import outline_edges


@dataclass(frozen=True)
class Limits:
    """Per-parameter limits, integer units (mm, mrad, mm/s, mrad/s).

    lo, hi : (12,) int
    why : {parameter: sorted names of the S_init predicates that bound it}
    lowest : (lo, hi) mm band of object1's lowest point (``lowest_limit/2``
        of limits.lp), or None: z is then drawn in its limit directly
    outline : shapely Polygon (m) the origin's x, y are kept inside
        (object2's surface outline shrunk by ``xy_outline/2``'s margin), or None
    points : (k, 3) object1's hull points (object frame, m), for the height
        of its origin above its lowest point in a sampled orientation
    surface_height : mm, object2's surface height (a support's top, a
        container's rim), or None; stored with datasets for the touchdown
        features of the safe default (:func:`qsrsim.learn.safe.touchdown`)
    surface_outline : (k, 2) float, mm: the convex hull of that surface's xy
        outline, counter-clockwise (simplified to 1 mm), or None; its edges
        give the safe default's ``td_margin``
        (:func:`qsrsim.learn.safe.outline_edges`)
    """

    lo: np.ndarray
    hi: np.ndarray
    why: dict
    lowest: tuple | None = None
    outline: object = None
    points: np.ndarray | None = None
    surface_height: int | None = None
    surface_outline: np.ndarray | None = None

    def sample(self, n: int, seed: int) -> np.ndarray:
        """``n`` release states inside the limits: see :func:`sample_states`."""
        return sample_states(self, n, seed)

    @property
    def si(self) -> np.ndarray:
        """(12, 2) float limits in SI units."""
        return np.column_stack([self.lo, self.hi]) / UNIT_SCALE

    def as_dict(self) -> dict:
        """{parameter: [lo, hi]} in SI units (stored with datasets)."""
        return {p: [float(a), float(b)] for p, (a, b) in zip(PARAMETERS, self.si)}

    def asp_facts(self) -> str:
        return "".join(f"limit({p},{a},{b}).\n" for p, a, b in zip(PARAMETERS, self.lo, self.hi))


def compute_limits(description) -> Limits:
    """Derive the limits from a :class:`qsrsim.describe.example.Description`."""
    symbols = asp.solve(asp.encoding_paths(BOUND_FILES, description.scene.logic),
                        description.facts, description.scene.consts)
    errors = sorted(str(s.arguments[0]) for s in asp.atoms(symbols, "limit_error", 1))
    if errors:
        raise InputError(
            f"{description.scene.path}: no sampling limits for {', '.join(errors)} "
            f"(S_init = {description.s_init}); the bounds of its predicates do not meet")
    found = {str(s.arguments[0]): (s.arguments[1].number, s.arguments[2].number)
             for s in asp.atoms(symbols, "limit", 3)}
    missing = [p for p in PARAMETERS if p not in found]
    if missing:
        raise InputError(f"{description.scene.path}: no limit derived for {', '.join(missing)}")
    why: dict[str, set] = {p: set() for p in PARAMETERS}
    for s in asp.atoms(symbols, "bound", 4):
        why[str(s.arguments[0])].add(str(s.arguments[3]))
    lo = np.array([found[p][0] for p in PARAMETERS])
    hi = np.array([found[p][1] for p in PARAMETERS])
    model = description.model
    lowest = outline = None
    for s in asp.atoms(symbols, "lowest_limit", 2):
        lowest = (s.arguments[0].number, s.arguments[1].number)
    for s in asp.atoms(symbols, "xy_outline", 2):
        margin = s.arguments[1].number / 1000.0
        outline = model.surface.outline.buffer(-margin) if margin else model.surface.outline
        if outline.is_empty:
            raise InputError(f"{description.scene.path}: edge_margin {margin * 1000:g} mm "
                             "leaves nothing of object2's surface to release over")
    for s in asp.atoms(symbols, "xy_interior", 2):
        reach = s.arguments[1].number / 1000.0
        outline = model.surface.interior.buffer(-reach, join_style="mitre")
        if outline.is_empty or outline.geom_type != "Polygon":
            raise InputError(f"{description.scene.path}: {model.object1} reaches "
                             f"{reach * 1000:g} mm from its origin, more than the free floor "
                             f"of {model.object2} leaves room for inside it")
    points = np.asarray(model.hull_points, dtype=float)
    if lowest is not None:
        # z spans what the orientations in the limits need: the lowest
        # point's band plus the origin's height above it (yaw does not
        # change heights)
        rp = _angle_grid(lo[3:5] / 1000.0, hi[3:5] / 1000.0)
        d = _origin_heights(points, rp) * 1000.0
        lo[2] = int(np.floor(lowest[0] + d.min())) - 1
        hi[2] = int(np.ceil(lowest[1] + d.max())) + 1
    return Limits(lo=lo, hi=hi, why={p: sorted(v) for p, v in why.items()},
                  lowest=lowest, outline=outline, points=points,
                  surface_height=int(round(model.surface.height * UNIT_SCALE)),
                  surface_outline=_convex_outline_mm(model.surface.outline
                                                     or model.surface.hull))


def _convex_outline_mm(polygon) -> np.ndarray | None:
    """(k, 2) mm: counter-clockwise vertices of ``polygon``'s convex hull,
    simplified to 1 mm (None when it has no area)."""
    hull = polygon.convex_hull
    if hull.geom_type != "Polygon" or hull.area <= 0:
        return None
    ring = orient(hull.simplify(0.001), sign=1.0).exterior.coords
    return np.asarray(ring, dtype=float)[:-1] * UNIT_SCALE


def _angle_grid(lo, hi, k: int = 101) -> np.ndarray:
    """(k*k, 2) roll, pitch on a grid over [lo, hi] (rad)."""
    r, p = np.meshgrid(np.linspace(lo[0], hi[0], k), np.linspace(lo[1], hi[1], k))
    return np.column_stack([r.ravel(), p.ravel()])


def _origin_heights(points: np.ndarray, roll_pitch: np.ndarray) -> np.ndarray:
    """Height (m) of object1's origin above its lowest point, per roll, pitch.

    The world z of a local point p is row 2 of Ry(pitch) Rx(roll) times p:
    (-sin(pitch), cos(pitch) sin(roll), cos(pitch) cos(roll)) . p
    """
    r, p = roll_pitch[:, 0], roll_pitch[:, 1]
    row = np.column_stack([-np.sin(p), np.cos(p) * np.sin(r), np.cos(p) * np.cos(r)])
    return -(row @ points.T).min(axis=1)


def sample_states(limits: Limits, n: int, seed: int) -> np.ndarray:
    """``n`` release states inside the limits, row i the same for any n > i.

    Every parameter is drawn uniformly inside its limit (:func:`sample`).
    With ``limits.outline``, a row whose x, y fall outside object2's outline
    draws them again (uniformly in the x, y limits, from a generator of its
    own seeded by ``seed`` and the row) until they are inside: uniform over
    the outline.  With ``limits.lowest``, z is the lowest point's height,
    drawn uniformly in that band, plus the origin's height above the lowest
    point in the row's orientation, so no start lies inside object2.
    """
    lim = limits.si
    states = sample(lim, n, seed)
    if limits.outline is not None and n:
        inside = shapely.contains_xy(limits.outline, states[:, 0], states[:, 1])
        for i in np.flatnonzero(~inside):
            rng = np.random.default_rng([seed, int(i), 1])
            for _ in range(10000):
                xy = lim[0:2, 0] + rng.random(2) * (lim[0:2, 1] - lim[0:2, 0])
                if shapely.contains_xy(limits.outline, xy[0], xy[1]):
                    states[i, 0:2] = xy
                    break
    if limits.lowest is not None and limits.points is not None and n:
        span = lim[2, 1] - lim[2, 0]
        u = (states[:, 2] - lim[2, 0]) / span if span > 0 else np.zeros(n)
        lo, hi = limits.lowest[0] / 1000.0, limits.lowest[1] / 1000.0
        z = lo + u * (hi - lo) + _origin_heights(limits.points, states[:, 3:5])
        states[:, 2] = np.clip(z, lim[2, 0], lim[2, 1])
    return states


def sample(limits_si: np.ndarray, n: int, seed: int) -> np.ndarray:
    """``n`` release states drawn uniformly inside the limits.

    limits_si : (12, 2) float
    returns : (n, 12) float; row i is the same for any n > i
    """
    rng = np.random.default_rng(seed)
    u = rng.random((n, len(limits_si)))
    return limits_si[:, 0] + u * (limits_si[:, 1] - limits_si[:, 0])


def clutter_footprints(scene) -> list[np.ndarray]:
    """Per ``[[clutter]]`` body of the scene (the model update), the convex
    hull of its shapes' vertices projected on xy: a list of (k, 2) float
    arrays (mm, counter-clockwise, as :func:`_convex_outline_mm`).  A body
    whose projection has no area is left out.  Clutter is static and placed
    in the world frame, so each shape's mesh placed in its body's frame is
    where the sampled releases meet it."""
    out = []
    for body in scene.clutter:
        xy = np.vstack([np.asarray(shape_mesh(s).vertices)[:, :2] for s in body.shapes])
        ring = _convex_outline_mm(MultiPoint([tuple(p) for p in xy]))
        if ring is not None and len(ring) >= 3:
            out.append(ring)
    return out


def clutter_edges(scene) -> list[list[list[int]]]:
    """Per clutter body, the integer half-planes of its footprint
    (:func:`clutter_footprints`, :func:`qsrsim.learn.safe.outline_edges`):
    what the safe default's ``td_clear`` needs.  Empty without clutter."""
    return [outline_edges(f).tolist() for f in clutter_footprints(scene)]
