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
from qsrsim.allow.robust import add_robust, robust_json
from qsrsim.core.errors import InputError
from qsrsim.core.params import PARAMETERS
from qsrsim.core.util import output_lock, prepare_folder, refuse_overwriting_inputs
from qsrsim.describe.example import Description, conjunction, describe
from qsrsim.learn.result_files import write_result
from qsrsim.learn.result_format import NBinsResult
from qsrsim.pipeline import safety as safety_mod
from qsrsim.pipeline.fitting import fit_training
from qsrsim.pipeline.robustness import pick_robust
from qsrsim.pipeline.rollouts import record_and_render, shown_states
from qsrsim.pipeline.seeds import derived_seed
from qsrsim.pipeline.stages import certified_safe, nothing_line, plan_stages
from qsrsim.pipeline.validation import Validation, validate
from qsrsim.present.run_report import write_description, write_limits, write_run_report
from qsrsim.present.safety_section import summary_line
from qsrsim.sample.dataset import load_training
from qsrsim.sample.dataset_run import check_sampling
from qsrsim.sample.limits import Limits, compute_limits
from qsrsim.sample.sampling import Sampling, label_dataset
from qsrsim.world.model import Scene

FRESH_SALT = "qsrsim-run-fresh"
DEFAULT_FRESH = 1000
"""Fresh releases labelled by ``qsrsim run`` to measure ``allowed`` (>= 600 usable)."""


@dataclass(frozen=True)
class RunSettings:
    """The numbers and switches of one run: what :func:`run_scene`'s keywords
    set, handed down as one record.

    ``n``, ``budget`` and ``n_calibration`` are the stages of
    :func:`qsrsim.pipeline.stages.plan_stages` (``None``: its defaults);
    ``sampling`` says how the releases are simulated and labelled (jobs,
    executor, progress bar, fresh start) and where the run's lines go
    (its ``log``)."""

    n: int | None = None
    seed: int = 0
    budget: int | None = None
    n_calibration: int | None = None
    precision: float = 0.99
    n_fresh: int = DEFAULT_FRESH
    robust_trials: int = 200
    record: int = 20
    sampling: Sampling = field(default_factory=lambda: Sampling(2))


def label_fresh(scene, d, n: int, seed: int, jobs: int, path: Path, progress=None,
                fresh: bool = False, least: int = 0, executor=None, limits=None):
    """Label ``n`` releases of ``seed`` into ``path`` (more while fewer than
    ``least`` are usable, up to 3 n); their TrainingData.  ``limits``: those
    of ``d`` when the caller has them (else derived again)."""
    total = n
    while True:
        label_dataset(scene, total, seed, jobs, path, progress=progress, description=d,
                      fresh=fresh, keep_extra=True, executor=executor, limits=limits)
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
    """The :class:`qsrsim.sample.dataset_run.LabelResult` of step 2."""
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
    """Precision and coverage of every rule on the fresh releases
    (:mod:`qsrsim.pipeline.safety`)."""
    problems: list = field(default_factory=list)
    """Why the run failed its own check (empty: passed; ``qsrsim run`` exits 3 otherwise)."""
    limits: Limits | None = None
    """The step-2 limits of ``limits.lp`` (the report's step-2 table)."""


