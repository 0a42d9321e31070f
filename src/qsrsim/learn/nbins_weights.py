"""The feature weights of N-Bins and their bins (the paper's Figs. 5 and 6).

Per feature, the four moments of each class (:func:`class_moments`), the
importance and weight from their differences (:func:`feature_weights`), the
rank by weight (:func:`feature_ranks`) and the number of bins the rank
gives (:func:`number_of_bins`).  :class:`qsrsim.learn.nbins.NBinsClassifier`
fits with these; the readings of the paper they follow are listed in
:mod:`qsrsim.learn.nbins`.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["class_moments", "feature_weights", "feature_ranks", "number_of_bins"]


def class_moments(X: np.ndarray) -> np.ndarray:
    """Mean, variance, skewness and excess kurtosis of each column of ``X``.

    Parameters
    ----------
    X : ndarray of shape (n_samples, n_features)
        The instances of one class (at least one row).

    Returns
    -------
    ndarray of shape (4, n_features)
        Rows: mean, population variance, skewness (``scipy.stats.skew``,
        ``bias=True``) and Fisher kurtosis (``scipy.stats.kurtosis``,
        ``bias=True``).  Where a column is constant (variance 0, judged
        with scipy's tolerance), its skewness and kurtosis are 0.
    """
    X = np.asarray(X, dtype=np.float64)
    mean = X.mean(axis=0)
    d = X - mean
    m2 = np.mean(d ** 2, axis=0)
    # scipy treats a column as constant when m2 is below this (round-off).
    degenerate = m2 <= (np.finfo(np.float64).resolution * np.abs(mean)) ** 2
    degenerate |= m2 == 0.0
    # m3 / m2**1.5 and m4 / m2**2 through standardised deviations, which
    # neither underflow nor overflow for tiny or huge variances.
    z = d / np.sqrt(np.where(degenerate, 1.0, m2))
    skew = np.where(degenerate, 0.0, np.mean(z ** 3, axis=0))
    kurt = np.where(degenerate, 0.0, np.mean(z ** 4, axis=0) - 3.0)
    return np.vstack([mean, m2, skew, kurt])


def feature_weights(X0: np.ndarray, X1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Importances and weights of the features (paper, Fig. 5).

    Parameters
    ----------
    X0, X1 : ndarray of shape (n_i, n_features)
        Instances of class C0 and of class C1.

    Returns
    -------
    importance : ndarray of shape (n_features,)
        ``IMP_f = |d mean| + |d var| + |d skew| + |d kurt|``.
    weights : ndarray of shape (n_features,)
        ``W_f = IMP_f / sum(IMP)``; uniform when every ``IMP_f`` is 0.
    """
    importance = np.abs(class_moments(X1) - class_moments(X0)).sum(axis=0)
    total = importance.sum()
    if total > 0 and np.isfinite(total):
        weights = importance / total
    else:
        weights = np.full(importance.shape, 1.0 / importance.size)
    return importance, weights


def feature_ranks(weights: np.ndarray) -> np.ndarray:
    """1-based ranks of ``weights`` in decreasing order, ties by index."""
    order = np.argsort(-np.asarray(weights), kind="stable")
    ranks = np.empty(order.size, dtype=np.int64)
    ranks[order] = np.arange(1, order.size + 1)
    return ranks


def number_of_bins(ranks: np.ndarray, bin_mul: float, aug_bin: int) -> np.ndarray:
    """``NB_f = floor(bin_mul * n_features / R_f) + aug_bin`` (paper, Fig. 6)."""
    ranks = np.asarray(ranks)
    n = ranks.size
    # The tiny allowance keeps e.g. 0.29 * 100 / 1 (28.999999999999996 in
    # floating point) at the floor of the exact quotient, 29.
    return np.array([math.floor(bin_mul * n / int(r) + 1e-9) + int(aug_bin)
                     for r in ranks], dtype=np.int64)
