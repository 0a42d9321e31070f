"""Step 1: run the example simulation and describe it in ASP.

The example uses the scene's models as they were (no clutter).  Python
measures the initial and the final state; the vocabulary of ``logic/``
decides the predicates: S_init from state ``init``, S_goal from ``goal``.
"""

from __future__ import annotations

from dataclasses import dataclass

from qsrsim.core import asp
from qsrsim.core.errors import InputError, SceneError
from qsrsim.core.params import ASPECTS
from qsrsim.describe import schema
from qsrsim.describe.vocabulary import DESCRIPTION_FILES
from qsrsim.world.measure import SceneModel, measure
from qsrsim.world.release_record import Rollout
from qsrsim.world.scene import Scene
from qsrsim.world.sim import Simulator, keep_spare
from qsrsim.world.surfaces import GeometryError


@dataclass
class Description:
    """S_init and S_goal of a scene's example simulation.

    holds : {state term: {aspect: predicate text}}
    facts : the measurement facts (scene + init + goal) as ASP text

    The step-2 limits are not part of it: they are derived from it by
    :func:`qsrsim.sample.limits.compute_limits`, which whoever samples calls.
    """

    scene: Scene
    model: SceneModel
    rollout: Rollout
    facts: str
    holds: dict[str, dict[str, str]]

    @property
    def s_init(self) -> dict[str, str]:
        return self.holds["init"]

    @property
    def s_goal(self) -> dict[str, str]:
        return self.holds["goal"]

    def label_base(self) -> str:
        """What every labelling grounding starts from: the scene facts and
        the measured ``init`` and ``goal`` states (:func:`example_facts`;
        S_init and S_goal are derived again with them: the labels compare
        with S_goal, the start matches with S_init)."""
        return example_facts(self.scene, self.model, self.rollout)


def holds_by_state(symbols) -> dict[str, dict[str, str]]:
    """Group ``holds(S, Aspect, Pred)`` atoms: {str(S): {aspect: str(Pred)}}."""
    out: dict[str, dict[str, str]] = {}
    for sym in asp.atoms(symbols, "holds", 3):
        s, a, p = sym.arguments
        out.setdefault(str(s), {})[str(a)] = str(p)
    return out


#: an example ending deeper than this (m) inside something has gone wrong
END_PENETRATION = 0.005


def _scale_text(scale, factor: float = 1.0) -> str:
    """A shape's scale as the scene file writes it: one number when uniform."""
    v = [x * factor for x in scale]
    return f"{v[0]:g}" if len(set(v)) == 1 else "[" + ", ".join(f"{x:g}" for x in v) + "]"


def run_example(scene: Scene, record: bool = False) -> Rollout:
    """Simulate the example release in the model as it was (no clutter).

    The rollout's ``end_penetration`` is object1's deepest interpenetration
    (m) with anything at the end.
    """
    sim = Simulator(scene, updated=False)
    try:
        rollout = sim.release(scene.example.vector, duration=scene.example.duration,
                              record=record)
        rollout.end_penetration = sim.penetration() if rollout.ok else 0.0
    except BaseException:
        sim.close()
        raise
    # the example's world is kept, not closed: it becomes the first sampling
    # world of the same scene (take_spare in qsrsim.sample.worker.worker_scene,
    # in this process or in the workers forked from it), which saves building
    # the world again; keep_spare refuses a world with clutter or placed
    # objects, whose sampling world differs from the example's
    if not keep_spare(sim):
        sim.close()
    return rollout


_HINT = ("check the model's scale, friction and restitution and the release height "
         "in [example], or pass --accept-unsettled to go on with it")


def unsettled_hint(scene: Scene, rollout: Rollout) -> str:
    """What to change for an example that did not go right.

    An example still moving at its end may only need more time: the hint
    then names a longer ``[example] duration`` first, and that sampled
    releases stop at ``[physics] max_duration`` however long the example ran.
    """
    if rollout.settled:
        return _HINT
    longer = max(2.0 * scene.example.duration, scene.example.duration + 2.0)
    return (f"if it was still moving at its end, give it more time ([example] duration = "
            f"{longer:g}; sampled releases are capped by [physics] max_duration, now "
            f"{scene.physics.max_duration:g} s, so raise that too); else {_HINT}")


def example_problems(scene: Scene, rollout: Rollout, holds: dict) -> list[str]:
    """What went wrong in an example that ran: [] when it went right.

    Wrong: not at rest within ``[example] duration``, ending inside
    something (deeper than END_PENETRATION), or an S_goal that is not
    at rest (P4) or rotating (P5).
    """
    goal = holds.get("goal", {})
    problems = []
    if not rollout.settled:
        problems.append(f"did not come to rest within its duration "
                        f"({scene.example.duration:g} s)")
    depth = getattr(rollout, "end_penetration", 0.0)
    if depth > END_PENETRATION:
        problems.append(f"ends {depth * 1000:.0f} mm inside another solid")
    p4, p5 = goal.get("p4", ""), goal.get("p5", "")
    if not p4.startswith("at_rest("):
        problems.append(f"ends moving ({p4 or 'undescribed'})")
    if not p5.startswith("not_rotating("):
        problems.append(f"ends rotating ({p5 or 'undescribed'})")
    return problems


