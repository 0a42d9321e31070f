"""N-Bins: the binary classifier of the paper (its Figs. 5, 6 and 7).

N-Bins weighs every feature by how differently its values are distributed
in the two classes, divides each feature's range into equal bins (more bins
for more important features), gives each bin a *strength* from the labelled
values that fall into it, and classifies a state by the weighted sum of the
strengths of the bins its values fall into.  The bin of largest strength of
each feature gives the suggested safest state ``sVal`` and its limits
``SValLim``; the bin of smallest strength the worst state.

Readings of the paper fixed here (see ``docs/decisions.md``):

* the second class, ``classes_[1]``, is the desired class C1; the first,
  ``classes_[0]``, is C0 (for labels 0/1: 1 desired, 0 undesired);
* ``sigma_f`` is the population variance (``ddof=0``); skewness and kurtosis
  are the moment coefficients of :func:`scipy.stats.skew` and
  :func:`scipy.stats.kurtosis` with their defaults (``bias=True``, Fisher's
  excess kurtosis); where a feature has zero variance within a class its
  undefined skewness and kurtosis count as 0;
* if every importance is 0 (both classes have the same four moments in
  every feature) the weights are uniform, ``1 / n_features``;
* ranks are 1-based positions in decreasing weight order, ties broken by
  feature index (the lower index gets the better rank), so ranks are a
  permutation of ``1 .. n_features``;
* bins are half-open ``[e_k, e_{k+1})`` except the last, which also holds
  its upper edge; a value below the first edge falls in the first bin and a
  value above the last edge in the last bin (for training and test values);
* ties of bin strength pick the lowest bin index, for sVal and for worst;
* a feature with no given limits takes its training minimum and maximum; if
  those are equal, the range ``[v - 0.5, v + 0.5]``.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets, type_of_target
from sklearn.utils.validation import check_is_fitted, validate_data

from qsrsim.core.params import AUG_BIN, BIN_MUL
from qsrsim.learn.nbins_weights import class_moments, feature_ranks, feature_weights, number_of_bins

__all__ = ["NBinsClassifier", "Suggestion", "class_moments", "feature_weights",
           "feature_ranks", "number_of_bins"]


@dataclass(frozen=True)
class Suggestion:
    """The suggested (safest) and the worst state of an N-Bins model.

    Attributes
    ----------
    sval : ndarray of shape (n_features,)
        Centre of the bin of largest strength of each feature.
    sval_limits : ndarray of shape (n_features, 2)
        Lower and upper edge of that bin.
    worst : ndarray of shape (n_features,)
        Centre of the bin of smallest strength of each feature.
    worst_limits : ndarray of shape (n_features, 2)
        Lower and upper edge of that bin.
    sval_bins, worst_bins : ndarray of shape (n_features,)
        0-based indices of the chosen bins.
    """

    sval: np.ndarray
    sval_limits: np.ndarray
    worst: np.ndarray
    worst_limits: np.ndarray
    sval_bins: np.ndarray
    worst_bins: np.ndarray


def _bin_index(values: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """0-based bin of each value; out-of-range values go to the edge bins.

    A value equal to an inner edge belongs to the bin above it.
    """
    return np.searchsorted(edges[1:-1], values, side="right")


class NBinsClassifier(ClassifierMixin, BaseEstimator):
    """The N-Bins binary classifier and state suggester.

    Parameters
    ----------
    bin_mul : float, default=1.8
        ``binMul`` of the paper: a positive real scaling the number of bins
        of the most important features.
    aug_bin : int, default=4
        ``augBin`` of the paper: a positive integer added to every feature's
        number of bins (the least a feature gets).
    limits : array-like of shape (n_features, 2), default=None
        Lower and upper limit of each feature (the step-2 limits the
        instances were drawn from), divided into the bins.  ``None`` uses
        the training minimum and maximum of each feature.
    moment_scale : float or array-like of shape (n_features,), default=None
        Factor applied to the values before the class moments (and so the
        weights) are computed; ``None`` means 1.  Mean and variance depend
        on units, skewness and kurtosis do not, so the weights do too:
        qsrsim fits in integer units (mm, mrad, ...: exact bins in ASP) and
        passes 1e-3, which gives the weights of SI units, the paper's.

    Attributes
    ----------
    classes_ : ndarray of shape (2,)
        The two labels; ``classes_[1]`` is the desired class C1.
    n_features_in_ : int
        Number of features seen in :meth:`fit`.
    feature_names_in_ : ndarray of shape (n_features_in_,)
        Feature names, when ``X`` had string column names.
    importances_ : ndarray of shape (n_features,)
        ``IMP_f``.
    weights_ : ndarray of shape (n_features,)
        ``W_f``, summing to 1.
    ranks_ : ndarray of shape (n_features,)
        ``R_f``, 1-based rank in decreasing weight (ties by feature index).
    n_bins_ : ndarray of shape (n_features,)
        ``NB_f``.
    limits_ : ndarray of shape (n_features, 2)
        The ranges that were divided into bins.
    bin_edges_ : list of ndarray
        For each feature the ``NB_f + 1`` increasing bin edges.
    bin_strengths_ : list of ndarray
        For each feature the ``NB_f`` bin strengths.
    class_counts_ : ndarray of shape (2,)
        ``#C0`` and ``#C1``.

    See Also
    --------
    qsrsim.learn.result_files.write_fitted_model : the model as ASP facts and JSON.

    Notes
    -----
    ``BinStrength = sum over the training values in the bin of
    S(Ci) * W_f * k(Ci)`` with ``S(Ci) = 0.9 + #Ci / (5 * #instances)``,
    ``k(C1) = 1`` and ``k(C0) = -#C1 / #C0``.  The cumulative strength of a
    state is ``sum_f BinStrength_f * NB_f / sum_f NB_f`` over the bins its
    values fall into; a state is predicted desired when it is positive.

    Examples
    --------
    >>> import numpy as np
    >>> from qsrsim.learn.nbins import NBinsClassifier
    >>> X = np.array([[0.0], [1.0], [2.0], [3.0]])
    >>> clf = NBinsClassifier(bin_mul=1.0, aug_bin=1).fit(X, [1, 1, 0, 0])
    >>> clf.predict([[0.5], [2.5]]).tolist()
    [1, 0]
    """

    def __init__(self, bin_mul=BIN_MUL, aug_bin=AUG_BIN, limits=None, moment_scale=None):
        self.bin_mul = bin_mul
        self.aug_bin = aug_bin
        self.limits = limits
        self.moment_scale = moment_scale

    # ------------------------------------------------------------------ fit
    def _check_params(self) -> None:
        if (isinstance(self.bin_mul, bool) or not isinstance(self.bin_mul, numbers.Real)
                or not math.isfinite(self.bin_mul) or self.bin_mul <= 0):
            raise ValueError(
                f"bin_mul must be a positive real number, got {self.bin_mul!r}")
        if (isinstance(self.aug_bin, bool) or not isinstance(self.aug_bin, numbers.Integral)
                or self.aug_bin < 1):
            raise ValueError(
                f"aug_bin must be a positive integer, got {self.aug_bin!r}")

    def _moment_scale(self, n: int) -> np.ndarray:
        if self.moment_scale is None:
            return np.ones(n)
        try:
            scale = np.broadcast_to(np.asarray(self.moment_scale, dtype=np.float64), (n,))
        except (TypeError, ValueError):
            raise ValueError(f"moment_scale must be a positive number or {n} positive "
                             f"numbers, got {self.moment_scale!r}") from None
        if not np.all(np.isfinite(scale)) or np.any(scale <= 0):
            raise ValueError(f"moment_scale must be positive and finite, got {self.moment_scale!r}")
        return scale

    def _check_limits(self, X: np.ndarray) -> np.ndarray:
        n = X.shape[1]
        if self.limits is None:
            lo, hi = X.min(axis=0), X.max(axis=0)
            flat = lo == hi
            return np.column_stack([np.where(flat, lo - 0.5, lo),
                                    np.where(flat, hi + 0.5, hi)])
        try:
            limits = np.asarray(self.limits, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError("limits must be numbers of shape (n_features, 2)") from None
        if limits.shape != (n, 2):
            raise ValueError(
                f"limits must have shape ({n}, 2) for {n} features, "
                f"got shape {limits.shape}")
        if not np.all(np.isfinite(limits)):
            raise ValueError("limits must be finite (no NaN or infinity)")
        bad = np.flatnonzero(limits[:, 0] >= limits[:, 1])
        if bad.size:
            f = int(bad[0])
            raise ValueError(
                f"limits of feature {f} must have lower < upper, "
                f"got [{limits[f, 0]!r}, {limits[f, 1]!r}]")
        return limits

    def fit(self, X, y):
        """Learn weights, bins and bin strengths from labelled instances.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Training instances (finite numbers).
        y : array-like of shape (n_samples,)
            Labels of exactly two classes; ``classes_[1]`` (the larger
            label in sorted order, 1 for 0/1 labels) is the desired class.

        Returns
        -------
        self : NBinsClassifier
            The fitted classifier.

        Raises
        ------
        ValueError
            On NaN/infinite values, labels of one class or more than two,
            bad ``limits`` or bad ``bin_mul``/``aug_bin``.
        """
        self._check_params()
        X, y = validate_data(self, X, y, dtype=np.float64, ensure_all_finite=True)
        check_classification_targets(y)
        y_type = type_of_target(y, input_name="y", raise_unknown=True)
        if y_type != "binary":
            raise ValueError(
                "Only binary classification is supported. The type of the target "
                f"is {y_type}.")
        classes, y_idx = np.unique(y, return_inverse=True)
        if classes.size != 2:
            raise ValueError(
                "N-Bins needs training instances of two classes (desired and "
                f"undesired), got only one class: {classes.tolist()!r}")
        limits = self._check_limits(X)

        is1 = y_idx == 1
        X0, X1 = X[~is1], X[is1]
        m, n0, n1 = X.shape[0], X0.shape[0], X1.shape[0]

        scale = self._moment_scale(X.shape[1])
        importances, weights = feature_weights(X0 * scale, X1 * scale)
        ranks = feature_ranks(weights)
        n_bins = number_of_bins(ranks, float(self.bin_mul), int(self.aug_bin))

        s0 = 0.9 + n0 / (5.0 * m)
        s1 = 0.9 + n1 / (5.0 * m)
        k0 = -n1 / n0
        # Per training value: S(Ci) * k(Ci); the weight W_f is per feature.
        contribution = np.where(is1, s1 * 1.0, s0 * k0)

        edges_list, strengths_list = [], []
        for f in range(X.shape[1]):
            edges = np.linspace(limits[f, 0], limits[f, 1], int(n_bins[f]) + 1)
            idx = _bin_index(X[:, f], edges)
            per_bin = np.bincount(idx, weights=contribution, minlength=int(n_bins[f]))
            edges_list.append(edges)
            strengths_list.append(weights[f] * per_bin)

        self.classes_ = classes
        self.class_counts_ = np.array([n0, n1], dtype=np.int64)
        self.importances_ = importances
        self.weights_ = weights
        self.ranks_ = ranks
        self.n_bins_ = n_bins
        self.limits_ = limits
        self.bin_edges_ = edges_list
        self.bin_strengths_ = strengths_list
        return self

    # -------------------------------------------------------------- predict
    def apply(self, X) -> np.ndarray:
        """0-based bin index of every value of ``X``.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)

        Returns
        -------
        ndarray of int of shape (n_samples, n_features)
        """
        check_is_fitted(self)
        X = validate_data(self, X, dtype=np.float64, reset=False)
        return np.column_stack([_bin_index(X[:, f], e)
                                for f, e in enumerate(self.bin_edges_)])

    def decision_function(self, X) -> np.ndarray:
        """CumulativeStrength of each instance (paper, Fig. 7, line 15).

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)

        Returns
        -------
        ndarray of shape (n_samples,)
            ``sum_f BinStrength_f * NB_f / sum_f NB_f``; positive means
            ``classes_[1]``.
        """
        check_is_fitted(self)
        X = validate_data(self, X, dtype=np.float64, reset=False)
        total = np.zeros(X.shape[0])
        for f, (edges, strengths) in enumerate(zip(self.bin_edges_, self.bin_strengths_)):
            total += strengths[_bin_index(X[:, f], edges)] * self.n_bins_[f]
        return total / self.n_bins_.sum()

    def predict(self, X) -> np.ndarray:
        """Predict ``classes_[1]`` where the cumulative strength is > 0.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)

        Returns
        -------
        ndarray of shape (n_samples,)
            Labels from ``classes_``.
        """
        check_is_fitted(self)
        return self.classes_[(self.decision_function(X) > 0).astype(np.int64)]

    def suggest(self) -> Suggestion:
        """The suggested state sVal with SValLim, and the worst state.

        Returns
        -------
        Suggestion
            Per feature the centre and limits of the bin of largest
            strength (sVal, SValLim) and of smallest strength (worst);
            ties go to the lowest bin index.
        """
        check_is_fitted(self)
        best = np.array([int(np.argmax(s)) for s in self.bin_strengths_])
        worst = np.array([int(np.argmin(s)) for s in self.bin_strengths_])

        def limits_of(chosen):
            return np.array([[e[k], e[k + 1]] for e, k in zip(self.bin_edges_, chosen)])

        best_lim, worst_lim = limits_of(best), limits_of(worst)
        return Suggestion(sval=best_lim.mean(axis=1), sval_limits=best_lim,
                          worst=worst_lim.mean(axis=1), worst_limits=worst_lim,
                          sval_bins=best, worst_bins=worst)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.classifier_tags.multi_class = False
        tags.input_tags.allow_nan = False
        tags.input_tags.sparse = False
        return tags
