"""The description vocabulary (logic/*.lp) through real clingo.

Facts are written by hand for a support (a table, top at 750 mm) and a
container (a basket, rim 300 mm, floor 20 mm), and for a box-shaped die
(six faces) and a ball (no faces).
"""

from __future__ import annotations

import ast as ast_py
import re
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import clingo
import pytest
from clingo import ast
from helpers import GOLDEN
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from qsrsim.core import asp
from qsrsim.core.params import ASPECTS
from qsrsim.core.paths import logic_dir, logic_file
from qsrsim.describe.vocabulary import (
    DESCRIPTION_FILES,
    LABEL_FILES,
    LIMIT_FILES,
    load_vocabulary,
    vocabulary_hash,
)

FACES = ("top", "bottom", "front", "back", "left", "right")

# ------------------------------------------------------------------ scenes

TABLE = dict(name="table", kind="support", top=750, floor=None,
             extent=(-500, 500, -300, 300), area=600000)
BASKET = dict(name="basket", kind="container", top=300, floor=20,
              extent=(-200, 200, -150, 150), area=120000)


def scene_text(o1: str, o2: dict, faces=FACES, ground=0) -> str:
    xmin, xmax, ymin, ymax = o2["extent"]
    out = [f"object1({o1}).", f"object2({o2['name']},{o2['kind']}).",
           "action(release).", f"top_height({o2['name']},{o2['top']}).",
           f"surface_extent({o2['name']},{xmin},{xmax},{ymin},{ymax}).",
           f"half_size({o1},20,20,20)."]
    if ground is not None:
        out.append(f"ground_height({ground}).")
    if o2["floor"] is not None:
        out.append(f"floor_height({o2['name']},{o2['floor']}).")
    out += [f"has_face({o1},{f})." for f in faces]
    return "\n".join(out) + "\n"


def xy_for(rel: str, a2: int):
    """(A1, A2, overlap, gap, boundary gap) realising an RCC-8 relation."""
    return {
        "ntpp": (1600, a2, 1600, 0, 280),
        "tpp": (1600, a2, 1600, 0, 0),
        "eq": (a2, a2, a2, 0, 0),
        "po": (1600, a2, 800, 0, 0),
        "tppi": (a2 + 10000, a2, a2, 0, 0),
        "ntppi": (a2 + 10000, a2, a2, 0, 50),
        "ec": (1600, a2, 0, 0, 0),
        "dc": (1600, a2, 0, 100, 100),
    }[rel]


def state_text(s: str, o1: str, o2: dict, *, pos=(0, 0, 850), euler=(0, 0, 0),
               low=830, high=870, rel="ntpp", xy=None, tilt=0, heading=0,
               faces=None, up="top", lin=(0, 0, 0), ang=(0, 0, 0),
               face_list=FACES) -> str:
    """Measurement facts of one state ``s`` (defaults: upright die over the top)."""
    a1, a2, ov, gap, bgap = xy if xy is not None else xy_for(rel, o2["area"])
    n2 = o2["name"]
    out = [f"state({s}).", f"position({s},{o1},{pos[0]},{pos[1]},{pos[2]}).",
           f"euler({s},{o1},{euler[0]},{euler[1]},{euler[2]}).",
           f"lowest({s},{o1},{low}).", f"highest({s},{o1},{high}).",
           f"tilt({s},{o1},{tilt}).", f"tilt_heading({s},{o1},{heading}).",
           f"lin_vel({s},{o1},{lin[0]},{lin[1]},{lin[2]}).",
           f"speed({s},{o1},{abs(lin[0]) + abs(lin[1]) + abs(lin[2])}).",
           f"ang_vel({s},{o1},{ang[0]},{ang[1]},{ang[2]}).",
           f"ang_speed({s},{o1},{abs(ang[0]) + abs(ang[1]) + abs(ang[2])}).",
           f"xy_area({s},{o1},{a1}).", f"xy_area({s},{n2},{a2}).",
           f"xy_overlap({s},{o1},{n2},{ov}).", f"xy_gap({s},{o1},{n2},{gap}).",
           f"xy_boundary_gap({s},{o1},{n2},{bgap})."]
    if faces is None:  # one face straight up, its opposite down, the rest level
        opposite = dict(top="bottom", bottom="top", front="back", back="front",
                        left="right", right="left")
        faces = {f: 1571 for f in face_list}
        if up in faces:
            faces[up] = 0
            faces[opposite[up]] = 3142
    out += [f"face_angle({s},{o1},{f},{a})." for f, a in faces.items()]
    return "\n".join(out) + "\n"


