"""Certify the safe default inside its candidate region (issue 21).

The box model of :mod:`qsrsim.learn.safe` tiles the step-2 limits with the
leaves of one decision tree.  Here the work is split in three stages, each
with releases of its own:

1. *Exploration* (rounds of releases drawn by the run's sampler, the later
   rounds only inside boxes that could be safe) *proposes* the candidate
   region: an ordered list of boxes (:func:`propose`), by default the
   level sets of a boosted model's score cut into boxes
   (:func:`propose_boosted`), else a family of trees.  Nothing of the
   certification is seen.
2. *Certification* draws releases from the same sampler conditioned on the
   candidate region by rejection (:func:`draw_in_region`: candidates whose
   rounded integer features fall in a candidate box are kept, exactly as
   ``logic/safe_boxes.lp`` decides it), simulates them and counts, per box,
   how many landed desired.
3. *The test* (:func:`fixed_sequence`): the hypotheses "the union of the
   first k candidate boxes has precision below the target" are tested in
   the proposal's order, from the first prefix that the exploration
   predicts can pass, each with the exact one-sided Clopper-Pearson lower
   bound at level ``alpha``.  The certified region is the last prefix
   rejected before the first that is not.  Nested hypotheses tested in a
   fixed order need no multiplicity correction, so the family-wise error
   is at most ``alpha``: with probability at least 1 - alpha the certified
   region's precision under the sampler (P(desired | allowed)) is at least
   the target.

Every state here is in integer units (mm, mrad, mm/s, mrad/s), the
features those of :meth:`SafeBoxes.features`.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
from dataclasses import dataclass, field

import numpy as np

from qsrsim.core.params import SAMPLER_VERSION
from qsrsim.core.stats import ALPHA, Z_LOWER, cp_lower, cp_upper, wilson_interval
from qsrsim.core.util import stream_seed
from qsrsim.learn.safe import (LEAF_SIZES, SafeBoxes, box_mask, empty_model, feature_variants,
                               fit_safe_boxes, score_permille, set_tree, variant_fits)

__all__ = ["ALPHA", "SAMPLER_VERSION", "cp_lower", "cp_upper", "draws_needed",
           "max_failures", "extend_region", "propose", "propose_boosted", "straddle_region",
           "PROPOSERS",
           "fixed_sequence", "certify_boxes",
           "region_digest", "draw_in_region", "block_seed", "Region",
           "DEFAULT_SHARES", "split_budget", "nothing_certified_line"]

DEFAULT_SHARES = (1 / 3, 1 / 6)
"""Shares of the budget for the uniform first round and the adaptive
second round of exploration; the rest certifies."""

MC_DRAWS = 20000
"""Sampler draws (no physics) that estimate each box's mass."""

BLOCK = 4096
"""Candidates drawn per block by :func:`draw_in_region`."""

MAX_CANDIDATES = 4_000_000
"""Candidates :func:`draw_in_region` tries at most (rejection costs no
simulation, but a region of tiny mass would spin forever)."""


# ----------------------------------------------------------------------
# exact binomial bounds

