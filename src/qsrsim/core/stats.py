"""Statistics shared by every step: the Wilson score interval of a rate.

One place computes it (scipy's ``binomtest(...).proportion_ci`` with
``method="wilson"``, no continuity correction), so the success rate of a
release (``qsrsim robustness``) and the precision of ``allowed`` report
the same interval.
"""

from __future__ import annotations

from scipy.stats import binomtest

#: the confidence level of every interval qsrsim reports
CONFIDENCE = 0.95


def wilson_interval(successes: int, trials: int,
                    confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson score interval ``(lower, upper)`` of ``successes / trials``.

    With no trials the rate is unknown: ``(0.0, 1.0)``.

    Raises
    ------
    ValueError
        For negative counts or more successes than trials.
    """
    successes, trials = int(successes), int(trials)
    if trials < 0 or successes < 0 or successes > trials:
        raise ValueError(f"need 0 <= successes <= trials, got {successes} of {trials}")
    if trials == 0:
        return 0.0, 1.0
    ci = binomtest(successes, trials).proportion_ci(confidence_level=confidence,
                                                   method="wilson")
    return float(ci.low), float(ci.high)
