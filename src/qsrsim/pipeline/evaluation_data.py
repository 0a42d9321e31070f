"""The data of the evaluation: the unseen balanced test set and the
training datasets, each simulated and labelled with
:func:`qsrsim.sample.sampling.label_dataset` (so a rerun resumes them).

Seeds: training seeds are the small integers ``1 .. K``; the test pool's
stream is seeded by :func:`qsrsim.pipeline.seeds.derived_seed` with
:data:`TEST_SALT`, at least 2**63, so it never shares a seed with one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from qsrsim.core.errors import InputError
from qsrsim.pipeline.seeds import derived_seed
from qsrsim.sample.dataset import TrainingData, load_training
from qsrsim.sample.sampling import label_dataset

BUDGET_FACTOR = 50
"""Default budget of the test pool: this many times ``--test`` samples."""
TEST_SALT = "qsrsim-evaluate-test"


@dataclass
class TestSet:
    """The balanced test set (parameters in SI units) and how it was drawn."""

    X: np.ndarray
    y: np.ndarray
    instances: np.ndarray
    seed: int
    pool: int
    pool_desired: int
    pool_undesired: int
    excluded: int
    budget: int


def row_set(X: np.ndarray) -> set:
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


def labelled(scene, d, n: int, seed: int, jobs: int, path: Path, progress=None,
             executor=None) -> TrainingData:
    """The labelled rows of a dataset of at least ``n`` instances of ``seed``
    at ``path`` (simulated and labelled as far as needed; a larger one is
    kept whole)."""
    label_dataset(scene, n, seed, jobs, path, progress=progress, description=d,
                  keep_extra=True, executor=executor)
    return load_training(path)


def build_test_set(scene, d, test: int, budget: int, jobs: int, path: Path,
                   exclude: set = frozenset(), start: int | None = None,
                   progress=None, log=print, executor=None) -> TestSet:
    """Sample, simulate and label the test pool until both halves are full."""
    seed = derived_seed(scene.name, TEST_SALT)
    half = test // 2
    n = min(budget, start or max(4 * test, 500))
    while True:
        data = labelled(scene, d, n, seed, jobs, path, progress, executor)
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


def build_training(scene, d, size: int, seed: int, jobs: int, path: Path,
                   progress=None, executor=None) -> TrainingData:
    """A dataset with at least ``size`` labelled rows for ``seed``; its TrainingData."""
    n = size
    while True:
        data = labelled(scene, d, n, seed, jobs, path, progress, executor)
        if len(data.y) >= size:
            order = np.argsort(data.instances, kind="stable")
            data.X, data.y, data.instances = (data.X[order], data.y[order],
                                              data.instances[order])
            return data
        if n >= 3 * size:
            raise InputError(f"{scene.path}: only {len(data.y)} of {n} simulations of seed "
                             f"{seed} were usable; cannot build {size} training instances")
        n += (size - len(data.y)) + 20

