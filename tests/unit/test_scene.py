"""Scene files: loading every shape type, and clear errors for bad ones."""

import textwrap

import numpy as np
import pytest
import trimesh
from helpers import MINIMAL_SCENE

from qsrsim.core.errors import SceneError
from qsrsim.world.scene import load_scene

GOOD = MINIMAL_SCENE


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def test_minimal_scene_defaults(tmp_path):
    s = load_scene(write(tmp_path, GOOD))
    assert s.name == "t" and s.action == "release"
    assert s.object2.kind == "support" and s.object2.surface == "top"
    assert s.object1.markers == 200 and s.object1.friction == 0.6
    assert np.allclose(s.example.vector, [0, 0, 0.8] + [0] * 9)
    assert s.clutter == ()


def test_all_shape_types_and_compounds(tmp_path):
    mesh = trimesh.creation.box(extents=[0.1, 0.1, 0.1])
    mesh.export(tmp_path / "cube.obj")
    s = load_scene(write(tmp_path, """
        name = "all"
        [object1]
        name = "bottle"
        mass = 0.3
        shapes = [ { type = "cylinder", radius = 0.03, length = 0.15 },
                   { type = "cylinder", radius = 0.01, length = 0.05, offset = [0, 0, 0.1] },
                   { type = "sphere", radius = 0.01, offset = [0, 0, 0.13] },
                   { type = "half_cylinder", radius = 0.02, length = 0.01, rpy = [0, 0, 1.0] },
                   { type = "mesh", file = "cube.obj", scale = 0.2 } ]
        [object2]
        name = "basket"
        kind = "container"
        shapes = [ { type = "mesh", file = "cube.obj", concave = true } ]
        [[clutter]]
        shapes = [ { type = "box", size = [0.1, 0.1, 0.1], offset = [0.2, 0.1, 0.8] } ]
        [example]
        vx = 1.5
        """))
    types = [sh.type for sh in s.object1.shapes]
    assert types == ["cylinder", "cylinder", "sphere", "half_cylinder", "mesh"]
    assert s.object1.shapes[1].offset == (0, 0, 0.1)
    assert s.object2.shapes[0].concave and s.object2.kind == "container"
    assert len(s.clutter) == 1 and s.clutter[0].name == "clutter0"
    assert s.example.vector[6] == 1.5


BAD = [
    ("name = [", None, "invalid TOML"),
    (GOOD.replace('mass = 0.02', ''), "object1.mass", "missing"),
    (GOOD.replace('mass = 0.02', 'mass = -1'), "object1.mass", "positive"),
    (GOOD.replace('type = "box", size = [0.04', 'type = "cone", size = [0.04'),
     "object1.shapes[0].type", "expected one of"),
    (GOOD.replace('size = [0.04, 0.04, 0.04]', 'size = [0.04, -0.04, 0.04]'),
     "object1.shapes[0].size", "positive"),
    (GOOD.replace('size = [0.04, 0.04, 0.04]', 'file = "nope.obj"').replace('"box"', '"mesh"'),
     "object1.shapes[0].file", "not found"),
    (GOOD.replace('[example]\nz = 0.8', ''), "example", "missing"),
    (GOOD.replace('z = 0.8', 'z = "high"'), "example.z", "expected a number"),
    (GOOD.replace('z = 0.8', 'zz = 0.8'), "example.zz", "unknown key"),
    (GOOD.replace('name = "table"', 'name = "table"\nkind = "bowl"'), "object2.kind",
     "expected one of"),
    (GOOD.replace('name = "die"', 'name = "Die X"'), "object1.name", "lower-case"),
    (GOOD.replace('shapes = [ { type = "box", size = [0.04, 0.04, 0.04] } ]', 'shapes = []'),
     "object1.shapes", "non-empty"),
]


@pytest.mark.parametrize("text,key,words", BAD)
def test_bad_scene_names_file_and_key(tmp_path, text, key, words):
    p = write(tmp_path, text)
    with pytest.raises(SceneError) as info:
        load_scene(p)
    msg = str(info.value)
    assert str(p) in msg and words in msg
    if key:
        assert key in msg


def test_missing_file():
    with pytest.raises(SceneError, match="no such scene file"):
        load_scene("/nonexistent/scene.toml")


@pytest.mark.parametrize("text,key,words", BAD[:4])
def test_cli_bad_scene_exit_2_without_traceback(tmp_path, cli, text, key, words):
    p = write(tmp_path, text)
    r = cli("describe", p)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    lines = [l for l in r.stderr.splitlines() if l.strip()]
    assert len(lines) == 1 and str(p) in lines[0] and words in lines[0]


def test_shipped_scene_loads(die_scene):
    assert die_scene.object1.name == "die" and die_scene.object2.name == "table"
    assert len(die_scene.object2.shapes) == 5
    assert die_scene.operator is not None and die_scene.operator.name == "release.pddl"
