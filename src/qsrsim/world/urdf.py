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
from qsrsim.world.library_logs import quiet_libraries
from qsrsim.world.mass import combine, scale_inertia
from qsrsim.world.rotations import euler_to_matrix, matrix_to_euler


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
    robot = _load_robot(file, where)
    links = {link.name: link for link in robot.links}
    pose = _link_poses(file, robot, links, rigid, where)
    placement = _Placement(np.asarray(scale, dtype=float), euler_to_matrix(rpy),
                           np.asarray(offset, dtype=float))
    shapes = _collision_shapes(file, links, pose, placement, where)
    mass, center, inertia = _combined_inertial(links, pose, placement)
    return UrdfModel(shapes=tuple(shapes), mass=mass, center=center, inertia=inertia,
                     file=file)


def _fail(where, problem: str):
    """Raise the SceneError of a URDF problem at ``where`` (scene path, key)."""
    raise SceneError(where[0], where[1], problem)


def _load_robot(file: Path, where):
    """The URDF's ``robot`` as yourdfpy reads it (no meshes loaded)."""
    quiet_libraries()
    import yourdfpy  # deferred: start-up time
    try:
        model = yourdfpy.URDF.load(str(file), build_scene_graph=False,
                                   build_collision_scene_graph=False, load_meshes=False,
                                   load_collision_meshes=False)
    except Exception as exc:  # lxml / yourdfpy errors of a malformed file
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if "Unknown tag: plane" in text:
            _fail(where, f"URDF {file.name}: its collision geometry is a <plane>, infinite: "
                         "far larger than any object2 (and not a solid qsrsim can use)")
        unknown = re.search(r"Unknown tag: (\w+)", text)
        if unknown:
            _fail(where, f"URDF {file.name} has no collision geometry qsrsim can use: <"
                         f"{unknown.group(1)}> is none of box, cylinder, sphere, mesh")
        _fail(where, f"cannot read URDF {file.name}: {text}")
    return model.robot


def _link_poses(file: Path, robot, links: dict, rigid: bool, where) -> dict:
    """{link name: 4x4 pose in the root link's frame}, zero configuration;
    refuses a model without links, with several roots, with moving joints
    when ``rigid``, or whose joints do not form a tree."""
    if not links:
        _fail(where, f"URDF {file.name} has no <link>")
    children = {j.child for j in robot.joints}
    roots = [n for n in links if n not in children]
    if len(roots) != 1:
        _fail(where, f"URDF {file.name}: expected one root link, found {len(roots)} "
                     f"({', '.join(roots)})")
    moving = [f"{j.name} ({j.type})" for j in robot.joints if j.type != "fixed"]
    if moving and rigid:
        _fail(where, f"URDF {file.name} has moving joints ({', '.join(moving)}): a released "
                     "object must be one rigid body (make the joints fixed)")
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
            _fail(where, f"URDF {file.name}: joints do not form a tree from {roots[0]!r}")
    return pose


@dataclass(frozen=True)
class _Placement:
    """The model's scale ``S`` (3,) in its root frame, then its rotation
    ``Ro`` (3, 3) and offset ``o`` (3,) in the body's frame."""

    S: np.ndarray
    Ro: np.ndarray
    o: np.ndarray

    def place(self, T: np.ndarray):
        """(offset, R) of a root-frame transform after scaling and placing."""
        return self.o + self.Ro @ (self.S * T[:3, 3]), self.Ro @ T[:3, :3]


def _collision_shapes(file: Path, links: dict, pose: dict, placement: _Placement,
                      where) -> list[dict]:
    """The Shape keyword dicts of every link's ``<collision>`` elements."""
    S = placement.S
    shapes = []
    for name, link in links.items():
        for k, col in enumerate(link.collisions):
            T = pose[name] @ (col.origin if col.origin is not None else np.eye(4))
            off, R = placement.place(T)
            s = _part_scale(T[:3, :3], S)
            label = f"link {name!r} collision {k}"
            if s is None:
                _fail(where, f"URDF {file.name}: {label} is rotated off the model's axes, so "
                             f"the per-axis scale {list(S)} would shear it; use a uniform "
                             "scale")
            d = {"offset": tuple(float(v) for v in off), "rpy": _rpy_of(R)}
            d.update(_geometry_keys(file, label, col.geometry, s, where))
            shapes.append(d)
    if not shapes:
        _fail(where, f"URDF {file.name} has no <collision> geometry")
    return shapes


def _geometry_keys(file: Path, label: str, g, s: np.ndarray, where) -> dict:
    """The type and size keys of one collision geometry ``g``, scaled by
    ``s`` in its own frame."""
    if g.box is not None:
        return dict(type="box", size=tuple(float(v) for v in np.asarray(g.box.size) * s))
    if g.cylinder is not None:
        if not np.isclose(s[0], s[1]):
            _fail(where, f"URDF {file.name}: {label}: a cylinder scaled unevenly across "
                         "its axis is not a cylinder")
        return dict(type="cylinder", radius=float(g.cylinder.radius * s[0]),
                    length=float(g.cylinder.length * s[2]))
    if g.sphere is not None:
        if not np.allclose(s, s[0]):
            _fail(where, f"URDF {file.name}: {label}: a sphere needs a uniform scale")
        return dict(type="sphere", radius=float(g.sphere.radius * s[0]))
    if g.mesh is not None:
        mesh_file = _resolve_mesh(file, g.mesh.filename)
        if mesh_file is None:
            _fail(where, f"URDF {file.name}: {label}: mesh {g.mesh.filename!r} not found "
                         f"next to the URDF ({file.parent})")
        ms = np.ones(3) if g.mesh.scale is None else np.broadcast_to(
            np.asarray(g.mesh.scale, dtype=float), (3,))
        return dict(type="mesh", file=mesh_file,
                    scale=tuple(float(v) for v in ms * s), concave=None)
    _fail(where, f"URDF {file.name}: {label} has no geometry qsrsim can use")


def _combined_inertial(links: dict, pose: dict, placement: _Placement):
    """The links' ``<inertial>`` blocks combined in the body's frame:
    (mass, centre, inertia about the centre), each None without any."""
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
        S, Ro, o = placement.S, placement.Ro, placement.o
        mass, c, I = combine(parts)
        c, I = S * c, scale_inertia(I, S)
        center = tuple(float(v) for v in o + Ro @ c)
        inertia = tuple(map(tuple, (Ro @ I @ Ro.T).tolist()))
    return mass, center, inertia
