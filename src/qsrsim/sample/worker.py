"""What a worker holds: one ``Simulator`` per scene, named by content digest.

The client packs everything a worker needs to simulate and label the
releases of one scene into a :class:`SceneRef`: the loaded scene, its
measurement model, the facts every labelling grounding starts from, the
client's qsrsim version and vocabulary hash, and (for executors whose
workers may run on other machines) the bytes of every file the scene
refers to: meshes, URDF models and the meshes they name, ``.lp`` files.
Tasks carry the reference; a worker unpacks it once, writes the shipped
files into a temporary folder of its own, builds the world once and keeps
it, keyed by the digest, for every later task of that scene.  So the
chunks of several scenes can share one pool.

A worker whose qsrsim version or vocabulary differs from the client's
refuses the work (:class:`WorkerMismatch`): its labels would not be the
client's.
"""

from __future__ import annotations

import atexit
import dataclasses
import hashlib
import os
import pickle
import re
import shutil
import socket
import tempfile
import threading
from collections import OrderedDict
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import qsrsim
from qsrsim.core.errors import InputError
from qsrsim.core.executor import after_workers_forked, on_close_in_process
from qsrsim.describe.vocabulary import vocabulary_hash

#: simulators a worker keeps at most (least recently used ones are closed)
MAX_SCENES = 8


class WorkerMismatch(InputError):
    """A worker runs another qsrsim version or vocabulary than the client."""


@dataclass(frozen=True)
class SceneWork:
    """Everything a worker needs for the releases of one scene.

    files : (path relative to ``root``, bytes) of every file the scene
        refers to, when shipped to workers that may not see the client's
        disk; empty when the workers share it.
    """

    scene: object                 # qsrsim.world.scene.Scene
    model: object                 # qsrsim.world.measure.SceneModel
    base: str                     # scene + goal facts of every labelling grounding
    version: str
    vocabulary: str
    updated: bool = True
    root: str = ""
    files: tuple[tuple[str, bytes], ...] = ()


@dataclass(frozen=True)
class SceneRef:
    """A scene named by the digest of its content, with that content packed."""

    digest: str
    payload: bytes                # pickled SceneWork

    def __repr__(self) -> str:    # keep logs and tracebacks short
        return f"SceneRef({self.digest[:12]}, {len(self.payload)} bytes)"


def client_identity() -> tuple[str, str]:
    """(qsrsim version, vocabulary hash) of this process."""
    return qsrsim.__version__, _vocabulary_hash()


@cache
def _vocabulary_hash() -> str:
    """The vocabulary's hash, computed once per process."""
    return vocabulary_hash()


# ----------------------------------------------------------------------
# client side

def _paths(obj, seen: set[int] | None = None):
    """Every :class:`Path` inside nested dataclasses, tuples, lists and dicts."""
    seen = set() if seen is None else seen
    if id(obj) in seen:
        return
    seen.add(id(obj))
    if isinstance(obj, Path):
        yield obj
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            yield from _paths(getattr(obj, f.name), seen)
    elif isinstance(obj, (tuple, list, set, frozenset)):
        for v in obj:
            yield from _paths(v, seen)
    elif isinstance(obj, dict):
        for v in obj.values():
            yield from _paths(v, seen)


_URDF_FILE = re.compile(r"""filename\s*=\s*["']([^"']+)["']""")


def scene_files(scene) -> list[Path]:
    """The files ``scene`` refers to (its own file included), existing ones only.

    Any path inside the loaded scene counts (meshes, URDF models, ``.lp``
    files, the PDDL files), plus the files a URDF model names relative to
    itself (its meshes).
    """
    found: dict[Path, None] = {}
    for p in _paths(scene):
        p = Path(os.path.abspath(p))
        if p.is_file():
            found[p] = None
        if p.suffix.lower() == ".urdf" and p.is_file():
            text = p.read_text(encoding="utf-8", errors="replace")
            for name in _URDF_FILE.findall(text):
                if "://" in name:
                    name = name.split("://", 1)[1].split("/", 1)[-1]
                ref = Path(os.path.abspath(p.parent / name))
                if ref.is_file():
                    found[ref] = None
    return list(found)


