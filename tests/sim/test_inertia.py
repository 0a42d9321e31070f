"""Inertias a rigid body can have (issue 22, item 3): a URDF's placeholder
inertia is replaced by the solid's, a valid unusual one is kept, and
``qsrsim describe`` says where mass, centre of mass and inertia came from.
Every expected value is worked by hand in the comments."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from helpers import run_cli

from qsrsim.world.mass import GeometryWarning, impossible_inertia
from qsrsim.world.scene import load_scene

# a 6 x 3 x 3 cm brick of 0.1 kg: its solid inertia about the centre is
# diag(m (b^2 + c^2), m (a^2 + c^2), m (a^2 + b^2)) / 12
#   = diag(0.1 * 0.0018, 0.1 * 0.0045, 0.1 * 0.0045) / 12
#   = diag(1.5e-5, 3.75e-5, 3.75e-5) kg m^2;
# the bound mass x (largest side)^2 is 0.1 x 0.06^2 = 3.6e-4 kg m^2
SOLID = np.diag([1.5e-5, 3.75e-5, 3.75e-5])


def brick_urdf(folder, ixx, iyy, izz, name="brick"):
    path = folder / f"{name}.urdf"
    path.write_text(f"""<?xml version="1.0"?>
<robot name="{name}">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/>
    </inertial>
    <collision><geometry><box size="0.06 0.03 0.03"/></geometry></collision>
  </link>
</robot>
""")
    return path


def scene(folder, urdf, extra=""):
    path = folder / "s.toml"
    path.write_text(f'''name = "s"
[object1]
name = "brick"
{extra}
shapes = [ {{ type = "urdf", file = "{urdf.name}" }} ]
[object2]
name = "table"
shapes = [ {{ type = "box", size = [1.0, 0.6, 0.04], offset = [0.0, 0.0, 0.73] }} ]
[example]
z = 0.78
''')
    return path


def load(path):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sc = load_scene(path)
    return sc, [str(w.message) for w in caught if issubclass(w.category, GeometryWarning)]


def test_the_bound_and_the_triangle_inequality_worked_by_hand():
    assert impossible_inertia(SOLID, 0.1, 0.06) == ""
    # 1 kg m^2 > 3.6e-4 kg m^2
    assert "exceeds" in impossible_inertia(np.eye(3), 0.1, 0.06)
    # 1e-5 + 1e-5 < 3e-5
    assert "triangle" in impossible_inertia(np.diag([1e-5, 1e-5, 3e-5]), 0.1, 0.06)
    # short of it by 0.17 % (CAD rounding, within TRIANGLE_TOL = 1 %) is kept,
    # by 3.3 % is not
    assert impossible_inertia(np.diag([1e-5, 1.995e-5, 3e-5]), 0.1, 0.06) == ""
    assert "triangle" in impossible_inertia(np.diag([1e-5, 1.9e-5, 3e-5]), 0.1, 0.06)
    # a flat plate of the same extent: I3 = I1 + I2 exactly is possible
    assert impossible_inertia(np.diag([1e-5, 2e-5, 3e-5]), 0.1, 0.06) == ""
    assert "not positive" in impossible_inertia(np.diag([1.0, 1.0, 0.0]), 0.1, 0.06)
    # just under and just over the bound
    assert impossible_inertia(np.diag([2e-4, 2e-4, 3.59e-4]), 0.1, 0.06) == ""
    assert impossible_inertia(np.diag([2e-4, 2e-4, 3.61e-4]), 0.1, 0.06) != ""


def test_placeholder_inertia_is_replaced_by_the_solids_with_one_warning(tmp_path):
    sc, warned = load(scene(tmp_path, brick_urdf(tmp_path, 1, 1, 1)))
    assert len(warned) == 1
    assert "brick.urdf" in warned[0] and "[1, 1, 1]" in warned[0]
    assert "3.6e-04" in warned[0] or "0.00036" in warned[0]
    assert np.asarray(sc.object1.inertial.inertia) == pytest.approx(SOLID, rel=1e-9)
    assert sc.object1.inertial.inertia_source == "solid"
    assert sc.object1.inertial.mass_source == "urdf" and sc.object1.mass == 0.1


def test_placeholder_with_a_zero_moment_is_replaced(tmp_path):
    # pybullet_data's random_urdfs ship ixx = iyy = 1, izz = 0
    sc, warned = load(scene(tmp_path, brick_urdf(tmp_path, 1, 1, 0)))
    assert len(warned) == 1 and "not positive" in warned[0]
    assert np.asarray(sc.object1.inertial.inertia) == pytest.approx(SOLID, rel=1e-9)


def test_broken_triangle_inequality_is_replaced(tmp_path):
    sc, warned = load(scene(tmp_path, brick_urdf(tmp_path, 1e-5, 1e-5, 3e-5)))
    assert len(warned) == 1 and "triangle" in warned[0]
    assert np.asarray(sc.object1.inertial.inertia) == pytest.approx(SOLID, rel=1e-9)


def test_valid_but_unusual_inertia_is_kept(tmp_path):
    # a hollow brick of the same mass: its moments exceed the solid's
    # (2e-5 > 1.5e-5, 5e-5 > 3.75e-5) but stay under 3.6e-4 and obey the
    # triangle inequality (2e-5 + 5e-5 >= 5e-5)
    sc, warned = load(scene(tmp_path, brick_urdf(tmp_path, 2e-5, 5e-5, 5e-5)))
    assert warned == []
    assert np.asarray(sc.object1.inertial.inertia) == pytest.approx(
        np.diag([2e-5, 5e-5, 5e-5]), rel=1e-9)
    assert sc.object1.inertial.inertia_source == "urdf"


def test_keep_urdf_inertia_keeps_the_placeholder(tmp_path):
    sc, warned = load(scene(tmp_path, brick_urdf(tmp_path, 1, 1, 1), "keep_urdf_inertia = true"))
    assert warned == []
    assert np.asarray(sc.object1.inertial.inertia) == pytest.approx(np.eye(3))


def test_describe_says_where_mass_properties_came_from(tmp_path):
    path = scene(tmp_path, brick_urdf(tmp_path, 1, 1, 1))
    r = run_cli("describe", path)
    assert r.returncode == 0, r.stderr
    line = [x for x in r.stdout.splitlines() if x.startswith("brick: mass")]
    assert len(line) == 1
    assert "mass 0.1 kg from the URDF's <inertial>" in line[0]
    assert "centre of mass [0, 0, 0] m from the URDF's <inertial>" in line[0]
    assert "inertia [1.5e-05, 3.75e-05, 3.75e-05] kg m^2 from the solid" in line[0]
    warned = [x for x in r.stderr.splitlines() if "warning" in x]
    assert len(warned) == 1 and "brick.urdf" in warned[0]
