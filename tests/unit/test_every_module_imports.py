"""Every module of src/qsrsim imports, so that the fast subset
(``-m "not slow"``) reaches each module at least once."""

import importlib

from helpers import ROOT

SRC = ROOT / "src"


def modules() -> list[str]:
    """The dotted names of every module under src/qsrsim but ``__main__``
    (importing it would run the command line)."""
    names = []
    for path in sorted((SRC / "qsrsim").rglob("*.py")):
        parts = path.relative_to(SRC).with_suffix("").parts
        if parts[-1] == "__main__":
            continue
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def test_every_module_imports():
    names = modules()
    assert len(names) > 50 and "qsrsim.world.decompose" in names
    failed = []
    for name in names:
        try:
            importlib.import_module(name)
        except Exception as e:          # every failure is listed, not the first
            failed.append(f"{name}: {type(e).__name__}: {e}")
    assert failed == []
