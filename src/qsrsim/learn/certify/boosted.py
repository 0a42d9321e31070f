"""The boosted proposer: a boosted classifier's score of the sampler's
draws, cut into boxes whose prefixes are its level sets
(:func:`propose_boosted`)."""

from __future__ import annotations

import numpy as np

from qsrsim.core.stats import ALPHA
from qsrsim.learn.box_fit import empty_model, feature_variants, set_tree, variant_fits
from qsrsim.learn.boxes import SafeBoxes, score_permille
from qsrsim.learn.certify.bounds import max_failures
from qsrsim.learn.certify.exploration import honest_rows
from qsrsim.learn.certify.planning import start_prefix
from qsrsim.learn.certify.region import box_mass

BOOST_ROUNDS = 50
"""Boosting iterations of :func:`propose_boosted`'s classifier."""

BOOST_LEAVES = 15
"""Leaves of each boosted tree."""

BOOST_RATE = 0.2
"""Learning rate of the boosting."""

BOOST_MIN_ROWS = 20
"""Fewest exploration rows in a leaf of a boosted tree (scikit-learn's default)."""

BOOST_L2 = 0.0
"""L2 regularisation of the boosted trees' leaf values (scikit-learn's default)."""

BOOST_BOXES = 150
"""Most boxes (leaves) of the regression tree that cuts the boosted score
into boxes in :func:`propose_boosted` (150 and 300 certified as much in
replays, 100 less; each box is grounded for every state asked)."""

BOOST_MIN_DRAWS = 20
"""Fewest of the sampler's mass draws in one box of :func:`propose_boosted`
(1/1000 of the mass at :data:`MC_DRAWS`)."""

START_SHARE = 0.5
""":func:`propose_boosted`'s first prefix tested expects at least this
share of the certification draws (:func:`start_prefix`)."""


def propose_boosted(X, y, limits_int, mc_X, n_cert: int, target: float,
                    alpha: float = ALPHA, touchdown_at=None, source: str = "",
                    honest: bool = True, random_state: int = 0,
                    tail_floor: float | None = None) -> tuple[SafeBoxes, np.ndarray, dict]:
    """The candidate region of a boosted model's score, cut into boxes.

    X : (n, 12) int, y : (n,) 0/1
        Exploration releases (every round).
    mc_X : (m, 12) int
        The sampler's draws, not simulated (each box's mass).
    n_cert : int
        Certification draws to come.

    A ``HistGradientBoostingClassifier`` is fitted on two thirds of the
    exploration rows (:func:`honest_split`), on the fullest feature set
    that fits clingo's integers (the touchdown point, its margin and its
    clearance where the scene has them).  Its predicted success of the
    sampler's draws ``mc_X`` is cut into at most :data:`BOOST_BOXES` boxes
    by a regression tree grown on those draws (integer faces, so
    ``safe_boxes.lp`` decides them as it decides any box).  Boxes are
    ordered by their mean predicted success: every prefix is a level set
    of the score as the boxes see it, so the test's nested hypotheses
    follow the score from the surest releases down.  The other third of
    the exploration rows predicts each prefix's precision (successes + 1
    over releases + 2 of the rows in it).  The region ends at the largest
    prefix predicted to pass with all ``n_cert`` draws, or further, at the
    last prefix whose predicted precision still reaches the target: the
    test keeps the prefix before the first one that fails, so the boxes
    after the predicted pass cost only the draws they take.  Those later
    boxes are only the ones whose own mean score reaches ``tail_floor``
    (default None: the target; 0: no floor): the union's precision is
    what the test certifies, and a box far below it, at the end of a
    passing prefix, would be allowed on the strength of the boxes before
    it (on the ball with uncertainty, boxes scored 0.97-0.99 held 7
    failures in 29 fresh releases).  The first prefix tested expects
    :data:`START_SHARE` of the draws, so that one early failure among a
    few hundred draws does not end the test.
    Nothing of the certification is read.  Returns ``(model, rank,
    prediction)`` as :func:`propose` does.
    """
    X = np.asarray(X, dtype=np.float64)
    y = np.asarray(y)
    mc = np.asarray(mc_X, dtype=np.float64)
    grow, score = honest_rows(y, honest)
    model = _fullest_model(limits_int, target, touchdown_at)
    F, Fmc = model.features(X), model.features(mc)
    s = _boosted_score(F[grow], y[grow], Fmc, random_state)
    value = _cut_score(model, Fmc, s, random_state)
    mass = box_mass(model, mc, Fmc)
    n, k = model.counts(X[score], y[score], F[score])
    floor = float(target if tail_floor is None else tail_floor)
    order, j0, j, p = _boosted_prefix(value, mass, n, k, n_cert, target, alpha, floor)
    rank = np.zeros(len(model.boxes), dtype=np.int64)
    rank[order[:j]] = np.arange(1, j + 1)
    m = mass[order[:j]]
    start = start_prefix(m, n_cert, target, alpha, share=START_SHARE)
    model.train_n, model.train_desired = n.astype(int).tolist(), k.astype(int).tolist()
    model.score_permille = score_permille(k, n)
    prec = float(p[j - 1]) if j else 0.0
    planned = float(np.sum(m[:j0]) * p[j0 - 1]) if j0 else 0.0
    tried = [{"proposer": "boosted", "features": list(model.derived),
              "boxes": len(model.boxes), "region_boxes": int(j),
              "predicted_desired_mass": round(planned, 5),
              "predicted_precision": round(prec, 5)}]
    prediction = {"proposer": "boosted", "start": start, "start_share": START_SHARE,
                  "region_boxes": int(j), "planned_boxes": int(j0),
                  "expected_certified_mass": None, "prior": {},
                  "box_mass": [round(float(v), 6) for v in mass],
                  "box_score": [round(float(v), 6) for v in value], "tail_floor": float(floor),
                  "mass": float(m.sum()), "predicted_precision": prec,
                  "exploration": int(len(y)), "candidates": tried, "source": source}
    return model, rank, prediction


