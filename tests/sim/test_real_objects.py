"""Real model files: URDF and mesh objects, their mass properties,
orientation without flat faces, container meshes, and an example that
must have gone right.  Every model file is made here (trimesh), with the
generator that made scenes/models (scenes/models/make_models.py)."""

from __future__ import annotations

import importlib.util
import warnings

import numpy as np
import pytest
import trimesh
from helpers import ROOT, run_cli
from hypothesis import given, settings
from hypothesis import strategies as st

from qsrsim.core.errors import SceneError
from qsrsim.describe.example import describe
from qsrsim.world._pybullet import pb
from qsrsim.world.mass import GeometryWarning
from qsrsim.world.rotations import euler_to_matrix, quat_to_matrix
from qsrsim.world.scene import load_scene
from qsrsim.world.sim import Simulator

_spec = importlib.util.spec_from_file_location("make_models",
                                               ROOT / "scenes" / "models" / "make_models.py")
models = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(models)

TABLE = """[object2]
name = "table"
kind = "support"
shapes = [ { type = "box", size = [1.0, 0.6, 0.04], offset = [0.0, 0.0, 0.73] } ]
"""


def scene_file(folder, object1: str, example: str, object2: str = TABLE, name="s"):
    path = folder / f"{name}.toml"
    path.write_text(f'name = "{name}"\n[object1]\n{object1}\n{object2}\n[example]\n{example}\n')
    return path


# ------------------------------------------------------------------ URDF

def test_urdf_mesh_inertial_origin_per_axis_scale(tmp_path):
    models.write_toy(tmp_path)
    sc = load_scene(scene_file(tmp_path, 'name = "toy"\nshapes = [ { type = "urdf", '
                               'file = "toy/toy.urdf", scale = [2.0, 1.0, 1.0] } ]',
                               "z = 0.8"))
    body = sc.object1
    mesh, foot = body.shapes           # two links joined by a fixed joint: one body
    assert mesh.type == "mesh" and mesh.file == (tmp_path / "toy/meshes/body.obj").resolve()
    assert mesh.scale == pytest.approx((0.12, 0.04, 0.03))   # URDF scale x scene scale
    assert mesh.offset == pytest.approx((0.0, 0.0, 0.015))
    assert foot.type == "box" and foot.size == pytest.approx((0.10, 0.035, 0.004))
    assert foot.offset == pytest.approx((0.0, 0.0, -0.002))
    assert body.mass == pytest.approx(0.08)                  # from <inertial>
    assert body.inertial.source == "urdf"
    assert body.inertial.center == pytest.approx((0.008, -0.002, 0.012))
    # a stretch along x: the second moments along x grow by 4 (same mass)
    I = np.asarray(body.inertial.inertia)
    C = np.trace(np.diag([2e-5, 3e-5, 3.5e-5])) / 2 - np.array([2e-5, 3e-5, 3.5e-5])
    assert np.diag(I) == pytest.approx([C[1] + C[2], 4 * C[0] + C[2], 4 * C[0] + C[1]])
    # the scene's mass overrides, the inertia follows it
    sc2 = load_scene(scene_file(tmp_path, 'name = "toy"\nmass = 0.16\nshapes = [ '
                                '{ type = "urdf", file = "toy/toy.urdf" } ]', "z = 0.8",
                                name="t"))
    assert sc2.object1.mass == 0.16
    assert np.diag(sc2.object1.inertial.inertia) == pytest.approx([4e-5, 6e-5, 7e-5])


