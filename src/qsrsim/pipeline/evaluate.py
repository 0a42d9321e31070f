"""The paper's evaluation protocol (its Section VI and Fig. 10).

``evaluate_scene`` measures how well N-Bins and six other classifiers
predict the label of *unseen* release states after seeing a growing number
of labelled training instances, and checks the suggestion of step 3 in
simulation.  Everything lands in one folder (default
``runs/<scene>/evaluation/``), written by :mod:`qsrsim.present.evaluation_report`:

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

The module is split by concern: :mod:`qsrsim.pipeline.methods` (the
method registry and model selection), :mod:`qsrsim.pipeline.evaluation_data` (the
test and training data), :mod:`qsrsim.pipeline.validation` (the checks in
simulation); this module runs the protocol and returns an
:class:`Evaluation`.

* **Test set.**  ``--test`` instances, half desired and half undesired,
  sampled uniformly inside the same step-2 limits as the training data.
  Its random stream is seeded with :func:`qsrsim.pipeline.seeds.derived_seed`
  (scene name and the salt :data:`qsrsim.pipeline.evaluation_data.TEST_SALT`); that
  seed has bit 63 set, so it is never equal to a training seed ``1 .. K``
  (nor to any seed below 2**63).  The pool is
  simulated and labelled with :func:`qsrsim.sample.sampling.label_dataset` in growing
  rounds until both halves are full; after :data:`qsrsim.pipeline.evaluation_data.BUDGET_FACTOR` x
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

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from qsrsim.core.errors import InputError
from qsrsim.core.executor import LocalExecutor
from qsrsim.core.params import PARAMETERS, UNIT_SCALE
from qsrsim.core.util import prepare_folder
from qsrsim.describe.example import describe
from qsrsim.learn.result_format import NBinsResult, nbins_model
from qsrsim.pipeline.evaluation_data import (
    BUDGET_FACTOR,
    TEST_SALT,
    TestSet,
    build_test_set,
    build_training,
    row_set,
)
from qsrsim.pipeline.methods import CV_FOLDS, SCORINGS, Method, default_methods, select_task
from qsrsim.pipeline.validation import SimulatedCheck, check_in_simulation
from qsrsim.present.evaluation_report import write_evaluation, write_test_set
from qsrsim.sample.dataset_run import MAX_INSTANCES
from qsrsim.sample.limits import compute_limits

DEFAULT_SIZES = (100, 250, 500, 1000, 2000, 3000)
DEFAULT_SEEDS = 3
DEFAULT_TEST = 1000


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
    for what, v in (("--sizes", max(sizes)), ("--test-budget", budget), ("--seeds", seeds)):
        if v > MAX_INSTANCES:
            raise InputError(f"{what} {v}: at most {MAX_INSTANCES}")
    return budget


@dataclass
class Row:
    """The result of one (method, size, seed): test accuracy and what CV chose."""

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


@dataclass
class Evaluation:
    """What :func:`evaluate_scene` found (and wrote to ``out``)."""

    out: Path
    rows: list
    summary: dict
    methods: list
    sizes: list
    test: TestSet
    check: SimulatedCheck | None
    seconds: dict
    files: list
    scene: object = None
    scoring: str = "balanced_accuracy"
    seeds: int = 0
    train_counts: dict = field(default_factory=dict)
    """{seed: (desired, undesired)} of the largest training set."""
    test_salt: str = TEST_SALT
    """The salt the test set's seed is derived with (with the scene name)."""
    cv_folds: int = CV_FOLDS
    """Folds of the model selection's cross-validation (fewer when a class is small)."""


def _ordered_tasks(keys):
    """Largest training sets and slowest learners first (better load balance)."""
    cost = {"svm": 5, "mlp": 4, "forest": 3, "nbins_cv": 2, "knn": 1}
    return sorted(keys, key=lambda k: (-k[2] * (1 + cost.get(k[0], 0)), k))


