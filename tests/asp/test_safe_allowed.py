"""The safe default of allowed/3: boxes, calibration, ASP == Python, repair, bad input."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest
from helpers import (
    KEY,
    LIM,
    LIM_INT,
    ROOT,
    assert_plain_clingo_agrees,
    cli,
    edge_states,
    python_allowed,
    uniform_mm,
    world,
)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from qsrsim import PARAMETERS
from qsrsim.allow.query import allowed_batch, query
from qsrsim.core.asp import atoms, solve
from qsrsim.core.params import UNIT_SCALE
from qsrsim.core.paths import logic_file
from qsrsim.core.stats import wilson_interval
from qsrsim.learn.asp_numbers import ASP_VALUE_BOUND
from qsrsim.learn.box_fit import calibrate_threshold, fit_safe_boxes
from qsrsim.learn.boxes import SafeBoxes
from qsrsim.learn.nbins import NBinsClassifier
from qsrsim.learn.result_files import read_results, write_fitted_model
from qsrsim.learn.result_format import NBinsResult


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    X, y = world(3000, 1)
    Xc, yc = world(3000, 2)
    model = NBinsClassifier(limits=LIM * UNIT_SCALE, moment_scale=1e-3).fit(X, y)
    safe = fit_safe_boxes(X, y, LIM_INT, Xc, yc, target=0.99)
    lp = tmp_path_factory.mktemp("safe") / "nbins.lp"
    result = write_fitted_model(model, PARAMETERS, "release", "die", "table", lp, safe=safe)
    return model, result, lp


# ------------------------------------------------------------ statistics
@pytest.mark.parametrize("k, n", [(0, 1), (1, 1), (7, 10), (599, 600), (300, 600), (0, 50)])
def test_wilson_matches_scipy(k, n):
    from scipy.stats import binomtest
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    assert wilson_interval(k, n) == pytest.approx((ci.low, ci.high), abs=1e-9)


def test_calibration_picks_the_lowest_threshold_meeting_the_bound():
    # 400 perfect at score 9, then 100 at score 5 with 10 failures, then junk at 1
    scores = np.r_[np.full(400, 9.0), np.full(100, 5.0), np.full(100, 1.0)]
    y = np.r_[np.ones(400), np.r_[np.zeros(10), np.ones(90)], np.zeros(100)]
    t, n, k, lower = calibrate_threshold(scores, y, 0.99)
    assert (t, n, k) == (9.0, 400, 400) and lower >= 0.99
    t, n, k, _ = calibrate_threshold(scores, y, 0.9)
    assert (t, n, k) == (5.0, 500, 490)
    assert calibrate_threshold(scores, y, 0.999)[0] is None     # 400/400 is not enough


# ------------------------------------------------------------------ boxes
def test_boxes_tile_the_limits(results):
    _, result, _ = results
    sb = result.safe_model()
    rng = np.random.default_rng(3)
    inside = rng.integers(LIM_INT[:, 0], LIM_INT[:, 1] + 1, size=(3000, 12))
    counts = np.zeros(len(inside), dtype=int)
    B = np.asarray(sb.boxes)
    for box in B:
        counts += np.all((inside >= box[:, 0]) & (inside <= box[:, 1]), axis=1)
    assert (counts == 1).all()                          # exactly one box each
    outside = inside.copy()
    outside[:, 2] = LIM_INT[2, 1] + 1
    assert (sb.box_of(outside) == -1).all() and not sb.predict(outside).any()
    assert 0 < sb.safe.sum() < len(B)
    assert sb.calibration["lower"] >= 0.99 and sb.calibration["n"] == 3000


def test_precision_on_fresh_releases_meets_the_target(results):
    _, result, _ = results
    X, y = world(4000, 99)
    allowed = result.predict_safe(X).astype(bool)
    assert allowed.sum() > 0.5 * y.sum()
    assert y[allowed].mean() >= 0.99


# ------------------------------------------- ASP == Python, both modes
@pytest.mark.parametrize("mode", ["safe", "paper"])
def test_plain_clingo_agrees_with_python_on_1200_states(results, tmp_path, mode):
    _, result, lp = results
    X = edge_states(result, np.random.default_rng(5), 1200)
    assert_plain_clingo_agrees(result, lp, X, KEY, mode, tmp_path)


states_strategy = st.lists(st.tuples(*[st.one_of(
    st.integers(int(lo) - 200, int(hi) + 200),
    st.integers(-ASP_VALUE_BOUND, ASP_VALUE_BOUND),
    st.sampled_from([int(lo), int(hi), int(lo) - 1, int(hi) + 1, 0]))
    for lo, hi in LIM_INT]), min_size=20, max_size=40)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(states=states_strategy, mode=st.sampled_from(["safe", "paper"]))
def test_asp_agrees_with_python_property(results, states, mode):
    _, result, _ = results
    X = np.array(states, dtype=np.int64)
    batch = allowed_batch(result, [dict(zip(PARAMETERS, map(int, r))) for r in X],
                          {"allowed_mode": mode})
    assert [bool(b) for b in batch] == python_allowed(result, X, mode).tolist()
    if mode == "safe":
        assert all(b in ([], ["safe_box"]) for b in batch)


def test_out_of_limits_states_refused_by_default(results):
    _, result, _ = results
    sb = result.safe_model()
    safe_box = np.asarray(sb.boxes)[int(np.flatnonzero(sb.safe)[0])]
    centre = {p: int((lo + hi) // 2) for p, (lo, hi) in zip(PARAMETERS, safe_box)}
    assert query(result, centre)["allowed_by"] == ["safe_box"]
    for change in ({"z": centre["z"] + 5000}, {"roll": 3142}, {"vx": 3000}, {"wz": 50000}):
        ans = query(result, {**centre, **change})
        assert not ans["allowed"], change
        (p,) = change
        assert p in ans["why_not"]["outside_limits"]


def test_unsafe_box_explained(results):
    _, result, _ = results
    ans = query(result, {"x": 440, "z": 820})         # off the safe x range
    assert not ans["allowed"]
    box = ans["why_not"]["unsafe_box"]
    assert "x" in box["bounds"] and box["score"] < result.safe["threshold_permille"] / 1000
    paper = query(result, {"x": 440, "z": 820}, {"allowed_mode": "paper"})
    if not paper["allowed"]:
        assert paper["why_not"]["bad_bins"][0]["contribution"] < 0


# ------------------------------------------------------------------ repair
def brute_force_repair(result, state, margin):
    """Nearest point of a safe box shrunk by the margin: range-scaled L1, as repair.lp."""
    sb = result.safe_model()
    lim = np.asarray(sb.limits)
    v = np.clip(np.array([state.get(p, 0) for p in PARAMETERS]), lim[:, 0], lim[:, 1])
    w = np.maximum(1, 10000 // (lim[:, 1] - lim[:, 0]))
    best = None
    for b in np.flatnonzero(sb.safe):
        box = np.asarray(sb.boxes[b])
        m = (box[:, 1] - box[:, 0]) * int(round(margin * 1000)) // 1000
        t = np.clip(v, box[:, 0] + m, box[:, 1] - m)
        cost = int(np.sum(np.abs(t - v) * w))
        best = cost if best is None else min(best, cost)
    return best


@pytest.mark.parametrize("margin", [0.0, 0.1, 0.3])
def test_repair_is_allowed_and_optimal(results, margin):
    _, result, _ = results
    rng = np.random.default_rng(int(margin * 10))
    X = edge_states(result, rng, 12)
    for row in X:
        state = dict(zip(PARAMETERS, map(int, row)))
        ans = query(result, state, repair=True, margin=margin)
        if ans["allowed"]:
            assert "repair" in ans and ans["repair"] == []
            continue
        fixed = {p: int(round(v * 1000)) for p, v in ans["repair_state"].items()}
        assert query(result, fixed)["allowed_by"] == ["safe_box"]
        sb_cost = brute_force_repair(result, state, margin)
        v = np.array([state[p] for p in PARAMETERS])
        lim = np.asarray(result.safe_model().limits)
        w = np.maximum(1, 10000 // (lim[:, 1] - lim[:, 0]))
        moved = np.array([fixed[p] for p in PARAMETERS])
        assert int(np.sum(np.abs(moved - np.clip(v, lim[:, 0], lim[:, 1])) * w)) == sb_cost


def test_allowed_cli_repair_prints_moves(results):
    _, result, lp = results
    proc = cli("allowed", lp, "--state", "x=0.44,z=0.82", "--repair", "--margin", "0.2")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("REFUSED release(die, table) (mode safe)")
    assert re.search(r"^    move x from 0\.440 to 0\.\d{3}$", proc.stdout, re.M), proc.stdout
    assert "why not:" in proc.stdout
    proc = cli("allowed", lp, "--state", "x=0.44,z=0.82", "--repair", "--mode", "paper")
    assert proc.returncode == 0 and "(mode paper)" in proc.stdout.splitlines()[0]


def test_plain_clingo_repair_file(results, tmp_path):
    _, result, lp = results
    cand = tmp_path / "c.lp"
    cand.write_text(f"release_state({KEY},x,440). release_state({KEY},z,820).")
    proc = subprocess.run([sys.executable, "-m", "clingo", "logic/allowed.lp",
                           "logic/repair.lp", str(lp), str(cand), "--quiet=1"],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode in (0, 30), proc.stderr
    assert re.search(rf"repair\({KEY},x,-?\d+\)", proc.stdout)
    assert "OPTIMUM FOUND" in proc.stdout


# ------------------------------------------------------- results JSON
def test_loaded_results_give_back_the_fitted_classifier(results):
    model, result, lp = results
    again = read_results(lp)
    clf = again.classifier()
    X, _ = world(500, 7)
    assert clf.predict(X).tolist() == model.predict(X).tolist()
    assert clf.decision_function(X) == pytest.approx(model.decision_function(X))
    a, b = clf.suggest(), model.suggest()
    assert a.sval.tolist() == pytest.approx(b.sval.tolist())
    assert a.worst_bins.tolist() == b.worst_bins.tolist()
    assert again.safe_model().predict(X).tolist() == result.safe_model().predict(X).tolist()


@pytest.mark.parametrize("edit, word", [
    (lambda m: m["strengths"][0].__setitem__(0, float("nan")), "strength"),
    (lambda m: m.__setitem__("unit_scale", 0), "unit_scale"),
    (lambda m: m["edges"][2].__setitem__(1, "0.5"), "edge"),
    (lambda m: m["edges"][0].__setitem__(0, -1e12), "32-bit"),
    (lambda m: m["safe"].__setitem__("target", 2), "target"),
    (lambda m: m["safe"]["boxes"][0][0].__setitem__(0, 0.5), "safe.boxes"),
])
def test_bad_results_json_exit_2(results, tmp_path, edit, word):
    _, _, lp = results
    doc = json.loads(lp.with_suffix(".json").read_text())
    edit(doc["model"])
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    proc = cli("allowed", bad, "--state", "x=0")
    assert proc.returncode == 2 and word in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("args, word", [
    (["--state", "x=1e400"], "1E+400"),
    (["--state", "x=4294967.396"], "4294967.396"),
    (["--state", "x=2147483.647"], "2147483.647"),
    (["--state", "speed=1"], "speed"),
    (["--state", "x=0", "-c", "sval_tol_mmm=5"], "sval_tol_mmm"),
    (["--state", "x=0", "-c", "allowed_mode=careful"], "careful"),
    (["--state", "x=0", "-c", "sval_tol_mm=paper"], "integer"),
    (["--state", "x=0", "-c", "sval_tol_mm=3000000000"], "32-bit"),
    (["--state", "x=0", "--margin", "0.2"], "--repair"),
    (["--state", "x=0", "--mode", "safe", "-c", "allowed_mode=paper"], "contradicts"),
])
def test_allowed_bad_input_exit_2(results, args, word):
    _, _, lp = results
    proc = cli("allowed", lp, *args)
    assert proc.returncode == 2 and word in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_not_a_results_file_exit_2(tmp_path):
    junk = tmp_path / "junk.json"
    junk.write_text("[1, 2]")
    proc = cli("allowed", junk, "--state", "x=0")
    assert proc.returncode == 2 and "junk.json" in proc.stderr


def test_symbolic_const_accepted(results):
    _, _, lp = results
    proc = cli("allowed", lp, "--state", "x=0,z=0.82", "-c", "allowed_mode=paper",
               "-c", "sval_tol_mm=5")
    assert proc.returncode == 0 and "(mode paper)" in proc.stdout, proc.stderr


def test_results_without_box_model_allow_nothing_by_default(results):
    model, result, _ = results
    bare = NBinsResult.from_model(model, PARAMETERS, "release", "die", "table")
    sval = dict(zip(PARAMETERS, bare.int_sval()))
    ans = query(bare, sval)
    assert not ans["allowed"] and ans["why_not"]["no_safe_model"]
    assert query(bare, sval, {"allowed_mode": "paper"})["allowed_by"][:2] == ["cond1", "cond2"]


def test_safe_boxes_round_trip(results):
    _, result, _ = results
    sb = result.safe_model()
    assert SafeBoxes.from_dict(json.loads(json.dumps(sb.to_dict())), 12) == sb


def test_calibration_aims_at_half_the_failure_rate(results):
    from qsrsim.learn.box_fit import calibration_aim
    assert calibration_aim(0.99) == pytest.approx(0.995)
    assert calibration_aim(0.9) == pytest.approx(0.95)
    _, result, _ = results
    cal = result.safe_model().calibration
    assert cal["aim"] == pytest.approx(0.995) and cal["lower"] >= 0.995
    # the same data calibrated at a looser aim admits at least as many releases
    X, y = world(3000, 1)
    Xc, yc = world(3000, 2)
    loose = fit_safe_boxes(X, y, LIM_INT, Xc, yc, target=0.98)
    assert loose.calibration["allowed"] >= cal["allowed"]


# ----------------------------------------------------------------------
# outside_box/5 grounds only the ends that cut into a feature's range:
# it must decide as comparing every value with every end

BOX_FEATURES = ("x", "y", "td_x", "wild")     # wild: a feature with no range
BOX_RANGES = {"x": (-100, 100), "y": (0, 50), "td_x": (-30, 30)}


@st.composite
def box_worlds(draw):
    """Ranges (x, y as step-2 limits, td_x as a touchdown feature range),
    boxes whose ends lie inside, at or beyond the ranges, and candidates
    with values inside and outside, missing ones and second values."""
    end = st.integers(-140, 140)
    boxes = []
    for _ in range(draw(st.integers(1, 5))):
        box = {}
        for f in BOX_FEATURES:
            if draw(st.booleans()) or f not in BOX_RANGES:
                lo, hi = BOX_RANGES.get(f, (-60, 60))
                lo = draw(st.sampled_from([lo, lo - 5, lo + 7])) if draw(st.booleans()) \
                    else draw(end)
                hi = draw(st.sampled_from([hi, hi + 3, hi - 9])) if draw(st.booleans()) \
                    else draw(end)
                box[f] = (lo, hi)
        boxes.append(box)
    cands = []
    for _ in range(draw(st.integers(1, 6))):
        values = {}
        for f in BOX_FEATURES:
            k = draw(st.sampled_from([0, 1, 1, 1, 2]))
            values[f] = draw(st.lists(end, min_size=k, max_size=k))
        cands.append(values)
    return boxes, cands


def _box_world_facts(boxes, cands, index_facts=()):
    """The facts of a box world (``index_facts`` with ``KEY`` for the key)."""
    a = "release,die,table"
    facts = [f"safe_limit({a},{f},{lo},{hi})." for f, (lo, hi) in BOX_RANGES.items()
             if f != "td_x"]
    facts.append(f"safe_feature_limit({a},td_x,{BOX_RANGES['td_x'][0]},{BOX_RANGES['td_x'][1]}).")
    for b, box in enumerate(boxes, 1):
        facts.append(f"box_score({a},{b},0,0,0).")
        facts += [f"box({a},{b},{f},{lo},{hi})." for f, (lo, hi) in box.items()]
    for k, values in enumerate(cands):
        facts.append(f"candidate({k},{a}).")
        facts += [f"feature_value({k},{a},{f},{v})." for f, vs in values.items() for v in vs]
    facts += [f.replace("KEY", a) for f in index_facts]
    return "\n".join(facts)


def _naive_outside(box, values):
    return any(v < box[f][0] or v > box[f][1] for f in box for v in values[f])


@given(box_worlds())
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_outside_box_decides_as_every_value_against_every_end(world):
    boxes, cands = world
    shown = solve([logic_file("safe_boxes.lp")], _box_world_facts(boxes, cands),
                  extra_text="#show outside_box/5. #show in_box/5.")
    got_out = {(s.arguments[0].number, s.arguments[4].number)
               for s in atoms(shown, "outside_box", 5)}
    got_in = {(s.arguments[0].number, s.arguments[4].number) for s in atoms(shown, "in_box", 5)}
    want_out = {(k, b) for k, values in enumerate(cands) for b, box in enumerate(boxes, 1)
                if _naive_outside(box, values)}
    every = {(k, b) for k in range(len(cands)) for b in range(1, len(boxes) + 1)}
    assert got_out == want_out
    assert got_in == every - want_out


# the search tree over the boxes (box_split/8, box_bucket/5) narrows which
# boxes a candidate is compared with; a sound tree must give the same
# in_box atoms, and any other one must be noticed (index_gap) and ignored

WIDE = 10 ** 6     # the ends of a feature a box does not bound


def _in_box_atoms(boxes, cands, index_facts=()):
    shown = solve([logic_file("safe_boxes.lp")], _box_world_facts(boxes, cands, index_facts),
                  extra_text="#show in_box/5. #show index_gap/3. #show use_index/3.")
    got = {(s.arguments[0].number, s.arguments[4].number) for s in atoms(shown, "in_box", 5)}
    return got, bool(atoms(shown, "index_gap", 3)), bool(atoms(shown, "use_index", 3))


def _naive_in(boxes, cands):
    return {(k, b) for k, values in enumerate(cands) for b, box in enumerate(boxes, 1)
            if not _naive_outside(box, values)}


def _index_facts(boxes):
    from qsrsim.learn.box_index import box_index
    B = np.array([[box.get(f, (-WIDE, WIDE)) for f in BOX_FEATURES] for box in boxes])
    splits, buckets = box_index(B)
    return ([f"box_split(KEY,{n},{BOX_FEATURES[f]},{c},{lo},{hi})." for n, f, c, lo, hi in splits]
            + [f"box_bucket(KEY,{n},{b + 1})." for n, b in buckets])


@given(box_worlds())
@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_the_boxes_search_tree_gives_the_same_boxes_as_comparing_with_all(world):
    boxes, cands = world
    index = _index_facts(boxes)
    got, gap, used = _in_box_atoms(boxes, cands, index)
    assert not gap and used
    assert got == _naive_in(boxes, cands)


@st.composite
def any_index(draw, n_boxes):
    """A search tree as a user might write one: random cuts and children
    (cycles, missing nodes) and leaves listing random boxes."""
    facts = []
    for n in range(1, draw(st.integers(1, 6)) + 1):
        if draw(st.booleans()):
            f = draw(st.sampled_from(BOX_FEATURES))
            c = draw(st.integers(-140, 140))
            left, right = draw(st.integers(1, 8)), draw(st.integers(1, 8))
            facts.append(f"box_split(KEY,{n},{f},{c},{left},{right}).")
        else:
            for b in draw(st.sets(st.integers(1, n_boxes))):
                facts.append(f"box_bucket(KEY,{n},{b}).")
    return facts


@given(st.data())
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_a_search_tree_that_misses_a_box_is_not_used(data):
    boxes, cands = data.draw(box_worlds())
    index = data.draw(any_index(len(boxes)))
    got, gap, used = _in_box_atoms(boxes, cands, index)
    assert got == _naive_in(boxes, cands)
    assert used == (bool(index) and not gap)


def test_a_search_tree_missing_one_listing_falls_back_to_every_box():
    boxes = [{"x": (-100, 0)}, {"x": (1, 100)}]
    cands = [{"x": [-50], "y": [10], "td_x": [0], "wild": []},
             {"x": [50], "y": [10], "td_x": [0], "wild": []}]
    sound = ["box_split(KEY,1,x,0,2,3).", "box_bucket(KEY,2,1).", "box_bucket(KEY,3,2)."]
    assert _in_box_atoms(boxes, cands, sound) == ({(0, 1), (1, 2)}, False, True)
    # box 2 reaches leaf 2 too if its lower end moves below the cut
    boxes[1] = {"x": (-10, 100)}
    got, gap, used = _in_box_atoms(boxes, cands, sound)
    assert gap and not used
    assert got == {(0, 1), (1, 2)} == _naive_in(boxes, cands)
    cands[0]["x"] = [-5]               # now in both boxes: only every-box comparison sees it
    assert _in_box_atoms(boxes, cands, sound)[0] == {(0, 1), (0, 2), (1, 2)}


def test_the_results_carry_a_sound_search_tree_of_their_boxes():
    from qsrsim.learn.box_index import box_index
    rng = np.random.default_rng(3)
    X = uniform_mm(LIM, 3000, 5)
    y = (np.abs(X[:, 0] - X[:, 0].mean()) < 40).astype(int) | (rng.random(3000) < 0.5)
    sb = fit_safe_boxes(X, y, LIM_INT, X[:0], y[:0], min_samples_leaf=10)
    assert len(sb.boxes) > 20
    splits, buckets = box_index(sb.boxes)
    text = sb.to_asp("release,die,table", PARAMETERS)
    assert text.count("box_split(") == len(splits) > 0
    # a tree's leaves: each box in exactly one leaf of the search tree
    assert text.count("box_bucket(") == len(buckets) == len(sb.boxes)
    assert {b for _, b in buckets} == set(range(len(sb.boxes)))
    shown = solve([logic_file("safe_boxes.lp")], text,
                  extra_text="#show index_gap/3. #show use_index/3.")
    assert atoms(shown, "use_index", 3) and not atoms(shown, "index_gap", 3)


def test_the_old_import_paths_keep_working():
    # qsrsim.learn.safe and qsrsim.learn.results re-export the moved names
    # (qsrsim.learn.safe.touchdown_margin and qsrsim.learn.results.read_results
    # and nbins_model are documented)
    from qsrsim.learn import box_fit, boxes, result_files, result_format, results, safe
    from qsrsim.world import touchdown
    assert safe.touchdown_margin is touchdown.touchdown_margin
    assert safe.SafeBoxes is boxes.SafeBoxes and safe.fit_safe_boxes is box_fit.fit_safe_boxes
    assert all(hasattr(safe, name) for name in safe.__all__)
    assert results.read_results is result_files.read_results
    assert results.nbins_model is result_format.nbins_model
    assert all(hasattr(results, name) for name in results.__all__)
