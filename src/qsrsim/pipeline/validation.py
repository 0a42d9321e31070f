"""Checks of the suggestion in simulation (the paper's Section VI-B).

Release states chosen from the N-Bins results (sVal, the worst state,
states inside SValLim, random states inside the limits) are simulated in
the updated model and labelled in ASP.  :func:`validate` is what ``qsrsim
run`` reports; :func:`check_in_simulation` adds the Condition-3 check of
``qsrsim evaluate``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from qsrsim.allow.query import conditions_batch
from qsrsim.core.params import ASPECTS
from qsrsim.describe.example import Description
from qsrsim.pipeline.seeds import derived_seed
from qsrsim.sample.batch_labels import describe_rollouts
from qsrsim.sample.limits import Limits
from qsrsim.world.model import Scene
from qsrsim.world.sim import Simulator

VALIDATION_STATES = 100
"""States drawn inside SValLim for the Condition-2 check."""
RANDOM_STATES = 200
"""Random states inside the limits sampled for the Condition-3 check."""
CONDITION2_SALT = "qsrsim-evaluate-condition2"
CONDITION3_SALT = "qsrsim-evaluate-condition3"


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
    sval_start: dict = field(default_factory=dict)
    cond2_start_matches: int = 0

    def sval_start_matches(self, s_init: dict) -> bool:
        """sVal's start holds S_init's predicate in all five aspects."""
        return bool(self.sval_start) and all(self.sval_start.get(a) == s_init.get(a)
                                             for a in ASPECTS)


@dataclass
class SimulatedCheck(Validation):
    """:class:`Validation` plus the random states of the Condition-3 check:
    how many were simulated, and how many of them landed desired, in all,
    among those only Condition 3 allows, and among those refused."""

    random_states: int = 0
    random_desired: int = 0
    cond3_only: int = 0
    cond3_only_desired: int = 0
    refused: int = 0
    refused_desired: int = 0
    cond1_or_2: int = 0
    seeds: dict = field(default_factory=dict)


def simulate_states(scene: Scene, states: np.ndarray, record: bool = False):
    """Release each state in the updated model: list of Rollout."""
    with Simulator(scene, updated=True) as sim:
        return [sim.release(s, record=record) for s in states]


def condition2_states(result, n: int, seed: int) -> np.ndarray:
    """``n`` states drawn uniformly inside SValLim (integer grid, SI out)."""
    rng = np.random.default_rng(seed)
    lims = np.array(result.int_svallim(), dtype=float)
    lo, hi = lims[:, 0], lims[:, 1]
    return (lo + rng.random((n, len(lo))) * (hi - lo)) / result.unit_scale


def validate(scene: Scene, d: Description, result, seed: int) -> tuple[Validation, list]:
    """Simulate sVal, the worst state and Condition-2 states; label in ASP.

    Returns the :class:`Validation` and, for sVal and the worst state,
    ``(name, state, rollout, (initial holds, final holds, label))`` (their
    rollouts are recorded, for the rerun file).
    """
    u = result.unit_scale
    sval = np.array(result.int_sval(), dtype=float) / u
    worst = np.array(result.int_worst(), dtype=float) / u
    cond2 = condition2_states(result, VALIDATION_STATES, seed)
    states = np.vstack([sval, worst, cond2])
    with Simulator(scene, updated=True) as sim:   # sVal and worst are recorded
        rollouts = [sim.release(s, record=k < 2) for k, s in enumerate(states)]
    described = describe_rollouts(scene, d, rollouts)
    labels = [lab for _, _, lab in described]
    v = Validation(sval_label=labels[0], worst_label=labels[1],
                   cond2_states=len(cond2),
                   cond2_desired=sum(1 for x in labels[2:] if x == 1),
                   cond2_unusable=sum(1 for x in labels[2:] if x is None),
                   sval_final=described[0][1], worst_final=described[1][1],
                   sval_start=described[0][0],
                   cond2_start_matches=sum(1 for ih, _, _ in described[2:]
                                           if all(ih.get(a) == d.s_init.get(a) for a in ASPECTS)))
    return v, list(zip(("sval", "worst"), states[:2], rollouts[:2], described[:2]))


def check_in_simulation(scene, d, result, limits: Limits,
                        n_random: int = RANDOM_STATES) -> SimulatedCheck:
    """sVal, 100 Condition-2 states and Condition-3-only states released.

    ``result`` is an :class:`qsrsim.learn.results.NBinsResult`.  The random states
    are drawn inside the step-2 ``limits`` (:func:`qsrsim.sample.limits.compute_limits`
    of ``d``) as the training starts are, rounded to the integer units of
    the ASP facts (the simulated state is the queried state), classified by
    :func:`qsrsim.allow.query.conditions_batch` (one grounding) and all
    simulated.
    """
    s2 = derived_seed(scene.name, CONDITION2_SALT)
    s3 = derived_seed(scene.name, CONDITION3_SALT)
    v, _ = validate(scene, d, result, s2)
    u = result.unit_scale
    # drawn as the training starts are (inside the support's
    # outline, the height at the lowest point of each orientation)
    states_int = np.rint(limits.sample(n_random, s3) * u).astype(int)
    conditions = conditions_batch(result, [dict(zip(result.parameters, map(int, row)))
                                           for row in states_int])
    rollouts = simulate_states(scene, states_int / u)
    labels = [lab for _, _, lab in describe_rollouts(scene, d, rollouts)]
    only3 = [lab for c, lab in zip(conditions, labels) if c == [3]]
    refused = [lab for c, lab in zip(conditions, labels) if not c]
    return SimulatedCheck(
        **vars(v), random_states=n_random, random_desired=sum(1 for x in labels if x == 1),
        cond3_only=len(only3), cond3_only_desired=sum(1 for x in only3 if x == 1),
        refused=len(refused), refused_desired=sum(1 for x in refused if x == 1),
        cond1_or_2=sum(1 for c in conditions if 1 in c or 2 in c),
        seeds={"condition2": s2, "random": s3})