def draws_needed(target: float, alpha: float = ALPHA, failures: int = 0) -> int:
    """The least number of draws with ``failures`` failures whose
    :func:`cp_lower` reaches ``target`` (299 at 0.99 with none)."""
    if failures == 0:          # the bound is target**n = alpha: closed form
        n = max(1, math.ceil(math.log(alpha) / math.log(target)))
        while cp_lower(n, n, alpha) < target:
            n += 1
        return n
    n = draws_needed(target, alpha, 0) + failures
    while cp_lower(n - failures, n, alpha) < target:
        n += max(1, n // 200)
    while n > failures + 1 and cp_lower(n - 1 - failures, n - 1, alpha) >= target:
        n -= 1
    return n


# ----------------------------------------------------------------------
# the candidate region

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


def box_mass(sb: SafeBoxes, mc_X, features=None) -> np.ndarray:
    """Share of the sampler's draws ``mc_X`` (integer states) in each box
    (``features``: their features, if known)."""
    box = sb.box_of(mc_X, features)
    ok = box >= 0
    return np.bincount(box[ok], minlength=len(sb.boxes)) / max(len(mc_X), 1)


FAILURE_WEIGHTS = (1.0, 10.0)
"""Weights of an undesired release in the proposal trees' splits: 1 (the
tree of today's box model) and 10, which cuts failures away from the
boxes' faces (a split placed where one class is ten times dearer)."""


def _trees(X, y, limits_int, touchdown_at, leaf_sizes, random_state=0, weights=None):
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


PRIOR_MAX_STRENGTH = 50.0
"""Largest strength (a + b) that :func:`fit_beta_binomial` fits: at most
50 pseudo-rows, so a box's own scoring rows soon outweigh them."""

PRIOR_MIN_BOXES = 3
"""A group of boxes with fewer scored boxes keeps the flat prior."""


def fit_beta_binomial(k, n) -> tuple[float, float]:
    """The Beta(a, b) of the grid that makes the counts most likely
    (beta-binomial marginal likelihood).

    k, n : (m,) int
        Successes and trials of m groups of releases (boxes).

    The grid has 60 means from 1 - 10^-3 to 0.5 (geometric in 1 - mean)
    and 40 strengths a + b from 2 to :data:`PRIOR_MAX_STRENGTH`."""
    from scipy.special import betaln
    A, B, norm = _prior_grid()
    # boxes with equal counts add equal terms: each distinct pair once
    pairs, times = np.unique(np.column_stack([np.asarray(k, dtype=float),
                                              np.asarray(n, dtype=float)]),
                             axis=0, return_counts=True)
    k, n = pairs[:, 0], pairs[:, 1]
    ll = ((betaln(k + A, n - k + B) - norm) * times).sum(axis=2)
    i, j = np.unravel_index(np.argmax(ll), ll.shape)
    return float(A[i, j, 0]), float(B[i, j, 0])


@functools.lru_cache(maxsize=1)
def _prior_grid():
    """:func:`fit_beta_binomial`'s grid: (60, 40, 1) pseudo-counts A and B
    and their log Beta function."""
    from scipy.special import betaln
    mean = 1.0 - np.geomspace(1e-3, 0.5, 60)[:, None, None]
    strength = np.geomspace(2.0, PRIOR_MAX_STRENGTH, 40)[None, :, None]
    A, B = mean * strength, (1.0 - mean) * strength
    return A, B, betaln(A, B)


def grown_pure(n_grow, k_grow) -> np.ndarray:
    """(L,) bool: the boxes with growing rows and no failure among them
    (the first group of :func:`box_prior`)."""
    n_grow, k_grow = np.asarray(n_grow), np.asarray(k_grow)
    return (n_grow > 0) & (k_grow == n_grow)


def box_prior(n_grow, k_grow, n, k) -> tuple[np.ndarray, np.ndarray]:
    """Beta pseudo-counts ``(a, b)`` of each box's success rate, fitted to
    the tree's own boxes (empirical Bayes).

    n_grow, k_grow : (L,) int
        Releases of the rows that grew the tree in each box, and how many
        landed desired.
    n, k : (L,) int
        The same on the honest scoring rows.

    The boxes fall in two groups: those pure on their growing rows
    (:func:`grown_pure`) and the rest.  Each group's prior is the Beta
    that :func:`fit_beta_binomial` fits to its boxes' scoring counts.  The
    groups are defined by the growing rows, which the scoring rows are
    independent of, so the fit is not flattered by the choice of the
    boxes.  The failure pseudo-count is then raised to at least 1, as in
    the flat prior: the fit takes a group's boxes to be alike, which
    would make a large box with no scoring failure look surer than it is
    (on the carton, boxes of 100 of 100 scoring rows hold about 0.99).
    A group with fewer than :data:`PRIOR_MIN_BOXES` scored boxes keeps
    Beta(1, 1).  A box with 7 of 7 scoring rows is then predicted near its
    group's rate (0.98 when the group's is 0.998) rather than at 8 / 9.
    """
    n_grow, k_grow, n, k = (np.asarray(v, dtype=float) for v in (n_grow, k_grow, n, k))
    a, b = np.ones(len(n)), np.ones(len(n))
    pure = grown_pure(n_grow, k_grow)
    for group in (pure, ~pure):
        scored = group & (n > 0)
        if scored.sum() >= PRIOR_MIN_BOXES:
            a[group], b[group] = fit_beta_binomial(k[scored], n[scored])
    return a, np.maximum(b, 1.0)


def _plan(n, k, mass, n_cert, target, alpha, a=1.0, b=1.0):
    """Order the boxes and pick how many the region takes.

    Boxes are ordered by the one-sided Wilson lower bound of their
    exploration share (ties: more mass first).  ``p_i = (k_i + a_i) / (n_i
    + a_i + b_i)`` predicts each box's success (``a, b``: the prior of
    :func:`box_prior`, 1 and 1 when flat).  For each prefix j, were it the
    region, all ``n_cert`` draws fall in it and the prefix is predicted to
    pass when the Clopper-Pearson bound of its predicted successes reaches
    the target.  The region is the prefix of the most predicted desired
    mass that is predicted to pass (at least the first box).  Returns
    ``(order, j, predicted desired mass, predicted precision)``.
    """
    lower, _ = wilson_interval(k, n, z=Z_LOWER)
    lower = np.where(n > 0, lower, 0.0)
    p = (k + a) / (n + a + b)
    live = np.flatnonzero((mass > 0) & (n > 0))
    order = live[np.lexsort((-mass[live], -lower[live]))]
    if order.size == 0:
        return order, 0, 0.0, 0.0
    m = mass[order]
    good = np.cumsum(m * p[order])
    share = good / np.cumsum(m)
    best_j, best_val = 1, -1.0
    for j in range(1, len(order) + 1):
        kk = int(math.floor(n_cert * share[j - 1]))
        if cp_lower(kk, n_cert, alpha) >= target and good[j - 1] > best_val:
            best_j, best_val = j, float(good[j - 1])
    if best_val < 0:
        best_val = float(good[0])
    return order, best_j, best_val, float(share[best_j - 1])


PLAN_SIMS = 1000
"""Simulated certifications of a candidate region in :func:`extend_region`."""

PLAN_HOPE = 0.02
""":func:`extend_region` considers prefixes whose predicted precision is
at least the target minus this."""

PLAN_GAIN = 0.02
""":func:`extend_region` takes more boxes only when they are expected to
certify at least this share more desired mass than :func:`_plan`'s
region (a smaller gain is within the simulation's noise, and a larger
region thins the draws of the prefixes tested first)."""

PLAN_MAX_BOXES = 48
""":func:`extend_region` considers at most this many boxes."""


def max_failures(draws, target: float, alpha: float = ALPHA) -> np.ndarray:
    """For each number of draws, the most failures among them that still
    pass the test (:func:`cp_lower` of the successes reaches ``target``);
    -1 where even no failure would not (fewer than :func:`draws_needed`).

    draws : (m,) int.  A bisection over the failures for all of them at
    once (the bound falls as the failures grow).
    """
    d = np.asarray(draws, dtype=np.int64)
    lo = np.full(d.shape, -1, dtype=np.int64)        # known to pass (or -1)
    hi = d.copy()                                     # known to fail
    while True:
        open_ = hi - lo > 1
        if not open_.any():
            return lo
        mid = (lo + hi) // 2
        k = d - mid
        ok = (k > 0) & (cp_lower(k, d, alpha) >= target)
        lo = np.where(open_ & ok, mid, lo)
        hi = np.where(open_ & ~ok, mid, hi)


def extend_region(order, j: int, n, k, mass, n_cert: int, target: float,
                  alpha: float = ALPHA, sims: int = PLAN_SIMS, seed: int = 0,
                  a=1.0, b=1.0):
    """How many boxes of ``order`` the candidate region takes: at least
    ``j`` (:func:`_plan`'s prefix), more when that is expected to certify
    more desired mass.

    The test keeps the prefix before the first one that fails, so a box at
    the end of the order costs only the draws it takes from the boxes
    before it: it may be worth adding although it is unlikely to pass.
    The certification is simulated ``sims`` times (seeded, so the same
    exploration gives the same region): each box's success rate is drawn
    from its posterior Beta(k + a, n - k + b) on the honest scoring rows
    (``a, b``: the prior of :func:`box_prior`, 1 and 1 when flat),
    the ``n_cert`` draws are shared out by mass over a region of J boxes,
    and the fixed-sequence test runs from that region's start prefix
    (:func:`start_prefix`).  The J with the most expected certified desired
    mass wins when it is more than ``j`` and beats ``j`` by
    :data:`PLAN_GAIN` (:data:`PLAN_HOPE` and :data:`PLAN_MAX_BOXES` bound
    the J tried; every J from 1 is simulated, one after the other from the
    same random stream).  It reads exploration data only, so the guarantee
    does not depend on it.
    Returns ``(J, expected certified desired mass)``.
    """
    order = np.asarray(order)
    if order.size == 0 or j <= 0:
        return int(j), 0.0
    n, k, mass = np.asarray(n, float), np.asarray(k, float), np.asarray(mass, float)
    a = np.broadcast_to(np.asarray(a, dtype=float), n.shape)
    b = np.broadcast_to(np.asarray(b, dtype=float), n.shape)
    p = (k + a) / (n + a + b)
    m = mass[order]
    share = np.cumsum(m * p[order]) / np.maximum(np.cumsum(m), 1e-300)
    hope = np.flatnonzero(share >= target - PLAN_HOPE)
    L = min(max(j, int(hope[-1]) + 1 if hope.size else 1), len(order), max(j, PLAN_MAX_BOXES))
    idx = order[:L]
    rng = np.random.default_rng(seed)
    q = 1.0 - rng.beta(k[idx] + a[idx], n[idx] - k[idx] + b[idx], size=(sims, L))
    # the places of each box's first G failures in an endless run of its
    # draws give its failures among its first d draws, for every d, from the
    # same randomness (regions of different sizes are compared on the same
    # simulated certifications); a box with G failures fails every prefix
    # it is in, since no test of n_cert draws passes with G - 1
    G = int(max_failures([n_cert], target, alpha)[0]) + 2
    at = np.cumsum(rng.geometric(np.clip(q, 1e-12, 1.0)[..., None], size=(sims, L, G)),
                   axis=2)
    C = np.cumsum(m[:L])
    good = np.concatenate([[0.0], np.cumsum(m[:L] * p[idx])])
    need = draws_needed(target, alpha)
    evs = []
    best_J, best_ev = 1, -1.0
    for J in range(1, L + 1):
        d = np.floor(n_cert * m[:J] / C[J - 1] + 0.5).astype(np.int64)
        D = np.cumsum(d)
        start = int(min(max(np.searchsorted(D, need) + 1, 1), J))
        F = np.cumsum((at[:, :J, :] <= d[None, :, None]).sum(axis=2), axis=1)   # (sims, J)
        ok = F <= max_failures(D, target, alpha)
        ok[:, :start - 1] = True                                  # prefixes not tested
        first_bad = np.where(ok.all(axis=1), J, np.argmin(ok, axis=1))
        kept = np.where(first_bad >= start, first_bad, 0)
        ev = float(good[kept].mean())
        evs.append(ev)
        if ev > best_ev + 1e-12:
            best_J, best_ev = J, ev
    base = evs[j - 1] if j <= len(evs) else best_ev
    if best_J <= j or best_ev < (1.0 + PLAN_GAIN) * base:
        return int(j), float(base)
    return int(best_J), best_ev


def _passes(precision: float, n_cert: int, target: float, alpha: float) -> bool:
    """Whether ``n_cert`` draws landing desired at the predicted
    ``precision`` would pass the test (:func:`_plan`'s criterion)."""
    return cp_lower(int(math.floor(n_cert * precision)), n_cert, alpha) >= target


def propose(X, y, limits_int, mc_X, n_cert: int, target: float,
            alpha: float = ALPHA, touchdown_at=None, leaf_sizes=LEAF_SIZES,
            source: str = "", peel: float | None = None,
            honest: bool = True, extend: bool = True,
            prior: bool = True, proposer: str = "auto",
            tail_floor: float | None = None) -> tuple[SafeBoxes, np.ndarray, dict]:
    """The candidate region from exploration data alone.

    ``proposer``:

    * ``"auto"`` (the default): :func:`propose_boosted`'s region when its
      own scoring rows predict that some prefix passes (``planned_boxes``
      > 0), else the trees' (their ``candidates`` then start with the
      boosted one's figures).  On smooth success functions (the scenes of
      ``scenes/``) the boosted score's level sets certify more; on a
      success that steps along one or two parameters, among ten that do
      not matter, the boosted score is noisier than one tree and often
      predicts no pass, and the trees take over.
    * ``"boosted"``: :func:`propose_boosted` alone.
    * ``"trees"``: the family of trees described below.

    X : (n, 12) int, y : (n,) 0/1
        Exploration releases (every round).
    mc_X : (m, 12) int
        Releases drawn by the sampler, not simulated: they measure each
        box's mass under the sampler.
    n_cert : int
        Certification draws to come (they decide how large a region can
        pass).
    tail_floor : float, optional
        :func:`propose_boosted`'s floor for the boxes past the prefix
        predicted to pass (default: the target).

    One tree per leaf size and feature set (:func:`qsrsim.learn.safe.
    fit_safe_boxes`) is grown on two thirds of the exploration rows
    (:func:`honest_split`) and its leaves are scored on the other third:
    a tree's purest leaves are optimistic on the rows that grew them (a
    leaf carved out of noise can look pure), so the order and the
    predictions use rows the tree never saw.  Each tree is planned by
    :func:`_plan` and the one with the most predicted certified desired
    mass wins; with ``extend``, :func:`extend_region` may then add boxes
    to its region.  With ``prior`` both predict a box's success with the
    prior that :func:`box_prior` fits to the tree's boxes (``prediction
    ["prior"]``: its ``[a, b]`` for the pure and the other boxes), else
    with Beta(1, 1).  Returns ``(model, rank, prediction)``: the winner, the
    rank of each of its boxes (0: not in the region) and what the
    exploration predicts (``start``: the first prefix length to test).
    """
    if proposer not in PROPOSERS:
        raise ValueError(f"proposer must be one of {PROPOSERS}, got {proposer!r}")
    if proposer in ("auto", "boosted"):
        out = propose_boosted(X, y, limits_int, mc_X, n_cert, target, alpha, touchdown_at,
                              source=source, honest=honest, tail_floor=tail_floor)
        if proposer == "boosted" or out[2]["planned_boxes"] > 0:
            return out
        boosted = out[2]["candidates"]
    else:
        boosted = []
    peel = PEEL if peel is None else peel
    X = np.asarray(X, dtype=np.float64)
    y = np.asarray(y)
    grow, score = honest_rows(y, honest)          # score: the rows that score the leaves
    best = None
    tried = []
    cache = FeatureCache(score=X[score], mc=mc_X, grow=X[grow])
    for sb in _trees(X[grow], y[grow], limits_int, touchdown_at, leaf_sizes):
        n, k = sb.counts(X[score], y[score], cache(sb, "score"))
        mass = box_mass(sb, mc_X, cache(sb, "mc"))
        ng, kg = sb.counts(X[grow], y[grow], cache(sb, "grow"))
        a, b = box_prior(ng, kg, n, k) if prior else (np.ones(len(n)), np.ones(len(n)))
        order, j, val, prec = _plan(n, k, mass, n_cert, target, alpha, a, b)
        tried.append({"min_samples_leaf": sb.min_samples_leaf,
                      "failure_weight": sb.failure_weight,
                      "touchdown": bool(sb.touchdown),
                      "margin": bool(sb.touchdown and sb.touchdown.get("edges")),
                      **({"clear": True} if sb.touchdown and sb.touchdown.get("clutter")
                         else {}),
                      "boxes": len(sb.boxes), "region_boxes": int(j),
                      "predicted_desired_mass": round(val, 5),
                      "predicted_precision": round(prec, 5)})
        # a tree predicted to pass beats every tree that is not, then the most mass
        key = (_passes(prec, n_cert, target, alpha), val, -len(sb.boxes))
        if best is None or key > best[0]:
            best = (key, sb, n, k, mass, order, j, prec, a, b, grown_pure(ng, kg))
    _, sb, n, k, mass, order, j, prec, a, b, pure = best
    planned = j
    j, expected = (extend_region(order, j, n, k, mass, n_cert, target, alpha, a=a, b=b)
                   if extend else (j, None))
    prior_of = {name: [round(float(a[g][0]), 4), round(float(b[g][0]), 4)]
                for name, g in (("pure", pure), ("other", ~pure)) if g.any()}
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
                  "prior": prior_of,
                  "box_mass": [round(float(v), 6) for v in mass],
                  "mass": float(m.sum()), "predicted_precision": prec,
                  "exploration": int(len(y)), "candidates": boosted + tried, "source": source}
    return sb, rank, prediction


