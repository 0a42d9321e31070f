"""Bounded convex decomposition (CoACD in a capped child, cached) and
meshes that are their own decomposition (issue 22, items 1 and 2)."""

from __future__ import annotations

import pickle
import time
import warnings

import numpy as np
import pytest
import trimesh
from helpers import run_cli

from qsrsim.core.errors import CacheWarning
from qsrsim.world import decompose
from qsrsim.world.mass import GeometryWarning
from qsrsim.world.mesh_pieces import union_mass_properties
from qsrsim.world.scene import load_scene
from qsrsim.world.sim import Simulator

#: the caps of these tests: small, so that a run past them ends quickly
SMALL = decompose.Caps(memory_mb=256, time_s=5)


def _u_parts():
    parts = [trimesh.creation.box(extents=[0.1, 0.1, 0.02])]
    for dx in (0.04, -0.04):
        wall = trimesh.creation.box(extents=[0.02, 0.1, 0.1])
        wall.apply_translation([dx, 0, 0.04])
        parts.append(wall)
    return parts


def u_solid() -> trimesh.Trimesh:
    """A U (floor and two walls) as one watertight concave solid."""
    return trimesh.boolean.union(_u_parts())


def torus() -> trimesh.Trimesh:
    """A finely tessellated torus: watertight and concave, and more than CoACD
    finishes within SMALL's 5 s."""
    return trimesh.creation.torus(0.05, 0.015, major_sections=128, minor_sections=64)


def scene_text(mesh_line: str, extra: str = "") -> str:
    return f'''name = "s"
{extra}
[object1]
name = "u"
mass = 0.1
shapes = [ {mesh_line} ]
[object2]
name = "table"
shapes = [ {{ type = "box", size = [1.0, 0.6, 0.04], offset = [0.0, 0.0, 0.73] }} ]
[example]
z = 0.80
'''


def test_child_under_small_caps_decomposes_a_small_concave_mesh(tmp_path, monkeypatch):
    monkeypatch.setenv("QSRSIM_CACHE", str(tmp_path))
    m = u_solid()
    start = time.monotonic()
    parts = decompose.convex_parts(m.vertices, m.faces, SMALL)
    assert time.monotonic() - start < SMALL.time_s + 2
    assert len(parts) >= 3
    volume = sum(trimesh.convex.convex_hull(p).volume for p in parts)
    assert volume == pytest.approx(m.volume, rel=0.1)
    # cached by digest, CoACD's version and settings: the second call reads
    # it even with caps no child could meet
    assert len(list((tmp_path / "coacd").glob("*.npz"))) == 1
    again = decompose.convex_parts(m.vertices, m.faces, decompose.Caps(64, 0.001))
    assert all(np.array_equal(a, b) for a, b in zip(parts, again))


