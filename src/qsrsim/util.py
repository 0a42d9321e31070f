"""Small helpers shared by the commands."""

from __future__ import annotations

import os
from pathlib import Path

from qsrsim.errors import InputError


def write_text_atomic(path: Path, text: str, what: str = "output") -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename.

    An existing file is replaced only once the new one is complete; a path
    that cannot be written is an :class:`InputError` naming it.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_text(text)
        tmp.replace(path)
    except OSError as exc:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass
        raise InputError(f"{what} {path}: cannot write ({exc.strerror})") from None


def prepare_folder(path: Path, what: str = "--out") -> Path:
    """Create output folder ``path`` (and parents); InputError naming ``what``."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(f"{what} {path}: exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{what} {path}: cannot create ({exc.strerror})") from None
    return path
