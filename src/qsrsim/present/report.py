"""Markdown and text reports of ``qsrsim run`` and ``qsrsim evaluate``,
and the artefact files the pipelines hand over as data.

The pipelines (:mod:`qsrsim.pipeline.run`, :mod:`qsrsim.pipeline.evaluate`)
compute dataclasses; the ``write_*`` functions here turn them into files,
each written atomically.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from qsrsim.core.params import ASPECTS, AUG_BIN, BIN_MUL, PARAMETERS, UNITS_SI
from qsrsim.core.util import write_text_atomic
from qsrsim.describe.example import conjunction
from qsrsim.present.plots import plot_accuracy
from qsrsim.present.robust_section import robust_md
from qsrsim.present.safety_section import safety_md
from qsrsim.present.tables import accuracy_csv, test_set_csv

LABEL_TEXT = {1: "desired", 0: "undesired", None: "unusable"}


def _table(header, rows) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out


# ----------------------------------------------------------------------
# qsrsim run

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


# ----------------------------------------------------------------------
# qsrsim evaluate

def _best(summary, methods, size):
    means = [summary[(m.key, size)][0] for m in methods]
    valid = [v for v in means if v is not None]
    return max(valid) if valid else None


def accuracy_table_md(summary, methods, sizes) -> list[str]:
    head = "| method | " + " | ".join(f"N = {s}" for s in sizes) + " |"
    lines = [head, "|---|" + "---|" * len(sizes)]
    for m in methods:
        cells = []
        for s in sizes:
            mean, std, k, total = summary[(m.key, s)]
            if mean is None:
                cells.append("n/a")
                continue
            text = f"{100 * mean:.1f} ± {100 * std:.1f}"
            if k < total:
                text += f" ({k}/{total})"
            best = _best(summary, methods, s)
            cells.append(f"**{text}**" if best is not None and abs(mean - best) < 1e-12
                         else text)
        lines.append(f"| {m.label} (`{m.key}`) | " + " | ".join(cells) + " |")
    return lines


def summary_text(summary, methods, sizes) -> str:
    width = max(len(m.label) for m in methods) + 2
    lines = ["accuracy on the balanced test set, % (mean over seeds; * best per size)",
             " " * width + "".join(f"{s:>9}" for s in sizes)]
    for m in methods:
        cells = []
        for s in sizes:
            mean = summary[(m.key, s)][0]
            best = _best(summary, methods, s)
            if mean is None:
                cells.append(f"{'n/a':>9}")
            else:
                star = "*" if abs(mean - best) < 1e-12 else " "
                cells.append(f"{100 * mean:>8.1f}{star}")
        lines.append(f"{m.label:<{width}}" + "".join(cells))
    return "\n".join(lines)


def _pct(a: int, b: int) -> str:
    return f"{a}/{b} ({100 * a / b:.1f} %)" if b else f"{a}/{b}"


def validation_md(check, size: int) -> list[str]:
    """The simulated checks of a :class:`qsrsim.pipeline.validation.SimulatedCheck`."""
    text = {1: "**desired**", 0: "**undesired**", None: "unusable (simulation went wrong)"}
    return [
        f"N-Bins model (`bin_mul` {BIN_MUL}, `aug_bin` {AUG_BIN}) of the {size}-instance "
        "training set "
        "of seed 1; every state released in the updated model and labelled in ASP.", "",
        f"- Condition 1: sVal released: {text[check.sval_label]} "
        f"(the worst state: {text[check.worst_label]})",
        f"- Condition 2: {check.cond2_states} random states inside SValLim "
        f"(seed {check.seeds['condition2']}): "
        f"{_pct(check.cond2_desired, check.cond2_states)} desired, "
        f"{check.cond2_unusable} unusable (the paper: all desired)",
        f"- Condition 3 only: of {check.random_states} random states inside the limits "
        f"(seed {check.seeds['random']}, rounded to mm / mrad), {check.cond3_only} satisfy "
        f"Condition 3 but neither 1 nor 2; desired in simulation: "
        f"{_pct(check.cond3_only_desired, check.cond3_only)}",
        f"- for comparison: refused states (no condition) desired: "
        f"{_pct(check.refused_desired, check.refused)}; all random states desired: "
        f"{_pct(check.random_desired, check.random_states)}; "
        f"{check.cond1_or_2} random state(s) met Condition 1 or 2",
    ]


def evaluation_md(ev) -> str:
    """``accuracy.md`` of a :class:`qsrsim.pipeline.evaluate.Evaluation`."""
    scene, scoring, seeds, folds = ev.scene, ev.scoring, ev.seeds, ev.cv_folds
    t = ev.test
    biggest = ev.sizes[-1]
    L = [f"# qsrsim evaluate: {scene.name}", "",
         f"Accuracy of predicting the label of unseen releases of {scene.object1.name} over "
         f"{scene.object2.name} (the protocol of the paper's Fig. 10). Scene `{scene.path}`.",
         "", "## Data", "",
         f"- Test set: **{len(t.y)} instances, {int(np.sum(t.y == 1))} desired and "
         f"{int(np.sum(t.y == 0))} undesired**, the first of each class in a pool of "
         f"{t.pool} samples inside the step-2 limits ({t.pool_desired} desired, "
         f"{t.pool_undesired} undesired; `test.parquet`), seed {t.seed} (derived from the "
         f"scene name and the salt `{ev.test_salt}`; every training seed is 1..{seeds}). "
         f"Pool rows equal to a training row skipped: {t.excluded}; test rows equal to a "
         "training row: 0.",
         f"- Training: per seed k = 1..{seeds} one dataset (`train-seed<k>.parquet`); the "
         f"training set of size N is its first N labelled instances:"]
    for k, (n1, n0) in ev.train_counts.items():
        L.append(f"  - seed {k}: of {biggest}, {n1} desired and {n0} undesired")
    L += ["", "## Methods", "",
          f"Each method's parameters are chosen by a grid search with stratified "
          f"{folds}-fold cross-validation (shuffled, seed k; scoring `{scoring}`) on "
          "its training set only, then refitted on the whole training set. Fewer than "
          f"{folds} minority instances: as many folds as there are (at least 2), else "
          "not evaluable. StandardScaler precedes k-NN, the MLP and the SVM.", ""]
    L += ["| key | method | grid |", "|---|---|---|"]
    for m in ev.methods:
        grid = ", ".join(f"`{k}` in {list(v)}" for k, v in m.grid.items()) or \
            f"none: the paper's bin_mul {BIN_MUL}, aug_bin {AUG_BIN}"
        L.append(f"| `{m.key}` | {m.label} | {grid} |")
    L += ["", "## Accuracy on the balanced test set (%)", "",
          f"Mean ± sample standard deviation over {seeds} seed(s); best mean per size in "
          "bold; (k/K) when only k of K runs were evaluable.", ""]
    L += accuracy_table_md(ev.summary, ev.methods, ev.sizes)
    notes = sorted({f"`{r.method}` N = {r.size} seed {r.seed}: {r.note}"
                    for r in ev.rows if r.note})
    if notes:
        L += ["", "Notes:", ""] + [f"- {n}" for n in notes]
    L += ["", "![accuracy against training size](accuracy.png)", "",
          "Per run (method, size, seed): [accuracy.csv](accuracy.csv) with the chosen "
          "parameters."]
    if ev.check is not None:
        L += ["", "## Validation in simulation", ""] + validation_md(ev.check, biggest)
        L += ["", "Also in [validation.md](validation.md)."]
    s = ev.seconds
    L += ["", f"Times: data {s.get('data', 0):.1f} s, model selection "
              f"{s.get('models', 0):.1f} s, validation {s.get('validation', 0):.1f} s, "
              f"total {s.get('total', 0):.1f} s."]
    return "\n".join(L) + "\n"


def validation_page(ev) -> str:
    """``validation.md``: the simulated checks of an evaluation on their own."""
    return "\n".join([f"# qsrsim evaluate: {ev.scene.name}, validation in simulation", ""]
                     + validation_md(ev.check, ev.sizes[-1])) + "\n"


def write_test_set(path: Path, test_set) -> None:
    """``test_set.csv`` of a :class:`qsrsim.pipeline.evaluation_data.TestSet`."""
    write_text_atomic(path, test_set_csv(test_set))


def write_evaluation(ev) -> list[str]:
    """The tables, figure and pages of an evaluation, in ``ev.out``.

    Writes ``accuracy.csv``, ``accuracy.png``, ``validation.md`` (when the
    suggestion was checked) and ``accuracy.md``; returns their names.
    """
    out = Path(ev.out)
    files = ["accuracy.csv", "accuracy.md", "accuracy.png"]
    write_text_atomic(out / "accuracy.csv", accuracy_csv(ev.rows))
    plot_accuracy(ev.summary, ev.methods, ev.sizes, out / "accuracy.png",
                  f"{ev.scene.name}: balanced test set of {len(ev.test.y)} (mean ± std "
                  f"over {ev.seeds} seed{'s' if ev.seeds > 1 else ''})")
    if ev.check is not None:
        write_text_atomic(out / "validation.md", validation_page(ev))
        files.append("validation.md")
    write_text_atomic(out / "accuracy.md", evaluation_md(ev))
    return files
