"""The touchdown functions beside their ASP twins (``logic/touchdown.lp``).

A thrown object's outcome depends on where it comes down.  The safe
default's boxes (:mod:`qsrsim.learn.boxes`) may bound four derived
features of a release state besides its twelve parameters: the touchdown
point ``td_x, td_y`` (where the release point, flying free, comes down
through the height of object2's surface), ``td_margin`` (how far inside
the surface's convex outline it lies) and ``td_clear`` (how far outside
the nearest clutter footprint).  Each function here computes in integer
arithmetic exactly what a rule of ``logic/touchdown.lp`` (or, for the
outline's centre, ``logic/repair.lp``) computes in clingo, and its
docstring names that rule, so that a box may bound the features like any
parameter and Python and ASP agree on every integer state.  The range
functions (``*_fits``) give the ``safe_feature_limit/6`` facts and refuse
a feature whose terms could pass clingo's 32-bit integers.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["TOUCHDOWN_FEATURES", "MARGIN_FEATURE", "CLEAR_FEATURE", "ASP_INT_MAX",
           "touchdown", "outline_edges", "touchdown_margin", "touchdown_clearance",
           "outline_centre", "touchdown_fits", "margin_fits", "clearance_fits",
           "int_triples", "check_touchdown"]

TOUCHDOWN_FEATURES = ("td_x", "td_y")
"""Names of the two touchdown features (mm), after the twelve parameters
(``feature_value(K,A,O1,O2,td_x,X)`` of ``logic/touchdown.lp``)."""

MARGIN_FEATURE = "td_margin"
"""Name of the third derived feature (mm), after ``td_x, td_y``: how far
inside object2's outline the touchdown point lies."""

CLEAR_FEATURE = "td_clear"
"""Name of the fourth derived feature (mm), after ``td_margin``: how far
outside the nearest clutter footprint the touchdown point lies."""

ASP_INT_MAX = 2 ** 31 - 1
"""clingo's integers are 32-bit: touchdown terms must stay below this."""


def _isqrt(d: np.ndarray) -> np.ndarray:
    """Exact floor square root of non-negative int64 values (< 2**52).

    Twin of ``isqrt(D,R)`` of ``logic/touchdown.lp`` (Newton's iteration
    there, ``isqrt_step/3``); the same integer.
    """
    d = np.asarray(d, dtype=np.int64)
    r = np.floor(np.sqrt(d.astype(np.float64))).astype(np.int64)
    r = np.where(r * r > d, r - 1, r)
    return np.where((r + 1) * (r + 1) <= d, r + 1, r)