def run_scene(scene: Scene, n: int | None = None, seed: int = 0, jobs: int = 2,
              out: Path | None = None, record: int = 20, progress: bool | None = None,
              log=print, fresh: bool = False, precision: float = 0.99,
              n_calibration: int | None = None, n_fresh: int = DEFAULT_FRESH,
              robust_trials: int = 200, executor=None,
              budget: int | None = None) -> RunResult:
    """Steps 1-4 on ``scene``; artefacts under ``out`` (default runs/<scene>).

    ``budget`` simulations (default 6000, or 2 n) go to exploration and
    certification (:func:`qsrsim.pipeline.stages.plan_stages`): ``n``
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
    settings = RunSettings(n=stages.explore1, seed=seed, budget=stages.budget,
                           n_calibration=stages.certify, precision=precision,
                           n_fresh=n_fresh, robust_trials=robust_trials, record=record,
                           sampling=Sampling(jobs, executor=executor, progress=progress,
                                             fresh=fresh, log=log))
    check_settings(settings)
    out = Path(out) if out is not None else Path("runs") / scene.name
    refuse_overwriting_inputs([("--out", out / f) for f in RUN_FILES], scene.input_files)
    prepare_folder(out)
    with output_lock(out, "--out"):
        return _run_locked(scene, out, settings)


def check_settings(s: RunSettings) -> None:
    """Refuse settings a run cannot use (:class:`InputError`), before anything runs."""
    check_sampling(s.n, s.seed, s.sampling.jobs)
    if s.record < 0:
        raise InputError(f"--record {s.record}: must be >= 0")
    if s.robust_trials <= 0:
        raise InputError(f"--robust-trials {s.robust_trials}: must be positive")
    if not 0 < s.precision < 1:
        raise InputError(f"--precision {s.precision}: must be between 0 and 1")
    if s.n_fresh < safety_mod.MIN_FRESH:
        raise InputError(f"fresh releases must be >= {safety_mod.MIN_FRESH}")


#: every file ``run_scene`` writes in its folder
RUN_FILES = ("description.lp", "limits.lp", "dataset.parquet", "dataset.parquet.parts",
             "nbins.lp", "nbins.json", "domain.pddl", "problem.pddl", "rollouts.rrd",
             "states.png", "report.md", "explore.parquet", "explore.parquet.parts",
             "certify.parquet", "certify.parquet.parts", "fresh.parquet",
             "fresh.parquet.parts")


def _run_locked(scene: Scene, out: Path, s: RunSettings) -> RunResult:
    """Steps 1 and 2 (round 1 of the stages) in the locked ``out``, then the rest."""
    t0 = time.perf_counter()
    d, limits, files = start_run(scene, out, s.sampling.log)                     # step 1
    lab = label_dataset(scene, s.n, s.seed, s.sampling, out / "dataset.parquet",  # step 2
                        description=d, limits=limits)
    share = "" if lab.start_match is None else f"; starts matching S_init {lab.start_match:.1%}"
    s.sampling.log(f"[2] {lab.n} instances: {lab.desired} desired, {lab.undesired} undesired, "
          f"{lab.unusable} unusable ({lab.seconds:.1f} s){share}"
          + (f"; {lab.redraws} penetrating starts drawn again" if lab.redraws else ""))
    return finish_run(scene, d, limits, lab, out, s, t0=t0, files=files)


def start_run(scene: Scene, out: Path, log=print) -> tuple[Description, Limits, list]:
    """Step 1 and the limits: describe the example, derive its step-2 limits,
    write description.lp and limits.lp (``out`` exists and is the caller's
    to lock); the description, the limits and the names of the files."""
    d = describe(scene, record=True)
    write_description(out / "description.lp", d)
    log(f"[1] S_init = {conjunction(d.s_init)}")
    log(f"    S_goal = {conjunction(d.s_goal)}")
    limits = compute_limits(d)
    write_limits(out / "limits.lp", scene, limits)
    return d, limits, ["description.lp", "limits.lp"]


def finish_run(scene: Scene, d: Description, limits: Limits, lab, out: Path,
               settings: RunSettings, t0: float | None = None, files: list | None = None,
               fresh_releases=None) -> RunResult:
    """Steps 3 and 4, the later exploration round and the certification of
    the safe allowed/3, the fresh releases, the validation, recordings and
    report of the labelled dataset ``out/dataset.parquet`` (``lab``: its
    LabelResult, round 1 of the budget's stages; ``limits``: the step-2
    limits of :func:`start_run`).

    ``fresh_releases``: the TrainingData of ``out/fresh.parquet`` when the
    caller labelled them already (seed from FRESH_SALT; a campaign labels
    every pair's at once); else they are labelled here."""
    s, log = settings, settings.sampling.log
    t0 = time.perf_counter() if t0 is None else t0
    files = list(files or []) + ["dataset.parquet"]
    data, result, c = _fit_and_certify(scene, d, limits, lab, out, s, files)  # step 3
    u = result.unit_scale
    sval = np.array(result.int_sval(), dtype=float) / u
    worst = np.array(result.int_worst(), dtype=float) / u
    log("[3] sVal  = " + ", ".join(f"{p}={v:.4g}" for p, v in zip(PARAMETERS, sval)))
    answers = {"sval": _allowed(result, sval), "worst": _allowed(result, worst)}  # step 4
    operator = _edit_operator(scene, out, answers["sval"], files)
    log(f"[4] sVal allowed: {answers['sval']['allowed']} (paper conditions: "
        f"{', '.join(answers['sval']['conditions']) or 'none'}); "
        f"worst allowed: {answers['worst']['allowed']}")
    validation, special = _validate(scene, d, result, s)
    safety, problems = _measure_fresh(scene, d, limits, result, out, s, files, validation,
                                      c, fresh_releases)
    robust = _robust(scene, d, result, out / "nbins.lp", s)
    record_and_render(scene, d, data, special, out, s.record, files,
                      shown_states(sval, worst, robust), log)
    run = RunResult(out, d, lab, result, validation, files, scene=scene, seed=s.seed,
                    answers=answers, operator=operator, seconds=time.perf_counter() - t0,
                    robust=robust, safety=safety, problems=problems, limits=limits)
    write_run_report(out / "report.md", run)
    files.append("report.md")
    _log_outcome(run, s, t0)
    return run


def _fit_and_certify(scene: Scene, d: Description, limits: Limits, lab, out: Path,
                     s: RunSettings, files: list):
    """Step 3: N-Bins on round 1 and the certified safe boxes of the later
    rounds, written to nbins.lp / nbins.json; the training data, the result
    and the certification's figures."""
    data = load_training(out / "dataset.parquet")
    model = fit_training(data, source=out / "dataset.parquet")
    stages = plan_stages(s.budget, lab.n, s.n_calibration)
    log = s.sampling.log
    safe = certified_safe(scene, d, limits, data, out, stages, s.precision, s.sampling)
    files += [f for f in ("explore.parquet", "certify.parquet") if (out / f).exists()]
    result = NBinsResult.from_model(model, PARAMETERS, scene.action, scene.object1.name,
                                    scene.object2.name, safe=safe)
    write_result(result, out / "nbins.lp")
    files += ["nbins.lp", "nbins.json"]
    c = safe.certification
    proposer = (safe.calibration or {}).get("proposal", {}).get("proposer", "?")
    log(f"    certification: {c['draws']} releases inside the candidate region "
        f"({int(np.count_nonzero(safe.rank))} boxes, proposed by the {proposer} proposer), "
        f"{c['desired']} desired")
    if c["prefix"]:
        log(f"    default allowed/3: {c['prefix']} of {len(safe.boxes)} boxes certified at "
            f"target {s.precision:g} (exact lower bound {c['lower']:.4f} over "
            f"{c['certified_draws']} releases, {c['certified_draws'] - c['certified_desired']}"
            f" failures)")
    else:
        log("    default allowed/3: " + nothing_line(c, s.precision))
    return data, result, c


def _edit_operator(scene: Scene, out: Path, ans_sval: dict, files: list) -> dict:
    """Step 4 in PDDL: the scene's operator with the allowed precondition and,
    with a problem, the problem with sVal's ``allowed`` fact and its plan."""
    operator = {}
    if scene.operator is None:
        return operator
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
    return operator


def _validate(scene: Scene, d: Description, result, s: RunSettings):
    """The validation in simulation, logged; its Validation and special rollouts."""
    validation, special = validate(scene, d, result, s.seed + 1)
    s.sampling.log(f"    simulated: sVal label {validation.sval_label}, worst label "
                   f"{validation.worst_label}, Condition-2 states desired "
                   f"{validation.cond2_desired}/{validation.cond2_states}; sVal's start "
                   f"matches S_init: {validation.sval_start_matches(d.s_init)}")
    return validation, special


def _measure_fresh(scene: Scene, d: Description, limits: Limits, result, out: Path,
                   s: RunSettings, files: list, validation: Validation, c: dict,
                   fresh_releases):
    """Precision and coverage of allowed on the fresh releases (labelled here
    unless given), added to the results; the figures and the check's problems."""
    fresh_seed = derived_seed(scene.name, FRESH_SALT)
    how = s.sampling
    test = fresh_releases if fresh_releases is not None else label_fresh(
        scene, d, s.n_fresh, fresh_seed, how.jobs, out / "fresh.parquet", how.progress,
        how.fresh, least=safety_mod.MIN_FRESH, executor=how.executor, limits=limits)
    files.append("fresh.parquet")
    safety = safety_mod.measure(result, np.rint(test.X * result.unit_scale), test.y,
                                seed=fresh_seed)
    result.safety = safety
    write_result(result, out / "nbins.lp")
    problems = safety_mod.run_check(safety, validation, s.precision,
                                    nothing=None if c["prefix"] else nothing_line(c, s.precision))
    how.log(f"    fresh releases: {summary_line(safety)}")
    return safety, problems


def _log_outcome(run: RunResult, s: RunSettings, t0: float) -> None:
    """The closing lines: the files written and the run's own check."""
    out, log = run.out, s.sampling.log
    log(f"wrote {', '.join(run.files)} to {out}/ in {time.perf_counter() - t0:.1f} s")
    if run.problems:
        log(f"CHECK FAILED (exit {safety_mod.EXIT_CHECK_FAILED}): " + "; ".join(run.problems))
    else:
        log("check passed: sVal desired, every Condition-2 state desired, precision of "
            f"the default allowed/3 >= {s.precision:g}; open {out / 'report.md'} first: "
            "it explains every figure and links the other files")


def _robust(scene: Scene, d: Description, result, results_path: Path,
            s: RunSettings) -> dict | None:
    """With ``[uncertainty]``: pick the robust sVal (``s.robust_trials``
    noisy releases per candidate, seed ``s.seed``) and add it to the results."""
    unc, log = scene.uncertainty, s.sampling.log
    if unc is None or not (unc.factors or any(unc.noise.values())):
        return None
    try:
        robust = robust_json(pick_robust(scene, d, result, k=s.robust_trials, seed=s.seed,
                                         jobs=s.sampling.jobs))
    except InputError as exc:     # no candidate qualifies: the run still finishes
        log(f"    no robust sVal: {exc}")
        return None
    add_robust(results_path, robust)
    for name, which in (("sVal", "sval"), ("robust sVal", "robust_sval")):
        rate = robust["success"][which]
        log(f"    {name} under uncertainty: {rate['successes']}/{rate['trials']} desired, "
            f"Wilson 95 % [{rate['lower']:.3f}, {rate['upper']:.3f}]")
    return robust