def test_urdf_pose_is_the_file_frame_and_the_centre_of_mass_sits_where_the_urdf_puts_it(tmp_path):
    models.write_toy(tmp_path)
    sc = load_scene(scene_file(tmp_path, 'name = "toy"\nshapes = [ { type = "urdf", '
                               'file = "toy/toy.urdf" } ]', "z = 0.8"))
    params = np.array([0.1, -0.05, 0.9, 0.3, -0.2, 1.0, 0, 0, 0, 0, 0, 0])
    with Simulator(sc) as sim:
        sim.reset(params)
        pos, orn = pb.getBasePositionAndOrientation(sim.object1, physicsClientId=sim.client)
        want = params[:3] + euler_to_matrix(params[3:6]) @ np.array([0.004, -0.002, 0.012])
        assert np.asarray(pos) == pytest.approx(want, abs=1e-9)
        assert sim.state().params() == pytest.approx(params, abs=1e-9)
        mass, _, diag = pb.getDynamicsInfo(sim.object1, -1, physicsClientId=sim.client)[:3]
        assert mass == pytest.approx(0.08) and sorted(diag) == pytest.approx([2e-5, 3e-5, 3.5e-5])


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-2, 2), min_size=12, max_size=12))
def test_reset_then_state_gives_the_release_parameters_back(tmp_path_factory, values):
    """Frame pose and frame-origin velocity survive the inertial-frame offset."""
    folder = tmp_path_factory.mktemp("toy")
    models.write_toy(folder)
    sc = load_scene(scene_file(folder, 'name = "toy"\nshapes = [ { type = "urdf", '
                               'file = "toy/toy.urdf" } ]', "z = 0.8"))
    v = np.array(values)
    v[3:6] = np.clip(v[3:6], -1.5, 1.5)      # pitch inside (-pi/2, pi/2): unique Euler angles
    with Simulator(sc) as sim:
        sim.reset(v)
        assert sim.state().params() == pytest.approx(v, abs=1e-7)


def test_urdf_with_moving_joints_is_refused_for_object1(tmp_path):
    models.write_toy(tmp_path, joint="revolute")
    path = scene_file(tmp_path, 'name = "toy"\nshapes = [ { type = "urdf", '
                      'file = "toy/toy.urdf" } ]', "z = 0.8")
    with pytest.raises(SceneError, match=r"moving joints \(body_foot \(revolute\)\)"):
        load_scene(path)
    r = run_cli("describe", path)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "object1.shapes[0].file" in r.stderr and "Traceback" not in r.stderr
    # for a static object2 the same model is taken in its zero configuration
    sc = load_scene(scene_file(tmp_path, 'name = "die"\nmass = 0.02\nshapes = [ { type = "box", '
                               'size = [0.04, 0.04, 0.04] } ]', "z = 0.8",
                               object2='[object2]\nname = "toy"\nshapes = [ { type = "urdf", '
                                       'file = "toy/toy.urdf", scale = 10 } ]', name="u"))
    assert [s.type for s in sc.object2.shapes] == ["mesh", "box"]


def test_urdf_mesh_not_found_names_the_file(tmp_path):
    urdf = models.write_toy(tmp_path)
    urdf.write_text(urdf.read_text().replace("meshes/body.obj", "meshes/missing.obj"))
    path = scene_file(tmp_path, 'name = "toy"\nshapes = [ { type = "urdf", '
                      'file = "toy/toy.urdf" } ]', "z = 0.8")
    with pytest.raises(SceneError, match="mesh 'package://toy/meshes/missing.obj' not found"):
        load_scene(path)


# ------------------------------------------------------ mass properties

def _tall(tmp_path):
    """A 4 x 4 x 20 cm box as a mesh whose file origin is its bottom face."""
    box = trimesh.creation.box(extents=[0.04, 0.04, 0.2])
    box.apply_translation([0, 0, 0.1])
    box.export(tmp_path / "tall.obj")


