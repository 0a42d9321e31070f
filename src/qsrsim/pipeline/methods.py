"""The classifiers of the evaluation and their model selection.

:func:`default_methods` is the registry of the comparison (N-Bins with the
paper's settings and tuned by CV, and six scikit-learn learners);
:func:`select_model` chooses a method's parameters by cross-validation on
a training set only and refits it.  No test data ever reaches this module.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from sklearn.base import clone
from sklearn.ensemble import RandomForestClassifier
from sklearn.exceptions import ConvergenceWarning
from sklearn.model_selection import GridSearchCV, StratifiedKFold
from sklearn.naive_bayes import GaussianNB
from sklearn.neighbors import KNeighborsClassifier
from sklearn.neural_network import MLPClassifier
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from sklearn.tree import DecisionTreeClassifier

from qsrsim.core.errors import InputError
from qsrsim.core.params import AUG_BIN, BIN_MUL, UNIT_SCALE
from qsrsim.learn.result_format import nbins_model

CV_FOLDS = 5
SCORINGS = ("balanced_accuracy", "accuracy")


@dataclass(frozen=True)
class Method:
    """A classifier of the comparison.

    make : limits (12, 2) SI -> an unfitted estimator
    grid : the parameter grid of its CV search; empty = no search (fit as is)
    unit_scale : X is multiplied by this before fit and predict
    """

    key: str
    label: str
    make: Callable
    grid: dict = field(default_factory=dict)
    unit_scale: float = 1.0


def _nbins(limits_si):
    return nbins_model(limits_si)


def _scaled(estimator):
    return Pipeline([("scale", StandardScaler()), ("clf", estimator)])


def _tree(_):
    return DecisionTreeClassifier(random_state=0)


def _knn(_):
    return _scaled(KNeighborsClassifier())


def _mlp(_):
    return _scaled(MLPClassifier(max_iter=500, random_state=0))


def _svm(_):
    return _scaled(SVC(kernel="rbf"))


def _gnb(_):
    return GaussianNB()


def _forest(_):
    return RandomForestClassifier(n_estimators=100, random_state=0, n_jobs=1)


def default_methods() -> list[Method]:
    """N-Bins (paper defaults and CV-tuned) and the six scikit-learn learners."""
    return [
        Method("nbins", "N-Bins", _nbins, {}, UNIT_SCALE),
        Method("nbins_cv", "N-Bins (CV)", _nbins,
               {"bin_mul": [1.0, BIN_MUL, 3.0], "aug_bin": [2, AUG_BIN, 8]}, UNIT_SCALE),
        Method("tree", "Decision tree", _tree,
               {"max_depth": [3, 6, None], "min_samples_leaf": [1, 5, 20]}),
        Method("knn", "k-NN", _knn,
               {"clf__n_neighbors": [1, 5, 15], "clf__weights": ["uniform", "distance"]}),
        Method("mlp", "ANN (MLP)", _mlp,
               {"clf__hidden_layer_sizes": [(16,), (64,)], "clf__alpha": [1e-4, 1e-2]}),
        Method("svm", "SVM (RBF)", _svm,
               {"clf__C": [1.0, 10.0, 100.0], "clf__gamma": ["scale", 0.02]}),
        Method("gnb", "Naive Bayes", _gnb, {"var_smoothing": [1e-9, 1e-6, 1e-3]}),
        Method("forest", "Random forest", _forest,
               {"max_depth": [None, 8], "max_features": ["sqrt", 0.5]}),
    ]


def pick_methods(methods: list[Method], keys: str | None) -> list[Method]:
    """The methods named in ``keys`` (comma separated), in table order."""
    if keys is None:
        return list(methods)
    wanted = [k.strip() for k in keys.split(",") if k.strip()]
    known = {m.key for m in methods}
    bad = [k for k in wanted if k not in known]
    if bad or not wanted:
        raise InputError(f"--methods {keys!r}: unknown {', '.join(bad) or '(none given)'}; "
                         f"choose from {', '.join(m.key for m in methods)}")
    return [m for m in methods if m.key in wanted]


def cv_folds(y: np.ndarray, wanted: int = CV_FOLDS) -> tuple[int | None, str]:
    """Folds for a stratified CV of labels ``y``, or None and why not."""
    counts = np.bincount(np.asarray(y, dtype=int), minlength=2)
    minority = int(counts.min())
    if minority >= wanted:
        return wanted, ""
    if minority >= 2:
        return minority, f"{minority}-fold CV (minority class has {minority})"
    return None, (f"not evaluable: the minority class has {minority} instance(s), "
                  "too few for a 2-fold CV")


@dataclass
class Selection:
    """What model selection on one training set returned (no test data)."""

    estimator: object | None
    params: dict
    folds: int | None
    cv_score: float | None
    seconds: float
    note: str = ""


def select_model(estimator, grid: dict, X: np.ndarray, y: np.ndarray, seed: int,
                 scoring: str = "balanced_accuracy") -> Selection:
    """Choose ``estimator``'s parameters by CV on (X, y) and refit on all of it.

    Sees the training set only.  With an empty grid the estimator is fitted
    as it is (it needs both classes).
    """
    t0 = time.perf_counter()
    counts = np.bincount(np.asarray(y, dtype=int), minlength=2)
    if counts.min() == 0:
        return Selection(None, {}, None, None, 0.0,
                         "not evaluable: the training set holds one class only")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        warnings.simplefilter("ignore", UserWarning)
        try:
            if not grid:
                model = clone(estimator).fit(X, y)
                return Selection(model, {}, None, None, time.perf_counter() - t0)
            folds, note = cv_folds(y)
            if folds is None:
                return Selection(None, {}, None, None, 0.0, note)
            cv = StratifiedKFold(n_splits=folds, shuffle=True, random_state=seed)
            search = GridSearchCV(clone(estimator), grid, cv=cv, scoring=scoring,
                                  n_jobs=1, refit=True, error_score=np.nan)
            search.fit(X, y)
        except ValueError as exc:
            return Selection(None, {}, None, None, time.perf_counter() - t0,
                             f"not evaluable: {exc}")
    score = float(search.best_score_)
    return Selection(search.best_estimator_, dict(search.best_params_), folds,
                     None if math.isnan(score) else score, time.perf_counter() - t0, note)


def select_task(task):
    """:func:`select_model` on one ``(estimator, grid, X, y, seed, scoring)``
    (the unit of work of the parallel model selection)."""
    estimator, grid, X, y, seed, scoring = task
    return select_model(estimator, grid, X, y, seed, scoring)

