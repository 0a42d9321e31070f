"""The clearance from the clutter of the safe default: how far outside the
nearest clutter footprint a release comes down (``td_clear``,
logic/touchdown.lp).

The round table of test_touchdown_margin with two flat solids on it (a
square and a slanted rectangle): a die let go just above it lands right
when it comes down at least 25 mm inside the rim and at least 30 mm from
both solids.  Checks: the clearance by hand, ASP == Python for its integers
(hypothesis), the range over the touchdown box, plain clingo ==
``predict_safe`` on > 1000 states, a record with clutter that round-trips
(and an old one without it that reads back unchanged), repairs that never
land in a region bounding the clearance, the feature sets a family is
grown on, and the footprints a real scene gives.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qsrsim import PARAMETERS
from qsrsim.allow.query import query
from qsrsim.learn.safe import (SafeBoxes, clearance_fits, feature_variants, fit_safe_boxes,
                               outline_edges, touchdown, touchdown_clearance,
                               touchdown_fits, touchdown_margin)

from test_safe_allowed import assert_plain_clingo_agrees
from test_touchdown import edge_states, fit_and_write
from test_touchdown_margin import (EDGES, G, KEY, LIM, LIM_INT, NEED, TOP,
                                   asp_feature_values, uniform_mm)

SQUARE = [[-150, -150], [-50, -150], [-50, -50], [-150, -50]]      # 100 x 100 mm
TURN = np.array([[math.cos(0.5), math.sin(0.5)], [-math.sin(0.5), math.cos(0.5)]])
SLANTED = (np.array([[-60, -30], [60, -30], [60, 30], [-60, 30]]) @ TURN) + [120, 100]
CLUTTER = [outline_edges(SQUARE).tolist(), outline_edges(SLANTED).tolist()]
CLEAR = 30


def dropped(n, seed):
    X = uniform_mm(LIM, n, seed)
    td = touchdown(X, TOP, G)
    ok = (touchdown_margin(td, EDGES) >= NEED) & (touchdown_clearance(td, CLUTTER) >= CLEAR)
    return X, ok.astype(int)


def test_clearance_by_hand():
    box = outline_edges([[-50, -50], [50, -50], [50, 50], [-50, 50]])   # at the origin
    # 30 mm east of the east edge; the centre; 30 mm east and 40 mm north of
    # the north-east corner (the farther edge line: 40); on the west edge
    got = touchdown_clearance([[80, 0], [0, 0], [80, 90], [-50, 10]], [box])
    assert got.tolist() == [30, -50, 40, 0]
    # the sign is the margin's, turned: positive outside, negative inside
    assert (got == -touchdown_margin([[80, 0], [0, 0], [80, 90], [-50, 10]], box)).all()
    # two bodies: the nearer decides
    far = outline_edges([[500, -50], [600, -50], [600, 50], [500, 50]])
    assert touchdown_clearance([[80, 0], [420, 0]], [box, far]).tolist() == [30, 80]
    # the range over the touchdown box, from its corners: the least term of
    # any body, edge and corner (the box's west edge at the corner (100, 100):
    # -150; the far body's east edge at x = -100: -700); the least over the
    # bodies of the largest (50 at the box's corners; 600 for the far body)
    assert clearance_fits([[-100, 100], [-100, 100]], [box]) == [-150, 50]
    assert clearance_fits([[-100, 100], [-100, 100]], [box, far]) == [-700, 50]
    assert clearance_fits([[-100, 100], [0, 0]], [far]) == [-700, 600]
    assert clearance_fits([[0, 1], [0, 1]], []) is None
    assert clearance_fits([[0, 1], [0, 1]], [(box * [1, 1, 10 ** 6]).tolist()]) is None


@settings(max_examples=25, deadline=None)
@given(states=st.lists(st.tuples(*[st.integers(int(lo), int(hi)) for lo, hi in LIM_INT]),
                       min_size=5, max_size=25),
       turn=st.floats(0, 2 * math.pi), shift=st.integers(-200, 200),
       bodies=st.integers(1, 3))
def test_asp_clearance_equals_python(states, turn, shift, bodies):
    X = np.array(states, dtype=np.int64)
    c, s = math.cos(turn), math.sin(turn)
    rot = np.array([[c, s], [-s, c]])
    clutter = [outline_edges((np.asarray(SQUARE if i % 2 == 0 else SLANTED) + shift * i)
                             @ rot).tolist() for i in range(bodies)]
    got = asp_feature_values(X, [f"safe_clutter_edge({KEY},{i},{k},{a},{b},{cc})."
                                 for i, body in enumerate(clutter, start=1)
                                 for k, (a, b, cc) in enumerate(body, start=1)], "td_clear")
    want = touchdown_clearance(touchdown(X, TOP, G), clutter)
    assert got == dict(enumerate(want.tolist()))


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    return fit_and_write(dropped, LIM, (TOP, G, EDGES.tolist(), CLUTTER),
                         (TOP, G, EDGES.tolist()), ("die", "table"),
                         tmp_path_factory.mktemp("clear") / "nbins.lp")


def test_clear_model_bounds_the_clearance(results):
    result, lp, margin_only = results
    sb = result.safe_model()
    assert sb.derived == ["td_x", "td_y", "td_margin", "td_clear"] and sb.n_features == 16
    assert len(sb.boxes[0]) == 16 and sb.touchdown["clutter"] == CLUTTER
    ranges = touchdown_fits(LIM_INT, TOP, G)
    assert sb.touchdown["limits"][:2] == ranges
    assert sb.touchdown["limits"][3] == clearance_fits(ranges, CLUTTER)
    F = sb.features(uniform_mm(LIM, 3000, 7))
    lo, hi = sb.touchdown["limits"][3]
    assert F[:, 15].min() >= lo and F[:, 15].max() <= hi
    text = lp.read_text()
    assert "safe_clutter_edge(release,die,table,2,4," in text
    assert "safe_feature_limit(release,die,table,td_clear," in text
    X, y = dropped(4000, 3)
    a = sb.predict(X).astype(bool)
    b = margin_only.predict(X).astype(bool)
    assert (y[a] == 1).mean() >= 0.99
    assert (a & (y == 1)).sum() > (b & (y == 1)).sum()    # one split follows the solids


def clear_edge_states(sb, rng, n):
    """The states of test_touchdown.edge_states in these limits, and a
    third of them moved (no drift) onto a box's clearance bound."""
    out = edge_states(sb, rng, n, LIM_INT, edge_share=1 / 3)
    B = np.asarray(sb.boxes)
    for row in out:
        if rng.random() < 1 / 3:
            want = B[rng.integers(len(B)), 15, rng.integers(2)] + rng.integers(-1, 2)
            row[[6, 7, 8]] = 0
            row[2] = LIM_INT[2, 0]
            row[1] = -100                            # east of the square's centre
            row[0] = -100 + 50 + want                # want mm east of its east edge
    return out


