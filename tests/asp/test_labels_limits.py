"""Labels (logic/labels.lp) and parameter limits (logic/limits.lp), through
real clingo on hand-made measurement facts.
"""

from __future__ import annotations

import random
from collections import defaultdict

import pytest

from qsrsim.core import asp
from qsrsim.describe.vocabulary import LABEL_FILES, LIMIT_FILES

FACES = ("top", "bottom", "front", "back", "left", "right")
OPPOSITE = dict(top="bottom", bottom="top", front="back", back="front",
                left="right", right="left")
TABLE = dict(name="table", kind="support", top=750, floor=None,
             extent=(-500, 500, -300, 300), area=600000)
BASKET = dict(name="basket", kind="container", top=300, floor=20,
              extent=(-200, 200, -150, 150), area=120000)
PARAMS = ("x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz", "wx", "wy", "wz")


def scene_text(o1, o2, faces=FACES):
    xmin, xmax, ymin, ymax = o2["extent"]
    out = [f"object1({o1}).", f"object2({o2['name']},{o2['kind']}).",
           "action(release).", "ground_height(0).",
           f"top_height({o2['name']},{o2['top']}).",
           f"surface_extent({o2['name']},{xmin},{xmax},{ymin},{ymax})."]
    if o2["floor"] is not None:
        out.append(f"floor_height({o2['name']},{o2['floor']}).")
    out += [f"has_face({o1},{f})." for f in faces]
    return "\n".join(out) + "\n"


XY = {"ntpp": lambda a2: (1600, a2, 1600, 0, 200),
      "po": lambda a2: (1600, a2, 800, 0, 0),
      "ec": lambda a2: (1600, a2, 0, 0, 0),
      "dc": lambda a2: (1600, a2, 0, 300, 300)}


def state_text(s, o1, o2, *, pos=(0, 0, 850), euler=(0, 0, 0), low=830, high=870,
               rel="ntpp", up="top", tilt=0, heading=0, lin=(0, 0, 0),
               ang=(0, 0, 0), faces=FACES, skip=()):
    """Facts of state ``s``; measurement names in ``skip`` are left out."""
    n2 = o2["name"]
    a1, a2, ov, gap, bgap = XY[rel](o2["area"])
    facts = {
        "position": f"position({s},{o1},{pos[0]},{pos[1]},{pos[2]}).",
        "euler": f"euler({s},{o1},{euler[0]},{euler[1]},{euler[2]}).",
        "lowest": f"lowest({s},{o1},{low}).",
        "highest": f"highest({s},{o1},{high}).",
        "tilt": f"tilt({s},{o1},{tilt}). tilt_heading({s},{o1},{heading}).",
        "lin_vel": f"lin_vel({s},{o1},{lin[0]},{lin[1]},{lin[2]}).",
        "ang_vel": f"ang_vel({s},{o1},{ang[0]},{ang[1]},{ang[2]}).",
        "xy": f"xy_area({s},{o1},{a1}). xy_area({s},{n2},{a2}). "
              f"xy_overlap({s},{o1},{n2},{ov}). xy_gap({s},{o1},{n2},{gap}). "
              f"xy_boundary_gap({s},{o1},{n2},{bgap}).",
    }
    angles = {f: 1571 for f in faces}
    if up in angles:
        angles[up], angles[OPPOSITE[up]] = 0, 3142
    elif up is None:
        angles = {f: 1000 for f in faces}
    facts["face_angle"] = " ".join(f"face_angle({s},{o1},{f},{a})."
                                   for f, a in angles.items())
    return f"state({s}).\n" + "\n".join(v for k, v in facts.items() if k not in skip) + "\n"


# ------------------------------------------------------------------ labels

