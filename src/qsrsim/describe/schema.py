"""The fact schema: the one module that writes facts for ``logic/``.

``logic/schema.lp`` documents every fact; this module is its Python twin.
Facts are produced as ASP text, which clingo parses in one go per batch
(measured faster than adding thousands of symbols through the backend
from Python, see ``benchmarks/bench_asp.py``).  The final states of a
labelled batch and their starts use the compact form ``measured/23`` (one fact per
state, the values the vocabulary reads): clingo's parse time grows with
the number of facts and terms, and a batch has thousands of states.
"""

from __future__ import annotations

import clingo
import numpy as np

from qsrsim.core.asp import AREA_BOUND, INT_BOUND, check_int
from qsrsim.core.params import AREA_SCALE, UNIT_SCALE
from qsrsim.world.measure import MEASURE_COLUMNS, BodyState, SceneModel, measure, row_measurement


def _check_range(where: str, linear, areas=()) -> None:
    """InputError when a measurement would not fit clingo's integers.

    ``linear``/``areas``: (name, value) pairs bounded by INT_BOUND (lengths
    in mm, angles in mrad, rates) and AREA_BOUND (mm2)."""
    for name, v in linear:
        if not -INT_BOUND <= v <= INT_BOUND:
            check_int(v, f"{where}: measured {name}", unit="(mm, mrad, mm/s or mrad/s)")
    for name, v in areas:
        if not -AREA_BOUND <= v <= AREA_BOUND:
            check_int(v, f"{where}: measured {name}", AREA_BOUND, "mm2")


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
    def mm(v) -> int:
        return int(round(v * UNIT_SCALE))

    hx, hy, hz = (mm(v) for v in model.half_size)
    lines = [
        f"object1({o1}).",
        f"object2({o2},{model.kind}).",
        f"action({model.action}).",
        f"top_height({o2},{mm(s.height)}).",
        f"surface_extent({o2},{mm(xs.min())},{mm(xs.max())},{mm(ys.min())},{mm(ys.max())}).",
        "ground_height(0).",
        f"half_size({o1},{hx},{hy},{hz}).",
        f"surface_area({o2},{round(s.hull.area * AREA_SCALE)}).",
    ]
    if s.floor is not None:
        lines.append(f"floor_height({o2},{mm(s.floor)}).")
    if getattr(s, "interior", None) is not None:
        x0, y0, x1, y1 = s.interior.bounds
        lines.append(f"interior_extent({o2},{mm(x0)},{mm(x1)},{mm(y0)},{mm(y1)}).")
        reach = float(np.linalg.norm(model.hull_points, axis=1).max())
        lines.append(f"footprint_radius({o1},{int(np.ceil(reach * UNIT_SCALE))}).")
    ext = [mm(v) for v in (xs.min(), xs.max(), ys.min(), ys.max())]
    _check_range(f"object2 {o2}", [("top_height", mm(s.height)),
                                   ("surface_extent", max(ext, key=abs)),
                                   ("half_size", max((hx, hy, hz), key=abs))]
                 + ([("floor_height", mm(s.floor))] if s.floor is not None else []),
                 [("surface_area", round(s.hull.area * AREA_SCALE))])
    lines += [f"has_face({o1},{f})." for f in model.faces]
    rmin, rmax = model.radius_range
    spread = int(round(1000 * (rmax - rmin) / rmax)) if rmax > 0 else 0
    lines.append(f"radius_spread({o1},{spread}).")
    return "\n".join(lines) + "\n"


#: faces in the order of measured/23's angle arguments
COMPACT_FACES = ("top", "bottom", "front", "back", "left", "right")


def measurement_facts(term: str, model: SceneModel, m: dict,
                      compact: bool | None = None) -> str:
    """Facts of one measured state ``m`` (from :func:`qsrsim.world.measure.measure`).

    ``compact`` (default: whether ``term`` is the final state ``final(I)``
    or the start ``initial(I)`` of a sampled instance) writes the one fact
    ``measured/23`` instead of the full form.
    """
    if compact is None:
        compact = term.startswith(("final(", "initial("))
    _check_measured(term, m)
    if compact:
        return measured_fact(term, m)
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


