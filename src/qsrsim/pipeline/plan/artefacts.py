"""What ``qsrsim plan`` writes when it is done: the knowledge base of every
pair in every world (``kb.lp``), the plan's data (``plan.json``), the PDDL
plan (``plan.txt``) and ``report.md``."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

from qsrsim.core.util import write_text_atomic
from qsrsim.pipeline.plan.digests import listify, world_digest, world_name
from qsrsim.present.plan_report import plan_report


def write_kb(out: Path, knowledge: dict) -> str:
    """``kb.lp``: the N-Bins and certified-box facts of every pair in every world."""
    parts = ["% qsrsim plan: every pair learnt in every world met; the world is the\n"
             "% action's argument: allowed(release(w_<digest>),O1,O2)\n"]
    for _, kn in sorted(knowledge.items(), key=lambda kv: kv[1].folder_name):
        lp = out / "worlds" / kn.folder_name / "nbins.lp"
        if lp.exists():
            parts.append(f"% {kn.folder_name}: {'allowed' if kn.allowed else 'refused'}\n")
            parts.append(lp.read_text())
    write_text_atomic(out / "kb.lp", "".join(parts))
    return "kb.lp"


def write_outputs(task, res, knowledge: dict, seed: int, budget: int, precision: float,
                  target: float) -> None:
    """``plan.json``, ``plan.txt`` and ``report.md`` of the
    :class:`~qsrsim.pipeline.plan.replanning.PlanResult` ``res``."""
    out = res.out
    data = {
        "task": str(task.path), "task_digest": task.digest, "seed": seed, "budget": budget,
        "initial_world": world_name(world_digest(task, [])),
        "precision": precision, "target": target,
        "plan": res.plan, "actions": res.actions,
        "attempts": [asdict(a) for a in res.attempts],
        "steps": [asdict(s) for s in res.steps],
        "pairs": [asdict(kn) for kn in sorted(knowledge.values(), key=lambda x: x.folder_name)],
        "worlds": {w: [list(map(listify, p)) for p in v] for w, v in sorted(res.worlds.items())},
        "verification": res.verification, "problems": res.problems,
    }
    write_text_atomic(out / "plan.json", json.dumps(data, indent=1) + "\n")
    write_text_atomic(out / "plan.txt", "".join(f"({a})\n" for a in res.actions or []))
    write_text_atomic(out / "report.md", plan_report(task, res, knowledge))
