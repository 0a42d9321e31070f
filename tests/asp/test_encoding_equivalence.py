"""The encodings of logic/ decide exactly what the reference encodings
(tests/data/old_logic, the rules before they were restructured for
grounding speed) decide, on random states near every threshold, with the
default and with odd constants, in the full and in the compact input
form; and label_batch reports what a sorted listing of the reference
model gives.
"""

from __future__ import annotations

import random
import re
from pathlib import Path
from types import SimpleNamespace

import pytest
from helpers import DATA

from qsrsim.core import asp
from qsrsim.core.paths import logic_file
from qsrsim.describe import schema
from qsrsim.describe.vocabulary import LABEL_FILES, LIMIT_FILES
from qsrsim.sample import batch_labels as label

OLD = DATA / "old_logic"
FACES = ("top", "bottom", "front", "back", "left", "right")
ALL_FILES = list(dict.fromkeys(LABEL_FILES + LIMIT_FILES))


def reference(files):
    """The reference files of ``files`` (the reference predates state_input.lp,
    which its aspect files did without)."""
    return [OLD / f for f in files if (OLD / f).is_file()]

# everything the reference encodings derive that a user can look at
SHOW = ("#show rcc8/4. #show footprint/4. #show bound/4. #show lin_sign/5. "
        "#show ang_sign/5. #show vband/4. #show tile/5.")
CONSTS = [
    {},
    {"touch_tol": 0, "area_tol": 0, "contact_tol": 0, "move_tol": 0, "spin_tol": 0,
     "upright_tol": 0, "side_tol": 0},
    {"contact_tol": 40, "upright_tol": 1600, "side_tol": 900, "move_tol": 500,
     "spin_tol": 1000, "touch_tol": 50, "area_tol": 5000},
    # negative tolerances: bands overlap, several predicates per aspect
    {"contact_tol": -3, "move_tol": -5, "spin_tol": -7, "side_tol": -2,
     "touch_tol": -1, "area_tol": -10},
]


def near(rng, values, spread=(-7, -6, -5, -4, -1, 0, 1, 4, 5, 6, 7)):
    if rng.random() < 0.7:
        return rng.choice(values) + rng.choice(spread)
    return rng.randint(-4000, 4000)


def random_world(rng, kind, faces):
    top = rng.choice([750, 300, 0, -20])
    floor = rng.choice([None, 20, top, top + 5, top - 3]) if kind == "container" else None
    ground = rng.choice([None, 0, 0, 10, top])
    xmin, ymin = rng.choice([-500, -200, 0]), rng.choice([-300, -150, 0])
    xmax, ymax = xmin + rng.choice([0, 1, 400, 1000, -1, -3]), ymin + rng.choice([0, 2, 300, -2])
    # marker distances from their centroid: none given, round, free-form
    radius = rng.choice([None, 0, 20, 21, 300])
    return dict(kind=kind, top=top, floor=floor, ground=ground,
                extent=(xmin, xmax, ymin, ymax), area=rng.choice([0, 20, 1000, 600000]),
                faces=faces, radius=radius)


def scene_text(w, o1="obj", o2="sup"):
    xmin, xmax, ymin, ymax = w["extent"]
    out = [f"object1({o1}).", f"object2({o2},{w['kind']}).", "action(release).",
           f"top_height({o2},{w['top']}).",
           f"surface_extent({o2},{xmin},{xmax},{ymin},{ymax}).",
           f"half_size({o1},20,20,20).", f"surface_area({o2},{w['area']})."]
    if w["ground"] is not None:
        out.append(f"ground_height({w['ground']}).")
    if w["floor"] is not None:
        out.append(f"floor_height({o2},{w['floor']}).")
    out += [f"has_face({o1},{f})." for f in w["faces"]]
    if w.get("radius") is not None:
        out.append(f"radius_spread({o1},{w['radius']}).")
    return "\n".join(out) + "\n"


