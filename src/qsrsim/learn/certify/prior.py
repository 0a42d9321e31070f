"""The fitted prior of a box's success rate: a beta-binomial fitted to the
scoring counts of a tree's own boxes (empirical Bayes), one per group of
boxes."""

from __future__ import annotations

import functools

import numpy as np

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
    from scipy.special import betaln  # deferred: start-up time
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
    from scipy.special import betaln  # deferred: start-up time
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

