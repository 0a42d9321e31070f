"""Plans of several releases (issue 23): plan in PDDL, learn each step in
the world the earlier steps leave, replan when a step has no allowed
release, verify the plan in one world.

Worlds.  A world is the task's world plus the objects placed so far, in
order, each at its rest pose rounded to the vocabulary's units (mm, mrad);
its digest (:func:`world_digest`) names it, ``w_`` and 12 hex digits, in
ASP (the action term ``release(w_...)`` of ``allowed/3``) and in PDDL (a
``world`` object).  The world a step meets is built from those rounded
poses, so a world is exactly what its digest says.

Learning.  A pair (object, target) is learnt in a world as ``qsrsim run
--budget`` learns a scene: the example (in the world without the added
objects) gives S_init and S_goal, releases over the limits and inside the
boxes not shown unsafe explore, releases inside the candidate region
certify the default allowed/3 at ``--precision``.  The earlier objects are
dynamic bodies in the sampling world; a release is desired only when they
still hold their goal atoms (``logic/labels.lp``).  Everything a pair
learnt lives in ``DIR/worlds/w_<digest>/<object>_<target>/`` with a
``pair.json`` that later steps, replans and runs reuse.

Planning.  :func:`write_problem` writes the PDDL problem: one world object
per sequence of placements (known worlds by digest, the others ``u<k>``),
``(after ?w ?o ?v)`` facts, and ``(allowed ?o ?s ?w)`` where the pair was
learnt allowed there or is not learnt yet (optimistic); pyperplan searches
it.  A step with no allowed release removes that fact and the task is
planned again, so the planner chooses another order.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import logging
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from qsrsim.core.errors import InputError
from qsrsim.core.params import PARAMETERS, PLAN_BUDGET, PLAN_TARGET, UNIT_SCALE
from qsrsim.core.util import output_lock, prepare_folder, stream_seed, write_text_atomic
from qsrsim.world.scene import Placed

#: exit status when no order reaches the goal or the verification misses its target
EXIT_FAILED = 3
#: default verification target (met by 49 successes of 50) and budget of one
#: pair's learning (simulations: explore and certify)
DEFAULT_TARGET, DEFAULT_BUDGET = PLAN_TARGET, PLAN_BUDGET
#: objects a task may place at most (the planner's worlds grow as n!)
MAX_OBJECTS = 5
#: replanning rounds at most
MAX_ROUNDS = 50
_PAIR_FORMAT = 1

PLAN_DOMAIN = """\
; qsrsim plan: the release domain (scenes/release.pddl) with the world the
; releases meet.  A world is the task's world plus the objects placed so
; far (in order, at their rest poses); (allowed ?o ?s ?w) holds where the
; learnt allowed/3 of releasing ?o over ?s in world ?w is allowed (or where
; that pair was not learnt yet: the planner is optimistic about worlds it
; has not met).  `on` stands for "in" for a container, as in release.pddl.
(define (domain plan-release)
  (:requirements :strips :typing)
  (:types movable surface world - object)
  (:predicates
    (hand-empty)                                  ; the hand holds nothing
    (waiting ?o - movable)                        ; ?o waits to be placed
    (holding ?o - movable)                        ; the hand holds ?o
    (above ?o - movable ?s - surface)             ; the held ?o is over ?s
    (target ?o - movable ?s - surface)            ; ?o goes onto (into) ?s
    (on ?o - movable ?s - surface)                ; ?o rests on (in) ?s
    (current ?w - world)                          ; the world is ?w now
    (after ?w - world ?o - movable ?v - world)    ; placing ?o in ?w makes ?v
    (allowed ?o - movable ?s - surface ?w - world) ; learnt: release allowed in ?w
  )
  (:action pick-up
    :parameters (?o - movable)
    :precondition (and (hand-empty) (waiting ?o))
    :effect (and (holding ?o) (not (hand-empty)) (not (waiting ?o))))
  (:action move-above
    :parameters (?o - movable ?s - surface)
    :precondition (and (holding ?o) (target ?o ?s))
    :effect (and (above ?o ?s)))
  (:action release
    :parameters (?o - movable ?s - surface ?w - world ?v - world)
    :precondition (and (holding ?o) (above ?o ?s) (current ?w) (after ?w ?o ?v)
                       (allowed ?o ?s ?w))
    :effect (and (on ?o ?s) (hand-empty) (current ?v)
                 (not (holding ?o)) (not (above ?o ?s)) (not (current ?w))))
)
"""


# ----------------------------------------------------------------------
# worlds

def round_pose(state) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """A rest pose in the vocabulary's units: position (mm), Euler angles (mrad)."""
    from qsrsim.world.geometry import matrix_to_euler, quat_to_matrix
    pos = tuple(int(round(v * UNIT_SCALE)) for v in state.position)
    rpy = matrix_to_euler(quat_to_matrix(state.orientation))
    return pos, tuple(int(round(v * UNIT_SCALE)) for v in rpy)


