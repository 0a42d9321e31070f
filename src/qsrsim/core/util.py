"""Small helpers shared by the commands."""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

from qsrsim.core.errors import InputError


@contextmanager
def atomic_output(path, what: str | None = None):
    """Write a file through a temporary sibling that replaces it at the end.

    Yields the temporary path; when the block finishes it becomes ``path``
    (keeping an existing file's permission bits; a symbolic link is written
    through).  When the block fails, the temporary file is removed and any
    old file is left as it was.  A path that cannot be written is an
    :class:`InputError` naming ``what`` (e.g. ``--facts``) and the path.
    """
    path = Path(os.path.realpath(path))
    label = f"{what} {path}" if what else str(path)
    if path.is_dir():
        raise InputError(f"{label}: cannot write: is a directory; give a file to write")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.exists():
            mode = path.stat().st_mode & 0o7777
        else:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.close(fd)
    except OSError as exc:
        raise InputError(f"{label}: cannot write: {exc.strerror or exc}") from None
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise InputError(f"{label}: cannot write: {exc.strerror or exc}") from None
        raise


def write_text_atomic(path, text: str, what: str | None = None) -> None:
    """Write ``text`` (UTF-8, flushed to disk) through :func:`atomic_output`."""
    with atomic_output(path, what) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())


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
