"""Scene files (``scenes/*.toml``): loading and validation.

A scene is one experiment: object1 (released), object2 (released over),
optional clutter added after the example (the model update), and the
example release.  Every problem is reported as a :class:`SceneError`
naming the file, the key and what was expected.
"""

from __future__ import annotations

import hashlib
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from qsrsim.core.errors import SceneError
from qsrsim.core.params import ASPECTS, DEFAULT_LABEL_ASPECTS, PARAMETERS

#: the physics time step (s) must lie in [MIN_TIME_STEP, MAX_TIME_STEP]:
#: coarser steps are not a simulation of contact (at 10 s a rollout would
#: be 0 steps), finer ones only multiply the work
MIN_TIME_STEP = 1e-4
MAX_TIME_STEP = 0.05
#: physics steps per rollout at most (duration / time_step); 100000 is
#: 416 s of simulated time at the default 1/240 s
MAX_STEPS = 100_000


def rollout_steps(duration: float, time_step: float) -> int:
    """Physics steps of a rollout of ``duration`` s (what Simulator.release runs)."""
    return int(round(duration / time_step))


def check_steps(duration: float, time_step: float, what: str) -> None:
    """ValueError (with the reason) when ``duration`` at ``time_step`` gives
    fewer than 1 or more than :data:`MAX_STEPS` physics steps."""
    steps = rollout_steps(duration, time_step)
    if steps < 1:
        raise ValueError(f"{what} {duration:g} s is shorter than one time step "
                         f"({time_step:g} s)")
    if steps > MAX_STEPS:
        raise ValueError(f"{what} {duration:g} s at time_step {time_step:g} s is {steps} "
                         f"physics steps per rollout; at most {MAX_STEPS} "
                         f"({MAX_STEPS * time_step:g} s at this time step)")


SHAPE_TYPES = ("box", "cylinder", "sphere", "half_cylinder", "mesh", "urdf")
#: mesh files a shape (or a URDF's collision element) may name
MESH_SUFFIXES = (".obj", ".stl", ".dae", ".ply", ".off", ".glb", ".gltf")
KINDS = ("support", "container")
_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


@dataclass(frozen=True)
class Shape:
    """One primitive of an object, placed by ``offset`` (m) and ``rpy`` (rad).

    ``size`` is the full extent of a box; ``radius``/``length`` describe
    cylinders (axis z), half cylinders (the y >= 0 half) and spheres;
    ``file`` is an OBJ/STL mesh, ``scale`` its per-axis scale (applied in
    the mesh's own frame before ``rpy`` and ``offset``), ``concave``
    whether collision uses the triangles (static bodies) or a convex
    decomposition (object1) rather than the convex hull; ``parts`` holds
    that decomposition (convex vertex sets, the shape's own frame, scaled).
    """

    type: str
    size: tuple[float, float, float] | None = None
    radius: float | None = None
    length: float | None = None
    file: Path | None = None
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    concave: bool = False
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    parts: tuple = field(default=(), compare=False, hash=False, repr=False)
    #: where ``parts`` come from: "file" (the mesh's own convex pieces) or
    #: "coacd" (a decomposition); "" without parts
    parts_from: str = field(default="", compare=False, hash=False, repr=False)


@dataclass(frozen=True)
class Body:
    """A rigid object of the scene."""

    name: str
    shapes: tuple[Shape, ...]
    mass: float = 0.0
    friction: float = 0.6
    restitution: float = 0.2
    rolling_friction: float = 0.0
    spinning_friction: float = 0.0
    markers: int = 200
    surface: str = "top"
    kind: str = "support"
    color: tuple[float, float, float, float] = (0.8, 0.8, 0.8, 1.0)
    #: object1 only: centre of mass and inertia (see :mod:`qsrsim.world.mass`)
    inertial: object = field(default=None, compare=False, hash=False, repr=False)


@dataclass(frozen=True)
class Example:
    """The example release (mu): 12 parameters (SI) and a time budget."""

    state: tuple[float, ...]
    duration: float = 3.0

    @property
    def vector(self) -> np.ndarray:
        return np.array(self.state, dtype=float)


