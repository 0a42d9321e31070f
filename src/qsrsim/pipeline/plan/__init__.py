"""Plans of several releases (``qsrsim plan``): plan in PDDL, learn each
step in the world the earlier steps leave, replan when a step has no
allowed release, verify the plan in one world.

The modules, by role:

- :mod:`~qsrsim.pipeline.plan.digests`: the worlds of a plan (the objects
  placed so far at their rounded rest poses) and the digests that name them;
- :mod:`~qsrsim.pipeline.plan.pair_in_world`: one pair (object, target)
  learnt in one world, cached in its ``pair.json``;
- :mod:`~qsrsim.pipeline.plan.pddl_problem`: the domain (``plan_domain.pddl``),
  the problem over the worlds met and not yet met, pyperplan's search;
- :mod:`~qsrsim.pipeline.plan.replanning`: the command from start to end
  (plan, execute step by step, replan);
- :mod:`~qsrsim.pipeline.plan.verification`: the plan executed K times in
  one world under noise;
- :mod:`~qsrsim.pipeline.plan.artefacts`: ``kb.lp``, ``plan.json``,
  ``plan.txt`` and ``report.md``.
"""

from qsrsim.pipeline.plan.digests import placed_items, round_pose, world_digest, world_name
from qsrsim.pipeline.plan.pair_in_world import (
                                                PairKnowledge,
                                                choose_state,
                                                describe_step,
                                                learn_pair,
)
from qsrsim.pipeline.plan.pddl_problem import domain_text, find_plan, write_problem
from qsrsim.pipeline.plan.replanning import (
                                                DEFAULT_BUDGET,
                                                DEFAULT_TARGET,
                                                EXIT_FAILED,
                                                MAX_OBJECTS,
                                                MAX_ROUNDS,
                                                PLAN_FILES,
                                                Attempt,
                                                PlanResult,
                                                plan_task,
)
from qsrsim.pipeline.plan.verification import describe_ends, verify_plan

__all__ = [
    "DEFAULT_BUDGET", "DEFAULT_TARGET", "EXIT_FAILED", "MAX_OBJECTS", "MAX_ROUNDS",
    "PLAN_FILES", "Attempt", "PairKnowledge", "PlanResult", "choose_state", "describe_ends",
    "describe_step", "domain_text", "find_plan", "learn_pair", "placed_items", "plan_task",
    "round_pose", "verify_plan", "world_digest", "world_name", "write_problem",
]