def holds_of(symbols) -> dict[str, dict[str, list[clingo.Symbol]]]:
    """{state: {aspect: [predicate symbols]}} of the holds/3 atoms."""
    out: dict[str, dict[str, list]] = defaultdict(lambda: defaultdict(list))
    for sym in asp.atoms(symbols, "holds", 3):
        s, a, p = sym.arguments
        out[str(s)][str(a)].append(p)
    return out


def describe(text: str, consts=None, extra="") -> list[clingo.Symbol]:
    return asp.solve(asp.encoding_paths(DESCRIPTION_FILES), text, consts, extra)


# ------------------------------------------------------- table of cases

LEVEL_FACES = {f: 1000 for f in FACES}   # no face up (tilted poses)
SIDE_FACES = {"front": 1571, "back": 1571}   # a slab's faces, level when it stands
DIRS = {(1, 0): "east", (-1, 0): "west", (0, 1): "north", (0, -1): "south",
        (1, 1): "northeast", (-1, 1): "northwest", (1, -1): "southeast",
        (-1, -1): "southwest"}
SPEED = {1: 21, 0: 20, -1: -21}          # just beyond / exactly at move_tol


def linear_cases():
    cases = []
    for sx in (-1, 0, 1):
        for sy in (-1, 0, 1):
            for sz in (-1, 0, 1):
                if (sx, sy) == (0, 0):
                    name = {0: "at_rest", -1: "falling", 1: "rising"}[sz]
                else:
                    verb = {0: "moving", -1: "falling", 1: "rising"}[sz]
                    name = f"{verb}_{DIRS[(sx, sy)]}"
                lin = (SPEED[sx], SPEED[sy], SPEED[sz])
                cases.append(("die", TABLE, "p4", name, dict(lin=lin)))
    return cases


def angular_cases():
    spin = {1: 201, 0: 200, -1: -201}    # just beyond / exactly at spin_tol
    cases = [("die", TABLE, "p5", "not_rotating", dict(ang=(200, -200, 0)))]
    for k, axis in enumerate("xyz"):
        for sign, word in ((1, "pos"), (-1, "neg")):
            ang = [0, 0, 0]
            ang[k] = spin[sign]
            cases.append(("die", TABLE, "p5", f"rotating_{word}_{axis}", dict(ang=tuple(ang))))
    cases.append(("die", TABLE, "p5", "tumbling", dict(ang=(201, 0, -201))))
    cases.append(("ball", BASKET, "p5", "tumbling", dict(ang=(3000, 3000, 3000))))
    return cases