def random_measurement(rng, w, tols):
    """A measurement dict like qsrsim.world.measure.measure's, near the thresholds."""
    heights = [w["top"], w["ground"] or 0] + ([] if w["floor"] is None else [w["floor"]])
    xmin, xmax, ymin, ymax = w["extent"]
    a2 = w["area"]
    low = near(rng, heights)
    high = rng.choice([low, low + 1, low + 40, near(rng, heights)])
    at = tols.get("area_tol", 20)
    ov = rng.choice([0, 20, 21, a2, max(a2 - 20, 0), max(a2 - 21, 0), 1600,
                     rng.randint(0, 10 ** 6)])
    a1 = rng.choice([0, 20, 1000, a2, a2 + 20, a2 + 21, ov, ov + at, ov + at + 1,
                     rng.randint(0, 10 ** 6)])
    gap = rng.choice([0, 1, 2, 3, rng.randint(0, 5000)])
    bgap = rng.choice([0, 1, 2, 3, rng.randint(0, 5000)])
    angles = [0, 261, 262, 263, 279, 280, 281, 784, 785, 786, 1571, 3142, 1000,
              rng.randint(0, 3142)]
    edges = [-1, 0, 1, 19, 20, 21, 199, 200, 201, -20, -21, -200, -201, 500, -500]

    def comp():
        return rng.choice(edges) if rng.random() < 0.8 else rng.randint(-4000, 4000)

    lin = [comp(), comp(), comp()]
    ang = [comp(), comp(), comp()]
    return {
        "position": [near(rng, [xmin, xmax]), near(rng, [ymin, ymax]), rng.randint(0, 900)],
        "euler": [rng.randint(-3141, 3142) for _ in range(3)],
        "lowest": low, "highest": high,
        "tilt": rng.choice([0, 262, 1308, 1309, 1571, 1833, 1834, 3142,
                            rng.randint(0, 3142)]),
        "tilt_heading": rng.choice([0, 785, 786, 2356, 2357, -785, -786, -2356, -2357,
                                    3142, -3141, rng.randint(-3141, 3142)]),
        "face_angle": {f: rng.choice(angles) for f in FACES},  # every local axis
        "lin_vel": lin, "speed": sum(map(abs, lin)),
        "ang_vel": ang, "ang_speed": sum(map(abs, ang)),
        "xy": (a1, a2, ov, gap, bgap),
    }


MODEL = SimpleNamespace(object1="obj", object2="sup")
MEASUREMENTS = ("position", "lowest", "highest", "tilt", "lin_vel", "ang_vel", "xy",
                "face_angle", "euler")


def full_facts(term, m, skip=()):
    text = schema.measurement_facts(term, MODEL, m, compact=False)
    lines = text.splitlines()
    drop = {"xy": ("xy_",), "tilt": ("tilt(", "tilt_heading("),
            "face_angle": ("face_angle(",)}
    out = [line for line in lines
           if not any(line.startswith(p) for s in skip for p in drop.get(s, (s + "(",)))]
    return "\n".join(out) + "\n"


def worlds(seed, n_worlds, kinds=("support", "container")):
    rng = random.Random(seed)
    for k in range(n_worlds):
        kind = rng.choice(kinds)
        faces = rng.choice([FACES, FACES, (), ("top", "front"), ("bottom",)])
        yield rng, random_world(rng, kind, faces), CONSTS[k % len(CONSTS)]


def shown(files, facts, consts, extra=SHOW):
    return {str(s) for s in asp.solve(files, facts, consts, extra)}


@pytest.mark.parametrize("seed", range(6))
def test_full_form_decides_as_the_reference(seed):
    """Full-form states (some measurements missing) with init, goal, instances."""
    for rng, w, consts in worlds(seed, 8):
        text = scene_text(w)
        terms = ["init", "goal"] + [f"final({i})" for i in range(25)] + ["initial(3)"]
        for t in terms:
            skip = rng.sample(MEASUREMENTS, rng.choice([0, 0, 0, 1, 2]))
            text += full_facts(t, random_measurement(rng, w, consts), skip)
        text += "instance(0..24).\n"
        if rng.random() < 0.3:
            text += "user_label_aspect(p4). user_label_aspect(p2).\n"
        old = shown(reference(ALL_FILES), text, consts)
        new = shown(asp.encoding_paths(ALL_FILES), text, consts)
        assert old == new, (w, consts, sorted(old ^ new)[:8])