def test_mesh_centre_of_mass_from_the_solid_topples_like_primitives(tmp_path):
    _tall(tmp_path)
    mesh = load_scene(scene_file(tmp_path, 'name = "post"\nmass = 0.2\nfriction = 0.8\n'
                                 'shapes = [ { type = "mesh", file = "tall.obj" } ]', "z = 0.8",
                                 name="m"))
    prim = load_scene(scene_file(tmp_path, 'name = "post"\nmass = 0.2\nfriction = 0.8\n'
                                 'shapes = [ { type = "box", size = [0.04, 0.04, 0.2], '
                                 'offset = [0, 0, 0.1] } ]', "z = 0.8", name="p"))
    assert mesh.object1.inertial.center == pytest.approx((0, 0, 0.1), abs=1e-9)
    assert mesh.object1.inertial.source == "solid"
    assert np.asarray(mesh.object1.inertial.inertia) == pytest.approx(
        np.asarray(prim.object1.inertial.inertia), rel=1e-6)
    # standing on an edge, tilted 20 degrees: the centre of mass (10 cm up)
    # is beyond the edge, so the real post falls over; with the centre of
    # mass at the file origin (its bottom) it would stand up again
    tilt = np.radians(20)
    state = np.array([0, 0, 0.75 + 0.02 * np.sin(tilt) + 0.002, 0, tilt, 0] + [0] * 6)
    old = load_scene(scene_file(tmp_path, 'name = "post"\nmass = 0.2\nfriction = 0.8\n'
                                'center_of_mass = [0, 0, 0]\n'
                                'shapes = [ { type = "mesh", file = "tall.obj" } ]', "z = 0.8",
                                name="o"))
    finals = []
    for sc in (mesh, prim, old):
        with Simulator(sc) as sim:
            r = sim.release(state)
        assert r.settled
        finals.append(r.final)
    up = [quat_to_matrix(f.orientation)[:, 2] for f in finals]
    for f, axis in zip(finals[:2], up[:2]):
        assert axis[0] > 0.99                          # fallen towards +x, lying
        assert f.position[2] == pytest.approx(0.75 + 0.02, abs=2e-3)
    assert finals[0].position[0] == pytest.approx(finals[1].position[0], abs=0.01)
    assert up[2][2] > 0.99                             # the file-origin reading: stands up


def test_non_watertight_mesh_uses_its_hull_with_one_warning(tmp_path):
    box = trimesh.creation.box(extents=[0.04, 0.04, 0.04])
    open_box = trimesh.Trimesh(box.vertices, box.faces[:-2])       # one face missing
    open_box.export(tmp_path / "open.obj")
    with pytest.warns(GeometryWarning, match="not watertight") as caught:
        sc = load_scene(scene_file(tmp_path, 'name = "cup"\nmass = 0.02\nshapes = [ '
                                   '{ type = "mesh", file = "open.obj" } ]', "z = 0.8"))
    assert len([w for w in caught if w.category is GeometryWarning]) == 1
    assert "\n" not in str(caught[0].message)
    assert sc.object1.inertial.center == pytest.approx((0, 0, 0), abs=1e-9)
    r = run_cli("describe", tmp_path / "s.toml")
    assert r.returncode == 0, r.stderr
    warned = [line for line in r.stderr.splitlines() if "warning" in line]
    assert len(warned) == 1 and "open.obj is not watertight" in warned[0]
    assert r.stderr.strip() == warned[0]


def test_concave_object1_mesh_is_decomposed_into_convex_parts(tmp_path):
    parts = [trimesh.creation.box(extents=[0.1, 0.1, 0.02])]
    for dx in (0.04, -0.04):
        wall = trimesh.creation.box(extents=[0.02, 0.1, 0.1])
        wall.apply_translation([dx, 0, 0.04])
        parts.append(wall)
    trimesh.boolean.union(parts).export(tmp_path / "u.obj")
    with warnings.catch_warnings():
        warnings.simplefilter("error", GeometryWarning)
        sc = load_scene(scene_file(tmp_path, 'name = "u"\nmass = 0.1\nshapes = [ '
                                   '{ type = "mesh", file = "u.obj" } ]', "z = 0.8"))
    shape = sc.object1.shapes[0]
    assert shape.concave and len(shape.parts) >= 3
    volume = sum(trimesh.convex.convex_hull(p).volume for p in shape.parts)
    assert volume == pytest.approx(0.1 * 0.1 * 0.02 + 2 * 0.02 * 0.1 * 0.08, rel=0.1)
    # the solid's centre of mass (2 walls of 1.6e-4 m3 at 5 cm, the floor
    # of 2e-4 m3 at 0), not the hull's (4 cm)
    assert sc.object1.inertial.center[2] == pytest.approx(2 * 1.6e-4 * 0.05 / 5.2e-4, abs=1e-4)
    with Simulator(sc) as sim:      # the parts make one pybullet body
        r = sim.release(np.array([0, 0, 0.8] + [0] * 9))
    assert r.ok and r.settled


