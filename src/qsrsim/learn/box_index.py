"""The boxes' search index: a tree over the safe default's boxes that
narrows which boxes a candidate state is compared with.

:meth:`qsrsim.learn.boxes.SafeBoxes.to_asp` writes it as the facts
``box_split/8`` and ``box_bucket/5`` of ``logic/safe_boxes.lp``; ASP checks
that the tree is sound (``index_gap``) and otherwise compares a state with
every box.  The index depends on the boxes alone, so it is built once per
box list (:func:`cached_box_index`).
"""

from __future__ import annotations

import functools

import numpy as np

__all__ = ["INDEX_BUCKET", "box_index", "cached_box_index"]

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
    The result depends on the boxes alone (:func:`cached_box_index`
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


def cached_box_index(boxes) -> tuple[list, list]:
    """:func:`box_index` of ``boxes``, kept for the last few box lists (a run
    writes and queries the same boxes several times)."""
    boxes = np.ascontiguousarray(boxes, dtype=np.int64)
    return _box_index_of(boxes.shape, boxes.tobytes())


@functools.lru_cache(maxsize=8)
def _box_index_of(shape: tuple, data: bytes) -> tuple[list, list]:
    """:func:`box_index` of boxes given as their int64 bytes (hashable)."""
    return box_index(np.frombuffer(data, dtype=np.int64).reshape(shape))
