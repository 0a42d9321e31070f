"""Markers and measurements against hand-computed geometry."""

import math

import numpy as np
import pytest
from helpers import CUBE, model_for
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box as sbox

from qsrsim.world._pybullet import pb
from qsrsim.world.markers import FACES, object1_markers
from qsrsim.world.measure import BodyState, measure
from qsrsim.world.model import Body, Shape
from qsrsim.world.rotations import euler_to_matrix, euler_to_quat, matrix_to_euler, quat_to_matrix
from qsrsim.world.surfaces import object2_surface, xy_relations


@given(st.tuples(*[st.floats(-3.1, 3.1)] * 3))
@settings(max_examples=60, deadline=None)
def test_euler_matches_pybullet(rpy):
    q = euler_to_quat(rpy)
    assert np.allclose(np.abs(np.dot(q, pb.getQuaternionFromEuler(rpy))), 1.0, atol=1e-9)
    R = np.array(pb.getMatrixFromQuaternion(q)).reshape(3, 3)
    assert np.allclose(R, euler_to_matrix(rpy), atol=1e-9)
    assert np.allclose(quat_to_matrix(q), R, atol=1e-9)
    assert np.allclose(euler_to_matrix(matrix_to_euler(R)), R, atol=1e-7)


def test_box_markers_faces_lie_on_their_faces():
    m = object1_markers(CUBE, seed=1)
    assert len(m.points) == 208  # 200 random + 8 corners
    for i, face in enumerate(FACES[:6]):
        pts = m.points[m.faces == i]
        assert len(pts) > 10, face
        axis, sign = divmod(i, 2)[0], (1 if i % 2 == 0 else -1)
        axis = {"top": 2, "bottom": 2, "front": 0, "back": 0, "left": 1, "right": 1}[face]
        sign = 1 if face in ("top", "front", "left") else -1
        assert np.allclose(pts[:, axis], sign * 0.02)
    assert np.all(np.abs(m.points) <= 0.02 + 1e-12)


def test_sphere_and_cylinder_faces():
    ball = Body(name="ball", shapes=(Shape("sphere", radius=0.05),), mass=0.1)
    m = object1_markers(ball, seed=2)
    assert set(m.faces) == {6}
    assert np.allclose(np.linalg.norm(m.points, axis=1), 0.05, atol=1e-3)
    can = Body(name="can", shapes=(Shape("cylinder", radius=0.03, length=0.1),), mass=0.1)
    m = object1_markers(can, seed=3)
    names = set(FACES[i] for i in m.faces)
    assert names == {"top", "bottom", "none"}
    assert np.allclose(m.points[m.faces == 0][:, 2], 0.05)
    half = Body(name="half", shapes=(Shape("half_cylinder", radius=0.03, length=0.1),), mass=0.1)
    m = object1_markers(half, seed=4)
    assert set(FACES[i] for i in m.faces) == {"top", "bottom", "right", "none"}
    assert np.all(m.points[:, 1] >= -1e-12)


def test_lowest_point_of_rotated_box_is_exact():
    model = model_for()
    # 45 degrees about x: an edge points down, half diagonal 0.02*sqrt(2) below
    st_ = BodyState.from_params([0, 0, 1.0, math.pi / 4, 0, 0] + [0] * 6)
    m = measure(model, st_)
    assert m["lowest"] == round(1000 * (1.0 - 0.02 * math.sqrt(2)))
    assert m["highest"] == round(1000 * (1.0 + 0.02 * math.sqrt(2)))
    # a corner down: rotate so that the body diagonal is vertical
    st_ = BodyState.from_params([0, 0, 1.0, math.pi / 4, math.atan(1 / math.sqrt(2)), 0] + [0] * 6)
    assert measure(model, st_)["lowest"] == round(1000 * (1.0 - 0.02 * math.sqrt(3)))


@pytest.mark.parametrize("rpy,up", [
    ((0, 0, 0), "top"), ((math.pi, 0, 0), "bottom"), ((math.pi / 2, 0, 0), "left"),
    ((-math.pi / 2, 0, 0), "right"), ((0, -math.pi / 2, 0), "front"), ((0, math.pi / 2, 0), "back"),
])
def test_face_angles_for_known_rotations(rpy, up):
    model = model_for()
    m = measure(model, BodyState.from_params([0, 0, 1.0, *rpy] + [0] * 6))
    assert m["face_angle"][up] == 0
    opposite = {"top": "bottom", "bottom": "top", "left": "right", "right": "left",
                "front": "back", "back": "front"}[up]
    assert m["face_angle"][opposite] == 3142
    for f, a in m["face_angle"].items():
        if f not in (up, opposite):
            assert a == 1571


def test_tilt_and_heading():
    model = model_for()
    m = measure(model, BodyState.from_params([0, 0, 1, 0.3, 0, 0] + [0] * 6))
    assert m["tilt"] == 300
    # rolling about +x tips the top axis towards -y (south)
    assert m["tilt_heading"] == round(-1000 * math.pi / 2)