def _check_measured(term: str, m: dict) -> None:
    linear = [*m["position"], *m["lin_vel"], *m["ang_vel"], m["speed"], m["ang_speed"],
              m["lowest"], m["highest"], m["xy"][3], m["xy"][4]]
    if (max(map(abs, linear)) > INT_BOUND
            or max(abs(m["xy"][0]), abs(m["xy"][1]), abs(m["xy"][2])) > AREA_BOUND):
        names = ["position x", "position y", "position z", "lin_vel x", "lin_vel y",
                 "lin_vel z", "ang_vel x", "ang_vel y", "ang_vel z", "speed", "ang_speed",
                 "lowest", "highest", "xy_gap", "xy_boundary_gap"]
        _check_range(f"state {term}", zip(names, linear),
                     zip(("xy_area", "xy_area", "xy_overlap"), m["xy"][:3]))


def measured_values(term: str, m: dict) -> tuple:
    """The 22 integers after the state term of the compact fact
    ``measured/23`` of state ``term`` (logic/state_input.lp), range-checked
    as :func:`measurement_facts` does; a face object1 does not have is None
    (``#sup`` in the fact).  :func:`measured_symbol` makes the fact of them."""
    _check_measured(term, m)
    return _compact_values(m)


def _compact_values(m: dict) -> tuple:
    x, y, _ = m["position"]
    fa = m["face_angle"]
    a1, _, ov, gap, bgap = m["xy"]
    return (x, y, m["lowest"], m["highest"], m["tilt"], m["tilt_heading"],
            *(fa.get(f) for f in COMPACT_FACES),
            *m["lin_vel"], *m["ang_vel"], a1, ov, gap, bgap)


def _columns(*names) -> list[int]:
    return [MEASURE_COLUMNS.index(n) for n in names]


#: the columns of measure_table that measured/23 takes, in its order
_COMPACT_COLUMNS = _columns("x", "y", "lowest", "highest", "tilt", "tilt_heading",
                            *(f"angle_{f}" for f in COMPACT_FACES),
                            "vx", "vy", "vz", "wx", "wy", "wz",
                            "area1", "overlap", "gap", "boundary_gap")
#: the columns bounded by INT_BOUND and by AREA_BOUND (as _check_measured)
_LINEAR_COLUMNS = _columns("x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "speed",
                           "ang_speed", "lowest", "highest", "gap", "boundary_gap")
_AREA_COLUMNS = _columns("area1", "area2", "overlap")


def measured_rows(table, term) -> list[list[int]]:
    """:func:`measured_values` of every row of a measurement table at once.

    table : (k, len(MEASURE_COLUMNS)) int64, from
        :func:`qsrsim.world.measure.measure_table`
    term : callable, row index -> the state term (for the error message)
    returns : k lists of the 22 integers after the state term

    The range check is vectorised; the first row out of range raises the
    InputError :func:`measured_values` gives for it.
    """
    table = np.asarray(table, dtype=np.int64)
    bad = ((np.abs(table[:, _LINEAR_COLUMNS]) > INT_BOUND).any(axis=1)
           | (np.abs(table[:, _AREA_COLUMNS]) > AREA_BOUND).any(axis=1))
    if bad.any():
        k = int(np.argmax(bad))
        _check_measured(term(k), row_measurement(table[k]))
    return table[:, _COMPACT_COLUMNS].tolist()


def measured_fact(term: str, m: dict) -> str:
    """The compact fact ``measured/23`` of state ``term`` (logic/state_input.lp).

    Object2's area (``m["xy"][1]``) is not repeated: it is the scene fact
    ``surface_area/2``.  A face object1 does not have gets the angle
    ``#sup`` (it can neither point up nor beat another face).
    """
    values = ["#sup" if v is None else v for v in _compact_values(m)]
    return f"measured({term},{','.join(map(str, values))}).\n"


def measured_symbols(states) -> list:
    """The facts ``measured/23`` as clingo symbols, for the backend: one per
    ``(kind, i, values)`` of ``states``, the state term ``kind(i)`` (kind
    ``"final"`` or ``"initial"``) and the 22 :func:`measured_values`.
    The same atoms as :func:`measured_fact`'s text, without clingo parsing
    it (each number symbol is made once per call)."""
    function = clingo.Function
    numbers = _Numbers()
    numbers[None] = clingo.Supremum
    number = numbers.__getitem__
    return [function("measured", [function(kind, [number(i)]), *map(number, values)])
            for kind, i, values in states]


class _Numbers(dict):
    """int -> clingo.Number, each made on first use."""

    def __missing__(self, value):
        sym = self[value] = clingo.Number(value)
        return sym


def state_facts(term: str, model: SceneModel, state: BodyState) -> str:
    """Measure ``state`` and render its facts under state term ``term``."""
    return measurement_facts(term, model, measure(model, state))
