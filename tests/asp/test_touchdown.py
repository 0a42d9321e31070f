"""The derived touchdown features of the safe default, in three hand-made
worlds (``qsrsim.world.touchdown`` and ``logic/touchdown.lp``).

* ``point``: a ball lobbed into a basket whose rim is at 0.23 m lands
  right when its touchdown x lies in -110 .. -5 mm; boxes over the twelve
  parameters cut it badly, boxes over the touchdown point ``td_x, td_y``
  exactly.
* ``margin``: a die let go just above a round table (a 24-gon of radius
  300 mm at 750 mm) lands right when it comes down at least 25 mm inside
  the rim; boxes over x, y (or the touchdown point) follow the round edge
  by steps, one bound on ``td_margin`` follows it exactly.
* ``clear``: the round table with two flat solids on it (a square and a
  slanted rectangle); the die lands right when it comes down at least
  25 mm inside the rim and at least 30 mm from both solids (``td_clear``).

Per world: the fitted model's precision and coverage against the model
with one feature set less, plain clingo == ``predict`` on > 1000 states in
both modes, repairs that are allowed, the 32-bit guard, and the feature
sets a family is grown on.  Also: the integers by hand, ASP == Python for
each feature (hypothesis), records that round-trip (and old ones that read
back unchanged), and what real scenes give the datasets, including that
``qsrsim fit`` and ``qsrsim run`` take the same touchdown inputs from a
dataset of a scene with clutter.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pytest
from helpers import ROOT, assert_plain_clingo_agrees, uniform_mm
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from qsrsim import PARAMETERS
from qsrsim.allow.query import allowed_batch, query
from qsrsim.core.asp import atoms, solve
from qsrsim.core.params import UNIT_SCALE
from qsrsim.core.paths import logic_file
from qsrsim.learn.asp_numbers import ASP_VALUE_BOUND
from qsrsim.learn.box_fit import (
    LEAF_SIZES,
    feature_variants,
    fit_safe_boxes,
    int_limits,
    select_safe_boxes,
)
from qsrsim.learn.boxes import SafeBoxes
from qsrsim.learn.nbins import NBinsClassifier
from qsrsim.learn.result_files import write_fitted_model
from qsrsim.world.touchdown import (
    clearance_fits,
    margin_fits,
    outline_centre,
    outline_edges,
    touchdown,
    touchdown_clearance,
    touchdown_fits,
    touchdown_margin,
)

G = 9810                                             # mm/s^2

# --------------------------------------------------- the thrown ball (point)
BALL_KEY = "release,ball,basket"
RIM = 230                                            # mm
THROWN = {
    "x": (-1.1, -0.9), "y": (-0.1, 0.1), "z": (0.9, 1.1),
    "roll": (-math.pi, math.pi), "pitch": (-math.pi, math.pi), "yaw": (-math.pi, math.pi),
    "vx": (1.378, 1.522), "vy": (-0.02, 0.02), "vz": (1.9, 2.1),
    "wx": (-0.2, 0.2), "wy": (-0.2, 0.2), "wz": (-0.2, 0.2),
}
THROWN_LIM = np.array([THROWN[p] for p in PARAMETERS])
THROWN_LIM_INT = int_limits(THROWN_LIM * UNIT_SCALE)

# -------------------------------------- the round table (margin and clear)
KEY = "release,die,table"
TOP, RADIUS, NEED = 750, 300.0, 25
ANGLES = 2 * np.pi * np.arange(24) / 24
ROUND = np.column_stack([RADIUS * np.cos(ANGLES), RADIUS * np.sin(ANGLES)])
EDGES = outline_edges(ROUND)
TABLE = {
    "x": (-0.32, 0.32), "y": (-0.32, 0.32), "z": (0.77, 0.80),
    "roll": (-0.1, 0.1), "pitch": (-0.1, 0.1), "yaw": (-math.pi, math.pi),
    "vx": (-0.3, 0.3), "vy": (-0.3, 0.3), "vz": (-0.05, 0.05),
    "wx": (-0.2, 0.2), "wy": (-0.2, 0.2), "wz": (-0.2, 0.2),
}
LIM = np.array([TABLE[p] for p in PARAMETERS])
LIM_INT = int_limits(LIM * UNIT_SCALE)

SQUARE = [[-150, -150], [-50, -150], [-50, -50], [-150, -50]]      # 100 x 100 mm
TURN = np.array([[math.cos(0.5), math.sin(0.5)], [-math.sin(0.5), math.cos(0.5)]])
SLANTED = (np.array([[-60, -30], [60, -30], [60, 30], [-60, 30]]) @ TURN) + [120, 100]
CLUTTER = [outline_edges(SQUARE).tolist(), outline_edges(SLANTED).tolist()]
CLEAR = 30


def thrown(n, seed):
    X = uniform_mm(THROWN_LIM, n, seed)
    td = touchdown(X, RIM, G)
    return X, ((td[:, 0] >= -110) & (td[:, 0] <= -5)).astype(int)


def dropped(n, seed):
    X = uniform_mm(LIM, n, seed)
    m = touchdown_margin(touchdown(X, TOP, G), EDGES)
    return X, (m >= NEED).astype(int)


def dropped_among_clutter(n, seed):
    X = uniform_mm(LIM, n, seed)
    td = touchdown(X, TOP, G)
    ok = (touchdown_margin(td, EDGES) >= NEED) & (touchdown_clearance(td, CLUTTER) >= CLEAR)
    return X, ok.astype(int)


# ------------------------------------------------ states near the box edges
def edge_states(sb, rng, n, limits=THROWN_LIM_INT, edge_share=0.5):
    """States inside ``limits``, a share of them on a box edge of some
    parameter, a tenth with a value far outside."""
    out = rng.integers(limits[:, 0], limits[:, 1] + 1, size=(n, 12))
    B = np.asarray(sb.boxes)
    for row in out:
        if rng.random() < edge_share:                 # on a box edge in some parameter
            b, f = rng.integers(len(B)), rng.integers(12)
            row[f] = B[b, f, rng.integers(2)] + rng.integers(-1, 2)
        if rng.random() < 0.1:
            row[rng.integers(12)] = rng.choice([-1, 1]) * rng.integers(1, ASP_VALUE_BOUND)
    return out


def margin_edge_states(sb, rng, n):
    """The states of :func:`edge_states` in the table's limits (a third on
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