@dataclass(frozen=True)
class Physics:
    """Simulation settings shared by the example and the sampled releases."""

    time_step: float = 1.0 / 240.0
    solver_iterations: int = 10
    rest_speed: float = 0.005        # m/s: below this (and rest_spin) the
    rest_spin: float = 0.05          # rad/s: object counts as settled
    rest_time: float = 0.1           # s the object must stay settled
    max_duration: float = 3.0        # s, default budget for sampled runs
    gravity: float = -9.81


#: physical factors ``[uncertainty]`` may range over: object1's mass,
#: friction and restitution, and object2's friction (``support_friction``)
FACTORS = ("mass", "friction", "restitution", "support_friction")


@dataclass(frozen=True)
class Uncertainty:
    """How the real world may differ from the scene file (``[uncertainty]``).

    factors : {name: (lo, hi)}
        Ranges of multiplicative factors on the scene's values, names from
        :data:`FACTORS` (only those the file gives; each drawn uniformly).
    noise : {parameter: sigma}
        Standard deviation (SI units) of the execution noise added to a
        release parameter (``[uncertainty.noise]``; only those given).
    """

    factors: dict = field(default_factory=dict)
    noise: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"factors": {k: list(v) for k, v in self.factors.items()},
                "noise": dict(self.noise)}


@dataclass(frozen=True)
class Placed:
    """An object an earlier release of a plan left in the world (issue 23).

    It is a dynamic body at rest at ``position`` (m) and ``orientation``
    (quaternion x, y, z, w) whenever object1 is released.  ``model`` (a
    :class:`qsrsim.world.measure.SceneModel` of this object over its own
    target) and ``facts`` (that pair's scene facts) let the labelling
    describe where it ends in the vocabulary; ``goal`` holds its goal atoms
    as ``(aspect, predicate)`` texts, which must still hold for a release
    to be desired (``logic/labels.lp``, ``kept_goal/3``).
    """

    body: Body
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]
    model: object = field(default=None, compare=False, repr=False)
    facts: str = ""
    goal: tuple[tuple[str, str], ...] = ()
    #: the ASP constants of this object's own pair (its description's thresholds)
    consts: dict = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class Scene:
    """A loaded, validated scene file."""

    path: Path
    name: str
    action: str
    object1: Body
    object2: Body
    clutter: tuple[Body, ...]
    example: Example
    physics: Physics
    operator: Path | None = None
    problem: Path | None = None
    label_aspects: tuple[str, ...] = DEFAULT_LABEL_ASPECTS
    consts: dict = field(default_factory=dict)
    logic: tuple[Path, ...] = ()
    digest: str = ""
    uncertainty: Uncertainty | None = None

    #: go on with an example that did not go right (``--accept-unsettled``)
    accept_unsettled: bool = False
    #: objects earlier releases of a plan left (dynamic, at rest; issue 23);
    #: like clutter, only the updated model (sampling) holds them
    placed: tuple[Placed, ...] = ()

    @property
    def input_files(self) -> list[tuple[str, Path]]:
        """Every file the scene reads, as (what, path): the scene file, its
        meshes, its own logic files and its PDDL files (never outputs)."""
        files = [("SCENE", self.path)]
        files += [("mesh", s.file) for b in (self.object1, self.object2, *self.clutter)
                  for s in b.shapes if s.file is not None]
        files += [("logic", f) for f in self.logic]
        files += [(w, f) for w, f in (("operator", self.operator), ("problem", self.problem))
                  if f is not None]
        return files

    @property
    def marker_seed(self) -> int:
        """Seed of the marker placement, fixed by the scene's name."""
        return int.from_bytes(hashlib.sha256(self.name.encode()).digest()[:4], "little")


# ----------------------------------------------------------------------
# validation helpers