PROPOSERS = ("auto", "boosted", "trees")
"""What may propose the candidate region (:func:`propose`)."""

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
    from sklearn.ensemble import HistGradientBoostingClassifier
    from sklearn.tree import DecisionTreeRegressor
    from threadpoolctl import threadpool_limits

    X = np.asarray(X, dtype=np.float64)
    y = np.asarray(y)
    mc = np.asarray(mc_X, dtype=np.float64)
    grow, score = honest_rows(y, honest)
    for td_at in feature_variants(touchdown_at):
        model = empty_model(limits_int, target, td_at, BOOST_MIN_DRAWS)
        if variant_fits(td_at, model):
            break
    F, Fmc = model.features(X), model.features(mc)
    if len(set(y[grow].tolist())) < 2:            # one outcome: a flat score
        s = np.full(len(mc), float(np.mean(y[grow])) if grow.any() else 0.0)
    else:
        clf = HistGradientBoostingClassifier(max_iter=BOOST_ROUNDS, max_leaf_nodes=BOOST_LEAVES,
                                             learning_rate=BOOST_RATE,
                                             min_samples_leaf=BOOST_MIN_ROWS,
                                             l2_regularization=BOOST_L2,
                                             random_state=random_state)
        # one OpenMP thread: on a few thousand rows a second thread mostly
        # spins, which costs CPU time and saves little wall time
        with threadpool_limits(1, user_api="openmp"):
            s = clf.fit(F[grow], y[grow]).predict_proba(Fmc)[:, 1]
    cut = DecisionTreeRegressor(max_leaf_nodes=BOOST_BOXES, min_samples_leaf=BOOST_MIN_DRAWS,
                                random_state=random_state).fit(Fmc, s)
    ids = set_tree(model, cut)
    value = cut.tree_.value[ids, 0, 0]
    mass = box_mass(model, mc, Fmc)
    n, k = model.counts(X[score], y[score], F[score])
    live = np.flatnonzero(mass > 0)
    order = live[np.lexsort((-mass[live], -value[live]))]
    rank = np.zeros(len(model.boxes), dtype=np.int64)
    j0 = j = 0
    p = np.zeros(0)
    floor = float(target if tail_floor is None else tail_floor)
    if order.size:
        cn, ck = np.cumsum(n[order]), np.cumsum(k[order])
        p = (ck + 1.0) / (cn + 2.0)
        # _passes for every prefix at once: the failures its predicted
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


