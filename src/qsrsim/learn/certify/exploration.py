"""What the exploration rounds fit: the honest split of their rows, the
family of trees that proposals and round 2 grow, and the straddle region
where round 2 draws."""

from __future__ import annotations

import numpy as np

from qsrsim.core.stats import Z_LOWER, wilson_interval
from qsrsim.learn.box_fit import LEAF_SIZES, feature_variants, fit_safe_boxes, variant_fits
from qsrsim.learn.boxes import SafeBoxes
from qsrsim.learn.certify.region import Region


def honest_split(n: int) -> np.ndarray:
    """Mask of the exploration rows that grow the trees (rows ``i % 3 != 0``);
    the others score the leaves."""
    return (np.arange(n) % 3) != 0


def honest_rows(y, honest: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Masks of the exploration rows that fit a proposal and of those that
    score it: :func:`honest_split`, or all rows for both when ``honest`` is
    false; all rows fit (and score) when the fitting rows would hold one
    outcome only."""
    y = np.asarray(y)
    grow = honest_split(len(y)) if honest else np.ones(len(y), dtype=bool)
    if len(set(y[grow].tolist())) < 2:
        grow = np.ones(len(y), dtype=bool)        # too few rows to split: grow on all
    score = ~grow if (~grow).any() else grow
    return grow, score


class FeatureCache:
    """The features of a few fixed arrays of states, computed once per
    feature set (a family of trees shares three)."""

    def __init__(self, **arrays):
        self.arrays, self.done = arrays, {}

    def __call__(self, sb: SafeBoxes, name: str) -> np.ndarray:
        key = (name, sb.feature_key)
        if key not in self.done:
            self.done[key] = sb.features(self.arrays[name])
        return self.done[key]



FAILURE_WEIGHTS = (1.0, 10.0)
"""Weights of an undesired release in the proposal trees' splits: 1 (the
tree of today's box model) and 10, which cuts failures away from the
boxes' faces (a split placed where one class is ten times dearer)."""


def tree_family(X, y, limits_int, touchdown_at, leaf_sizes, random_state=0, weights=None):
    """Fitted box models of every variant (no calibration)."""
    weights = FAILURE_WEIGHTS if weights is None else weights
    for td_at in feature_variants(touchdown_at):
        yield from _variant_trees(X, y, limits_int, td_at, leaf_sizes, weights, random_state)


def _variant_trees(X, y, limits_int, td_at, leaf_sizes, weights, random_state):
    """The trees of one feature set, which share its features of ``X``;
    none when the set would overflow clingo's integers (that depends on
    the limits alone, so the first tree shows it)."""
    F = None
    for w in weights:
        for msl in leaf_sizes:
            sb = fit_safe_boxes(X, y, limits_int, X[:0], y[:0], min_samples_leaf=msl,
                                random_state=random_state, touchdown_at=td_at,
                                failure_weight=w, features=F)
            if not variant_fits(td_at, sb):
                return                         # would overflow: the next variant follows
            if F is None:
                F = sb.features(X)
            sb.failure_weight = w
            yield sb



def straddle_region(X, y, limits_int, target: float, touchdown_at=None,
                    leaf_sizes=LEAF_SIZES) -> Region | None:
    """Where a later exploration round draws: the leaves of a tree grown on
    the earlier rounds that exploration has not shown unsafe.

    Of the trees of :func:`tree_family`, the one with the most desired
    training releases in leaves whose one-sided 95 % Wilson *upper* bound
    reaches the target is taken; its region is those leaves, ranked in the
    tree's order.  They hold the boxes that could be safe, those near the
    target and those above it: the straddle set of level-set active
    learning.  None when no leaf qualifies.
    """
    X = np.asarray(X, dtype=np.float64)
    y = np.asarray(y)
    best = None
    cache = FeatureCache(all=X)
    for sb in tree_family(X, y, limits_int, touchdown_at, leaf_sizes):
        n, k = sb.counts(X, y, cache(sb, "all"))
        _, upper = wilson_interval(k, n, z=Z_LOWER)
        keep = (n > 0) & (np.asarray(upper) >= target)
        score = int(k[keep].sum())
        if score and (best is None or score > best[0]):
            best = (score, sb, keep)
    if best is None:
        return None
    _, sb, keep = best
    rank = np.zeros(len(sb.boxes), dtype=np.int64)
    idx = np.flatnonzero(keep)
    rank[idx] = np.arange(1, len(idx) + 1)
    return Region(sb, rank)