class _Reader:
    """Typed access to one TOML table, with errors naming file and key."""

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
        if ident and not _NAME.match(value):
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

    def table_of(self, name, required=False) -> "_Reader | None":
        value = self.get(name, None, required)
        if value is None:
            return None
        if not isinstance(value, dict):
            self.fail(name, "expected a table")
        return _Reader(self.path, value, self.key(name))

    def finish(self):
        extra = sorted(set(self.table) - self.used)
        if extra:
            self.fail(extra[0], "unknown key (misspelt?)")


def _scale(r: "_Reader") -> tuple[float, float, float]:
    """``scale = s`` or ``scale = [sx, sy, sz]`` (positive)."""
    raw = r.table.get("scale", 1.0)
    if isinstance(raw, list):
        return r.vector("scale", 3, positive=True)
    v = r.number("scale", 1.0, positive=True)
    return (v, v, v)


def _shape(path: Path, raw, prefix: str, dynamic: bool = False) -> list[Shape]:
    """The shapes of one ``shapes`` entry (a URDF gives several)."""
    if not isinstance(raw, dict):
        raise SceneError(path, prefix, "expected a table such as { type = \"box\", size = [...] }")
    r = _Reader(path, raw, prefix)
    kind = r.string("type", required=True, choices=SHAPE_TYPES)
    offset = r.vector("offset", 3, (0.0, 0.0, 0.0))
    rpy = r.vector("rpy", 3, (0.0, 0.0, 0.0))
    args: dict = {"type": kind, "offset": offset, "rpy": rpy}
    if kind == "box":
        args["size"] = r.vector("size", 3, required=True, positive=True)
    elif kind in ("cylinder", "half_cylinder"):
        args["radius"] = r.number("radius", required=True, positive=True)
        args["length"] = r.number("length", required=True, positive=True)
    elif kind == "sphere":
        args["radius"] = r.number("radius", required=True, positive=True)
    elif kind == "urdf":
        file = r.string("file", required=True)
        urdf_path = (path.parent / file).resolve()
        if not urdf_path.is_file():
            r.fail("file", f"URDF file not found: {urdf_path}")
        scale = _scale(r)
        r.finish()
        from qsrsim.world.urdf import read_urdf
        model = read_urdf(urdf_path, scale, offset, rpy, where=(path, r.key("file")),
                          rigid=dynamic)
        return [model]
    else:  # mesh
        file = r.string("file", required=True)
        mesh_path = (path.parent / file).resolve()
        if not mesh_path.is_file():
            r.fail("file", f"mesh file not found: {mesh_path}")
        if mesh_path.suffix.lower() not in MESH_SUFFIXES:
            r.fail("file", f"expected a mesh file ({', '.join(MESH_SUFFIXES)}), "
                           f"got {mesh_path.name}")
        args["file"] = mesh_path
        args["scale"] = _scale(r)
        from qsrsim.world.geometry import read_mesh
        try:
            read_mesh(mesh_path)
        except ValueError as exc:
            r.fail("file", f"{mesh_path.name}: {exc}")
        args["concave"] = r.get("concave", None)
        if args["concave"] is not None:
            args["concave"] = r.boolean("concave", False)
    r.finish()
    return [args]


def _shapes(path: Path, r: _Reader, dynamic: bool = False) -> tuple[tuple[Shape, ...], list]:
    """The shapes of a body and the URDF models among them."""
    raw = r.get("shapes", required=True)
    if not isinstance(raw, list) or not raw:
        r.fail("shapes", "expected a non-empty list of shape tables")
    shapes, urdfs = [], []
    for i, entry in enumerate(raw):
        for item in _shape(path, entry, f"{r.key('shapes')}[{i}]", dynamic):
            if isinstance(item, dict):
                concave = item.pop("concave", None)
                if item["type"] == "mesh":
                    item["concave"] = bool(concave)
                    if dynamic and concave is None:
                        item["concave"] = None  # object1: decided from the solid
                shapes.append(item)
            else:
                urdfs.append(item)
                # object1: decided from the solid; a static body (object2,
                # clutter) collides with a URDF mesh's own triangles, as a
                # tray or a basket needs (a convex one loses nothing)
                shapes += [dict(d, concave=None if dynamic else True) if d["type"] == "mesh"
                           else dict(d) for d in item.shapes]
    return shapes, urdfs


