"""The report's section of the fresh-release figures (precision and coverage
of each rule of ``allowed``), from the dict :func:`qsrsim.pipeline.safety.measure`
returns: its rules in its order."""

from __future__ import annotations

RULE_TEXT = {"safe_box": "default (safe boxes)", "cond1": "paper Condition 1",
             "cond2": "paper Condition 2", "cond3": "paper Condition 3",
             "paper": "paper mode (any of 1-3)"}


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
    for r, f in safety["rules"].items():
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
