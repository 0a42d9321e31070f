"""`qsrsim evaluate`: the Fig. 10 protocol on a small budget, and its bad input."""

from __future__ import annotations

import csv
import json

import numpy as np
import pyarrow.parquet as pq
import pytest
from helpers import ROOT, SCENES, run_cli
from sklearn.base import BaseEstimator, ClassifierMixin

from qsrsim import PARAMETERS, cli
from qsrsim.commands.evaluate import parse_sizes
from qsrsim.pipeline import evaluate as ev
from qsrsim.pipeline.evaluation_data import TEST_SALT
from qsrsim.pipeline.methods import Method, cv_folds, default_methods
from qsrsim.pipeline.seeds import derived_seed

DIE = SCENES / "die_table.toml"
SIZES = [60, 120]
SEEDS = 2
TEST = 40


class SpyClassifier(ClassifierMixin, BaseEstimator):
    """Predicts the training majority; remembers every X it was fitted on."""

    seen: list = []  # shared by every clone GridSearchCV makes

    def __init__(self, knob=0):
        self.knob = knob

    def fit(self, X, y):
        X = np.asarray(X, dtype=float)
        SpyClassifier.seen.append(X.copy())
        self.classes_ = np.unique(y)
        self.majority_ = int(np.bincount(np.asarray(y, dtype=int)).argmax())
        return self

    def predict(self, X):
        return np.full(len(X), self.majority_)


def _methods():
    """The fast default learners, and the spy (MLP / forest run in the slow test)."""
    keep = [m for m in default_methods() if m.key not in ("mlp", "forest")]
    spy = Method("spy", "Spy", lambda limits: SpyClassifier(), {"knob": [0, 1]})
    return keep + [spy]


def _rows(X):
    return {tuple(r) for r in np.asarray(X, dtype=float).tolist()}


def _params(table):
    return np.column_stack([table.column(p).to_numpy() for p in PARAMETERS])


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    from qsrsim.world.scene import load_scene
    SpyClassifier.seen = []
    out = tmp_path_factory.mktemp("evaluate") / "die"
    methods = _methods()
    result = ev.evaluate_scene(load_scene(DIE), sizes=SIZES, seeds=SEEDS, test=TEST,
                               jobs=1, out=out, methods=methods, progress=False,
                               log=lambda *a: None)
    return out, result, methods, list(SpyClassifier.seen)


def test_one_csv_row_per_method_size_seed(small):
    out, result, methods, _ = small
    rows = list(csv.DictReader((out / "accuracy.csv").open()))
    assert len(rows) == len(methods) * len(SIZES) * SEEDS
    assert {(r["method"], int(r["size"]), int(r["seed"])) for r in rows} == \
        {(m.key, n, k) for m in methods for n in SIZES for k in range(1, SEEDS + 1)}
    for r in rows:
        assert int(r["n_desired"]) + int(r["n_undesired"]) == int(r["size"])
        json.loads(r["best_params"])
        if r["accuracy"]:
            assert 0.0 <= float(r["accuracy"]) <= 1.0
        else:
            assert r["note"].startswith("not evaluable"), r
    nbins = [r for r in rows if r["method"] == "nbins"]
    assert all(r["accuracy"] for r in nbins)
    cv = [r for r in rows if r["method"] == "tree"]
    assert all(json.loads(r["best_params"]) for r in cv)  # chosen by the grid search


def test_test_set_is_balanced_and_unseen(small):
    out, result, _, _ = small
    rows = list(csv.DictReader((out / "test_set.csv").open()))
    assert len(rows) == TEST
    labels = [int(r["label"]) for r in rows]
    assert labels.count(1) == TEST // 2 and labels.count(0) == TEST // 2
    test = _rows([[float(r[p]) for p in PARAMETERS] for r in rows])
    assert len(test) == TEST
    for k in range(1, SEEDS + 1):
        t = pq.read_table(out / f"train-seed{k}.parquet")
        assert not test & _rows(_params(t)), f"a test row is in the training data of seed {k}"
    pool = pq.read_table(out / "test.parquet")
    meta = json.loads(pool.schema.metadata[b"qsrsim"])
    assert meta["seed"] == derived_seed("die_table", TEST_SALT)
    assert meta["seed"] >= 2 ** 63  # never a training seed 1..K


def test_model_selection_sees_training_rows_only(small):
    out, result, _, seen = small
    assert seen, "the spy was never fitted"
    test = _rows(result.test.X)
    train = set()
    for k in range(1, SEEDS + 1):
        train |= _rows(_params(pq.read_table(out / f"train-seed{k}.parquet")))
    n_cv_fits = 0
    for X in seen:
        rows = _rows(X)
        assert not rows & test, "a test row reached fit()"
        assert rows <= train
        n_cv_fits += len(X) < max(SIZES)
    assert n_cv_fits >= 2 * 5  # the 5-fold grid search fitted on folds


