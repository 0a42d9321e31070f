"""Scene files (``scenes/*.toml``): loading and validation.

A scene is one experiment: object1 (released), object2 (released over),
optional clutter added after the example (the model update), and the
example release.  Every problem is reported as a :class:`SceneError`
naming the file, the key and what was expected.

The dataclasses a scene becomes live in :mod:`qsrsim.world.model` and are
re-exported here; the readers of its parts, which task files share, in
:mod:`qsrsim.world.part_readers` and :mod:`qsrsim.world.toml_reader`.
"""

from __future__ import annotations

from pathlib import Path

from qsrsim.core.params import ASPECTS, DEFAULT_LABEL_ASPECTS
from qsrsim.world.model import (
    FACTORS,
    KINDS,
    MAX_STEPS,
    MAX_TIME_STEP,
    MESH_SUFFIXES,
    MIN_TIME_STEP,
    SHAPE_TYPES,
    Body,
    Example,
    Physics,
    Placed,
    Scene,
    Shape,
    Uncertainty,
    check_steps,
    rollout_steps,
)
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

__all__ = ["FACTORS", "KINDS", "MAX_STEPS", "MAX_TIME_STEP", "MESH_SUFFIXES",
           "MIN_TIME_STEP", "SHAPE_TYPES", "Body", "Example", "Physics", "Placed", "Scene",
           "Shape", "Uncertainty", "check_steps", "load_scene", "rollout_steps"]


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
    top = TomlReader(path, raw, "")
    name = top.string("name", path.stem, ident=True)
    action = top.string("action", "release", ident=True)
    op_path, pr_path = _pddl_files(path, top)
    aspects = top.get("label_aspects", list(DEFAULT_LABEL_ASPECTS))
    if (not isinstance(aspects, list) or not aspects
            or any(a not in ASPECTS for a in aspects)):
        top.fail("label_aspects", f"expected a non-empty list drawn from p1..p5, got {aspects!r}")

    caps = read_decomposition_caps(top.table_of("decomposition"))
    o1 = read_body(path, top.table_of("object1", required=True), True, (0.85, 0.1, 0.1, 1.0),
                   caps)
    o2 = read_body(path, top.table_of("object2", required=True), False, (0.55, 0.4, 0.25, 1.0))
    if o1.name == o2.name:
        top.fail("object2.name", f"must differ from object1.name ({o1.name!r})")
    clutter = _clutter(path, top)

    ex = top.table_of("example", required=True)
    example = read_example(ex)
    physics = read_physics(top.table_of("physics"))
    check_duration(ex, example, physics)

    ur = top.table_of("uncertainty")
    uncertainty = read_uncertainty(ur) if ur is not None else None
    logic = _logic_files(path, top)
    consts = read_consts(top, "consts", strict=True)
    top.finish()
    # a misspelt constant is refused like an unknown key; 32-bit range checked
    check_consts(top, "consts", consts, logic)

    return Scene(path=path, name=name, action=action, object1=o1, object2=o2,
                 clutter=tuple(clutter), example=example,
                 physics=physics, operator=op_path, problem=pr_path,
                 label_aspects=tuple(aspects), consts=consts,
                 logic=tuple(logic), digest=input_digest(data, (o1, o2, *clutter), logic),
                 uncertainty=uncertainty)


def _pddl_files(path: Path, top: TomlReader) -> tuple[Path | None, Path | None]:
    """The ``operator`` (PDDL domain) and ``problem`` files, resolved
    beside the scene file and checked to exist (None when not given)."""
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
    return op_path, pr_path


def _clutter(path: Path, top: TomlReader) -> list[Body]:
    """The static bodies of the ``[[clutter]]`` tables."""
    clutter_raw = top.get("clutter", [])
    if not isinstance(clutter_raw, list):
        top.fail("clutter", "expected [[clutter]] tables")
    clutter = []
    for i, c in enumerate(clutter_raw):
        if not isinstance(c, dict):
            top.fail("clutter", "expected [[clutter]] tables")
        clutter.append(clutter_body(path, c, i))
    return clutter


def _logic_files(path: Path, top: TomlReader) -> list[Path]:
    """The scene's own ``logic = [...]`` files, resolved beside the scene
    file and checked to be existing ``.lp`` files."""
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
    return logic

