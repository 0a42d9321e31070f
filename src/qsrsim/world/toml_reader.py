"""Reading TOML files: the bytes, the table and typed access with errors.

:func:`read_toml` reads a scene or task file; :class:`TomlReader` gives
typed access to one of its tables, every problem a
:class:`~qsrsim.core.errors.SceneError` naming the file, the key and what
was expected; :func:`input_digest` is the identity of a file and of the
files it names (:func:`model_files` and its logic files).  Scene files
and task files share all three.
"""

from __future__ import annotations

import hashlib
import math
import re
import tomllib
from collections.abc import Iterable
from pathlib import Path

from qsrsim.core.errors import SceneError

#: a name of the files (objects, actions, constants): usable as an ASP constant
NAME = re.compile(r"^[a-z][a-z0-9_]*$")


def read_toml(path: Path, what: str) -> tuple[dict, bytes]:
    """The TOML table of a scene or task file and the file's bytes (its
    digest); :class:`SceneError` naming the file when it is missing,
    unreadable, not UTF-8 or not TOML (``what``: "scene file", "task
    file")."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise SceneError(path, None, f"no such {what}") from None
    except OSError as exc:
        raise SceneError(path, None, f"cannot read ({exc.strerror})") from None
    try:
        return tomllib.loads(data.decode("utf-8")), data
    except UnicodeDecodeError:
        raise SceneError(path, None, "not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(path, None, f"invalid TOML: {exc}") from None


def model_files(bodies: Iterable) -> list[Path]:
    """Every model file of ``bodies`` (objects of :class:`~qsrsim.world.model.Body`):
    the meshes of their shapes (those a URDF names included) and the URDF
    files themselves (``Body.models``), each once, sorted."""
    files = {s.file for b in bodies for s in b.shapes if s.file is not None}
    return sorted(files | {u for b in bodies for u in b.models})


def input_digest(data: bytes, bodies: Iterable, logic: Iterable[Path] = ()) -> str:
    """The input digest of a scene or task file (sha256, hex): the one
    identity of a file and everything it reads.

    The digest of the file's bytes ``data``, then, for each file in turn
    (the model files of ``bodies``, :func:`model_files`, then the user's
    ``logic`` files in the order the file lists them), the digest of the
    digest so far joined with that file's own digest.  qsrsim's version
    and the vocabulary are not in it: the keys that need them add them.
    """
    digest = hashlib.sha256(data).hexdigest()
    for f in [*model_files(bodies), *logic]:
        digest = hashlib.sha256((digest + hashlib.sha256(f.read_bytes()).hexdigest())
                                .encode()).hexdigest()
    return digest


class TomlReader:
    """Typed access to one TOML table, with errors naming file and key.

    Parameters
    ----------
    path : Path
        The file the table comes from (named by every error).
    table : dict
        The table, as :mod:`tomllib` gives it.
    prefix : str
        The table's key in the file ("" for the top level,
        ``"object1"``, ``"clutter[0]"``, ...), the prefix of the keys that
        errors name.

    Every accessor records the key as used; :meth:`finish` refuses the
    keys of the table that no accessor read.  A problem raises
    :class:`~qsrsim.core.errors.SceneError` (exit 2, one line).
    """

    def __init__(self, path: Path, table: dict, prefix: str):
        self.path, self.table, self.prefix = path, table, prefix
        self.used: set[str] = set()

    def key(self, name: str) -> str:
        return f"{self.prefix}.{name}" if self.prefix else name

    def fail(self, name: str | None, problem: str):
        raise SceneError(self.path, self.key(name) if name else self.prefix or None, problem)

    def get(self, name, default=None, required=False):
        self.used.add(name)
        if name not in self.table:
            if required:
                self.fail(name, "missing (required)")
            return default
        return self.table[name]

    def number(self, name, default=None, required=False, positive=False,
               nonnegative=False, minimum=None):
        value = self.get(name, default, required)
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(name, f"expected a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            self.fail(name, f"expected a finite number, got {value!r}")
        if positive and value <= 0:
            self.fail(name, f"expected a positive number, got {value:g}")
        if nonnegative and value < 0:
            self.fail(name, f"expected a number >= 0, got {value:g}")
        if minimum is not None and value < minimum:
            self.fail(name, f"expected a number >= {minimum:g}, got {value:g}")
        return value

    def integer(self, name, default=None, minimum=None):
        value = self.get(name, default)
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(name, f"expected an integer, got {value!r}")
        if minimum is not None and value < minimum:
            self.fail(name, f"expected an integer >= {minimum}, got {value}")
        return value

    def string(self, name, default=None, required=False, choices=None, ident=False):
        value = self.get(name, default, required)
        if value is None:
            return None
        if not isinstance(value, str):
            self.fail(name, f"expected a string, got {value!r}")
        if choices is not None and value not in choices:
            self.fail(name, f"expected one of {', '.join(choices)}, got {value!r}")
        if ident and not NAME.match(value):
            self.fail(name, "expected a lower-case name of letters, digits and _ "
                            f"starting with a letter (usable as an ASP constant), got {value!r}")
        return value

    def vector(self, name, n, default=None, positive=False, required=False):
        value = self.get(name, default, required)
        if value is None:
            return None
        if (not isinstance(value, (list, tuple)) or len(value) != n
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)):
            self.fail(name, f"expected a list of {n} numbers, got {value!r}")
        value = tuple(float(v) for v in value)
        if not all(math.isfinite(v) for v in value):
            self.fail(name, f"expected finite numbers, got {value!r}")
        if positive and any(v <= 0 for v in value):
            self.fail(name, f"expected positive numbers, got {list(value)}")
        return value

    def boolean(self, name, default=False):
        value = self.get(name, default)
        if not isinstance(value, bool):
            self.fail(name, f"expected true or false, got {value!r}")
        return value

    def table_of(self, name, required=False) -> TomlReader | None:
        value = self.get(name, None, required)
        if value is None:
            return None
        if not isinstance(value, dict):
            self.fail(name, "expected a table")
        return TomlReader(self.path, value, self.key(name))

    def finish(self):
        extra = sorted(set(self.table) - self.used)
        if extra:
            self.fail(extra[0], "unknown key (misspelt?)")