def world_digest(task, placed: list[tuple[str, tuple, tuple]]) -> str:
    """The digest (12 hex) of the task's world with ``placed`` = [(object,
    position mm, euler mrad), ...] in placement order."""
    h = hashlib.sha256(task.digest.encode())
    for name, pos, rpy in placed:
        h.update(f"|{name}:{','.join(map(str, pos))}:{','.join(map(str, rpy))}".encode())
    return h.hexdigest()[:12]


def world_name(digest: str) -> str:
    return f"w_{digest}"


def placed_items(task, placed) -> tuple[Placed, ...]:
    """The :class:`Placed` objects of a world (rounded poses, own models)."""
    from qsrsim.describe import schema
    from qsrsim.world.geometry import euler_to_quat
    from qsrsim.world.measure import SceneModel
    out = []
    for name, pos, rpy in placed:
        scene = task.pair_scene(name)
        model = SceneModel.from_scene(scene)
        goal = tuple((g.aspect, g.text) for g in task.goals_of(name))
        out.append(Placed(body=task.obj(name).body,
                          position=tuple(v / UNIT_SCALE for v in pos),
                          orientation=tuple(float(q) for q in
                                            euler_to_quat([v / UNIT_SCALE for v in rpy])),
                          model=model, facts=schema.scene_facts(model), goal=goal,
                          consts=dict(scene.consts)))
    return tuple(out)


# ----------------------------------------------------------------------
# one pair in one world

@dataclass
class PairKnowledge:
    """What learning a pair in a world gave (``pair.json``)."""

    world: str                    # digest
    object1: str
    object2: str
    allowed: bool                 # some release certified and the chosen one allowed
    reason: str = ""              # why not allowed / why the step failed
    state: list | None = None     # the chosen release (SI)
    chosen_by: str = ""
    label: int | None = None      # the chosen release simulated in the world, in ASP
    final: dict = field(default_factory=dict)   # its final holds
    after: list = field(default_factory=list)   # [(object, pos mm, rpy mrad)] of the next world
    certified_boxes: int = 0
    certified_draws: int = 0
    certified_failures: int = 0
    lower: float = 0.0
    releases: int = 0             # simulations spent
    desired: int = 0              # desired releases among the exploration round 1
    explored: int = 0
    seconds: float = 0.0
    key: dict = field(default_factory=dict)

    @property
    def usable(self) -> bool:
        """Allowed, and the chosen release reached the goal in the world."""
        return self.allowed and self.label == 1

    @property
    def folder_name(self) -> str:
        return f"{world_name(self.world)}/{self.object1}_{self.object2}"


def _pair_key(task, world: str, name: str, budget: int, precision: float, seed: int) -> dict:
    from qsrsim.describe.vocabulary import vocabulary_hash
    import qsrsim
    return {"format": _PAIR_FORMAT, "task": task.digest, "world": world, "object": name,
            "budget": budget, "precision": precision, "seed": seed,
            "vocabulary": vocabulary_hash(), "version": qsrsim.__version__}


