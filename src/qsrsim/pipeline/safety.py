"""How often ``allowed`` is right: precision and coverage on fresh releases.

A *fresh* release was never used for fitting (another seed).  For each rule
(the default ``safe_box``, the paper's Conditions 1, 2, 3 and their union)
this measures, from the ASP answers of one ``allowed.lp`` grounding:

* precision: the share of allowed releases that landed desired, with its
  Wilson 95 % interval;
* coverage: the share of desired releases that are allowed.

:func:`run_check` lists what makes a run fail its own check (exit status
:data:`EXIT_CHECK_FAILED` of ``qsrsim run``).
"""

from __future__ import annotations

import numpy as np

from qsrsim.allow.query import answers_batch
from qsrsim.core.stats import cp_upper, wilson_interval

EXIT_CHECK_FAILED = 3
"""Exit status of ``qsrsim run`` when the run fails its own check."""

RULES = ("safe_box", "cond1", "cond2", "cond3", "paper")
"""The rules measured, in this order (the report says them: ``present.safety_section``)."""
MIN_FRESH = 600
"""At least this many usable fresh releases are measured."""


def rule_figures(allowed: np.ndarray, y: np.ndarray) -> dict:
    """Precision (Wilson 95 %) and coverage of one rule."""
    allowed = np.asarray(allowed, dtype=bool)
    y = np.asarray(y) == 1
    n_allowed, hits, desired = int(allowed.sum()), int((allowed & y).sum()), int(y.sum())
    lo, hi = wilson_interval(hits, n_allowed)
    return {"allowed": n_allowed, "allowed_desired": hits, "desired": desired,
            "precision": hits / n_allowed if n_allowed else None,
            "precision_lower": lo if n_allowed else None,
            "precision_upper": hi if n_allowed else None,
            "coverage": hits / desired if desired else None}


def measure(result, X_int: np.ndarray, y: np.ndarray, seed=None) -> dict:
    """Figures of every rule on fresh integer-unit states ``X_int`` labelled ``y``.

    ASP decides (one grounding of ``allowed.lp`` in the default mode, which
    also reports the paper's conditions).
    """
    states = [dict(zip(result.parameters, map(int, row))) for row in X_int]
    answers = answers_batch(result, states, None)
    allowed = {r: np.zeros(len(states), dtype=bool) for r in RULES}
    for k, (by, conds) in enumerate(answers):
        allowed["safe_box"][k] = "safe_box" in by
        for c in conds:
            allowed[c][k] = True
    allowed["paper"] = allowed["cond1"] | allowed["cond2"] | allowed["cond3"]
    out = {"fresh": int(len(y)), "fresh_desired": int(np.sum(np.asarray(y) == 1)),
           "seed": seed, "rules": {r: rule_figures(allowed[r], y) for r in RULES}}
    sb = result.safe_model()
    if sb is not None:
        out["target"] = sb.target
        if sb.certification is not None:
            c = sb.certification
            out["certification"] = {
                k: c.get(k) for k in ("prefix", "start", "draws", "desired",
                                      "certified_draws", "certified_desired", "lower",
                                      "alpha", "attempts", "region", "source")}
            out["certification"]["ranked_boxes"] = int(sum(1 for r in sb.rank if r > 0))
            out["certification"]["stages"] = \
                ((sb.calibration or {}).get("proposal") or {}).get("stages")
        else:
            out["calibration"] = sb.calibration
    return out


def run_check(safety: dict, validation, target: float, nothing: str | None = None) -> list[str]:
    """Reasons why a run fails its own check (empty: it passes).

    The fresh releases test the certified claim: the run fails when the
    one-sided 95 % exact upper bound of their precision lies below the
    target (a region certified at the target itself has a point estimate
    below it about half the time, which is no evidence against it).
    ``nothing``: the certification's line when it allowed nothing."""
    problems = []
    if validation.sval_label != 1:
        problems.append("sVal did not land desired")
    if validation.cond2_desired < validation.cond2_states:
        problems.append(f"only {validation.cond2_desired} of {validation.cond2_states} "
                        "Condition-2 states landed desired")
    safe = safety["rules"]["safe_box"]
    if nothing is not None:
        problems.append(nothing)
    elif safe["allowed"] == 0:
        problems.append("the default allowed/3 allows none of the fresh releases")
    else:
        upper = cp_upper(safe["allowed_desired"], safe["allowed"])
        safe["precision_upper_one_sided"] = upper
        if upper < target:
            problems.append(f"precision of the default allowed/3 on fresh releases "
                            f"{safe['precision']:.3f} (one-sided 95 % upper bound "
                            f"{upper:.3f}) is below the target {target:g}")
    return problems