@pytest.mark.parametrize("seed", range(6))
def test_compact_form_decides_as_the_full_form(seed):
    """measured/23 of final(I) gives the same holds/3 and labels as the full form."""
    keep = ("holds", "label", "label_mismatch")
    for rng, w, consts in worlds(100 + seed, 8):
        base = scene_text(w) + full_facts("goal", random_measurement(rng, w, consts))
        full = compact = base
        for i in range(40):
            m = random_measurement(rng, w, consts)
            full += full_facts(f"final({i})", m)
            compact += schema.measurement_facts(f"final({i})", MODEL, m)
        full += "instance(0..39).\n"
        compact += "instance(0..39).\n"
        old = {s for s in shown(reference(LABEL_FILES), full, consts, "")
               if s.startswith(keep)}
        new = {s for s in shown(asp.encoding_paths(LABEL_FILES), compact, consts, "")
               if s.startswith(keep)}
        assert old == new, (w, consts, sorted(old ^ new)[:8])


@pytest.mark.parametrize("seed", range(4))
def test_compact_start_decides_as_the_full_form(seed):
    """measured/23 of initial(I) gives the same holds/3 and start_match/2 as
    the full form (issue 16); the reference predates start.lp, so both forms
    go through the package's encodings."""
    keep = ("holds", "label", "label_mismatch", "start_match")
    matched = 0
    for rng, w, consts in worlds(300 + seed, 6):
        m_init = random_measurement(rng, w, consts)
        base = (scene_text(w) + full_facts("init", m_init)
                + full_facts("goal", random_measurement(rng, w, consts)))
        full = compact = base
        for i in range(40):
            m, m0 = random_measurement(rng, w, consts), random_measurement(rng, w, consts)
            if rng.random() < 0.3:          # S_init's own measurements: a matching start
                m0 = m_init
            full += full_facts(f"final({i})", m) + full_facts(f"initial({i})", m0)
            compact += (schema.measurement_facts(f"final({i})", MODEL, m)
                        + schema.measurement_facts(f"initial({i})", MODEL, m0))
        assert "state(initial(" not in compact and "measured(initial(" in compact
        full += "instance(0..39).\n"
        compact += "instance(0..39).\n"
        files = asp.encoding_paths(LABEL_FILES)
        old = {s for s in shown(files, full, consts, "") if s.startswith(keep)}
        new = {s for s in shown(files, compact, consts, "") if s.startswith(keep)}
        assert sum(s.startswith("start_match") for s in old) == 40
        assert old == new, (w, consts, sorted(old ^ new)[:8])
        matched += sum(s.startswith("start_match") and s.endswith(",1)") for s in new)
    assert matched > 0


# start.lp before issue 16's third pass (a start_described/2 atom per
# instance and aspect), renamed: the reference of the start match
OLD_START = """
ref_described(I,A) :- instance(I), holds(initial(I),A,_).
ref_differs(I,A) :- instance(I), holds(initial(I),A,P), not holds(init,A,P).
ref_differs(I,A) :- instance(I), state_given(initial(I)), holds(init,A,_),
    not ref_described(I,A).
ref_match(I,0) :- ref_differs(I,_).
ref_match(I,1) :- instance(I), state_given(initial(I)), not ref_differs(I,_).
#show ref_match/2.
"""


