"""The safe default of Allowed/3: boxes of release states with measured success.

A :class:`sklearn.tree.DecisionTreeClassifier` is grown on the training
instances (integer units, see :mod:`qsrsim.learn.results`).  Each leaf is a
*box*: per parameter an integer interval ``Lo .. Hi``, clipped to the step-2
limits, so the boxes tile the limits exactly and a state outside the limits
lies in no box.  Each box carries the Wilson 95 % lower bound of the share of
desired training instances in it (its *score*).  The boxes whose score is at
least a threshold are *safe*; the threshold is calibrated on labelled
instances the tree was not grown on: the lowest score such that the Wilson
95 % lower bound of the share of desired calibration instances among those
in a safe box reaches the target precision (default 0.99).  No threshold
reaching it means no safe box: nothing is allowed.

The default ``allowed/3`` of ``logic/allowed.lp`` holds exactly when a state
lies in a safe box (``logic/safe_boxes.lp``).  :meth:`SafeBoxes.predict`
is the same rule in Python, on the same integers; the ASP facts and the
JSON data are written from one :class:`SafeBoxes`.

Touchdown features: a thrown object's outcome depends on where it comes
down, a combination of position, velocity and height that axis-aligned boxes
over the twelve parameters cut badly.  When the dataset names the height of
object2's surface and the gravity (``touchdown`` metadata), the tree also
splits on ``td_x`` and ``td_y``: where the release point, flying free, comes
down through that height (:func:`touchdown`).  When the dataset also holds
the outline of that surface (its convex hull as integer half-planes), a
third feature ``td_margin`` is how far inside the outline the touchdown
point lies (:func:`touchdown_margin`, mm, negative outside): one split on it
follows a round or slanted edge that boxes over ``td_x, td_y`` only
approximate by steps.  When the scene's model update put clutter on the
support (``[[clutter]]`` solids) and their footprints are known, a fourth
feature ``td_clear`` is how far the touchdown point lies outside the
nearest footprint (:func:`touchdown_clearance`, mm, negative inside one):
one split on it keeps releases away from every solid at once.  All are
measured in integer arithmetic that ``logic/touchdown.lp`` repeats
exactly, so a box may bound them like any parameter.

Integer boxes from the tree: a split ``v <= t`` (``t`` a float between two
training values) sends an integer ``v`` left iff ``v <= floor(t)``, so the
left child gets ``Hi = floor(t)`` and the right child ``Lo = floor(t) + 1``.
Inputs are integers (the states of ``allowed``); the Python rule compares
``Lo <= v <= Hi`` like ASP.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass, field

import numpy as np

from qsrsim.core.stats import Z95, Z_LOWER, wilson_interval  # noqa: F401 (re-exported)

__all__ = ["SafeBoxes", "wilson_interval", "fit_safe_boxes", "calibrate_threshold",
           "calibration_aim", "touchdown", "touchdown_fits", "TOUCHDOWN_FEATURES",
           "MARGIN_FEATURE", "CLEAR_FEATURE", "outline_edges", "outline_centre",
           "touchdown_margin", "touchdown_clearance", "clearance_fits", "variant_fits",
           "select_safe_boxes", "LEAF_SIZES",
           "DEFAULT_PRECISION", "DEFAULT_MIN_LEAF", "DEFAULT_CALIBRATION_SHARE"]

DEFAULT_PRECISION = 0.99
"""Target precision of the default ``allowed/3`` (a Wilson lower bound)."""

DEFAULT_MIN_LEAF = 25
"""``min_samples_leaf`` of a single tree (:func:`fit_safe_boxes`)."""

LEAF_SIZES = (10, 25, 50, 100)
"""The trees :func:`select_safe_boxes` grows, with and without the touchdown
features: one tree's leaves are unstable, and which size carves the safe
region best differs between scenes (see docs/decisions.md)."""

DEFAULT_CALIBRATION_SHARE = 1 / 3
"""Share of the training data split off for calibration when no separate
calibration data are given (``qsrsim fit`` without ``--calibration``)."""

TOUCHDOWN_FEATURES = ("td_x", "td_y")
"""Names of the two touchdown features (mm), after the twelve parameters."""

MARGIN_FEATURE = "td_margin"
"""Name of the third derived feature (mm), after ``td_x, td_y``: how far
inside object2's outline the touchdown point lies."""

CLEAR_FEATURE = "td_clear"
"""Name of the fourth derived feature (mm), after ``td_margin``: how far
outside the nearest clutter footprint the touchdown point lies."""

ASP_INT_MAX = 2 ** 31 - 1
"""clingo's integers are 32-bit: touchdown terms must stay below this."""