def _box_middle(sb, k: int) -> np.ndarray:
    """The middle of the first ranked box (12 parameters, integer units)."""
    from qsrsim.learn.certify import Region
    order = Region(sb, np.asarray(sb.rank)).order
    box = np.asarray(sb.boxes[int(order[0])], dtype=float)[:len(PARAMETERS)]
    lim = np.asarray(sb.limits, dtype=float)[:len(PARAMETERS)]
    lo, hi = np.maximum(box[:, 0], lim[:, 0]), np.minimum(box[:, 1], lim[:, 1])
    return np.rint((lo + hi) / 2)


def choose_state(result, folder: Path) -> tuple[np.ndarray | None, str]:
    """A certified release state: the middle of the best certified box when
    ``allowed/3`` (clingo) allows it, else the desired certification release
    nearest to it that is allowed.  (None, why) when none is."""
    from qsrsim.allow.query import query
    from qsrsim.learn.certify import Region
    from qsrsim.sample.dataset import load_training
    sb = result.safe_model()
    c = sb.certification or {}
    k = int(c.get("prefix") or 0)
    if not k:
        return None, "nothing certified"

    def allowed(v) -> bool:
        return query(result, {p: int(x) for p, x in zip(PARAMETERS, v)})["allowed"]

    mid = _box_middle(sb, k)
    if allowed(mid):
        return mid / UNIT_SCALE, "middle of the best certified box"
    data = load_training(folder / "certify.parquet")
    X = np.rint(data.X * UNIT_SCALE)
    order = Region(sb, np.asarray(sb.rank)).order[:k]
    inside = np.isin(sb.box_of(X), order) & (data.y == 1)
    span = np.maximum(np.ptp(np.asarray(sb.limits, dtype=float)[:len(PARAMETERS)], axis=1), 1)
    for i in np.argsort(np.abs((X - mid) / span).sum(axis=1), kind="stable"):
        if inside[i] and allowed(X[i]):
            return X[i] / UNIT_SCALE, "desired certification release nearest the best box's middle"
    return None, "no certified release is allowed"


def describe_step(scene, d, rollout) -> tuple[int | None, dict, list[str]]:
    """The chosen release simulated in its world, described and labelled in
    ASP (the labelling rules, the earlier objects' goal atoms included):
    (label, final holds, earlier objects it left without their goal)."""
    from qsrsim.core import asp
    from qsrsim.describe import schema
    from qsrsim.describe.example import holds_by_state
    from qsrsim.describe.vocabulary import LABEL_FILES
    from qsrsim.sample.kept import kept_facts
    from qsrsim.sample.labelling import Simulated, label_facts
    if not rollout.ok:
        return None, {}, []
    kept = kept_facts(scene, [rollout], 0).get(0, "")
    res = [Simulated(0, rollout.reason, rollout.steps, rollout.settled,
                     schema.state_facts(schema.term_final(0), d.model, rollout.final) + kept)]
    shown = asp.solve(asp.encoding_paths(LABEL_FILES, scene.logic),
                      d.label_base() + label_facts(scene, res), scene.consts)
    labels = [s.arguments[1].number for s in asp.atoms(shown, "label", 2)]
    broken = sorted(str(s.arguments[1]) for s in asp.atoms(shown, "kept_broken", 2))
    return (labels[0] if labels else None), holds_by_state(shown).get("final(0)", {}), broken


