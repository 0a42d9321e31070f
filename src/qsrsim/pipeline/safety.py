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

from qsrsim.learn.safe import wilson_interval

EXIT_CHECK_FAILED = 3
"""Exit status of ``qsrsim run`` when the run fails its own check."""

RULES = ("safe_box", "cond1", "cond2", "cond3", "paper")
RULE_TEXT = {"safe_box": "default (safe boxes)", "cond1": "paper Condition 1",
             "cond2": "paper Condition 2", "cond3": "paper Condition 3",
             "paper": "paper mode (any of 1-3)"}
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
    from qsrsim.allow.query import _batch
    states = [dict(zip(result.parameters, map(int, row))) for row in X_int]
    answers = _batch(result, states, None)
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
        out["calibration"] = sb.calibration
    return out


def run_check(safety: dict, validation, target: float, nothing: str | None = None) -> list[str]:
    """Reasons why a run fails its own check (empty: it passes).

    The fresh releases test the certified claim: the run fails when the
    one-sided 95 % exact upper bound of their precision lies below the
    target (a region certified at the target itself has a point estimate
    below it about half the time, which is no evidence against it).
    ``nothing``: the certification's line when it allowed nothing."""
    from qsrsim.learn.certify import cp_upper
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


def _fmt(v, digits=3):
    return "n/a" if v is None else f"{v:.{digits}f}"


def safety_md(safety: dict) -> list[str]:
    """Report lines: the per-rule table."""
    lines = [f"Fresh releases (seed {safety.get('seed')}, never used for fitting): "
             f"{safety['fresh']} usable, {safety['fresh_desired']} desired.", ""]
    if "calibration" in safety:
        c = safety["calibration"]
        lines += [f"Default rule: target precision {safety['target']:g}, calibrated on "
                  f"{c.get('n')} held-out instances ({c.get('source')}): "
                  f"{c.get('allowed')} in safe boxes, {c.get('desired')} desired, "
                  f"one-sided 95 % lower bound {_fmt(c.get('lower'))} (aim "
                  f"{_fmt(c.get('aim'))}).", ""]
    lines += ["| rule | allowed | desired among allowed | precision | Wilson 95 % | coverage |",
              "|---|---|---|---|---|---|"]
    for r in RULES:
        f = safety["rules"][r]
        ci = ("n/a" if f["precision"] is None
              else f"[{f['precision_lower']:.3f}, {f['precision_upper']:.3f}]")
        lines.append(f"| {RULE_TEXT[r]} | {f['allowed']} | {f['allowed_desired']} | "
                     f"{_fmt(f['precision'])} | {ci} | {_fmt(f['coverage'])} |")
    return lines


def summary_line(safety: dict) -> str:
    """One line: the default and the paper mode."""
    parts = []
    for r in ("safe_box", "paper"):
        f = safety["rules"][r]
        ci = ("" if f["precision"] is None
              else f" [{f['precision_lower']:.3f}, {f['precision_upper']:.3f}]")
        parts.append(f"{RULE_TEXT[r]}: precision {_fmt(f['precision'])}{ci}, "
                     f"coverage {_fmt(f['coverage'])}")
    return "; ".join(parts)
