"""Exactly one predicate per aspect for every measured pose (Python -> ASP)."""

import math
from collections import Counter

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from qsrsim.core import asp
from qsrsim.describe import schema
from qsrsim.describe.vocabulary import DESCRIPTION_FILES
from qsrsim.world.measure import BodyState, SceneModel
from qsrsim.world.model import Body, Example, Physics, Scene, Shape

DIE = Body(name="die", shapes=(Shape("box", size=(0.04, 0.04, 0.04)),), mass=0.02)
BALL = Body(name="ball", shapes=(Shape("sphere", radius=0.03),), mass=0.05)
TABLE = Body(name="table", shapes=(Shape("box", size=(1.0, 0.6, 0.04), offset=(0, 0, 0.73)),))
BASKET = Body(name="basket", kind="container", shapes=(
    Shape("box", size=(0.4, 0.4, 0.02), offset=(0, 0, 0.01)),
    Shape("box", size=(0.02, 0.4, 0.2), offset=(0.19, 0, 0.1)),
    Shape("box", size=(0.02, 0.4, 0.2), offset=(-0.19, 0, 0.1)),
    Shape("box", size=(0.36, 0.02, 0.2), offset=(0, 0.19, 0.1)),
    Shape("box", size=(0.36, 0.02, 0.2), offset=(0, -0.19, 0.1))))


def model(o1, o2):
    sc = Scene(path=None, name=f"{o1.name}_{o2.name}", action="release", object1=o1,
               object2=o2, clutter=(), example=Example((0.0,) * 12), physics=Physics())
    return SceneModel.from_scene(sc)


MODELS = {"die_table": model(DIE, TABLE), "ball_basket": model(BALL, BASKET),
          "die_basket": model(DIE, BASKET)}

special = st.sampled_from([0.0, 0.5, -0.5, 0.3, 0.75, 0.77, 0.2, -0.02, math.pi, math.pi / 2])
coord = st.one_of(special, st.floats(-1.2, 1.2, allow_nan=False))
angle = st.one_of(st.sampled_from([0.0, math.pi, -math.pi / 2, math.pi / 2, math.pi / 4]),
                  st.floats(-math.pi, math.pi))
speed = st.one_of(st.just(0.0), st.sampled_from([0.02, -0.02, 0.0201]), st.floats(-3, 3))
pose = st.tuples(coord, coord, st.one_of(special, st.floats(-0.1, 1.5)),
                 angle, angle, angle, speed, speed, speed, speed, speed, speed)


@given(st.sampled_from(sorted(MODELS)), st.lists(pose, min_size=1, max_size=25))
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_one_predicate_per_aspect_for_measured_poses(which, poses):
    m = MODELS[which]
    facts = schema.scene_facts(m) + "".join(
        schema.state_facts(f"s({i})", m, BodyState.from_params(np.array(p)))
        for i, p in enumerate(poses))
    symbols = asp.solve(asp.encoding_paths(DESCRIPTION_FILES), facts)
    count = Counter((str(s.arguments[0]), str(s.arguments[1]))
                    for s in asp.atoms(symbols, "holds", 3))
    for i in range(len(poses)):
        for a in ("p1", "p2", "p3", "p4", "p5"):
            assert count[(f"s({i})", a)] == 1, (which, poses[i], a)


@pytest.mark.parametrize("params,expect", [
    ([0, 0, 0.5] + [0] * 9, {"p1": "under(die,table)"}),                      # below the table
    ([0.5, 0, 0.85] + [0] * 9, {"p1": "partly_over(die,table)"}),              # centre on the edge
    ([0, 0, 0.77, math.pi, 0, 0] + [0] * 6, {"p1": "on(die,table)", "p3": "upside_down(die)"}),
    ([0, 0, 0.9] + [0] * 9, {"p4": "at_rest(die)", "p5": "not_rotating(die)"}),
    ([0.8, 0, 0.02] + [0] * 9, {"p1": "fallen_off(die,table)", "p2": "east_of(die,table)"}),
])
def test_degenerate_poses(params, expect):
    m = MODELS["die_table"]
    facts = schema.scene_facts(m) + schema.state_facts(
        "s", m, BodyState.from_params(np.array(params)))
    symbols = asp.solve(asp.encoding_paths(DESCRIPTION_FILES), facts)
    got = {str(s.arguments[1]): str(s.arguments[2]) for s in asp.atoms(symbols, "holds", 3)}
    for a, p in expect.items():
        assert got[a] == p