def calibration_aim(target: float) -> float:
    """The precision the calibration demands for a target: half its failure rate.

    The lower confidence bound on the calibration data must reach
    ``1 - (1 - target) / 2`` (0.995 for 0.99), not the target itself: the
    threshold is the lowest one that passes, so the precision just above it
    is what fresh releases meet, and a 1000-release measurement of a rule
    whose true precision is exactly the target falls below it half the time.
    """
    return 1.0 - (1.0 - float(target)) / 2.0


def _isqrt(d: np.ndarray) -> np.ndarray:
    """Exact floor square root of non-negative int64 values (< 2**52)."""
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
    """(n, m) int64 ``a x + b y - c`` of each point (n, 2) for each edge (m, 3)."""
    p = np.atleast_2d(np.asarray(points, dtype=np.int64))
    e = np.asarray(edges, dtype=np.int64)
    return p[:, :1] * e[None, :, 0] + p[:, 1:2] * e[None, :, 1] - e[None, :, 2]


def outline_centre(edges) -> list[int]:
    """The centroid (mm, rounded) of the convex outline given by its half-planes.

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


def score_permille(k, n) -> list[int]:
    """Each box's score: the Wilson 95 % lower bound of its desired share
    ``k / n`` in permille, rounded down (0 for a box without rows)."""
    lower, _ = wilson_interval(k, n)
    return np.floor(np.where(np.asarray(n) > 0, lower, 0.0) * 1000 + 1e-9).astype(int).tolist()


def box_mask(box, flags) -> np.ndarray:
    """(n,) bool: the states whose box (``box``, -1 for none, as
    :meth:`SafeBoxes.box_of` gives) is one that ``flags`` marks."""
    box = np.asarray(box)
    return (box >= 0) & np.asarray(flags, dtype=bool)[np.maximum(box, 0)]


def int_limits(limits) -> np.ndarray:
    """Integer ``(lo, hi)`` inside float limits: ``ceil(lo)``, ``floor(hi)``."""
    lim = np.asarray(limits, dtype=float)
    return np.column_stack([np.ceil(lim[:, 0]), np.floor(lim[:, 1])]).astype(np.int64)


def tree_boxes(tree, limits_int: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Integer boxes of the leaves of a fitted tree, clipped to ``limits_int``.

    Returns ``(leaf_ids, boxes)``: the tree's node ids of its leaves and an
    array of shape (n_leaves, n_features, 2).
    """
    t = tree.tree_
    out_ids, out_boxes = [], []
    stack = [(0, limits_int.astype(np.int64).copy())]
    while stack:
        node, box = stack.pop()
        left, right = t.children_left[node], t.children_right[node]
        if left == -1:
            out_ids.append(node)
            out_boxes.append(box)
            continue
        f, cut = int(t.feature[node]), math.floor(float(t.threshold[node]))
        lbox, rbox = box.copy(), box.copy()
        lbox[f, 1] = min(box[f, 1], cut)
        rbox[f, 0] = max(box[f, 0], cut + 1)
        stack.append((right, rbox))
        stack.append((left, lbox))
    order = np.argsort(out_ids)
    return np.asarray(out_ids)[order], np.asarray(out_boxes)[order]


INDEX_BUCKET = 2
"""Boxes a leaf of :func:`box_index` may list before the index cuts it."""


