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


# ----------------------------------------------------------------------
# one writer per output

#: locks this process holds: resolved output path -> [FileLock, depth]
_HELD: dict[str, list] = {}


def _lock_paths(path: Path) -> tuple[Path, Path]:
    """The lock file of output ``path`` and the file naming its holder's pid.

    A folder output is locked by a file inside it; a file output by a
    hidden sibling ``.NAME.lock``.
    """
    if path.is_dir():
        lock = path / ".qsrsim.lock"
    else:
        lock = path.with_name(f".{path.name}.lock")
    return lock, lock.with_name(lock.name + ".pid")


@contextmanager
def output_lock(path, what: str | None = None):
    """Hold the lock of output ``path`` (a file or a folder) for the block.

    Uses :mod:`filelock` (an OS lock that the kernel drops when the
    process dies, so a killed run leaves no stale lock).  When another
    process holds it, raises :class:`InputError`: ``another qsrsim run is
    writing PATH (pid N)``.  Re-entrant within one process (a pipeline
    locks its folder, then the dataset inside it).
    """
    from filelock import FileLock, Timeout  # deferred: start-up time (only writers lock)

    path = Path(os.path.realpath(path))
    key = str(path)
    held = _HELD.get(key)
    if held is not None and held[0].is_locked:
        held[1] += 1
        try:
            yield
        finally:
            held[1] -= 1
        return
    lock_file, pid_file = _lock_paths(path)
    label = f"{what} {path}" if what else str(path)
    try:
        lock_file.parent.mkdir(parents=True, exist_ok=True)
        lock = FileLock(str(lock_file), timeout=0)
        lock.acquire()
    except Timeout:
        try:
            pid = pid_file.read_text().strip() or "unknown"
        except OSError:
            pid = "unknown"
        raise InputError(f"{label}: another qsrsim run is writing {path} (pid {pid}); "
                         "wait for it to finish, or write elsewhere") from None
    except OSError as exc:
        raise InputError(f"{label}: cannot lock for writing: {exc.strerror or exc}") from None
    _HELD[key] = [lock, 1]
    try:
        try:
            pid_file.write_text(f"{os.getpid()}\n")
        except OSError:
            pass
        yield
    finally:
        del _HELD[key]
        try:
            pid_file.unlink(missing_ok=True)
        except OSError:
            pass
        lock.release()


# ----------------------------------------------------------------------
# outputs that would overwrite inputs

def _same_file(a: Path, b: Path) -> bool:
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return os.path.realpath(a) == os.path.realpath(b)


def stream_seed(*entropy: int) -> int:
    """A 63-bit seed from integers (``numpy.random.SeedSequence`` of them):
    the seed of one stream of a run, e.g. (seed, salt, block) or (seed,
    salt, row, attempt)."""
    import numpy as np  # deferred: start-up time (the CLI imports this module)
    a, b = np.random.SeedSequence([int(e) for e in entropy]).generate_state(2, np.uint32)
    return (int(a) << 31) ^ int(b)


def refuse_overwriting_inputs(outputs, inputs) -> None:
    """InputError when an output path is one of the command's inputs.

    ``outputs`` and ``inputs`` are iterables of ``(what, path)``, e.g.
    ``("-o", "d.lp")`` and ``("DATA", "d.parquet")``; ``None`` paths are
    skipped.  Hard links and symbolic links count as the same file.
    """
    ins = [(w, Path(p)) for w, p in inputs if p is not None]
    for what, out in outputs:
        if out is None:
            continue
        out = Path(out)
        for in_what, inp in ins:
            if _same_file(out, inp):
                raise InputError(f"{what} {out}: is the input {in_what} {inp}; "
                                 "refusing to overwrite it (write to another file)")
