"""Locating the ASP encodings that ship with the package."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path


@lru_cache(maxsize=1)
def logic_dir() -> Path:
    """Return the folder holding the ``.lp`` files of the vocabulary.

    An installed wheel carries them as package data (``qsrsim/logic``); an
    editable install or a plain checkout reads the top-level ``logic/``.
    """
    package = Path(__file__).resolve().parent.parent   # .../qsrsim
    for candidate in (package / "logic", package.parent.parent / "logic"):
        if (candidate / "schema.lp").is_file():
            return candidate
    raise FileNotFoundError(
        "qsrsim's ASP encodings (logic/*.lp) are missing from the installation")


def logic_file(name: str) -> Path:
    """Path of one encoding, e.g. ``logic_file("allowed.lp")``."""
    path = logic_dir() / name
    if not path.is_file():
        raise FileNotFoundError(f"no encoding named {name} in {logic_dir()}")
    return path
