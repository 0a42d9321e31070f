"""The paper's evaluation protocol (its Section VI and Fig. 10).

``evaluate_scene`` measures how well N-Bins and six other classifiers
predict the label of *unseen* release states after seeing a growing number
of labelled training instances, and checks the suggestion of step 3 in
simulation.  Everything lands in one folder (default
``runs/<scene>/evaluation/``):

``test.parquet``
    The pool the balanced test set is drawn from (a labelled dataset).
``train-seed<k>.parquet``
    One training dataset per seed ``k = 1 .. K``.
``test_set.csv``
    The balanced test set: pool instance, parameters (SI), label.
``accuracy.csv`` / ``accuracy.md`` / ``accuracy.png``
    Accuracy on the balanced test set per (method, size, seed); the table
    of means and standard deviations; the curves of the paper's Fig. 10.
``validation.md``
    sVal (Condition 1), Condition-2 states and Condition-3-only states
    released in simulation.

Protocol (decisions recorded in ``docs/decisions.md``):

* **Test set.**  ``--test`` instances, half desired and half undesired,
  sampled uniformly inside the same step-2 limits as the training data.
  Its random stream is seeded with :func:`derived_seed` (scene name and the
  salt :data:`TEST_SALT`); that seed has bit 63 set, so it is never equal to
  a training seed ``1 .. K`` (nor to any seed below 2**63).  The pool is
  simulated and labelled with :func:`qsrsim.sample.label.label_dataset` in growing
  rounds until both halves are full; after :data:`BUDGET_FACTOR` x
  ``--test`` samples (``--test-budget``) with one class still short the run
  stops with an :class:`InputError`.  The test set is the first ``test/2``
  desired and the first ``test/2`` undesired pool rows in instance order,
  skipping any row equal to a training row (none is expected; the count is
  reported).
* **Training sets.**  For each seed ``k`` one dataset of ``max(sizes)``
  labelled instances (extended when some simulations were unusable); the
  training set of size ``N`` is its first ``N`` labelled rows, so the sets
  of one seed are nested.
* **Model selection** uses the training set only: a grid search with
  stratified ``F``-fold cross-validation (shuffled, ``random_state`` = the
  seed).  ``F`` = 5, or the number of minority-class instances when that is
  2 .. 4; with fewer than 2 minority instances a method with a grid is
  *not evaluable* at that size (recorded with the reason, accuracy empty).
  CV scoring is balanced accuracy by default (the test set is balanced, so
  balanced accuracy is the training-side estimate of test accuracy);
  ``--cv-scoring accuracy`` selects by plain accuracy instead.  The refit
  model is returned to the parent process, which alone predicts the test
  set: no test row reaches a worker or a ``fit``.
* **N-Bins** is fitted as :func:`qsrsim.learn.results.fit_training` does: values
  and the dataset's limits in integer units (SI x 1000).  ``nbins`` uses the
  paper's ``bin_mul = 1.8, aug_bin = 4`` without CV (it only needs both
  classes); ``nbins_cv`` selects ``bin_mul`` and ``aug_bin`` by CV.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from qsrsim import PARAMETERS
from qsrsim.core.errors import InputError
from qsrsim.core.util import atomic_output, prepare_folder, write_text_atomic

DEFAULT_SIZES = (100, 250, 500, 1000, 2000, 3000)
DEFAULT_SEEDS = 3
DEFAULT_TEST = 1000
BUDGET_FACTOR = 50
"""Default budget of the test pool: this many times ``--test`` samples."""
TEST_SALT = "qsrsim-evaluate-test"
CONDITION2_SALT = "qsrsim-evaluate-condition2"
CONDITION3_SALT = "qsrsim-evaluate-condition3"
CV_FOLDS = 5
RANDOM_STATES = 200
"""Random states inside the limits sampled for the Condition-3 check."""
SCORINGS = ("balanced_accuracy", "accuracy")

CSV_COLUMNS = ("method", "size", "seed", "accuracy", "n_desired", "n_undesired",
               "best_params", "cv_folds", "cv_score", "fit_seconds", "note")


def derived_seed(scene_name: str, salt: str) -> int:
    """A 64-bit seed from the scene name and a salt, with bit 63 set.

    Training seeds are the small integers ``1 .. K``; a derived seed is at
    least 2**63, so the streams never share a seed.
    """
    digest = hashlib.sha256(f"{salt}\0{scene_name}".encode()).digest()
    return int.from_bytes(digest[:8], "big") | (1 << 63)


# ----------------------------------------------------------------------
# arguments

def parse_sizes(text: str) -> list[int]:
    """``"100,250,500"`` -> ``[100, 250, 500]``; raises InputError.

    Sizes must be positive integers without duplicates; they are sorted.
    """
    items = [t.strip() for t in str(text).split(",")]
    if not text or not str(text).strip() or all(not t for t in items):
        raise InputError("--sizes: empty; give training sizes like 100,250,500")
    sizes = []
    for t in items:
        if not t:
            raise InputError(f"--sizes {text!r}: an empty item between commas")
        try:
            v = int(t)
        except ValueError:
            raise InputError(f"--sizes {text!r}: {t!r} is not an integer") from None
        if v <= 0:
            raise InputError(f"--sizes {text!r}: {v} is not a positive number of instances")
        sizes.append(v)
    dup = sorted({v for v in sizes if sizes.count(v) > 1})
    if dup:
        raise InputError(f"--sizes {text!r}: {', '.join(map(str, dup))} given more than once")
    return sorted(sizes)


def check_arguments(sizes, seeds: int, test: int, jobs: int, budget: int | None,
                    scoring: str) -> int:
    """Validate the numbers of a run; returns the test-pool budget."""
    if not sizes:
        raise InputError("--sizes: empty; give training sizes like 100,250,500")
    if seeds < 1:
        raise InputError(f"--seeds {seeds}: must be at least 1")
    if test < 2 or test % 2:
        raise InputError(f"--test {test}: must be an even number >= 2 (half desired, "
                         "half undesired)")
    if jobs < 1:
        raise InputError(f"--jobs {jobs}: must be positive")
    if scoring not in SCORINGS:
        raise InputError(f"--cv-scoring {scoring!r}: expected one of {', '.join(SCORINGS)}")
    budget = BUDGET_FACTOR * test if budget is None else budget
    if budget < test:
        raise InputError(f"--test-budget {budget}: must be at least --test ({test})")
    from qsrsim.sample.label import MAX_INSTANCES
    for what, v in (("--sizes", max(sizes)), ("--test-budget", budget), ("--seeds", seeds)):
        if v > MAX_INSTANCES:
            raise InputError(f"{what} {v}: at most {MAX_INSTANCES}")
    return budget


# ----------------------------------------------------------------------
# methods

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
    from qsrsim.learn.results import nbins_model
    return nbins_model(limits_si)


def _scaled(estimator):
    from sklearn.pipeline import Pipeline
    from sklearn.preprocessing import StandardScaler
    return Pipeline([("scale", StandardScaler()), ("clf", estimator)])


def _tree(_):
    from sklearn.tree import DecisionTreeClassifier
    return DecisionTreeClassifier(random_state=0)


def _knn(_):
    from sklearn.neighbors import KNeighborsClassifier
    return _scaled(KNeighborsClassifier())


def _mlp(_):
    from sklearn.neural_network import MLPClassifier
    return _scaled(MLPClassifier(max_iter=500, random_state=0))


def _svm(_):
    from sklearn.svm import SVC
    return _scaled(SVC(kernel="rbf"))


def _gnb(_):
    from sklearn.naive_bayes import GaussianNB
    return GaussianNB()


def _forest(_):
    from sklearn.ensemble import RandomForestClassifier
    return RandomForestClassifier(n_estimators=100, random_state=0, n_jobs=1)


def default_methods() -> list[Method]:
    """N-Bins (paper defaults and CV-tuned) and the six scikit-learn learners."""
    from qsrsim.learn.results import UNIT_SCALE
    return [
        Method("nbins", "N-Bins", _nbins, {}, UNIT_SCALE),
        Method("nbins_cv", "N-Bins (CV)", _nbins,
               {"bin_mul": [1.0, 1.8, 3.0], "aug_bin": [2, 4, 8]}, UNIT_SCALE),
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
    from sklearn.base import clone
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.model_selection import GridSearchCV, StratifiedKFold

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


def _select_task(task):
    estimator, grid, X, y, seed, scoring = task
    return select_model(estimator, grid, X, y, seed, scoring)


# ----------------------------------------------------------------------
# data

@dataclass
class TestSet:
    X: np.ndarray
    y: np.ndarray
    instances: np.ndarray
    seed: int
    pool: int
    pool_desired: int
    pool_undesired: int
    excluded: int
    budget: int


def _rows(X: np.ndarray) -> set:
    return {tuple(r) for r in np.asarray(X, dtype=float).tolist()}


def _select_balanced(data, n: int, half: int, exclude: set):
    """First ``half`` of each class among pool rows with instance < n."""
    inside = data.instances < n
    keep = np.array([inside[i] and tuple(data.X[i].tolist()) not in exclude
                     for i in range(len(data.y))], dtype=bool)
    excluded = int(np.sum(inside & ~keep))
    picks = []
    for c in (1, 0):
        idx = np.flatnonzero(keep & (data.y == c))
        if len(idx) < half:
            return None, excluded
        picks.append(idx[:half])
    return np.sort(np.concatenate(picks)), excluded


def build_test_set(scene, d, test: int, budget: int, jobs: int, path: Path,
                   exclude: set = frozenset(), start: int | None = None,
                   progress=None, log=print) -> TestSet:
    """Sample, simulate and label the test pool until both halves are full."""
    from qsrsim.sample.dataset import load_training
    from qsrsim.sample.label import label_dataset

    seed = derived_seed(scene.name, TEST_SALT)
    half = test // 2
    n = min(budget, start or max(4 * test, 500))
    while True:
        label_dataset(scene, n, seed, jobs, path, progress=progress, description=d,
                      keep_extra=True)
        data = load_training(path)
        inside = data.instances < n
        c1 = int(np.sum(inside & (data.y == 1)))
        c0 = int(np.sum(inside & (data.y == 0)))
        chosen, excluded = _select_balanced(data, n, half, exclude)
        if chosen is not None:
            return TestSet(X=data.X[chosen], y=data.y[chosen],
                           instances=data.instances[chosen], seed=seed, pool=n,
                           pool_desired=c1, pool_undesired=c0, excluded=excluded,
                           budget=budget)
        if n >= budget:
            short = "undesired" if c0 < c1 else "desired"
            found = min(c0, c1)
            hint = (f"use a smaller --test (at most {2 * found} with this budget)"
                    if found >= 1 else
                    f"no {short} outcome occurs inside the limits, so no balanced test "
                    "set exists for this scene; widen its limits or change the scene")
            raise InputError(
                f"{scene.path}: a balanced test set of {test} needs {half} desired and "
                f"{half} undesired instances, but {n} samples (the budget, "
                f"--test-budget, default {BUDGET_FACTOR} x --test) gave {c1} desired and "
                f"{c0} undesired; {hint}")
        need = n
        for c in (c0, c1):
            if c < half:
                need = max(need, 2 * n if c == 0 else math.ceil(1.2 * n * half / c))
        n = min(budget, max(need, n + 100))
        log(f"    test pool: {c1} desired, {c0} undesired so far; sampling up to {n}")


def build_training(scene, d, size: int, seed: int, jobs: int, path: Path, progress=None):
    """A dataset with at least ``size`` labelled rows for ``seed``; its TrainingData."""
    from qsrsim.sample.dataset import load_training
    from qsrsim.sample.label import label_dataset

    n = size
    while True:
        label_dataset(scene, n, seed, jobs, path, progress=progress, description=d,
                      keep_extra=True)
        data = load_training(path)
        if len(data.y) >= size:
            order = np.argsort(data.instances, kind="stable")
            data.X, data.y, data.instances = (data.X[order], data.y[order],
                                              data.instances[order])
            return data
        if n >= 3 * size:
            raise InputError(f"{scene.path}: only {len(data.y)} of {n} simulations of seed "
                             f"{seed} were usable; cannot build {size} training instances")
        n += (size - len(data.y)) + 20


# ----------------------------------------------------------------------
# results

@dataclass
class Row:
    method: str
    size: int
    seed: int
    accuracy: float | None
    n_desired: int
    n_undesired: int
    best_params: dict
    cv_folds: int | None
    cv_score: float | None
    fit_seconds: float
    note: str


def _json_params(params: dict) -> str:
    def plain(v):
        if isinstance(v, tuple):
            return list(v)
        if isinstance(v, np.generic):
            return v.item()
        return v
    return json.dumps({k: plain(v) for k, v in sorted(params.items())}, sort_keys=True)


def test_set_csv(t: TestSet) -> str:
    """The balanced test set: pool instance, the twelve parameters (SI), label."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["instance", *PARAMETERS, "label"])
    for i, x, y in zip(t.instances, t.X, t.y):
        w.writerow([int(i), *(repr(float(v)) for v in x), int(y)])
    return buf.getvalue()


