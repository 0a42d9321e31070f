"""``qsrsim plan`` from start to end: plan in PDDL, learn each step in the
world the earlier steps leave, replan when a step has no allowed release,
verify the plan in one world, write the artefacts.

A step with no allowed release removes its ``(allowed ...)`` fact from the
problem and the task is planned again, so the planner chooses another
order.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from qsrsim.core.errors import InputError
from qsrsim.core.params import PLAN_BUDGET, PLAN_TARGET
from qsrsim.core.util import (
    output_lock,
    prepare_folder,
    refuse_overwriting_inputs,
    write_text_atomic,
)
from qsrsim.pipeline.plan.artefacts import write_kb, write_outputs
from qsrsim.pipeline.plan.digests import tuplify, world_digest, world_name
from qsrsim.pipeline.plan.pair_in_world import PairKnowledge, learn_pair
from qsrsim.pipeline.plan.pddl_problem import domain_text, find_plan, write_problem
from qsrsim.pipeline.plan.verification import verify_plan
from qsrsim.pipeline.stages import plan_stages

#: exit status when no order reaches the goal or the verification misses its target
EXIT_FAILED = 3
#: default verification target (met by 49 successes of 50) and budget of one
#: pair's learning (simulations: explore and certify)
DEFAULT_TARGET, DEFAULT_BUDGET = PLAN_TARGET, PLAN_BUDGET
#: objects a task may place at most (the planner's worlds grow as n!)
MAX_OBJECTS = 5
#: replanning rounds at most
MAX_ROUNDS = 50


@dataclass
class Attempt:
    """One order the planner proposed and how far its execution got."""

    order: list
    reached: int                  # steps executed
    stopped: str = ""             # why it stopped ("" = reached the goal)
    world: str = ""               # the world of the step that stopped it


@dataclass
class PlanResult:
    """What :func:`plan_task` found (and wrote to ``out``)."""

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
        """0 when the plan was verified, else :data:`EXIT_FAILED`."""
        return EXIT_FAILED if self.problems else 0


PLAN_FILES = ("domain.pddl", "problem.pddl", "plan.json", "plan.txt", "kb.lp", "report.md",
              "plan.rrd")


def plan_task(task, out: Path, *, seed: int = 0, budget: int = DEFAULT_BUDGET,
              precision: float = 0.99, jobs: int = 2, executor=None, k: int | None = None,
              target: float = DEFAULT_TARGET, log=print) -> PlanResult:
    """``qsrsim plan``: plan, learn per world, replan, verify; artefacts in ``out``."""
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
    plan_stages(budget, None, None)             # the budget's own checks
    out = Path(out)
    refuse_overwriting_inputs([("--out", out / f) for f in PLAN_FILES], task.input_files)
    prepare_folder(out)
    with output_lock(out, "--out"):
        return _plan_locked(task, out, seed, budget, precision, jobs, executor, k, target,
                            log)


@dataclass
class _Known:
    """What the replanning knows: the worlds met ({placed prefix: digest}),
    the placements of each world (by digest) and the pairs learnt."""

    worlds: dict
    placed_of: dict
    knowledge: dict = field(default_factory=dict)   # (digest, object) -> PairKnowledge


def _plan_locked(task, out, seed, budget, precision, jobs, executor, k, target, log):
    t0 = time.perf_counter()
    write_text_atomic(out / "domain.pddl", domain_text())
    empty = world_digest(task, [])
    known = _Known({(): empty}, {empty: []})
    res = PlanResult(out, [], None, None)
    log(f"task {task.name}: {len(task.objects)} objects "
        f"({', '.join(f'{o.body.name} -> {o.target}' for o in task.objects)}); "
        f"goal {', '.join(g.text for g in task.goal)}")

    def learn(o: str, placed: list) -> PairKnowledge:
        return learn_pair(task, o, placed, out, budget=budget, precision=precision,
                          seed=seed, jobs=jobs, executor=executor, log=log)

    _search_orders(task, out, res, known, learn, log)
    _log_attempts(res.attempts, log)
    res.worlds = {world_name(dg): known.placed_of.get(dg, [])
                  for dg in set(known.worlds.values())}
    files = ["domain.pddl", "problem.pddl"]
    files.append(write_kb(out, known.knowledge))
    if res.plan is not None:
        _verify(task, res, k, seed, target, log)
        files.append("plan.rrd")
    res.seconds = time.perf_counter() - t0
    write_outputs(task, res, known.knowledge, seed, budget, precision, target)
    res.files = files + ["plan.json", "plan.txt", "report.md"]
    log(f"wrote {', '.join(res.files)} and worlds/ to {out}/ in {res.seconds:.1f} s")
    if res.problems:
        log(f"PLAN FAILED (exit {EXIT_FAILED}): " + "; ".join(res.problems))
    else:
        log(f"plan verified: {' then '.join(res.plan)}")
    return res


def _search_orders(task, out: Path, res: PlanResult, known: _Known, learn, log) -> None:
    """Plan, execute the order step by step (learning each), replan; the plan
    found, or why there is none, into ``res``."""
    for rnd in range(1, MAX_ROUNDS + 1):
        named = write_problem(task, known.worlds, known.knowledge, out / "problem.pddl")
        found = find_plan(out / "domain.pddl", out / "problem.pddl")
        if found is None:
            res.problems.append("no order of the releases reaches the goal with what was learnt")
            log(f"plan {rnd}: none: no order reaches the goal with the allowed releases learnt")
            return
        order = [a[1] for a in found if a[0] == "release"]
        log(f"plan {rnd}: {' then '.join(order)}")
        att = Attempt(order, 0)
        res.attempts.append(att)
        if _execute(task, att, known, learn, log):
            worlds = known.worlds
            # the worlds the plan met, by digest (planned as u<k> when not met yet)
            met = {w: world_name(worlds[pre]) for w, pre in named.items() if pre in worlds}
            res.plan = order
            res.actions = [" ".join(met.get(x, x) for x in a) for a in found]
            res.steps = [known.knowledge[(worlds[tuple(order[:j])], o)]
                         for j, o in enumerate(order)]
            log(f"  order {' then '.join(order)} reached the goal in simulation")
            return
    res.problems.append(f"no plan after {MAX_ROUNDS} rounds")


def _execute(task, att: Attempt, known: _Known, learn, log) -> bool:
    """Follow ``att.order`` step by step, learning each pair in the world it
    meets; whether every step had a usable release (else why not, in ``att``)."""
    order = att.order
    for j, o in enumerate(order):
        pre = tuple(order[:j])
        digest = known.worlds[pre]
        kn = known.knowledge.get((digest, o))
        if kn is None:
            log(f"  step {j + 1}: learning {o} -> {task.obj(o).target} in "
                f"{world_name(digest)} ({len(pre)} object(s) placed"
                f"{': ' + ', '.join(pre) if pre else ''})")
            kn = learn(o, known.placed_of[digest])
            known.knowledge[(digest, o)] = kn
        if not kn.usable:
            att.stopped = kn.reason or "no allowed release"
            att.world = world_name(digest)
            log(f"  order {' then '.join(order)} stopped at step {j + 1} ({o}) in "
                f"{world_name(digest)}: {att.stopped}; replanning")
            return False
        after = [tuple(map(tuplify, t)) for t in kn.after]
        nxt = world_digest(task, after)
        known.worlds[pre + (o,)] = nxt
        known.placed_of.setdefault(nxt, after)
        att.reached = j + 1
    return True


def _log_attempts(attempts: list[Attempt], log) -> None:
    if attempts:
        log("orders tried: " + "; ".join(
            f"{i}. {' then '.join(a.order)}: "
            + (f"stopped at step {a.reached + 1} in {a.world} ({a.stopped})" if a.stopped
               else "reached the goal") for i, a in enumerate(attempts, 1)))


def _verify(task, res: PlanResult, k: int, seed: int, target: float, log) -> None:
    """Verify the plan found (``plan.rrd``); a rate below ``target`` is a problem."""
    res.verification = verify_plan(task, res.plan, [s.state for s in res.steps], k=k,
                                   seed=seed, out=res.out / "plan.rrd")
    v = res.verification
    log(f"verification: {v['successes']}/{v['runs']} noisy executions reached the goal "
        f"(Wilson 95 % [{v['lower']:.3f}, {v['upper']:.3f}]; noise "
        f"{'default' if task.noise_is_default else 'of the task'}); target {target:g}")
    if v["rate"] < target:
        res.problems.append(f"verification {v['successes']}/{v['runs']} below target "
                            f"{target:g}")
