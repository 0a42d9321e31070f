"""Growing the box model of the default ``allowed/3`` and calibrating it.

A :class:`sklearn.tree.DecisionTreeClassifier` is grown on the training
instances (integer units, see :mod:`qsrsim.learn.result_format`).  Each leaf
is a *box* (:func:`tree_boxes`): per feature an integer interval
``Lo .. Hi``, clipped to the step-2 limits, so the boxes tile the limits
exactly and a state outside the limits lies in no box.  Each box carries
the Wilson 95 % lower bound of the share of desired training instances in
it (its *score*).  The boxes whose score is at least a threshold are
*safe*; the threshold is calibrated on labelled instances the tree was not
grown on (:func:`calibrate_threshold`): the lowest score such that the
Wilson 95 % lower bound of the share of desired calibration instances
among those in a safe box reaches :func:`calibration_aim` of the target
precision (default 0.99).  No threshold reaching it means no safe box:
nothing is allowed.  :func:`select_safe_boxes` keeps the best of a small
family of trees, with and without the touchdown features
(:mod:`qsrsim.world.touchdown`, :func:`feature_variants`).

Integer boxes from the tree: a split ``v <= t`` (``t`` a float between two
training values) sends an integer ``v`` left iff ``v <= floor(t)``, so the
left child gets ``Hi = floor(t)`` and the right child ``Lo = floor(t) + 1``.
"""

from __future__ import annotations

import math

import numpy as np

from qsrsim.core.stats import Z_LOWER, wilson_interval
from qsrsim.learn.boxes import DEFAULT_MIN_LEAF, SafeBoxes, score_permille
from qsrsim.world.touchdown import clearance_fits, margin_fits, outline_centre, touchdown_fits

__all__ = ["DEFAULT_PRECISION", "LEAF_SIZES", "DEFAULT_CALIBRATION_SHARE", "calibration_aim",
           "int_limits", "tree_boxes", "calibrate_threshold", "empty_model", "model_root",
           "set_tree", "fit_safe_boxes", "feature_variants", "variant_fits",
           "select_safe_boxes"]

DEFAULT_PRECISION = 0.99
"""Target precision of the default ``allowed/3`` (a Wilson lower bound)."""

LEAF_SIZES = (10, 25, 50, 100)
"""The trees :func:`select_safe_boxes` grows, with and without the touchdown
features: one tree's leaves are unstable, and which size carves the safe
region best differs between scenes (see docs/decisions.md)."""

DEFAULT_CALIBRATION_SHARE = 1 / 3
"""Share of the training data split off for calibration when no separate
calibration data are given (``qsrsim fit`` without ``--calibration``)."""


def calibration_aim(target: float) -> float:
    """The precision the calibration demands for a target: half its failure rate.

    The lower confidence bound on the calibration data must reach
    ``1 - (1 - target) / 2`` (0.995 for 0.99), not the target itself: the
    threshold is the lowest one that passes, so the precision just above it
    is what fresh releases meet, and a 1000-release measurement of a rule
    whose true precision is exactly the target falls below it half the time.
    """
    return 1.0 - (1.0 - float(target)) / 2.0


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
    from sklearn.tree import DecisionTreeClassifier  # deferred: start-up time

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

    One tree per ``min_samples_leaf`` in ``leaf_sizes`` and per feature set
    of :func:`feature_variants` (the touchdown point, its margin and its
    clearance from the clutter when ``touchdown_at`` holds them, fewer of
    them, none; each derived set only when it fits 32 bits) is grown on
    ``X, y`` and calibrated on ``X_cal, y_cal`` as :func:`fit_safe_boxes`
    does.  The one whose safe boxes hold the most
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