# final-state templates and the predicates the vocabulary gives them
TEMPLATES = [
    (dict(low=750, high=790), ("on", "straight_along_z", "at_rest")),
    (dict(low=752, high=792, up="left"), ("on", "left_up", "at_rest")),
    (dict(low=0, high=40, rel="dc", pos=(700, 0, 20)),
     ("fallen_off", "straight_along_z", "at_rest")),
    (dict(low=0, high=40, rel="dc", up="front", lin=(300, 0, 0)),
     ("fallen_off", "front_up", "moving_east")),
    (dict(low=830, lin=(0, 0, -900)), ("over", "straight_along_z", "falling")),
    (dict(low=750, high=790, ang=(0, 0, 900)), ("on", "straight_along_z", "at_rest")),
    (dict(low=750, high=790, lin=(0, 50, 0)), ("on", "straight_along_z", "moving_north")),
    (dict(low=750, high=790, rel="po", up=None, tilt=500),
     ("overhanging", "tilted_east", "at_rest")),
    (dict(low=749, high=789, up="bottom", tilt=3142), ("on", "upside_down", "at_rest")),
    (dict(low=750, high=790, skip=("lowest",)), (None, "straight_along_z", "at_rest")),
    (dict(low=750, high=790, skip=("face_angle", "tilt")), ("on", None, "at_rest")),
]
GOAL = TEMPLATES[0]


def batch(n, seed, extra=""):
    rng = random.Random(seed)
    chosen = [rng.randrange(len(TEMPLATES)) for _ in range(n)]
    text = scene_text("die", TABLE) + state_text("goal", "die", TABLE, **GOAL[0]) + extra
    for i, t in enumerate(chosen):
        text += f"instance({i}).\n" + state_text(f"final({i})", "die", TABLE, **TEMPLATES[t][0])
    symbols = asp.solve(asp.encoding_paths(LABEL_FILES), text)
    labels = defaultdict(list)
    for s in asp.atoms(symbols, "label", 2):
        labels[s.arguments[0].number].append(s.arguments[1].number)
    mismatch = {(s.arguments[0].number, str(s.arguments[1]))
                for s in asp.atoms(symbols, "label_mismatch", 2)}
    return chosen, labels, mismatch, symbols


def expected_mismatch(chosen, aspects):
    index = {"p1": 0, "p3": 1, "p4": 2}
    out = set()
    for i, t in enumerate(chosen):
        for a in aspects:
            got, want = TEMPLATES[t][1][index[a]], GOAL[1][index[a]]
            if got is None or got != want:
                out.add((i, a))
    return out


def test_batch_labels_compare_p1_and_p3_with_goal():
    chosen, labels, mismatch, _ = batch(400, seed=7)
    assert set(labels) == set(range(400))
    assert all(len(v) == 1 for v in labels.values())
    assert mismatch == expected_mismatch(chosen, ("p1", "p3"))
    for i, t in enumerate(chosen):
        p1, p3, _ = TEMPLATES[t][1]
        want = int(p1 == GOAL[1][0] and p3 == GOAL[1][1])
        assert labels[i] == [want], (i, TEMPLATES[t])
    assert 0 < sum(v[0] for v in labels.values()) < 400     # both labels occur


def test_user_label_aspects_replace_the_defaults():
    chosen, labels, mismatch, _ = batch(200, seed=3, extra="user_label_aspect(p4).\n")
    assert mismatch == expected_mismatch(chosen, ("p4",))
    for i, t in enumerate(chosen):
        assert labels[i] == [int(TEMPLATES[t][1][2] == GOAL[1][2])]
    chosen, labels, mismatch, _ = batch(
        200, seed=4, extra="user_label_aspect(p1). user_label_aspect(p4).\n")
    assert mismatch == expected_mismatch(chosen, ("p1", "p4"))


def test_only_instances_are_labelled():
    text = (scene_text("die", TABLE) + state_text("goal", "die", TABLE, **GOAL[0])
            + state_text("final(9)", "die", TABLE, **GOAL[0])
            + "instance(1).\n" + state_text("final(1)", "die", TABLE, **GOAL[0]))
    symbols = asp.solve(asp.encoding_paths(LABEL_FILES), text)
    assert [str(s) for s in asp.atoms(symbols, "label", 2)] == ["label(1,1)"]