def start_prefix(mass, n_cert: int, target: float, alpha: float = ALPHA,
                 share: float = 0.0) -> int:
    """The first prefix length worth testing: the shortest whose expected
    share of ``n_cert`` draws (``mass``: the ranked boxes' masses in order)
    could pass without a failure (:func:`draws_needed`) and, with
    ``share``, expects at least that share of the draws; 0 for no boxes.
    It is fixed before any certification release is drawn."""
    m = np.asarray(mass, dtype=float)
    if not m.size:
        return 0
    expect = n_cert * np.cumsum(m) / max(float(m.sum()), 1e-300)
    need = max(float(draws_needed(target, alpha)), float(share) * n_cert)
    start = int(np.searchsorted(expect, need) + 1)
    return min(max(start, 1), len(m))


def straddle_region(X, y, limits_int, target: float, touchdown_at=None,
                    leaf_sizes=LEAF_SIZES) -> Region | None:
    """Where a later exploration round draws: the leaves of a tree grown on
    the earlier rounds that exploration has not shown unsafe.

    Of the trees of :func:`propose`'s family, the one with the most
    training releases in leaves whose one-sided 95 % Wilson *upper* bound
    reaches the target is taken; its region is those leaves (ordered as
    :func:`_plan` orders).  They hold the boxes that could be safe, those
    near the target and those above it: the straddle set of level-set
    active learning.  None when no leaf qualifies.
    """
    X = np.asarray(X, dtype=np.float64)
    y = np.asarray(y)
    best = None
    cache = FeatureCache(all=X)
    for sb in _trees(X, y, limits_int, touchdown_at, leaf_sizes):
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