def box_index(boxes) -> tuple[list, list]:
    """A search tree over axis-parallel integer boxes, for ``safe_boxes.lp``.

    boxes : (m, f, 2) int
        Per box, per feature, ``Lo .. Hi``.

    Returns ``(splits, buckets)``: ``splits`` are ``(node, feature, cut,
    left, right)`` (a value ``v <= cut`` of the feature goes to ``left``,
    the others to ``right``; children are numbered above their parent,
    the root is node 1), ``buckets`` are ``(node, box)`` pairs (0-based
    box) of the leaves.  A box is listed in every leaf whose cell it
    meets (one that a cut crosses goes down both sides, and so does one
    with an empty interval of the cut's feature), so a state's descent
    ends in a leaf listing every box that may hold it; ASP checks that
    (``index_gap``) and still compares the state with those boxes' ends.
    Each cut is a box's upper end, over all features, that crosses the
    fewest boxes (the leaves of a tree always have one that crosses none,
    so each box lands in one leaf), then leaves the larger side smallest,
    then the first feature and the lowest cut; a node stops at
    :data:`INDEX_BUCKET` boxes or when no cut makes both sides smaller.
    The result depends on the boxes alone (:meth:`SafeBoxes.to_asp`
    keeps it per box list).
    """
    B = np.asarray(boxes, dtype=np.int64)
    splits, buckets = [], []
    if B.size == 0:
        return splits, buckets
    last = 1
    stack = [(1, np.arange(len(B)))]
    while stack:
        node, ids = stack.pop()
        n = len(ids)
        best = None
        if n > INDEX_BUCKET:
            for f in range(B.shape[1]):
                lo, hi = B[ids, f, 0], B[ids, f, 1]
                ok = lo <= hi
                both = n - int(np.count_nonzero(ok))         # empty: both ways
                lo, hi = np.sort(lo[ok]), np.sort(hi[ok])
                if not hi.size:
                    continue
                # the cut at each upper end: boxes on each side
                left = both + np.searchsorted(lo, hi, side="right")
                right = both + len(hi) - np.searchsorted(hi, hi, side="right")
                # fewest boxes on both sides first (a tree's leaves always
                # have a cut that crosses none), then the smaller larger side
                key = (left + right - n) * (2 * n + 1) + np.maximum(left, right)
                key[np.maximum(left, right) >= n] = np.iinfo(np.int64).max
                j = int(np.argmin(key))                      # the lowest cut of the least key
                if key[j] < np.iinfo(np.int64).max and (best is None or key[j] < best[0]):
                    best = (int(key[j]), f, int(hi[j]))
        if best is None:
            buckets.extend((node, int(b)) for b in ids)
            continue
        _, f, cut = best
        splits.append((node, f, cut, last + 1, last + 2))
        empty = B[ids, f, 0] > B[ids, f, 1]
        stack.append((last + 2, ids[(B[ids, f, 1] > cut) | empty]))
        stack.append((last + 1, ids[(B[ids, f, 0] <= cut) | empty]))
        last += 2
    return sorted(splits), sorted(buckets)


@functools.lru_cache(maxsize=8)
def _box_index_of(shape: tuple, data: bytes) -> tuple[list, list]:
    """:func:`box_index` of boxes given as their int64 bytes (hashable)."""
    return box_index(np.frombuffer(data, dtype=np.int64).reshape(shape))


def calibrate_threshold(scores: np.ndarray, y: np.ndarray, target: float):
    """The lowest score ``t`` with one-sided 95 % Wilson lower bound of the
    precision of ``{scores >= t}`` at least ``target``; ``None`` when none
    reaches it.

    ``scores`` may hold ``-inf`` for instances no rule can allow.  Returns
    ``(t, allowed, desired, lower)``.
    """
    scores = np.asarray(scores, dtype=float)
    y = np.asarray(y)
    order = np.argsort(-scores, kind="stable")
    s, yy = scores[order], (y[order] == 1)
    k = np.cumsum(yy)
    n = np.arange(1, len(s) + 1)
    lower, _ = wilson_interval(k, n, z=Z_LOWER)
    # a threshold can only cut between two different scores
    last_of_level = np.r_[s[1:] != s[:-1], True] & np.isfinite(s)
    ok = np.flatnonzero(last_of_level & (lower >= target))
    if ok.size == 0:
        return None, 0, 0, 0.0
    i = ok[-1]
    return float(s[i]), int(n[i]), int(k[i]), float(lower[i])


def _int_triples(v, least: int) -> bool:
    """``v`` is a list of at least ``least`` integer ``[a, b, c]``."""
    return (isinstance(v, list) and len(v) >= least
            and all(isinstance(e, list) and len(e) == 3
                    and all(isinstance(x, int) and not isinstance(x, bool) for x in e)
                    for e in v))


def _check_touchdown(td) -> None:
    """Raise ``ValueError`` unless ``td`` is a valid ``safe.touchdown``."""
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
        if not _int_triples(td["edges"], 3) or c.shape != (2,) or c.dtype.kind not in "iu":
            raise ValueError(msg)
    if "clutter" in keys and not (isinstance(td["clutter"], list) and td["clutter"]
                                  and all(_int_triples(b, 3) for b in td["clutter"])):
        raise ValueError(msg)


