"""Scene files and task files share one reader of each part: the TOML
tables, the example, the consts and the input digest.  The digests keep
their definition (the file's bytes, then each file it names, in order)."""
import ast
import hashlib
from pathlib import Path

import pytest
from helpers import ROOT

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


def _urdfs(path: Path) -> set:
    import tomllib
    raw = tomllib.loads(path.read_text())
    tables = [raw.get("object1"), raw.get("object2"), *raw.get("clutter", [])]
    return {(path.parent / s["file"]).resolve() for t in tables if isinstance(t, dict)
            for s in t.get("shapes", []) if isinstance(s, dict) and s.get("type") == "urdf"}


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_scene_digest_is_the_file_then_its_meshes_urdfs_and_logic(path):
    sc = load_scene(path)
    meshes = {s.file for b in (sc.object1, sc.object2, *sc.clutter) for s in b.shapes
              if s.file is not None}
    files = sorted(meshes | _urdfs(path)) + list(sc.logic)
    assert sc.digest == _chain(path.read_bytes(), files)


@pytest.mark.parametrize("path", TASKS, ids=lambda p: p.stem)
def test_task_digest_is_the_file_then_its_meshes(path):
    t = load_task(path, load_vocabulary())
    bodies = (*t.surfaces, *t.clutter, *(o.body for o in t.objects))
    files = sorted({s.file for b in bodies for s in b.shapes if s.file is not None})
    assert t.digest == _chain(path.read_bytes(), files)
    assert all(t.pair_scene(o.body.name).digest == t.digest for o in t.objects)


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