def _color(r: _Reader, default):
    """``color = [r, g, b]`` or ``[r, g, b, a]``, components in 0..1."""
    raw = r.table.get("color")
    n = 4 if isinstance(raw, list) and len(raw) == 4 else 3
    value = r.vector("color", n, tuple(default[:n]))
    if n == 3:
        value = tuple(value) + (1.0,)
    if any(not 0.0 <= c <= 1.0 for c in value):
        r.fail("color", f"expected components between 0 and 1, got {list(value)}")
    return value


def _decomposition_caps(r: "_Reader | None"):
    """``[decomposition]``: ``memory_mb`` and ``time_s`` of one CoACD run
    (defaults: the environment's, else :mod:`qsrsim.world.decompose`'s)."""
    from qsrsim.world.decompose import Caps, default_caps
    caps = default_caps()
    if r is None:
        return caps
    memory = r.number("memory_mb", caps.memory_mb, minimum=64)
    time_s = r.number("time_s", caps.time_s, positive=True)
    r.finish()
    return Caps(memory_mb=memory, time_s=time_s)


def _body(path: Path, r: _Reader, dynamic: bool, default_color, caps=None) -> Body:
    name = r.string("name", required=True, ident=True)
    raw_shapes, urdfs = _shapes(path, r, dynamic)
    # Bullet multiplies the coefficients of the two bodies in contact, so
    # static bodies default to 1 and object1's values are the effective ones.
    common = dict(
        friction=r.number("friction", 0.6 if dynamic else 1.0, nonnegative=True),
        restitution=r.number("restitution", 0.2 if dynamic else 1.0, nonnegative=True),
        rolling_friction=r.number("rolling_friction", 0.0, nonnegative=True),
        spinning_friction=r.number("spinning_friction", 0.0, nonnegative=True),
        color=_color(r, default_color),
    )
    if common["restitution"] > 1.0:
        r.fail("restitution", f"expected a number between 0 and 1, got {common['restitution']:g}")
    if dynamic:
        from qsrsim.world import mass as massprops
        urdf_mass = sum(u.mass for u in urdfs if u.mass is not None) if urdfs else None
        mass = r.number("mass", None, positive=True)
        mass_source = "scene"
        if mass is None:
            if not urdf_mass:
                r.fail("mass", "missing (required unless a URDF shape gives an <inertial> mass)")
            mass, mass_source = urdf_mass, "urdf"
        keep_inertia = r.boolean("keep_urdf_inertia", False)
        markers = r.integer("markers", 200, minimum=20)
        com = r.vector("center_of_mass", 3, None)
        inertia_raw = r.table.get("inertia")
        inertia = None
        if inertia_raw is not None:
            n = 3 if isinstance(inertia_raw, list) and len(inertia_raw) == 3 else 6
            inertia = r.vector("inertia", n, positive=(n == 3))
        shapes = tuple(massprops.prepare_shape(Shape(**d), (path, r.key("shapes")), caps)
                       for d in raw_shapes)
        inertial = massprops.body_inertial(shapes, mass, urdfs, com, inertia,
                                           where=(path, r.key("shapes")),
                                           mass_source=mass_source,
                                           keep_urdf_inertia=keep_inertia)
        body = Body(name=name, shapes=shapes, mass=mass, markers=markers,
                    inertial=inertial, **common)
    else:
        shapes = tuple(Shape(**d) for d in raw_shapes)
        surface = r.string("surface", "top", choices=("top",))
        kind = r.string("kind", "support", choices=KINDS)
        markers = r.integer("markers", 200, minimum=20)
        body = Body(name=name, shapes=shapes, surface=surface, kind=kind,
                    markers=markers, **common)
    r.finish()
    return body