def learn_pair(task, name: str, placed: list, out: Path, *, budget: int, precision: float,
               seed: int, jobs: int, executor, log) -> PairKnowledge:
    """Learn releasing ``name`` over its target in the world of ``placed``
    (or read what an earlier run learnt there)."""
    from qsrsim.describe.example import describe
    from qsrsim.learn.results import NBinsResult, fit_training, write_result
    from qsrsim.pipeline.certify import certified_safe, nothing_line, plan_stages
    from qsrsim.present.report import write_description
    from qsrsim.sample.dataset import load_training
    from qsrsim.sample.label import label_dataset
    from qsrsim.world.sim import Simulator

    digest = world_digest(task, placed)
    target = task.obj(name).target
    folder = out / "worlds" / world_name(digest) / f"{name}_{target}"
    key = _pair_key(task, digest, name, budget, precision, seed)
    cached = folder / "pair.json"
    if cached.exists():
        try:
            raw = json.loads(cached.read_text())
            if raw.get("key") == key:
                kn = PairKnowledge(**raw)
                log(f"    {name} -> {target} in {world_name(digest)}: learnt before "
                    f"({'allowed' if kn.allowed else 'refused'}; {folder.relative_to(out)})")
                return kn
        except (ValueError, TypeError):
            pass                # a damaged cache is learnt again
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    items = placed_items(task, placed)
    scene = task.pair_scene(name, items, world_digest=hashlib.sha256(
        (task.digest + digest).encode()).hexdigest())
    d = describe(scene)
    write_description(folder / "description.lp", d)
    stages = plan_stages(budget, None, None)
    kn = PairKnowledge(world=digest, object1=name, object2=target, allowed=False, key=key)
    quiet = (lambda *a, **k: None)
    lab = label_dataset(scene, stages.explore1, seed, jobs, folder / "dataset.parquet",
                        progress=False, description=d, executor=executor)
    data = load_training(folder / "dataset.parquet")
    kn.explored, kn.desired = int(len(data.y)), int(np.sum(data.y == 1))
    kn.releases = lab.n
    action = f"{task.action}({world_name(digest)})"
    if kn.desired == 0 or kn.desired == kn.explored:
        kn.reason = (f"none of {kn.explored} releases over the limits was desired"
                     if kn.desired == 0 else
                     f"all {kn.explored} releases over the limits were desired; the box "
                     "model needs both outcomes (raise --budget)")
        result = None
    else:
        model = fit_training(data, source=folder / "dataset.parquet")
        safe = certified_safe(scene, d, data, folder, stages, precision, jobs=jobs,
                              executor=executor, progress=False, log=quiet)
        result = NBinsResult.from_model(model, PARAMETERS, action, name, target, safe=safe)
        write_result(result, folder / "nbins.lp")
        c = safe.certification
        kn.releases = stages.budget
        kn.certified_boxes = int(c["prefix"])
        kn.certified_draws = int(c.get("certified_draws") or 0)
        kn.certified_failures = kn.certified_draws - int(c.get("certified_desired") or 0)
        kn.lower = float(c.get("lower") or 0.0)
        if not c["prefix"]:
            kn.reason = nothing_line(c, precision)
        else:
            state, how = choose_state(result, folder)
            if state is None:
                kn.reason = how
            else:
                kn.allowed, kn.state, kn.chosen_by = True, [float(v) for v in state], how
    if kn.allowed:
        sim = Simulator(scene, updated=True)
        try:
            rollout = sim.release(np.asarray(kn.state))
        finally:
            sim.close()
        label, final, broken = describe_step(scene, d, rollout)
        kn.label, kn.final = label, final
        if label != 1:
            what = (f"it left {', '.join(broken)} without its goal" if broken else
                    f"it ended {final.get('p1', rollout.reason or 'undescribed')}")
            kn.reason = f"the chosen release simulated in this world is undesired: {what}"
        else:
            moved = [(n, *round_pose(s)) for (n, _, _), s in zip(placed, rollout.others)]
            kn.after = [list(map(_listify, t)) for t in moved + [(name, *round_pose(rollout.final))]]
    kn.seconds = time.perf_counter() - t0
    write_text_atomic(cached, json.dumps(asdict(kn), indent=1) + "\n")
    _log_pair(kn, log)
    return kn


def _listify(v):
    return list(v) if isinstance(v, tuple) else v


# ----------------------------------------------------------------------
# PDDL

def _prefixes(names: list[str]):
    for k in range(len(names) + 1):
        yield from itertools.permutations(names, k)