def test_report_and_figure(small):
    out, result, methods, _ = small
    md = (out / "accuracy.md").read_text()
    assert "| method | N = 60 | N = 120 |" in md
    assert md.count("**") >= 2 * len(SIZES)  # a bold best per size
    assert "Condition 2" in (out / "validation.md").read_text()
    c = result.check
    assert c.sval_label in (0, 1) and c.cond2_states == 100
    assert 0 <= c.cond3_only_desired <= c.cond3_only <= c.random_states
    from matplotlib.image import imread
    img = imread(out / "accuracy.png")
    assert img.shape[0] > 200 and img.shape[1] > 300
    assert float(img[..., :3].std()) > 0.01, "blank figure"


def test_fold_rule():
    assert cv_folds(np.array([0] * 7 + [1] * 50)) == (5, "")
    folds, note = cv_folds(np.array([0] * 3 + [1] * 50))
    assert folds == 3 and "3-fold" in note
    folds, note = cv_folds(np.array([0] * 1 + [1] * 50))
    assert folds is None and note.startswith("not evaluable")


@pytest.mark.parametrize("sizes, expect", [
    ("", "empty"), (" , ", "empty"), ("100,abc", "'abc' is not an integer"),
    ("0,100", "not a positive"), ("-5", "not a positive"), ("250,100,250", "more than once"),
    ("100,,200", "empty item"),
])
def test_bad_sizes_exit_2(sizes, expect, capsys):
    assert cli.main(["evaluate", str(DIE), "--sizes", sizes]) == 2
    err = capsys.readouterr().err
    assert "error: --sizes" in err and expect in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_unsorted_sizes_are_sorted():
    assert parse_sizes("500, 100,250") == [100, 250, 500]


@pytest.mark.parametrize("args, expect", [
    (["--test", "41"], "even"), (["--seeds", "0"], "--seeds"), (["--jobs", "0"], "--jobs"),
    (["--test", "100", "--test-budget", "50"], "--test-budget"),
    (["--methods", "nbins,bogus"], "unknown bogus"),
])
def test_bad_numbers_exit_2(args, expect, capsys):
    assert cli.main(["evaluate", str(DIE), *args]) == 2
    err = capsys.readouterr().err
    assert expect in err and "Traceback" not in err


@pytest.mark.slow
def test_test_set_larger_than_the_budget_allows(tmp_path):
    r = run_cli("evaluate", DIE, "--test", 2000, "--test-budget", 2000, "--sizes", 50,
                "--seeds", 1, "--jobs", 2, "--out", tmp_path / "e", "--no-progress")
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr
    msg = r.stderr.strip().splitlines()[-1]
    assert "die_table.toml" in msg and "smaller --test" in msg and "undesired" in msg
    assert not (tmp_path / "e" / "accuracy.csv").exists()


def test_scene_whose_releases_all_succeed(tmp_path):
    # The die scene kept 15 cm from the table edges and labelled by P1 only:
    # the die never leaves the table (measured: 3000 of 3000 desired).
    text = DIE.read_text().replace('name = "die_table"',
                                   'name = "all_desired"\nlabel_aspects = ["p1"]')
    text = "\n".join(line for line in text.splitlines()
                     if not line.startswith(("operator", "problem")))
    scene = tmp_path / "all_desired.toml"
    scene.write_text(text + "\n[consts]\nedge_margin = 150\n")
    r = run_cli("evaluate", scene, "--test", 10, "--test-budget", 300, "--sizes", 50,
                "--seeds", 1, "--jobs", 2, "--out", tmp_path / "e", "--no-progress")
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr
    msg = r.stderr.strip().splitlines()[-1]
    assert "all_desired.toml" in msg and "300 desired and 0 undesired" in msg
    assert "no undesired outcome" in msg


@pytest.mark.slow
def test_cli_every_default_method(tmp_path):
    out = tmp_path / "e"
    r = run_cli("evaluate", DIE, "--sizes", "60,120", "--seeds", 2, "--test", TEST,
                "--jobs", 2, "--out", out, "--no-progress", cwd=ROOT)
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader((out / "accuracy.csv").open()))
    assert len(rows) == len(default_methods()) * 2 * 2
    assert "N-Bins" in r.stdout and "Condition-2 states desired" in r.stdout
    for name in ("accuracy.md", "accuracy.png", "validation.md", "test_set.csv"):
        assert (out / name).stat().st_size > 0