def _uncertainty(r: _Reader) -> Uncertainty:
    """``[uncertainty]``: factor ranges ``name = [lo, hi]`` (0 <= lo <= hi),
    and ``[uncertainty.noise]``: ``parameter = sigma`` (>= 0, SI units)."""
    factors = {}
    for name in FACTORS:
        if name in r.table:
            lo, hi = r.vector(name, 2)
            if lo < 0 or hi < 0:
                r.fail(name, f"expected factors >= 0, got [{lo:g}, {hi:g}]")
            if lo > hi:
                r.fail(name, f"expected [lo, hi] with lo <= hi, got [{lo:g}, {hi:g}]")
            if name == "mass" and lo <= 0:
                r.fail(name, f"expected a mass factor > 0, got [{lo:g}, {hi:g}]")
            factors[name] = (lo, hi)
    noise = {}
    nr = r.table_of("noise")
    if nr is not None:
        for key in nr.table:
            if key not in PARAMETERS:
                nr.fail(key, f"unknown release parameter; expected one of "
                             f"{', '.join(PARAMETERS)}")
        for p in PARAMETERS:
            if p in nr.table:
                noise[p] = nr.number(p, nonnegative=True)
        nr.finish()
    for key in r.table:
        if key not in FACTORS and key != "noise":
            r.fail(key, f"unknown key (misspelt?); expected {', '.join(FACTORS)} "
                        "or the table noise")
    r.finish()
    return Uncertainty(factors=factors, noise=noise)

def _urdf_files(raw: dict, path: Path) -> set:
    """The URDF files a scene names (hashed with the scene, like meshes)."""
    out = set()
    tables = [raw.get("object1"), raw.get("object2"), *raw.get("clutter", [])]
    for t in tables:
        for s in (t or {}).get("shapes", []) if isinstance(t, dict) else []:
            if isinstance(s, dict) and s.get("type") == "urdf":
                out.add((path.parent / s["file"]).resolve())
    return out


def clutter_body(path: Path, table: dict, i: int) -> Body:
    """The ``i``-th ``[[clutter]]`` table of a scene or task file: a static
    body (name, shapes, colour, friction, restitution)."""
    cr = _Reader(path, table, f"clutter[{i}]")
    cname = cr.string("name", f"clutter{i}", ident=True)
    shapes = tuple(Shape(**d) for d in _shapes(path, cr)[0])
    color = _color(cr, (0.3, 0.45, 0.8, 1.0))
    friction = cr.number("friction", 1.0, nonnegative=True)
    restitution = cr.number("restitution", 1.0, nonnegative=True)
    cr.finish()
    return Body(name=cname, shapes=shapes, color=color, friction=friction,
                restitution=restitution)


def read_physics(ph: "_Reader | None") -> Physics:
    """The ``[physics]`` table of a scene or task file (defaults when
    absent): time step (within ``MIN_TIME_STEP`` .. ``MAX_TIME_STEP``),
    solver iterations, rest thresholds and the longest rollout."""
    physics = Physics()
    if ph is None:
        return physics
    time_step = ph.number("time_step", physics.time_step, positive=True)
    if not MIN_TIME_STEP <= time_step <= MAX_TIME_STEP:
        ph.fail("time_step", f"expected a time step between {MIN_TIME_STEP:g} and "
                             f"{MAX_TIME_STEP:g} s, got {time_step:g}")
    physics = Physics(
        time_step=time_step,
        solver_iterations=ph.integer("solver_iterations", physics.solver_iterations, minimum=1),
        rest_speed=ph.number("rest_speed", physics.rest_speed, positive=True),
        rest_spin=ph.number("rest_spin", physics.rest_spin, positive=True),
        rest_time=ph.number("rest_time", physics.rest_time, positive=True),
        max_duration=ph.number("max_duration", physics.max_duration, positive=True),
    )
    ph.finish()
    try:
        check_steps(physics.max_duration, physics.time_step, "max_duration")
    except ValueError as exc:
        ph.fail("max_duration", str(exc))
    return physics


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


