"""Limits consistent with S_init, on every scene in scenes/.

500 starts sampled inside each scene's limits hold S_init's P3, P4 and P5
predicates (decided by the vocabulary in ASP) and none starts inside the
support.  That the sVal suggested from labelled starts is itself a start
S_init describes, in all five aspects, is checked on each scene's run in
tests/test_scenes.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import SCENES

from qsrsim.core import asp
from qsrsim.describe import schema
from qsrsim.describe.example import describe, holds_by_state
from qsrsim.describe.vocabulary import DESCRIPTION_FILES
from qsrsim.sample.limits import compute_limits
from qsrsim.world.measure import BodyState, measure_batch
from qsrsim.world.scene import load_scene
from qsrsim.world.sim import PENETRATION, Simulator

SCENE_FILES = sorted(SCENES.glob("*.toml"))
N = 500


def start_holds(d, states) -> list[dict]:
    """The description of each state as a start (initial(I)), in one grounding."""
    model = d.model
    measured = measure_batch(model, [BodyState.from_params(s) for s in states])
    facts = schema.scene_facts(model) + schema.state_facts("init", model, d.rollout.initial)
    facts += "".join(schema.measurement_facts(schema.term_initial(i), model, m)
                     for i, m in enumerate(measured))
    holds = holds_by_state(asp.solve(asp.encoding_paths(DESCRIPTION_FILES, d.scene.logic),
                                     facts, d.scene.consts))
    return [holds.get(schema.term_initial(i), {}) for i in range(len(states))]


@pytest.fixture(scope="module", params=SCENE_FILES, ids=lambda p: p.stem)
def described(request):
    scene = load_scene(request.param)
    return scene, describe(scene)


def test_sampled_starts_hold_s_init_orientation_and_velocities(described):
    scene, d = described
    limits = compute_limits(d)
    states = limits.sample(N, seed=11)
    lo, hi = limits.si[:, 0], limits.si[:, 1]
    assert np.all(states >= lo - 1e-12) and np.all(states <= hi + 1e-12)
    for k, holds in enumerate(start_holds(d, states)):
        for a in ("p3", "p4", "p5"):
            assert holds.get(a) == d.s_init[a], (scene.name, k, a, states[k])


def test_no_sampled_start_lies_inside_the_support(described):
    scene, d = described
    states = compute_limits(d).sample(N, seed=11)
    with Simulator(scene, updated=False) as sim:     # object2 and the ground
        for k, s in enumerate(states):
            sim.reset(s)
            assert sim.penetration() <= PENETRATION, (scene.name, k, s)


def test_xy_of_starts_over_a_support_reach_its_edge_but_stay_in_its_outline(described):
    import shapely
    scene, d = described
    limits = compute_limits(d)
    if limits.outline is None:
        pytest.skip("x, y do not come from object2's extent in this scene")
    states = limits.sample(N, seed=11)
    assert shapely.contains_xy(limits.outline, states[:, 0], states[:, 1]).all()
    # near the edge too: some origin within 5 cm of the outline's boundary
    dist = shapely.distance(limits.outline.exterior, shapely.points(states[:, :2]))
    assert dist.min() < 0.05


# sVal's start equals S_init in all five aspects on every scene: checked on
# the `qsrsim run` of each scene in tests/test_scenes.py.
