"""The package layout's rules (docs/architecture.md)."""

import ast
import importlib
from pathlib import Path

import pytest

import qsrsim

SRC = Path(qsrsim.__file__).resolve().parent


def _imported_modules(path: Path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name
        elif isinstance(node, ast.ImportFrom) and node.module:
            if node.level:  # relative import: resolve against the file's package
                parts = path.relative_to(SRC.parent).with_suffix("").parts[:-node.level]
                yield ".".join(parts + (node.module,))
            else:
                yield node.module


def test_no_library_module_imports_the_command_line():
    offenders = []
    for path in SRC.rglob("*.py"):
        rel = path.relative_to(SRC)
        if rel.parts[0] == "commands" or rel.name in ("cli.py", "__main__.py"):
            continue
        for mod in _imported_modules(path):
            if mod == "qsrsim.commands" or mod.startswith("qsrsim.commands.") \
                    or mod == "qsrsim.cli":
                offenders.append(f"{rel}: {mod}")
    assert offenders == []


#: package of qsrsim -> packages of qsrsim it must not import: the shared
#: core knows nothing of what runs on it (issue 21: the executor only moves
#: tasks), and a presenter writes what the results it is handed hold
NOT_IMPORTED = {"core": ("sample", "world", "describe", "learn", "allow", "pipeline",
                         "present", "commands"),
                "present": ("pipeline",)}


def _layer_offenders(package: str) -> list[str]:
    offenders = []
    for path in sorted((SRC / package).rglob("*.py")):
        for mod in _imported_modules(path):
            parts = mod.split(".")
            if parts[0] == "qsrsim" and len(parts) > 1 and parts[1] in NOT_IMPORTED[package]:
                offenders.append(f"{path.relative_to(SRC)}: {mod}")
    return offenders


@pytest.mark.parametrize("package", sorted(NOT_IMPORTED))
def test_lower_layers_import_nothing_above_them(package):
    assert _layer_offenders(package) == []


def test_the_layer_check_sees_an_offender():
    bad = SRC / "present" / "_probe_offender.py"
    bad.write_text("def f():\n    from qsrsim.pipeline.safety import RULES\n")
    try:
        assert _layer_offenders("present") == [
            "present/_probe_offender.py: qsrsim.pipeline.safety"]
    finally:
        bad.unlink()


def test_the_check_sees_an_offender(tmp_path):
    bad = SRC / "world" / "_probe_offender.py"
    bad.write_text("from qsrsim.commands import VERBS\n")
    try:
        assert "qsrsim.commands" in set(_imported_modules(bad))
    finally:
        bad.unlink()


def test_public_names_import_from_the_package():
    for name in qsrsim.__all__:
        assert getattr(qsrsim, name) is not None
    from qsrsim import NBinsClassifier, Simulator, run_scene  # noqa: F401
    assert NBinsClassifier.__module__ == "qsrsim.learn.nbins"
    assert importlib.import_module("qsrsim.describe").describe.__module__ \
        == "qsrsim.describe.example"


HEAVY = ("numpy", "clingo", "pybullet", "sklearn", "scipy", "rerun", "pyarrow",
         "matplotlib", "trimesh", "shapely", "pddl", "joblib")


def test_building_the_parser_imports_no_heavy_package():
    """Every verb module is imported to build the parser (``qsrsim --help``),
    so verbs import their heavy modules inside ``run`` (docs/decisions.md)."""
    import subprocess
    import sys
    code = ("import sys; from qsrsim.cli import build_parser; build_parser(); "
            f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]", out


@pytest.mark.slow
def test_every_module_imports_on_its_own():
    """No import cycle: each module imports first in a fresh interpreter."""
    import pkgutil
    import subprocess
    import sys
    names = [m.name for m in pkgutil.walk_packages(qsrsim.__path__, "qsrsim.")
             if not m.name.endswith("__main__")]
    code = ("import importlib, subprocess, sys\n"
            "bad = [n for n in sys.argv[1:] if subprocess.run([sys.executable, '-c', "
            "f'import {n}'], capture_output=True).returncode]\n"
            "print(bad)")
    out = subprocess.run([sys.executable, "-c", code, *names], capture_output=True,
                         text=True, check=True).stdout.strip()
    assert out == "[]", out