def test_velocities_in_integer_units():
    model = model_for()
    m = measure(model, BodyState.from_params([0, 0, 1, 0, 0, 0, 0.3, -0.4, 0, 1.5, 0, -2.0]))
    assert m["lin_vel"] == [300, -400, 0] and m["speed"] == 500
    assert m["ang_vel"] == [1500, 0, -2000] and m["ang_speed"] == 2500


TABLE = sbox(-0.5, -0.3, 0.5, 0.3)


def square(cx, cy, h=0.02):
    return np.array([[cx - h, cy - h], [cx + h, cy - h], [cx + h, cy + h], [cx - h, cy + h]])


@pytest.mark.parametrize("centre,overlap,gap,bgap", [
    ((0.0, 0.0), 0.0016, 0.0, 0.28),          # NTPP: well inside
    ((0.48, 0.0), 0.0016, 0.0, 0.0),          # TPP: touching the edge from inside
    ((0.5, 0.0), 0.0008, 0.0, 0.0),           # PO: half over the edge
    ((0.52, 0.0), 0.0, 0.0, 0.0),             # EC: touching from outside
    ((0.60, 0.0), 0.0, 0.08, 0.08),           # DC: 8 cm away
])
def test_xy_relation_hand_cases(centre, overlap, gap, bgap):
    a1, a2, ov, g, bg = xy_relations(square(*centre)[None], TABLE)[0]
    assert a1 == pytest.approx(0.0016) and a2 == pytest.approx(0.6)
    assert ov == pytest.approx(overlap, abs=1e-12)
    assert g == pytest.approx(gap, abs=1e-12) and bg == pytest.approx(bgap, abs=1e-12)


def test_table_surface_markers_on_boundary():
    model = model_for()
    s = model.surface
    assert s.height == pytest.approx(0.75) and s.floor is None
    assert s.hull.area == pytest.approx(0.6)
    pts = s.markers.points
    on_edge = np.isclose(np.abs(pts[:, 0]), 0.5) | np.isclose(np.abs(pts[:, 1]), 0.3)
    assert on_edge.all() and np.allclose(pts[:, 2], 0.75)


def test_container_rim_and_floor():
    walls = (Shape("box", size=(0.4, 0.4, 0.02), offset=(0, 0, 0.01)),
             Shape("box", size=(0.02, 0.4, 0.2), offset=(0.19, 0, 0.1)),
             Shape("box", size=(0.02, 0.4, 0.2), offset=(-0.19, 0, 0.1)),
             Shape("box", size=(0.36, 0.02, 0.2), offset=(0, 0.19, 0.1)),
             Shape("box", size=(0.36, 0.02, 0.2), offset=(0, -0.19, 0.1)))
    s = object2_surface(Body(name="basket", shapes=walls, kind="container"))
    assert s.height == pytest.approx(0.2) and s.floor == pytest.approx(0.02)
    assert s.hull.area == pytest.approx(0.16)
    rim = s.markers.points[s.markers.faces == 0]
    assert np.allclose(rim[:, 2], 0.2)


def test_semicircular_top():
    top = (Shape("half_cylinder", radius=0.5, length=0.04, offset=(0, 0, 0.73)),)
    s = object2_surface(Body(name="half_table", shapes=top))
    assert s.height == pytest.approx(0.75)
    assert s.hull.area == pytest.approx(math.pi * 0.25 / 2, rel=0.01)
    assert s.hull.bounds[1] == pytest.approx(0.0, abs=1e-9)


def test_batch_measurement_equals_one_by_one():
    from shapely.geometry import MultiPoint

    def xy_relation(points, other):  # the same quantities, one state at a time
        hull = MultiPoint(points[:, :2]).convex_hull
        return (hull.area, other.area, hull.intersection(other).area, hull.distance(other),
                hull.exterior.distance(other.exterior))
    from qsrsim.world.measure import measure_batch
    model = model_for()
    rng = np.random.default_rng(4)
    states = [BodyState.from_params(np.concatenate([rng.uniform(-0.7, 0.7, 2),
                                                    rng.uniform(0, 1, 1),
                                                    rng.uniform(-3.2, 3.2, 3),
                                                    rng.uniform(-2, 2, 6)]))
              for _ in range(300)]
    states.append(BodyState.from_params([0, 0, 0.77, math.pi, 0, 0] + [0] * 6))
    batch = measure_batch(model, states)
    for s, m in zip(states, batch):
        assert m == measure(model, s)
        R = quat_to_matrix(s.orientation)
        rel = xy_relation(model.hull_points @ R.T + s.position, model.surface.hull)
        assert m["xy"] == tuple(round(v * f) for v, f in zip(rel, (1e6, 1e6, 1e6, 1e3, 1e3)))
        lowest = (model.markers.points @ R.T + s.position)[:, 2].min()
        assert m["lowest"] == round(1000 * float(lowest))