def test_missing_goal_description_labels_nothing_desired():
    text = (scene_text("die", TABLE) + "instance(1).\n"
            + state_text("final(1)", "die", TABLE, **GOAL[0]))
    symbols = asp.solve(asp.encoding_paths(LABEL_FILES), text)
    assert {str(s) for s in asp.atoms(symbols, "label", 2)} == {"label(1,0)"}


# ------------------------------------------------------------------ limits

def limits(text, consts=None, extra=""):
    symbols = asp.solve(asp.encoding_paths(LIMIT_FILES), text, consts, extra)
    lim = {}
    for s in asp.atoms(symbols, "limit", 3):
        p, lo, hi = s.arguments
        assert str(p) not in lim, "one limit per parameter"
        lim[str(p)] = (lo.number, hi.number)
    errors = {str(s.arguments[0]) for s in asp.atoms(symbols, "limit_error", 1)}
    init = {str(s.arguments[1]): str(s.arguments[2])
            for s in asp.atoms(symbols, "holds", 3) if str(s.arguments[0]) == "init"}
    return lim, errors, init, symbols


DIE_INIT = scene_text("die", TABLE) + state_text("init", "die", TABLE)


def test_die_over_table_limits():
    lim, errors, init, _ = limits(DIE_INIT)
    assert init == {"p1": "over(die,table)", "p2": "central_to(die,table)",
                    "p3": "straight_along_z(die)", "p4": "at_rest(die)",
                    "p5": "not_rotating(die)"}
    assert errors == set()
    assert set(lim) == set(PARAMS)
    assert lim["yaw"] == (-785, 785)
    assert lim["roll"] == lim["pitch"] == (-196, 196)
    assert lim["x"] == (-500, 500) and lim["y"] == (-300, 300)
    # lowest point 10..60 mm above the top; origin 20 mm above the lowest point
    assert lim["z"] == (750 + 20 + 10, 750 + 20 + 60)
    # at rest: inside the vocabulary's dead bands, so every start is at rest
    for p in ("vx", "vy", "vz"):
        assert lim[p] == (-20, 20)
    for p in ("wx", "wy", "wz"):
        assert lim[p] == (-200, 200)
    # the paper's bands alone with match_init=0
    lim0, _, _, _ = limits(DIE_INIT, consts={"match_init": 0})
    assert lim0["vx"] == (-100, 100) and lim0["wz"] == (-500, 500)


def test_moving_band_keeps_the_init_sign_beyond_the_dead_band():
    text = scene_text("die", TABLE) + state_text(
        "init", "die", TABLE, pos=(650, 400, 900), low=880, high=920, rel="dc",
        lin=(22, 0, -1000), ang=(0, 0, -210), up=None, tilt=400, heading=2000)
    lim, errors, init, _ = limits(text)
    assert errors == set() and init["p4"] == "falling_east(die)"
    assert lim["vx"] == (21, 24)             # 22 +- 10 %, cut at move_tol + 1
    assert lim["wz"] == (-231, -201)         # -210 +- 10 %, cut at -spin_tol - 1


def test_limits_are_centred_on_init_angles_and_overridable():
    text = scene_text("die", TABLE) + state_text("init", "die", TABLE, euler=(10, -20, 300))
    lim, errors, _, _ = limits(text, consts={"z_above_lo": 20, "z_above_hi": 100,
                                             "edge_margin": 40, "yaw_band": 100})
    assert errors == set()
    assert lim["yaw"] == (200, 400)
    assert lim["roll"] == (10 - 196, 10 + 196) and lim["pitch"] == (-216, 176)
    assert lim["z"] == (790, 870)
    assert lim["x"] == (-460, 460) and lim["y"] == (-260, 260)