def scene_ref(scene, model, base: str, ship_files: bool = False,
              updated: bool = True) -> SceneRef:
    """Pack one scene for workers; ``ship_files`` adds its files' bytes."""
    version, vocabulary = client_identity()
    work = SceneWork(scene, model, base, version, vocabulary, updated)
    digest = hashlib.sha256(pickle.dumps((scene, model, base, updated), protocol=5))
    if ship_files:
        files = scene_files(scene)
        root = os.path.commonpath([str(f.parent) for f in files]) if files else ""
        packed = []
        for f in files:
            data = f.read_bytes()
            packed.append((os.path.relpath(f, root), data))
            digest.update(hashlib.sha256(data).digest())
        work = dataclasses.replace(work, root=root, files=tuple(packed))
    return SceneRef(digest.hexdigest(), pickle.dumps(work, protocol=5))


# ----------------------------------------------------------------------
# worker side

@dataclass
class WorkerScene:
    """One scene's world in a worker: built once, reused by every chunk."""

    scene: object
    model: object
    base: str
    sim: object                   # qsrsim.world.sim.Simulator
    folder: str | None = None     # where shipped files were written

    def close(self) -> None:
        self.sim.close()
        if self.folder:
            shutil.rmtree(self.folder, ignore_errors=True)
            _FOLDERS.discard(self.folder)


_LOCAL = threading.local()        # one cache per thread (a Dask worker may run several)


def _cache() -> OrderedDict:
    scenes = getattr(_LOCAL, "scenes", None)
    if scenes is None:
        scenes = _LOCAL.scenes = OrderedDict()
    return scenes


def _replace_paths(obj, mapping: dict[Path, Path]):
    """``obj`` with every Path found in ``mapping`` replaced (dataclasses rebuilt)."""
    if isinstance(obj, Path):
        return mapping.get(Path(os.path.abspath(obj)), obj)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        changes = {}
        for f in dataclasses.fields(obj):
            if not f.init:
                continue
            old = getattr(obj, f.name)
            new = _replace_paths(old, mapping)
            if new is not old:
                changes[f.name] = new
        return dataclasses.replace(obj, **changes) if changes else obj
    if isinstance(obj, (tuple, list)):
        new = [_replace_paths(v, mapping) for v in obj]
        if all(a is b for a, b in zip(new, obj)):
            return obj
        return type(obj)(new)
    if isinstance(obj, dict):
        new = {k: _replace_paths(v, mapping) for k, v in obj.items()}
        return obj if all(new[k] is obj[k] for k in obj) else new
    return obj


_FOLDERS: set[str] = set()        # shipped-file folders of this process, removed at exit


@atexit.register
def _remove_folders() -> None:
    for folder in list(_FOLDERS):
        shutil.rmtree(folder, ignore_errors=True)


def _materialise(work: SceneWork) -> tuple[object, str]:
    """Write the shipped files into a fresh folder: (scene with those paths, folder)."""
    folder = tempfile.mkdtemp(prefix="qsrsim-scene-")
    _FOLDERS.add(folder)
    mapping = {}
    for rel, data in work.files:
        target = Path(folder) / rel
        if not target.resolve().is_relative_to(Path(folder).resolve()):
            raise InputError(f"shipped scene file {rel!r} lies outside its folder")
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(data)
        mapping[Path(os.path.abspath(Path(work.root) / rel))] = target
    return _replace_paths(work.scene, mapping), folder


# ----------------------------------------------------------------------
# scenes sent to a worker once (Dask: a worker plugin), tasks carry the digest

#: digest -> payload of the scenes installed in this worker process
_INSTALLED: dict[str, bytes] = {}
#: digest -> names of the installers (plugins) holding it
_HOLDERS: dict[str, set[str]] = {}
_INSTALL_LOCK = threading.Lock()


def install_scene(digest: str, payload: bytes, holder: str) -> None:
    """Keep ``payload`` in this process for tasks that name only ``digest``."""
    with _INSTALL_LOCK:
        _INSTALLED[digest] = payload
        _HOLDERS.setdefault(digest, set()).add(holder)


