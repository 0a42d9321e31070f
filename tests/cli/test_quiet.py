"""Quiet libraries (issue 22, item 4): the parser noise of yourdfpy, lxml
and trimesh never reaches the terminal, and qsrsim's own warnings appear
once per command, also when worker processes simulate the same model."""

from __future__ import annotations

import pytest
from helpers import run_cli

URDF = """<?xml version="0.0" ?>
<robot name="brick">
  <link name="base">
    <inertial>
      <mass value="0.1"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
    </inertial>
    <visual><geometry><mesh filename="brick.obj"/></geometry>
      <material name="nowhere"><texture filename="missing.png"/></material></visual>
    <collision><geometry><mesh filename="brick.obj"/></geometry></collision>
  </link>
</robot>
"""



def _obj() -> str:
    """A 6 x 3 x 3 cm box that names a material library that is not there."""
    import trimesh
    body = trimesh.exchange.obj.export_obj(trimesh.creation.box(extents=[0.06, 0.03, 0.03]))
    return "mtllib missing.mtl\nusemtl nothing\n" + body


SCENE = """name = "s"
[object1]
name = "brick"
shapes = [ { type = "urdf", file = "brick.urdf" } ]
[object2]
name = "table"
shapes = [ { type = "box", size = [1.0, 1.0, 0.04], offset = [0.0, 0.0, 0.73] } ]
[example]
z = 0.78
"""


def _files(folder):
    (folder / "brick.urdf").write_text(URDF)
    (folder / "brick.obj").write_text(_obj())
    (folder / "s.toml").write_text(SCENE)
    return folder / "s.toml"


def test_describe_prints_no_parser_line_and_one_warning(tmp_path):
    r = run_cli("describe", _files(tmp_path))
    assert r.returncode == 0, r.stderr
    lines = r.stderr.strip().splitlines()
    # without the quieting, yourdfpy logs two lines about version '0.0'
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("qsrsim: warning:") and "brick.urdf" in lines[0]
    assert "Unsupported version" not in r.stdout + r.stderr


@pytest.mark.slow      # about 25 s: the example, two workers, four rollouts
def test_label_with_two_workers_warns_once(tmp_path):
    r = run_cli("label", _files(tmp_path), "-n", "4", "--jobs", "2", "--no-progress",
                "-o", tmp_path / "d.parquet")
    assert r.returncode == 0, r.stderr
    warned = [x for x in r.stderr.splitlines() if "warning" in x.lower()]
    assert len(warned) == 1, r.stderr
    assert "Unsupported version" not in r.stdout + r.stderr
