"""Peeling: each candidate box split into a core and the slabs along its
inner faces, and the pieces ordered by their own honest evidence."""

from __future__ import annotations

import math

import numpy as np

from qsrsim.core.stats import Z_LOWER, wilson_interval
from qsrsim.learn.boxes import SafeBoxes

PEEL = 0.1
"""Share of a candidate box's width peeled off each of its inner faces
(:func:`peel_region`)."""


def peel_region(sb: SafeBoxes, rank, frac: float = PEEL) -> tuple[SafeBoxes, np.ndarray]:
    """Split each candidate box into a core and the slabs around it.

    A tree places a face where its rows changed class, to within the gap
    between rows, so a box that is safe inside often holds a thin slice
    of its unsafe neighbour along a face.  Each face of a ranked box that
    lies inside the root box (a neighbour is there) is peeled: a slab of
    ``frac`` of the box's width along it becomes a box of its own.  The
    cores come first in the order (in their boxes' order), then the slabs
    (likewise), so the test reaches a box's faces only after every core
    passed.  The pieces tile each box, so the model still tiles the
    limits.  Returns a new model (without the fitted tree) and its ranks.
    """
    rank = np.asarray(rank, dtype=np.int64)
    root = np.vstack([np.asarray(sb.limits, dtype=np.int64)]
                     + ([np.asarray(sb.touchdown["limits"], dtype=np.int64)]
                        if sb.touchdown else []))
    boxes, cores, slabs = [], [], []
    first_of, pieces = [], {}            # old box -> its first new index, its pieces
    for b, box in enumerate(np.asarray(sb.boxes, dtype=np.int64)):
        first_of.append(len(boxes))
        if rank[b] <= 0:
            boxes.append(box)
            continue
        start = len(boxes)
        rest = box.copy()
        for f in range(box.shape[0]):
            width = int(box[f, 1] - box[f, 0] + 1)
            t = int(math.floor(frac * width))
            if t < 1 or width - 2 * t < 1:
                continue
            for side in (0, 1):
                if (side == 0 and box[f, 0] <= root[f, 0]) or \
                        (side == 1 and box[f, 1] >= root[f, 1]):
                    continue                       # the limits: nothing beyond
                slab = rest.copy()
                if side == 0:
                    slab[f, 1] = rest[f, 0] + t - 1
                    rest[f, 0] += t
                else:
                    slab[f, 0] = rest[f, 1] - t + 1
                    rest[f, 1] -= t
                slabs.append((int(rank[b]), len(boxes)))
                boxes.append(slab)
        cores.append((int(rank[b]), len(boxes)))
        boxes.append(rest)
        pieces[start] = list(range(start, len(boxes)))
    new_rank = np.zeros(len(boxes), dtype=np.int64)
    for r, (_, idx) in enumerate(sorted(cores) + sorted(slabs), start=1):
        new_rank[idx] = r
    out = SafeBoxes(limits=[list(map(int, r)) for r in sb.limits],
                    boxes=[[list(map(int, r)) for r in b] for b in boxes],
                    train_n=[0] * len(boxes), train_desired=[0] * len(boxes),
                    score_permille=[0] * len(boxes), threshold_permille=None,
                    target=sb.target, calibration=dict(sb.calibration),
                    min_samples_leaf=sb.min_samples_leaf, touchdown=sb.touchdown,
                    failure_weight=sb.failure_weight)
    tree = getattr(sb, "_tree", None)
    if tree is not None:            # box_of keeps the tree's speed (see SafeBoxes.box_of)
        out._tree, out._root = tree, sb._root
        out._leaf_index = np.where(sb._leaf_index >= 0,
                                   np.asarray(first_of)[np.maximum(sb._leaf_index, 0)], -1)
        out._pieces = pieces
    return out, new_rank


def order_pieces(rank, n, k, mass) -> np.ndarray:
    """Order the pieces of the region by their own honest evidence: the
    one-sided Wilson lower bound of their scoring rows, then their mass,
    then the order :func:`peel_region` gave (cores before slabs).

    Failures gather along some faces, and small boxes whose few scoring
    rows all landed well are often no better than their neighbours: the
    test stops at the first prefix that fails, so the pieces with the
    least evidence go last, whatever box they come from."""
    rank = np.asarray(rank, dtype=np.int64).copy()
    idx = np.flatnonzero(rank > 0)
    if idx.size:
        n, k = np.asarray(n)[idx], np.asarray(k)[idx]
        lower, _ = wilson_interval(k, n, z=Z_LOWER)
        lower = np.where(n > 0, lower, 0.0)
        order = idx[np.lexsort((rank[idx], -np.asarray(mass)[idx], -lower))]
        rank[order] = np.arange(1, idx.size + 1)
    return rank