@dataclass
class SafeBoxes:
    """The box model of the default ``allowed/3`` (integer units).

    Attributes
    ----------
    limits : list of [int, int]
        Integer step-2 limits per parameter (``ceil(lo)``, ``floor(hi)``).
    boxes : list of list of [int, int]
        Per box, per feature, ``Lo .. Hi`` (inside ``limits``; then, with
        ``touchdown``, the ``td_x``, ``td_y`` (and ``td_margin``) bounds
        inside its ranges).
    train_n, train_desired : list of int
        Training instances in each box, and how many were desired.
    score_permille : list of int
        ``floor(1000 * Wilson lower bound)`` of each box's training share.
    threshold_permille : int or None
        Boxes with ``score >= threshold`` are safe; ``None``: none is.
    target : float
        Target precision (a Wilson lower bound on the calibration data).
    calibration : dict
        ``n`` (calibration instances), ``allowed``, ``desired``, ``lower``
        (Wilson lower bound of their precision), ``source``.
    min_samples_leaf : int
    touchdown : dict or None
        ``height`` (mm), ``gravity`` (mm/s²) and ``limits`` (the ranges of
        ``td_x``, ``td_y`` over the limits) when the boxes also bound the
        touchdown point (:func:`touchdown`); with ``edges`` (the outline's
        half-planes, :func:`outline_edges`) also ``td_margin``, its range the
        third row of ``limits``; with ``clutter`` too (per clutter body the
        half-planes of its footprint) also ``td_clear``, the fourth row.
        None: the twelve parameters only.
    """

    limits: list
    boxes: list
    train_n: list
    train_desired: list
    score_permille: list
    threshold_permille: int | None
    target: float
    calibration: dict = field(default_factory=dict)
    min_samples_leaf: int = DEFAULT_MIN_LEAF
    touchdown: dict | None = None
    failure_weight: float = 1.0
    rank: list | None = None
    """Per box its place in the certification's candidate region (1 first,
    0 outside it); None for a box model calibrated by a score threshold."""
    certification: dict | None = None
    """The test of the candidate region (:func:`qsrsim.learn.certify.
    certify_boxes`): ``prefix`` (how many ranked boxes are certified; 0:
    none), ``draws``, ``desired``, ``lower``, ``alpha``, ``attempts``,
    per box ``box_draws`` / ``box_desired``, ``region`` (its digest)...
    When present it decides which boxes are safe, not the threshold."""

    # ------------------------------------------------------------ derived
    @property
    def safe(self) -> np.ndarray:
        """Boolean mask of the safe boxes."""
        s = np.asarray(self.score_permille, dtype=np.int64)
        if self.certification is not None:
            r = np.asarray(self.rank, dtype=np.int64)
            k = int(self.certification.get("prefix", 0))
            return (r >= 1) & (r <= k)
        if self.threshold_permille is None:
            return np.zeros(s.shape, dtype=bool)
        return s >= self.threshold_permille

    @property
    def derived(self) -> list[str]:
        """Names of the features after the twelve parameters (maybe none)."""
        if not self.touchdown:
            return []
        out = list(TOUCHDOWN_FEATURES)
        if self.touchdown.get("edges"):
            out.append(MARGIN_FEATURE)
            if self.touchdown.get("clutter"):
                out.append(CLEAR_FEATURE)
        return out

    @property
    def feature_key(self) -> str:
        """Models with equal keys compute equal :meth:`features`."""
        return json.dumps(self.touchdown, sort_keys=True)

    @property
    def n_features(self) -> int:
        """Features the boxes bound: 12, 14 with the touchdown point, 15 with its
        margin, 16 with the clearance from the clutter."""
        return len(self.limits) + len(self.derived)

    def features(self, X) -> np.ndarray:
        """(n, n_features) int64: the states, then their touchdown point
        its margin and its clearance from the clutter if used (the same for
        every model of one :attr:`feature_key`)."""
        X = np.atleast_2d(np.asarray(X))
        Xi = np.rint(X).astype(np.int64)
        if not self.touchdown:
            return Xi
        td = touchdown(Xi, self.touchdown["height"], self.touchdown["gravity"])
        if not self.touchdown.get("edges"):
            return np.column_stack([Xi, td])
        cols = [Xi, td, touchdown_margin(td, self.touchdown["edges"])]
        if self.touchdown.get("clutter"):
            cols.append(touchdown_clearance(td, self.touchdown["clutter"]))
        return np.column_stack(cols)

    def box_of(self, X, features=None) -> np.ndarray:
        """Index of the box holding each integer state (``-1``: none).

        ``features``: ``self.features(X)`` when the caller has it already
        (models of one feature set share it).

        A model just fitted keeps its tree: inside the root box (the limits
        and the derived features' ranges) the box of a state is its leaf
        (``tree.apply``, the same integers: a split ``v <= t`` holds for an
        integer v exactly when ``v <= floor(t)``).  Otherwise every box is
        compared."""
        F = self.features(X) if features is None else features
        tree = getattr(self, "_tree", None)
        if not F.shape[0]:
            return np.zeros(0, dtype=np.int64)
        if tree is not None:
            root = np.asarray(self._root, dtype=np.float64)
            inside = np.all((F >= root[:, 0]) & (F <= root[:, 1]), axis=1)
            G = F if inside.all() else np.where(inside[:, None], F, 0)
            # float32 and C order, as the tree reads its input: its checks
            # would only copy it again
            G = np.ascontiguousarray(G, dtype=np.float32)
            leaf = self._leaf_index[tree.apply(G, check_input=False)]
            out = np.where(inside, leaf, -1)
            # a leaf split into pieces (qsrsim.learn.certify.peel_region)
            for first, pieces in getattr(self, "_pieces", {}).items():
                rows = np.flatnonzero(out == first)
                if rows.size:
                    B = np.asarray([self.boxes[i] for i in pieces], dtype=np.float64)
                    hit = np.all((F[rows, None, :] >= B[None, :, :, 0])
                                 & (F[rows, None, :] <= B[None, :, :, 1]), axis=2)
                    out[rows] = np.asarray(pieces)[hit.argmax(axis=1)]
            return out
        B = np.asarray(self.boxes, dtype=np.float64)          # (L, F, 2)
        if B.size == 0:
            return np.full(F.shape[0], -1)
        out = np.full(F.shape[0], -1)
        for start in range(0, F.shape[0], 2048):            # bounded memory
            Xc = F[start:start + 2048]
            inside = np.all((Xc[:, None, :] >= B[None, :, :, 0])
                            & (Xc[:, None, :] <= B[None, :, :, 1]), axis=2)
            out[start:start + 2048] = np.where(inside.any(axis=1), inside.argmax(axis=1), -1)
        return out

    def counts(self, X, y, features=None) -> tuple[np.ndarray, np.ndarray]:
        """Per box, the integer states ``X`` in it and how many of them are
        labelled desired in ``y``: two (n_boxes,) int64 arrays
        (``features`` as for :meth:`box_of`)."""
        box = self.box_of(X, features)
        ok = box >= 0
        L = len(self.boxes)
        n = np.bincount(box[ok], minlength=L)
        k = np.bincount(box[ok], weights=(np.asarray(y)[ok] == 1), minlength=L)
        return n.astype(np.int64), k.astype(np.int64)

    def inside_limits(self, X) -> np.ndarray:
        X = np.atleast_2d(np.asarray(X, dtype=np.float64))
        lim = np.asarray(self.limits, dtype=np.float64)
        return np.all((X >= lim[:, 0]) & (X <= lim[:, 1]), axis=1)

    def predict(self, X) -> np.ndarray:
        """1 where the integer state lies in a safe box, else 0."""
        return box_mask(self.box_of(X), self.safe).astype(int)

    # ----------------------------------------------------------- storage
    def to_dict(self) -> dict:
        return {"limits": [list(map(int, r)) for r in self.limits],
                "boxes": [[list(map(int, r)) for r in b] for b in self.boxes],
                "train_n": list(map(int, self.train_n)),
                "train_desired": list(map(int, self.train_desired)),
                "score_permille": list(map(int, self.score_permille)),
                "threshold_permille": (None if self.threshold_permille is None
                                       else int(self.threshold_permille)),
                "target": float(self.target), "calibration": dict(self.calibration),
                "min_samples_leaf": int(self.min_samples_leaf),
                **({} if self.rank is None else {
                    "rank": list(map(int, self.rank)),
                    "failure_weight": float(self.failure_weight),
                    "certification": None if self.certification is None
                    else dict(self.certification)}),
                "touchdown": None if not self.touchdown else {
                    k: ([list(map(int, e)) for e in v] if k in ("limits", "edges")
                        else list(map(int, v)) if k == "centre"
                        else [[list(map(int, e)) for e in body] for body in v]
                        if k == "clutter" else v)
                    for k, v in self.touchdown.items()}}

    @classmethod
    def from_dict(cls, data: dict, n_features: int) -> "SafeBoxes":
        """Rebuild and check (raises ``ValueError`` naming the bad entry)."""
        if not isinstance(data, dict):
            raise ValueError("'safe' is not an object")
        try:
            sb = cls(**data)
        except TypeError as exc:
            raise ValueError(f"bad 'safe' section ({exc})") from None
        lim = np.asarray(sb.limits)
        if lim.shape != (n_features, 2) or lim.dtype.kind not in "iu":
            raise ValueError(f"'safe.limits' must be {n_features} integer pairs")
        if sb.touchdown is not None:
            _check_touchdown(sb.touchdown)
        nf = sb.n_features
        boxes = np.asarray(sb.boxes)
        if boxes.size and (boxes.ndim != 3 or boxes.shape[1:] != (nf, 2)
                           or boxes.dtype.kind not in "iu"):
            raise ValueError(f"'safe.boxes' must be boxes of {nf} integer pairs")
        L = len(sb.boxes)
        for name in ("train_n", "train_desired", "score_permille"):
            vals = getattr(sb, name)
            if len(vals) != L or not all(isinstance(v, int) and not isinstance(v, bool)
                                         for v in vals):
                raise ValueError(f"'safe.{name}' must hold {L} integers")
        if sb.rank is not None:
            if len(sb.rank) != L or not all(isinstance(v, int) and not isinstance(v, bool)
                                            and v >= 0 for v in sb.rank):
                raise ValueError(f"'safe.rank' must hold {L} integers >= 0")
            c = sb.certification
            if c is not None and (not isinstance(c, dict)
                                  or not isinstance(c.get("prefix"), int)
                                  or isinstance(c.get("prefix"), bool)
                                  or not 0 <= c["prefix"] <= max(sb.rank, default=0)):
                raise ValueError("'safe.certification' must hold an integer 'prefix' between "
                                 "0 and the number of ranked boxes")
        if sb.threshold_permille is not None and (
                not isinstance(sb.threshold_permille, int)
                or isinstance(sb.threshold_permille, bool)):
            raise ValueError("'safe.threshold_permille' must be an integer or null")
        if (isinstance(sb.target, bool) or not isinstance(sb.target, (int, float))
                or not 0 < sb.target < 1):
            raise ValueError(f"'safe.target' must be a number in (0, 1), got {sb.target!r}")
        return sb

    def _index(self) -> tuple[list, list]:
        """:func:`box_index` of the boxes (kept for the last few box lists:
        a run writes and queries the same boxes several times)."""
        boxes = np.ascontiguousarray(self.boxes, dtype=np.int64)
        return _box_index_of(boxes.shape, boxes.tobytes())

    def to_asp(self, key: str, names) -> str:
        """Facts of ``logic/safe_boxes.lp`` (see there)."""
        lines = [f"% safe boxes: tree leaves (min_samples_leaf {self.min_samples_leaf}), "
                 f"target precision {self.target:g}",
                 f"safe_model({key}).",
                 f"safe_target_permille({key},{int(round(self.target * 1000))})."]
        if self.threshold_permille is not None:
            lines.append(f"safe_threshold_permille({key},{self.threshold_permille}).")
        for p, (lo, hi) in zip(names, self.limits):
            lines.append(f"safe_limit({key},{p},{lo},{hi}).")
        features = list(names)
        if self.touchdown:
            td = self.touchdown
            lines.append(f"safe_touchdown({key},{td['height']},{td['gravity']}).")
            for f, (lo, hi) in zip(self.derived, td["limits"]):
                lines.append(f"safe_feature_limit({key},{f},{lo},{hi}).")
            for k, (a, b, c) in enumerate(td.get("edges") or [], start=1):
                lines.append(f"safe_outline_edge({key},{k},{a},{b},{c}).")
            if td.get("centre"):
                lines.append(f"safe_outline_centre({key},{td['centre'][0]},{td['centre'][1]}).")
            for c, body in enumerate(td.get("clutter") or [], start=1):
                for k, (a, b, cc) in enumerate(body, start=1):
                    lines.append(f"safe_clutter_edge({key},{c},{k},{a},{b},{cc}).")
            features += self.derived
        c = self.certification
        if c is not None:
            lines.append(f"safe_certified({key},{int(c['prefix'])},"
                         f"{int(c.get('certified_draws', 0))},"
                         f"{int(c.get('certified_desired', 0))},"
                         f"{int(math.floor(1000 * float(c.get('lower', 0.0)) + 1e-9))},"
                         f"{int(c.get('attempts', 1))}).")
        for b, box in enumerate(self.boxes, start=1):
            lines.append(f"box_score({key},{b},{self.score_permille[b - 1]},"
                         f"{self.train_desired[b - 1]},{self.train_n[b - 1]}).")
            if self.rank is not None and self.rank[b - 1] > 0:
                lines.append(f"box_rank({key},{b},{int(self.rank[b - 1])}).")
                if c is not None and c.get("box_draws"):
                    lines.append(f"box_certification({key},{b},"
                                 f"{int(c['box_draws'][b - 1])},"
                                 f"{int(c['box_desired'][b - 1])}).")
            lines.append(" ".join(f"box({key},{b},{p},{lo},{hi})."
                                  for p, (lo, hi) in zip(features, box)))
        splits, buckets = self._index()
        if splits or buckets:
            lines.append("% the boxes' search tree (box_split/8, box_bucket/5)")
            lines.extend(f"box_split({key},{n},{features[f]},{c},{left},{right})."
                         for n, f, c, left, right in splits)
            lines.extend(f"box_bucket({key},{n},{b + 1})." for n, b in buckets)
        return "\n".join(lines) + "\n"