@pytest.mark.parametrize("mode", ["safe", "paper"])
def test_plain_clingo_agrees_with_python(results, tmp_path, mode):
    result, lp, _ = results
    X = clear_edge_states(result.safe_model(), np.random.default_rng(5), 1100)
    assert_plain_clingo_agrees(result, lp, X, KEY, mode, tmp_path)


def test_record_with_clutter_round_trips_and_old_records_read_unchanged(results):
    result, lp, margin_only = results
    sb = result.safe_model()
    back = SafeBoxes.from_dict(sb.to_dict(), 12)
    assert back.to_dict() == sb.to_dict() and back.to_asp(KEY, PARAMETERS) == \
        sb.to_asp(KEY, PARAMETERS)
    X = edge_states(sb, np.random.default_rng(2), 500, LIM_INT)
    assert (back.predict(X) == sb.predict(X)).all()
    # a record written before td_clear (no "clutter"): read back as it was
    old = margin_only.to_dict()
    assert "clutter" not in old["touchdown"]
    again = SafeBoxes.from_dict(old, 12)
    assert again.derived == ["td_x", "td_y", "td_margin"] and again.n_features == 15
    assert again.to_asp(KEY, PARAMETERS) == margin_only.to_asp(KEY, PARAMETERS)
    assert "safe_clutter_edge" not in again.to_asp(KEY, PARAMETERS)
    assert (again.predict(X) == margin_only.predict(X)).all()
    # bad clutter entries are refused with a message naming the section
    for bad_td in ({"clutter": []}, {"clutter": [[[1, 2]]]}, {"clutter": [[[1, 2, 3]] * 2]},
                   {"limits": sb.touchdown["limits"][:3]}):
        bad = sb.to_dict()
        bad["touchdown"] = dict(bad["touchdown"], **bad_td)
        with pytest.raises(ValueError, match="safe.touchdown.*clutter"):
            SafeBoxes.from_dict(bad, 12)
    bad = sb.to_dict()
    bad["touchdown"] = {k: v for k, v in bad["touchdown"].items() if k not in ("edges", "centre")}
    with pytest.raises(ValueError, match="safe.touchdown"):
        SafeBoxes.from_dict(bad, 12)


