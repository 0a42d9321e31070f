"""The binomial bounds of every step, each written once.

- :func:`wilson_interval`: the Wilson score interval of a rate (no
  continuity correction), reported beside every precision and success rate;
  with ``z=Z_LOWER`` its lower end is the one-sided 95 % bound that the
  calibration compares with a target.
- :func:`cp_lower`, :func:`cp_upper`: the exact one-sided (Clopper-Pearson)
  bounds that the certification tests with; :func:`beta_quantile` is the one
  call of scipy's inverse incomplete beta function.

Every function takes numbers or numpy arrays alike and returns floats for
numbers.
"""

from __future__ import annotations

import numpy as np
from scipy.special import betaincinv

#: the confidence level of every interval qsrsim reports
CONFIDENCE = 0.95

#: the level of every one-sided test (1 - CONFIDENCE)
ALPHA = 0.05

Z95 = 1.959963984540054
"""Two-sided 95 % normal quantile: the Wilson intervals reported."""

Z_LOWER = 1.6448536269514722
"""One-sided 95 % normal quantile: the lower confidence bound that the
calibration compares with the target precision."""

_Z_OF = {CONFIDENCE: Z95, 0.90: Z_LOWER}


def _scalar(value):
    """A 0-d result as a float, an array as it is."""
    return float(value) if np.ndim(value) == 0 else value


def wilson_interval(successes, trials, confidence: float = CONFIDENCE, *, z: float | None = None):
    """Wilson score interval ``(lower, upper)`` of ``successes / trials``.

    Parameters
    ----------
    successes, trials : int or array of int
        Counts, broadcast against each other.
    confidence : float
        Two-sided level of the interval (0.95 by default).
    z : float, optional
        The normal quantile itself, instead of ``confidence`` (``Z_LOWER``
        gives the one-sided 95 % lower bound).

    With no trials the rate is unknown: ``(0.0, 1.0)``.  The closed form
    equals ``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")``.

    Raises
    ------
    ValueError
        For negative counts or more successes than trials.
    """
    k = np.asarray(successes, dtype=float)
    n = np.asarray(trials, dtype=float)
    if np.any(k < 0) or np.any(n < 0) or np.any(k > n):
        raise ValueError(f"need 0 <= successes <= trials, got {successes} of {trials}")
    if z is None:
        if not 0 < confidence < 1:
            raise ValueError(f"confidence must lie between 0 and 1, got {confidence}")
        z = _Z_OF.get(confidence)
        if z is None:
            from scipy.stats import norm  # deferred: only for an unusual level
            z = float(norm.ppf(0.5 + confidence / 2))
    safe_n = np.where(n > 0, n, 1.0)
    p = k / safe_n
    denom = 1.0 + z * z / safe_n
    centre = (p + z * z / (2 * safe_n)) / denom
    half = z * np.sqrt(np.maximum(p * (1 - p) / safe_n + z * z / (4 * safe_n ** 2), 0)) / denom
    # the rate itself always lies inside (rounding at k = 0 or k = n aside)
    lower = np.where(n > 0, np.clip(np.minimum(centre - half, p), 0.0, 1.0), 0.0)
    upper = np.where(n > 0, np.clip(np.maximum(centre + half, p), 0.0, 1.0), 1.0)
    return _scalar(lower), _scalar(upper)


def beta_quantile(a, b, q):
    """The ``q`` quantile of Beta(a, b) (scipy's ``betaincinv``; arrays allowed)."""
    return betaincinv(a, b, q)


def cp_lower(k, n, alpha: float = ALPHA):
    """One-sided exact (Clopper-Pearson) lower bound of ``k / n`` at ``alpha``.

    The largest p with P(Bin(n, p) >= k) <= alpha, i.e. the alpha quantile
    of Beta(k, n - k + 1); 0 where ``k`` or ``n`` is 0.
    """
    k = np.asarray(k, dtype=np.int64)
    n = np.asarray(n, dtype=np.int64)
    some = (n > 0) & (k > 0)
    with np.errstate(all="ignore"):
        q = beta_quantile(np.maximum(k, 1), np.maximum(n - k + 1, 1), alpha)
    return _scalar(np.where(some, q, 0.0))


def cp_upper(k, n, alpha: float = ALPHA):
    """One-sided exact (Clopper-Pearson) upper bound of ``k / n`` at ``alpha``
    (1 where ``k == n`` or ``n`` is 0)."""
    k = np.asarray(k, dtype=np.int64)
    n = np.asarray(n, dtype=np.int64)
    some = (n > 0) & (k < n)
    with np.errstate(all="ignore"):
        q = beta_quantile(k + 1, np.maximum(n - k, 1), 1 - alpha)
    return _scalar(np.where(some, q, 1.0))
