"""The scene model: the frozen dataclasses a scene or task file becomes.

:class:`Scene` (one experiment), its :class:`Body` objects made of
:class:`Shape` primitives, the :class:`Example` release, the
:class:`Physics` settings, the :class:`Uncertainty` of the real world and
the :class:`Placed` objects of a plan step; with the constants of the
file format these values are checked against (shape types, kinds,
factors, the time step range).  Reading and validating the files is
:mod:`qsrsim.world.toml_reader` and :mod:`qsrsim.world.part_readers`.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from qsrsim.core.params import DEFAULT_LABEL_ASPECTS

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
    #: the URDF files its shapes came from (resolved), for the input digest
    models: tuple[Path, ...] = field(default=(), compare=False, hash=False, repr=False)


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
    """An object an earlier release of a plan left in the world.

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
    #: objects earlier releases of a plan left (dynamic, at rest);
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
