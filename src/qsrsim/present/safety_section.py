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
    if "certification" in safety:
        c = safety["certification"]
        st = c.get("stages") or {}
        lines += [f"Default rule: target precision {safety['target']:g}, certified on "
                  f"{c['draws']} releases drawn inside the candidate region "
                  f"({c.get('source')}; {c['ranked_boxes']} ranked boxes): the first "
                  f"{c['prefix']} pass, holding {c['certified_draws']} of those releases "
                  f"with {c['certified_draws'] - c['certified_desired']} failures; exact "
                  f"one-sided lower bound {_fmt(c.get('lower'), 4)} at level "
                  f"{c['alpha']:.4g} (certification {c['attempts']}). Simulations: "
                  f"{st.get('explore1')} over the limits, {st.get('explore2')} inside the "
                  f"boxes not shown unsafe, {st.get('certify')} inside the candidate "
                  "region.", ""]
    elif "calibration" in safety:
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
