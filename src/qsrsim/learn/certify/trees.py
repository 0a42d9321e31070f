"""The trees proposer: the candidate region of the best tree of a family,
planned, extended and peeled (:func:`propose_trees`)."""

from __future__ import annotations

import numpy as np

from qsrsim.core.stats import ALPHA
from qsrsim.learn.box_fit import LEAF_SIZES
from qsrsim.learn.boxes import SafeBoxes, score_permille
from qsrsim.learn.certify.exploration import FeatureCache, honest_rows, tree_family
from qsrsim.learn.certify.peel import PEEL, order_pieces, peel_region
from qsrsim.learn.certify.planning import extend_region, plan_prefix, predicted_pass, start_prefix
from qsrsim.learn.certify.prior import box_prior, grown_pure
from qsrsim.learn.certify.region import Region, box_mass


def propose_trees(X, y, limits_int, mc_X, n_cert: int, target: float,
                  alpha: float = ALPHA, touchdown_at=None, leaf_sizes=LEAF_SIZES,
                  source: str = "", peel: float | None = None, honest: bool = True,
                  extend: bool = True, prior: bool = True,
                  candidates=()) -> tuple[SafeBoxes, np.ndarray, dict]:
    """The candidate region of a family of trees.

    Arguments as for :func:`qsrsim.learn.certify.proposal.propose`;
    ``candidates``: figures of proposals tried before (the boosted one's),
    which the prediction's ``candidates`` list first.

    One tree per leaf size and feature set (:func:`qsrsim.learn.safe.
    fit_safe_boxes`) is grown on two thirds of the exploration rows
    (:func:`~qsrsim.learn.certify.exploration.honest_split`) and its leaves
    are scored on the other third: a tree's purest leaves are optimistic on
    the rows that grew them (a leaf carved out of noise can look pure), so
    the order and the predictions use rows the tree never saw.  Each tree
    is planned by :func:`plan_prefix` and the one with the most predicted
    certified desired mass wins; with ``extend``, :func:`extend_region` may
    then add boxes to its region.  With ``prior`` both predict a box's
    success with the prior that :func:`box_prior` fits to the tree's boxes
    (``prediction["prior"]``: its ``[a, b]`` for the pure and the other
    boxes), else with Beta(1, 1).  With ``peel`` (default :data:`PEEL`)
    the region's boxes are peeled (:func:`peel_region`) and the pieces
    ordered by their own evidence.  Returns ``(model, rank, prediction)``.
    """
    peel = PEEL if peel is None else peel
    X = np.asarray(X, dtype=np.float64)
    y = np.asarray(y)
    grow, score = honest_rows(y, honest)          # score: the rows that score the leaves
    best, tried = _best_tree(X, y, grow, score, limits_int, mc_X, n_cert, target, alpha,
                             touchdown_at, leaf_sizes, prior)
    sb, n, k, mass, order, j, prec, a, b, pure = best
    planned = j
    j, expected = (extend_region(order, j, n, k, mass, n_cert, target, alpha, a=a, b=b)
                   if extend else (j, None))
    if j > planned:                     # the predicted precision of the larger region
        r = order[:j]
        p_box = (k[r] + a[r]) / (n[r] + a[r] + b[r])
        prec = float((mass[r] * p_box).sum() / max(float(mass[r].sum()), 1e-300))
    rank = np.zeros(len(sb.boxes), dtype=np.int64)
    rank[order[:j]] = np.arange(1, j + 1)
    if peel > 0:
        sb, rank = peel_region(sb, rank, peel)
        n, k = sb.counts(X[score], y[score])
        mass = box_mass(sb, mc_X)
        rank = order_pieces(rank, n, k, mass)
    m = mass[Region(sb, rank).order]
    start = start_prefix(m, n_cert, target, alpha)
    sb.train_n, sb.train_desired = n.tolist(), k.tolist()
    sb.score_permille = score_permille(k, n)
    sb.target = float(target)
    sb.threshold_permille = None
    prediction = {"proposer": "trees", "start": start, "start_share": 0.0,
                  "region_boxes": int(j), "planned_boxes": int(planned),
                  "expected_certified_mass": (None if expected is None
                                              else round(float(expected), 6)),
                  "prior": _prior_of(a, b, pure),
                  "box_mass": [round(float(v), 6) for v in mass],
                  "mass": float(m.sum()), "predicted_precision": prec,
                  "exploration": int(len(y)), "candidates": list(candidates) + tried,
                  "source": source}
    return sb, rank, prediction


def _best_tree(X, y, grow, score, limits_int, mc_X, n_cert: int, target: float,
               alpha: float, touchdown_at, leaf_sizes, prior: bool):
    """Grow the family on the rows ``grow``, score and plan each tree on the
    rows ``score``; the winner and every tree's figures.

    A tree predicted to pass beats every tree that is not, then the most
    predicted desired mass, then the fewest boxes.  Returns ``(best,
    tried)``: ``best`` is ``(model, n, k, mass, order, j, precision, a, b,
    pure)`` of the winner (its scoring counts, box masses, plan, prior and
    :func:`grown_pure` boxes), ``tried`` a dict per tree.
    """
    best = None
    tried = []
    cache = FeatureCache(score=X[score], mc=mc_X, grow=X[grow])
    for sb in tree_family(X[grow], y[grow], limits_int, touchdown_at, leaf_sizes):
        n, k = sb.counts(X[score], y[score], cache(sb, "score"))
        mass = box_mass(sb, mc_X, cache(sb, "mc"))
        ng, kg = sb.counts(X[grow], y[grow], cache(sb, "grow"))
        a, b = box_prior(ng, kg, n, k) if prior else (np.ones(len(n)), np.ones(len(n)))
        order, j, val, prec = plan_prefix(n, k, mass, n_cert, target, alpha, a, b)
        tried.append(_tree_figures(sb, j, val, prec))
        # a tree predicted to pass beats every tree that is not, then the most mass
        key = (predicted_pass(prec, n_cert, target, alpha), val, -len(sb.boxes))
        if best is None or key > best[0]:
            best = (key, (sb, n, k, mass, order, j, prec, a, b, grown_pure(ng, kg)))
    return best[1], tried


def _tree_figures(sb: SafeBoxes, j: int, val: float, prec: float) -> dict:
    """What the prediction's ``candidates`` record of one planned tree."""
    return {"min_samples_leaf": sb.min_samples_leaf,
            "failure_weight": sb.failure_weight,
            "touchdown": bool(sb.touchdown),
            "margin": bool(sb.touchdown and sb.touchdown.get("edges")),
            **({"clear": True} if sb.touchdown and sb.touchdown.get("clutter")
               else {}),
            "boxes": len(sb.boxes), "region_boxes": int(j),
            "predicted_desired_mass": round(val, 5),
            "predicted_precision": round(prec, 5)}


def _prior_of(a, b, pure) -> dict:
    """The fitted prior's ``[a, b]`` of the pure and of the other boxes."""
    return {name: [round(float(a[g][0]), 4), round(float(b[g][0]), 4)]
            for name, g in (("pure", pure), ("other", ~pure)) if g.any()}