# -------------------------------------------- orientation without flat faces

def test_irregular_mesh_has_no_face_within_3_degrees_of_an_axis(tmp_path):
    path = models.write_rock(tmp_path, seed=3)
    mesh = trimesh.load(path, force="mesh")
    axes = np.vstack([np.eye(3), -np.eye(3)])
    assert (mesh.face_normals @ axes.T).max() < np.cos(np.radians(3))


@pytest.fixture(scope="module")
def rock_scene(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rock")
    models.write_rock(folder, seed=3)
    return load_scene(scene_file(folder, 'name = "rock"\nmass = 0.12\nrestitution = 0.1\n'
                                 'shapes = [ { type = "mesh", file = "rock.obj" } ]',
                                 "z = 0.8\nduration = 3.0", name="rock"))


def test_irregular_mesh_released_upright_is_upright_in_s_init_and_s_goal(rock_scene):
    d = describe(rock_scene)
    assert d.model.faces == ()                  # no flat face along an axis
    assert d.s_init["p3"] == "straight_along_z(rock)"
    assert d.s_goal["p3"] == "straight_along_z(rock)"
    # it does rest tilted: the upright reading does not need a flat face
    tilt = [line for line in d.facts.splitlines() if line.startswith("tilt(goal")]
    assert tilt and int(tilt[0].rstrip(").").split(",")[-1]) > 5


def test_box_keeps_the_face_predicates(tmp_path):
    from qsrsim.core import asp
    from qsrsim.describe import schema
    from qsrsim.describe.vocabulary import DESCRIPTION_FILES
    from qsrsim.world.measure import BodyState, SceneModel
    sc = load_scene(ROOT / "scenes" / "die_table.toml")
    model = SceneModel.from_scene(sc)
    cases = {(0, 0, 0): "straight_along_z", (np.pi, 0, 0): "upside_down",
             (0, -np.pi / 2, 0): "front_up", (0, np.pi / 2, 0): "back_up",
             (np.pi / 2, 0, 0): "left_up", (-np.pi / 2, 0, 0): "right_up",
             (0, 0.45, 0.3): "tilted_east", (0, -0.45, 0.3): "tilted_west"}
    facts = schema.scene_facts(model)
    for k, rpy in enumerate(cases):
        facts += schema.state_facts(f"s{k}", model,
                                    BodyState.from_params([0, 0, 0.9, *rpy] + [0] * 6))
    holds = {str(s.arguments[0]): str(s.arguments[2])
             for s in asp.solve(asp.encoding_paths(DESCRIPTION_FILES), facts)
             if s.name == "holds" and str(s.arguments[1]) == "p3"}
    for k, want in enumerate(cases.values()):
        assert holds[f"s{k}"] == f"{want}(die)"


@pytest.mark.slow
def test_irregular_mesh_sval_and_condition2_states_land_desired(rock_scene, tmp_path):
    from qsrsim.pipeline.run import run_scene
    res = run_scene(rock_scene, n=1000, seed=0, jobs=2, out=tmp_path / "run", record=0,
                    progress=False, log=lambda *a: None)
    v = res.validation
    assert v.sval_label == 1
    assert v.cond2_desired == v.cond2_states == 100
    assert v.sval_start_matches(res.description.s_init)


# ------------------------------------------------------------ containers

def _revolve(profile):
    return trimesh.creation.revolve(np.asarray(profile), sections=48)


def test_bowl_mesh_rim_and_floor_are_found(tmp_path):
    from qsrsim.world.surfaces import object2_surface
    # a bowl (walls 5 mm thick, no flat top: the rim is a rounded edge),
    # its inner bottom a curve reaching down to 1 cm
    inner = [(r, 0.01 + 0.05 * (r / 0.1) ** 2) for r in np.linspace(0, 0.1, 12)]
    outer = [(r, 0.05 * (r / 0.105) ** 2) for r in np.linspace(0.105, 0, 12)]
    bowl = _revolve([(0, 0.01)] + inner[1:] + [(0.1025, 0.0625)] + outer)
    if bowl.volume < 0:
        bowl.invert()
    bowl.export(tmp_path / "bowl.obj")
    sc = load_scene(scene_file(tmp_path, 'name = "ball"\nmass = 0.05\nshapes = [ '
                               '{ type = "sphere", radius = 0.02 } ]', "z = 0.3",
                               object2='[object2]\nname = "bowl"\nkind = "container"\n'
                                       'shapes = [ { type = "mesh", file = "bowl.obj", '
                                       'concave = true } ]'))
    s = object2_surface(sc.object2)
    assert s.height == pytest.approx(bowl.vertices[:, 2].max(), abs=1e-6)
    assert s.floor == pytest.approx(0.01, abs=2e-3)
    assert s.hull.area == pytest.approx(np.pi * 0.105 ** 2, rel=0.05)


def test_container_without_a_floor_is_a_clear_error(tmp_path):
    # a ring of walls with no floor
    ring = trimesh.creation.annulus(r_min=0.09, r_max=0.1, height=0.05)
    ring.apply_translation([0, 0, 0.025])
    ring.export(tmp_path / "ring.obj")
    path = scene_file(tmp_path, 'name = "ball"\nmass = 0.05\nshapes = [ '
                      '{ type = "sphere", radius = 0.02 } ]', "z = 0.3",
                      object2='[object2]\nname = "ring"\nkind = "container"\n'
                              'shapes = [ { type = "mesh", file = "ring.obj", concave = true } ]')
    r = run_cli("describe", path)
    assert r.returncode == 2, r.stderr
    assert "object2.shapes: container 'ring' has no floor below its rim" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


# ------------------------------------------- the example must have gone right

@pytest.mark.parametrize("verb", ["describe", "limits", "label", "run", "evaluate"])
def test_unsettled_example_is_refused(tmp_path, verb):
    path = scene_file(tmp_path, 'name = "die"\nmass = 0.02\nshapes = [ { type = "box", '
                      'size = [0.04, 0.04, 0.04] } ]', "z = 0.85\nduration = 0.05")
    extra = {"label": ["-n", "10", "-o", tmp_path / "d.parquet"],
             "run": ["-n", "10", "--out", tmp_path / "run"],
             "evaluate": ["--out", tmp_path / "ev"]}.get(verb, [])
    r = run_cli(verb, path, *extra)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert "did not come to rest within its duration (0.05 s)" in lines[0]
    assert "ends moving (falling(die))" in lines[0] and "--accept-unsettled" in lines[0]
    # still moving at its end: a longer duration first, and the cap of sampled releases
    assert "[example] duration = 2.05" in lines[0] and "max_duration, now 3 s" in lines[0]


def test_accept_unsettled_goes_on(tmp_path):
    path = scene_file(tmp_path, 'name = "die"\nmass = 0.02\nshapes = [ { type = "box", '
                      'size = [0.04, 0.04, 0.04] } ]', "z = 0.85\nduration = 0.05")
    r = run_cli("describe", path, "--accept-unsettled")
    assert r.returncode == 0, r.stderr
    assert "settled=False" in r.stdout and "falling(die)" in r.stdout
    r = run_cli("limits", path, "--accept-unsettled")
    assert r.returncode == 0, r.stderr


def test_example_rotating_at_the_end_is_refused(tmp_path):
    # a ball thrown spinning, its time up while it still rolls
    path = scene_file(tmp_path, 'name = "ball"\nmass = 0.05\nshapes = [ { type = "sphere", '
                      'radius = 0.02 } ]', "z = 0.771\nvx = 0.3\nwy = 15.0\nduration = 0.5")
    r = run_cli("describe", path)
    assert r.returncode == 2
    assert "did not come to rest" in r.stderr and "ends rotating (rotating_pos_y(ball))" in r.stderr
