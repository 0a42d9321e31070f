"""Readers of the parts that scene files and task files share.

Shapes (primitives, meshes and URDF models), bodies (the released object
with its mass properties, static supports, containers and clutter), the
``[decomposition]`` caps, ``[physics]``, ``[uncertainty]``, the example
release and the ``consts`` table.  Each reads a :class:`TomlReader` and
returns values of :mod:`qsrsim.world.model`; a problem is a
:class:`~qsrsim.core.errors.SceneError` naming the file and the key.
"""

from __future__ import annotations

from pathlib import Path

from qsrsim.core.errors import SceneError
from qsrsim.core.params import PARAMETERS
from qsrsim.world import mass as massprops
from qsrsim.world.decompose import Caps, default_caps
from qsrsim.world.meshes import read_mesh
from qsrsim.world.model import (
    FACTORS,
    KINDS,
    MAX_TIME_STEP,
    MESH_SUFFIXES,
    MIN_TIME_STEP,
    SHAPE_TYPES,
    Body,
    Example,
    Physics,
    Shape,
    Uncertainty,
    check_steps,
)
from qsrsim.world.toml_reader import NAME, TomlReader
from qsrsim.world.urdf import read_urdf


def _scale(r: TomlReader) -> tuple[float, float, float]:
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
    r = TomlReader(path, raw, prefix)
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
        try:
            read_mesh(mesh_path)
        except ValueError as exc:
            r.fail("file", f"{mesh_path.name}: {exc}")
        args["concave"] = r.get("concave", None)
        if args["concave"] is not None:
            args["concave"] = r.boolean("concave", False)
    r.finish()
    return [args]


def _shapes(path: Path, r: TomlReader, dynamic: bool = False) -> tuple[tuple[Shape, ...], list]:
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


def _color(r: TomlReader, default):
    """``color = [r, g, b]`` or ``[r, g, b, a]``, components in 0..1."""
    raw = r.table.get("color")
    n = 4 if isinstance(raw, list) and len(raw) == 4 else 3
    value = r.vector("color", n, tuple(default[:n]))
    if n == 3:
        value = tuple(value) + (1.0,)
    if any(not 0.0 <= c <= 1.0 for c in value):
        r.fail("color", f"expected components between 0 and 1, got {list(value)}")
    return value


def read_decomposition_caps(r: TomlReader | None) -> Caps:
    """``[decomposition]``: ``memory_mb`` and ``time_s`` of one CoACD run
    (defaults: the environment's, else :mod:`qsrsim.world.decompose`'s)."""
    caps = default_caps()
    if r is None:
        return caps
    memory = r.number("memory_mb", caps.memory_mb, minimum=64)
    time_s = r.number("time_s", caps.time_s, positive=True)
    r.finish()
    return Caps(memory_mb=memory, time_s=time_s)


def read_body(path: Path, r: TomlReader, dynamic: bool, default_color, caps=None) -> Body:
    """The body of one table (``[object1]``, ``[object2]``, a task's
    ``[[object]]`` or ``[[surface]]``): the released object when
    ``dynamic`` (with its mass properties), else a static support or
    container; ``caps`` bound a concave mesh's convex decomposition."""
    name = r.string("name", required=True, ident=True)
    raw_shapes, urdfs = _shapes(path, r, dynamic)
    models = tuple(u.file for u in urdfs)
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
                    inertial=inertial, models=models, **common)
    else:
        shapes = tuple(Shape(**d) for d in raw_shapes)
        surface = r.string("surface", "top", choices=("top",))
        kind = r.string("kind", "support", choices=KINDS)
        markers = r.integer("markers", 200, minimum=20)
        body = Body(name=name, shapes=shapes, surface=surface, kind=kind,
                    markers=markers, models=models, **common)
    r.finish()
    return body


def read_uncertainty(r: TomlReader) -> Uncertainty:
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


def clutter_body(path: Path, table: dict, i: int) -> Body:
    """The ``i``-th ``[[clutter]]`` table of a scene or task file: a static
    body (name, shapes, colour, friction, restitution)."""
    cr = TomlReader(path, table, f"clutter[{i}]")
    cname = cr.string("name", f"clutter{i}", ident=True)
    raw_shapes, urdfs = _shapes(path, cr)
    shapes = tuple(Shape(**d) for d in raw_shapes)
    color = _color(cr, (0.3, 0.45, 0.8, 1.0))
    friction = cr.number("friction", 1.0, nonnegative=True)
    restitution = cr.number("restitution", 1.0, nonnegative=True)
    cr.finish()
    return Body(name=cname, shapes=shapes, color=color, friction=friction,
                restitution=restitution, models=tuple(u.file for u in urdfs))


def read_physics(ph: TomlReader | None) -> Physics:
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


def read_example(ex: TomlReader) -> Example:
    """The example release of an ``[example]`` table: the 12 release
    parameters (0 when not given) and ``duration`` (s, default 3)."""
    state = tuple(ex.number(p, 0.0) for p in PARAMETERS)
    duration = ex.number("duration", 3.0, positive=True)
    ex.finish()
    return Example(state, duration)


def check_duration(ex: TomlReader, example: Example, physics: Physics) -> None:
    """Refuse an example whose ``duration`` gives fewer than 1 or more than
    :data:`~qsrsim.world.model.MAX_STEPS` physics steps at the time step of
    ``physics`` (the error names ``ex``'s ``duration`` key)."""
    try:
        check_steps(example.duration, physics.time_step, "duration")
    except ValueError as exc:
        ex.fail("duration", str(exc))


def read_consts(r: TomlReader, name: str = "consts", strict: bool = True) -> dict:
    """The ``consts`` table of ``r``: ASP constants of ``logic/`` to values.

    Parameters
    ----------
    r : TomlReader
        The table holding the ``consts`` key.
    name : str
        The key (``consts``).
    strict : bool
        Scene files (True): every name, and every symbolic value, must be a
        lower-case ASP name.  Task files (False): integers or strings,
        whose names :func:`check_consts` alone checks.

    Returns
    -------
    dict
        {name: int or str}, not yet checked against the encodings (see
        :func:`check_consts`).
    """
    raw = r.get(name, {})
    if strict:
        if not isinstance(raw, dict) or any(
                not NAME.match(k) or isinstance(v, bool) or not isinstance(v, (int, str))
                or (isinstance(v, str) and not NAME.match(v))
                for k, v in raw.items()):
            r.fail(name, "expected a table of ASP constant names to integers "
                         "(or to lower-case symbols for symbolic constants)")
    elif not isinstance(raw, dict) or any(
            isinstance(v, bool) or not isinstance(v, (int, str)) for v in raw.values()):
        r.fail(name, "expected a table of ASP constant names to integers")
    return dict(raw)


def check_consts(r: TomlReader, name: str, consts: dict, logic=()) -> None:
    """Refuse a constant that no encoding (of ``logic/`` or the files
    ``logic``) defines, a value of the wrong kind and an integer out of
    the 32-bit range, as :func:`qsrsim.core.asp.check_constants` does;
    the error names the key ``name`` of ``r``."""
    from qsrsim.core.asp import check_constants  # deferred: start-up time (clingo)
    key = r.key(name)
    check_constants(consts, logic, where=lambda c: f"{r.path}: {key}.{c}")