CASES = [
    # --- P1, support: table top at 750, contact_tol 5 ---------------------
    ("die", TABLE, "p1", "over", dict(low=830, rel="ntpp")),
    ("die", TABLE, "p1", "over", dict(low=756, high=796, rel="ntpp")),
    ("die", TABLE, "p1", "over_edge", dict(low=830, rel="tpp")),
    ("die", TABLE, "p1", "over_edge", dict(low=830, rel="eq")),
    ("die", TABLE, "p1", "partly_over", dict(low=830, rel="po")),
    ("die", TABLE, "p1", "over_covering", dict(low=830, rel="tppi")),
    ("die", TABLE, "p1", "over_covering", dict(low=830, rel="ntppi")),
    ("die", TABLE, "p1", "above_beside", dict(low=830, rel="dc")),
    ("die", TABLE, "p1", "above_beside", dict(low=830, rel="ec")),
    ("die", TABLE, "p1", "on", dict(low=752, high=792, rel="ntpp")),
    ("die", TABLE, "p1", "on", dict(low=755, high=795, rel="tpp")),
    ("die", TABLE, "p1", "overhanging", dict(low=750, high=790, rel="po")),
    ("die", TABLE, "p1", "on_covering", dict(low=745, high=785, rel="ntppi")),
    ("die", TABLE, "p1", "level_beside", dict(low=755, high=795, rel="ec")),
    ("die", TABLE, "p1", "penetrating", dict(low=700, high=760, rel="ntpp")),
    ("die", TABLE, "p1", "penetrating", dict(low=744, high=745, rel="po")),
    ("die", TABLE, "p1", "beside", dict(low=700, high=745, rel="dc")),
    ("die", TABLE, "p1", "under", dict(low=100, high=200, rel="ntpp")),
    ("die", TABLE, "p1", "under", dict(low=700, high=744, rel="po")),
    ("die", TABLE, "p1", "fallen_off", dict(low=0, high=40, rel="dc")),
    ("die", TABLE, "p1", "fallen_off", dict(low=5, high=45, rel="ec")),
    ("die", TABLE, "p1", "below_beside", dict(low=400, high=440, rel="dc")),
    ("die", TABLE, "p1", "below_beside", dict(low=6, high=46, rel="dc")),
    # --- P1, container: rim 300, floor 20 ----------------------------------
    ("ball", BASKET, "p1", "over", dict(low=400, high=480, rel="ntpp")),
    ("ball", BASKET, "p1", "over_edge", dict(low=306, high=386, rel="eq")),
    ("ball", BASKET, "p1", "partly_over", dict(low=400, high=480, rel="po")),
    ("ball", BASKET, "p1", "over_covering", dict(low=400, high=480, rel="tppi")),
    ("ball", BASKET, "p1", "above_beside", dict(low=1000, high=1080, rel="dc")),
    ("ball", BASKET, "p1", "on_rim", dict(low=300, high=380, rel="po")),
    ("ball", BASKET, "p1", "on_rim", dict(low=295, high=375, rel="ntpp")),
    ("ball", BASKET, "p1", "level_beside", dict(low=305, high=385, rel="dc")),
    ("ball", BASKET, "p1", "inside", dict(low=20, high=100, rel="ntpp")),
    ("ball", BASKET, "p1", "inside", dict(low=15, high=95, rel="tpp")),
    ("ball", BASKET, "p1", "inside", dict(low=294, high=374, rel="ntpp")),
    ("ball", BASKET, "p1", "caught_on_wall", dict(low=150, high=230, rel="po")),
    ("ball", BASKET, "p1", "caught_on_wall", dict(low=150, high=230, rel="ntppi")),
    ("ball", BASKET, "p1", "beside", dict(low=150, high=230, rel="dc")),
    ("ball", BASKET, "p1", "under", dict(low=14, high=94, rel="ntpp")),
    ("ball", BASKET, "p1", "fallen_off", dict(low=5, high=85, rel="dc")),
    ("ball", BASKET, "p1", "below_beside", dict(low=10, high=90, rel="ec")),
    # --- P2, relative to the table's extent -------------------------------
    ("die", TABLE, "p2", "central_to", dict(pos=(0, 0, 850))),
    ("die", TABLE, "p2", "central_to", dict(pos=(500, -300, 850))),
    ("die", TABLE, "p2", "central_to", dict(pos=(-500, 300, 850))),
    ("die", TABLE, "p2", "north_of", dict(pos=(0, 301, 850))),
    ("die", TABLE, "p2", "south_of", dict(pos=(500, -301, 850))),
    ("die", TABLE, "p2", "east_of", dict(pos=(501, 0, 850))),
    ("die", TABLE, "p2", "west_of", dict(pos=(-501, 300, 850))),
    ("die", TABLE, "p2", "northeast_of", dict(pos=(600, 400, 850))),
    ("die", TABLE, "p2", "northwest_of", dict(pos=(-600, 400, 850))),
    ("die", TABLE, "p2", "southeast_of", dict(pos=(600, -400, 850))),
    ("die", TABLE, "p2", "southwest_of", dict(pos=(-501, -301, 850))),
    ("ball", BASKET, "p2", "west_of", dict(pos=(-800, 0, 1000), rel="dc")),
    # --- P3: die with six faces, upright_tol 262, side_tol 262 -----------
    ("die", TABLE, "p3", "straight_along_z", dict(up="top")),
    ("die", TABLE, "p3", "straight_along_z",
     dict(faces={**LEVEL_FACES, "top": 262}, tilt=262)),
    ("die", TABLE, "p3", "upside_down", dict(up="bottom", tilt=3142)),
    ("die", TABLE, "p3", "front_up", dict(up="front", tilt=1571)),
    ("die", TABLE, "p3", "back_up", dict(up="back", tilt=1571)),
    ("die", TABLE, "p3", "left_up", dict(up="left", tilt=1571)),
    ("die", TABLE, "p3", "right_up", dict(faces={**LEVEL_FACES, "right": 100}, tilt=1571)),
    ("die", TABLE, "p3", "lying_on_side", dict(faces=LEVEL_FACES, tilt=1571)),
    ("die", TABLE, "p3", "lying_on_side", dict(faces=LEVEL_FACES, tilt=1309)),
    ("die", TABLE, "p3", "lying_on_side", dict(faces=LEVEL_FACES, tilt=1833)),
    ("die", TABLE, "p3", "tilted_east", dict(faces=LEVEL_FACES, tilt=500, heading=0)),
    ("die", TABLE, "p3", "tilted_east", dict(faces=LEVEL_FACES, tilt=1308, heading=785)),
    ("die", TABLE, "p3", "tilted_north", dict(faces=LEVEL_FACES, tilt=500, heading=786)),
    ("die", TABLE, "p3", "tilted_north", dict(faces=LEVEL_FACES, tilt=500, heading=2356)),
    ("die", TABLE, "p3", "tilted_west", dict(faces=LEVEL_FACES, tilt=500, heading=2357)),
    ("die", TABLE, "p3", "tilted_west", dict(faces=LEVEL_FACES, tilt=500, heading=-2356)),
    ("die", TABLE, "p3", "tilted_south", dict(faces=LEVEL_FACES, tilt=500, heading=-2355)),
    ("die", TABLE, "p3", "tilted_south", dict(faces=LEVEL_FACES, tilt=500, heading=-785)),
    ("die", TABLE, "p3", "tilted_inverted", dict(faces=LEVEL_FACES, tilt=1834)),
    ("die", TABLE, "p3", "tilted_inverted", dict(faces=LEVEL_FACES, tilt=2800, heading=-3141)),
    ("ball", TABLE, "p3", "orientation_free", dict(faces={})),
    ("ball", BASKET, "p3", "orientation_free", dict(faces={}, tilt=3142, heading=1000)),
    # a slab whose only flat faces are front and back (a mesh with one flat
    # side): standing, its top axis up (within free_form_tol) though no face
    # is; leaning further, tilted
    ("slab", TABLE, "p3", "straight_along_z", dict(faces=SIDE_FACES, tilt=0, heading=0)),
    ("slab", TABLE, "p3", "straight_along_z", dict(faces=SIDE_FACES, tilt=785, heading=900)),
    ("slab", TABLE, "p3", "tilted_east", dict(faces=SIDE_FACES, tilt=786, heading=0)),
    *linear_cases(),
    *angular_cases(),
]


