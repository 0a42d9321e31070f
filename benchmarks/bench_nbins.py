"""Benchmark N-Bins: fit on 3000 x 12 synthetic releases, predict 1000.

Usage::

    python benchmarks/bench_nbins.py [--repeats 20] [--asp]

Prints the median (and min/max) wall time over the repeats of ``fit``,
``predict`` of 1000 states and ``suggest``; with ``--asp`` also one clingo
grounding of ``logic/allowed.lp`` judging the same 1000 states (batch form).
Not a test: the figures depend on the machine.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from qsrsim import PARAMETERS
from qsrsim.learn.nbins import NBinsClassifier


def synthetic(n, rng):
    lo = np.array([-450, -250, 770, -196, -196, -785, -50, -50, -50, -100, -100, -100.0])
    hi = -lo
    hi[2] = 950
    X = rng.uniform(lo, hi, size=(n, 12))
    fail = (np.abs(X[:, 0]) > 400) | (np.abs(X[:, 1]) > 210) | (
        (X[:, 2] > 880) & (np.hypot(X[:, 3], X[:, 4]) > 120))
    y = np.where(fail ^ (rng.random(n) < 0.03), 0, 1)
    return X, y, np.column_stack([lo, hi])


def timed(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return times


def report(name, times):
    ms = [t * 1e3 for t in times]
    print(f"{name:<34} median {statistics.median(ms):9.3f} ms   "
          f"min {min(ms):9.3f}   max {max(ms):9.3f}   (n={len(ms)})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--asp", action="store_true", help="also time the ASP batch check")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    X, y, limits = synthetic(3000, rng)
    T, _, _ = synthetic(1000, rng)
    clf = NBinsClassifier(limits=limits)
    report("fit 3000 x 12", timed(lambda: clf.fit(X, y), args.repeats))
    report("predict 1000", timed(lambda: clf.predict(T), args.repeats))
    report("decision_function 1000", timed(lambda: clf.decision_function(T), args.repeats))
    report("suggest", timed(clf.suggest, args.repeats))
    print(f"training accuracy {np.mean(clf.predict(X) == y):.3f}, "
          f"{int(y.sum())} desired of {len(y)}")
    if args.asp:
        from qsrsim.core.asp import solve
        from qsrsim.core.paths import logic_file
        from qsrsim.learn.result_format import NBinsResult
        res = NBinsResult.from_model(clf, PARAMETERS, "release", "die", "table")
        Ti = np.rint(T).astype(int)
        facts = res.to_asp() + "".join(
            f"candidate_state({k},release,die,table,{p},{Ti[k, f]})."
            for k in range(len(Ti)) for f, p in enumerate(PARAMETERS))
        report("ASP allowed.lp, 1000 candidates",
               timed(lambda: solve([logic_file("allowed.lp")], facts=facts),
                     max(1, args.repeats // 10)))


if __name__ == "__main__":
    main()
