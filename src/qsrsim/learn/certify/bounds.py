"""Exact draw counts of the certification test: how many draws a prefix
needs, and how many failures it may hold, for the one-sided
Clopper-Pearson bound (:func:`qsrsim.core.stats.cp_lower`) to reach the
target."""

from __future__ import annotations

import math

import numpy as np

from qsrsim.core.stats import ALPHA, cp_lower


def draws_needed(target: float, alpha: float = ALPHA, failures: int = 0) -> int:
    """The least number of draws with ``failures`` failures whose
    :func:`cp_lower` reaches ``target`` (299 at 0.99 with none)."""
    if failures == 0:          # the bound is target**n = alpha: closed form
        n = max(1, math.ceil(math.log(alpha) / math.log(target)))
        while cp_lower(n, n, alpha) < target:
            n += 1
        return n
    n = draws_needed(target, alpha, 0) + failures
    while cp_lower(n - failures, n, alpha) < target:
        n += max(1, n // 200)
    while n > failures + 1 and cp_lower(n - 1 - failures, n - 1, alpha) >= target:
        n -= 1
    return n



def max_failures(draws, target: float, alpha: float = ALPHA) -> np.ndarray:
    """For each number of draws, the most failures among them that still
    pass the test (:func:`cp_lower` of the successes reaches ``target``);
    -1 where even no failure would not (fewer than :func:`draws_needed`).

    draws : (m,) int.  A bisection over the failures for all of them at
    once (the bound falls as the failures grow).
    """
    d = np.asarray(draws, dtype=np.int64)
    lo = np.full(d.shape, -1, dtype=np.int64)        # known to pass (or -1)
    hi = d.copy()                                     # known to fail
    while True:
        open_ = hi - lo > 1
        if not open_.any():
            return lo
        mid = (lo + hi) // 2
        k = d - mid
        ok = (k > 0) & (cp_lower(k, d, alpha) >= target)
        lo = np.where(open_ & ok, mid, lo)
        hi = np.where(open_ & ~ok, mid, hi)