# ----------------------------------------------------------------------
# drawing inside a region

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


# ----------------------------------------------------------------------
# the test

def fixed_sequence(draws, desired, start: int, target: float, alpha: float = ALPHA):
    """Fixed-sequence test of nested prefixes.

    draws, desired : (j,) int
        Certification releases that fell in each candidate box, in the
        proposal's order, and how many of them landed desired.
    start : int
        First prefix length tested (1-based).
    Returns ``(k, tests)``: the longest prefix certified (0: none) and the
    tested prefixes ``{"prefix", "draws", "desired", "lower"}`` up to and
    including the first that failed.
    """
    D = np.cumsum(np.asarray(draws, dtype=np.int64))
    K = np.cumsum(np.asarray(desired, dtype=np.int64))
    k, tests = 0, []
    for j in range(max(start, 1), len(D) + 1):
        lo = cp_lower(K[j - 1], D[j - 1], alpha)
        tests.append({"prefix": j, "draws": int(D[j - 1]), "desired": int(K[j - 1]),
                      "lower": lo})
        if lo < target:
            break
        k = j
    return k, tests


def certify_boxes(sb: SafeBoxes, rank, X_cert, y_cert, start: int, target: float,
                  alpha: float = ALPHA, attempts: int = 1, source: str = "",
                  tried: int | None = None) -> dict:
    """Count the certification releases per candidate box and test.

    ``X_cert`` (integer states) were drawn inside the region; rows outside
    it (none, unless the caller mixed data) are not counted.  The level is
    ``alpha / attempts`` (a region certified again after a failure pays
    for the earlier looks).  Returns the ``certification`` dict of
    :class:`SafeBoxes`.
    """
    rank = np.asarray(rank, dtype=np.int64)
    region = Region(sb, rank)
    order = region.order
    dn, dk = sb.counts(X_cert, y_cert)
    level = alpha / max(int(attempts), 1)
    k, tests = fixed_sequence(dn[order], dk[order], start, target, level)
    inside = int(dn[order].sum())
    return {"prefix": int(k), "start": int(start), "target": float(target),
            "alpha": float(level), "attempts": int(attempts),
            "draws": inside, "desired": int(dk[order].sum()),
            "certified_draws": int(dn[order[:k]].sum()),
            "certified_desired": int(dk[order[:k]].sum()),
            "lower": (tests[-1]["lower"] if k == 0 and tests
                      else next((t["lower"] for t in tests if t["prefix"] == k), 0.0)),
            "box_draws": dn.astype(int).tolist(), "box_desired": dk.astype(int).tolist(),
            "tests": tests, "region": region_digest(sb, rank), "rank": rank.tolist(),
            "source": str(source), "candidates_tried": tried}