def run_cases(cases):
    """Solve each (object1, object2) group of cases in one grounding.

    Returns [(case, {aspect: [predicates]})] in the order of ``cases``.
    """
    groups = defaultdict(list)
    for k, case in enumerate(cases):
        groups[(case[0], case[1]["name"])].append((k, case))
    results = [None] * len(cases)
    for (o1, _), members in groups.items():
        o2 = members[0][1][1]
        faces = () if o1 == "ball" else tuple(SIDE_FACES) if o1 == "slab" else FACES
        text = scene_text(o1, o2, faces=faces)
        for k, (_, _, _, _, kw) in members:
            text += state_text(f"s{k}", o1, o2, face_list=faces, **kw)
        by_state = holds_of(describe(text))
        for k, case in members:
            results[k] = (case, by_state[f"s{k}"])
    return results


@pytest.fixture(scope="module")
def vocabulary():
    return load_vocabulary()


@pytest.fixture(scope="module")
def case_results():
    return run_cases(CASES)


@pytest.mark.parametrize("k", range(len(CASES)),
                         ids=[f"{c[2]}-{c[3]}-{i}" for i, c in enumerate(CASES)])
def test_case_holds_expected_predicate(case_results, k):
    (o1, o2, aspect, name, kw), got = case_results[k]
    assert set(got) == set(ASPECTS), f"aspects described: {sorted(got)}"
    for a, preds in got.items():
        assert len(preds) == 1, f"{a}: {preds}"
    pred = got[aspect][0]
    assert pred.name == name, f"{kw} gave {pred}"
    args = [str(a) for a in pred.arguments]
    assert args == ([o1, o2["name"]] if aspect in ("p1", "p2") else [o1])


def test_every_vocabulary_predicate_is_exercised(vocabulary, case_results):
    seen = {(c[2], got[c[2]][0].name) for c, got in case_results}
    declared = {(p.aspect, p.name) for p in vocabulary}
    assert seen == declared


