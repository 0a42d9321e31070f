"""Containers' interiors and URDF supports and containers (issue 22,
items 6 and 7).  The URDFs are under tests/data/urdf, written for these
tests: a tray with slanted walls, a table top of several boxes, a shelf
board on a world link through a fixed joint."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers import TESTS

from qsrsim.core import asp
from qsrsim.core.params import ASPECTS
from qsrsim.describe import schema
from qsrsim.describe.example import describe, holds_by_state
from qsrsim.describe.vocabulary import DESCRIPTION_FILES
from qsrsim.sample.limits import compute_limits
from qsrsim.world.measure import BodyState
from qsrsim.world.scene import load_scene
from qsrsim.world.sim import PENETRATION, Simulator

DATA = TESTS / "data" / "urdf"


def start_holds(d, states: np.ndarray) -> list[dict]:
    """The predicates of each start state (no physics: measured where the
    sampler puts object1, decided by the description files in one grounding)."""
    facts = schema.scene_facts(d.model) + "".join(
        schema.state_facts(f"initial({i})", d.model, BodyState.from_params(s))
        for i, s in enumerate(states))
    symbols = asp.solve(asp.encoding_paths(DESCRIPTION_FILES, d.scene.logic), facts,
                        d.scene.consts)
    by_state = holds_by_state(symbols)
    return [by_state.get(f"initial({i})", {}) for i in range(len(states))]


@pytest.fixture(scope="module")
def tray():
    scene = load_scene(DATA / "brick_tray.toml")
    d = describe(scene)
    return scene, d, compute_limits(d)


def test_slanted_tray_interior_is_its_floor(tray):
    scene, d, _ = tray
    s = d.model.surface
    # the floor: 30 x 20 cm, its top 1 cm above the ground; the walls lean
    # outwards, so nothing of them is over it
    assert s.floor == pytest.approx(0.01, abs=1e-6)
    assert s.interior.bounds == pytest.approx((-0.15, -0.10, 0.15, 0.10), abs=1e-6)
    assert s.interior.area == pytest.approx(0.30 * 0.20, rel=1e-4)
    # the rim: the walls' inner top edges, 7 cm up a 20 degree slant from the
    # floor's edge (the outer edges lie 8 mm x sin 20 degrees lower)
    top = 0.01 + 0.07 * np.cos(np.radians(20))
    assert s.height == pytest.approx(top, abs=1e-3)
    assert d.s_init["p1"] == "inside(brick,tray)"


def test_limits_inside_follow_the_interior(tray):
    _, d, lim = tray
    # x, y: the floor shrunk by the brick's reach (its corner is
    # sqrt(15^2 + 15^2 + 30^2) = 36.74 mm from its centre, rounded up to 37)
    assert lim.lo[0] == -150 + 37 and lim.hi[0] == 150 - 37
    assert lim.lo[1] == -100 + 37 and lim.hi[1] == 100 - 37
    # lowest point from the floor + z_above_lo (10 mm) to just under the rim
    rim = int(round(d.model.surface.height * 1000))
    assert lim.lowest == (10 + 10, rim - 5 - 1)
    assert lim.outline.bounds == pytest.approx((-0.113, -0.063, 0.113, 0.063), abs=1e-6)


def test_3000_starts_inside_the_tray_do_not_penetrate_and_match_s_init(tray):
    scene, d, lim = tray
    states = lim.sample(3000, seed=0)
    with Simulator(scene, updated=True) as sim:
        depths = []
        for s in states:
            sim.reset(s)
            depths.append(sim.penetration())
    assert max(depths) <= PENETRATION, max(depths)       # none starts inside a wall
    holds = start_holds(d, states)
    match = np.mean([all(h.get(a) == d.s_init[a] for a in ASPECTS) for h in holds])
    inside = np.mean([h.get("p1") == "inside(brick,tray)" for h in holds])
    assert inside == 1.0
    assert match >= 0.95, match


# ------------------------------------------------ URDF supports and containers

def urdf_scene(folder, urdf: str, kind: str, z: float) -> Path:
    path = folder / "s.toml"
    path.write_text(f'''name = "s"
[object1]
name = "die"
mass = 0.02
shapes = [ {{ type = "box", size = [0.04, 0.04, 0.04] }} ]
[object2]
name = "stand"
kind = "{kind}"
shapes = [ {{ type = "urdf", file = "{(DATA / urdf).as_posix()}" }} ]
[example]
z = {z}
''')
    return path


def test_urdf_world_link_and_fixed_joint_is_a_support(tmp_path):
    scene = load_scene(urdf_scene(tmp_path, "shelf_world.urdf", "support", 0.55))
    d = describe(scene)
    s = d.model.surface
    # the board's top: 0.5 m + 1 cm, 60 x 30 cm around the joint's origin
    assert s.height == pytest.approx(0.51, abs=1e-9)
    assert s.outline.bounds == pytest.approx((-0.3, -0.15, 0.3, 0.15), abs=1e-6)
    assert s.outline.area == pytest.approx(0.18, rel=1e-6)
    assert d.s_init["p1"] == "over(die,stand)" and d.s_goal["p1"] == "on(die,stand)"


def test_urdf_top_of_several_boxes_is_one_outline(tmp_path):
    from qsrsim.world.surfaces import object2_surface
    scene = load_scene(urdf_scene(tmp_path, "table_boxes.urdf", "support", 0.8))
    s = object2_surface(scene.object2)
    # three boards edge to edge: one 90 x 60 cm top at 0.75 m (not the
    # largest board alone, not the legs)
    assert s.height == pytest.approx(0.75, abs=1e-9)
    assert s.outline.bounds == pytest.approx((-0.45, -0.3, 0.45, 0.3), abs=1e-6)
    assert s.outline.area == pytest.approx(0.54, rel=1e-6)


def test_urdf_tray_with_slanted_walls_rim_and_floor(tray):
    _, d, _ = tray
    s = d.model.surface
    # the rim's hull: the walls' inner top edges, 7 cm x sin 20 degrees
    # beyond the floor's edges; each wall runs 8 mm + 7 cm x sin 20 degrees
    # past the corners, so the hull reaches 8 mm further
    out = 0.07 * np.sin(np.radians(20))
    x0, y0, x1, y1 = s.hull.bounds
    for lo, hi, half in ((x0, x1, 0.15), (y0, y1, 0.10)):
        assert half + out - 1e-3 <= hi <= half + out + 0.008 + 1e-3
        assert -half - out - 0.008 - 1e-3 <= lo <= -half - out + 1e-3
    assert s.floor == pytest.approx(0.01, abs=1e-6)


def test_svals_start_inside_the_tray_matches_s_init(tray, tmp_path):
    # label 400 releases (physics), fit N-Bins, and describe sVal's start
    # (no physics) with the vocabulary
    from qsrsim.core.params import UNIT_SCALE
    from qsrsim.pipeline.fitting import fit_training
    from qsrsim.sample.dataset import load_training
    from qsrsim.sample.sampling import label_dataset
    scene, d, _ = tray
    out = tmp_path / "d.parquet"
    result = label_dataset(scene, n=400, seed=0, jobs=1, out=out, progress=False)
    data = load_training(out)
    assert 0 < data.y.sum() < len(data.y)          # both outcomes occur
    model = fit_training(data)
    sval = np.asarray(model.suggest().sval, float) / UNIT_SCALE    # SI
    assert sval.shape == (12,)
    holds = start_holds(d, sval[None, :])[0]
    assert all(holds.get(a) == d.s_init[a] for a in ASPECTS), (holds, d.s_init)
    assert result.start_match == 1.0      # labelling's own column agrees


def test_walls_leaning_in_narrow_the_interior_to_the_opening(tmp_path):
    # a 20 x 20 cm box bin (floor 1 cm, walls 1 cm thick, 10 cm high) with a
    # 3 cm lip inwards at the top: the opening, and so the free floor, is
    # 12 x 12 cm (the walls take 1 cm on each side, the lip 3 cm more)
    from qsrsim.world.surfaces import object2_surface
    walls = []
    for sx, sy, size in ((1, 0, "[0.01, 0.2, 0.1]"), (0, 1, "[0.2, 0.01, 0.1]")):
        for s in (1, -1):
            walls.append(f'{{ type = "box", size = {size}, '
                         f'offset = [{s * sx * 0.095}, {s * sy * 0.095}, 0.06] }}')
    for sx, sy, size in ((1, 0, "[0.03, 0.2, 0.01]"), (0, 1, "[0.2, 0.03, 0.01]")):
        for s in (1, -1):
            walls.append(f'{{ type = "box", size = {size}, '
                         f'offset = [{s * sx * 0.075}, {s * sy * 0.075}, 0.115] }}')
    path = tmp_path / "s.toml"
    path.write_text(f'''name = "s"
[object1]
name = "die"
mass = 0.02
shapes = [ {{ type = "box", size = [0.02, 0.02, 0.02] }} ]
[object2]
name = "bin"
kind = "container"
shapes = [ {{ type = "box", size = [0.2, 0.2, 0.01], offset = [0, 0, 0.005] }},
           {", ".join(walls)} ]
[example]
z = 0.04
''')
    s = object2_surface(load_scene(path).object2)
    assert s.floor == pytest.approx(0.01, abs=1e-9) and s.height == pytest.approx(0.12)
    assert s.interior.bounds == pytest.approx((-0.06, -0.06, 0.06, 0.06), abs=1e-6)
