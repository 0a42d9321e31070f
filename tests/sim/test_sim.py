"""pybullet simulator: determinism, history independence, compounds, meshes."""

import textwrap

import numpy as np
import pytest
import trimesh

from qsrsim.world.scene import load_scene
from qsrsim.world.sim import Simulator


def test_same_state_same_result_whatever_came_before(die_scene):
    state = np.array([0.2, 0.1, 0.82, 0.15, -0.1, 0.3, 0.05, 0, 0, 0.3, 0, 0])
    with Simulator(die_scene) as a:
        first = a.release(state)
    with Simulator(die_scene) as b:
        rng = np.random.default_rng(1)
        for _ in range(5):  # an unrelated history, including a fall off the table
            b.release(np.array([rng.uniform(-0.6, 0.6), 0, 0.85] + [0] * 9))
        again = b.release(state)
    assert first.steps == again.steps
    assert np.array_equal(first.final.position, again.final.position)
    assert np.array_equal(first.final.orientation, again.final.orientation)


def test_rest_detection_and_budget(die_scene):
    with Simulator(die_scene, updated=False) as sim:
        r = sim.release(die_scene.example.vector)
        assert r.settled and r.ok
        assert r.final.position[2] == pytest.approx(0.77, abs=1e-3)  # resting on the top
        # a 10 ms budget cannot let it settle
        short = sim.release(die_scene.example.vector, duration=0.01)
        assert not short.settled and short.steps == round(0.01 * 240)


def test_unusable_starts(die_scene):
    with Simulator(die_scene) as sim:
        inside = sim.release(np.array([0, 0, 0.74] + [0] * 9))  # in the table top
        assert inside.reason == "penetrating" and inside.steps == 0
        nan = sim.release(np.array([0, 0, np.nan] + [0] * 9))
        assert nan.reason == "nan"
        shot = sim.release(np.array([0, 0, 0.9, 0, 0, 0, 500.0, 0, 0, 0, 0, 0]), duration=0.5)
        assert shot.reason == "escaped"


def test_recorded_trajectory(die_scene):
    with Simulator(die_scene, updated=False) as sim:
        r = sim.release(die_scene.example.vector, record=True)
    times, pos, orn = r.trajectory
    assert len(times) == len(pos) == len(orn) == r.steps + 1
    assert pos[0][2] == pytest.approx(0.80) and pos[-1][2] == pytest.approx(r.final.position[2])


def _scene(tmp_path, body1, body2, extra=""):
    text = textwrap.dedent(f"""
        name = "t"
        [object1]
        {body1}
        [object2]
        {body2}
        {extra}
        [example]
        z = 0.9
        """)
    (tmp_path / "s.toml").write_text(text)
    return load_scene(tmp_path / "s.toml")


TABLE = ('name = "table"\n'
         'shapes = [ { type = "box", size = [1.0, 0.6, 0.04], offset = [0, 0, 0.73] } ]')


def test_compound_bottle_lands_upright(tmp_path):
    sc = _scene(tmp_path, 'name = "bottle"\nmass = 0.4\nshapes = ['
                '{ type = "cylinder", radius = 0.04, length = 0.2 },'
                '{ type = "cylinder", radius = 0.015, length = 0.08, offset = [0, 0, 0.14] } ]',
                TABLE)
    with Simulator(sc) as sim:
        r = sim.release(np.array([0, 0, 0.86] + [0] * 9))
    assert r.settled and r.final.position[2] == pytest.approx(0.75 + 0.1, abs=2e-3)


def test_mesh_object_and_concave_container(tmp_path):
    trimesh.creation.box(extents=[0.05, 0.05, 0.05]).export(tmp_path / "cube.stl")
    # an open box as one concave mesh: floor and walls (5 cm high, 30 cm wide)
    move = trimesh.transformations.translation_matrix
    parts = [trimesh.creation.box(extents=[0.3, 0.3, 0.01], transform=move([0, 0, 0.005]))]
    for dx, dy, ex, ey in ((0.145, 0, 0.01, 0.3), (-0.145, 0, 0.01, 0.3),
                           (0, 0.145, 0.3, 0.01), (0, -0.145, 0.3, 0.01)):
        parts.append(trimesh.creation.box(extents=[ex, ey, 0.05],
                                          transform=move([dx, dy, 0.025])))
    trimesh.util.concatenate(parts).export(tmp_path / "tray.obj")
    sc = _scene(tmp_path,
                'name = "cube"\nmass = 0.05\nshapes = [ { type = "mesh", file = "cube.stl" } ]',
                'name = "tray"\nkind = "container"\n'
                'shapes = [ { type = "mesh", file = "tray.obj", concave = true } ]')
    with Simulator(sc) as sim:
        assert sim._meshes > 0 and sim._tmp is None   # the OBJ files went with the build
        r = sim.release(np.array([0, 0, 0.2] + [0] * 9))
    # it lands on the tray's floor (1 cm), inside the walls: a hull would keep it on top (5 cm)
    assert r.settled and r.final.position[2] == pytest.approx(0.01 + 0.025, abs=3e-3)


def test_terminated_pool_workers_leave_no_mesh_folders(tmp_path, monkeypatch):
    """A pool's workers end without atexit; their worlds' OBJ files are gone
    already, because a builder drops them as soon as pybullet has read them."""
    import tempfile

    from qsrsim.core.executor import LocalExecutor
    trimesh.creation.icosphere(radius=0.03).export(tmp_path / "ball.obj")
    sc = _scene(tmp_path,
                'name = "ball"\nmass = 0.05\nshapes = [ { type = "mesh", file = "ball.obj" } ]',
                TABLE)
    temp = tmp_path / "temp"
    temp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(temp))
    with LocalExecutor(jobs=2) as ex:
        heights = sorted(ex.map(_drop_height, [(sc, z) for z in (0.9, 1.0, 1.1, 1.2)]))
    assert heights == pytest.approx([0.78] * 4, abs=3e-3)   # on the table top (0.75 + r)
    assert list(temp.iterdir()) == []


def _drop_height(task):
    sc, z = task
    sim = Simulator(sc)          # left open on purpose: the worker is ended with it
    _KEEP.append(sim)
    return float(sim.release(np.array([0, 0, z] + [0] * 9)).final.position[2])


_KEEP: list = []
