"""The catalog of a campaign: which scenes, how many instances, which seed.

A catalog (TOML) lists scene files, paths relative to the catalog::

    scenes = ["die_table.toml", "carton_table.toml"]
    n = 3000        # optional: instances per pair (default 3000)
    seed = 0        # optional (default 0)

:func:`load_catalog` reads and checks one; :func:`pair_name` names a
pair's folder and knowledge-base key.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from qsrsim.core.errors import InputError
from qsrsim.world.model import Scene
from qsrsim.world.scene import load_scene

DEFAULT_N = 3000
_KEYS = ("scenes", "n", "seed")


@dataclass
class Catalog:
    """A loaded catalog: its scenes (validated), instances per pair and seed."""

    path: Path
    scenes: list[Scene]
    n: int = DEFAULT_N
    seed: int = 0


def pair_name(scene: Scene) -> str:
    """The folder (and knowledge-base key) of a scene: ``action-object1-object2``."""
    return f"{scene.action}-{scene.object1.name}-{scene.object2.name}"


def load_catalog(path, n: int | None = None, seed: int | None = None) -> Catalog:
    """Read and check a catalog; ``n`` and ``seed`` override the file's."""
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{path}: no such catalog file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the catalog ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: invalid TOML: {exc}") from None
    extra = sorted(set(raw) - set(_KEYS))
    if extra:
        raise InputError(f"{path}: {extra[0]}: unknown key (expected {', '.join(_KEYS)})")
    files = raw.get("scenes")
    if not isinstance(files, list) or not files or not all(isinstance(f, str) for f in files):
        raise InputError(f"{path}: scenes: expected a non-empty list of scene file names")
    for key, value, least in (("n", n if n is not None else raw.get("n", DEFAULT_N), 1),
                              ("seed", seed if seed is not None else raw.get("seed", 0), 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise InputError(f"{path}: {key}: expected an integer >= {least}, got {value!r}")
    scenes = [load_scene(path.parent / f) for f in files]
    seen: dict[tuple, Scene] = {}
    for s in scenes:
        key = (s.action, s.object1.name, s.object2.name)
        if key in seen:
            raise InputError(
                f"{path}: scenes {seen[key].path} and {s.path} both describe "
                f"{s.action}({s.object1.name}, {s.object2.name}); their facts would mix in "
                "one knowledge base (rename an object in one of them, or list one)")
        seen[key] = s
    return Catalog(path, scenes, n if n is not None else raw.get("n", DEFAULT_N),
                   seed if seed is not None else raw.get("seed", 0))