def clear_edge_states(sb, rng, n):
    """The states of :func:`edge_states` in the table's limits, and a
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


# ------------------------------------------------------------ the worlds
@dataclass(frozen=True)
class World:
    """A hand-made world: its outcome, its limits, the touchdown inputs of
    its model and of the model to compare with (one feature set less), and
    the states near its boxes' edges that plain clingo is checked on."""

    key: str
    objects: tuple
    draw: Callable
    lim: np.ndarray
    touchdown_at: tuple
    other_touchdown_at: tuple | None
    near_edges: Callable


WORLDS = {
    "point": World(BALL_KEY, ("ball", "basket"), thrown, THROWN_LIM, (RIM, G), None,
                   lambda sb, rng, n: edge_states(sb, rng, n)),
    "margin": World(KEY, ("die", "table"), dropped, LIM, (TOP, G, EDGES.tolist()), (TOP, G),
                    margin_edge_states),
    "clear": World(KEY, ("die", "table"), dropped_among_clutter, LIM,
                   (TOP, G, EDGES.tolist(), CLUTTER), (TOP, G, EDGES.tolist()),
                   clear_edge_states),
}


def fit_and_write(world: World, lp):
    """N-Bins and safe boxes fitted on ``world.draw(3000, 1)`` (calibrated on
    ``draw(3000, 2)``) within the world's limits, the boxes with its
    touchdown inputs, written to ``lp``; also the boxes fitted with the
    other inputs (None: no touchdown features), to compare with.
    (result, lp, other boxes)."""
    X, y = world.draw(3000, 1)
    Xc, yc = world.draw(3000, 2)
    lim_int = int_limits(world.lim * UNIT_SCALE)
    model = NBinsClassifier(limits=world.lim * UNIT_SCALE, moment_scale=1e-3).fit(X, y)
    safe = fit_safe_boxes(X, y, lim_int, Xc, yc, target=0.99, touchdown_at=world.touchdown_at)
    other = fit_safe_boxes(X, y, lim_int, Xc, yc, target=0.99,
                           touchdown_at=world.other_touchdown_at)
    result = write_fitted_model(model, PARAMETERS, "release", *world.objects, lp, safe=safe)
    return result, lp, other