def _tdiv(a: np.ndarray, b: int) -> np.ndarray:
    """Integer division truncating toward zero (clingo's ``/``), ``b > 0``."""
    a = np.asarray(a, dtype=np.int64)
    return np.sign(a) * (np.abs(a) // b)


def touchdown(X, height: int, gravity: int) -> np.ndarray:
    """Where the release point, flying free, comes down through ``height``.

    Twin of ``td_fall/5``, ``td_time/5`` and ``td_point/6`` of
    ``logic/touchdown.lp``.

    X : (n, 12) int
        Release states in integer units (mm, mrad, mm/s, mrad/s).
    height : int
        Height of object2's surface (mm): a support's top, a container's rim.
    gravity : int
        Magnitude of the gravity (mm/s²), > 0.

    Returns (n, 2) int64 ``td_x, td_y`` (mm).  With ``dz = z - height`` and
    ``D = vz² + 2 g dz``, the fall takes ``T = 1000 (vz + isqrt(D)) // g``
    ms (``T = 0`` when the release is not above the height), and
    ``td = (x, y) + trunc((vx, vy) T / 1000)``.  ``logic/touchdown.lp``
    computes the same integers (the square root by Newton's iteration).
    """
    X = np.atleast_2d(np.asarray(X, dtype=np.int64))
    g = int(gravity)
    dz = X[:, 2] - int(height)
    d = X[:, 8] * X[:, 8] + 2 * g * dz
    above = dz > 0
    r = _isqrt(np.where(above, d, 0))
    t = np.where(above, (1000 * (X[:, 8] + r)) // g, 0)
    return np.column_stack([X[:, 0] + _tdiv(X[:, 6] * t, 1000),
                            X[:, 1] + _tdiv(X[:, 7] * t, 1000)])


def outline_edges(vertices) -> np.ndarray:
    """Integer half-planes of a convex outline, for :func:`touchdown_margin`.

    They become the facts ``safe_outline_edge(A,O1,O2,E,EA,EB,EC)`` that
    ``logic/touchdown.lp`` reads (and ``safe_clutter_edge/8``, in the same
    convention, for a clutter footprint).

    vertices : (k, 2) float
        The outline's vertices (mm) in counter-clockwise order, k >= 3, not
        repeating the first.
    returns : (k, 3) int64
        Per edge ``a, b, c``: ``(a, b)`` its inward unit normal times 1000,
        rounded, and ``c = a x0 + b y0`` at its first vertex rounded to the
        mm, so that ``(a x + b y - c) / 1000`` is about the distance (mm) of
        ``(x, y)`` inside that edge.  Edges shorter than 1 mm are dropped.
    """
    v = np.rint(np.asarray(vertices, dtype=np.float64)).astype(np.int64)
    d = np.roll(v, -1, axis=0) - v
    length = np.hypot(d[:, 0], d[:, 1])
    keep = length >= 1.0
    v, d, length = v[keep], d[keep], length[keep]
    a = np.rint(-1000.0 * d[:, 1] / length).astype(np.int64)
    b = np.rint(1000.0 * d[:, 0] / length).astype(np.int64)
    return np.column_stack([a, b, a * v[:, 0] + b * v[:, 1]])


def touchdown_margin(td, edges) -> np.ndarray:
    """How far inside the outline each touchdown point lies (mm).

    Twin of ``td_edge_distance/6`` and ``feature_value(K,A,O1,O2,td_margin,M)``
    of ``logic/touchdown.lp``.

    td : (n, 2) int
        Touchdown points (:func:`touchdown`), mm.
    edges : (m, 3) int
        The outline's half-planes (:func:`outline_edges`).
    returns : (n,) int64
        ``min`` over the edges of ``trunc((a x + b y - c) / 1000)``: about
        the distance to the nearest edge inside, negative outside.
        ``logic/touchdown.lp`` computes the same integers.
    """
    return _tdiv(_edge_values(td, edges), 1000).min(axis=1)


def touchdown_clearance(td, clutter) -> np.ndarray:
    """How far outside the nearest clutter footprint each touchdown point lies (mm).

    Twin of ``td_clutter_edge_distance/7``, ``td_clutter_clearance/6`` and
    ``feature_value(K,A,O1,O2,td_clear,M)`` of ``logic/touchdown.lp``.

    td : (n, 2) int
        Touchdown points (:func:`touchdown`), mm.
    clutter : list of (m_c, 3) int
        Per clutter body, the half-planes of its footprint
        (:func:`outline_edges`: inward normals, positive inside).
    returns : (n,) int64
        ``min`` over the bodies of ``max`` over its edges of
        ``trunc((c - a x - b y) / 1000)``: per body about the distance to
        the farthest edge line the point lies beyond (positive outside the
        footprint, negative inside), then the nearest body.
        ``logic/touchdown.lp`` computes the same integers.
    """
    n = np.atleast_2d(np.asarray(td)).shape[0]
    out = np.full(n, np.iinfo(np.int64).max, dtype=np.int64)
    for edges in clutter:
        out = np.minimum(out, _tdiv(-_edge_values(td, edges), 1000).max(axis=1))
    return out


def _edge_values(points, edges) -> np.ndarray:
    """(n, m) int64 ``a x + b y - c`` of each point (n, 2) for each edge (m, 3):
    the term ``EA*X + EB*Y - EC`` of ``td_edge_distance/6`` before its
    division."""
    p = np.atleast_2d(np.asarray(points, dtype=np.int64))
    e = np.asarray(edges, dtype=np.int64)
    return p[:, :1] * e[None, :, 0] + p[:, 1:2] * e[None, :, 1] - e[None, :, 2]


def outline_centre(edges) -> list[int]:
    """The centroid (mm, rounded) of the convex outline given by its half-planes.

    It becomes the fact ``safe_outline_centre(A,O1,O2,X,Y)`` that
    ``logic/repair.lp`` reads (``centre_edge_distance/5``,
    ``margin_point/6``).

    edges : (m, 3) int, in the order of :func:`outline_edges`
        (counter-clockwise).
    returns : [x, y]: the area centroid of the polygon whose vertices are
        where consecutive edges' lines meet.  ``logic/repair.lp`` moves a
        touchdown point towards it to bring it inside the outline.
    """
    e = np.asarray(edges, dtype=np.float64)
    prev = np.roll(e, 1, axis=0)
    det = prev[:, 0] * e[:, 1] - e[:, 0] * prev[:, 1]
    ok = np.abs(det) > 1e-9
    prev, cur, det = prev[ok], e[ok], det[ok]
    vx = (prev[:, 2] * cur[:, 1] - cur[:, 2] * prev[:, 1]) / det
    vy = (prev[:, 0] * cur[:, 2] - cur[:, 0] * prev[:, 2]) / det
    nx, ny = np.roll(vx, -1), np.roll(vy, -1)
    cross = vx * ny - nx * vy
    area = cross.sum() / 2.0
    if abs(area) < 1e-9:
        return [int(round(vx.mean())), int(round(vy.mean()))]
    cx = ((vx + nx) * cross).sum() / (6.0 * area)
    cy = ((vy + ny) * cross).sum() / (6.0 * area)
    return [int(round(cx)), int(round(cy))]


def margin_fits(td_ranges, edges):
    """The range of ``td_margin`` over the touchdown box, or None on overflow.

    The ``safe_feature_limit(A,O1,O2,td_margin,Lo,Hi)`` fact of
    ``logic/touchdown.lp``, and its guard: every ``td_edge_distance/6``
    term stays inside 32 bits.

    The margin is the least of linear functions, so over the box of
    ``td_x, td_y`` its minimum lies at a corner; ``min`` over the edges of
    each edge's largest value at a corner bounds it from above.  None when
    a term ``a x + b y - c`` could pass half of clingo's 32 bits.
    """
    r = np.asarray(td_ranges, dtype=np.int64)
    f = _edge_values([[x, y] for x in r[0] for y in r[1]], edges)
    if int(np.abs(f).max()) > ASP_INT_MAX // 2:
        return None
    m = _tdiv(f, 1000)
    return [int(m.min(axis=1).min()), int(m.max(axis=0).min())]


def clearance_fits(td_ranges, clutter):
    """The range of ``td_clear`` over the touchdown box, or None on overflow.

    The ``safe_feature_limit(A,O1,O2,td_clear,Lo,Hi)`` fact of
    ``logic/touchdown.lp``, and its guard: every
    ``td_clutter_edge_distance/7`` term stays inside 32 bits.

    td_ranges : [[lo, hi], [lo, hi]] of ``td_x, td_y`` (mm).
    clutter : list of (m_c, 3) int, as for :func:`touchdown_clearance`.

    Each edge's term ``trunc((c - a x - b y) / 1000)`` is linear before the
    truncation, so over the box its extremes lie at corners.  The lower
    end is the least term of any body, edge and corner (no clearance is
    below it); the upper end is the least over the bodies of the body's
    largest term at a corner (the clearance from that body never exceeds
    it).  None without clutter, or when a term ``a x + b y - c`` could pass
    half of clingo's 32 bits.
    """
    if not clutter:
        return None
    r = np.asarray(td_ranges, dtype=np.int64)
    corners = [[x, y] for x in r[0] for y in r[1]]
    lo, hi = None, None
    for edges in clutter:
        f = _edge_values(corners, edges)
        if int(np.abs(f).max()) > ASP_INT_MAX // 2:
            return None
        g = _tdiv(-f, 1000)
        lo = int(g.min()) if lo is None else min(lo, int(g.min()))
        hi = int(g.max()) if hi is None else min(hi, int(g.max()))
    return [lo, hi]


def _corners(limits_int: np.ndarray, cols) -> np.ndarray:
    """Every corner of the limits box in the parameters ``cols`` (others at lo)."""
    lim = np.asarray(limits_int, dtype=np.int64)
    base = lim[:, 0].copy()
    out = []
    for bits in range(2 ** len(cols)):
        v = base.copy()
        for j, c in enumerate(cols):
            v[c] = lim[c, (bits >> j) & 1]
        out.append(v)
    return np.asarray(out)


def touchdown_fits(limits_int, height: int, gravity: int):
    """Touchdown ranges over the limits, or None when clingo could overflow.

    The ``safe_feature_limit/6`` facts of ``td_x`` and ``td_y`` in
    ``logic/touchdown.lp``, and the guard its header names: for a
    candidate inside the limits every ``td_fall/5``, ``td_time/5`` and
    ``td_point/6`` term fits 32 bits.

    ``td_x`` is linear in ``x`` and ``vx`` and the fall time grows with ``z``
    and ``vz``, so the extremes lie at corners of the limits box in
    ``x, y, z, vx, vy, vz``.  Returns ``[[lo, hi], [lo, hi]]`` (mm) for
    ``td_x, td_y``, or None when ``D`` or ``v T`` may exceed 32 bits (the
    rule then uses the twelve parameters only).
    """
    lim = np.asarray(limits_int, dtype=np.int64)
    if gravity <= 0:
        return None
    vz = np.abs(lim[8]).max()
    dz = max(int(lim[2, 1]) - int(height), 0)
    d_max = int(vz) ** 2 + 2 * int(gravity) * dz
    t_num = 1000 * (int(vz) + math.isqrt(d_max))       # numerator of the fall time
    v_max = int(max(np.abs(lim[6]).max(), np.abs(lim[7]).max()))
    if max(d_max, t_num, v_max * (t_num // int(gravity))) > ASP_INT_MAX // 2:
        return None
    c = _corners(lim, [0, 1, 2, 6, 7, 8])
    td = touchdown(c, height, gravity)
    return [[int(td[:, 0].min()), int(td[:, 0].max())],
            [int(td[:, 1].min()), int(td[:, 1].max())]]


def int_triples(v, least: int) -> bool:
    """``v`` is a list of at least ``least`` integer ``[a, b, c]``: half-planes
    that can become ``safe_outline_edge/7`` or ``safe_clutter_edge/8`` facts."""
    return (isinstance(v, list) and len(v) >= least
            and all(isinstance(e, list) and len(e) == 3
                    and all(isinstance(x, int) and not isinstance(x, bool) for x in e)
                    for e in v))


def check_touchdown(td) -> None:
    """Raise ``ValueError`` unless ``td`` is a valid ``safe.touchdown`` record:
    the inputs of ``logic/touchdown.lp`` (``safe_touchdown/5``,
    ``safe_feature_limit/6``, ``safe_outline_edge/7``, ``safe_clutter_edge/8``)
    and of ``logic/repair.lp`` (``safe_outline_centre/5``)."""
    msg = ("'safe.touchdown' must hold integer height, gravity > 0, integer [lo, hi] "
           "limits (two; three with edges; four with clutter), optionally at least "
           "three integer [a, b, c] edges with their integer [x, y] centre, and with "
           "them optionally 'clutter': per clutter body at least three integer "
           "[a, b, c] edges")
    if not isinstance(td, dict):
        raise ValueError(msg)
    keys = set(td)
    base = {"height", "gravity", "limits"}
    if keys not in (base, base | {"edges", "centre"}, base | {"edges", "centre", "clutter"}):
        raise ValueError(msg)
    rows = 2 + ("edges" in keys) + ("clutter" in keys)
    if not all(isinstance(td[k], int) and not isinstance(td[k], bool)
               for k in ("height", "gravity")) or td["gravity"] <= 0:
        raise ValueError(msg)
    lim = np.asarray(td["limits"])
    if lim.shape != (rows, 2) or lim.dtype.kind not in "iu":
        raise ValueError(msg)
    if "edges" in keys:
        c = np.asarray(td["centre"])
        if not int_triples(td["edges"], 3) or c.shape != (2,) or c.dtype.kind not in "iu":
            raise ValueError(msg)
    if "clutter" in keys and not (isinstance(td["clutter"], list) and td["clutter"]
                                  and all(int_triples(b, 3) for b in td["clutter"])):
        raise ValueError(msg)
