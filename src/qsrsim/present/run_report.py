"""The files of ``qsrsim run`` that are text: ``description.lp``,
``limits.lp`` and ``report.md``.

The pipeline (:mod:`qsrsim.pipeline.run`) computes a ``RunResult``; the
``write_*`` functions here turn it, or the description and the limits it
starts from, into files, each written atomically.  ``report.md`` is one
function per section.
"""

from __future__ import annotations

from pathlib import Path

from qsrsim.core.params import ASPECTS, PARAMETERS, UNITS_SI
from qsrsim.core.util import write_text_atomic
from qsrsim.describe.example import conjunction
from qsrsim.present.robust_section import robust_md
from qsrsim.present.safety_section import safety_md

LABEL_TEXT = {1: "desired", 0: "undesired", None: "unusable"}


def _table(header, rows) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out


def description_lp(d) -> str:
    """Step 1 artefact: measurement facts and the derived S_init / S_goal."""
    lines = [f"% S_init and S_goal of scene {d.scene.name} (qsrsim describe)",
             f"% S_init = {conjunction(d.s_init)}", f"% S_goal = {conjunction(d.s_goal)}",
             d.facts]
    lines += [f"holds(init,{a},{d.s_init[a]})." for a in ASPECTS if a in d.s_init]
    lines += [f"holds(goal,{a},{d.s_goal[a]})." for a in ASPECTS if a in d.s_goal]
    return "\n".join(lines) + "\n"


def write_description(path: Path, d) -> None:
    """``description.lp`` of a :class:`qsrsim.describe.example.Description`."""
    write_text_atomic(path, description_lp(d))


def write_limits(path: Path, scene, limits) -> None:
    """``limits.lp``: the step-2 ``limit/3`` facts."""
    write_text_atomic(path, f"% step-2 limits of scene {scene.name} "
                      "(mm, mrad, mm/s, mrad/s)\n" + limits.asp_facts())


#: one line per term the run report uses (the paper's names)
TERMS = [
    "- **sVal**: the suggested (safest) release state: per parameter, the centre of "
    "its bin with the largest strength.",
    "- **SValLim**: the limits of those bins, one interval per parameter around sVal.",
    "- **W_f**: the N-Bins weight of parameter f (the weights sum to 1): how much its "
    "mean, variance, skewness and kurtosis differ between desired and undesired instances.",
    "- **NB_f**: the number of equal bins parameter f's step-2 limits are cut into "
    "(more for a higher-ranked weight).",
    "- **Condition 1**: the state equals sVal, within one integer unit (mm, mrad, mm/s, "
    "mrad/s) per parameter.",
    "- **Condition 2**: every parameter of the state lies inside SValLim.",
    "- **Condition 3**: the N-Bins cumulative strength of the state is > 0 (N-Bins "
    "predicts desired).",
    "- **safe_box**: the default rule of allowed/3: the state lies inside the step-2 "
    "limits and in a box (over the parameters and the touchdown "
    "point td_x, td_y where the release comes down through object2's surface height, and "
    "td_margin, how far inside the outline of that surface it comes down, and, with "
    "clutter on it, td_clear, how far outside the nearest clutter footprint: a cell of a "
    "boosted model's score, cut into boxes, or a decision-tree leaf, a core or "
    "face slab of one) that belongs to the certified prefix of the candidate region: "
    "releases drawn inside the region, never used to choose it, showed the target as an "
    "exact one-sided 95 % lower bound (results of `qsrsim fit`: a score threshold "
    "calibrated on other releases instead).",
    "- **precision / coverage**: on fresh releases, the share of allowed ones that landed "
    "desired (with its Wilson 95 % interval) / the share of desired ones that are allowed.",
]


def run_report_md(run) -> str:
    """``report.md`` of a :class:`qsrsim.pipeline.run.RunResult`."""
    L = _steps_1_2_md(run) + _step_3_md(run) + _step_4_md(run)
    if getattr(run, "safety", None):
        L += ["", "## Allowed/3 on fresh releases", ""] + safety_md(run.safety)
    L += _validation_md(run)
    if run.robust:
        L += robust_md(run.robust).strip("\n").splitlines() + [""]
    L += ["## Artefacts", ""]
    L += [f"- [{f}]({f})" for f in run.files + ["report.md"]]
    L += ["", "## Terms", "", *TERMS, "", f"Total time {run.seconds:.1f} s."]
    text = "\n".join(L) + "\n"
    problems = getattr(run, "problems", None)
    if problems:
        text = ("> **CHECK FAILED**: " + "; ".join(problems)
                + ". `qsrsim run` exited with status 3: do not ship this model.\n\n" + text)
    return text