def uninstall_scene(digest: str, holder: str) -> None:
    """Forget ``holder``'s copy; the payload goes when no holder is left."""
    with _INSTALL_LOCK:
        holders = _HOLDERS.get(digest, set())
        holders.discard(holder)
        if not holders:
            _HOLDERS.pop(digest, None)
            _INSTALLED.pop(digest, None)


def detach_scenes(task, found: dict[str, bytes], depth: int = 3):
    """``task`` with every :class:`SceneRef` in it (inside dataclass fields,
    tuples and lists, ``depth`` levels deep) replaced by its digest alone;
    the payloads are added to ``found`` (digest -> payload)."""
    if isinstance(task, SceneRef):
        if not task.payload:
            return task
        found[task.digest] = task.payload
        return SceneRef(task.digest, b"")
    if depth <= 0:
        return task
    if dataclasses.is_dataclass(task) and not isinstance(task, type):
        changes = {}
        for f in dataclasses.fields(task):
            if f.init:
                old = getattr(task, f.name)
                new = detach_scenes(old, found, depth - 1)
                if new is not old:
                    changes[f.name] = new
        return dataclasses.replace(task, **changes) if changes else task
    if isinstance(task, (tuple, list)) and type(task) in (tuple, list):
        new = [detach_scenes(v, found, depth - 1) for v in task]
        return task if all(a is b for a, b in zip(new, task)) else type(task)(new)
    return task


def worker_scene(ref: SceneRef) -> WorkerScene:
    """This worker's world for ``ref``: built on first use, then cached.

    A reference without payload (see :func:`detach_scenes`) is looked up
    among the scenes installed in this process (:func:`install_scene`)."""
    scenes = _cache()
    found = scenes.get(ref.digest)
    if found is not None:
        scenes.move_to_end(ref.digest)
        return found
    payload = ref.payload or _INSTALLED.get(ref.digest)
    if not payload:
        raise RuntimeError(f"scene {ref.digest[:12]} was not installed on worker "
                           f"{socket.gethostname()} (pid {os.getpid()})")
    work: SceneWork = pickle.loads(payload)
    mine = client_identity()
    if (work.version, work.vocabulary) != mine:
        raise WorkerMismatch(
            f"worker {socket.gethostname()} (pid {os.getpid()}) runs qsrsim {mine[0]} with "
            f"vocabulary {mine[1][:12]}, the client qsrsim {work.version} with vocabulary "
            f"{work.vocabulary[:12]}; refusing it (install the same qsrsim on every worker)")
    from qsrsim.world.sim import Simulator, take_spare  # deferred: pybullet (see _close_spare)
    scene, folder = work.scene, None
    if work.files:
        scene, folder = _materialise(work)
    try:
        # the first world of a scene may be the example's: run_example
        # (qsrsim.describe.example) keeps it with keep_spare, so that labelling
        # in this process, or in workers forked from it, builds no second
        # world of the same scene; a release does not depend on what its
        # world simulated before.  Only a world of the scene's own files (not
        # shipped copies) in its updated model qualifies, and take_spare
        # hands it over only when that model equals the example's (no clutter)
        sim = (work.updated and not folder and take_spare(scene)) or Simulator(
            scene, updated=work.updated)
    except BaseException:
        if folder:
            shutil.rmtree(folder, ignore_errors=True)
        raise
    built = scenes[ref.digest] = WorkerScene(scene, work.model, work.base, sim, folder)
    while len(scenes) > MAX_SCENES:
        _, old = scenes.popitem(last=False)
        old.close()
    return built


def close_worker_scenes() -> None:
    """Close every simulator this thread holds (a spare world too)."""
    from qsrsim.world.sim import close_spare  # deferred: pybullet (see _close_spare)
    scenes = _cache()
    while scenes:
        _, old = scenes.popitem()
        old.close()
    close_spare()


on_close_in_process(close_worker_scenes)


def _close_spare() -> None:
    """:func:`qsrsim.world.sim.close_spare`, imported on call (that module
    loads pybullet, which a Dask client need not have)."""
    from qsrsim.world.sim import close_spare  # deferred: pybullet, not on a Dask client
    close_spare()


# the forked workers have their copies of the spare world; the parent's goes
after_workers_forked(_close_spare)
