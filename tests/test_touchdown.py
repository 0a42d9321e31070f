"""Touchdown features of the safe default: where a thrown release comes down.

A hand-made thrown world (a ball lobbed into a basket whose rim is at
0.23 m: it lands right when its touchdown x lies in -110 .. -5 mm) that
boxes over the twelve parameters cut badly and boxes over the touchdown
point cut exactly.  Checks: Python == plain clingo for the touchdown
integers (hypothesis), the fitted model's precision and coverage, ASP ==
Python on > 1000 states in both modes, repairs that are allowed, the 32-bit
guard.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from qsrsim import PARAMETERS
from qsrsim.allow.query import allowed_batch, query
from qsrsim.core.asp import atoms, solve
from qsrsim.core.paths import logic_file
from qsrsim.learn.nbins import NBinsClassifier
from qsrsim.learn.results import ASP_VALUE_BOUND, UNIT_SCALE, write_results
from qsrsim.learn.safe import fit_safe_boxes, int_limits, touchdown, touchdown_fits

from test_safe_allowed import assert_plain_clingo_agrees, uniform_mm

KEY = "release,ball,basket"
RIM, G = 230, 9810                                   # mm, mm/s^2
LIMITS = {
    "x": (-1.1, -0.9), "y": (-0.1, 0.1), "z": (0.9, 1.1),
    "roll": (-math.pi, math.pi), "pitch": (-math.pi, math.pi), "yaw": (-math.pi, math.pi),
    "vx": (1.378, 1.522), "vy": (-0.02, 0.02), "vz": (1.9, 2.1),
    "wx": (-0.2, 0.2), "wy": (-0.2, 0.2), "wz": (-0.2, 0.2),
}
LIM = np.array([LIMITS[p] for p in PARAMETERS])
LIM_INT = int_limits(LIM * UNIT_SCALE)


def thrown(n, seed):
    X = uniform_mm(LIM, n, seed)
    td = touchdown(X, RIM, G)
    return X, ((td[:, 0] >= -110) & (td[:, 0] <= -5)).astype(int)


def test_touchdown_hand_worked():
    # from 1 m up at vz = 2 m/s down to 0.23 m: D = 2000^2 + 2*9810*770 = 19107400,
    # isqrt = 4371, T = 1000*(2000+4371)//9810 = 649 ms; x = -1000 + 1450*649/1000
    X = np.zeros((1, 12), dtype=np.int64)
    X[0, [0, 1, 2, 6, 7, 8]] = [-1000, 5, 1000, 1450, -20, 2000]
    assert math.isqrt(2000 ** 2 + 2 * G * 770) == 4371
    assert touchdown(X, RIM, G).tolist() == [[-1000 + 941, 5 - 12]]   # 941.05, -12.98
    X[0, 2] = 200                                     # below the rim: no fall
    assert touchdown(X, RIM, G).tolist() == [[-1000, 5]]


def fit_and_write(draw, lim, touchdown_at, other_touchdown_at, objects, lp):
    """N-Bins and safe boxes fitted on ``draw(3000, 1)`` (calibrated on
    ``draw(3000, 2)``) within ``lim`` ((12, 2) SI), the boxes with
    ``touchdown_at``, written to ``lp`` for the (object1, object2) pair
    ``objects``; also the boxes fitted with ``other_touchdown_at`` (None:
    no touchdown features), to compare with.  (result, lp, other boxes)."""
    X, y = draw(3000, 1)
    Xc, yc = draw(3000, 2)
    lim_int = int_limits(lim * UNIT_SCALE)
    model = NBinsClassifier(limits=lim * UNIT_SCALE, moment_scale=1e-3).fit(X, y)
    safe = fit_safe_boxes(X, y, lim_int, Xc, yc, target=0.99, touchdown_at=touchdown_at)
    other = fit_safe_boxes(X, y, lim_int, Xc, yc, target=0.99,
                           touchdown_at=other_touchdown_at)
    result = write_results(model, PARAMETERS, "release", *objects, lp, safe=safe)
    return result, lp, other


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    return fit_and_write(thrown, LIM, (RIM, G), None, ("ball", "basket"),
                         tmp_path_factory.mktemp("td") / "nbins.lp")


def test_touchdown_boxes_are_precise_and_cover_where_parameter_boxes_fail(results):
    result, _, plain = results
    sb = result.safe_model()
    assert sb.touchdown == {"height": RIM, "gravity": G,
                            "limits": touchdown_fits(LIM_INT, RIM, G)}
    assert len(sb.boxes[0]) == 14
    X, y = thrown(4000, 3)
    a = sb.predict(X).astype(bool)
    assert (y[a] == 1).mean() >= 0.99 and (a & (y == 1)).sum() / (y == 1).sum() >= 0.8
    b = plain.predict(X).astype(bool)
    assert (a & (y == 1)).sum() > (b & (y == 1)).sum() + 0.2 * (y == 1).sum()


in_limits = st.tuples(*[st.integers(int(lo), int(hi)) for lo, hi in LIM_INT])


@settings(max_examples=25, deadline=None)
@given(states=st.lists(in_limits, min_size=5, max_size=30),
       height=st.integers(-2000, 1200), gravity=st.integers(1000, 30000))
def test_asp_touchdown_equals_python(states, height, gravity):
    X = np.array(states, dtype=np.int64)
    facts = [f"safe_touchdown({KEY},{height},{gravity}).", f"nbins_model({KEY})."]
    facts += [f"nbins({KEY},{p},1). safe_limit({KEY},{p},{lo},{hi})."
              for p, (lo, hi) in zip(PARAMETERS, LIM_INT)]
    facts += [f"candidate_state({k},{KEY},{p},{v})."
              for k, row in enumerate(X) for p, v in zip(PARAMETERS, row)]
    shown = solve([logic_file("allowed.lp")], "\n".join(facts),
                  extra_text="#show td(K,F,V) : feature_value(K,_,_,_,F,V), F != x, "
                             "F != y, F != z, not param(F).")
    got = {(a.arguments[0].number, str(a.arguments[1])): a.arguments[2].number
           for a in atoms(shown, "td", 3)}
    td = touchdown(X, height, gravity)
    want = {(k, f): int(td[k, j]) for k in range(len(X)) for j, f in enumerate(["td_x", "td_y"])}
    assert got == want


def edge_states(sb, rng, n, limits=LIM_INT, edge_share=0.5):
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


@pytest.mark.parametrize("mode", ["safe", "paper"])
def test_plain_clingo_agrees_with_python(results, tmp_path, mode):
    result, lp, _ = results
    X = edge_states(result.safe_model(), np.random.default_rng(5), 1100)
    assert_plain_clingo_agrees(result, lp, X, KEY, mode, tmp_path)


@settings(max_examples=15, deadline=None, suppress_health_check=[
    HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(states=st.lists(in_limits, min_size=10, max_size=30))
def test_batch_agrees_with_python_property(results, states):
    result, _, _ = results
    X = np.array(states, dtype=np.int64)
    batch = allowed_batch(result, [dict(zip(PARAMETERS, map(int, r))) for r in X])
    assert [bool(b) for b in batch] == result.predict_safe(X).astype(bool).tolist()


@pytest.mark.parametrize("margin", [0.0, 0.2])
def test_repairs_of_thrown_states_are_allowed(results, margin):
    result, _, _ = results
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


def test_explanation_names_the_touchdown(results):
    result, _, _ = results
    state = {"x": -1000, "z": 1000, "vx": 1522, "vz": 2100}     # comes down too far east
    ans = query(result, state)
    assert not ans["allowed"] and ans["touchdown"]["td_x"] > -0.005
    assert "td_x" in ans["why_not"]["unsafe_box"]["bounds"]


def test_overflowing_limits_drop_the_touchdown_features():
    big = LIM_INT.copy()
    big[8] = [-46000, 46000]                          # vz^2 + 2 g dz could pass 2^31
    assert touchdown_fits(big, RIM, G) is None
    X, y = thrown(600, 4)
    sb = fit_safe_boxes(X, y, big, X, y, touchdown_at=(RIM, G))
    assert sb.touchdown is None and len(sb.boxes[0]) == 12


def test_selection_keeps_the_tree_that_allows_most_calibration_releases():
    from qsrsim.learn.safe import LEAF_SIZES, select_safe_boxes
    X, y = thrown(3000, 1)
    Xc, yc = thrown(3000, 2)
    sb = select_safe_boxes(X, y, LIM_INT, Xc, yc, touchdown_at=(RIM, G))
    tried = sb.calibration["candidates"]
    assert [(c["touchdown"], c["min_samples_leaf"]) for c in tried] == \
        [(True, m) for m in LEAF_SIZES] + [(False, m) for m in LEAF_SIZES]
    assert sb.calibration["allowed"] == max(c["allowed"] for c in tried)
    assert sb.touchdown is not None           # only the touchdown trees cut this world
    assert all(c["allowed"] < sb.calibration["allowed"] for c in tried if not c["touchdown"])
    # no touchdown height known: the plain trees only
    plain = select_safe_boxes(X, y, LIM_INT, Xc, yc)
    assert all(not c["touchdown"] for c in plain.calibration["candidates"])
