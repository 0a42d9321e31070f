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

import warnings
from dataclasses import dataclass, replace

import numpy as np

from qsrsim.core.errors import SceneError
from qsrsim.world import decompose
from qsrsim.world.mesh_pieces import CONCAVE_FILL, convex_pieces, union_mass_properties
from qsrsim.world.meshes import shape_mesh
from qsrsim.world.rotations import euler_to_matrix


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
    #: where the mass and the inertia come from ("scene", "urdf", "solid",
    #: "primitive"; "solid" for an inertia that replaced a URDF's impossible one)
    mass_source: str = "scene"
    inertia_source: str = ""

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
    mesh = shape_mesh(shape)
    if shape.type == "mesh" and (not mesh.is_watertight or mesh.volume <= 0):
        return mesh.convex_hull, (f"mesh {shape.file.name} is not watertight (no defined "
                                  "volume): its convex hull's centre of mass and inertia "
                                  "are used")
    return mesh, ""


def _load(shape, where):
    try:
        mesh = shape_mesh(shape, placed=False)
    except Exception as exc:
        raise SceneError(where[0], where[1], f"cannot read mesh {shape.file.name}: {exc}") from None
    if len(mesh.faces) == 0:
        raise SceneError(where[0], where[1], f"mesh {shape.file.name} has no triangles")
    return mesh


def prepare_shape(shape, where, caps=None):
    """Object1's shape ready to simulate: a concave mesh gets its convex parts.

    A mesh made of convex pieces (OBJ objects or groups, or connected
    components, each convex within PIECE_TOL: the hulls that object sets
    ship) is its own decomposition.  Else ``concave = None`` (not given)
    is decided from the solid: a watertight mesh filling less than
    CONCAVE_FILL of its hull is concave, and CoACD decomposes it in a
    capped child (:mod:`qsrsim.world.decompose`, ``caps``).  When CoACD
    is missing or gives nothing within its caps, the convex hull is used
    with one warning; a scene that asked for ``concave = true`` gets a
    SceneError naming the mesh and the cap instead.
    """
    if shape.type != "mesh":
        return shape
    mesh = _load(shape, where)
    if shape.concave is not False:
        pieces = convex_pieces(shape)
        if pieces is not None:
            return replace(shape, concave=True, parts=pieces, parts_from="file")
    concave = shape.concave
    if concave is None:
        concave = bool(mesh.is_watertight and mesh.volume > 0
                       and mesh.volume < CONCAVE_FILL * mesh.convex_hull.volume)
    if not concave:
        return replace(shape, concave=False)
    caps = caps or decompose.default_caps()
    asked = shape.concave is True
    try:
        parts = decompose.convex_parts(np.asarray(mesh.vertices, float),
                                       np.asarray(mesh.faces, np.int64), caps)
    except ImportError:
        if asked:
            raise SceneError(where[0], where[1], f"mesh {shape.file.name} is concave = true: "
                             "decomposing it into convex parts needs CoACD (pip install "
                             "'qsrsim[decompose]'), or set concave = false to use its "
                             "convex hull") from None
        why = "CoACD is not installed (pip install 'qsrsim[decompose]')"
    except decompose.DecompositionFailed as exc:
        if asked:
            raise SceneError(where[0], where[1], f"mesh {shape.file.name} is concave = true, "
                             f"but its convex decomposition {exc} (caps {caps.describe()}; "
                             "raise [decomposition] memory_mb / time_s, or set concave = "
                             "false to use its convex hull)") from None
        why = f"its convex decomposition {exc} (caps {caps.describe()})"
    else:
        return replace(shape, concave=True, parts=parts, parts_from="coacd")
    warnings.warn(f"{where[0]}: {where[1]}: mesh {shape.file.name} is concave, but {why}: "
                  "its convex hull is used for collision (concave = false says so "
                  "without this warning)", GeometryWarning, stacklevel=2)
    return replace(shape, concave=False)


def _matrix(inertia) -> np.ndarray:
    v = [float(x) for x in inertia]
    if len(v) == 3:
        return np.diag(v)
    ixx, ixy, ixz, iyy, iyz, izz = v
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


#: principal moments may break the triangle inequality by this share of
#: the largest (the rounding of inertias exported from CAD, e.g. xarm's
#: link2 in pybullet_data, 0.7 % short) before they count as impossible
TRIANGLE_TOL = 0.01


