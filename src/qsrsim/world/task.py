"""Task files (``scenes/tasks/*.toml``): several releases towards one goal.

A task is a world (surfaces, which are supports or containers, and
clutter), the objects to place, each with its model, its target and an
example release (as a scene's ``[object1]`` and ``[example]``), and the
goal as atoms of the description vocabulary::

    name = "tidy"
    goal = ["on(die,tray)", "inside(ball,basket)"]
    k = 50                            # verification runs (default 50)

    [[surface]]                       # as a scene's [object2]
    name = "tray"
    kind = "support"
    shapes = [ { type = "box", size = [0.2, 0.2, 0.02], offset = [0, 0, 0.01] } ]

    [[object]]                        # as a scene's [object1], plus target
    name = "die"
    target = "tray"
    mass = 0.02
    shapes = [ { type = "box", size = [0.04, 0.04, 0.04] } ]
    [object.example]                  # as a scene's [example]
    z = 0.1

    [uncertainty]                     # optional, as in scene files
    [uncertainty.noise]               # execution noise of the verification

Every problem is a :class:`~qsrsim.core.errors.SceneError` naming the
file and the key (exit 2, one line).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import clingo

from qsrsim.core.errors import SceneError
from qsrsim.world.model import Body, Example, Physics, Placed, Scene, Uncertainty
from qsrsim.world.part_readers import (
    check_consts,
    check_duration,
    clutter_body,
    read_body,
    read_consts,
    read_decomposition_caps,
    read_example,
    read_physics,
    read_uncertainty,
)
from qsrsim.world.toml_reader import TomlReader, input_digest, read_toml

#: verification runs of a plan when the task does not say (``k``)
DEFAULT_K = 50
#: execution noise (standard deviation, SI) of the verification when the
#: task gives no ``[uncertainty.noise]``: 2 mm in position, 0.02 rad in
#: angle, 0.01 m/s and 0.05 rad/s in the velocities, so the runs differ
DEFAULT_NOISE = {"x": 0.002, "y": 0.002, "z": 0.002,
                 "roll": 0.02, "pitch": 0.02, "yaw": 0.02,
                 "vx": 0.01, "vy": 0.01, "vz": 0.01,
                 "wx": 0.05, "wy": 0.05, "wz": 0.05}
_KEYS = ("name", "goal", "k", "surface", "clutter", "object", "uncertainty", "action",
         "physics", "consts")


@dataclass(frozen=True)
class TaskObject:
    """An object to place: its model, its target surface and its example."""

    body: Body
    target: str
    example: Example
    #: this pair's overrides of the ASP constants (over the task's ``consts``)
    consts: dict = field(default_factory=dict)


@dataclass(frozen=True)
class GoalAtom:
    """One goal atom, e.g. ``on(die,tray)``: predicate ``name`` of ``aspect``."""

    text: str
    aspect: str
    name: str
    args: tuple[str, ...]

    @property
    def subject(self) -> str:
        """The object the atom is about (its first argument)."""
        return self.args[0]


@dataclass(frozen=True)
class Task:
    """A loaded, validated task file."""

    path: Path
    name: str
    action: str
    surfaces: tuple[Body, ...]
    clutter: tuple[Body, ...]
    objects: tuple[TaskObject, ...]
    goal: tuple[GoalAtom, ...]
    k: int = DEFAULT_K
    uncertainty: Uncertainty | None = None
    physics: Physics = field(default_factory=Physics)
    digest: str = ""
    consts: dict = field(default_factory=dict)

    def obj(self, name: str) -> TaskObject:
        return next(o for o in self.objects if o.body.name == name)

    def surface(self, name: str) -> Body:
        return next(s for s in self.surfaces if s.name == name)

    def goals_of(self, name: str) -> tuple[GoalAtom, ...]:
        return tuple(g for g in self.goal if g.subject == name)

    @property
    def noise(self) -> dict:
        """The execution noise of the verification (the task's or DEFAULT_NOISE)."""
        unc = self.uncertainty
        if unc is not None and any(unc.noise.values()):
            return dict(unc.noise)
        return dict(DEFAULT_NOISE)

    @property
    def noise_is_default(self) -> bool:
        unc = self.uncertainty
        return not (unc is not None and any(unc.noise.values()))

    @property
    def input_files(self) -> list[tuple[str, Path]]:
        files = [("TASK", self.path)]
        bodies = (*self.surfaces, *self.clutter, *(o.body for o in self.objects))
        files += [("mesh", s.file) for b in bodies for s in b.shapes if s.file is not None]
        return files

    def pair_scene(self, name: str, placed: tuple[Placed, ...] = (),
                   world_digest: str = "") -> Scene:
        """The scene of releasing object ``name`` over its target in the world
        that ``placed`` describes: the other surfaces and the clutter are the
        model update (the example runs without them, sampling with them),
        and so are the placed objects (dynamic bodies at rest)."""
        o = self.obj(name)
        target = self.surface(o.target)
        others = tuple(s for s in self.surfaces if s.name != o.target)
        return Scene(path=self.path, name=f"{name}_{o.target}", action=self.action,
                     object1=o.body, object2=target, clutter=others + self.clutter,
                     example=o.example, physics=self.physics,
                     digest=world_digest or self.digest, uncertainty=self.uncertainty,
                     consts={**self.consts, **o.consts}, placed=tuple(placed))


def _goal_atom(path: Path, key: str, text, objects: dict, surfaces: set,
               sig: dict[tuple[str, int], str]) -> GoalAtom:
    """The goal atom ``text`` (key ``key``), checked against the vocabulary's
    signatures ``sig`` ({(name, arity): aspect}), the objects to place
    (``objects``: {name: target}) and the ``surfaces``."""
    if not isinstance(text, str):
        raise SceneError(path, key, f"expected an atom as a string such as \"on(die,table)\", "
                                    f"got {text!r}")
    try:
        term = clingo.parse_term(text)
    except (RuntimeError, ValueError):
        raise SceneError(path, key, f"{text!r} is not an ASP atom") from None
    if term.type != clingo.SymbolType.Function or not term.name:
        raise SceneError(path, key, f"{text!r} is not an ASP atom such as on(die,table)")
    args = []
    for a in term.arguments:
        if a.type != clingo.SymbolType.Function or a.arguments:
            raise SceneError(path, key, f"{text!r}: argument {a} is not an object name")
        args.append(a.name)
    aspect = sig.get((term.name, len(args)))
    if aspect is None:
        known = sorted({f"{n}/{k}" for n, k in sig})
        raise SceneError(path, key, f"{term.name}/{len(args)} is not a predicate of the "
                                    f"vocabulary (qsrsim vocabulary lists them: "
                                    f"{', '.join(known[:6])}, ...)")
    if not args:
        raise SceneError(path, key, f"{text!r}: names no object")
    for a in args:
        if a not in objects and a not in surfaces:
            raise SceneError(path, key, f"{text!r}: unknown object {a!r} (objects: "
                                        f"{', '.join(objects) or 'none'}; surfaces: "
                                        f"{', '.join(sorted(surfaces)) or 'none'})")
    if args[0] not in objects:
        raise SceneError(path, key, f"{text!r}: its first argument must be an object to "
                                    f"place ({', '.join(objects)}), got {args[0]!r}")
    if len(args) > 1 and args[1] != objects[args[0]]:
        raise SceneError(path, key, f"{text!r}: {args[0]} is released over "
                                    f"{objects[args[0]]} (its target), not {args[1]}; the "
                                    "vocabulary describes an object over its target")
    if len(args) > 2:
        raise SceneError(path, key, f"{text!r}: expected at most two arguments")
    return GoalAtom(str(term), aspect, term.name, tuple(args))


def load_task(path: str | Path, vocabulary: Iterable) -> Task:
    """Load and validate a task file (SceneError naming file and key).

    Parameters
    ----------
    path : str or Path
        The task file.
    vocabulary : iterable
        The predicates of the description vocabulary, each with ``name``,
        ``arity`` and ``aspect`` (those of
        :func:`qsrsim.describe.vocabulary.load_vocabulary`): the goal atoms
        must be theirs.
    """
    path = Path(path)
    sig = {(p.name, p.arity): p.aspect for p in vocabulary}
    raw, data = read_toml(path, "task file")
    top = TomlReader(path, raw, "")
    for key in raw:
        if key not in _KEYS:
            top.fail(key, f"unknown key (misspelt?); a task has {', '.join(_KEYS)}")
    name = top.string("name", path.stem, ident=True)
    action = top.string("action", "release", ident=True)
    k = top.integer("k", DEFAULT_K, minimum=1)
    caps = read_decomposition_caps(None)
    surfaces = [read_body(path, TomlReader(path, t, f"surface[{i}]"), False,
                          (0.55, 0.4, 0.25, 1.0))
                for i, t in enumerate(_tables(top, "surface", True))]
    clutter = [clutter_body(path, c, i) for i, c in enumerate(_tables(top, "clutter", False))]
    surface_names = [s.name for s in surfaces]
    physics = read_physics(top.table_of("physics"))
    objects = [_task_object(path, TomlReader(path, t, f"object[{i}]"), surface_names,
                            physics, caps)
               for i, t in enumerate(_tables(top, "object", True))]
    names = [o.body.name for o in objects] + surface_names + [c.name for c in clutter]
    for n in names:
        if names.count(n) > 1:
            top.fail("object", f"the name {n!r} is given twice (objects, surfaces and "
                               "clutter need names of their own)")
    targets = {o.body.name: o.target for o in objects}
    raw_goal = top.get("goal", required=True)
    if not isinstance(raw_goal, list) or not raw_goal:
        top.fail("goal", "expected a non-empty list of atoms such as [\"on(die,table)\"]")
    goal = tuple(_goal_atom(path, f"goal[{i}]", g, targets, set(surface_names), sig)
                 for i, g in enumerate(raw_goal))
    ur = top.table_of("uncertainty")
    uncertainty = read_uncertainty(ur) if ur is not None else None
    consts = read_consts(top, "consts", strict=False)
    check_consts(top, "consts", consts)
    return Task(path=path, name=name, action=action, surfaces=tuple(surfaces),
                clutter=tuple(clutter), objects=tuple(objects), goal=goal, k=k,
                uncertainty=uncertainty, physics=physics,
                digest=input_digest(data, (*surfaces, *clutter, *(o.body for o in objects))),
                consts=dict(consts))


def _tables(top: TomlReader, key: str, required: bool) -> list[dict]:
    """The ``[[key]]`` tables of the task file (refused when ``required``
    and there are none)."""
    value = top.get(key, [])
    if not isinstance(value, list) or any(not isinstance(v, dict) for v in value):
        top.fail(key, f"expected [[{key}]] tables")
    if required and not value:
        top.fail(key, f"missing (at least one [[{key}]] table is required)")
    return value


def _task_object(path: Path, r: TomlReader, surface_names: list[str], physics: Physics,
                 caps) -> TaskObject:
    """One ``[[object]]`` table: the object, its target surface, its
    example release and its own consts."""
    target = r.string("target", required=True, ident=True)
    if target not in surface_names:
        r.fail("target", f"unknown surface {target!r} (surfaces: {', '.join(surface_names)})")
    ex = r.table_of("example", required=True)
    example = read_example(ex)
    check_duration(ex, example, physics)
    oc = read_consts(r, "consts", strict=False)
    check_consts(r, "consts", oc)
    body = read_body(path, r, True, (0.85, 0.1, 0.1, 1.0), caps)
    return TaskObject(body, target, example, oc)