def test_die_on_table_keeps_contact_band():
    text = scene_text("die", TABLE) + state_text("init", "die", TABLE, pos=(100, 0, 772),
                                                 low=752, high=792)
    lim, errors, init, _ = limits(text)
    assert init["p1"] == "on(die,table)" and errors == set()
    assert lim["z"] == (770, 775)


def test_thrown_ball_keeps_velocity_signs():
    text = (scene_text("ball", BASKET, faces=()) +
            state_text("init", "ball", BASKET, pos=(-800, 0, 1000), low=960, high=1040,
                       rel="dc", lin=(2000, 0, 1500), faces=()))
    lim, errors, init, _ = limits(text)
    assert init["p1"] == "above_beside(ball,basket)"
    assert init["p2"] == "west_of(ball,basket)"
    assert init["p3"] == "orientation_free(ball)"
    assert init["p4"] == "rising_east(ball)"
    assert init["p5"] == "not_rotating(ball)"
    assert errors == set()
    assert lim["vx"] == (1800, 2200) and lim["vz"] == (1350, 1650)
    assert lim["vy"] == (-20, 20)
    assert lim["x"] == (-900, -700)                 # west of the basket, near init
    assert lim["y"] == (-100, 100) and lim["z"] == (900, 1100)
    for p in ("roll", "pitch", "yaw"):
        assert lim[p] == (-3142, 3142)


def test_falling_southwest_spinning_keeps_all_signs():
    text = scene_text("die", TABLE) + state_text(
        "init", "die", TABLE, pos=(650, 400, 900), low=880, high=920, rel="dc",
        lin=(-500, -300, -1000), ang=(0, 0, -2000), up=None, tilt=400, heading=2000)
    lim, errors, init, _ = limits(text)
    assert init["p4"] == "falling_southwest(die)"
    assert init["p5"] == "rotating_neg_z(die)"
    assert init["p3"] == "tilted_north(die)" and init["p2"] == "northeast_of(die,table)"
    assert errors == set()
    assert lim["vx"] == (-550, -450) and lim["vy"] == (-330, -270)
    assert lim["vz"] == (-1100, -900) and lim["wz"] == (-2200, -1800)
    assert lim["wx"] == (-200, 200)
    for p in ("roll", "pitch", "yaw"):
        assert lim[p] == (-196, 196)
    # northeast tile: from the extent's corner (or pos_band) up to init + pos_band
    assert lim["x"] == (550, 750) and lim["y"] == (300, 500)


def test_every_bound_names_an_init_predicate():
    _, _, init, symbols = limits(DIE_INIT, extra="#show bound/4.")
    whys = {str(s.arguments[3]) for s in asp.atoms(symbols, "bound", 4)}
    assert whys == set(init.values())


def test_empty_intersection_is_a_limit_error():
    lim, errors, _, _ = limits(DIE_INIT, consts={"edge_margin": 400})
    assert errors == {"y"}                          # 300-400 < -300+400
    assert "y" not in lim and lim["x"] == (-100, 100)


def test_unbounded_parameters_are_limit_errors():
    text = scene_text("die", TABLE) + state_text("init", "die", TABLE,
                                                 skip=("lin_vel", "euler"))
    lim, errors, _, _ = limits(text)
    assert errors == {"vx", "vy", "vz", "roll", "pitch", "yaw"}
    assert set(lim) == {"x", "y", "z", "wx", "wy", "wz"}
    lim, errors, _, _ = limits(scene_text("die", TABLE))       # no init at all
    assert lim == {} and errors == set(PARAMS)


@pytest.mark.parametrize("kind", ["goal", "final(1)"])
def test_limits_use_only_the_init_state(kind):
    text = DIE_INIT + state_text(kind, "die", TABLE, pos=(300, 0, 20), low=0, high=40,
                                 rel="dc", lin=(900, 0, 0))
    assert limits(text)[0] == limits(DIE_INIT)[0]
