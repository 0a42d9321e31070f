"""Make the model files of the scenes rock_table and toy_urdf_table.

    python scenes/models/make_models.py [FOLDER]     (default: this folder)

Writes ``rock.obj`` (an irregular stone: the convex hull of random points
on a squat ellipsoid, none of whose face normals lies within 3 degrees of
a body axis, so it has no flat face along an axis) and ``toy/toy.urdf``
with ``toy/meshes/body.obj`` (a robotics-style model: a unit-cube mesh
scaled per axis by the URDF, a foot joined by a fixed joint, a
``package://`` mesh path and an ``<inertial>`` block whose origin is off
the mesh's origin).  The tests build the same files in temporary folders
with these functions.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import trimesh

#: cosine of 3 degrees: qsrsim names a face only within this of an axis
AXIS_COS = np.cos(np.radians(3.0))


def irregular_mesh(seed: int = 0, semi_axes=(0.04, 0.032, 0.018), n: int = 40) -> trimesh.Trimesh:
    """The convex hull of ``n`` random points on an ellipsoid, re-drawn until
    no face normal lies within 3 degrees of a body axis."""
    rng = np.random.default_rng(seed)
    axes = np.vstack([np.eye(3), -np.eye(3)])
    while True:
        d = rng.normal(size=(n, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        mesh = trimesh.convex.convex_hull(d * np.asarray(semi_axes))
        if (mesh.face_normals @ axes.T).max() < AXIS_COS:
            return mesh


def write_rock(folder: Path, seed: int = 0) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "rock.obj"
    irregular_mesh(seed).export(path)
    return path


TOY_URDF = """<?xml version="1.0"?>
<robot name="toy">
  <link name="body">
    <inertial>
      <origin xyz="0.004 -0.002 0.012" rpy="0 0 0"/>
      <mass value="{mass}"/>
      <inertia ixx="2.0e-5" ixy="0" ixz="0" iyy="3.0e-5" iyz="0" izz="3.5e-5"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><mesh filename="package://toy/meshes/body.obj" scale="0.06 0.04 0.03"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><mesh filename="package://toy/meshes/body.obj" scale="0.06 0.04 0.03"/></geometry>
    </visual>
  </link>
  <link name="foot">
    <collision>
      <geometry><box size="0.05 0.035 0.004"/></geometry>
    </collision>
  </link>
  <joint name="body_foot" type="fixed">
    <parent link="body"/>
    <child link="foot"/>
    <origin xyz="0 0 -0.002" rpy="0 0 0"/>
  </joint>
</robot>
"""


def write_toy(folder: Path, mass: float = 0.08, joint: str = "fixed") -> Path:
    """``folder/toy/toy.urdf`` and its unit-cube mesh ``folder/toy/meshes/body.obj``."""
    toy = folder / "toy"
    (toy / "meshes").mkdir(parents=True, exist_ok=True)
    trimesh.creation.box(extents=[1.0, 1.0, 1.0]).export(toy / "meshes" / "body.obj")
    text = TOY_URDF.format(mass=mass)
    if joint != "fixed":
        text = text.replace('type="fixed"', f'type="{joint}"').replace(
            "</joint>", '  <axis xyz="0 0 1"/>\n    <limit lower="-1" upper="1" effort="1" '
            'velocity="1"/>\n  </joint>')
    path = toy / "toy.urdf"
    path.write_text(text)
    return path


if __name__ == "__main__":
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent
    print(write_rock(out))
    print(write_toy(out))
