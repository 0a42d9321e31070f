"""Scenes of boxes are measured without trimesh or scipy (issue 16); the
markers, surfaces and hulls must be bit for bit those of the trimesh and
qhull route, which these tests run next to them."""
import numpy as np
import shapely
from hypothesis import example, given, settings
from hypothesis import strategies as st

from qsrsim.world import markers, meshes
from qsrsim.world.markers import object1_markers
from qsrsim.world.measure import SceneModel, _hull_points, _radius_range
from qsrsim.world.meshes import body_mesh, box_mesh, boxes_mesh, shape_mesh
from qsrsim.world.scene import Body, Shape
from qsrsim.world.surfaces import _up_surfaces, object2_surface

sizes = st.tuples(*[st.floats(0.005, 1.0)] * 3)
offsets = st.tuples(*[st.floats(-0.5, 0.5)] * 3)
angles = st.one_of(st.just((0.0, 0.0, 0.0)),
                   st.tuples(*[st.floats(-np.pi, np.pi)] * 3))
boxes = st.builds(lambda s, o, r: Shape("box", size=s, offset=o, rpy=r), sizes, offsets, angles)


def trimesh_markers(body, seed):
    """The markers as drawn through trimesh before issue 16's second pass."""
    import trimesh
    mesh = trimesh.util.concatenate([shape_mesh(s) for s in body.shapes])
    points, tri = trimesh.sample.sample_surface(mesh, body.markers, seed=seed)
    corners = np.vstack([shape_mesh(s).vertices for s in body.shapes])
    return np.vstack([points, corners]), tri


@settings(max_examples=60, deadline=None)
@given(st.lists(boxes, min_size=1, max_size=4), st.integers(0, 2**32 - 1),
       st.integers(1, 300))
# a turn too small for trimesh to turn the normals (CI found it)
@example([Shape("box", size=(1.0, 1.0, 1.0), rpy=(0.0, 0.0, 2.4722061401680948e-08))], 0, 1)
def test_box_meshes_and_markers_equal_trimesh(shapes, seed, n):
    body = Body("b", tuple(shapes), mass=1.0, markers=n)
    ref = body_mesh(body)
    light = boxes_mesh(body)
    assert np.array_equal(light.triangles, ref.triangles)
    assert np.array_equal(light.area_faces, ref.area_faces)
    # for turns under about 1e-6 rad trimesh either keeps the axis normals or
    # computes them again from the triangles, depending on its cache (CI found
    # both); the two differ by about the angle, so compare at 1e-6 and check
    # that the light normals are the triangles' own
    tri = light.triangles
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert np.allclose(light.face_normals, cross / np.linalg.norm(cross, axis=1)[:, None],
                       atol=1e-6)
    assert np.allclose(light.face_normals, ref.face_normals, atol=1e-6)
    for s in shapes:
        assert np.array_equal(box_mesh(s).vertices, shape_mesh(s).vertices)
    points, _ = trimesh_markers(body, seed)
    assert np.array_equal(object1_markers(body, seed).points, points)


@settings(max_examples=60, deadline=None)
@given(boxes, st.integers(0, 2**32 - 1))
def test_single_box_hull_is_its_corners_as_qhull_lists_them(shape, seed):
    from scipy.spatial import ConvexHull
    body = Body("b", (shape,), mass=1.0, markers=200)
    m = object1_markers(body, seed)
    assert np.array_equal(_hull_points(body, m), m.points[ConvexHull(m.points).vertices])
    hull = body_mesh(body).convex_hull
    r = np.linalg.norm(hull.vertices - hull.center_mass, axis=1)
    lo, hi = _radius_range(body)
    assert abs(lo - r.min()) < 1e-12 and abs(hi - r.max()) < 1e-12


@settings(max_examples=40, deadline=None)
@given(st.lists(boxes, min_size=1, max_size=5))
def test_up_surfaces_of_boxes_equal_trimesh(shapes):
    body = Body("t", tuple(shapes))
    ref = _up_surfaces(body_mesh(body))
    got = _up_surfaces(boxes_mesh(body))
    assert list(got) == list(ref)
    for h in ref:
        assert shapely.equals_exact(got[h], ref[h], tolerance=0.0)


def test_the_die_scene_needs_no_trimesh(monkeypatch):
    from helpers import ROOT

    from qsrsim.world.scene import load_scene

    def refuse():
        raise AssertionError("trimesh used for a scene of boxes")

    scene = load_scene(ROOT / "scenes" / "die_table.toml")
    for module in (meshes, markers):
        monkeypatch.setattr(module, "load_trimesh", refuse)
    model = SceneModel.from_scene(scene)
    assert len(model.hull_points) == 8
    surface = object2_surface(scene.object2)
    assert surface.height == 0.75