def test_vocabulary_declares_enough_predicates(vocabulary):
    assert len(vocabulary) >= 67
    assert len({(p.aspect, p.name) for p in vocabulary}) == len(vocabulary)
    counts = defaultdict(int)
    for p in vocabulary:
        counts[p.aspect] += 1
        assert p.meaning.strip(), p
        assert p.arity == (2 if p.aspect in ("p1", "p2") else 1)
    assert dict(counts) == {"p1": 17, "p2": 9, "p3": 13, "p4": 27, "p5": 8}
    assert [p.aspect for p in vocabulary] == sorted(p.aspect for p in vocabulary)
    assert vocabulary[0].name == "over"          # file order within an aspect


# ------------------------------------------------------------- RCC-8

RCC8_CASES = [
    # (A1, A2, overlap, gap, boundary gap) -> relation  (touch 2, area 20)
    ((1600, 600000, 0, 3, 3), "dc"),
    ((1600, 600000, 0, 2, 2), "ec"),          # gap exactly touch_tol
    ((1600, 600000, 20, 0, 0), "ec"),         # overlap exactly area_tol
    ((1600, 600000, 21, 0, 0), "po"),
    ((1600, 600000, 1580, 0, 0), "tpp"),      # A1-Ov exactly area_tol
    ((1600, 600000, 1579, 0, 0), "po"),
    ((1600, 600000, 1600, 0, 2), "tpp"),      # boundary gap exactly touch_tol
    ((1600, 600000, 1600, 0, 3), "ntpp"),
    ((1000, 1020, 1000, 0, 0), "eq"),         # both within area_tol
    ((1000, 1021, 1000, 0, 0), "tpp"),
    ((1000, 1021, 1000, 0, 9), "ntpp"),
    ((5000, 1000, 1000, 0, 1), "tppi"),
    ((5000, 1000, 1000, 0, 40), "ntppi"),
    ((5000, 1000, 990, 0, 40), "ntppi"),      # A2-Ov 10 <= area_tol
    ((5000, 1000, 979, 0, 40), "po"),
    ((0, 0, 0, 0, 0), "ec"),                  # degenerate: empty hulls
    ((0, 600000, 0, 500, 500), "dc"),
]


def rcc8_of(cases, consts=None):
    text = scene_text("die", TABLE)
    for k, (xy, _) in enumerate(cases):
        text += state_text(f"r{k}", "die", TABLE, xy=xy)
    syms = describe(text, consts, extra="#show rcc8/4. #show footprint/4.")
    rel = defaultdict(list)
    for s in asp.atoms(syms, "rcc8", 4):
        rel[str(s.arguments[0])].append(str(s.arguments[3]))
    foot = defaultdict(list)
    for s in asp.atoms(syms, "footprint", 4):
        foot[str(s.arguments[0])].append(str(s.arguments[3]))
    return rel, foot


def test_rcc8_hand_worked_cases():
    rel, foot = rcc8_of(RCC8_CASES)
    classes = dict(ntpp="within", tpp="within", eq="within", po="partial",
                   tppi="covering", ntppi="covering", dc="apart", ec="apart")
    for k, (xy, expected) in enumerate(RCC8_CASES):
        assert rel[f"r{k}"] == [expected], (xy, rel[f"r{k}"])
        assert foot[f"r{k}"] == [classes[expected]]


def test_rcc8_thresholds_are_overridable():
    cases = [((1600, 600000, 0, 2, 2), "dc"), ((1600, 600000, 20, 0, 0), "po"),
             ((1600, 600000, 1600, 0, 2), "ntpp")]
    rel, _ = rcc8_of(cases, consts={"touch_tol": 1, "area_tol": 0})
    for k, (xy, expected) in enumerate(cases):
        assert rel[f"r{k}"] == [expected], xy


def test_contact_tol_is_overridable():
    text = scene_text("die", TABLE) + state_text("s", "die", TABLE, low=760, high=800)
    assert holds_of(describe(text))["s"]["p1"][0].name == "over"
    got = holds_of(describe(text, {"contact_tol": 10}))["s"]["p1"][0]
    assert got.name == "on"


# ------------------------------------------------- exclusive and exhaustive

EDGE = [-1, 0, 1, 2, 3, 5, 6, 15, 19, 20, 21, 199, 200, 201, 262, 263,
        745, 750, 755, 785, 786, 1309, 1571, 1833, 2356, 2357, 3142, -785, -2356]
