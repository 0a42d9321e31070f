"""All four steps on one scene, with every artefact in one folder.

``runs/<scene>/``: ``description.lp`` (step 1), ``limits.lp`` and
``dataset.parquet`` (step 2), ``nbins.lp`` + ``nbins.json`` (step 3),
``domain.pddl`` / ``problem.pddl`` (step 4, when the scene names an
operator), ``rollouts.rrd`` (rerun), ``states.png`` (renders of the
suggested and the worst initial state) and ``report.md``.

:func:`run_scene` computes; the files are written by the presenters of
:mod:`qsrsim.present` (and the step modules' own writers for datasets,
results and PDDL).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pyperplan.planner import search_plan
from pyperplan.search import breadth_first_search

from qsrsim.allow.pddl import add_allowed_file, add_init_facts, write_atomic
from qsrsim.allow.query import query
from qsrsim.core.errors import InputError
from qsrsim.core.params import PARAMETERS
from qsrsim.core.util import output_lock, prepare_folder, refuse_overwriting_inputs
from qsrsim.describe.example import Description, conjunction, describe
from qsrsim.learn.results import NBinsResult, fit_safe, fit_training, write_result
from qsrsim.pipeline import safety as safety_mod
from qsrsim.pipeline.certify import certified_safe, nothing_line, plan_stages
from qsrsim.pipeline.datasets import derived_seed
from qsrsim.pipeline.validation import Validation, simulate_states, validate
from qsrsim.present.record import RolloutItem, record_file
from qsrsim.present.render import render_states
from qsrsim.present.report import write_description, write_limits, write_run_report
from qsrsim.present.safety import summary_line
from qsrsim.sample.dataset import load_training
from qsrsim.sample.label import check_sampling, describe_rollouts, label_dataset
from qsrsim.world.scene import Scene


FRESH_SALT = "qsrsim-run-fresh"
DEFAULT_FRESH = 1000
"""Fresh releases labelled by ``qsrsim run`` to measure ``allowed`` (>= 600 usable)."""


def label_fresh(scene, d, n: int, seed: int, jobs: int, path: Path, progress=None,
                fresh: bool = False, least: int = 0, executor=None):
    """Label ``n`` releases of ``seed`` into ``path`` (more while fewer than
    ``least`` are usable, up to 3 n); their TrainingData."""
    total = n
    while True:
        label_dataset(scene, total, seed, jobs, path, progress=progress, description=d,
                      fresh=fresh, keep_extra=True, executor=executor)
        fresh = False
        data = load_training(path)
        if len(data.y) >= least or total >= 3 * max(n, least):
            return data
        total += max(least - len(data.y), 0) + 20


def _allowed(result, params_si) -> dict:
    state = {p: int(round(v * result.unit_scale)) for p, v in zip(PARAMETERS, params_si)}
    return query(result, state)


def _plan(domain: Path, problem: Path) -> list[str] | None | str:
    """A plan from pyperplan (a list of action names), or None when there is none."""
    logging.disable(logging.CRITICAL)
    try:
        found = search_plan(str(domain), str(problem), breadth_first_search, None)
    finally:
        logging.disable(logging.NOTSET)
    return None if found is None else [op.name for op in found]


@dataclass
class RunResult:
    """What :func:`run_scene` computed (and wrote to ``out``)."""

    out: Path
    description: Description
    label: object
    """The :class:`qsrsim.sample.label.LabelResult` of step 2."""
    result: object
    """The :class:`qsrsim.learn.results.NBinsResult` of step 3."""
    validation: Validation
    files: list
    scene: Scene | None = None
    seed: int = 0
    answers: dict = field(default_factory=dict)
    """Step 4: ``{"sval": answer, "worst": answer}`` of :func:`qsrsim.allow.query.query`."""
    operator: dict = field(default_factory=dict)
    """The edited PDDL: ``domain``, ``literal`` and (with a problem) ``plan``."""
    seconds: float = 0.0
    robust: dict | None = None
    """With ``[uncertainty]``: the robust sVal (:func:`qsrsim.allow.robust.robust_json`)."""
    safety: dict = field(default_factory=dict)
    """Precision and coverage of every rule on the fresh releases (:mod:`qsrsim.pipeline.safety`)."""
    problems: list = field(default_factory=list)
    """Why the run failed its own check (empty: passed; ``qsrsim run`` exits 3 otherwise)."""


def run_scene(scene: Scene, n: int | None = None, seed: int = 0, jobs: int = 2,
              out: Path | None = None, record: int = 20, progress: bool | None = None,
              log=print, fresh: bool = False, precision: float = 0.99,
              n_calibration: int | None = None, n_fresh: int = DEFAULT_FRESH,
              robust_trials: int = 200, executor=None,
              budget: int | None = None) -> RunResult:
    """Steps 1-4 on ``scene``; artefacts under ``out`` (default runs/<scene>).

    ``budget`` simulations (default 6000, or 2 n) go to exploration and
    certification (:func:`qsrsim.pipeline.certify.plan_stages`): ``n``
    releases over the limits (``seed``; default half the budget), which
    N-Bins learns from, a second exploration round inside the boxes not
    shown unsafe, and ``n_calibration`` (default: the rest) releases drawn
    inside the candidate region, which certify the default allowed/3.
    Besides, ``n_fresh`` fresh releases (at least 600 usable) measure the
    precision and coverage of every rule; the later rounds and the fresh
    releases have seeds derived from the scene name, never a training seed.

    With ``[uncertainty]`` the robust sVal is picked too (``robust_trials``
    noisy releases per candidate) and added to ``nbins.lp`` / ``nbins.json``.

    ``out`` is locked for the run; a file of ``out`` that is one of the
    scene's inputs is refused before anything is written.  The sampling
    runs on ``executor`` when given, else on a local pool of ``jobs``
    processes."""
    stages = plan_stages(budget, n, n_calibration)
    n = stages.explore1
    check_sampling(n, seed, jobs)
    if record < 0:
        raise InputError(f"--record {record}: must be >= 0")
    if robust_trials <= 0:
        raise InputError(f"--robust-trials {robust_trials}: must be positive")
    if not 0 < precision < 1:
        raise InputError(f"--precision {precision}: must be between 0 and 1")
    if n_fresh < safety_mod.MIN_FRESH:
        raise InputError(f"fresh releases must be >= {safety_mod.MIN_FRESH}")
    out = Path(out) if out is not None else Path("runs") / scene.name
    refuse_overwriting_inputs([("--out", out / f) for f in RUN_FILES], scene.input_files)
    prepare_folder(out)
    with output_lock(out, "--out"):
        return _run_locked(scene, n, seed, jobs, out, record, progress, log, fresh,
                           precision, stages, n_fresh, robust_trials, executor)


#: every file ``run_scene`` writes in its folder
RUN_FILES = ("description.lp", "limits.lp", "dataset.parquet", "dataset.parquet.parts",
             "nbins.lp", "nbins.json", "domain.pddl", "problem.pddl", "rollouts.rrd",
             "states.png", "report.md", "explore.parquet", "explore.parquet.parts",
             "certify.parquet", "certify.parquet.parts", "fresh.parquet",
             "fresh.parquet.parts")


def _run_locked(scene, n, seed, jobs, out, record, progress, log, fresh,
                precision, stages, n_fresh, robust_trials, executor) -> RunResult:
    t0 = time.perf_counter()
    d, files = start_run(scene, out, log)                                  # step 1
    lab = label_dataset(scene, n, seed, jobs, out / "dataset.parquet",    # step 2
                        progress=progress, description=d, fresh=fresh, executor=executor)
    share = "" if lab.start_match is None else f"; starts matching S_init {lab.start_match:.1%}"
    log(f"[2] {lab.n} instances: {lab.desired} desired, {lab.undesired} undesired, "
        f"{lab.unusable} unusable ({lab.seconds:.1f} s){share}"
        + (f"; {lab.redraws} penetrating starts drawn again" if lab.redraws else ""))
    return finish_run(scene, d, lab, out, seed, record=record, log=log, t0=t0, files=files,
                      jobs=jobs, executor=executor, progress=progress, fresh=fresh,
                      precision=precision, budget=stages.budget,
                      n_calibration=stages.certify, n_fresh=n_fresh,
                      robust_trials=robust_trials)


def start_run(scene: Scene, out: Path, log=print) -> tuple[Description, list]:
    """Step 1 and the limits: describe the example, write description.lp and limits.lp
    (``out`` exists and is the caller's to lock)."""
    d = describe(scene, record=True)
    write_description(out / "description.lp", d)
    log(f"[1] S_init = {conjunction(d.s_init)}")
    log(f"    S_goal = {conjunction(d.s_goal)}")
    write_limits(out / "limits.lp", scene, d.limits)
    return d, ["description.lp", "limits.lp"]


def finish_run(scene: Scene, d: Description, lab, out: Path, seed: int, record: int = 20,
               log=print, t0: float | None = None, files: list | None = None, *,
               jobs: int = 2, executor=None, progress=None, fresh: bool = False,
               precision: float = 0.99, n_calibration: int | None = None,
               budget: int | None = None,
               n_fresh: int = DEFAULT_FRESH, robust_trials: int = 200,
               fresh_releases=None) -> RunResult:
    """Steps 3 and 4, the later exploration round and the certification of
    the safe allowed/3, the fresh releases, the validation, recordings and
    report of the labelled dataset ``out/dataset.parquet`` (``lab``: its
    LabelResult, round 1 of the budget's stages).

    ``fresh_releases``: the TrainingData of ``out/fresh.parquet`` when the
    caller labelled them already (seed from FRESH_SALT; a campaign labels
    every pair's at once); else they are labelled here."""
    t0 = time.perf_counter() if t0 is None else t0
    files = list(files or []) + ["dataset.parquet"]

    # step 3
    data = load_training(out / "dataset.parquet")
    model = fit_training(data, source=out / "dataset.parquet")
    stages = plan_stages(budget, lab.n, n_calibration)
    safe = certified_safe(scene, d, data, out, stages, precision, jobs=jobs,
                          executor=executor, progress=progress, fresh=fresh, log=log)
    files += [f for f in ("explore.parquet", "certify.parquet") if (out / f).exists()]
    result = NBinsResult.from_model(model, PARAMETERS, scene.action, scene.object1.name,
                                    scene.object2.name, safe=safe)
    write_result(result, out / "nbins.lp")
    files += ["nbins.lp", "nbins.json"]
    c = safe.certification
    log(f"    certification: {c['draws']} releases inside the candidate region "
        f"({int(np.count_nonzero(safe.rank))} boxes), {c['desired']} desired")
    if c["prefix"]:
        log(f"    default allowed/3: {c['prefix']} of {len(safe.boxes)} boxes certified at "
            f"target {precision:g} (exact lower bound {c['lower']:.4f} over "
            f"{c['certified_draws']} releases, {c['certified_draws'] - c['certified_desired']}"
            f" failures)")
    else:
        log("    default allowed/3: " + nothing_line(c, precision))
    u = result.unit_scale
    sval = np.array(result.int_sval(), dtype=float) / u
    worst = np.array(result.int_worst(), dtype=float) / u
    log("[3] sVal  = " + ", ".join(f"{p}={v:.4g}" for p, v in zip(PARAMETERS, sval)))

    # step 4
    ans_sval, ans_worst = _allowed(result, sval), _allowed(result, worst)
    operator = {}
    if scene.operator is not None:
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
    log(f"[4] sVal allowed: {ans_sval['allowed']} (paper conditions: "
        f"{', '.join(ans_sval['conditions']) or 'none'}); "
        f"worst allowed: {ans_worst['allowed']}")

    # validation in simulation
    validation, special = validate(scene, d, result, seed + 1)
    log(f"    simulated: sVal label {validation.sval_label}, worst label "
        f"{validation.worst_label}, Condition-2 states desired "
        f"{validation.cond2_desired}/{validation.cond2_states}; sVal's start matches "
        f"S_init: {validation.sval_start_matches(d.s_init)}")

    # precision and coverage of allowed on fresh releases
    fresh_seed = derived_seed(scene.name, FRESH_SALT)
    test = fresh_releases if fresh_releases is not None else label_fresh(
        scene, d, n_fresh, fresh_seed, jobs, out / "fresh.parquet", progress, fresh,
        least=safety_mod.MIN_FRESH, executor=executor)
    files.append("fresh.parquet")
    safety = safety_mod.measure(result, np.rint(test.X * u), test.y, seed=fresh_seed)
    result.safety = safety
    write_result(result, out / "nbins.lp")
    problems = safety_mod.run_check(safety, validation, precision,
                                    nothing=None if c["prefix"] else nothing_line(c, precision))
    log(f"    fresh releases: {summary_line(safety)}")
    robust = _robust(scene, d, result, out / "nbins.lp", seed, jobs, log, robust_trials)

    # recordings and renders
    record_file(out / "rollouts.rrd", _recorded(scene, d, data, special, record),
                recording_name=f"qsrsim {scene.name}")
    files.append("rollouts.rrd")
    try:
        shown = [("sVal (suggested)", sval), ("worst", worst)]
        if robust is not None:
            shown.append(("robust sVal", np.array(robust["robust_sval"])))
        render_states(scene, shown, out / "states.png")
        files.append("states.png")
    except Exception as exc:  # a renderer failure must not lose the run
        log(f"    no render: {exc}")

    run = RunResult(out, d, lab, result, validation, files, scene=scene, seed=seed,
                    answers={"sval": ans_sval, "worst": ans_worst}, operator=operator,
                    seconds=time.perf_counter() - t0, robust=robust, safety=safety,
                    problems=problems)
    write_run_report(out / "report.md", run)
    files.append("report.md")
    log(f"wrote {', '.join(files)} to {out}/ in {time.perf_counter() - t0:.1f} s")
    if problems:
        log(f"CHECK FAILED (exit {safety_mod.EXIT_CHECK_FAILED}): " + "; ".join(problems))
    else:
        log("check passed: sVal desired, every Condition-2 state desired, precision of "
            f"the default allowed/3 >= {precision:g}; open {out / 'report.md'} first: "
            "it explains every figure and links the other files")
    return run


def _robust(scene, d, result, results_path, seed, jobs, log, k) -> dict | None:
    """With ``[uncertainty]``: pick the robust sVal and add it to the results."""
    unc = scene.uncertainty
    if unc is None or not (unc.factors or any(unc.noise.values())):
        return None
    from qsrsim.allow.robust import add_robust, robust_json
    from qsrsim.pipeline.robustness import pick_robust
    try:
        robust = robust_json(pick_robust(scene, d, result, k=k, seed=seed, jobs=jobs))
    except InputError as exc:     # no candidate qualifies: the run still finishes
        log(f"    no robust sVal: {exc}")
        return None
    add_robust(results_path, robust)
    for name, which in (("sVal", "sval"), ("robust sVal", "robust_sval")):
        s = robust["success"][which]
        log(f"    {name} under uncertainty: {s['successes']}/{s['trials']} desired, Wilson "
            f"95 % [{s['lower']:.3f}, {s['upper']:.3f}]")
    return robust


def _recorded(scene, d, data, special, k: int) -> list[RolloutItem]:
    """Example, sVal, worst and up to ``k`` training rollouts, half of each label."""
    labels = data.y
    pos = np.flatnonzero(labels == 1)[: (k + 1) // 2]
    neg = np.flatnonzero(labels == 0)[: k // 2]
    picked = sorted(np.concatenate([pos, neg]).astype(int).tolist())[:k]
    train = simulate_states(scene, data.X[picked], record=True) if picked else []
    described = describe_rollouts(scene, d, train) if train else []
    items = [RolloutItem("example", scene, d.model, d.rollout, d.s_init, d.s_goal, 1,
                         updated=False)]
    for name, _, rollout, (ih, fh, lab) in special:
        items.append(RolloutItem(name, scene, d.model, rollout, ih, fh, lab))
    for row, rollout, (ih, fh, lab) in zip(picked, train, described):
        items.append(RolloutItem(f"train_{int(data.instances[row]):05d}", scene, d.model,
                                 rollout, ih, fh, lab))
    return items
