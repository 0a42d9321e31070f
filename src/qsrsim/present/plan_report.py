"""``report.md`` of ``qsrsim plan``: the orders tried, the pairs learnt in
each world, the plan and its verification, in Markdown."""

from __future__ import annotations

from qsrsim.core.params import PARAMETERS


def plan_report(task, res, knowledge: dict) -> str:
    """``report.md`` of a plan run."""
    L = [f"# qsrsim plan: {task.name}", "",
         f"Task `{task.path.name}`: " + ", ".join(f"{o.body.name} -> {o.target}"
                                                  for o in task.objects)
         + "; goal " + ", ".join(f"`{g.text}`" for g in task.goal) + ".", ""]
    L += ["## Orders tried", "", "| round | order | steps executed | stopped in | why |",
          "|---|---|---|---|---|"]
    for i, a in enumerate(res.attempts, 1):
        L.append(f"| {i} | {' then '.join(a.order)} | {a.reached} | {a.world or '-'} | "
                 f"{a.stopped or 'reached the goal'} |")
    L += ["", "## Pairs learnt (one per world met)", "",
          "| world | pair | allowed | certified boxes | certification releases (failures) "
          "| lower bound | chosen state | simulated | simulations |",
          "|---|---|---|---|---|---|---|---|---|"]
    for kn in sorted(knowledge.values(), key=lambda x: x.folder_name):
        L.append(f"| w_{kn.world} | {kn.object1} -> {kn.object2} | "
                 f"{'yes' if kn.allowed else 'no: ' + kn.reason} | {kn.certified_boxes} | "
                 f"{kn.certified_draws} ({kn.certified_failures}) | {kn.lower:.3f} | "
                 f"{kn.chosen_by or '-'} | "
                 f"{'-' if kn.label is None else ('desired' if kn.label else 'undesired')} | "
                 f"{kn.releases} |")
    L += ["", "`python -m clingo logic/allowed.lp kb.lp CANDIDATE.lp` answers "
          "`allowed(release(w_<digest>),O1,O2)` for any pair in any world above.", ""]
    if res.plan:
        L += ["## Plan", "", "```"] + list(res.actions) + ["```", ""]
        L += ["| step | object | release state (SI) |", "|---|---|---|"]
        for j, s in enumerate(res.steps, 1):
            L.append(f"| {j} | {s.object1} | "
                     + ", ".join(f"{p}={v:.4g}" for p, v in zip(PARAMETERS, s.state)) + " |")
        L.append("")
    v = res.verification
    if v:
        noise = ", ".join(f"{p} {s:g}" for p, s in v["noise"].items() if s)
        L += ["## Verification", "",
              f"The plan executed {v['runs']} times from the start in one world, with "
              f"execution noise ({'default' if v['noise_default'] else 'the task'}'s: "
              f"{noise}) and physics factors {v['factors'] or 'none'}: "
              f"**{v['successes']}/{v['runs']}** reached the goal (Wilson 95 % "
              f"[{v['lower']:.3f}, {v['upper']:.3f}]). As chosen (no noise): "
              f"{'reached' if v['nominal_reached'] else 'not reached'}.", ""]
        if v["missed"]:
            L += ["Goal atoms missed: " + ", ".join(f"`{a}` in {n} runs"
                                                   for a, n in sorted(v["missed"].items())), ""]
        L += ["`plan.rrd` holds the plan as chosen on one timeline (`rerun plan.rrd`).", ""]
    if res.problems:
        L += ["## Failed", ""] + [f"- {p}" for p in res.problems] + [""]
    return "\n".join(L)