ints = st.one_of(st.sampled_from(EDGE), st.integers(-4000, 4000))


def near(values):
    """Values at, and one either side of, each height +- contact_tol (5)."""
    return sorted({v + d for v in values for d in (-6, -5, -4, -1, 0, 1, 4, 5, 6)})


@st.composite
def random_state(draw, o1_faces: bool, heights, extent):
    a2 = draw(st.sampled_from([0, 20, 21, 1000, 600000]) | st.integers(0, 10 ** 6))
    xy = (draw(st.sampled_from([0, 20, 1000, a2, a2 + 20, a2 + 21]) | st.integers(0, 10 ** 6)),
          a2,
          draw(st.sampled_from([0, 20, 21, a2, max(a2 - 20, 0), max(a2 - 21, 0)])
               | st.integers(0, 10 ** 6)),
          draw(st.sampled_from([0, 2, 3]) | st.integers(0, 5000)),
          draw(st.sampled_from([0, 2, 3]) | st.integers(0, 5000)))
    z = st.sampled_from(near(heights)) | ints
    low = draw(z)
    faces = {}
    if o1_faces:
        faces = {f: draw(st.sampled_from([0, 261, 262, 263, 1571, 3142])
                         | st.integers(0, 3142)) for f in FACES}
    xs = st.sampled_from(near(extent[:2])) | ints
    ys = st.sampled_from(near(extent[2:])) | ints
    return dict(pos=(draw(xs), draw(ys), draw(ints)),
                low=low, high=draw(st.sampled_from([low, low + 1]) | z), xy=xy,
                tilt=draw(st.sampled_from([0, 262, 1308, 1309, 1571, 1833, 1834, 3142])
                          | st.integers(0, 3142)),
                heading=draw(st.sampled_from([0, 785, 786, 2356, 2357, -785, -786,
                                              -2356, -2357, 3142, -3141])
                             | st.integers(-3141, 3142)),
                faces=faces,
                lin=(draw(ints), draw(ints), draw(ints)),
                ang=(draw(ints), draw(ints), draw(ints)))


@st.composite
def random_world(draw):
    kind = draw(st.sampled_from(["support", "container"]))
    extent = (draw(ints), draw(ints), draw(ints), draw(ints))
    top = draw(ints)
    floor = draw(st.none() | st.sampled_from(near([top])) | ints) \
        if kind == "container" else None
    ground = draw(st.sampled_from([None, 0]) | ints)
    o2 = dict(name="o", kind=kind, top=top, floor=floor, extent=extent, area=0)
    heights = [top, 0 if ground is None else ground] + ([] if floor is None else [floor])
    has_faces = draw(st.booleans())
    states = draw(st.lists(random_state(has_faces, heights, extent),
                           min_size=1, max_size=6))
    return o2, has_faces, states, ground


