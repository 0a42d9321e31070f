"""Scene files and task files share one reader of each part: the TOML
tables, the example, the consts and the input digest.  The digests keep
their definition (the file's bytes, then each file it names, in order):
a scene's is unchanged, a task's now holds its URDF files too, and each
kind of input edited changes the digest of what reads it, only that."""
import ast
import hashlib
from pathlib import Path

import pytest
from helpers import KEYED_EDITS, ROOT, SCENE_INPUTS, TASK_INPUTS, edited, keyed_world

from qsrsim.core.errors import SceneError
from qsrsim.describe.vocabulary import load_vocabulary
from qsrsim.world import part_readers, scene, task, toml_reader
from qsrsim.world.scene import load_scene
from qsrsim.world.task import load_task

WORLD = ROOT / "src" / "qsrsim" / "world"
SCENES = sorted(p for p in (ROOT / "scenes").rglob("*.toml")
                if "tasks" not in p.parts and "models" not in p.parts)
TASKS = sorted((ROOT / "scenes" / "tasks").glob("*.toml"))


def _chain(data: bytes, files) -> str:
    """The digest as it was defined when scene and task files had one each."""
    digest = hashlib.sha256(data).hexdigest()
    for f in files:
        digest = hashlib.sha256((digest + hashlib.sha256(Path(f).read_bytes()).hexdigest())
                                .encode()).hexdigest()
    return digest


def _urdfs(path: Path, keys=("object1", "object2", "clutter")) -> set:
    """The URDF files the tables ``keys`` of a scene or task file name."""
    import tomllib
    raw = tomllib.loads(path.read_text())
    tables = [t for k in keys for t in (raw.get(k) if isinstance(raw.get(k), list)
                                        else [raw.get(k)])]
    return {(path.parent / s["file"]).resolve() for t in tables if isinstance(t, dict)
            for s in t.get("shapes", []) if isinstance(s, dict) and s.get("type") == "urdf"}


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_scene_digest_is_the_file_then_its_meshes_urdfs_and_logic(path):
    sc = load_scene(path)
    meshes = {s.file for b in (sc.object1, sc.object2, *sc.clutter) for s in b.shapes
              if s.file is not None}
    files = sorted(meshes | _urdfs(path)) + list(sc.logic)
    assert sc.digest == _chain(path.read_bytes(), files)


def _task_digest(path: Path) -> tuple[str, str]:
    """A task's digest, and the one it had before its URDF files were in it."""
    t = load_task(path, load_vocabulary())
    bodies = (*t.surfaces, *t.clutter, *(o.body for o in t.objects))
    meshes = {s.file for b in bodies for s in b.shapes if s.file is not None}
    assert all(t.pair_scene(o.body.name).digest == t.digest for o in t.objects)
    return t.digest, _chain(path.read_bytes(), sorted(meshes))


@pytest.mark.parametrize("path", TASKS, ids=lambda p: p.stem)
def test_task_digest_is_the_file_then_its_meshes_and_urdfs(path):
    digest, before = _task_digest(path)
    urdfs = _urdfs(path, ("surface", "clutter", "object"))
    t = load_task(path, load_vocabulary())
    bodies = (*t.surfaces, *t.clutter, *(o.body for o in t.objects))
    meshes = {s.file for b in bodies for s in b.shapes if s.file is not None}
    assert digest == _chain(path.read_bytes(), sorted(meshes | urdfs))
    # the shipped tasks name no URDF: their digests, and their plan worlds, stay
    assert not urdfs and digest == before


def test_a_task_with_a_urdf_has_a_new_digest_and_scenes_keep_theirs(tmp_path):
    scene_path, task_path = keyed_world(tmp_path)
    digest, before = _task_digest(task_path)
    assert digest != before                       # the URDF was not in it
    sc = load_scene(scene_path)
    meshes = {s.file for s in sc.object1.shapes + sc.object2.shapes if s.file}
    assert meshes == {tmp_path / "cube.obj", tmp_path / "slab.obj"}
    assert sc.object1.models == (tmp_path / "cube.urdf",)
    assert sc.digest == _chain(scene_path.read_bytes(),
                               sorted(meshes | _urdfs(scene_path)) + list(sc.logic))


@pytest.mark.parametrize("kind", sorted(KEYED_EDITS))
def test_each_input_edited_changes_the_digest_of_what_reads_it(tmp_path, kind):
    scene_path, task_path = keyed_world(tmp_path)

    def digests():
        return load_scene(scene_path).digest, load_task(task_path, load_vocabulary()).digest

    first = digests()
    with edited(tmp_path, kind):
        now = digests()
    assert (now[0] != first[0]) == (kind in SCENE_INPUTS), kind
    assert (now[1] != first[1]) == (kind in TASK_INPUTS), kind
    assert digests() == first                     # put back: the same digests


def _calls(module) -> set[str]:
    tree = ast.parse(Path(module.__file__).read_text())
    return {n.func.id if isinstance(n.func, ast.Name) else n.func.attr
            for n in ast.walk(tree) if isinstance(n, ast.Call)
            and isinstance(n.func, (ast.Name, ast.Attribute))}


def test_scene_and_task_files_use_the_one_reader_of_each_part():
    shared = {"read_example", "check_duration", "read_consts", "check_consts",
              "input_digest", "read_physics", "read_body", "clutter_body"}
    for module in (scene, task):
        assert shared <= _calls(module), module.__name__
        assert "sha256" not in _calls(module), module.__name__
        assert "check_constants" not in _calls(module), module.__name__
    assert _calls(toml_reader) >= {"sha256"}
    defined = {n.name for p in WORLD.glob("*.py")
               for n in ast.walk(ast.parse(p.read_text()))
               if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    assert "with_placed" not in defined and "_Reader" not in defined
    assert part_readers.TomlReader is toml_reader.TomlReader


def test_world_imports_no_higher_layer():
    higher = ("learn", "describe", "allow", "sample", "present", "pipeline", "commands",
              "cli")
    for p in WORLD.glob("*.py"):
        for n in ast.walk(ast.parse(p.read_text())):
            if isinstance(n, ast.ImportFrom) and n.module and n.module.startswith("qsrsim."):
                assert n.module.split(".")[1] not in higher, (p.name, n.module)


def test_toml_reader_names_file_and_key(tmp_path):
    path = tmp_path / "x.toml"
    r = toml_reader.TomlReader(path, {"a": {"b": "x"}}, "")
    inner = r.table_of("a")
    with pytest.raises(SceneError, match=r"x\.toml: a\.b: expected a number, got 'x'"):
        inner.number("b")
    inner = r.table_of("a")
    with pytest.raises(SceneError, match=r"a\.b: unknown key"):
        inner.finish()