def empty_model(limits_int, target: float = DEFAULT_PRECISION,
                touchdown_at: tuple | None = None,
                min_samples_leaf: int = DEFAULT_MIN_LEAF) -> SafeBoxes:
    """A box model without boxes over ``limits_int`` (integer units) and the
    features that ``touchdown_at`` asks for (as in :func:`fit_safe_boxes`:
    each derived feature only when it cannot overflow clingo's integers)."""
    if not 0 < target < 1:
        raise ValueError(f"target precision must be in (0, 1), got {target!r}")
    limits_int = np.asarray(limits_int, dtype=np.int64)
    td = None
    if touchdown_at is not None:
        height, gravity = int(touchdown_at[0]), int(touchdown_at[1])
        ranges = touchdown_fits(limits_int, height, gravity)
        if ranges is not None:
            td = {"height": height, "gravity": gravity, "limits": ranges}
            edges = touchdown_at[2] if len(touchdown_at) > 2 else None
            margin = None if edges is None else margin_fits(ranges, edges)
            if margin is not None:
                td["limits"] = ranges + [margin]
                td["edges"] = [list(map(int, e)) for e in edges]
                td["centre"] = outline_centre(edges)
                clutter = touchdown_at[3] if len(touchdown_at) > 3 else None
                clear = None if not clutter else clearance_fits(ranges, clutter)
                if clear is not None:
                    td["limits"] = ranges + [margin, clear]
                    td["clutter"] = [[list(map(int, e)) for e in body] for body in clutter]
    return SafeBoxes(limits=limits_int.tolist(), boxes=[],
                     train_n=[], train_desired=[], score_permille=[],
                     threshold_permille=None, target=float(target),
                     min_samples_leaf=int(min_samples_leaf), touchdown=td)


