"""All four steps on one scene, with every artefact in one folder.

``runs/<scene>/``: ``description.lp`` (step 1), ``limits.lp`` and
``dataset.parquet`` (step 2), ``nbins.lp`` + ``nbins.json`` (step 3),
``domain.pddl`` / ``problem.pddl`` (step 4, when the scene names an
operator), ``rollouts.rrd`` (rerun), ``states.png`` (renders of the
suggested and the worst initial state) and ``report.md``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from qsrsim import PARAMETERS
from qsrsim.describe.example import ASPECTS, Description, conjunction, describe
from qsrsim.core.errors import InputError
from qsrsim.sample.label import describe_rollouts, label_dataset
from qsrsim.sample.limits import UNITS_SI
from qsrsim.world.scene import Scene
from qsrsim.core.util import prepare_folder, write_text_atomic

VALIDATION_STATES = 100


@dataclass
class Validation:
    """Simulated check of the suggestion (the paper's Section VI-B)."""

    sval_label: int | None
    worst_label: int | None
    cond2_states: int
    cond2_desired: int
    cond2_unusable: int
    sval_final: dict = field(default_factory=dict)
    worst_final: dict = field(default_factory=dict)


def description_lp(d: Description) -> str:
    """Step 1 artefact: measurement facts and the derived S_init / S_goal."""
    lines = [f"% S_init and S_goal of scene {d.scene.name} (qsrsim describe)",
             f"% S_init = {conjunction(d.s_init)}", f"% S_goal = {conjunction(d.s_goal)}",
             d.facts]
    lines += [f"holds(init,{a},{d.s_init[a]})." for a in ASPECTS if a in d.s_init]
    lines += [f"holds(goal,{a},{d.s_goal[a]})." for a in ASPECTS if a in d.s_goal]
    return "\n".join(lines) + "\n"


def simulate_states(scene: Scene, states: np.ndarray, record: bool = False):
    """Release each state in the updated model: list of Rollout."""
    from qsrsim.world.sim import Simulator
    with Simulator(scene, updated=True) as sim:
        return [sim.release(s, record=record) for s in states]


def condition2_states(result, n: int, seed: int) -> np.ndarray:
    """``n`` states drawn uniformly inside SValLim (integer grid, SI out)."""
    rng = np.random.default_rng(seed)
    lims = np.array(result.int_svallim(), dtype=float)
    lo, hi = lims[:, 0], lims[:, 1]
    return (lo + rng.random((n, len(lo))) * (hi - lo)) / result.unit_scale


def validate(scene: Scene, d: Description, result, seed: int) -> tuple[Validation, list]:
    """Simulate sVal, the worst state and Condition-2 states; label in ASP."""
    u = result.unit_scale
    sval = np.array(result.int_sval(), dtype=float) / u
    worst = np.array(result.int_worst(), dtype=float) / u
    cond2 = condition2_states(result, VALIDATION_STATES, seed)
    states = np.vstack([sval, worst, cond2])
    from qsrsim.world.sim import Simulator
    with Simulator(scene, updated=True) as sim:   # sVal and worst are recorded
        rollouts = [sim.release(s, record=k < 2) for k, s in enumerate(states)]
    described = describe_rollouts(scene, d, rollouts)
    labels = [lab for _, _, lab in described]
    v = Validation(sval_label=labels[0], worst_label=labels[1],
                   cond2_states=len(cond2),
                   cond2_desired=sum(1 for x in labels[2:] if x == 1),
                   cond2_unusable=sum(1 for x in labels[2:] if x is None),
                   sval_final=described[0][1], worst_final=described[1][1])
    return v, list(zip(("sval", "worst"), states[:2], rollouts[:2], described[:2]))


def _allowed(result, params_si) -> dict:
    from qsrsim.allow.query import query
    state = {p: int(round(v * result.unit_scale)) for p, v in zip(PARAMETERS, params_si)}
    return query(result, state)


def _plan(domain: Path, problem: Path) -> list[str] | None | str:
    """A plan from pyperplan, None when there is none, or why not planned."""
    try:
        from pyperplan.planner import search_plan
        from pyperplan.search import breadth_first_search
    except ImportError:
        return "pyperplan is not installed (pip install pyperplan)"
    import logging
    logging.disable(logging.CRITICAL)
    try:
        found = search_plan(str(domain), str(problem), breadth_first_search, None)
    finally:
        logging.disable(logging.NOTSET)
    return None if found is None else [op.name for op in found]


@dataclass
class RunResult:
    out: Path
    description: Description
    label: object
    result: object
    validation: Validation
    files: list


def run_scene(scene: Scene, n: int = 3000, seed: int = 0, jobs: int = 2,
              out: Path | None = None, record: int = 20, progress: bool | None = None,
              log=print, fresh: bool = False) -> RunResult:
    """Steps 1-4 on ``scene``; artefacts under ``out`` (default runs/<scene>).

    ``out`` is locked for the run; a file of ``out`` that is one of the
    scene's inputs is refused before anything is written."""
    from qsrsim.core.util import output_lock, refuse_overwriting_inputs
    from qsrsim.sample.label import check_sampling
    check_sampling(n, seed, jobs)
    if record < 0:
        raise InputError(f"--record {record}: must be >= 0")
    out = Path(out) if out is not None else Path("runs") / scene.name
    refuse_overwriting_inputs([("--out", out / f) for f in RUN_FILES], scene.input_files)
    prepare_folder(out)
    with output_lock(out, "--out"):
        return _run_locked(scene, n, seed, jobs, out, record, progress, log, fresh)


#: every file ``run_scene`` writes in its folder
RUN_FILES = ("description.lp", "limits.lp", "dataset.parquet", "dataset.parquet.parts",
             "nbins.lp", "nbins.json", "domain.pddl", "problem.pddl", "rollouts.rrd",
             "states.png", "report.md")


def _run_locked(scene, n, seed, jobs, out, record, progress, log, fresh) -> RunResult:
    from qsrsim.sample.dataset import load_training
    from qsrsim.learn.results import fit_training, write_results

    out = Path(out) if out is not None else Path("runs") / scene.name
    prepare_folder(out)
    if record < 0:
        raise InputError(f"--record {record}: must be >= 0")
    t0 = time.perf_counter()
    files = []

    # step 1
    d = describe(scene, record=True)
    write_text_atomic(out / "description.lp", description_lp(d))
    files.append("description.lp")
    log(f"[1] S_init = {conjunction(d.s_init)}")
    log(f"    S_goal = {conjunction(d.s_goal)}")

    # step 2
    limits = d.limits
    write_text_atomic(out / "limits.lp", f"% step-2 limits of scene {scene.name} "
                      "(mm, mrad, mm/s, mrad/s)\n" + limits.asp_facts())
    files.append("limits.lp")
    lab = label_dataset(scene, n, seed, jobs, out / "dataset.parquet",
                        progress=progress, description=d, fresh=fresh)
    files.append("dataset.parquet")
    log(f"[2] {lab.n} instances: {lab.desired} desired, {lab.undesired} undesired, "
        f"{lab.unusable} unusable ({lab.seconds:.1f} s)")

    # step 3
    data = load_training(out / "dataset.parquet")
    model = fit_training(data, source=out / "dataset.parquet")
    result = write_results(model, PARAMETERS, scene.action, scene.object1.name,
                           scene.object2.name, out / "nbins.lp")
    files += ["nbins.lp", "nbins.json"]
    u = result.unit_scale
    sval = np.array(result.int_sval(), dtype=float) / u
    worst = np.array(result.int_worst(), dtype=float) / u
    log("[3] sVal  = " + ", ".join(f"{p}={v:.4g}" for p, v in zip(PARAMETERS, sval)))

    # step 4
    ans_sval, ans_worst = _allowed(result, sval), _allowed(result, worst)
    operator = {}
    if scene.operator is not None:
        from qsrsim.allow.pddl import add_allowed_file, add_init_facts, write_atomic
        edit = add_allowed_file(scene.operator, scene.action, out / "domain.pddl")
        files.append("domain.pddl")
        operator["domain"] = "domain.pddl"
        operator["literal"] = f"({edit.predicate} {' '.join(edit.params)})"
        if scene.problem is not None:
            facts = [("allowed", scene.object1.name, scene.object2.name)] \
                if ans_sval["allowed"] else []
            problem = add_init_facts(scene.problem.read_text(), facts, source=str(scene.problem))
            write_atomic(out / "problem.pddl", problem)
            files.append("problem.pddl")
            operator["plan"] = _plan(out / "domain.pddl", out / "problem.pddl")
    log(f"[4] sVal allowed: {ans_sval['allowed']} (Condition {ans_sval['preferred_condition']}); "
        f"worst allowed: {ans_worst['allowed']}")

    # validation in simulation
    validation, special = validate(scene, d, result, seed + 1)
    log(f"    simulated: sVal label {validation.sval_label}, worst label "
        f"{validation.worst_label}, Condition-2 states desired "
        f"{validation.cond2_desired}/{validation.cond2_states}")

    # recordings and renders
    _recordings(scene, d, data, special, out / "rollouts.rrd", record)
    files.append("rollouts.rrd")
    try:
        from qsrsim.present.render import render_states
        render_states(scene, [("sVal (suggested)", sval), ("worst", worst)], out / "states.png")
        files.append("states.png")
    except Exception as exc:  # a renderer failure must not lose the run
        log(f"    no render: {exc}")

    report = report_md(scene, d, limits, lab, result, ans_sval, ans_worst, validation,
                       operator, files, time.perf_counter() - t0, seed)
    write_text_atomic(out / "report.md", report)
    files.append("report.md")
    log(f"wrote {', '.join(files)} to {out}/ in {time.perf_counter() - t0:.1f} s")
    log(f"open {out / 'report.md'} first: it explains every figure and links the other files")
    return RunResult(out, d, lab, result, validation, files)


def _recordings(scene, d, data, special, path: Path, k: int) -> None:
    """Example, sVal, worst and up to ``k`` training rollouts, half of each label."""
    from qsrsim.present.record import Recorder
    labels = data.y
    pos = np.flatnonzero(labels == 1)[: (k + 1) // 2]
    neg = np.flatnonzero(labels == 0)[: k // 2]
    picked = sorted(np.concatenate([pos, neg]).astype(int).tolist())[:k]
    train = simulate_states(scene, data.X[picked], record=True) if picked else []
    described = describe_rollouts(scene, d, train) if train else []
    with Recorder(path, recording_name=f"qsrsim {scene.name}") as rec:
        rec.add("example", scene, d.model, d.rollout, d.s_init, d.s_goal, 1, updated=False)
        for name, _, rollout, (ih, fh, lab) in special:
            rec.add(name, scene, d.model, rollout, ih, fh, lab)
        for row, rollout, (ih, fh, lab) in zip(picked, train, described):
            rec.add(f"train_{int(data.instances[row]):05d}", scene, d.model, rollout, ih, fh, lab)


def _table(header, rows) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out


def report_md(scene, d, limits, lab, result, ans_sval, ans_worst, v: Validation,
              operator: dict, files: list, seconds: float, seed: int) -> str:
    u = result.unit_scale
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
    L += ["", f"{lab.n} instances sampled (seed {seed}): "
              f"**{lab.desired} desired, {lab.undesired} undesired**, {lab.unusable} unusable "
              "(simulation went wrong; kept with a reason, never labelled).", "",
          "## Step 3: N-Bins", ""]
    rows = []
    for f, p in enumerate(result.parameters):
        lo, hi = result.int_svallim()[f]
        rows.append((p, f"{result.weights[f]:.4f}", result.n_bins[f],
                     f"{result.int_sval()[f] / u:.4g}", f"[{lo / u:.4g}, {hi / u:.4g}]",
                     f"{result.int_worst()[f] / u:.4g}"))
    L += _table(["parameter", "weight W_f", "bins NB_f", "sVal", "SValLim", "worst"], rows)
    L += ["", "![suggested and worst initial states](states.png)", "",
          "## Step 4: Allowed/3", ""]
    for name, ans in (("sVal", ans_sval), ("worst state", ans_worst)):
        verdict = (f"allowed (conditions {ans['conditions']}, preferred "
                   f"{ans['preferred_condition']})" if ans["allowed"] else "refused")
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
    L += ["", "## Validation in simulation (updated model)", ""]
    lab_text = {1: "desired", 0: "undesired", None: "unusable"}
    L += [f"- sVal released: **{lab_text[v.sval_label]}** "
          f"(final `{v.sval_final.get('p1', '?')}`, `{v.sval_final.get('p3', '?')}`)",
          f"- worst state released: {lab_text[v.worst_label]} "
          f"(final `{v.worst_final.get('p1', '?')}`, `{v.worst_final.get('p3', '?')}`)",
          f"- {v.cond2_states} random states inside SValLim (Condition 2): "
          f"**{v.cond2_desired} desired**, {v.cond2_unusable} unusable "
          "(the paper: all desired)", "",
          "## Artefacts", ""]
    L += [f"- [{f}]({f})" for f in files + ["report.md"]]
    L += ["", "## Terms", "", *TERMS, "", f"Total time {seconds:.1f} s."]
    return "\n".join(L) + "\n"


#: one line per term the report uses (the paper's names)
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
]