@pytest.mark.parametrize("seed", range(4))
def test_batch_from_symbols_as_from_text(seed):
    """label_batch of the workers' compact measurements (clingo's backend)
    gives what the same states as measured/23 text give, and its start
    match is the one of start.lp before the third pass, also where S_init
    holds several predicates of an aspect (negative tolerances)."""
    for rng, w, consts in worlds(400 + seed, 6):
        m_init = random_measurement(rng, w, consts)
        base = (scene_text(w) + full_facts("init", m_init)
                + full_facts("goal", random_measurement(rng, w, consts)))
        as_text, as_values = [], []
        for i in range(40):
            if rng.random() < 0.1:
                for out in (as_text, as_values):
                    out.append(label.Simulated(i, "fell_through", 10, False))
                continue
            m, m0 = random_measurement(rng, w, consts), random_measurement(rng, w, consts)
            if rng.random() < 0.3:
                m0 = m_init
            fin, ini = schema.term_final(i), schema.term_initial(i)
            as_text.append(label.Simulated(
                i, "", 100, True, schema.measured_fact(fin, m) + schema.measured_fact(ini, m0)))
            as_values.append(label.Simulated(
                i, "", 100, True, compact=(schema.measured_values(fin, m),
                                           schema.measured_values(ini, m0))))
        scene = SimpleNamespace(label_aspects=("p1", "p3"), consts=consts, logic=())
        got = label.label_batch(scene, base, as_values)
        assert got == label.label_batch(scene, base, as_text), (w, consts)
        ref = asp.solve(asp.encoding_paths(LABEL_FILES), base + label.label_facts(scene, as_text),
                        consts, OLD_START)
        want = {s.arguments[0].number: bool(s.arguments[1].number)
                for s in asp.atoms(ref, "ref_match", 2)}
        assert {i: row["start_match"] for i, row in got.items()} == want, (w, consts)


def test_start_match_hand_worked_with_several_init_predicates():
    """S_init holding two predicates of p1 (odd constants can do that): a
    start holding one of them in p1, S_init's in p2, matches, as before."""
    text = """instance(1..5). state(init). state(initial(1..5)).
    holds(init,p1,a). holds(init,p1,b). holds(init,p2,c).
    holds(initial(1),p1,a). holds(initial(1),p2,c).
    holds(initial(2),p1,d). holds(initial(2),p2,c).
    holds(initial(3),p2,c).
    holds(initial(4),p1,a). holds(initial(4),p1,b). holds(initial(4),p2,c).
    holds(initial(5),p1,b). holds(initial(5),p2,a).
    #show start_match/2."""
    files = [logic_file("state_input.lp"), logic_file("start.lp")]
    got = {str(x) for x in asp.solve(files, text, extra_text=OLD_START)}
    assert {x for x in got if x.startswith("start_match")} == {
        "start_match(1,1)", "start_match(2,0)", "start_match(3,0)", "start_match(4,1)",
        "start_match(5,0)"}
    assert {x.replace("ref_", "start_") for x in got if x.startswith("ref_match")} == \
        {x for x in got if x.startswith("start_match")}


def reference_label_batch(base, results, consts, aspects):
    """label_batch as it was: reference encodings, full facts, sorted model."""
    text = base + "".join(f"instance({i}).\n" + full_facts(f"final({i})", m)
                          for i, reason, _, _, m in results if not reason)
    if tuple(aspects) != ("p1", "p3"):
        text += "".join(f"user_label_aspect({a}).\n" for a in aspects)
    symbols = asp.solve(reference(LABEL_FILES), text, consts)
    out: dict[int, dict] = {}
    for s in asp.atoms(symbols, "label", 2):
        out.setdefault(s.arguments[0].number, {})["label"] = s.arguments[1].number
    for s in asp.atoms(symbols, "holds", 3):
        term = s.arguments[0]
        if term.name == "final":
            out.setdefault(term.arguments[0].number, {})[str(s.arguments[1])] = str(s.arguments[2])
    return out


