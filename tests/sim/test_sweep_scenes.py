"""The sweep scenes (scenes/sweep/): objects and surfaces qsrsim was not built
around still load, run their example and give limits (steps 1-2, no labelling;
the README's sweep table comes from `qsrsim run` on them)."""
import numpy as np
import pytest
from helpers import ROOT

from qsrsim.describe.example import describe
from qsrsim.sample.limits import compute_limits
from qsrsim.world.scene import load_scene

SWEEP = sorted((ROOT / "scenes" / "sweep").glob("*.toml"))


def test_there_are_sweep_scenes():
    assert len(SWEEP) >= 5


@pytest.mark.parametrize("path", SWEEP, ids=lambda p: p.stem)
def test_sweep_scene_describes_and_limits(path):
    scene = load_scene(path)
    d = describe(scene)
    o1, o2 = scene.object1.name, scene.object2.name
    goal = "inside" if scene.object2.kind == "container" else "on"
    assert f"over({o1},{o2})" in str(d.s_init)
    assert f"{goal}({o1},{o2})" in str(d.s_goal)
    lim = compute_limits(d)
    assert np.all(lim.lo <= lim.hi) and np.any(lim.lo < lim.hi)
    # the outline the touchdown margin reads: counter-clockwise, with area
    v = lim.surface_outline
    area = 0.5 * np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    assert len(v) >= 3 and area > 0