def _fullest_model(limits_int, target: float, touchdown_at) -> SafeBoxes:
    """An empty box model on the fullest feature set that fits clingo's
    integers (the last one tried when none does)."""
    for td_at in feature_variants(touchdown_at):
        model = empty_model(limits_int, target, td_at, BOOST_MIN_DRAWS)
        if variant_fits(td_at, model):
            break
    return model


def _boosted_score(F, y, Fmc, random_state: int) -> np.ndarray:
    """The boosted classifier fitted on the rows ``F, y``: its predicted
    success of the mass draws ``Fmc`` (a flat score when ``y`` holds one
    outcome)."""
    from sklearn.ensemble import HistGradientBoostingClassifier  # deferred: start-up time
    from threadpoolctl import threadpool_limits  # deferred: start-up time

    if len(set(y.tolist())) < 2:            # one outcome: a flat score
        return np.full(len(Fmc), float(np.mean(y)) if len(y) else 0.0)
    clf = HistGradientBoostingClassifier(max_iter=BOOST_ROUNDS, max_leaf_nodes=BOOST_LEAVES,
                                         learning_rate=BOOST_RATE,
                                         min_samples_leaf=BOOST_MIN_ROWS,
                                         l2_regularization=BOOST_L2,
                                         random_state=random_state)
    # one OpenMP thread: on a few thousand rows a second thread mostly
    # spins, which costs CPU time and saves little wall time
    with threadpool_limits(1, user_api="openmp"):
        return clf.fit(F, y).predict_proba(Fmc)[:, 1]


def _cut_score(model: SafeBoxes, Fmc, s, random_state: int) -> np.ndarray:
    """Cut the score ``s`` of the mass draws into the boxes of ``model``
    (a regression tree on their features); each box's mean score."""
    from sklearn.tree import DecisionTreeRegressor  # deferred: start-up time

    cut = DecisionTreeRegressor(max_leaf_nodes=BOOST_BOXES, min_samples_leaf=BOOST_MIN_DRAWS,
                                random_state=random_state).fit(Fmc, s)
    ids = set_tree(model, cut)
    return cut.tree_.value[ids, 0, 0]


def _boosted_prefix(value, mass, n, k, n_cert: int, target: float, alpha: float,
                    floor: float):
    """The boxes in order of their mean score (ties: more mass first), the
    prefix predicted to pass and the region's length.

    Returns ``(order, j0, j, p)``: ``p`` is each prefix's predicted
    precision on the scoring rows ``n, k`` (successes + 1 over releases +
    2), ``j0`` the largest prefix predicted to pass with all ``n_cert``
    draws (0: none), ``j`` the region's length (at least ``j0`` and 1, 0
    when no box holds mass).
    """
    live = np.flatnonzero(mass > 0)
    order = live[np.lexsort((-mass[live], -value[live]))]
    j0 = j = 0
    p = np.zeros(0)
    if order.size:
        cn, ck = np.cumsum(n[order]), np.cumsum(k[order])
        p = (ck + 1.0) / (cn + 2.0)
        # predicted_pass for every prefix at once: the failures its predicted
        # precision leaves among n_cert draws, against the most that pass
        fails = n_cert - np.floor(n_cert * p).astype(np.int64)
        passing = np.flatnonzero(fails <= max_failures([n_cert], target, alpha)[0])
        j0 = int(passing[-1]) + 1 if passing.size else 0
        # past the prefix predicted to pass: on to the last prefix whose
        # predicted precision reaches the target, over boxes whose own mean
        # score reaches the floor
        reach = np.flatnonzero(p >= target)
        above = int(np.sum(value[order] >= floor))
        j = max(j0, min(int(reach[-1]) + 1 if reach.size else 0, above), 1)
    return order, j0, j, p