@pytest.mark.parametrize("seed", range(4))
def test_label_batch_reports_what_the_reference_model_says(seed):
    # a kind of object2 without bands of its own leaves P1 undescribed
    # below the top; a final state without instance/1 is described only
    for rng, w, consts in worlds(200 + seed, 8, ("support", "container", "shelf")):
        aspects = rng.choice([("p1", "p3"), ("p1", "p3"), ("p4",), ("p2", "p5")])
        scene = SimpleNamespace(label_aspects=aspects, consts=consts, logic=())
        base = (scene_text(w) + full_facts("goal", random_measurement(rng, w, consts))
                + full_facts("final(999)", random_measurement(rng, w, consts)))
        results, measured = [], []
        for i in range(60):
            if rng.random() < 0.1:
                results.append(label.Simulated(i, "fell_through", 10, False, None))
                measured.append((i, "fell_through", 10, False, None))
                continue
            m = random_measurement(rng, w, consts)
            results.append(label.Simulated(
                i, "", 100, True, schema.measurement_facts(schema.term_final(i), MODEL, m)))
            measured.append((i, "", 100, True, m))
        got = label.label_batch(scene, base, results)
        want = reference_label_batch(base, measured, consts, aspects)
        assert got == want, (w, consts)


# ---------------------------------------------------------------- allowed

NEW_ALLOWED_ATOMS = {"condition_holds", "candidate_condition", "refusing_bin",
                     "refused_outside_limits", "refused_in_box", "refused_box_bound",
                     "no_safe_model", "unknown_mode"}
"""Atoms of allowed.lp added with the safe mode (issue 12)."""


def test_allowed_decides_as_the_reference():
    """allowed.lp (bins joined by range) == the reference (atoms per bin
    edge), on random, edge, omitted, conflicting and unknown values."""
    import numpy as np
    from helpers import KEY, LIM, synthetic

    from qsrsim import PARAMETERS
    from qsrsim.core.params import UNIT_SCALE
    from qsrsim.learn.nbins import NBinsClassifier
    from qsrsim.learn.result_files import write_fitted_model

    X, y = synthetic(n=600, seed=5)
    model = NBinsClassifier(limits=LIM * UNIT_SCALE).fit(X * UNIT_SCALE, y)
    result = write_fitted_model(model, PARAMETERS, "release", "die", "table",
                           Path(__import__("tempfile").mkdtemp()) / "nbins.lp")
    rng = random.Random(9)
    lo, hi = LIM[:, 0] * 1000, LIM[:, 1] * 1000
    lines = []
    for k in range(300):
        for f, p in enumerate(PARAMETERS):
            r = rng.random()
            if r < 0.05:
                continue                                  # omitted: counts as 0
            edges = result.edges[f]
            v = rng.choice([int(rng.uniform(lo[f] - 50, hi[f] + 50)),
                            int(np.ceil(rng.choice(edges))) + rng.choice([-1, 0, 1]),
                            int(result.int_sval()[f]) + rng.choice([-2, -1, 0, 1, 2])])
            lines.append(f"candidate_state({k},{KEY},{p},{v}).")
            if r > 0.97:                                  # a second value
                lines.append(f"candidate_state({k},{KEY},{p},{v + rng.choice([-300, 7])}).")
        if rng.random() < 0.03:
            lines.append(f"candidate_state({k},{KEY},speed,3).")
    sval = result.int_sval()
    lines += [f"release_state({KEY},{p},{int(sval[f])})." for f, p in enumerate(PARAMETERS)]
    facts = result.to_asp() + "\n".join(lines)
    for consts in ({}, {"sval_tol_mm": 3, "sval_tol_mrad": 0}):
        old = {str(s) for s in asp.solve([OLD / "allowed.lp"], facts, consts)}
        # the paper's mode, with the condition names (cond1..cond3) as the
        # reference's numbers; atoms the reference did not have are left out
        shown = asp.solve(asp.encoding_paths(["allowed.lp"]), facts,
                          {**consts, "allowed_mode": "paper"})
        new = {re.sub(r"\bcond([123])\b", r"\1", str(s)) for s in shown
               if s.name not in NEW_ALLOWED_ATOMS}
        assert old == new, sorted(old ^ new)[:8]
        assert any(s.startswith("conflicting_value(") for s in new)