def example_facts(scene: Scene, model: SceneModel, rollout: Rollout) -> str:
    """Scene facts plus the measured ``init`` and ``goal`` states."""
    return (schema.scene_facts(model)
            + schema.state_facts("init", model, rollout.initial)
            + schema.state_facts("goal", model, rollout.final))


def describe(scene: Scene, record: bool = False, accept_unsettled: bool = False) -> Description:
    """Run and describe the example simulation of ``scene``.

    Raises
    ------
    InputError
        When the example's simulation went wrong (starts inside object2,
        NaN, shot away): there is nothing to describe.  Also, unless
        ``accept_unsettled`` (or ``scene.accept_unsettled``), when the
        example did not go right (:func:`example_problems`): its end would
        become the goal.
    """
    try:
        model = SceneModel.from_scene(scene)
    except GeometryError as exc:
        raise SceneError(scene.path, None, str(exc)) from None
    check_size(scene, model)
    rollout = run_example(scene, record=record)
    if not rollout.ok:
        if rollout.reason == "penetrating":
            raise InputError(penetration_hint(scene, model, rollout))
        raise InputError(f"{scene.path}: the example simulation went wrong "
                         f"({rollout.reason}); check [example]")
    try:
        facts = example_facts(scene, model, rollout)
    except InputError as exc:      # a measurement beyond clingo's integers
        raise InputError(f"{scene.path}: {exc}") from None
    symbols = asp.solve(asp.encoding_paths(DESCRIPTION_FILES, scene.logic), facts, scene.consts)
    holds = holds_by_state(symbols)
    if not (accept_unsettled or getattr(scene, "accept_unsettled", False)):
        problems = example_problems(scene, rollout, holds)
        if problems:
            raise InputError(f"{scene.path}: the example release did not go right: it "
                             f"{'; it '.join(problems)}; {unsettled_hint(scene, rollout)}")
    return Description(scene, model, rollout, facts, holds)


#: object1 reaching across more than this many times object2's surface
#: (its larger side) is not an object to release over it
TOO_LARGE = 2.0


def check_size(scene: Scene, model: SceneModel) -> None:
    """InputError when object1 is far larger than object2's surface (a
    ground plane, a model in millimetres): nothing could be released over."""
    lo_x, lo_y, hi_x, hi_y = model.surface.hull.bounds
    room = max(hi_x - lo_x, hi_y - lo_y)
    size = 2 * float(max(model.half_size[0], model.half_size[1]))
    if size > TOO_LARGE * room:
        meshes = [s for s in scene.object1.shapes if s.file is not None]
        what = f"; is its mesh {meshes[0].file.name} in other units? check its scale" \
            if meshes else "; check the sizes in [object1] shapes"
        raise InputError(f"{scene.path}: {scene.object1.name} is {size:.3g} m across, far "
                         f"larger than {scene.object2.name}'s surface ({room:.3g} m){what}")


def penetration_hint(scene: Scene, model: SceneModel, rollout: Rollout) -> str:
    """Why the example starts inside object2: object1's size against the
    room it has, and which setting to change (a mesh's scale when object1
    is larger than object2's surface, else the release height)."""
    o1, o2 = scene.object1, scene.object2
    size = 2 * float(max(model.half_size))
    lo_x, lo_y, hi_x, hi_y = model.surface.hull.bounds
    room = max(hi_x - lo_x, hi_y - lo_y)
    lowest = measure(model, rollout.initial)["lowest"] / 1000
    top = model.surface.height
    where = (f"{scene.path}: the example starts with {o1.name} inside {o2.name} "
             f"(penetrating): {o1.name} is {size:.3g} m across, {o2.name}'s surface "
             f"{room:.3g} m, and {o1.name}'s lowest point is at z = {lowest:.3g} m "
             f"against the surface at {top:.3g} m")
    meshes = [(i, s) for i, s in enumerate(o1.shapes) if s.type == "mesh"]
    if size > room or size > 2.0:
        if meshes:
            i, s = meshes[0]
            return (f"{where}; {o1.name} is far too large: is its mesh {s.file.name} in "
                    f"millimetres or centimetres? set object1.shapes[{i}].scale "
                    f"(now {_scale_text(s.scale)}) to {_scale_text(s.scale, 0.001)} or "
                    f"{_scale_text(s.scale, 0.01)}")
        return f"{where}; {o1.name} is far too large: check the sizes in [object1] shapes"
    return (f"{where}; raise [example] z by at least {max(top - lowest, 0) + 0.005:.3g} m "
            "or check object1's shapes")


def conjunction(preds: dict[str, str]) -> str:
    """``P1 & P2 & ... & P5`` in aspect order."""
    return " & ".join(preds.get(a, "?") for a in ASPECTS)

