"""CSV tables of the evaluation: the balanced test set and the per-run
accuracy rows (``test_set.csv``, ``accuracy.csv``)."""

from __future__ import annotations

import csv
import io
import json

import numpy as np

from qsrsim.core.params import PARAMETERS

CSV_COLUMNS = ("method", "size", "seed", "accuracy", "n_desired", "n_undesired",
               "best_params", "cv_folds", "cv_score", "fit_seconds", "note")


def _json_params(params: dict) -> str:
    def plain(v):
        if isinstance(v, tuple):
            return list(v)
        if isinstance(v, np.generic):
            return v.item()
        return v
    return json.dumps({k: plain(v) for k, v in sorted(params.items())}, sort_keys=True)


def test_set_csv(t) -> str:
    """The balanced test set (a :class:`qsrsim.pipeline.evaluation_data.TestSet`):
    pool instance, the twelve parameters (SI), label."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["instance", *PARAMETERS, "label"])
    for i, x, y in zip(t.instances, t.X, t.y):
        w.writerow([int(i), *(repr(float(v)) for v in x), int(y)])
    return buf.getvalue()


def accuracy_csv(rows) -> str:
    """One line per (method, size, seed) :class:`qsrsim.pipeline.evaluate.Row`."""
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
