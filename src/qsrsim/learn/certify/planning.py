"""Planning the candidate region from exploration data: the order of the
boxes and the prefix predicted to pass (:func:`plan_prefix`), the larger
region worth its draws (:func:`extend_region`) and the first prefix worth
testing (:func:`start_prefix`)."""

from __future__ import annotations

import math

import numpy as np

from qsrsim.core.stats import ALPHA, Z_LOWER, cp_lower, wilson_interval
from qsrsim.learn.certify.bounds import draws_needed, max_failures


def plan_prefix(n, k, mass, n_cert, target, alpha, a=1.0, b=1.0):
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
certify at least this share more desired mass than :func:`plan_prefix`'s
region (a smaller gain is within the simulation's noise, and a larger
region thins the draws of the prefixes tested first)."""

PLAN_MAX_BOXES = 48
""":func:`extend_region` considers at most this many boxes."""



def extend_region(order, j: int, n, k, mass, n_cert: int, target: float,
                  alpha: float = ALPHA, sims: int = PLAN_SIMS, seed: int = 0,
                  a=1.0, b=1.0):
    """How many boxes of ``order`` the candidate region takes: at least
    ``j`` (:func:`plan_prefix`'s prefix), more when that is expected to certify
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


def predicted_pass(precision: float, n_cert: int, target: float, alpha: float) -> bool:
    """Whether ``n_cert`` draws landing desired at the predicted
    ``precision`` would pass the test (:func:`plan_prefix`'s criterion)."""
    return cp_lower(int(math.floor(n_cert * precision)), n_cert, alpha) >= target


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

