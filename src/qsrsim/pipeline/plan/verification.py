"""The verification of a plan of several releases.

The plan is executed again from the start in one pybullet world holding
the whole task (:class:`qsrsim.world.plan_world.PlanWorld`), with the
chosen release states: once as chosen (recorded, ``plan.rrd``), then K
times under execution noise (the task's ``[uncertainty.noise]``, else
:data:`qsrsim.world.task.DEFAULT_NOISE`) and the task's physical
uncertainty, drawn per run from the seed.  At the end of each run every
object is measured over its own target and described by the vocabulary;
``logic/plan.lp`` decides whether the run reached the goal.
"""

from __future__ import annotations

import numpy as np

from qsrsim.core import asp
from qsrsim.core.params import PARAMETERS
from qsrsim.core.paths import logic_file
from qsrsim.core.stats import wilson_interval
from qsrsim.core.util import stream_seed
from qsrsim.describe import schema
from qsrsim.sample.kept import describe_states
from qsrsim.world.measure import SceneModel
from qsrsim.world.plan_world import PlanWorld

#: stream salt of the verification's draws
VERIFY_SALT = 23


def _draws(task, seed: int, run: int) -> tuple[np.ndarray, dict]:
    """Noise (len(objects), 12) and physical factors of one run."""
    rng = np.random.default_rng(stream_seed(seed, VERIFY_SALT, run))
    sigma = np.array([task.noise.get(p, 0.0) for p in PARAMETERS])
    noise = rng.normal(size=(len(task.objects), len(PARAMETERS))) * sigma
    factors: dict = {}
    unc = task.uncertainty
    if unc is not None:
        for o in task.objects:
            factors[o.body.name] = {n: float(rng.uniform(lo, hi))
                                    for n, (lo, hi) in sorted(unc.factors.items())
                                    if n != "support_friction"}
        if "support_friction" in unc.factors:
            lo, hi = unc.factors["support_friction"]
            factors[""] = {"support_friction": float(rng.uniform(lo, hi))}
    return noise, factors


def describe_ends(task, ends: list[dict]) -> tuple[list[bool], list[list], list[dict]]:
    """Decide in ASP which runs reached the goal: (reached per run, missed
    goal atoms per run, holds per run {object: {aspect: pred}})."""
    runs = list(range(len(ends)))
    holds: list[dict] = [{} for _ in runs]
    facts = [f"run(0..{len(ends) - 1}).\n"]
    facts += [f"goal_atom({g.subject},{g.aspect},{g.text}).\n" for g in task.goal]
    for o in task.objects:
        name = o.body.name
        scene = task.pair_scene(name)
        model = SceneModel.from_scene(scene)
        got = describe_states(model, schema.scene_facts(model), [e[name] for e in ends], runs,
                              scene.consts)
        for r, h in got.items():
            holds[r][name] = h
            facts += [f"end_holds({r},{name},{a},{p}).\n" for a, p in sorted(h.items())]
    shown = asp.solve([logic_file("plan.lp")], "".join(facts))
    reached = {s.arguments[0].number for s in asp.atoms(shown, "goal_reached", 1)}
    missed: list[list] = [[] for _ in runs]
    for s in asp.atoms(shown, "goal_missed", 3):
        missed[s.arguments[0].number].append(str(s.arguments[2]))
    return [r in reached for r in runs], missed, holds


def verify_plan(task, order: list[str], states: list, *, k: int, seed: int, out=None) -> dict:
    """Execute the plan once as chosen (recorded to ``out`` when given) and
    ``k`` times noisy; success rate with its Wilson 95 % interval."""
    world = PlanWorld(task)
    try:
        world.start()
        nominal = []
        for o, st in zip(order, states):
            steps, settled, traj = world.release_object(o, st, record=out is not None)
            nominal.append((o, st, steps, settled, traj, world.states()))
        ends = [world.states()]
        for r in range(k):
            noise, factors = _draws(task, seed, r)
            world.start()
            world.set_factors(factors)
            row = {o.body.name: j for j, o in enumerate(task.objects)}
            for o, st in zip(order, states):
                world.release_object(o, np.asarray(st) + noise[row[o]])
            ends.append(world.states())
        world.set_factors({})
    finally:
        world.close()
    reached, missed, holds = describe_ends(task, ends)
    successes = int(sum(reached[1:]))
    lo, hi = wilson_interval(successes, k)
    if out is not None:
        from qsrsim.present.plan_recording import record_plan  # deferred: rerun
        record_plan(out, task, nominal, holds[0], reached[0])
    failures: dict[str, int] = {}
    for m in missed[1:]:
        for a in m:
            failures[a] = failures.get(a, 0) + 1
    return {"runs": k, "successes": successes, "rate": successes / k, "lower": lo,
            "upper": hi, "nominal_reached": bool(reached[0]), "nominal_holds": holds[0],
            "missed": failures, "noise": task.noise, "noise_default": task.noise_is_default,
            "factors": ({n: list(v) for n, v in task.uncertainty.factors.items()}
                        if task.uncertainty else {}), "seed": seed}