def model_root(model: SafeBoxes) -> np.ndarray:
    """(n_features, 2) int: the model's limits, then its derived features' ranges."""
    return np.vstack([np.asarray(model.limits, dtype=np.int64)]
                     + ([np.asarray(model.touchdown["limits"], dtype=np.int64)]
                        if model.touchdown else []))


def set_tree(model: SafeBoxes, tree) -> np.ndarray:
    """Make the leaves of ``tree`` (any fitted scikit-learn tree on the
    model's features) the model's boxes; ``box_of`` then goes through the
    tree.  Returns the tree's node ids of the leaves, in box order."""
    root = model_root(model)
    ids, boxes = tree_boxes(tree, root)
    model.boxes = boxes.tolist()
    # kept (not stored): box_of through tree.apply
    model._tree, model._root = tree, root
    model._leaf_index = np.full(tree.tree_.node_count, -1)
    model._leaf_index[ids] = np.arange(len(ids))
    return ids


def fit_safe_boxes(X, y, limits_int, X_cal, y_cal, target: float = DEFAULT_PRECISION,
                   min_samples_leaf: int = DEFAULT_MIN_LEAF, source: str = "",
                   random_state: int = 0, touchdown_at: tuple | None = None,
                   failure_weight: float = 1.0, features=None) -> SafeBoxes:
    """Grow the tree on ``X, y`` and calibrate the threshold on ``X_cal, y_cal``.

    All states in integer units; ``limits_int`` from :func:`int_limits`.
    ``touchdown_at`` = ``(height mm, gravity mm/s²)`` adds the touchdown
    features, ``(height, gravity, edges)`` also ``td_margin`` and
    ``(height, gravity, edges, clutter)`` also ``td_clear`` (each unless it
    could overflow clingo's integers, see :func:`touchdown_fits`,
    :func:`margin_fits`, :func:`clearance_fits`).  The threshold is the lowest box score whose
    safe boxes hold calibration releases with a one-sided 95 % Wilson lower
    bound of at least :func:`calibration_aim` of the target.
    ``failure_weight`` weighs the undesired releases in the tree's splits
    (the certification's proposals use more than 1, so that splits cut
    failures away from the pure parts).  ``features``: the model's
    features of ``X`` when the caller has them (trees of one feature set).
    """
    from sklearn.tree import DecisionTreeClassifier

    X = np.asarray(X, dtype=np.float64)
    y = np.asarray(y)
    model = empty_model(limits_int, target, touchdown_at, min_samples_leaf)
    F = (model.features(X) if features is None else features).astype(np.float64)
    weight = None if failure_weight == 1.0 else {0: float(failure_weight), 1: 1.0}
    tree = DecisionTreeClassifier(min_samples_leaf=int(min_samples_leaf),
                                  random_state=random_state, class_weight=weight).fit(F, y)
    set_tree(model, tree)
    # counts from the integer boxes themselves (the rule that ASP applies)
    n, k = model.counts(X, y, F)
    model.train_n = n.astype(int).tolist()
    model.train_desired = k.astype(int).tolist()
    model.score_permille = score_permille(k, n)
    cal_box = model.box_of(X_cal)
    scores = np.where(cal_box >= 0,
                      np.asarray(model.score_permille, dtype=float)[np.maximum(cal_box, 0)],
                      -np.inf)
    aim = calibration_aim(target)
    t, allowed, desired, lb = calibrate_threshold(scores, np.asarray(y_cal), aim)
    model.threshold_permille = None if t is None else int(t)
    model.calibration = {"n": int(len(y_cal)), "allowed": allowed, "desired": desired,
                         "lower": lb, "aim": aim, "source": str(source)}
    return model