def write_problem(task, worlds: dict, knowledge: dict, path: Path) -> dict:
    """The PDDL problem of the task given what is known; returns {world
    object: prefix}.  ``worlds``: {prefix: digest} of the worlds met;
    ``knowledge``: {(digest, object): PairKnowledge}."""
    from qsrsim.allow.pddl import add_init_facts
    names = [o.body.name for o in task.objects]
    wname: dict[tuple, str] = {}
    unknown = 0
    for pre in _prefixes(names):
        if pre in worlds:
            wname[pre] = world_name(worlds[pre])
        else:
            unknown += 1
            wname[pre] = f"u{unknown}"
    facts = []
    for pre, w in wname.items():
        for o in names:
            if o in pre:
                continue
            facts.append(("after", w, o, wname[pre + (o,)]))
            kn = knowledge.get((worlds.get(pre), o)) if pre in worlds else None
            if kn is None or kn.usable:
                facts.append(("allowed", o, task.obj(o).target, w))
    surfaces = sorted({o.target for o in task.objects})
    objs = ("\n    ".join([" ".join(names) + " - movable", " ".join(surfaces) + " - surface",
                           " ".join(wname.values()) + " - world"]))
    init = ["(hand-empty)", f"(current {wname[()]})"]
    init += [f"(waiting {o})" for o in names]
    init += [f"(target {o.body.name} {o.target})" for o in task.objects]
    goal = " ".join(f"(on {o.body.name} {o.target})" for o in task.objects)
    text = (f"; qsrsim plan {task.path.name}: worlds w_<digest> are met, u<k> not yet\n"
            f"(define (problem {task.name})\n  (:domain plan-release)\n"
            f"  (:objects\n    {objs})\n  (:init\n    " + "\n    ".join(init) + ")\n"
            f"  (:goal (and {goal})))\n")
    text = add_init_facts(text, facts, source=str(path))
    write_text_atomic(path, text)
    return {w: pre for pre, w in wname.items()}


def find_plan(domain: Path, problem: Path) -> list[tuple[str, ...]] | None:
    """pyperplan's breadth-first plan as tuples of words, or None.

    pyperplan grounds through sets, whose order follows Python's string
    hashing (another in every process); the ground operators are sorted
    by name before the search, so the same problem gives the same plan in
    every process: among the shortest plans, the first in that order.
    """
    from pyperplan.planner import _ground, _parse
    from pyperplan.search import breadth_first_search
    logging.disable(logging.CRITICAL)
    try:
        task = _ground(_parse(str(domain), str(problem)))
        task.operators = sorted(task.operators, key=lambda op: op.name)
        found = breadth_first_search(task)
    finally:
        logging.disable(logging.NOTSET)
    if found is None:
        return None
    return [tuple(op.name.strip("()").split()) for op in found]


# ----------------------------------------------------------------------
# the whole command

@dataclass
class Attempt:
    """One order the planner proposed and how far its execution got."""

    order: list
    reached: int                  # steps executed
    stopped: str = ""             # why it stopped ("" = reached the goal)
    world: str = ""               # the world of the step that stopped it


@dataclass
class PlanResult:
    out: Path
    attempts: list
    plan: list | None             # the final order (objects)
    actions: list | None          # the PDDL plan
    steps: list = field(default_factory=list)   # PairKnowledge of each step
    worlds: dict = field(default_factory=dict)  # digest -> [placed ...]
    verification: dict | None = None
    files: list = field(default_factory=list)
    problems: list = field(default_factory=list)
    seconds: float = 0.0

    @property
    def exit_status(self) -> int:
        return EXIT_FAILED if self.problems else 0


PLAN_FILES = ("domain.pddl", "problem.pddl", "plan.json", "plan.txt", "kb.lp", "report.md",
              "plan.rrd")