def _steps_1_2_md(run) -> list[str]:
    """The title, S_init / S_goal (step 1), the limits and the labels (step 2)."""
    scene, d, lab, limits = run.scene, run.description, run.label, run.limits
    L = [f"# qsrsim run: {scene.name}", "",
         f"{scene.object1.name} released over {scene.object2.name} ({scene.object2.kind}); "
         f"action `{scene.action}`. Scene file `{scene.path}`.", "",
         "## Step 1: description of the example simulation", ""]
    L += _table(["aspect", "S_init", "S_goal"],
                [(a, f"`{d.s_init.get(a, '?')}`", f"`{d.s_goal.get(a, '?')}`") for a in ASPECTS])
    L += ["", "## Step 2: limits and labelled instances", ""]
    L += _table(["parameter", "lo", "hi", "unit", "from S_init"],
                [(p, f"{a:.4g}", f"{b:.4g}", un, ", ".join(f"`{w}`" for w in limits.why[p]))
                 for p, (a, b), un in zip(PARAMETERS, limits.si, UNITS_SI)])
    L += ["", f"{lab.n} instances sampled (seed {run.seed}): "
              f"**{lab.desired} desired, {lab.undesired} undesired**, {lab.unusable} unusable "
              "(simulation went wrong; kept with a reason, never labelled).", ""]
    if getattr(lab, "start_match", None) is not None:
        L += [f"Starts whose description matches S_init in all five aspects "
              f"(column `start_match`, decided in ASP): {lab.start_match:.1%}. The others "
              "differ from S_init in at least one aspect: the limits are a box around "
              "S_init's predicates (for instance, x and y reach object2's edge, where "
              "central_to gives way to a direction).", ""]
    return L


def _step_3_md(run) -> list[str]:
    """Step 3: the N-Bins table of weights, bins, sVal, SValLim and the worst state."""
    result = run.result
    u = result.unit_scale
    rows = []
    for f, p in enumerate(result.parameters):
        lo, hi = result.int_svallim()[f]
        rows.append((p, f"{result.weights[f]:.4f}", result.n_bins[f],
                     f"{result.int_sval()[f] / u:.4g}", f"[{lo / u:.4g}, {hi / u:.4g}]",
                     f"{result.int_worst()[f] / u:.4g}"))
    L = ["## Step 3: N-Bins", ""]
    L += _table(["parameter", "weight W_f", "bins NB_f", "sVal", "SValLim", "worst"], rows)
    return L


def _step_4_md(run) -> list[str]:
    """Step 4: the answers of allowed/3 for sVal and the worst state, the operator."""
    scene, operator = run.scene, run.operator
    L = ["", "![suggested and worst initial states](states.png)", "",
         "## Step 4: Allowed/3", ""]
    for name, ans in (("sVal", run.answers["sval"]), ("worst state", run.answers["worst"])):
        verdict = (f"allowed by {', '.join(ans['allowed_by'])}" if ans["allowed"]
                   else "refused by the default rule")
        verdict += f"; paper conditions holding: {', '.join(ans['conditions']) or 'none'}"
        L.append(f"- {name}: {verdict}; cumulative strength "
                 f"{ans['cumulative_strength']:.4g}")
    if operator:
        L += ["", f"The operator `{scene.action}` gains the precondition "
                  f"`{operator['literal']}`: see "
                  f"[{operator['domain']}]({operator['domain']})."]
        if "plan" in operator:
            plan = operator["plan"]
            if isinstance(plan, list):
                L.append(f"pyperplan on problem.pddl: plan `{' ; '.join(plan)}`.")
            elif plan is None:
                L.append("pyperplan on problem.pddl: no plan (release is not allowed).")
            else:
                L.append(f"No plan computed: {plan}.")
    L += ["", "The default rule (`safe_box`) allows a state only inside the step-2 limits "
              "and in a box of the state space certified at the target precision; "
              "the paper's Conditions 1-3 stay available with `-c allowed_mode=paper`."]
    return L


def _validation_md(run) -> list[str]:
    """The validation in simulation: sVal, the worst state, the Condition-2 states."""
    d, v = run.description, run.validation
    start = " & ".join(v.sval_start.get(a, "?") for a in ASPECTS) if v.sval_start else "?"
    return ["", "## Validation in simulation (updated model)", "",
            f"- sVal released: **{LABEL_TEXT[v.sval_label]}** "
            f"(final `{v.sval_final.get('p1', '?')}`, `{v.sval_final.get('p3', '?')}`); "
            f"its start `{start}` "
            f"{'matches' if v.sval_start_matches(d.s_init) else '**does not match**'} S_init",
            f"- worst state released: {LABEL_TEXT[v.worst_label]} "
            f"(final `{v.worst_final.get('p1', '?')}`, `{v.worst_final.get('p3', '?')}`)",
            f"- {v.cond2_states} random states inside SValLim (Condition 2): "
            f"**{v.cond2_desired} desired**, {v.cond2_unusable} unusable "
            f"(the paper: all desired); {v.cond2_start_matches} start as S_init says", ""]


def write_run_report(path: Path, run) -> None:
    """``report.md`` of a :class:`qsrsim.pipeline.run.RunResult`."""
    write_text_atomic(path, run_report_md(run))