def load_scene(path: str | Path) -> Scene:
    """Load and validate a scene file.

    Raises
    ------
    SceneError
        For an unreadable file, bad TOML, a missing or unknown key, a value
        of the wrong type or range, or a missing mesh file.
    """
    path = Path(path)
    raw, data = read_toml(path, "scene file")
    top = _Reader(path, raw, "")
    name = top.string("name", path.stem, ident=True)
    action = top.string("action", "release", ident=True)
    operator = top.string("operator", None)
    problem = top.string("problem", None)
    op_path = pr_path = None
    if operator is not None:
        op_path = (path.parent / operator).resolve()
        if not op_path.is_file():
            top.fail("operator", f"PDDL domain not found: {op_path}")
    if problem is not None:
        pr_path = (path.parent / problem).resolve()
        if not pr_path.is_file():
            top.fail("problem", f"PDDL problem not found: {pr_path}")
    aspects = top.get("label_aspects", list(DEFAULT_LABEL_ASPECTS))
    if (not isinstance(aspects, list) or not aspects
            or any(a not in ASPECTS for a in aspects)):
        top.fail("label_aspects", f"expected a non-empty list drawn from p1..p5, got {aspects!r}")

    caps = _decomposition_caps(top.table_of("decomposition"))
    o1 = _body(path, top.table_of("object1", required=True), True, (0.85, 0.1, 0.1, 1.0),
               caps)
    o2 = _body(path, top.table_of("object2", required=True), False, (0.55, 0.4, 0.25, 1.0))
    if o1.name == o2.name:
        top.fail("object2.name", f"must differ from object1.name ({o1.name!r})")

    clutter_raw = top.get("clutter", [])
    if not isinstance(clutter_raw, list):
        top.fail("clutter", "expected [[clutter]] tables")
    clutter = []
    for i, c in enumerate(clutter_raw):
        if not isinstance(c, dict):
            top.fail("clutter", "expected [[clutter]] tables")
        clutter.append(clutter_body(path, c, i))

    ex = top.table_of("example", required=True)
    state = tuple(ex.number(p, 0.0) for p in PARAMETERS)
    duration = ex.number("duration", 3.0, positive=True)
    ex.finish()

    physics = read_physics(top.table_of("physics"))
    try:
        check_steps(duration, physics.time_step, "duration")
    except ValueError as exc:
        ex.fail("duration", str(exc))

    ur = top.table_of("uncertainty")
    uncertainty = _uncertainty(ur) if ur is not None else None

    logic_raw = top.get("logic", [])
    if not isinstance(logic_raw, list) or any(not isinstance(f, str) for f in logic_raw):
        top.fail("logic", "expected a list of .lp file names")
    logic = []
    for f in logic_raw:
        lp = (path.parent / f).resolve()
        if lp.suffix != ".lp":
            top.fail("logic", f"expected .lp files, got {f!r}")
        if not lp.is_file():
            top.fail("logic", f"ASP file not found: {lp}")
        logic.append(lp)

    consts_raw = top.get("consts", {})
    if not isinstance(consts_raw, dict) or any(
            not _NAME.match(k) or isinstance(v, bool) or not isinstance(v, (int, str))
            or (isinstance(v, str) and not _NAME.match(v))
            for k, v in consts_raw.items()):
        top.fail("consts", "expected a table of ASP constant names to integers "
                           "(or to lower-case symbols for symbolic constants)")
    top.finish()
    # a misspelt constant is refused like an unknown key; 32-bit range checked
    from qsrsim.core.asp import check_constants
    check_constants(consts_raw, logic, where=lambda k: f"{path}: consts.{k}")

    digest = hashlib.sha256(data).hexdigest()
    referenced = sorted({s.file for body in (o1, o2, *clutter) for s in body.shapes
                         if s.file is not None} | _urdf_files(raw, path)) + logic
    for f in referenced:
        digest = hashlib.sha256((digest + hashlib.sha256(f.read_bytes())
                                 .hexdigest()).encode()).hexdigest()
    return Scene(path=path, name=name, action=action, object1=o1, object2=o2,
                 clutter=tuple(clutter), example=Example(state, duration),
                 physics=physics, operator=op_path, problem=pr_path,
                 label_aspects=tuple(aspects), consts=dict(consts_raw),
                 logic=tuple(logic), digest=digest, uncertainty=uncertainty)