@settings(max_examples=80, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(random_world())
def test_exactly_one_predicate_per_aspect_per_state(world):
    o2, has_faces, states, ground = world
    faces = FACES if has_faces else ()
    text = scene_text("obj", o2, faces=faces, ground=ground)
    for k, kw in enumerate(states):
        text += state_text(f"q{k}", "obj", o2, face_list=faces, **kw)
    got = holds_of(describe(text, extra="#show rcc8/4."))
    assert set(got) == {f"q{k}" for k in range(len(states))}
    for s, by_aspect in got.items():
        assert set(by_aspect) == set(ASPECTS), (s, dict(by_aspect))
        for a, preds in by_aspect.items():
            assert len(preds) == 1, (s, a, preds)


def test_states_without_measurements_get_no_predicates():
    text = scene_text("die", TABLE) + "state(empty).\n" + state_text("s", "die", TABLE)
    got = holds_of(describe(text))
    assert set(got) == {"s"}


# ---------------------------------------------------------------- golden

def atoms_text(symbols) -> str:
    return "".join(f"{s}.\n" for s in sorted(symbols, key=str))


@pytest.mark.parametrize("name", ["die_table", "ball_basket"])
def test_golden_instance(name):
    facts = (GOLDEN / f"{name}_facts.lp").read_text()
    files = list(dict.fromkeys(LABEL_FILES + LIMIT_FILES))
    got = atoms_text(asp.solve(asp.encoding_paths(files), facts))
    assert got == (GOLDEN / f"{name}_expected.lp").read_text()


# ---------------------------------------------------------------- CLI

def test_cli_lists_vocabulary():
    exe = Path(sys.executable).parent / "qsrsim"        # the installed script
    cmd = [str(exe)] if exe.is_file() else [sys.executable, "-m", "qsrsim"]
    out = subprocess.run([*cmd, "vocabulary"],
                         capture_output=True, text=True, check=True).stdout
    lines = out.strip().splitlines()
    assert len(lines) >= 67
    for line in lines:
        m = re.match(r"^(p[1-5])\s+([a-z_]+)/([12])\s+(\S.*)$", line)
        assert m, line
    assert any(re.match(r"^p1\s+over/2\s+\S", line) for line in lines)


def test_cli_aspect_filter_and_asp_format(vocabulary):
    out = subprocess.run([sys.executable, "-m", "qsrsim", "vocabulary", "--aspect", "p2",
                          "--format", "asp"], capture_output=True, text=True,
                         check=True).stdout
    ctl = clingo.Control(["--warn=none"])
    ctl.add("base", [], out)
    ctl.ground([("base", [])])
    facts = {str(a.symbol) for a in ctl.symbolic_atoms}
    expected = {p.as_fact()[:-1] for p in vocabulary if p.aspect == "p2"}
    assert facts == expected and len(facts) == 9


def test_clingo_command_line_agrees_with_asp_solve(tmp_path):
    text = scene_text("die", TABLE)
    for k, case in enumerate(CASES[:30]):
        if case[0] == "die" and case[1] is TABLE:
            text += state_text(f"s{k}", "die", TABLE, **case[4])
    facts = tmp_path / "facts.lp"
    facts.write_text(text)
    paths = [str(p) for p in asp.encoding_paths(DESCRIPTION_FILES)]
    proc = subprocess.run([sys.executable, "-m", "clingo", "--outf=0", "-V0",
                           *paths, str(facts)], capture_output=True, text=True)
    lines = proc.stdout.splitlines()
    assert "SATISFIABLE" in lines, proc.stdout + proc.stderr
    model = lines[0].split()
    cli = {a for a in model if a.startswith("holds(")}
    py = {str(s) for s in asp.atoms(describe(text), "holds", 3)}
    assert cli == py and len(py) == 5 * text.count("state(")


# ---------------------------------------------------------- file style

def _elsewhere(stm, path):
    """Whether a statement comes from a file ``path`` includes."""
    return Path(stm.location.begin.filename).resolve() != Path(path).resolve()


def _heads(path):
    """(name, arity) of every rule head of ``path`` (not of files it includes)."""
    heads = set()

    def on_statement(stm):
        if _elsewhere(stm, path):
            return
        if (stm.ast_type == ast.ASTType.Rule
                and stm.head.ast_type == ast.ASTType.Literal
                and stm.head.atom.ast_type == ast.ASTType.SymbolicAtom):
            term = stm.head.atom.symbol
            heads.add((term.name, len(term.arguments)))

    ast.parse_files([str(path)], on_statement)
    return heads


def _documented(text):
    """(name, arity) of every ``%*! name(Args)`` docstring, and the names of
    the documented constants (``%*! name`` or ``%*! #const name=...``)."""
    preds = {(m[1], len(m[2].split(",")) if m[2] else 0)
             for m in re.finditer(r"%\*! (\w+)(?:\(([^)]*)\))?", text)}
    consts = set(re.findall(r"%\*! (\w+)\n", text))
    consts |= set(re.findall(r"%\*! #const (\w+)\s*=", text))
    return preds, consts


def _shown(path):
    """Names of the predicates (or tuple terms: '') a file's #show directives show."""
    names = set()

    def on_statement(stm):
        if _elsewhere(stm, path):
            return
        if stm.ast_type == ast.ASTType.ShowSignature:
            names.add((stm.name, stm.arity))
        elif stm.ast_type == ast.ASTType.ShowTerm:
            t = stm.term
            names.add((t.name if t.ast_type == ast.ASTType.Function else "", None))

    ast.parse_files([str(path)], on_statement)
    return names


def _check_documented(name):
    text = logic_file(name).read_text()
    preds, consts = _documented(text)
    for const in re.findall(r"#const\s+(\w+)", text):
        assert const in consts, (name, const)
    heads = _heads(logic_file(name))
    assert heads <= preds, (name, sorted(heads - preds))
    return text, preds


# the vocabulary: loaded together, no #show of their own
VOCABULARY_LP = ["schema.lp", "state_input.lp", "params.lp", "rcc8.lp", "connectedness.lp",
                 "direction.lp", "orientation.lp", "linear_velocity.lp",
                 "angular_velocity.lp", "labels.lp", "limits.lp", "start.lp",
                 "compact_tuples.lp"]
# the output interfaces of the vocabulary (show.lp) and of the Python calls
SHOW_LP = ["show.lp", "show/batch_rows.lp", "show/bounds.lp", "show/vocabulary.lp"]
# loaded directly by users (`python -m clingo logic/allowed.lp RESULTS.lp ...`)
TOP_LEVEL_LP = ["allowed.lp", "repair.lp", "plan.lp"]   # plan.lp: qsrsim plan's goal check
# included by a top-level file, no #show of their own
PART_LP = ["safe_boxes.lp", "touchdown.lp"]


@pytest.mark.parametrize("name", VOCABULARY_LP + PART_LP)
def test_style_of_logic_files(name):
    text, _ = _check_documented(name)
    assert "#show" not in text, name


@pytest.mark.parametrize("name", SHOW_LP)
def test_style_of_show_files(name):
    _check_documented(name)
    assert _shown(logic_file(name)), f"{name} shows nothing"


@pytest.mark.parametrize("name", TOP_LEVEL_LP)
def test_style_of_top_level_files(name):
    """A file users load directly: documented header with its usage, every
    constant and head documented, every shown predicate documented (its
    #show lines are its interface), and it grounds on its own."""
    text, preds = _check_documented(name)
    assert text.startswith("% ====") and "Usage:" in text.split("% ====")[1], name
    shown = _shown(logic_file(name))
    assert shown, f"{name} has no #show: its output would be every atom"
    documented_names = {p for p, _ in preds}
    undocumented = sorted(n for n, _ in shown if n not in documented_names)
    assert undocumented == [], (name, undocumented)
    for sig, arity in shown:
        if arity is not None:   # #show p/n: p/n itself is documented
            assert (sig, arity) in preds, (name, sig, arity)
    proc = subprocess.run([sys.executable, "-m", "clingo", "--outf=0", "-V0",
                           str(logic_file(name))], capture_output=True, text=True,
                          cwd=logic_dir().parent)
    assert "SATISFIABLE" in proc.stdout.splitlines(), proc.stdout + proc.stderr
    assert "error" not in proc.stderr.lower(), proc.stderr


def test_show_lives_only_in_show_and_top_level_files():
    root = logic_dir()
    with_show = sorted(p.relative_to(root).as_posix() for p in root.rglob("*.lp")
                       if "#show" in p.read_text())
    assert with_show == sorted(SHOW_LP + TOP_LEVEL_LP)
    everything = sorted(p.relative_to(root).as_posix() for p in root.rglob("*.lp"))
    assert everything == sorted(VOCABULARY_LP + SHOW_LP + TOP_LEVEL_LP + PART_LP), \
        "a new .lp file needs a place in the style tests"


def test_no_show_directive_in_python_strings():
    import qsrsim
    src = Path(qsrsim.__file__).resolve().parent
    offenders = []
    for path in src.rglob("*.py"):
        tree = ast_py.parse(path.read_text())
        # a #show mentioned in prose is fine: docstrings are the first
        # statement of a module, class or function
        docs = {id(scope.body[0].value) for scope in ast_py.walk(tree)
                if isinstance(getattr(scope, "body", None), list) and scope.body
                and isinstance(scope.body[0], ast_py.Expr)}
        offenders += [f"{path.relative_to(src)}:{node.lineno}" for node in ast_py.walk(tree)
                      if isinstance(node, ast_py.Constant) and isinstance(node.value, str)
                      and "#show" in node.value and id(node) not in docs]
    assert offenders == []


def test_the_file_lists_are_complete():
    assert set(DESCRIPTION_FILES) <= {p.name for p in logic_dir().glob("*.lp")}
    assert "show.lp" in DESCRIPTION_FILES and "labels.lp" in LABEL_FILES
    assert "limits.lp" in LIMIT_FILES and "state_input.lp" in DESCRIPTION_FILES


def test_vocabulary_hash_is_stable_hex():
    h = vocabulary_hash()
    assert re.fullmatch(r"[0-9a-f]{64}", h) and h == vocabulary_hash()
