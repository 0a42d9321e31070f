"""The candidate region: boxes of a box model in test order, its digest,
each box's mass under the sampler, and the sampler conditioned on the
region by rejection."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

import numpy as np

from qsrsim.core.util import stream_seed
from qsrsim.learn.boxes import SafeBoxes, box_mask

MC_DRAWS = 20000
"""Sampler draws (no physics) that estimate each box's mass."""

BLOCK = 4096
"""Candidates drawn per block by :func:`draw_in_region`."""

MAX_CANDIDATES = 4_000_000
"""Candidates :func:`draw_in_region` tries at most (rejection costs no
simulation, but a region of tiny mass would spin forever)."""


@dataclass
class Region:
    """A candidate region: boxes of a :class:`SafeBoxes` in test order.

    ``rank[b]`` is box b's place in the order (1 first), 0 for a box
    outside the region.
    """

    model: SafeBoxes
    rank: np.ndarray

    def contains(self, X) -> np.ndarray:
        """Mask of the integer states whose features lie in a ranked box."""
        return box_mask(self.model.box_of(X), np.asarray(self.rank) > 0)

    @property
    def order(self) -> np.ndarray:
        """Indices of the ranked boxes, first first."""
        r = np.asarray(self.rank)
        idx = np.flatnonzero(r > 0)
        return idx[np.argsort(r[idx], kind="stable")]


def region_digest(model: SafeBoxes, rank) -> str:
    """Digest of a candidate region: its boxes, their order, the limits and
    the derived features' definition (what a dataset drawn for it records)."""
    r = [int(v) for v in rank]
    body = {"limits": [list(map(int, lh)) for lh in model.limits],
            "boxes": [[list(map(int, lh)) for lh in b] for b, k in zip(model.boxes, r) if k],
            "rank": [k for k in r if k],
            "touchdown": model.to_dict()["touchdown"]}
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()[:16]


def box_mass(sb: SafeBoxes, mc_X, features=None) -> np.ndarray:
    """Share of the sampler's draws ``mc_X`` (integer states) in each box
    (``features``: their features, if known)."""
    box = sb.box_of(mc_X, features)
    ok = box >= 0
    return np.bincount(box[ok], minlength=len(sb.boxes)) / max(len(mc_X), 1)



def block_seed(seed: int, salt: int, block: int) -> int:
    """A 63-bit seed for block ``block`` of a stream (seed, salt)."""
    return stream_seed(seed, salt, block)


def draw_in_region(sample, region, n: int, seed: int, salt: int, unit_scale: int = 1000,
                   block: int = BLOCK, max_candidates: int = MAX_CANDIDATES):
    """``n`` releases of the sampler conditioned on ``region``, by rejection.

    sample : callable (k, seed) -> (k, 12) float SI states (the run's sampler)
    region : callable (k, 12) int -> (k,) bool (e.g. :meth:`Region.contains`)
    Candidates come in blocks of ``block``, block b from
    :func:`block_seed` ``(seed, salt, b)``; those whose rounded integer
    state lies in the region are kept in order.  Row i is the i-th kept
    candidate, the same for any n > i.  Returns ``(states, tried)``: fewer
    than ``n`` rows when ``max_candidates`` ran out first.
    """
    kept, got, tried, b = [], 0, 0, 0
    while got < n and tried < max_candidates:
        cand = np.asarray(sample(block, block_seed(seed, salt, b)), dtype=np.float64)
        b += 1
        tried += len(cand)
        mask = region(np.rint(cand * unit_scale).astype(np.int64))
        if mask.any():
            kept.append(cand[mask])
            got += int(mask.sum())
    if not kept:
        return np.zeros((0, 12)), tried
    return np.concatenate(kept)[:n], tried

