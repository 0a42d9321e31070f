"""The shape of the code base (docs/architecture.md): modules by role and
of a readable size, short functions, import contracts that see every
circle, and one place per shared fact."""

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import ROOT

SRC = ROOT / "src" / "qsrsim"
MODULE_LINES = 400
MODULE_LINES_WITH_REASON = 500
FUNCTION_LINES = 80


def _modules():
    return sorted(SRC.rglob("*.py"))


def longer_modules_named() -> dict[str, str]:
    """``path -> reason`` of the bullets ``- `src/qsrsim/...py`: reason`` in
    docs/architecture.md's section "Longer modules"."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    section = text.split("## Longer modules", 1)[1].split("\n## ", 1)[0] \
        if "## Longer modules" in text else ""
    return dict(re.findall(r"^- `(src/qsrsim/[\w/]+\.py)`:\s*(\S.*)$", section, re.M))


def test_modules_stay_short_or_say_why():
    named = longer_modules_named()
    over = []
    for path in _modules():
        rel = str(path.relative_to(ROOT))
        lines = len(path.read_text().splitlines())
        limit = MODULE_LINES_WITH_REASON if rel in named else MODULE_LINES
        if lines > limit:
            over.append(f"{rel}: {lines} lines")
    assert over == []


def function_lengths(source: str):
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node.name, node.lineno, node.end_lineno - node.lineno + 1


def test_function_length_counts_def_to_last_line():
    src = "def f():\n    x = 1\n\n    return x\n\nclass C:\n    def g(self):\n        pass\n"
    assert sorted(function_lengths(src)) == [("f", 1, 4), ("g", 7, 2)]


def test_no_function_over_80_lines():
    long = [f"{p.relative_to(ROOT)}:{line} {name} ({n} lines)"
            for p in _modules() for name, line, n in function_lengths(p.read_text())
            if n > FUNCTION_LINES]
    assert long == []


def _lint_imports(*args, cwd=ROOT):
    exe = Path(sys.executable).with_name("lint-imports")
    return subprocess.run([str(exe), *args], cwd=cwd, capture_output=True, text=True)


def test_import_contracts_are_kept():
    proc = _lint_imports("--no-cache")     # no cache folder in the checkout
    assert proc.returncode == 0, proc.stdout[-4000:]
    assert "BROKEN" not in proc.stdout


def test_the_contracts_see_a_circle_through_a_local_import(tmp_path):
    pkg = tmp_path / "probe_pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "first.py").write_text("from probe_pkg import second\n")
    (pkg / "second.py").write_text("def later():\n    from probe_pkg import first\n")
    (tmp_path / ".importlinter").write_text(
        "[importlinter]\nroot_package = probe_pkg\n\n"
        "[importlinter:contract:circles]\nname = circles\ntype = acyclic_siblings\n"
        "ancestors = probe_pkg\n")
    env_path = f"{tmp_path}"
    proc = subprocess.run([str(Path(sys.executable).with_name("lint-imports"))], cwd=tmp_path,
                          capture_output=True, text=True,
                          env={"PYTHONPATH": env_path, "PATH": "/usr/bin:/bin"})
    assert proc.returncode != 0, proc.stdout
    assert "BROKEN" in proc.stdout and "second" in proc.stdout


def test_ruff_is_clean():
    exe = Path(sys.executable).with_name("ruff")
    if not exe.exists():
        pytest.skip("ruff is not installed (pip install -e '.[test]')")
    proc = subprocess.run([str(exe), "check", "--quiet", "--no-cache", "."], cwd=ROOT,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-4000:]


def _occurrences(pattern: str) -> list[str]:
    rx = re.compile(pattern)
    return [f"{p.relative_to(ROOT)}:{i}" for p in _modules()
            for i, line in enumerate(p.read_text().splitlines(), 1) if rx.search(line)]


#: each shared fact and the one line pattern that defines it
ONE_PLACE = {
    "the Wilson interval": r"^def wilson",
    "the inverse incomplete beta (Clopper-Pearson)": r"betaincinv\(",
    "the Clopper-Pearson lower bound": r"^def cp_lower\b",
    "the fixed-sequence test": r"^def fixed_sequence\b",
    "the sampler version": r"^SAMPLER_VERSION\s*=",
    "a box's score in permille": r"np\.floor\(.*\* 1000 \+ 1e-9",
    "index to mask of the boxes": r"np\.maximum\(box, 0\)",
    "the stages of a budget": r"^def plan_stages\b",
    "the parameter table": r"^PARAMETERS\s*=",
    "the input digest of scene and task files": r"^def input_digest\b",
    "a label run's identity": r"^IDENTITY\s*=",
    "a results pair's content hash": r"^def results_hash\b",
    "the warning of a damaged cache entry": r"CacheWarning, stacklevel",
}


@pytest.mark.parametrize("fact", sorted(ONE_PLACE))
def test_one_place_per_fact(fact):
    found = _occurrences(ONE_PLACE[fact])
    assert len(found) == 1, f"{fact}: {found}"
