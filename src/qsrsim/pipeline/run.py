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
from qsrsim.learn.results import fit_training, write_results
from qsrsim.pipeline.validation import Validation, simulate_states, validate
from qsrsim.present.record import RolloutItem, record_file
from qsrsim.present.render import render_states
from qsrsim.present.report import write_description, write_limits, write_run_report
from qsrsim.sample.dataset import load_training
from qsrsim.sample.label import check_sampling, describe_rollouts, label_dataset
from qsrsim.world.scene import Scene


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


def run_scene(scene: Scene, n: int = 3000, seed: int = 0, jobs: int = 2,
              out: Path | None = None, record: int = 20, progress: bool | None = None,
              log=print, fresh: bool = False, executor=None) -> RunResult:
    """Steps 1-4 on ``scene``; artefacts under ``out`` (default runs/<scene>).

    ``out`` is locked for the run; a file of ``out`` that is one of the
    scene's inputs is refused before anything is written.  The sampling
    runs on ``executor`` when given, else on a local pool of ``jobs``
    processes."""
    check_sampling(n, seed, jobs)
    if record < 0:
        raise InputError(f"--record {record}: must be >= 0")
    out = Path(out) if out is not None else Path("runs") / scene.name
    refuse_overwriting_inputs([("--out", out / f) for f in RUN_FILES], scene.input_files)
    prepare_folder(out)
    with output_lock(out, "--out"):
        return _run_locked(scene, n, seed, jobs, out, record, progress, log, fresh, executor)


#: every file ``run_scene`` writes in its folder
RUN_FILES = ("description.lp", "limits.lp", "dataset.parquet", "dataset.parquet.parts",
             "nbins.lp", "nbins.json", "domain.pddl", "problem.pddl", "rollouts.rrd",
             "states.png", "report.md")


def _run_locked(scene, n, seed, jobs, out, record, progress, log, fresh,
                executor) -> RunResult:
    t0 = time.perf_counter()
    d, files = start_run(scene, out, log)                                  # step 1
    lab = label_dataset(scene, n, seed, jobs, out / "dataset.parquet",    # step 2
                        progress=progress, description=d, fresh=fresh, executor=executor)
    log(f"[2] {lab.n} instances: {lab.desired} desired, {lab.undesired} undesired, "
        f"{lab.unusable} unusable ({lab.seconds:.1f} s)")
    return finish_run(scene, d, lab, out, seed, record=record, log=log, t0=t0, files=files)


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
               log=print, t0: float | None = None, files: list | None = None) -> RunResult:
    """Steps 3 and 4, the validation, recordings and report of the labelled
    dataset ``out/dataset.parquet`` (``lab``: its LabelResult)."""
    t0 = time.perf_counter() if t0 is None else t0
    files = list(files or []) + ["dataset.parquet"]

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
    record_file(out / "rollouts.rrd", _recorded(scene, d, data, special, record),
                recording_name=f"qsrsim {scene.name}")
    files.append("rollouts.rrd")
    try:
        render_states(scene, [("sVal (suggested)", sval), ("worst", worst)], out / "states.png")
        files.append("states.png")
    except Exception as exc:  # a renderer failure must not lose the run
        log(f"    no render: {exc}")

    run = RunResult(out, d, lab, result, validation, files, scene=scene, seed=seed,
                    answers={"sval": ans_sval, "worst": ans_worst}, operator=operator,
                    seconds=time.perf_counter() - t0)
    write_run_report(out / "report.md", run)
    files.append("report.md")
    log(f"wrote {', '.join(files)} to {out}/ in {time.perf_counter() - t0:.1f} s")
    log(f"open {out / 'report.md'} first: it explains every figure and links the other files")
    return run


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
