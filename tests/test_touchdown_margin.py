"""The touchdown margin of the safe default: how far inside object2's outline
a release comes down (``td_margin``, logic/touchdown.lp).

A hand-made world: a die let go just above a round table (a 24-gon of
radius 300 mm at 750 mm) lands right when it comes down at least 25 mm
inside the rim.  Boxes over x, y (or the touchdown point) follow the round
edge by steps; one bound on the margin follows it exactly.  Checks: the
half-planes and margins by hand, ASP == Python for the margin integers
(hypothesis), the margin model against the one without, plain clingo ==
``predict`` on > 1000 states in both modes, repairs that are allowed and
land inside, the 32-bit guard, and the half-planes a real scene gives.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qsrsim import PARAMETERS
from qsrsim.allow.query import query
from qsrsim.core.asp import atoms, solve
from qsrsim.core.paths import logic_file
from qsrsim.learn.results import UNIT_SCALE
from qsrsim.learn.safe import (SafeBoxes, fit_safe_boxes, int_limits, margin_fits,
                               outline_centre, outline_edges, select_safe_boxes, touchdown,
                               touchdown_fits, touchdown_margin)

from test_safe_allowed import assert_plain_clingo_agrees, uniform_mm
from test_touchdown import edge_states, fit_and_write

KEY = "release,die,table"
TOP, G, RADIUS, NEED = 750, 9810, 300.0, 25
ANGLES = 2 * np.pi * np.arange(24) / 24
RIM = np.column_stack([RADIUS * np.cos(ANGLES), RADIUS * np.sin(ANGLES)])
EDGES = outline_edges(RIM)
LIMITS = {
    "x": (-0.32, 0.32), "y": (-0.32, 0.32), "z": (0.77, 0.80),
    "roll": (-0.1, 0.1), "pitch": (-0.1, 0.1), "yaw": (-math.pi, math.pi),
    "vx": (-0.3, 0.3), "vy": (-0.3, 0.3), "vz": (-0.05, 0.05),
    "wx": (-0.2, 0.2), "wy": (-0.2, 0.2), "wz": (-0.2, 0.2),
}
LIM = np.array([LIMITS[p] for p in PARAMETERS])
LIM_INT = int_limits(LIM * UNIT_SCALE)


def dropped(n, seed):
    X = uniform_mm(LIM, n, seed)
    m = touchdown_margin(touchdown(X, TOP, G), EDGES)
    return X, (m >= NEED).astype(int)


def test_half_planes_and_margins_by_hand():
    # the table top of the die scene: 1.0 x 0.6 m, counter-clockwise
    e = outline_edges([[-500, -300], [500, -300], [500, 300], [-500, 300]])
    assert e.tolist() == [[0, 1000, -300000], [-1000, 0, -500000],
                          [0, -1000, -300000], [1000, 0, -500000]]
    # the centre is 300 mm from the long edges; 10 mm inside the east edge;
    # 10 mm beyond the south edge; a point 1 mm inside a corner
    got = touchdown_margin([[0, 0], [490, 0], [0, -310], [499, 299]], e)
    assert got.tolist() == [300, 10, -10, 1]
    # a slanted edge: from (0, 0) to (300, 400) (length 500), inward normal
    # (-0.8, 0.6); the point (0, 100) lies 60 mm inside it
    tri = outline_edges([[0, 0], [300, 400], [-300, 400]])
    assert tri[0].tolist() == [-800, 600, 0]
    assert touchdown_margin([[0, 100]], tri[:1]).tolist() == [60]
    # over the box of touchdown points: least at a corner, and bounded above
    assert margin_fits([[-600, 600], [-400, 400]], e) == [-100, 700]
    # centres where the edges' lines meet: the table's middle; a triangle's
    # (100,100), (300,100), (300,200) at the mean of its corners; a half
    # disc of radius 500 at 4 r / (3 pi) = 212 mm from its flat side
    assert outline_centre(e) == [0, 0]
    assert outline_centre(outline_edges([[100, 100], [300, 100], [300, 200]])) == [233, 133]
    arc = np.linspace(0, np.pi, 26)
    assert outline_centre(outline_edges(500 * np.column_stack([np.cos(arc), np.sin(arc)]))) \
        == [0, 212]


@settings(max_examples=25, deadline=None)
@given(states=st.lists(st.tuples(*[st.integers(int(lo), int(hi)) for lo, hi in LIM_INT]),
                       min_size=5, max_size=25),
       turn=st.floats(0, 2 * math.pi), scale=st.floats(0.2, 3.0))
def test_asp_margin_equals_python(states, turn, scale):
    X = np.array(states, dtype=np.int64)
    c, s = math.cos(turn), math.sin(turn)
    edges = outline_edges(scale * RIM @ np.array([[c, s], [-s, c]]))
    got = asp_feature_values(X, [f"safe_outline_edge({KEY},{k},{a},{b},{cc})."
                                 for k, (a, b, cc) in enumerate(edges, start=1)], "td_margin")
    want = touchdown_margin(touchdown(X, TOP, G), edges)
    assert got == dict(enumerate(want.tolist()))


def asp_feature_values(X, facts, feature) -> dict:
    """``feature_value`` of ``feature`` for each integer state of ``X`` (k -> V)
    as allowed.lp derives it, given the touchdown model of this file plus
    ``facts`` (its outline or clutter edges)."""
    facts = [f"safe_touchdown({KEY},{TOP},{G}).", f"nbins_model({KEY})."] + list(facts)
    facts += [f"nbins({KEY},{p},1). safe_limit({KEY},{p},{lo},{hi})."
              for p, (lo, hi) in zip(PARAMETERS, LIM_INT)]
    facts += [f"candidate_state({k},{KEY},{p},{v})."
              for k, row in enumerate(X) for p, v in zip(PARAMETERS, row)]
    shown = solve([logic_file("allowed.lp")], "\n".join(facts),
                  extra_text=f"#show m(K,V) : feature_value(K,_,_,_,{feature},V).")
    return {a.arguments[0].number: a.arguments[1].number for a in atoms(shown, "m", 2)}


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    return fit_and_write(dropped, LIM, (TOP, G, EDGES.tolist()), (TOP, G), ("die", "table"),
                         tmp_path_factory.mktemp("margin") / "nbins.lp")


def test_margin_boxes_cover_more_of_the_round_table(results):
    result, lp, point_only = results
    sb = result.safe_model()
    assert sb.derived == ["td_x", "td_y", "td_margin"] and len(sb.boxes[0]) == 15
    assert sb.touchdown["edges"] == EDGES.tolist() and sb.touchdown["centre"] == [0, 0]
    ranges = touchdown_fits(LIM_INT, TOP, G)
    assert sb.touchdown["limits"] == ranges + [margin_fits(ranges, EDGES)]
    assert "safe_outline_edge(release,die,table,24," in lp.read_text()
    X, y = dropped(4000, 3)
    a = sb.predict(X).astype(bool)
    b = point_only.predict(X).astype(bool)
    assert (y[a] == 1).mean() >= 0.99
    assert not b.any() or (y[b] == 1).mean() >= 0.99   # boxes of steps: maybe none safe
    assert (a & (y == 1)).sum() >= 0.9 * (y == 1).sum()
    assert (a & (y == 1)).sum() > (b & (y == 1)).sum() + 0.05 * (y == 1).sum()


def margin_edge_states(sb, rng, n):
    """The states of test_touchdown.edge_states in these limits (a third on
    a parameter's box edge), and a third of all moved onto a box's margin
    bound."""
    out = edge_states(sb, rng, n, LIM_INT, edge_share=1 / 3)
    B = np.asarray(sb.boxes)
    for row in out:
        if rng.random() < 1 / 3:                      # on a margin bound of a box
            want = B[rng.integers(len(B)), 14, rng.integers(2)] + rng.integers(-1, 2)
            row[[6, 7, 8]] = 0                        # no drift: td = (x, y)
            row[2] = LIM_INT[2, 0]
            ang = rng.uniform(0, 2 * np.pi)
            for _ in range(40):                       # walk in until the margin is right
                m = touchdown_margin(touchdown(row[None], TOP, G), EDGES)[0]
                if m == want:
                    break
                step = m - want
                row[0] += int(round(step * math.cos(ang))) or 1
                row[1] += int(round(step * math.sin(ang)))
    return out


@pytest.mark.parametrize("mode", ["safe", "paper"])
def test_plain_clingo_agrees_with_python(results, tmp_path, mode):
    result, lp, _ = results
    X = margin_edge_states(result.safe_model(), np.random.default_rng(5), 1100)
    assert_plain_clingo_agrees(result, lp, X, KEY, mode, tmp_path)


def test_repairs_come_down_far_enough_inside(results):
    result, _, _ = results
    X, y = dropped(600, 9)
    sb = result.safe_model()
    near_rim = X[(result.predict_safe(X) == 0)
                 & (touchdown_margin(sb.features(X)[:, 12:14], EDGES) < NEED)][:10]
    assert len(near_rim) == 10
    for row in near_rim:
        ans = query(result, dict(zip(PARAMETERS, map(int, row))), repair=True)
        assert not ans["allowed"] and not ans["no_repair"]
        assert {"x", "y"} & {m["parameter"] for m in ans["repair"]}   # it moves inwards
        fixed = np.array([[int(round(ans["repair_state"][p] * UNIT_SCALE)) for p in PARAMETERS]])
        assert result.predict_safe(fixed)[0] == 1
        assert query(result, dict(zip(PARAMETERS, map(int, fixed[0]))))["allowed"]
        assert touchdown_margin(touchdown(fixed, TOP, G), EDGES)[0] >= NEED


def test_explanation_names_the_margin(results):
    result, _, _ = results
    ans = query(result, {"x": 290, "z": 780})       # 10 mm inside the rim
    assert not ans["allowed"]
    assert ans["touchdown"]["td_margin"] == pytest.approx(
        touchdown_margin([[290, 0]], EDGES)[0] / UNIT_SCALE)
    assert "td_margin" in ans["why_not"]["unsafe_box"]["bounds"]


def test_margin_dropped_when_it_could_overflow_and_record_round_trip(results):
    huge = (EDGES * [1, 1, 10 ** 4]).tolist()         # an outline kilometres away
    X, y = dropped(600, 4)
    sb = fit_safe_boxes(X, y, LIM_INT, X, y, touchdown_at=(TOP, G, huge))
    assert sb.touchdown is not None and "edges" not in sb.touchdown
    assert sb.n_features == 14
    result, _, _ = results
    back = SafeBoxes.from_dict(result.safe_model().to_dict(), 12)
    assert back.touchdown == result.safe_model().touchdown
    bad = result.safe_model().to_dict()
    bad["touchdown"] = dict(bad["touchdown"], limits=bad["touchdown"]["limits"][:2])
    with pytest.raises(ValueError, match="safe.touchdown"):
        SafeBoxes.from_dict(bad, 12)


def test_selection_tries_margin_point_and_plain_trees():
    X, y = dropped(2000, 1)
    Xc, yc = dropped(2000, 2)
    sb = select_safe_boxes(X, y, LIM_INT, Xc, yc, touchdown_at=(TOP, G, EDGES.tolist()),
                           leaf_sizes=(25, 50))
    tried = [(c["margin"], c["touchdown"]) for c in sb.calibration["candidates"]]
    assert tried == [(True, True)] * 2 + [(False, True)] * 2 + [(False, False)] * 2
    assert sb.touchdown.get("edges")                  # the margin trees win here


def test_a_scene_gives_its_outline_to_the_dataset(tmp_path):
    from conftest import ROOT

    from qsrsim.describe.example import describe
    from qsrsim.sample.dataset_run import run_meta
    from qsrsim.sample.limits import compute_limits
    from qsrsim.world.scene import load_scene
    scene = load_scene(ROOT / "scenes" / "die_halfround.toml")
    limits = compute_limits(describe(scene))
    edges = np.asarray(run_meta(scene, 10, 0, limits)["touchdown"]["edges"])
    # the half disc of radius 0.5 m: every point of it is inside every edge,
    # its centre of the flat side lies on an edge, and a point beyond the
    # arc is outside
    r = np.linspace(0, 480, 7)
    a = np.linspace(0.05, np.pi - 0.05, 9)
    inside = np.array([[ri * np.cos(ai), ri * np.sin(ai)] for ri in r for ai in a])
    assert (touchdown_margin(np.rint(inside), edges) >= 0).all()
    assert abs(int(touchdown_margin([[0, 0]], edges)[0])) <= 1
    assert touchdown_margin([[0, 520]], edges)[0] < -10
    assert len(edges) >= 8                            # the arc is followed, not cut
