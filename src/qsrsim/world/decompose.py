"""Convex decomposition of a concave mesh by CoACD, bounded and cached.

CoACD can grow without bound on some inputs (one model of pybullet_data
took 24 GB before the kernel killed it, and with it everything else on
the machine).  So it never runs in qsrsim's own process: a child process
(``python -m qsrsim.world.decompose``) gets the mesh on its standard input,
runs under an address-space cap (``RLIMIT_AS``, set in the child before
it starts) and a wall-clock limit, and writes the convex parts back.  A
child that runs out of memory (``std::bad_alloc``, ``MemoryError``), out
of time (killed) or fails in any other way gives :class:`DecompositionFailed`;
the caller decides between the convex hull and an error.

Results are cached on disk by the mesh's digest (vertices and faces),
CoACD's version and the settings, written atomically, so a second command
on the same model does not decompose again; an entry that cannot be read
back as convex parts is decomposed again and replaced, with one warning.
The parts themselves travel inside the scene (``Shape.parts``), so
workers (local or Dask) need neither CoACD nor the cache folder.

Caps: ``DEFAULT_MEMORY_MB`` and ``DEFAULT_TIME_S``, overridden by the
environment variables ``QSRSIM_DECOMPOSE_MEMORY_MB`` and
``QSRSIM_DECOMPOSE_TIME_S``, and those by the scene's ``[decomposition]``
table (``memory_mb``, ``time_s``).  The cache folder is
``$QSRSIM_CACHE/coacd`` (default ``~/.cache/qsrsim/coacd``).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from qsrsim.core.errors import warn_cache, why
from qsrsim.core.util import atomic_output

#: address-space cap of the CoACD child (MB); CoACD on the small meshes of
#: object sets needs some 40 MB resident, the cap leaves room for large ones
#: while keeping a command within 2 GB
DEFAULT_MEMORY_MB = 1536
#: wall-clock limit of the CoACD child (s)
DEFAULT_TIME_S = 60.0
#: CoACD's settings (part of the cache key)
SETTINGS = {"threshold": 0.05, "max_convex_hull": 16, "preprocess_mode": "off",
            "resolution": 1000, "mcts_iterations": 60, "mcts_max_depth": 2,
            "mcts_nodes": 10, "seed": 0}
ENV_MEMORY = "QSRSIM_DECOMPOSE_MEMORY_MB"
ENV_TIME = "QSRSIM_DECOMPOSE_TIME_S"


class DecompositionFailed(RuntimeError):
    """CoACD did not give convex parts within its caps (the reason is the message)."""


@dataclass(frozen=True)
class Caps:
    """Memory (MB of address space) and time (s) one decomposition may take."""

    memory_mb: float = DEFAULT_MEMORY_MB
    time_s: float = DEFAULT_TIME_S

    def describe(self) -> str:
        return f"{self.memory_mb:g} MB, {self.time_s:g} s"


def default_caps() -> Caps:
    """The caps of the environment (``QSRSIM_DECOMPOSE_MEMORY_MB``, ``..._TIME_S``)
    or the defaults; a bad value is ignored for the default."""
    def env(name, default):
        try:
            value = float(os.environ.get(name, default))
        except ValueError:
            return default
        return value if value > 0 else default
    return Caps(env(ENV_MEMORY, DEFAULT_MEMORY_MB), env(ENV_TIME, DEFAULT_TIME_S))


def coacd_version() -> str:
    """CoACD's installed version, without importing it; ImportError when absent."""
    from importlib.metadata import PackageNotFoundError, version  # deferred: start-up time
    try:
        return version("coacd")
    except PackageNotFoundError:
        raise ImportError("coacd is not installed") from None


def cache_folder() -> Path:
    base = os.environ.get("QSRSIM_CACHE")
    root = Path(base) if base else Path.home() / ".cache" / "qsrsim"
    return root / "coacd"


def cache_key(vertices: np.ndarray, faces: np.ndarray, version: str) -> str:
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(vertices, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(faces, dtype=np.int64).tobytes())
    h.update(json.dumps({"coacd": version, **SETTINGS}, sort_keys=True).encode())
    return h.hexdigest()


def _pack(arrays: dict) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _unpack_parts(data: bytes) -> tuple:
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        n = int(z["n"])
        return tuple(np.asarray(z[f"p{i}"], dtype=float) for i in range(n))