def impossible_inertia(I: np.ndarray, mass: float, side: float) -> str:
    """Why no rigid body of ``mass`` within a bounding box whose largest side
    is ``side`` can have inertia ``I`` (about its centre of mass), or "".

    Principal moments must be positive (a solid of some volume) and obey
    the triangle inequality (I1 + I2 >= I3: the second moments are sums of
    squares); and none can exceed mass * side^2: a moment is the mass times
    the mean of dx^2 + dy^2 over the body, and the mean of dx^2 about the
    mean of a spread within one side is at most side^2 / 4, so the true
    limit is mass * side^2 / 2; the test leaves a factor 2 for the
    geometry's rounding.  Relative tolerance 1e-6 (TRIANGLE_TOL for the
    triangle inequality).
    """
    vals = np.linalg.eigvalsh((np.asarray(I, float) + np.asarray(I, float).T) / 2)
    top = float(vals.max())
    if vals.min() <= 1e-12 * max(top, 1e-30):
        return "a principal moment is not positive"
    if vals[0] + vals[1] < vals[2] * (1 - TRIANGLE_TOL):
        return (f"its principal moments {_fmt(vals)} break the triangle inequality "
                f"({vals[0]:.3g} + {vals[1]:.3g} < {vals[2]:.3g})")
    bound = mass * side ** 2
    if top > bound * (1 + 1e-6):
        return (f"its largest principal moment {top:.3g} kg m^2 exceeds mass x (largest "
                f"side)^2 = {mass:g} kg x ({side:.3g} m)^2 = {bound:.3g} kg m^2")
    return ""


def _fmt(values) -> str:
    return "[" + ", ".join(f"{v:.3g}" for v in values) + "]"


def _largest_side(shapes) -> float:
    """Largest side (m) of the bounding box of the shapes' collision geometry."""
    pts = np.vstack([np.asarray(shape_mesh(s).vertices) for s in shapes])
    return float(np.ptp(pts, axis=0).max())


def body_inertial(shapes, mass: float, urdfs, center=None, inertia=None,
                  where=("scene", "shapes"), mass_source="scene",
                  keep_urdf_inertia=False) -> Inertial:
    """Object1's centre of mass and inertia (see the module docstring).

    A URDF inertia that no rigid body of that mass and collision extent can
    have (:func:`impossible_inertia`: the placeholders that model sets
    ship, e.g. 1 kg m^2 for a 0.1 kg brick) is replaced by the solid's,
    with one warning, unless ``keep_urdf_inertia``.
    """
    notes = []
    single = len(shapes) == 1 and shapes[0].type in ("box", "sphere", "cylinder") \
        and not any(shapes[0].offset) and not any(shapes[0].rpy) and not urdfs
    if single and center is None and inertia is None:
        return Inertial(center=(0.0, 0.0, 0.0), inertia=None, source="primitive",
                        mass_source=mass_source, inertia_source="primitive")
    urdf = urdfs[0] if len(urdfs) == 1 and len(shapes) == len(urdfs[0].shapes) else None
    if urdf is not None and urdf.center is not None:
        c = np.asarray(urdf.center, float)
        I = np.asarray(urdf.inertia, float) * (mass / urdf.mass)
        source = inertia_source = "urdf"
        problem = "" if keep_urdf_inertia or not np.any(I) else \
            impossible_inertia(I, mass, _largest_side(shapes))
        if not np.any(I) or problem:   # zero or impossible: the solid's, about c
            sc, sI = _geometry(shapes, mass, notes)
            d = sc - c
            solid = sI + mass * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
            if problem:
                notes.append(f"{urdf.file.name}: the <inertial> inertia (principal moments "
                             f"{_fmt(np.linalg.eigvalsh(I))} kg m^2 at {mass:g} kg) is no "
                             f"rigid body's: {problem}; the solid's "
                             f"{_fmt(np.linalg.eigvalsh(solid))} kg m^2 (about the URDF's "
                             "centre of mass) is used (keep_urdf_inertia = true keeps "
                             "the file's)")
            I, inertia_source = solid, "solid"
    else:
        c, I = _geometry(shapes, mass, notes)
        source = inertia_source = "solid"
    if center is not None:
        c, source = np.asarray(center, float), "scene"
    if inertia is not None:
        I, inertia_source = _matrix(inertia), "scene"
        if np.any(np.linalg.eigvalsh(I) <= 0):
            raise SceneError(where[0], where[1].rsplit(".", 1)[0] + ".inertia",
                             "expected a positive definite inertia")
    for n in notes:
        warnings.warn(f"{where[0]}: {where[1]}: {n}", GeometryWarning, stacklevel=2)
    return Inertial(center=tuple(float(x) for x in c),
                    inertia=tuple(map(tuple, np.asarray(I, float).tolist())),
                    source=source, notes=tuple(notes), mass_source=mass_source,
                    inertia_source=inertia_source)


def _geometry(shapes, mass, notes) -> tuple[np.ndarray, np.ndarray]:
    parts = []
    for s in shapes:
        if s.parts and s.parts_from == "file":   # pieces that may overlap: their union
            R = euler_to_matrix(s.rpy)
            V, C, I = union_mass_properties([p @ R.T + np.asarray(s.offset) for p in s.parts])
            parts.append((V, C, I))
            continue
        mesh, note = _solid(s)
        if note:
            notes.append(note)
        mp = mesh.mass_properties  # density 1
        parts.append((mp["volume"], np.asarray(mp["center_mass"]), np.asarray(mp["inertia"])))
    V, C, I = combine(parts)
    return C, I * (mass / V)