def best_lower(cert: dict) -> tuple[float, int]:
    """The best Clopper-Pearson lower bound over the tested prefixes and its
    draws (what :func:`nothing_certified_line` reports)."""
    tests = cert.get("tests") or []
    if not tests:
        return 0.0, 0
    t = max(tests, key=lambda t: (t["lower"], t["draws"]))
    return float(t["lower"]), int(t["draws"])


def nothing_certified_line(cert: dict, target: float, coverage_at=None) -> str:
    """What a run that certified nothing says: how far it got.

    ``coverage_at`` : optional (precision, coverage) of a lower target that
    would have allowed something (estimated on the certification data).
    """
    lo, d = best_lower(cert)
    s = (f"best region: lower bound {lo:.4f} over {d} releases; nothing allowed at "
         f"{target:g}")
    if coverage_at is not None:
        p, c = coverage_at
        s += f"; --precision {p:g} would allow about {c:.2f} of the desired releases"
    return s


def split_budget(budget: int, shares=DEFAULT_SHARES) -> tuple[int, int, int]:
    """Uniform exploration, adaptive exploration and certification draws of a budget."""
    n1 = max(1, int(round(budget * shares[0])))
    n2 = max(0, int(round(budget * shares[1])))
    n3 = max(1, budget - n1 - n2)
    return n1, n2, n3