#: the clutter world's fit takes about 30 s: its tests run in the whole suite only
SLOW_WORLDS = {"clear"}


@pytest.fixture(scope="module", params=[
    pytest.param(name, marks=pytest.mark.slow) if name in SLOW_WORLDS else name
    for name in sorted(WORLDS)])
def results(request, tmp_path_factory):
    """(world name, result, lp, the other model) of each world, fitted once."""
    name = request.param
    return (name, *fit_and_write(WORLDS[name], tmp_path_factory.mktemp(name) / "nbins.lp"))


def one_world(name):
    """Run a test on the results of world ``name`` only."""
    param = pytest.param(name, marks=pytest.mark.slow) if name in SLOW_WORLDS else name
    return pytest.mark.parametrize("results", [param], indirect=True)


# ------------------------------------------------------- every world alike
@pytest.mark.parametrize("mode", ["safe", "paper"])
def test_plain_clingo_agrees_with_python(results, tmp_path, mode):
    name, result, lp, _ = results
    world = WORLDS[name]
    X = world.near_edges(result.safe_model(), np.random.default_rng(5), 1100)
    assert_plain_clingo_agrees(result, lp, X, world.key, mode, tmp_path)


# -------------------------------------------------------- the integers
def test_touchdown_hand_worked():
    # from 1 m up at vz = 2 m/s down to 0.23 m: D = 2000^2 + 2*9810*770 = 19107400,
    # isqrt = 4371, T = 1000*(2000+4371)//9810 = 649 ms; x = -1000 + 1450*649/1000
    X = np.zeros((1, 12), dtype=np.int64)
    X[0, [0, 1, 2, 6, 7, 8]] = [-1000, 5, 1000, 1450, -20, 2000]
    assert math.isqrt(2000 ** 2 + 2 * G * 770) == 4371
    assert touchdown(X, RIM, G).tolist() == [[-1000 + 941, 5 - 12]]   # 941.05, -12.98
    X[0, 2] = 200                                     # below the rim: no fall
    assert touchdown(X, RIM, G).tolist() == [[-1000, 5]]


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


# ------------------------------------------------------ ASP == Python
def asp_feature_values(X, facts, features, key=KEY, height=TOP, gravity=G,
                       lim_int=LIM_INT) -> dict:
    """``feature_value`` of each of ``features`` for each integer state of
    ``X`` ((k, feature) -> V) as allowed.lp derives it, given a touchdown
    model at ``height`` and ``gravity`` over ``lim_int`` plus ``facts``
    (its outline or clutter edges)."""
    facts = [f"safe_touchdown({key},{height},{gravity}).", f"nbins_model({key})."] + list(facts)
    facts += [f"nbins({key},{p},1). safe_limit({key},{p},{lo},{hi})."
              for p, (lo, hi) in zip(PARAMETERS, lim_int)]
    facts += [f"candidate_state({k},{key},{p},{v})."
              for k, row in enumerate(X) for p, v in zip(PARAMETERS, row)]
    wanted = ", ".join(f"F = {f}" for f in features) if len(features) == 1 else \
        ", ".join(f"F != {p}" for p in ("x", "y", "z")) + ", not param(F)"
    shown = solve([logic_file("allowed.lp")], "\n".join(facts),
                  extra_text=f"#show m(K,F,V) : feature_value(K,_,_,_,F,V), {wanted}.")
    return {(a.arguments[0].number, str(a.arguments[1])): a.arguments[2].number
            for a in atoms(shown, "m", 3)}


in_thrown_limits = st.tuples(*[st.integers(int(lo), int(hi)) for lo, hi in THROWN_LIM_INT])
in_table_limits = st.tuples(*[st.integers(int(lo), int(hi)) for lo, hi in LIM_INT])


@settings(max_examples=25, deadline=None)
@given(states=st.lists(in_thrown_limits, min_size=5, max_size=30),
       height=st.integers(-2000, 1200), gravity=st.integers(1000, 30000))
