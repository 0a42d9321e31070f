"""The fact schema: the one module that writes facts for ``logic/``.

``logic/schema.lp`` documents every fact; this module is its Python twin.
Facts are produced as ASP text, which clingo parses in one go per batch
(measured faster than adding thousands of symbols through the backend
from Python, see ``benchmarks/bench_label.py``).
"""

from __future__ import annotations

from collections.abc import Iterable

from qsrsim.measure import SceneModel, measure, BodyState

#: encodings deriving holds/3 for states (see qsrsim.vocabulary)
STATE_TERMS = ("init", "goal")


def term_initial(i: int) -> str:
    return f"initial({i})"


def term_final(i: int) -> str:
    return f"final({i})"


def scene_facts(model: SceneModel) -> str:
    """Facts about the scene itself (no state argument)."""
    o1, o2 = model.object1, model.object2
    s = model.surface
    xs, ys = s.markers.points[:, 0], s.markers.points[:, 1]
    if model.kind == "container":
        top = s.markers.points[s.markers.faces == 0]
        xs, ys = top[:, 0], top[:, 1]
    hx, hy, hz = (int(round(v * 1000)) for v in model.half_size)
    lines = [
        f"object1({o1}).",
        f"object2({o2},{model.kind}).",
        f"action({model.action}).",
        f"top_height({o2},{int(round(s.height * 1000))}).",
        f"surface_extent({o2},{int(round(xs.min() * 1000))},{int(round(xs.max() * 1000))},"
        f"{int(round(ys.min() * 1000))},{int(round(ys.max() * 1000))}).",
        "ground_height(0).",
        f"half_size({o1},{hx},{hy},{hz}).",
    ]
    if s.floor is not None:
        lines.append(f"floor_height({o2},{int(round(s.floor * 1000))}).")
    lines += [f"has_face({o1},{f})." for f in model.faces]
    return "\n".join(lines) + "\n"


def measurement_facts(term: str, model: SceneModel, m: dict) -> str:
    """Facts of one measured state ``m`` (from :func:`qsrsim.measure.measure`)."""
    o1, o2 = model.object1, model.object2
    x, y, z = m["position"]
    r, p, yw = m["euler"]
    vx, vy, vz = m["lin_vel"]
    wx, wy, wz = m["ang_vel"]
    a1, a2, ov, gap, bgap = m["xy"]
    parts = [
        f"state({term}).",
        f"position({term},{o1},{x},{y},{z}).",
        f"euler({term},{o1},{r},{p},{yw}).",
        f"lowest({term},{o1},{m['lowest']}).",
        f"highest({term},{o1},{m['highest']}).",
        f"tilt({term},{o1},{m['tilt']}).",
        f"tilt_heading({term},{o1},{m['tilt_heading']}).",
        f"lin_vel({term},{o1},{vx},{vy},{vz}).",
        f"speed({term},{o1},{m['speed']}).",
        f"ang_vel({term},{o1},{wx},{wy},{wz}).",
        f"ang_speed({term},{o1},{m['ang_speed']}).",
        f"xy_area({term},{o1},{a1}).",
        f"xy_area({term},{o2},{a2}).",
        f"xy_overlap({term},{o1},{o2},{ov}).",
        f"xy_gap({term},{o1},{o2},{gap}).",
        f"xy_boundary_gap({term},{o1},{o2},{bgap}).",
    ]
    parts += [f"face_angle({term},{o1},{f},{a})." for f, a in m["face_angle"].items()]
    return "\n".join(parts) + "\n"


def state_facts(term: str, model: SceneModel, state: BodyState) -> str:
    """Measure ``state`` and render its facts under state term ``term``."""
    return measurement_facts(term, model, measure(model, state))


def instance_facts(indices: Iterable[int]) -> str:
    return "".join(f"instance({i}).\n" for i in indices)