@dataclass
class Outcome:
    """What :func:`explore_and_certify` found (the synthetic test reads it)."""

    model: SafeBoxes
    rank: np.ndarray
    prediction: dict
    certification: dict
    spent: dict = field(default_factory=dict)

    @property
    def certified(self) -> np.ndarray:
        """Mask of the boxes certified safe."""
        r = np.asarray(self.rank)
        k = self.certification["prefix"]
        return (r > 0) & (r <= k)

    def allows(self, X, features=None) -> np.ndarray:
        """(n,) bool: the integer states ``X`` that the certified boxes hold
        (``features`` as for :meth:`SafeBoxes.box_of`)."""
        return box_mask(self.model.box_of(X, features), self.certified)


def explore_and_certify(sample, label, limits_int, budget: int, seed: int, target: float,
                        alpha: float = ALPHA, touchdown_at=None, shares=DEFAULT_SHARES,
                        leaf_sizes=LEAF_SIZES, mc_draws: int = MC_DRAWS,
                        certify_on_exploration: bool = False,
                        proposer: str = "auto") -> Outcome:
    """The whole procedure on any sampler and labeller (no files).

    sample : (k, seed) -> (k, 12) SI states; label : (k, 12) SI -> (k,) 0/1
    (nan for unusable).  ``certify_on_exploration`` is the deliberately
    wrong variant, for the guarantee test: the proposal is fitted and
    scored on all exploration rows, and the region is tested on the same
    rows that chose it.  ``proposer``: see :func:`propose`.  ``qsrsim run`` runs the same stages with datasets
    on disk (:mod:`qsrsim.pipeline.certify`).
    """
    n1, n2, n3 = split_budget(budget, shares)
    scale = 1000

    def usable(Xs, ys):
        ys = np.asarray(ys, dtype=float)
        ok = ~np.isnan(ys)
        return np.rint(Xs[ok] * scale).astype(np.int64), ys[ok].astype(int)

    X1 = np.asarray(sample(n1, block_seed(seed, 1, 0)))
    Xe, ye = usable(X1, label(X1))
    if n2 and len(set(ye.tolist())) > 1:
        reg = straddle_region(Xe, ye, limits_int, target, touchdown_at, leaf_sizes)
        if reg is not None:
            X2, _ = draw_in_region(sample, reg.contains, n2, seed, 2)
            if len(X2):
                a, b = usable(X2, label(X2))
                Xe, ye = np.vstack([Xe, a]), np.concatenate([ye, b])
    mc = np.rint(np.asarray(sample(mc_draws, block_seed(seed, 4, 0))) * scale).astype(np.int64)
    if len(set(ye.tolist())) < 2:
        raise ValueError("exploration found a single outcome")
    sb, rank, pred = propose(Xe, ye, limits_int, mc, n3, target, alpha, touchdown_at,
                             leaf_sizes, honest=not certify_on_exploration, proposer=proposer)
    region = Region(sb, rank)
    if certify_on_exploration:
        Xc, yc = Xe[region.contains(Xe)], ye[region.contains(Xe)]
    else:
        X3, _ = draw_in_region(sample, region.contains, n3, seed, 3)
        Xc, yc = usable(X3, label(X3)) if len(X3) else (np.zeros((0, 12)), np.zeros(0))
    cert = certify_boxes(sb, rank, Xc, yc, pred["start"], target, alpha)
    sb.rank, sb.certification = [int(v) for v in rank], cert
    return Outcome(sb, rank, pred, cert, {"explore": int(len(ye)), "certify": int(len(yc))})
