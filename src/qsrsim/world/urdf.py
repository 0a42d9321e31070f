"""URDF models as scene shapes (read with yourdfpy).

A scene shape ``{ type = "urdf", file = "duck.urdf", scale = ... }``
becomes the URDF's collision geometry, placed by the shape's ``offset`` and
``rpy``: boxes, cylinders and spheres stay primitives, meshes stay meshes
(their own ``scale`` times the scene's).  Links joined by fixed joints are
merged into one body at their joint origins.  A model with moving joints
is refused for object1 (it must be one rigid body); for a static object2 or
clutter it is taken in its zero configuration.  The ``<inertial>`` blocks
of the links are combined into one mass, centre of mass and inertia.

Mesh paths: ``package://pkg/rest`` and relative paths are looked for next
to the URDF (``rest``, ``pkg/rest``, and the same one folder up), since
object sets ship the URDF beside or inside its package folder.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from qsrsim.core.errors import SceneError


@dataclass(frozen=True)
class UrdfModel:
    """What a URDF shape contributes to its body.

    shapes : list of Shape keyword dicts in the body's frame
    mass : total ``<inertial>`` mass (kg), None when the URDF has none
    center : (3,) centre of mass in the body's frame (m), or None
    inertia : (3, 3) inertia about the centre (kg m^2, body axes), or None
    file : the URDF path
    """

    shapes: tuple
    mass: float | None
    center: tuple | None
    inertia: tuple | None
    file: Path


def _rpy_of(R: np.ndarray) -> tuple[float, float, float]:
    from qsrsim.world.geometry import matrix_to_euler
    return tuple(float(v) for v in matrix_to_euler(R))


def _resolve_mesh(urdf: Path, name: str) -> Path | None:
    """The file a URDF mesh ``filename`` names, looked for next to the URDF."""
    base = urdf.parent
    rest = name
    candidates = []
    if name.startswith("package://"):
        pkg, _, rest = name[len("package://"):].partition("/")
        candidates += [base / rest, base / pkg / rest, base.parent / pkg / rest,
                       base.parent / rest]
    elif name.startswith("file://"):
        candidates.append(Path(name[len("file://"):]))
    else:
        candidates += [base / name] if not Path(name).is_absolute() else [Path(name)]
    for c in candidates:
        if c.is_file():
            return c.resolve()
    return None


def _signed_permutation(R: np.ndarray) -> np.ndarray | None:
    """The signed permutation matrix R is (to 1e-6), or None."""
    P = np.rint(R)
    if np.abs(R - P).max() > 1e-6 or not np.allclose(np.abs(P).sum(axis=0), 1):
        return None
    return P


def _part_scale(R: np.ndarray, scale: np.ndarray) -> np.ndarray | None:
    """Scale in a part's own frame equal to ``diag(scale)`` in the model frame.

    diag(scale) @ R == R @ diag(s') exactly when the scale is uniform or R
    maps axes to axes; otherwise None (the part would be sheared).
    """
    if np.allclose(scale, scale[0]):
        return scale.copy()
    P = _signed_permutation(R)
    if P is None:
        return None
    return np.abs(P.T) @ scale


def read_urdf(file: Path, scale, offset, rpy, where, rigid: bool) -> UrdfModel:
    """Read a URDF into shapes and mass properties of the body's frame.

    Parameters
    ----------
    file : Path of the URDF
    scale : (3,) per-axis scale of the model, in the URDF's root frame
    offset, rpy : placement of the URDF's root frame in the body's frame
    where : (scene path, key) named by errors
    rigid : refuse moving joints (object1)
    """
    from qsrsim.world.geometry import euler_to_matrix, quiet_libraries
    quiet_libraries()
    import yourdfpy
    path, key = where

    def fail(problem):
        raise SceneError(path, key, problem)

    try:
        model = yourdfpy.URDF.load(str(file), build_scene_graph=False,
                                   build_collision_scene_graph=False, load_meshes=False,
                                   load_collision_meshes=False)
    except Exception as exc:  # lxml / yourdfpy errors of a malformed file
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if "Unknown tag: plane" in text:
            fail(f"URDF {file.name}: its collision geometry is a <plane>, infinite: far "
                 "larger than any object2 (and not a solid qsrsim can use)")
        unknown = re.search(r"Unknown tag: (\w+)", text)
        if unknown:
            fail(f"URDF {file.name} has no collision geometry qsrsim can use: <"
                 f"{unknown.group(1)}> is none of box, cylinder, sphere, mesh")
        fail(f"cannot read URDF {file.name}: {text}")
    robot = model.robot
    links = {link.name: link for link in robot.links}
    if not links:
        fail(f"URDF {file.name} has no <link>")
    children = {j.child for j in robot.joints}
    roots = [n for n in links if n not in children]
    if len(roots) != 1:
        fail(f"URDF {file.name}: expected one root link, found {len(roots)} ({', '.join(roots)})")
    moving = [f"{j.name} ({j.type})" for j in robot.joints if j.type != "fixed"]
    if moving and rigid:
        fail(f"URDF {file.name} has moving joints ({', '.join(moving)}): a released "
             "object must be one rigid body (make the joints fixed)")
    # link poses in the root frame, zero configuration
    pose = {roots[0]: np.eye(4)}
    pending = list(robot.joints)
    while pending:
        progressed = False
        for j in list(pending):
            if j.parent in pose:
                T = j.origin if j.origin is not None else np.eye(4)
                pose[j.child] = pose[j.parent] @ T
                pending.remove(j)
                progressed = True
        if not progressed:
            fail(f"URDF {file.name}: joints do not form a tree from {roots[0]!r}")

    S = np.asarray(scale, dtype=float)
    Ro = euler_to_matrix(rpy)
    o = np.asarray(offset, dtype=float)

    def place(T: np.ndarray):
        """(offset, R) of a root-frame transform after scaling and placing."""
        return o + Ro @ (S * T[:3, 3]), Ro @ T[:3, :3]

    shapes = []
    for name, link in links.items():
        for k, col in enumerate(link.collisions):
            T = pose[name] @ (col.origin if col.origin is not None else np.eye(4))
            off, R = place(T)
            s = _part_scale(T[:3, :3], S)
            g = col.geometry
            label = f"link {name!r} collision {k}"
            if s is None:
                fail(f"URDF {file.name}: {label} is rotated off the model's axes, so the "
                     f"per-axis scale {list(S)} would shear it; use a uniform scale")
            d = {"offset": tuple(float(v) for v in off), "rpy": _rpy_of(R)}
            if g.box is not None:
                d.update(type="box", size=tuple(float(v) for v in np.asarray(g.box.size) * s))
            elif g.cylinder is not None:
                if not np.isclose(s[0], s[1]):
                    fail(f"URDF {file.name}: {label}: a cylinder scaled unevenly across "
                         "its axis is not a cylinder")
                d.update(type="cylinder", radius=float(g.cylinder.radius * s[0]),
                         length=float(g.cylinder.length * s[2]))
            elif g.sphere is not None:
                if not np.allclose(s, s[0]):
                    fail(f"URDF {file.name}: {label}: a sphere needs a uniform scale")
                d.update(type="sphere", radius=float(g.sphere.radius * s[0]))
            elif g.mesh is not None:
                mesh_file = _resolve_mesh(file, g.mesh.filename)
                if mesh_file is None:
                    fail(f"URDF {file.name}: {label}: mesh {g.mesh.filename!r} not found "
                         f"next to the URDF ({file.parent})")
                ms = np.ones(3) if g.mesh.scale is None else np.broadcast_to(
                    np.asarray(g.mesh.scale, dtype=float), (3,))
                d.update(type="mesh", file=mesh_file,
                         scale=tuple(float(v) for v in ms * s), concave=None)
            else:
                fail(f"URDF {file.name}: {label} has no geometry qsrsim can use")
            shapes.append(d)
    if not shapes:
        fail(f"URDF {file.name} has no <collision> geometry")

    # inertial blocks, combined in the root frame
    parts = []
    for name, link in links.items():
        inert = link.inertial
        if inert is None or not inert.mass:
            continue
        T = pose[name] @ (inert.origin if inert.origin is not None else np.eye(4))
        I = np.zeros((3, 3)) if inert.inertia is None else np.asarray(inert.inertia, float)
        parts.append((float(inert.mass), T[:3, 3], T[:3, :3] @ I @ T[:3, :3].T))
    mass = center = inertia = None
    if parts:
        from qsrsim.world.mass import combine, scale_inertia
        mass, c, I = combine(parts)
        c, I = S * c, scale_inertia(I, S)
        center = tuple(float(v) for v in o + Ro @ c)
        inertia = tuple(map(tuple, (Ro @ I @ Ro.T).tolist()))
    return UrdfModel(shapes=tuple(shapes), mass=mass, center=center, inertia=inertia,
                     file=file)