def plan_task(task, out: Path, *, seed: int = 0, budget: int = DEFAULT_BUDGET,
              precision: float = 0.99, jobs: int = 2, executor=None, k: int | None = None,
              target: float = DEFAULT_TARGET, log=print) -> PlanResult:
    """``qsrsim plan``: plan, learn per world, replan, verify; artefacts in ``out``."""
    from qsrsim.core.util import refuse_overwriting_inputs
    if len(task.objects) > MAX_OBJECTS:
        raise InputError(f"{task.path}: object: at most {MAX_OBJECTS} objects per task "
                         f"(the planner's worlds grow as n!), got {len(task.objects)}")
    if not 0 < precision < 1:
        raise InputError(f"--precision {precision}: must be between 0 and 1")
    if not 0 <= target <= 1:
        raise InputError(f"--target {target}: must be between 0 and 1")
    k = task.k if k is None else k
    if k < 1:
        raise InputError(f"-k {k}: must be at least 1")
    from qsrsim.pipeline.certify import plan_stages
    plan_stages(budget, None, None)             # the budget's own checks
    out = Path(out)
    refuse_overwriting_inputs([("--out", out / f) for f in PLAN_FILES], task.input_files)
    prepare_folder(out)
    with output_lock(out, "--out"):
        return _plan_locked(task, out, seed, budget, precision, jobs, executor, k, target,
                            log)


def _plan_locked(task, out, seed, budget, precision, jobs, executor, k, target, log):
    t0 = time.perf_counter()
    write_text_atomic(out / "domain.pddl", PLAN_DOMAIN)
    names = [o.body.name for o in task.objects]
    worlds: dict[tuple, str] = {(): world_digest(task, [])}
    placed_of: dict[str, list] = {worlds[()]: []}
    knowledge: dict[tuple, PairKnowledge] = {}
    attempts: list[Attempt] = []
    res = PlanResult(out, attempts, None, None)
    log(f"task {task.name}: {len(names)} objects ({', '.join(f'{o.body.name} -> {o.target}' for o in task.objects)}); "
        f"goal {', '.join(g.text for g in task.goal)}")
    for rnd in range(1, MAX_ROUNDS + 1):
        named = write_problem(task, worlds, knowledge, out / "problem.pddl")
        found = find_plan(out / "domain.pddl", out / "problem.pddl")
        if found is None:
            res.problems.append("no order of the releases reaches the goal with what was learnt")
            log(f"plan {rnd}: none: no order reaches the goal with the allowed releases learnt")
            break
        order = [a[1] for a in found if a[0] == "release"]
        log(f"plan {rnd}: {' then '.join(order)}")
        att = Attempt(order, 0)
        attempts.append(att)
        for j, o in enumerate(order):
            pre = tuple(order[:j])
            digest = worlds[pre]
            kn = knowledge.get((digest, o))
            if kn is None:
                log(f"  step {j + 1}: learning {o} -> {task.obj(o).target} in "
                    f"{world_name(digest)} ({len(pre)} object(s) placed"
                    f"{': ' + ', '.join(pre) if pre else ''})")
                kn = learn_pair(task, o, placed_of[digest], out, budget=budget,
                                precision=precision, seed=seed, jobs=jobs, executor=executor,
                                log=log)
                knowledge[(digest, o)] = kn
            if not kn.usable:
                att.stopped = kn.reason or "no allowed release"
                att.world = world_name(digest)
                log(f"  order {' then '.join(order)} stopped at step {j + 1} ({o}) in "
                    f"{world_name(digest)}: {att.stopped}; replanning")
                break
            after = [tuple(map(_tuplify, t)) for t in kn.after]
            nxt = world_digest(task, after)
            worlds[pre + (o,)] = nxt
            placed_of.setdefault(nxt, after)
            att.reached = j + 1
        else:
            # the worlds the plan met, by digest (planned as u<k> when not met yet)
            met = {w: world_name(worlds[pre]) for w, pre in named.items() if pre in worlds}
            res.plan = order
            res.actions = [" ".join(met.get(x, x) for x in a) for a in found]
            res.steps = [knowledge[(worlds[tuple(order[:j])], o)] for j, o in enumerate(order)]
            log(f"  order {' then '.join(order)} reached the goal in simulation")
            break
    else:
        res.problems.append(f"no plan after {MAX_ROUNDS} rounds")
    if attempts:
        log("orders tried: " + "; ".join(
            f"{i}. {' then '.join(a.order)}: "
            + (f"stopped at step {a.reached + 1} in {a.world} ({a.stopped})" if a.stopped
               else "reached the goal") for i, a in enumerate(attempts, 1)))
    res.worlds = {world_name(dg): placed_of.get(dg, []) for dg in set(worlds.values())}
    files = ["domain.pddl", "problem.pddl"]
    files.append(_write_kb(out, knowledge))
    if res.plan is not None:
        from qsrsim.pipeline.plan_verify import verify_plan
        res.verification = verify_plan(task, res.plan, [s.state for s in res.steps], k=k,
                                       seed=seed, out=out / "plan.rrd")
        files.append("plan.rrd")
        v = res.verification
        log(f"verification: {v['successes']}/{v['runs']} noisy executions reached the goal "
            f"(Wilson 95 % [{v['lower']:.3f}, {v['upper']:.3f}]; noise "
            f"{'default' if task.noise_is_default else 'of the task'}); target {target:g}")
        if v["rate"] < target:
            res.problems.append(f"verification {v['successes']}/{v['runs']} below target "
                                f"{target:g}")
    res.seconds = time.perf_counter() - t0
    _write_outputs(task, res, knowledge, seed, budget, precision, target)
    res.files = files + ["plan.json", "plan.txt", "report.md"]
    log(f"wrote {', '.join(res.files)} and worlds/ to {out}/ in {res.seconds:.1f} s")
    if res.problems:
        log(f"PLAN FAILED (exit {EXIT_FAILED}): " + "; ".join(res.problems))
    else:
        log(f"plan verified: {' then '.join(res.plan)}")
    return res