def test_a_damaged_cache_entry_is_decomposed_again_with_one_warning(tmp_path, monkeypatch):
    monkeypatch.setenv("QSRSIM_CACHE", str(tmp_path))
    m = u_solid()
    parts = decompose.convex_parts(m.vertices, m.faces, SMALL)
    entry, = (tmp_path / "coacd").glob("*.npz")
    good = entry.read_bytes()
    damaged = {"truncated": good[:len(good) // 2], "not npz": b"junk",
               "no part": decompose._pack({"n": np.array(0)}),
               "not finite": decompose._pack({"n": np.array(1),
                                              "p0": np.full((4, 3), np.nan)}),
               "not 3-D": decompose._pack({"n": np.array(1), "p0": np.zeros((4, 2))})}
    for what, data in damaged.items():
        entry.write_bytes(data)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            again = decompose.convex_parts(m.vertices, m.faces, SMALL)
        said = [str(w.message) for w in caught if issubclass(w.category, CacheWarning)]
        assert len(said) == 1 and str(entry) in said[0], (what, said)
        assert "damaged" in said[0] and "decomposes the mesh again" in said[0]
        assert len(again) == len(parts), what
        # the entry was replaced by a whole one: read back without a child
        back = decompose.convex_parts(m.vertices, m.faces, decompose.Caps(64, 0.001))
        assert all(np.array_equal(a, b) for a, b in zip(again, back)), what


def test_child_past_its_caps_fails_within_them(tmp_path, monkeypatch):
    monkeypatch.setenv("QSRSIM_CACHE", str(tmp_path))
    m = torus()
    start = time.monotonic()
    with pytest.raises(decompose.DecompositionFailed, match="ran out of time"):
        decompose.convex_parts(m.vertices, m.faces, SMALL)
    assert time.monotonic() - start < SMALL.time_s + 2
    assert not list((tmp_path / "coacd").glob("*.npz"))     # failures are not cached
    # 64 MB of address space: the child cannot even map numpy's libraries
    with pytest.raises(decompose.DecompositionFailed, match=r"ran out of memory \(64 MB\)"):
        decompose.run_child(m.vertices, m.faces, decompose.Caps(64, 5))


def test_past_the_caps_the_hull_is_used_with_one_warning(tmp_path):
    torus().export(tmp_path / "torus.obj")
    path = tmp_path / "s.toml"
    path.write_text(scene_text('{ type = "mesh", file = "torus.obj" }',
                               "[decomposition]\nmemory_mb = 256\ntime_s = 5"))
    start = time.monotonic()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sc = load_scene(path)
    assert time.monotonic() - start < 5 + 5
    ours = [w for w in caught if issubclass(w.category, GeometryWarning)]
    assert len(ours) == 1, [str(w.message) for w in caught]
    text = str(ours[0].message)
    assert "torus.obj" in text and "ran out of time (5 s)" in text and "convex hull" in text
    assert not sc.object1.shapes[0].concave and not sc.object1.shapes[0].parts


@pytest.mark.slow
def test_concave_true_past_the_caps_is_exit_2_naming_mesh_and_cap(tmp_path):
    torus().export(tmp_path / "torus.obj")
    path = tmp_path / "s.toml"
    path.write_text(scene_text('{ type = "mesh", file = "torus.obj", concave = true }',
                               "[decomposition]\nmemory_mb = 256\ntime_s = 5"))
    start = time.monotonic()
    r = run_cli("describe", path)
    assert time.monotonic() - start < 5 + 15
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "torus.obj" in lines[0] and "ran out of time (5 s)" in lines[0]
    assert "256 MB" in lines[0] and "object1.shapes" in lines[0]


def test_bad_decomposition_key_is_exit_2(tmp_path):
    u_solid().export(tmp_path / "u.obj")
    path = tmp_path / "s.toml"
    path.write_text(scene_text('{ type = "mesh", file = "u.obj" }',
                               "[decomposition]\nmemory_mb = 10"))
    r = run_cli("limits", path)
    assert r.returncode == 2 and "decomposition.memory_mb" in r.stderr
    assert "Traceback" not in r.stderr


def test_decomposed_parts_travel_inside_the_scene(tmp_path, monkeypatch):
    monkeypatch.setenv("QSRSIM_CACHE", str(tmp_path / "cache"))
    u_solid().export(tmp_path / "u.obj")
    path = tmp_path / "s.toml"
    path.write_text(scene_text('{ type = "mesh", file = "u.obj" }'))
    sc = load_scene(path)
    shape = sc.object1.shapes[0]
    assert shape.parts_from == "coacd" and len(shape.parts) >= 3
    # what a worker gets (the pickled scene) holds the parts; no cache needed
    monkeypatch.setenv("QSRSIM_CACHE", str(tmp_path / "elsewhere"))
    moved = pickle.loads(pickle.dumps(sc)).object1.shapes[0]
    assert len(moved.parts) == len(shape.parts)
    assert all(np.array_equal(a, b) for a, b in zip(moved.parts, shape.parts))


# ------------------------------------------- meshes made of convex pieces

def two_boxes_obj(path, size=(0.1, 0.05, 0.05), shift=0.05):
    """An OBJ of two objects: equal boxes overlapping by half along x."""
    lines = []
    for k, dx in enumerate((0.0, shift)):
        box = trimesh.creation.box(extents=size)
        box.apply_translation([dx, 0, 0])
        lines.append(f"o box{k}")
        base = 8 * k
        lines += [f"v {x:.9f} {y:.9f} {z:.9f}" for x, y, z in box.vertices]
        lines += [f"f {a + 1 + base} {b + 1 + base} {c + 1 + base}" for a, b, c in box.faces]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_overlapping_boxes_count_their_common_volume_once(tmp_path):
    # Worked by hand: boxes 0.10 x 0.05 x 0.05 m at x in [-0.05, 0.05] and
    # [0, 0.10] overlap in [0, 0.05]; their union is one 0.15 x 0.05 x 0.05 box
    # centred at x = 0.025.  At 0.3 kg its inertia is diag(m (b^2 + c^2) / 12,
    # m (a^2 + c^2) / 12, m (a^2 + b^2) / 12) = diag(1.25e-4, 6.25e-4,
    # 6.25e-4) kg m^2.  Counting the overlap twice would weigh x in [0, 0.05]
    # double: Iyy = Izz = 5.0e-4 instead (20 % low).
    two_boxes_obj(tmp_path / "two.obj")
    path = tmp_path / "s.toml"
    path.write_text(scene_text('{ type = "mesh", file = "two.obj" }').replace(
        "mass = 0.1", "mass = 0.3"))
    with warnings.catch_warnings():
        warnings.simplefilter("error", GeometryWarning)
        sc = load_scene(path)
    shape = sc.object1.shapes[0]
    assert shape.parts_from == "file" and len(shape.parts) == 2   # no CoACD
    inertial = sc.object1.inertial
    exact_c = np.array([0.025, 0.0, 0.0])
    exact_I = np.diag([0.3 * (0.05 ** 2 + 0.05 ** 2) / 12, 0.3 * (0.15 ** 2 + 0.05 ** 2) / 12,
                       0.3 * (0.15 ** 2 + 0.05 ** 2) / 12])
    err_c = np.abs(np.asarray(inertial.center) - exact_c).max()
    err_I = np.abs(np.asarray(inertial.inertia) - exact_I).max() / exact_I.max()
    # the union is built in manifold3d's single precision: 3e-8 of the value
    assert err_c < 1e-8 and err_I < 1e-6, (err_c, err_I)
    # counting the overlap twice (the two boxes' own mass properties summed)
    # is off by 20 % in Iyy: the check above can fail
    from qsrsim.world.mass import combine
    box_I = np.diag([0.05 ** 2 + 0.05 ** 2, 0.1 ** 2 + 0.05 ** 2, 0.1 ** 2 + 0.05 ** 2]) / 12
    _, _, naive = combine([(0.15, [0, 0, 0], 0.15 * box_I), (0.15, [0.05, 0, 0], 0.15 * box_I)])
    assert abs(naive[1, 1] - exact_I[1, 1]) / exact_I[1, 1] > 0.1
    V, _, _ = union_mass_properties(shape.parts)
    assert V == pytest.approx(0.15 * 0.05 * 0.05, rel=1e-6)
    with Simulator(sc) as sim:
        r = sim.release(np.array([0, 0, 0.8] + [0] * 9))
    assert r.ok and r.settled


def test_voxel_fallback_names_its_error(tmp_path):
    # the fallback of the union (voxels, VOXELS cells along the largest
    # side) on the same two boxes: error of the order of a cell
    from qsrsim.world.mesh_pieces import _voxel_mass_properties
    hulls = []
    for dx in (0.0, 0.05):
        b = trimesh.creation.box(extents=(0.1, 0.05, 0.05))
        b.apply_translation([dx, 0, 0])
        hulls.append(b)
    V, C, I = _voxel_mass_properties(hulls)
    assert V == pytest.approx(0.15 * 0.05 * 0.05, rel=0.03)
    assert C == pytest.approx([0.025, 0, 0], abs=1e-3)
    exact = np.diag([0.05 ** 2 + 0.05 ** 2, 0.15 ** 2 + 0.05 ** 2, 0.15 ** 2 + 0.05 ** 2]) \
        * (0.15 * 0.05 * 0.05) / 12
    assert np.abs(I - exact).max() / exact.max() < 0.05


def test_a_concave_piece_is_not_taken_as_convex(tmp_path):
    # one object is the U (concave), the other a box: CoACD's, not the file's
    u = u_solid()
    box = trimesh.creation.box(extents=[0.02, 0.02, 0.02])
    box.apply_translation([0, 0, 0.2])
    trimesh.util.concatenate([u, box]).export(tmp_path / "ub.obj")
    path = tmp_path / "s.toml"
    path.write_text(scene_text('{ type = "mesh", file = "ub.obj" }'))
    sc = load_scene(path)
    assert sc.object1.shapes[0].parts_from == "coacd"


def test_without_coacd_the_hull_unless_concave_is_asked_for(tmp_path, monkeypatch):
    # CoACD absent (as without the decompose extra): the same rule as past
    # the caps; the package's metadata is what qsrsim asks first
    from qsrsim.core.errors import SceneError

    def absent():
        raise ImportError("coacd is not installed")
    monkeypatch.setattr(decompose, "coacd_version", absent)
    u_solid().export(tmp_path / "u.obj")
    path = tmp_path / "s.toml"
    path.write_text(scene_text('{ type = "mesh", file = "u.obj" }'))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sc = load_scene(path)
    ours = [str(w.message) for w in caught if issubclass(w.category, GeometryWarning)]
    assert len(ours) == 1 and "CoACD is not installed" in ours[0] and "u.obj" in ours[0]
    assert not sc.object1.shapes[0].concave
    path.write_text(scene_text('{ type = "mesh", file = "u.obj", concave = true }'))
    with pytest.raises(SceneError, match="needs CoACD"):
        load_scene(path)