def _cached_parts(data: bytes) -> tuple:
    """The convex parts of a cache entry; ValueError (or numpy's own error)
    unless they are at least one array of finite 3-D points."""
    parts = _unpack_parts(data)
    if not parts or any(p.ndim != 2 or p.shape[0] == 0 or p.shape[1] != 3
                        or not np.isfinite(p).all() for p in parts):
        raise ValueError("not a list of convex parts")
    return parts


def _limit_child(memory_mb: float, time_s: float):
    """preexec_fn: the child's address space and CPU time capped before exec."""
    def apply():
        import resource  # deferred: runs in the child, before exec
        cap = int(memory_mb * 1024 * 1024)
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
        cpu = int(time_s) + 1
        resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 1))
    return apply


def run_child(vertices: np.ndarray, faces: np.ndarray, caps: Caps) -> tuple:
    """Convex parts (vertex arrays) of a mesh by CoACD in a capped child.

    Raises DecompositionFailed naming the cap that was hit (or the child's
    last line of error output).
    """
    payload = _pack({"v": np.asarray(vertices, np.float64), "f": np.asarray(faces, np.int64)})
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1",
               MKL_NUM_THREADS="1")
    start = time.monotonic()
    try:
        done = subprocess.run([sys.executable, "-m", "qsrsim.world.decompose"], input=payload,
                              capture_output=True, timeout=caps.time_s, env=env,
                              preexec_fn=_limit_child(caps.memory_mb, caps.time_s))
    except subprocess.TimeoutExpired:
        raise DecompositionFailed(f"ran out of time ({caps.time_s:g} s)") from None
    if done.returncode != 0:
        err = done.stderr.decode(errors="replace")
        if any(w in err for w in ("bad_alloc", "MemoryError", "failed to map segment",
                                  "Cannot allocate memory")) or done.returncode in (-6, 134):
            raise DecompositionFailed(f"ran out of memory ({caps.memory_mb:g} MB)")
        if done.returncode in (-9, -24, 137, 152):      # killed: CPU limit
            raise DecompositionFailed(f"ran out of time ({caps.time_s:g} s)")
        if done.returncode in (-11, 139):   # CoACD's own crash, often a failed allocation
            raise DecompositionFailed(f"crashed (segmentation fault, under the "
                                      f"{caps.memory_mb:g} MB cap)")
        last = err.strip().splitlines()[-1] if err.strip() else f"exit {done.returncode}"
        raise DecompositionFailed(f"failed ({last[:160]})")
    try:
        parts = _unpack_parts(done.stdout)
    except Exception:
        raise DecompositionFailed("gave no readable result") from None
    if not parts:
        raise DecompositionFailed(f"gave no convex part after {time.monotonic() - start:.1f} s")
    return parts


def convex_parts(vertices: np.ndarray, faces: np.ndarray, caps: Caps | None = None,
                 use_cache: bool = True) -> tuple:
    """Convex parts of a mesh by CoACD within ``caps``, cached on disk.

    Raises ImportError when CoACD is not installed, DecompositionFailed
    when it gives no result within the caps (a failure is not cached: other
    caps may succeed).
    """
    caps = caps or default_caps()
    version = coacd_version()
    key = cache_key(vertices, faces, version)
    path = cache_folder() / f"{key}.npz"
    if use_cache and path.is_file():
        try:
            return _cached_parts(path.read_bytes())
        except Exception as exc:   # a damaged entry: decompose again and replace it
            warn_cache(path, f"damaged ({why(exc)})", "CoACD decomposes the mesh again")
    parts = run_child(vertices, faces, caps)
    if use_cache:
        try:
            with atomic_output(path) as tmp:
                tmp.write_bytes(_pack({"n": np.array(len(parts)),
                                       **{f"p{i}": p for i, p in enumerate(parts)}}))
        except Exception:   # an unwritable cache only costs time next run
            pass
    return parts


def _child() -> int:
    """The child's side: mesh in on stdin, parts out on stdout."""
    data = sys.stdin.buffer.read()
    with np.load(io.BytesIO(data)) as z:
        v, f = np.asarray(z["v"], float), np.asarray(z["f"], np.int64)
    import coacd  # deferred: heavy optional dependency (coacd)
    coacd.set_log_level("error")
    parts = coacd.run_coacd(coacd.Mesh(v, f), **SETTINGS)
    out = {"n": np.array(len(parts))}
    out.update({f"p{i}": np.asarray(pv, dtype=float) for i, (pv, _) in enumerate(parts)})
    sys.stdout.buffer.write(_pack(out))
    sys.stdout.buffer.flush()
    return 0


if __name__ == "__main__":   # pragma: no cover - run as the capped child
    sys.exit(_child())