def test_asp_touchdown_equals_python(states, height, gravity):
    X = np.array(states, dtype=np.int64)
    got = asp_feature_values(X, [], ["td_x", "td_y"], BALL_KEY, height, gravity,
                             THROWN_LIM_INT)
    td = touchdown(X, height, gravity)
    want = {(k, f): int(td[k, j]) for k in range(len(X)) for j, f in enumerate(["td_x", "td_y"])}
    assert got == want


@settings(max_examples=25, deadline=None)
@given(states=st.lists(in_table_limits, min_size=5, max_size=25),
       turn=st.floats(0, 2 * math.pi), scale=st.floats(0.2, 3.0))
def test_asp_margin_equals_python(states, turn, scale):
    X = np.array(states, dtype=np.int64)
    c, s = math.cos(turn), math.sin(turn)
    edges = outline_edges(scale * ROUND @ np.array([[c, s], [-s, c]]))
    got = asp_feature_values(X, [f"safe_outline_edge({KEY},{k},{a},{b},{cc})."
                                 for k, (a, b, cc) in enumerate(edges, start=1)], ["td_margin"])
    want = touchdown_margin(touchdown(X, TOP, G), edges)
    assert got == {(k, "td_margin"): v for k, v in enumerate(want.tolist())}


@settings(max_examples=25, deadline=None)
@given(states=st.lists(in_table_limits, min_size=5, max_size=25),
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
                                 for k, (a, b, cc) in enumerate(body, start=1)], ["td_clear"])
    want = touchdown_clearance(touchdown(X, TOP, G), clutter)
    assert got == {(k, "td_clear"): v for k, v in enumerate(want.tolist())}


# ------------------------------------- each model against one feature less
@one_world("point")
def test_touchdown_boxes_are_precise_and_cover_where_parameter_boxes_fail(results):
    _, result, _, plain = results
    sb = result.safe_model()
    assert sb.touchdown == {"height": RIM, "gravity": G,
                            "limits": touchdown_fits(THROWN_LIM_INT, RIM, G)}
    assert len(sb.boxes[0]) == 14
    X, y = thrown(4000, 3)
    a = sb.predict(X).astype(bool)
    assert (y[a] == 1).mean() >= 0.99 and (a & (y == 1)).sum() / (y == 1).sum() >= 0.8
    b = plain.predict(X).astype(bool)
    assert (a & (y == 1)).sum() > (b & (y == 1)).sum() + 0.2 * (y == 1).sum()


@one_world("margin")
def test_margin_boxes_cover_more_of_the_round_table(results):
    _, result, lp, point_only = results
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


@one_world("clear")
def test_clear_model_bounds_the_clearance(results):
    _, result, lp, margin_only = results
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
    X, y = dropped_among_clutter(4000, 3)
    a = sb.predict(X).astype(bool)
    b = margin_only.predict(X).astype(bool)
    assert (y[a] == 1).mean() >= 0.99
    assert (a & (y == 1)).sum() > (b & (y == 1)).sum()    # one split follows the solids