def accuracy_csv(rows: list[Row]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for r in rows:
        w.writerow([r.method, r.size, r.seed,
                    "" if r.accuracy is None else f"{r.accuracy:.6f}",
                    r.n_desired, r.n_undesired, _json_params(r.best_params),
                    "" if r.cv_folds is None else r.cv_folds,
                    "" if r.cv_score is None else f"{r.cv_score:.6f}",
                    f"{r.fit_seconds:.3f}", r.note])
    return buf.getvalue()


def summarise(rows: list[Row], methods: list[Method], sizes: list[int]) -> dict:
    """{(method key, size): (mean, std, runs evaluated, runs)}; std is the sample std."""
    out = {}
    for m in methods:
        for s in sizes:
            got = [r for r in rows if r.method == m.key and r.size == s]
            acc = np.array([r.accuracy for r in got if r.accuracy is not None], dtype=float)
            if len(acc):
                std = float(acc.std(ddof=1)) if len(acc) > 1 else 0.0
                out[(m.key, s)] = (float(acc.mean()), std, len(acc), len(got))
            else:
                out[(m.key, s)] = (None, None, 0, len(got))
    return out


def _best(summary, methods, size):
    means = [summary[(m.key, size)][0] for m in methods]
    valid = [v for v in means if v is not None]
    return max(valid) if valid else None


def accuracy_table_md(summary, methods, sizes) -> list[str]:
    head = "| method | " + " | ".join(f"N = {s}" for s in sizes) + " |"
    lines = [head, "|---|" + "---|" * len(sizes)]
    for m in methods:
        cells = []
        for s in sizes:
            mean, std, k, total = summary[(m.key, s)]
            if mean is None:
                cells.append("n/a")
                continue
            text = f"{100 * mean:.1f} ± {100 * std:.1f}"
            if k < total:
                text += f" ({k}/{total})"
            best = _best(summary, methods, s)
            cells.append(f"**{text}**" if best is not None and abs(mean - best) < 1e-12
                         else text)
        lines.append(f"| {m.label} (`{m.key}`) | " + " | ".join(cells) + " |")
    return lines


def summary_text(summary, methods, sizes) -> str:
    width = max(len(m.label) for m in methods) + 2
    lines = ["accuracy on the balanced test set, % (mean over seeds; * best per size)",
             " " * width + "".join(f"{s:>9}" for s in sizes)]
    for m in methods:
        cells = []
        for s in sizes:
            mean = summary[(m.key, s)][0]
            best = _best(summary, methods, s)
            if mean is None:
                cells.append(f"{'n/a':>9}")
            else:
                star = "*" if abs(mean - best) < 1e-12 else " "
                cells.append(f"{100 * mean:>8.1f}{star}")
        lines.append(f"{m.label:<{width}}" + "".join(cells))
    return "\n".join(lines)


def plot_accuracy(summary, methods, sizes, path: Path, title: str) -> None:
    """Accuracy against training size per method, mean with a +-1 std band."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5), dpi=110)
    cmap = plt.get_cmap("tab10")
    for i, m in enumerate(methods):
        pts = [(s, *summary[(m.key, s)][:2]) for s in sizes
               if summary[(m.key, s)][0] is not None]
        if not pts:
            continue
        xs, mean, std = (np.array(v, dtype=float) for v in zip(*pts))
        style = dict(lw=2.6, marker="o") if m.key == "nbins" else dict(lw=1.4, marker=".")
        ax.plot(xs, 100 * mean, color=cmap(i % 10), label=m.label, **style)
        ax.fill_between(xs, 100 * (mean - std), 100 * (mean + std), color=cmap(i % 10),
                        alpha=0.15, lw=0)
    ax.axhline(50, color="0.5", lw=0.8, ls="--")
    ax.set_xlabel("training instances")
    ax.set_ylabel("accuracy on the balanced test set (%)")
    ax.set_title(title)
    ax.set_ylim(30, 100)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8, ncol=2)
    fig.tight_layout()
    try:
        with atomic_output(path) as tmp:
            fig.savefig(tmp, format="png")
    finally:
        plt.close(fig)


# ----------------------------------------------------------------------
# validation of the suggestion in simulation

@dataclass
class SimulatedCheck:
    sval_label: int | None
    worst_label: int | None
    cond2_states: int
    cond2_desired: int
    cond2_unusable: int
    random_states: int
    random_desired: int
    cond3_only: int
    cond3_only_desired: int
    refused: int
    refused_desired: int
    cond1_or_2: int
    seeds: dict


def check_in_simulation(scene, d, result, limits_si: np.ndarray,
                        n_random: int = RANDOM_STATES) -> SimulatedCheck:
    """sVal, 100 Condition-2 states and Condition-3-only states released.

    ``result`` is an :class:`qsrsim.learn.results.NBinsResult`.  The random states
    are drawn uniformly inside the limits, rounded to the integer units of
    the ASP facts (the simulated state is the queried state), classified by
    :func:`qsrsim.allow.query.conditions_batch` (one grounding) and all
    simulated.
    """
    from qsrsim.allow.query import conditions_batch
    from qsrsim.sample.label import describe_rollouts
    from qsrsim.pipeline.run import simulate_states, validate

    s2 = derived_seed(scene.name, CONDITION2_SALT)
    s3 = derived_seed(scene.name, CONDITION3_SALT)
    v, _ = validate(scene, d, result, s2)
    u = result.unit_scale
    rng = np.random.default_rng(s3)
    lo, hi = limits_si[:, 0], limits_si[:, 1]
    states_int = np.rint((lo + rng.random((n_random, len(lo))) * (hi - lo)) * u).astype(int)
    conditions = conditions_batch(result, [dict(zip(result.parameters, map(int, row)))
                                           for row in states_int])
    rollouts = simulate_states(scene, states_int / u)
    labels = [lab for _, _, lab in describe_rollouts(scene, d, rollouts)]
    only3 = [lab for c, lab in zip(conditions, labels) if c == [3]]
    refused = [lab for c, lab in zip(conditions, labels) if not c]
    return SimulatedCheck(
        sval_label=v.sval_label, worst_label=v.worst_label,
        cond2_states=v.cond2_states, cond2_desired=v.cond2_desired,
        cond2_unusable=v.cond2_unusable,
        random_states=n_random, random_desired=sum(1 for x in labels if x == 1),
        cond3_only=len(only3), cond3_only_desired=sum(1 for x in only3 if x == 1),
        refused=len(refused), refused_desired=sum(1 for x in refused if x == 1),
        cond1_or_2=sum(1 for c in conditions if 1 in c or 2 in c),
        seeds={"condition2": s2, "random": s3})


def _pct(a: int, b: int) -> str:
    return f"{a}/{b} ({100 * a / b:.1f} %)" if b else f"{a}/{b}"


def validation_md(scene, check: SimulatedCheck, size: int) -> list[str]:
    text = {1: "**desired**", 0: "**undesired**", None: "unusable (simulation went wrong)"}
    return [
        f"N-Bins model (`bin_mul` 1.8, `aug_bin` 4) of the {size}-instance training set "
        "of seed 1; every state released in the updated model and labelled in ASP.", "",
        f"- Condition 1: sVal released: {text[check.sval_label]} "
        f"(the worst state: {text[check.worst_label]})",
        f"- Condition 2: {check.cond2_states} random states inside SValLim "
        f"(seed {check.seeds['condition2']}): "
        f"{_pct(check.cond2_desired, check.cond2_states)} desired, "
        f"{check.cond2_unusable} unusable (the paper: all desired)",
        f"- Condition 3 only: of {check.random_states} random states inside the limits "
        f"(seed {check.seeds['random']}, rounded to mm / mrad), {check.cond3_only} satisfy "
        f"Condition 3 but neither 1 nor 2; desired in simulation: "
        f"{_pct(check.cond3_only_desired, check.cond3_only)}",
        f"- for comparison: refused states (no condition) desired: "
        f"{_pct(check.refused_desired, check.refused)}; all random states desired: "
        f"{_pct(check.random_desired, check.random_states)}; "
        f"{check.cond1_or_2} random state(s) met Condition 1 or 2",
    ]


# ----------------------------------------------------------------------
# the run

@dataclass
class Evaluation:
    out: Path
    rows: list
    summary: dict
    methods: list
    sizes: list
    test: TestSet
    check: SimulatedCheck | None
    seconds: dict
    files: list


def _ordered_tasks(keys):
    """Largest training sets and slowest learners first (better load balance)."""
    cost = {"svm": 5, "mlp": 4, "forest": 3, "nbins_cv": 2, "knn": 1}
    return sorted(keys, key=lambda k: (-k[2] * (1 + cost.get(k[0], 0)), k))


def evaluate_scene(scene, sizes=DEFAULT_SIZES, seeds: int = DEFAULT_SEEDS,
                   test: int = DEFAULT_TEST, jobs: int = 1, out: Path | None = None,
                   budget: int | None = None, methods: list[Method] | None = None,
                   scoring: str = "balanced_accuracy", validate: bool = True,
                   progress=None, log=print) -> Evaluation:
    """Run the protocol on ``scene``; see the module docstring."""
    from qsrsim.describe.example import describe
    from qsrsim.learn.results import NBinsResult

    sizes = sorted(int(s) for s in sizes)
    budget = check_arguments(sizes, seeds, test, jobs, budget, scoring)
    methods = default_methods() if methods is None else list(methods)
    out = Path(out) if out is not None else Path("runs") / scene.name / "evaluation"
    prepare_folder(out)
    t0 = time.perf_counter()
    seconds = {}

    d = describe(scene)
    limits_si = d.limits.si

    # 1. the unseen balanced test pool (fails early when infeasible)
    pool_path = out / "test.parquet"
    first = build_test_set(scene, d, test, budget, jobs, pool_path, progress=progress, log=log)
    log(f"[1] test pool: {first.pool} samples (seed {first.seed}), {first.pool_desired} "
        f"desired, {first.pool_undesired} undesired")

    # 2. training datasets, one per seed
    biggest = sizes[-1]
    train = {}
    for k in range(1, seeds + 1):
        train[k] = build_training(scene, d, biggest, k, jobs, out / f"train-seed{k}.parquet",
                                  progress=progress)
        n1 = int(np.sum(train[k].y[:biggest] == 1))
        log(f"[2] seed {k}: {biggest} training instances, {n1} desired, "
            f"{biggest - n1} undesired")
    seen = set()
    for k, data in train.items():
        seen |= _rows(data.X[:biggest])
    testset = build_test_set(scene, d, test, budget, jobs, pool_path, exclude=seen,
                             start=first.pool, progress=progress, log=log)
    shared = len(_rows(testset.X) & seen)
    if shared:  # pragma: no cover - _select_balanced excludes them
        raise RuntimeError(f"{shared} test rows equal training rows")
    write_text_atomic(out / "test_set.csv", test_set_csv(testset))
    seconds["data"] = time.perf_counter() - t0

    # 3. model selection on training data only, in parallel
    t1 = time.perf_counter()
    keys, tasks = [], []
    for m in methods:
        for k in range(1, seeds + 1):
            for n in sizes:
                keys.append((m.key, k, n))
    keys = _ordered_tasks(keys)
    by_key = {m.key: m for m in methods}
    for key, k, n in keys:
        m, data = by_key[key], train[k]
        tasks.append((m.make(data.limits), m.grid, data.X[:n] * m.unit_scale,
                      data.y[:n].copy(), k, scoring))
    if jobs == 1:
        selections = (_select_task(t) for t in tasks)
    else:
        from joblib import Parallel, delayed
        selections = Parallel(n_jobs=jobs, return_as="generator")(
            delayed(_select_task)(t) for t in tasks)

    # 4. accuracy on the balanced test set, computed here (never in selection)
    found = {}
    for (key, k, n), sel in zip(keys, selections):
        m = by_key[key]
        y = train[k].y[:n]
        acc = None
        if sel.estimator is not None:
            pred = np.asarray(sel.estimator.predict(testset.X * m.unit_scale))
            acc = float(np.mean(pred == testset.y))
        found[(key, k, n)] = Row(key, n, k, acc, int(np.sum(y == 1)), int(np.sum(y == 0)),
                                 sel.params, sel.folds, sel.cv_score, sel.seconds, sel.note)
    rows = [found[(m.key, k, n)] for m in methods for n in sizes
            for k in range(1, seeds + 1)]
    seconds["models"] = time.perf_counter() - t1
    summary = summarise(rows, methods, sizes)

    # 5. the suggestion of the largest training set of seed 1, in simulation
    check = None
    if validate:
        t2 = time.perf_counter()
        data = train[1]
        model = _nbins(data.limits).fit(data.X[:biggest] * 1000, data.y[:biggest])
        result = NBinsResult.from_model(model, PARAMETERS, scene.action,
                                        scene.object1.name, scene.object2.name)
        check = check_in_simulation(scene, d, result, limits_si)
        seconds["validation"] = time.perf_counter() - t2
    seconds["total"] = time.perf_counter() - t0

    files = ["test_set.csv", "accuracy.csv", "accuracy.md", "accuracy.png"]
    write_text_atomic(out / "accuracy.csv", accuracy_csv(rows))
    plot_accuracy(summary, methods, sizes, out / "accuracy.png",
                  f"{scene.name}: balanced test set of {test} (mean ± std over "
                  f"{seeds} seed{'s' if seeds > 1 else ''})")
    if check is not None:
        write_text_atomic(out / "validation.md",
                          "\n".join([f"# qsrsim evaluate: {scene.name}, validation in "
                                     "simulation", ""] + validation_md(scene, check, biggest))
                          + "\n")
        files.append("validation.md")
    ev = Evaluation(out, rows, summary, methods, sizes, testset, check, seconds, files)
    write_text_atomic(out / "accuracy.md", report_md(scene, ev, train, scoring, test, seeds))
    return ev


def report_md(scene, ev: Evaluation, train: dict, scoring: str, test: int, seeds: int) -> str:
    t = ev.test
    biggest = ev.sizes[-1]
    L = [f"# qsrsim evaluate: {scene.name}", "",
         f"Accuracy of predicting the label of unseen releases of {scene.object1.name} over "
         f"{scene.object2.name} (the protocol of the paper's Fig. 10). Scene `{scene.path}`.",
         "", "## Data", "",
         f"- Test set: **{len(t.y)} instances, {int(np.sum(t.y == 1))} desired and "
         f"{int(np.sum(t.y == 0))} undesired**, the first of each class in a pool of "
         f"{t.pool} samples inside the step-2 limits ({t.pool_desired} desired, "
         f"{t.pool_undesired} undesired; `test.parquet`), seed {t.seed} (derived from the "
         f"scene name and the salt `{TEST_SALT}`; every training seed is 1..{seeds}). "
         f"Pool rows equal to a training row skipped: {t.excluded}; test rows equal to a "
         "training row: 0.",
         f"- Training: per seed k = 1..{seeds} one dataset (`train-seed<k>.parquet`); the "
         f"training set of size N is its first N labelled instances:"]
    for k, data in train.items():
        y = data.y[:biggest]
        L.append(f"  - seed {k}: of {biggest}, {int(np.sum(y == 1))} desired and "
                 f"{int(np.sum(y == 0))} undesired")
    L += ["", "## Methods", "",
          f"Each method's parameters are chosen by a grid search with stratified "
          f"{CV_FOLDS}-fold cross-validation (shuffled, seed k; scoring `{scoring}`) on "
          "its training set only, then refitted on the whole training set. Fewer than "
          f"{CV_FOLDS} minority instances: as many folds as there are (at least 2), else "
          "not evaluable. StandardScaler precedes k-NN, the MLP and the SVM.", ""]
    L += ["| key | method | grid |", "|---|---|---|"]
    for m in ev.methods:
        grid = ", ".join(f"`{k}` in {list(v)}" for k, v in m.grid.items()) or \
            "none: the paper's bin_mul 1.8, aug_bin 4"
        L.append(f"| `{m.key}` | {m.label} | {grid} |")
    L += ["", "## Accuracy on the balanced test set (%)", "",
          f"Mean ± sample standard deviation over {seeds} seed(s); best mean per size in "
          "bold; (k/K) when only k of K runs were evaluable.", ""]
    L += accuracy_table_md(ev.summary, ev.methods, ev.sizes)
    notes = sorted({f"`{r.method}` N = {r.size} seed {r.seed}: {r.note}"
                    for r in ev.rows if r.note})
    if notes:
        L += ["", "Notes:", ""] + [f"- {n}" for n in notes]
    L += ["", "![accuracy against training size](accuracy.png)", "",
          "Per run (method, size, seed): [accuracy.csv](accuracy.csv) with the chosen "
          "parameters."]
    if ev.check is not None:
        L += ["", "## Validation in simulation", ""] + validation_md(scene, ev.check, biggest)
        L += ["", "Also in [validation.md](validation.md)."]
    s = ev.seconds
    L += ["", f"Times: data {s.get('data', 0):.1f} s, model selection "
              f"{s.get('models', 0):.1f} s, validation {s.get('validation', 0):.1f} s, "
              f"total {s.get('total', 0):.1f} s."]
    return "\n".join(L) + "\n"
