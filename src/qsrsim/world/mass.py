"""Mass properties of object1 and the convex parts of concave meshes.

Object1's centre of mass and inertia come from its solid geometry with
uniform density (trimesh's mass properties of each shape, combined), from
a URDF's ``<inertial>`` blocks when its one shape is a URDF that has them,
or from the scene's ``center_of_mass`` / ``inertia`` keys, which override.
A mesh's file origin is never taken as its centre of mass: the release
parameters place the frame the file defines, and the centre of mass sits
where the solid puts it.

A mesh that is not watertight has no volume; its convex hull's mass
properties stand in, with one warning.  A concave object1 mesh (its solid
fills less than ``CONCAVE_FILL`` of its hull) is decomposed into convex
parts with CoACD, because pybullet simulates a dynamic body only as convex
pieces.
"""

from __future__ import annotations

import hashlib
import warnings
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from qsrsim.core.errors import SceneError

#: a watertight mesh filling less than this share of its convex hull is concave
CONCAVE_FILL = 0.98
#: CoACD concavity threshold (smaller: more, finer parts)
COACD_THRESHOLD = 0.05
#: at most this many convex parts
COACD_MAX_PARTS = 16


class GeometryWarning(UserWarning):
    """A model file was used with a stated approximation (one line)."""


@dataclass(frozen=True)
class Inertial:
    """Object1's mass properties in its frame.

    center : (3,) centre of mass (m); inertia : 3x3 nested tuple about the
    centre (kg m^2) or None for pybullet's own (a single primitive centred on
    its frame, which pybullet computes exactly); source : where they come
    from ("solid", "urdf", "scene", "primitive"); notes : warnings given
    """

    center: tuple
    inertia: tuple | None
    source: str
    notes: tuple = ()

    @property
    def default(self) -> bool:
        return self.inertia is None

    def principal(self) -> tuple[np.ndarray, np.ndarray]:
        """Principal moments (3,) and the rotation (3, 3) whose columns are the axes."""
        I = np.asarray(self.inertia, dtype=float)
        vals, vecs = np.linalg.eigh((I + I.T) / 2)
        if np.linalg.det(vecs) < 0:
            vecs[:, 2] = -vecs[:, 2]
        return np.maximum(vals, 1e-12), vecs


def combine(parts) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre and inertia (about the centre) of rigidly joined parts.

    parts : iterable of (mass, centre (3,), inertia (3, 3) about that centre)
    """
    parts = [(float(m), np.asarray(c, float), np.asarray(I, float)) for m, c, I in parts]
    M = sum(m for m, _, _ in parts)
    C = sum(m * c for m, c, _ in parts) / M
    total = np.zeros((3, 3))
    for m, c, I in parts:
        d = c - C
        total += I + m * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    return M, C, total


def scale_inertia(I: np.ndarray, scale) -> np.ndarray:
    """Inertia (same mass) of a body stretched by ``diag(scale)`` about its centre.

    With the second moments C = tr(I)/2 - I, stretching gives S C S, and
    the inertia is tr(C') - C' again.
    """
    S = np.diag(np.asarray(scale, dtype=float))
    C = np.trace(I) / 2 * np.eye(3) - I
    C2 = S @ C @ S
    return np.trace(C2) * np.eye(3) - C2


def _solid(shape):
    """The shape's mesh (object frame) for mass properties, and a note."""
    from qsrsim.world.geometry import shape_mesh
    mesh = shape_mesh(shape)
    if shape.type == "mesh" and (not mesh.is_watertight or mesh.volume <= 0):
        return mesh.convex_hull, (f"mesh {shape.file.name} is not watertight (no defined "
                                  "volume): its convex hull's centre of mass and inertia "
                                  "are used")
    return mesh, ""


def _load(shape, where):
    from qsrsim.world.geometry import shape_mesh
    try:
        mesh = shape_mesh(shape, placed=False)
    except Exception as exc:
        raise SceneError(where[0], where[1], f"cannot read mesh {shape.file.name}: {exc}") from None
    if len(mesh.faces) == 0:
        raise SceneError(where[0], where[1], f"mesh {shape.file.name} has no triangles")
    return mesh


def prepare_shape(shape, where):
    """Object1's shape ready to simulate: a concave mesh gets its convex parts.

    ``concave = None`` (not given) is decided from the solid: a watertight
    mesh filling less than CONCAVE_FILL of its hull is concave.
    """
    if shape.type != "mesh":
        return shape
    mesh = _load(shape, where)
    concave = shape.concave
    if concave is None:
        concave = bool(mesh.is_watertight and mesh.volume > 0
                       and mesh.volume < CONCAVE_FILL * mesh.convex_hull.volume)
    if not concave:
        return replace(shape, concave=False)
    try:
        parts = convex_parts(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64))
    except ImportError:
        raise SceneError(where[0], where[1], f"mesh {shape.file.name} is concave: decomposing "
                         "it into convex parts needs CoACD (pip install 'qsrsim[decompose]'), "
                         "or set concave = false to use its convex hull") from None
    return replace(shape, concave=True, parts=parts)