def feature_variants(touchdown_at) -> list:
    """The feature sets a family of trees is grown on: the touchdown point,
    its margin and its clearance from the clutter (when ``touchdown_at`` =
    ``(height, gravity, edges, clutter)`` holds the outline's edges and a
    non-empty list of clutter footprints), the point and its margin (when
    it holds the edges), the point alone, and the twelve parameters only."""
    out = [None]
    if touchdown_at is not None:
        out = [tuple(touchdown_at[:2]), None]
        if len(touchdown_at) > 2 and touchdown_at[2] is not None:
            out.insert(0, tuple(touchdown_at[:3]))
            if len(touchdown_at) > 3 and touchdown_at[3]:
                out.insert(0, tuple(touchdown_at[:4]))
    return out


def variant_fits(td_at, sb: SafeBoxes) -> bool:
    """Model ``sb``, fitted for the feature set ``td_at`` (an entry of
    :func:`feature_variants`), has every feature the set asks for (none
    was dropped because clingo could overflow)."""
    if td_at is None:
        return True
    td = sb.touchdown
    return bool(td) and (len(td_at) <= 2 or bool(td.get("edges"))) and (
        len(td_at) <= 3 or bool(td.get("clutter")))


def select_safe_boxes(X, y, limits_int, X_cal, y_cal, target: float = DEFAULT_PRECISION,
                      source: str = "", touchdown_at: tuple | None = None,
                      leaf_sizes=LEAF_SIZES, random_state: int = 0) -> SafeBoxes:
    """The box model of the default rule: the best of a small family of trees.

    One tree per ``min_samples_leaf`` in ``leaf_sizes``, each with the
    touchdown point and its margin (when ``touchdown_at`` holds the outline's
    edges), with the touchdown point only (when ``touchdown_at`` is given),
    and without (each derived set only when it fits 32 bits), is grown on ``X, y`` and calibrated on ``X_cal, y_cal`` as
    :func:`fit_safe_boxes` does.  The one whose safe boxes hold the most
    calibration releases wins (ties: fewer boxes, then the order tried).  The
    calibration data thus also choose the tree, which makes their lower
    bound a little optimistic; the aim's margin (:func:`calibration_aim`)
    and the fresh releases of ``qsrsim run`` are there for that.  Every
    candidate's figures are kept in ``calibration["candidates"]``.
    """
    tried, best, best_key = [], None, None
    for td_at in feature_variants(touchdown_at):
        for msl in leaf_sizes:
            sb = fit_safe_boxes(X, y, limits_int, X_cal, y_cal, target=target,
                                min_samples_leaf=msl, source=source,
                                random_state=random_state, touchdown_at=td_at)
            if not variant_fits(td_at, sb):
                break                          # would overflow: the next variant follows
            c = sb.calibration
            tried.append({"min_samples_leaf": int(msl), "touchdown": bool(sb.touchdown),
                          "margin": bool(sb.touchdown and sb.touchdown.get("edges")),
                          **({"clear": True} if sb.touchdown and sb.touchdown.get("clutter")
                             else {}),
                          "boxes": len(sb.boxes), "safe_boxes": int(sb.safe.sum()),
                          "allowed": int(c["allowed"]), "lower": float(c["lower"])})
            key = (int(c["allowed"]) if sb.threshold_permille is not None else -1,
                   -len(sb.boxes))
            if best is None or key > best_key:
                best, best_key = sb, key
    best.calibration["candidates"] = tried
    return best