def evaluate_scene(scene, sizes=DEFAULT_SIZES, seeds: int = DEFAULT_SEEDS,
                   test: int = DEFAULT_TEST, jobs: int = 1, out: Path | None = None,
                   budget: int | None = None, methods: list[Method] | None = None,
                   scoring: str = "balanced_accuracy", validate: bool = True,
                   progress=None, log=print, executor=None) -> Evaluation:
    """Run the protocol on ``scene``; see the module docstring.

    Simulation and model selection run on ``executor`` (left open), or on a
    local pool of ``jobs`` processes kept for the whole run.
    """
    if executor is None:
        check_arguments(sizes, seeds, test, jobs, budget, scoring)
        with LocalExecutor(jobs) as ex:
            return evaluate_scene(scene, sizes, seeds, test, jobs, out, budget, methods,
                                  scoring, validate, progress, log, executor=ex)
    sizes = sorted(int(s) for s in sizes)
    budget = check_arguments(sizes, seeds, test, jobs, budget, scoring)
    methods = default_methods() if methods is None else list(methods)
    out = Path(out) if out is not None else Path("runs") / scene.name / "evaluation"
    prepare_folder(out)
    t0 = time.perf_counter()
    seconds = {}

    d = describe(scene)
    limits = compute_limits(d)
    testset, train = _build_data(scene, d, sizes, seeds, test, budget, jobs, out, progress,
                                 log, executor)
    write_test_set(out / "test_set.csv", testset)
    seconds["data"] = time.perf_counter() - t0

    t1 = time.perf_counter()
    rows = _score_methods(methods, sizes, seeds, train, testset, scoring, executor)
    seconds["models"] = time.perf_counter() - t1
    summary = summarise(rows, methods, sizes)

    # 5. the suggestion of the largest training set of seed 1, in simulation
    check = None
    if validate:
        t2 = time.perf_counter()
        check = _check_suggestion(scene, d, train[1], sizes[-1], limits)
        seconds["validation"] = time.perf_counter() - t2
    seconds["total"] = time.perf_counter() - t0

    biggest = sizes[-1]
    train_counts = {k: (int(np.sum(data.y[:biggest] == 1)), int(np.sum(data.y[:biggest] == 0)))
                    for k, data in train.items()}
    ev = Evaluation(out, rows, summary, methods, sizes, testset, check, seconds,
                    ["test_set.csv"], scene=scene, scoring=scoring, seeds=seeds,
                    train_counts=train_counts)
    ev.files += write_evaluation(ev)
    return ev


def _build_data(scene, d, sizes, seeds: int, test: int, budget: int, jobs: int, out: Path,
                progress, log, executor) -> tuple[TestSet, dict]:
    """Steps 1 and 2 of the protocol: the unseen balanced test set (its pool
    first, so that an infeasible one fails early) and one training dataset
    per seed; the test set and ``{seed: TrainingData}``."""
    # 1. the unseen balanced test pool (fails early when infeasible)
    pool_path = out / "test.parquet"
    first = build_test_set(scene, d, test, budget, jobs, pool_path, progress=progress, log=log,
                           executor=executor)
    log(f"[1] test pool: {first.pool} samples (seed {first.seed}), {first.pool_desired} "
        f"desired, {first.pool_undesired} undesired")

    # 2. training datasets, one per seed
    biggest = sizes[-1]
    train = {}
    for k in range(1, seeds + 1):
        train[k] = build_training(scene, d, biggest, k, jobs, out / f"train-seed{k}.parquet",
                                  progress=progress, executor=executor)
        n1 = int(np.sum(train[k].y[:biggest] == 1))
        log(f"[2] seed {k}: {biggest} training instances, {n1} desired, "
            f"{biggest - n1} undesired")
    seen = set()
    for data in train.values():
        seen |= row_set(data.X[:biggest])
    testset = build_test_set(scene, d, test, budget, jobs, pool_path, exclude=seen,
                             start=first.pool, progress=progress, log=log,
                             executor=executor)
    shared = len(row_set(testset.X) & seen)
    if shared:  # pragma: no cover - _select_balanced excludes them
        raise RuntimeError(f"{shared} test rows equal training rows")
    return testset, train


def _score_methods(methods, sizes, seeds: int, train: dict, testset: TestSet, scoring: str,
                   executor) -> list[Row]:
    """Steps 3 and 4: model selection on the training data only, in parallel,
    then the accuracy on the balanced test set, computed here (never in the
    selection); one :class:`Row` per (method, size, seed)."""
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
    selections = executor.map(select_task, tasks)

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
    return [found[(m.key, k, n)] for m in methods for n in sizes
            for k in range(1, seeds + 1)]


def _check_suggestion(scene, d, data, biggest: int, limits) -> SimulatedCheck:
    """Step 5: N-Bins on the ``biggest`` first rows of ``data``, its
    suggestion checked in simulation (random states inside ``limits``)."""
    model = nbins_model(data.limits).fit(data.X[:biggest] * UNIT_SCALE, data.y[:biggest])
    result = NBinsResult.from_model(model, PARAMETERS, scene.action,
                                    scene.object1.name, scene.object2.name)
    return check_in_simulation(scene, d, result, limits)