@one_world("point")
@settings(max_examples=15, deadline=None, suppress_health_check=[
    HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(states=st.lists(in_thrown_limits, min_size=10, max_size=30))
def test_batch_agrees_with_python_property(results, states):
    _, result, _, _ = results
    X = np.array(states, dtype=np.int64)
    batch = allowed_batch(result, [dict(zip(PARAMETERS, map(int, r))) for r in X])
    assert [bool(b) for b in batch] == result.predict_safe(X).astype(bool).tolist()


# ------------------------------------------------------------- repairs
@one_world("point")
@pytest.mark.parametrize("margin", [0.0, 0.2])
def test_repairs_of_thrown_states_are_allowed(results, margin):
    _, result, _, _ = results
    X, y = thrown(400, 9)
    refused = X[result.predict_safe(X) == 0][:10]
    assert len(refused) == 10
    for row in refused:
        ans = query(result, dict(zip(PARAMETERS, map(int, row))), repair=True, margin=margin)
        assert not ans["allowed"] and not ans["no_repair"]
        fixed = np.array([[int(round(ans["repair_state"][p] * UNIT_SCALE)) for p in PARAMETERS]])
        assert result.predict_safe(fixed)[0] == 1
        assert query(result, dict(zip(PARAMETERS, map(int, fixed[0]))))["allowed"]
        td = touchdown(fixed, RIM, G)[0, 0]
        assert -110 <= td <= -5                   # it really comes down in the good band


@one_world("margin")
def test_repairs_come_down_far_enough_inside(results):
    _, result, _, _ = results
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


@one_world("clear")
def test_repairs_never_use_a_region_that_bounds_the_clearance(results):
    _, result, _, _ = results
    sb = result.safe_model()
    full = sb.touchdown["limits"][3]
    B = np.asarray(sb.boxes)
    narrowed = {b + 1 for b in np.flatnonzero(sb.safe)
                if B[b, 15, 0] > full[0] or B[b, 15, 1] < full[1]}
    assert narrowed                                  # the model uses the clearance
    X, y = dropped_among_clutter(600, 9)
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


# -------------------------------------------------------- explanations
@pytest.mark.parametrize("results, state, feature, value_ok", [
    ("point", {"x": -1000, "z": 1000, "vx": 1522, "vz": 2100},     # comes down too far east
     "td_x", lambda v: v > -0.005),
    ("margin", {"x": 290, "z": 780},                                 # 10 mm inside the rim
     "td_margin", lambda v: v == pytest.approx(touchdown_margin([[290, 0]], EDGES)[0]
                                               / UNIT_SCALE)),
], indirect=["results"])
def test_explanation_names_the_feature(results, state, feature, value_ok):
    _, result, _, _ = results
    ans = query(result, state)
    assert not ans["allowed"] and value_ok(ans["touchdown"][feature])
    assert feature in ans["why_not"]["unsafe_box"]["bounds"]


# ----------------------------------------------------- the 32-bit guard
def test_overflowing_limits_drop_the_touchdown_features():
    big = THROWN_LIM_INT.copy()
    big[8] = [-46000, 46000]                          # vz^2 + 2 g dz could pass 2^31
    assert touchdown_fits(big, RIM, G) is None
    X, y = thrown(600, 4)
    sb = fit_safe_boxes(X, y, big, X, y, touchdown_at=(RIM, G))
    assert sb.touchdown is None and len(sb.boxes[0]) == 12


@one_world("margin")
def test_margin_dropped_when_it_could_overflow_and_record_round_trip(results):
    huge = (EDGES * [1, 1, 10 ** 4]).tolist()         # an outline kilometres away
    X, y = dropped(600, 4)
    sb = fit_safe_boxes(X, y, LIM_INT, X, y, touchdown_at=(TOP, G, huge))
    assert sb.touchdown is not None and "edges" not in sb.touchdown
    assert sb.n_features == 14
    _, result, _, _ = results
    back = SafeBoxes.from_dict(result.safe_model().to_dict(), 12)
    assert back.touchdown == result.safe_model().touchdown
    bad = result.safe_model().to_dict()
    bad["touchdown"] = dict(bad["touchdown"], limits=bad["touchdown"]["limits"][:2])
    with pytest.raises(ValueError, match="safe.touchdown"):
        SafeBoxes.from_dict(bad, 12)


@one_world("clear")
def test_record_with_clutter_round_trips_and_old_records_read_unchanged(results):
    _, result, lp, margin_only = results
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


# ------------------------------------------- the feature sets of a family
def test_selection_keeps_the_tree_that_allows_most_calibration_releases():
    X, y = thrown(3000, 1)
    Xc, yc = thrown(3000, 2)
    sb = select_safe_boxes(X, y, THROWN_LIM_INT, Xc, yc, touchdown_at=(RIM, G))
    tried = sb.calibration["candidates"]
    assert [(c["touchdown"], c["min_samples_leaf"]) for c in tried] == \
        [(True, m) for m in LEAF_SIZES] + [(False, m) for m in LEAF_SIZES]
    assert sb.calibration["allowed"] == max(c["allowed"] for c in tried)
    assert sb.touchdown is not None           # only the touchdown trees cut this world
    assert all(c["allowed"] < sb.calibration["allowed"] for c in tried if not c["touchdown"])
    # no touchdown height known: the plain trees only
    plain = select_safe_boxes(X, y, THROWN_LIM_INT, Xc, yc)
    assert all(not c["touchdown"] for c in plain.calibration["candidates"])


def test_selection_tries_margin_point_and_plain_trees():
    X, y = dropped(2000, 1)
    Xc, yc = dropped(2000, 2)
    sb = select_safe_boxes(X, y, LIM_INT, Xc, yc, touchdown_at=(TOP, G, EDGES.tolist()),
                           leaf_sizes=(25, 50))
    tried = [(c["margin"], c["touchdown"]) for c in sb.calibration["candidates"]]
    assert tried == [(True, True)] * 2 + [(False, True)] * 2 + [(False, False)] * 2
    assert sb.touchdown.get("edges")                  # the margin trees win here


def test_clutter_variant_comes_first_only_with_clutter():
    e = EDGES.tolist()
    assert feature_variants((TOP, G, e, CLUTTER)) == [(TOP, G, e, CLUTTER), (TOP, G, e),
                                                      (TOP, G), None]
    # no clutter (or no outline): exactly the variants of before
    assert feature_variants((TOP, G, e, [])) == feature_variants((TOP, G, e)) \
        == [(TOP, G, e), (TOP, G), None]
    assert feature_variants((TOP, G, None)) == [(TOP, G), None]
    # clutter kilometres away would overflow: the model keeps the margin only
    X, y = dropped_among_clutter(600, 4)
    huge = [(np.asarray(b) * [1, 1, 10 ** 4]).tolist() for b in CLUTTER]
    sb = fit_safe_boxes(X, y, LIM_INT, X, y, touchdown_at=(TOP, G, e, huge))
    assert sb.touchdown.get("edges") and "clutter" not in sb.touchdown and sb.n_features == 15


# ------------------------------------------------ what real scenes give
def test_a_scene_gives_its_outline_to_the_dataset(tmp_path):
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


def test_a_scene_gives_its_clutter_footprints():
    from qsrsim.pipeline.fitting import touchdown_at_of
    from qsrsim.pipeline.stages import scene_touchdown_at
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


def test_fit_takes_the_touchdown_inputs_run_takes_from_a_clutter_dataset():
    from qsrsim.describe.example import describe
    from qsrsim.pipeline.fitting import touchdown_at_of
    from qsrsim.pipeline.stages import scene_touchdown_at
    from qsrsim.sample.dataset_run import run_meta
    from qsrsim.sample.limits import clutter_edges, compute_limits
    from qsrsim.world.scene import load_scene
    carton = load_scene(ROOT / "scenes" / "carton_table.toml")
    meta = run_meta(carton, 10, 0, compute_limits(describe(carton)))
    td = meta["touchdown"]
    # the dataset's metadata carry the outline and the clutter's footprints
    assert td["edges"] and td["clutter"] == clutter_edges(carton)
    fit_at = touchdown_at_of(meta)
    assert fit_at == (td["height"], td["gravity"], td["edges"], clutter_edges(carton))
    # what qsrsim fit tries is what qsrsim run tries: the same feature sets,
    # the td_clear variant first
    run_at = scene_touchdown_at(carton, meta)
    assert run_at == fit_at                         # the clutter once, from the dataset
    assert feature_variants(fit_at) == feature_variants(run_at)
    assert feature_variants(fit_at)[0] == fit_at
    # a scene without clutter stores none, and an old dataset without the
    # key gives fit the outline only (run adds the clutter from the scene)
    die = load_scene(ROOT / "scenes" / "die_table.toml")
    assert "clutter" not in run_meta(die, 10, 0, compute_limits(describe(die)))["touchdown"]
    old = {"touchdown": {k: v for k, v in td.items() if k != "clutter"}}
    assert touchdown_at_of(old) == (td["height"], td["gravity"], td["edges"])
    assert scene_touchdown_at(carton, old) == fit_at
    # clutter that is not a list of integer half-planes is not used
    for bad in ([], [[[1, 2]]], [[[1, 2, 3]] * 2], "x"):
        assert touchdown_at_of({"touchdown": dict(td, clutter=bad)}) == \
            (td["height"], td["gravity"], td["edges"])