def test_repairs_never_use_a_region_that_bounds_the_clearance(results):
    result, _, _ = results
    sb = result.safe_model()
    full = sb.touchdown["limits"][3]
    B = np.asarray(sb.boxes)
    narrowed = {b + 1 for b in np.flatnonzero(sb.safe)
                if B[b, 15, 0] > full[0] or B[b, 15, 1] < full[1]}
    assert narrowed                                  # the model uses the clearance
    X, y = dropped(600, 9)
    refused = X[result.predict_safe(X) == 0][:12]
    repaired = 0
    for row in refused:
        ans = query(result, dict(zip(PARAMETERS, map(int, row))), repair=True)
        assert not ans["allowed"]
        if ans["no_repair"]:
            continue
        assert not set(ans["repair_region"]) & {f"box({b})" for b in narrowed}
        fixed = np.array([[int(round(ans["repair_state"][p] * 1000)) for p in PARAMETERS]])
        assert result.predict_safe(fixed)[0] == 1
        repaired += 1
    assert repaired or all(query(result, dict(zip(PARAMETERS, map(int, r))),
                                 repair=True)["no_repair"] for r in refused)


def test_clutter_variant_comes_first_only_with_clutter():
    e = EDGES.tolist()
    assert feature_variants((TOP, G, e, CLUTTER)) == [(TOP, G, e, CLUTTER), (TOP, G, e),
                                                      (TOP, G), None]
    # no clutter (or no outline): exactly the variants of before
    assert feature_variants((TOP, G, e, [])) == feature_variants((TOP, G, e)) \
        == [(TOP, G, e), (TOP, G), None]
    assert feature_variants((TOP, G, None)) == [(TOP, G), None]
    # clutter kilometres away would overflow: the model keeps the margin only
    X, y = dropped(600, 4)
    huge = [(np.asarray(b) * [1, 1, 10 ** 4]).tolist() for b in CLUTTER]
    sb = fit_safe_boxes(X, y, LIM_INT, X, y, touchdown_at=(TOP, G, e, huge))
    assert sb.touchdown.get("edges") and "clutter" not in sb.touchdown and sb.n_features == 15


def test_a_scene_gives_its_clutter_footprints():
    from conftest import ROOT

    from qsrsim.learn.results import touchdown_at_of
    from qsrsim.pipeline.certify import scene_touchdown_at
    from qsrsim.sample.limits import clutter_edges
    from qsrsim.world.scene import load_scene
    carton = load_scene(ROOT / "scenes" / "carton_table.toml")
    edges = clutter_edges(carton)
    assert len(edges) == 3                            # book, coaster, notepad
    # the book: 180 x 110 mm centred at (270, 150); the coaster: radius 50
    # at (-250, -140); the notepad: 100 x 70 mm at (-220, 160)
    got = touchdown_clearance([[270, 150]], edges[:1]).tolist() + \
        touchdown_clearance([[270 + 90 + 20, 150]], edges[:1]).tolist() + \
        touchdown_clearance([[-250, -140]], edges[1:2]).tolist() + \
        touchdown_clearance([[-250, -140 + 50 + 15]], edges[1:2]).tolist()
    # (the coaster's circle is a polygon of the mesh's sections, simplified
    # to 1 mm: its edges lie a little inside the circle)
    assert got[0] == -55 and got[1] == 20 and -50 <= got[2] <= -46 and 12 <= got[3] <= 15
    meta = {"touchdown": {"height": 750, "gravity": 9810, "edges": EDGES.tolist()}}
    assert scene_touchdown_at(carton, meta) == (*touchdown_at_of(meta), edges)
    die = load_scene(ROOT / "scenes" / "die_table.toml")
    assert not die.clutter
    assert scene_touchdown_at(die, meta) == touchdown_at_of(meta)
    assert scene_touchdown_at(carton, {}) is None
