"""N-Bins (paper Figs. 5-7): a hand-worked example, sklearn conformance, errors."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from sklearn.model_selection import GridSearchCV, cross_val_score
from sklearn.utils.estimator_checks import check_estimator

from qsrsim.learn.nbins import NBinsClassifier, class_moments

# ---------------------------------------------------------------------------
# Hand-worked example: 2 features, 8 instances, 5 desired (C1) and 3 undesired.
#
#   feature 0: C1 = 1, 2, 3, 4, 5        C0 = 7, 8, 9      limits [0, 10]
#   feature 1: C1 = 2, 2, 2, 2, 2        C0 = 1, 2, 6      limits [0, 6]
# ---------------------------------------------------------------------------
X_HAND = np.array([[1, 2], [2, 2], [3, 2], [4, 2], [5, 2],
                   [7, 1], [8, 2], [9, 6]], dtype=float)
Y_HAND = np.array([1, 1, 1, 1, 1, 0, 0, 0])
LIMITS_HAND = [[0.0, 10.0], [0.0, 6.0]]


def hand_numbers():
    """The example worked through by hand (moments with population formulas)."""
    # feature 0, C1: mean 3, deviations -2..2: m2 = 10/5 = 2, m3 = 0,
    # m4 = 34/5, kurtosis = (34/5)/2**2 - 3 = -1.3.
    # feature 0, C0: mean 8, deviations -1, 0, 1: m2 = 2/3, m3 = 0,
    # m4 = 2/3, kurtosis = (2/3)/(2/3)**2 - 3 = -1.5.
    imp0 = abs(3 - 8) + abs(2 - 2 / 3) + abs(0 - 0) + abs(-1.3 - (-1.5))
    # feature 1, C1: constant 2: mean 2, variance 0, skew and kurtosis count 0.
    # feature 1, C0: mean 3, deviations -2, -1, 3: m2 = 14/3, m3 = 18/3 = 6,
    # m4 = 98/3; skew = 6 / (14/3)**1.5, kurtosis = (98/3)/(14/3)**2 - 3 = -1.5.
    skew1 = 6 / (14 / 3) ** 1.5
    imp1 = abs(2 - 3) + abs(0 - 14 / 3) + abs(0 - skew1) + abs(0 - (-1.5))
    w0, w1 = imp0 / (imp0 + imp1), imp1 / (imp0 + imp1)
    # imp1 (7.76) > imp0 (6.53): feature 1 ranks first.
    # bin_mul = 1, aug_bin = 1, n - 1 = 2 features:
    # NB = floor(1 * 2 / 1) + 1 = 3 for feature 1, floor(1 * 2 / 2) + 1 = 2 for 0.
    s1 = 0.9 + 5 / (5 * 8)      # 1.025
    s0 = 0.9 + 3 / (5 * 8)      # 0.975
    k0 = -5 / 3
    # feature 0 bins [0,5) [5,10]: 1,2,3,4 (C1) | 5 (C1), 7, 8, 9 (C0)
    f0 = [4 * s1 * w0, (s1 + 3 * s0 * k0) * w0]
    # feature 1 bins [0,2) [2,4) [4,6]: 1 (C0) | 2 x5 (C1), 2 (C0) | 6 (C0)
    f1 = [s0 * k0 * w1, (5 * s1 + s0 * k0) * w1, s0 * k0 * w1]
    return dict(imp=[imp0, imp1], w=[w0, w1], f0=f0, f1=f1)


@pytest.fixture
def hand():
    clf = NBinsClassifier(bin_mul=1.0, aug_bin=1, limits=LIMITS_HAND).fit(X_HAND, Y_HAND)
    return clf, hand_numbers()


def test_hand_moments_match_scipy_definitions():
    from scipy import stats
    c0 = X_HAND[Y_HAND == 0]
    mom = class_moments(c0)
    assert mom[0] == pytest.approx(c0.mean(axis=0))
    assert mom[1] == pytest.approx(c0.var(axis=0))
    assert mom[2] == pytest.approx(stats.skew(c0, axis=0))
    assert mom[3] == pytest.approx(stats.kurtosis(c0, axis=0))
    # zero variance: undefined moments count 0 (scipy would give NaN)
    assert class_moments(np.array([[2.0], [2.0], [2.0]]))[:, 0].tolist() == [2, 0, 0, 0]


def test_hand_weights_ranks_bins(hand):
    clf, h = hand
    assert clf.classes_.tolist() == [0, 1]
    assert clf.importances_ == pytest.approx(h["imp"])
    assert clf.weights_ == pytest.approx(h["w"])
    assert clf.weights_.sum() == pytest.approx(1.0)
    assert clf.ranks_.tolist() == [2, 1]
    assert clf.n_bins_.tolist() == [2, 3]
    assert clf.bin_edges_[0] == pytest.approx([0, 5, 10])
    assert clf.bin_edges_[1] == pytest.approx([0, 2, 4, 6])


def test_hand_strengths(hand):
    clf, h = hand
    assert clf.bin_strengths_[0] == pytest.approx(h["f0"])
    assert clf.bin_strengths_[1] == pytest.approx(h["f1"])
    # Numerically: W0 * 4.1 and W0 * (1.025 - 4.875)
    assert h["f0"] == pytest.approx([4.1 * h["w"][0], -3.85 * h["w"][0]])
    assert h["f1"] == pytest.approx([-1.625 * h["w"][1], 3.5 * h["w"][1], -1.625 * h["w"][1]])


def test_hand_suggestion(hand):
    clf, _ = hand
    sug = clf.suggest()
    assert sug.sval == pytest.approx([2.5, 3.0])
    assert sug.sval_limits == pytest.approx(np.array([[0, 5], [2, 4]]))
    # feature 1: bins 0 and 2 tie at the minimum; the lowest index wins.
    assert sug.worst == pytest.approx([7.5, 1.0])
    assert sug.worst_limits == pytest.approx(np.array([[5, 10], [0, 2]]))
    with pytest.raises(dataclasses.FrozenInstanceError):
        sug.sval = None  # frozen


def test_hand_prediction(hand):
    clf, h = hand
    w0, w1 = h["w"]
    # (4.9, 10): feature 0 in bin 0; 10 is above the range -> last bin of feature 1.
    cs = (4.1 * w0 * 2 + (-1.625 * w1) * 3) / (2 + 3)
    # (5, 0): 5 is the inner edge -> bin 1 of feature 0; 0 -> bin 0 of feature 1.
    cs_neg = (-3.85 * w0 * 2 + (-1.625 * w1) * 3) / 5
    # (-3, 3): below the range -> bin 0 of feature 0; bin 1 of feature 1.
    cs_pos = (4.1 * w0 * 2 + 3.5 * w1 * 3) / 5
    got = clf.decision_function([[4.9, 10], [5, 0], [-3, 3]])
    assert got == pytest.approx([cs, cs_neg, cs_pos])
    assert cs > 0 > cs_neg
    assert clf.predict([[4.9, 10], [5, 0], [-3, 3]]).tolist() == [1, 0, 1]


def test_string_labels_second_class_is_desired():
    y = np.where(Y_HAND == 1, "safe", "fault")      # sorted: fault, safe
    clf = NBinsClassifier(bin_mul=1.0, aug_bin=1, limits=LIMITS_HAND).fit(X_HAND, y)
    ref = NBinsClassifier(bin_mul=1.0, aug_bin=1, limits=LIMITS_HAND).fit(X_HAND, Y_HAND)
    assert clf.classes_.tolist() == ["fault", "safe"]
    assert clf.predict([[4.9, 10], [5, 0]]).tolist() == ["safe", "fault"]
    assert clf.decision_function(X_HAND) == pytest.approx(ref.decision_function(X_HAND))


def test_limits_default_to_training_range():
    clf = NBinsClassifier(bin_mul=1.0, aug_bin=1).fit(X_HAND, Y_HAND)
    assert clf.limits_.tolist() == [[1, 9], [1, 6]]
    assert clf.bin_edges_[0] == pytest.approx([1, 5, 9])
    # a constant feature without limits gets [v - 0.5, v + 0.5]
    X = np.column_stack([X_HAND[:, 0], np.full(8, 3.0)])
    clf = NBinsClassifier(bin_mul=1.0, aug_bin=1).fit(X, Y_HAND)
    assert clf.limits_[1].tolist() == [2.5, 3.5]


def test_out_of_range_values_go_to_edge_bins(hand):
    clf, _ = hand
    bins = clf.apply([[-100, -1], [1e9, 1e9], [10, 6], [0, 0]])
    assert bins.tolist() == [[0, 0], [1, 2], [1, 2], [0, 0]]
    # training values outside the given limits also count in the edge bins
    narrow = NBinsClassifier(bin_mul=1.0, aug_bin=1, limits=[[2, 8], [0, 6]])
    narrow.fit(X_HAND, Y_HAND)
    w0 = narrow.weights_[0]
    s1, s0, k0 = 1.025, 0.975, -5 / 3
    # bins [2,5) [5,8]: 1,2,3,4 -> bin 0; 5, 7, 8, 9 -> bin 1
    assert narrow.bin_strengths_[0] == pytest.approx([4 * s1 * w0, (s1 + 3 * s0 * k0) * w0])


def test_all_zero_importance_gives_uniform_weights():
    X = np.array([[1.0, 5.0], [2.0, 6.0], [1.0, 5.0], [2.0, 6.0]])
    y = [0, 0, 1, 1]
    clf = NBinsClassifier().fit(X, y)
    assert clf.importances_.tolist() == [0, 0]
    assert clf.weights_.tolist() == [0.5, 0.5]
    assert clf.ranks_.tolist() == [1, 2]          # tie broken by feature index
    # 1.8 * 2 / 1 -> 3 + 4 = 7 and 1.8 * 2 / 2 -> 1 + 4 = 5
    assert clf.n_bins_.tolist() == [7, 5]


def test_paper_defaults_give_5_to_25_bins():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(200, 12)) * np.arange(1, 13)
    y = (X[:, 0] > 0).astype(int)
    clf = NBinsClassifier().fit(X, y)
    assert sorted(clf.n_bins_.tolist()) == sorted(
        math.floor(1.8 * 12 / r) + 4 for r in range(1, 13))
    assert clf.n_bins_.max() == 25 and clf.n_bins_.min() == 5
    assert [len(e) for e in clf.bin_edges_] == [b + 1 for b in clf.n_bins_]


# ------------------------------------------------------------------ errors
def test_single_class_is_a_clear_error():
    with pytest.raises(ValueError, match="one class"):
        NBinsClassifier().fit(X_HAND, np.ones(8))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nan_and_inf_rejected(bad):
    X = X_HAND.copy()
    X[3, 1] = bad
    with pytest.raises(ValueError, match="NaN|infinity"):
        NBinsClassifier().fit(X, Y_HAND)
    clf = NBinsClassifier().fit(X_HAND, Y_HAND)
    with pytest.raises(ValueError, match="NaN|infinity"):
        clf.predict(X)


def test_wrong_feature_count_rejected(hand):
    clf, _ = hand
    with pytest.raises(ValueError, match="features"):
        clf.predict([[1.0, 2.0, 3.0]])


@pytest.mark.parametrize("limits, pattern", [
    ([[0, 10]], "shape"),
    ([[0, 10], [0, 6], [0, 1]], "shape"),
    ([[0, 10], [6, 6]], "lower < upper"),
    ([[0, 10], [7, 6]], "lower < upper"),
    ([[0, np.inf], [0, 6]], "finite"),
])
def test_bad_limits_rejected(limits, pattern):
    with pytest.raises(ValueError, match=pattern):
        NBinsClassifier(limits=limits).fit(X_HAND, Y_HAND)


@pytest.mark.parametrize("params", [dict(bin_mul=0), dict(bin_mul=-1.0),
                                    dict(aug_bin=0), dict(aug_bin=2.5)])
def test_bad_hyperparameters_rejected(params):
    with pytest.raises(ValueError, match="bin_mul|aug_bin"):
        NBinsClassifier(**params).fit(X_HAND, Y_HAND)


def test_multiclass_rejected():
    with pytest.raises(ValueError, match="Only binary"):
        NBinsClassifier().fit(X_HAND, [0, 1, 2, 0, 1, 2, 0, 1])


def test_unfitted_raises():
    from sklearn.exceptions import NotFittedError
    for method in ("predict", "decision_function", "apply"):
        with pytest.raises(NotFittedError):
            getattr(NBinsClassifier(), method)(X_HAND)
    with pytest.raises(NotFittedError):
        NBinsClassifier().suggest()


# ------------------------------------------------------- sklearn conformance
EXPECTED_FAILED_CHECKS: dict[str, str] = {
    # None: every check of scikit-learn 1.9 that applies to a binary-only,
    # dense, NaN-free classifier passes.  (Multiclass checks are not run
    # because of the tag multi_class=False; check_classifier_data_not_an_array
    # and check_array_api_input skip themselves without pandas / array API.)
}


def test_check_estimator():
    results = check_estimator(NBinsClassifier(),
                              expected_failed_checks=EXPECTED_FAILED_CHECKS,
                              on_skip=None)
    statuses = {r["check_name"]: r["status"] for r in results}
    assert "failed" not in statuses.values()
    assert sum(s == "passed" for s in statuses.values()) > 40


def _easy_data(n=300, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, size=(n, 4))
    y = ((np.abs(X[:, 0]) < 0.6) & (X[:, 1] > -0.5)).astype(int)
    return X, y


def test_cross_val_score():
    X, y = _easy_data()
    scores = cross_val_score(NBinsClassifier(limits=[[-1, 1]] * 4), X, y, cv=5)
    assert scores.shape == (5,)
    assert scores.mean() > 0.7


def test_grid_search_over_bin_mul_and_aug_bin():
    X, y = _easy_data()
    grid = GridSearchCV(NBinsClassifier(), {"bin_mul": [0.5, 1.8, 3.0], "aug_bin": [1, 4]},
                        cv=3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        grid.fit(X, y)
    assert set(grid.best_params_) == {"bin_mul", "aug_bin"}
    assert len(grid.cv_results_["mean_test_score"]) == 6
    assert grid.score(X, y) > 0.7


@settings(max_examples=60, deadline=None)
@given(X=arrays(np.float64, (12, 3),
                elements=st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)),
       T=arrays(np.float64, (20, 3),
                elements=st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False)),
       split=st.integers(1, 11))
def test_predict_is_sign_of_decision_function(X, T, split):
    y = np.array([1] * split + [0] * (12 - split))
    clf = NBinsClassifier().fit(X, y)
    d = clf.decision_function(T)
    assert np.all(np.isfinite(d))
    assert clf.predict(T).tolist() == np.where(d > 0, 1, 0).tolist()


def test_moment_scale_gives_the_weights_of_other_units():
    rng = np.random.default_rng(3)
    X = rng.uniform(-1, 1, size=(400, 4))
    y = (X[:, 0] + 0.3 * rng.normal(size=400) > 0).astype(int)
    si = NBinsClassifier(limits=[[-1, 1]] * 4).fit(X, y)
    mm = NBinsClassifier(limits=[[-1000, 1000]] * 4, moment_scale=1e-3).fit(X * 1000, y)
    raw = NBinsClassifier(limits=[[-1000, 1000]] * 4).fit(X * 1000, y)
    assert np.allclose(mm.weights_, si.weights_)
    assert np.array_equal(mm.n_bins_, si.n_bins_)
    assert np.array_equal(mm.predict(X * 1000), si.predict(X))
    # without it, means and variances in mm outweigh skewness and kurtosis
    assert not np.allclose(raw.weights_, si.weights_)
    with pytest.raises(ValueError, match="moment_scale"):
        NBinsClassifier(moment_scale=-1).fit(X, y)
    with pytest.raises(ValueError, match="moment_scale"):
        NBinsClassifier(moment_scale=[1, 2]).fit(X, y)