def convex_parts(vertices: np.ndarray, faces: np.ndarray) -> tuple:
    """Convex parts (vertex arrays) of a mesh, by CoACD (cached per mesh)."""
    key = hashlib.sha256(vertices.tobytes() + faces.tobytes()).hexdigest()
    return _convex_parts(key, vertices.tobytes(), faces.tobytes(), len(vertices), len(faces))


@lru_cache(maxsize=8)
def _convex_parts(key, vbytes, fbytes, nv, nf) -> tuple:
    import coacd  # optional extra: qsrsim[decompose]
    v = np.frombuffer(vbytes, dtype=float).reshape(nv, 3)
    f = np.frombuffer(fbytes, dtype=np.int64).reshape(nf, 3)
    coacd.set_log_level("error")
    parts = coacd.run_coacd(coacd.Mesh(v, f), threshold=COACD_THRESHOLD,
                            max_convex_hull=COACD_MAX_PARTS, preprocess_mode="off",
                            resolution=1000, mcts_iterations=60, mcts_max_depth=2,
                            mcts_nodes=10, seed=0)
    return tuple(np.asarray(pv, dtype=float) for pv, _ in parts)


def _matrix(inertia) -> np.ndarray:
    v = [float(x) for x in inertia]
    if len(v) == 3:
        return np.diag(v)
    ixx, ixy, ixz, iyy, iyz, izz = v
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def body_inertial(shapes, mass: float, urdfs, center=None, inertia=None,
                  where=("scene", "shapes")) -> Inertial:
    """Object1's centre of mass and inertia (see the module docstring)."""
    notes = []
    single = len(shapes) == 1 and shapes[0].type in ("box", "sphere", "cylinder") \
        and not any(shapes[0].offset) and not any(shapes[0].rpy) and not urdfs
    if single and center is None and inertia is None:
        return Inertial(center=(0.0, 0.0, 0.0), inertia=None, source="primitive")
    urdf = urdfs[0] if len(urdfs) == 1 and len(shapes) == len(urdfs[0].shapes) else None
    if urdf is not None and urdf.center is not None:
        c = np.asarray(urdf.center, float)
        I = np.asarray(urdf.inertia, float) * (mass / urdf.mass)
        source = "urdf"
        if not np.any(I):  # an <inertial> with zero inertia: the solid's
            I = _geometry(shapes, mass, notes)[1]
    else:
        c, I = _geometry(shapes, mass, notes)
        source = "solid"
    if center is not None:
        c, source = np.asarray(center, float), "scene"
    if inertia is not None:
        I, source = _matrix(inertia), "scene"
        if np.any(np.linalg.eigvalsh(I) <= 0):
            raise SceneError(where[0], where[1].rsplit(".", 1)[0] + ".inertia",
                             "expected a positive definite inertia")
    for n in notes:
        warnings.warn(f"{where[0]}: {where[1]}: {n}", GeometryWarning, stacklevel=2)
    return Inertial(center=tuple(float(x) for x in c),
                    inertia=tuple(map(tuple, np.asarray(I, float).tolist())),
                    source=source, notes=tuple(notes))


def _geometry(shapes, mass, notes) -> tuple[np.ndarray, np.ndarray]:
    parts = []
    for s in shapes:
        mesh, note = _solid(s)
        if note:
            notes.append(note)
        mp = mesh.mass_properties  # density 1
        parts.append((mp["volume"], np.asarray(mp["center_mass"]), np.asarray(mp["inertia"])))
    V, C, I = combine(parts)
    return C, I * (mass / V)