def _tuplify(v):
    return tuple(v) if isinstance(v, list) else v


def _log_pair(kn: PairKnowledge, log) -> None:
    if kn.allowed:
        log(f"    certified {kn.certified_boxes} box(es): {kn.certified_draws} releases, "
            f"{kn.certified_failures} failures, lower bound {kn.lower:.3f}; chosen: "
            f"{kn.chosen_by}; simulated: {'desired' if kn.label == 1 else 'undesired'}"
            + (f" ({kn.final.get('p1')})" if kn.final else ""))
    else:
        log(f"    refused: {kn.reason}")


def _write_kb(out: Path, knowledge: dict) -> str:
    """``kb.lp``: the N-Bins and certified-box facts of every pair in every world."""
    parts = ["% qsrsim plan: every pair learnt in every world met; the world is the\n"
             "% action's argument: allowed(release(w_<digest>),O1,O2)\n"]
    for (digest, o), kn in sorted(knowledge.items(), key=lambda kv: kv[1].folder_name):
        lp = out / "worlds" / kn.folder_name / "nbins.lp"
        if lp.exists():
            parts.append(f"% {kn.folder_name}: {'allowed' if kn.allowed else 'refused'}\n")
            parts.append(lp.read_text())
    write_text_atomic(out / "kb.lp", "".join(parts))
    return "kb.lp"


def _write_outputs(task, res: PlanResult, knowledge, seed, budget, precision, target) -> None:
    out = res.out
    data = {
        "task": str(task.path), "task_digest": task.digest, "seed": seed, "budget": budget,
        "initial_world": world_name(world_digest(task, [])),
        "precision": precision, "target": target,
        "plan": res.plan, "actions": res.actions,
        "attempts": [asdict(a) for a in res.attempts],
        "steps": [asdict(s) for s in res.steps],
        "pairs": [asdict(kn) for kn in sorted(knowledge.values(), key=lambda x: x.folder_name)],
        "worlds": {w: [list(map(_listify, p)) for p in v] for w, v in sorted(res.worlds.items())},
        "verification": res.verification, "problems": res.problems,
    }
    write_text_atomic(out / "plan.json", json.dumps(data, indent=1) + "\n")
    write_text_atomic(out / "plan.txt", "".join(f"({a})\n" for a in res.actions or []))
    from qsrsim.present.plan import plan_report
    write_text_atomic(out / "report.md", plan_report(task, res, knowledge))
