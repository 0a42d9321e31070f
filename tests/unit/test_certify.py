"""Certification of the candidate region (qsrsim.learn.certify): exact
bounds worked by hand, the fixed-sequence test, draws inside a region, and
the guarantee of the whole procedure on a known success function (the
procedure and the stages that ``qsrsim run`` runs)."""

from __future__ import annotations

import math
import multiprocessing as mp

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qsrsim.learn import certify as C
from qsrsim.learn.box_fit import fit_safe_boxes
from qsrsim.learn.boxes import SafeBoxes
from qsrsim.learn.certify import planning
from qsrsim.pipeline.stages import run_seeds
from qsrsim.world.touchdown import touchdown


# ---------------------------------------------------------------- bounds
def test_clopper_pearson_worked_by_hand():
    # n successes of n: P(Bin(n, p) >= n) = p**n = alpha at the bound
    for n in (1, 10, 299, 1000):
        assert C.cp_lower(n, n) == pytest.approx(0.05 ** (1 / n), rel=1e-12)
        assert C.cp_upper(0, n) == pytest.approx(1 - 0.05 ** (1 / n), rel=1e-12)
    assert C.cp_lower(0, 50) == 0.0 and C.cp_upper(50, 50) == 1.0
    assert C.cp_lower(5, 0) == 0.0 and C.cp_upper(0, 0) == 1.0
    # one failure in 2: P(Bin(2, p) >= 1) = 1 - (1 - p)**2 = 0.05
    assert C.cp_lower(1, 2) == pytest.approx(1 - math.sqrt(0.95), rel=1e-12)


def test_draws_needed_are_the_issues_figures():
    assert [C.draws_needed(0.99, 0.05, f) for f in (0, 1, 2)] == [299, 473, 628]
    assert [C.draws_needed(0.995, 0.05, f) for f in (0, 1, 2)] == [598, 947, 1258]
    for t, f in ((0.99, 1), (0.95, 3)):
        n = C.draws_needed(t, 0.05, f)
        assert C.cp_lower(n - f, n) >= t > C.cp_lower(n - 1 - f, n - 1)


def test_fixed_sequence_worked_by_hand():
    draws, desired = [300, 200, 100], [300, 199, 80]
    k, tests = C.fixed_sequence(draws, desired, 1, 0.99)
    # 300/300 (0.99006), 499/500 (0.99055) pass; 579/600 fails: stop there
    assert k == 2 and [t["prefix"] for t in tests] == [1, 2, 3]
    assert tests[0]["lower"] == pytest.approx(0.05 ** (1 / 300))
    assert tests[1]["lower"] > 0.99 > tests[2]["lower"]
    assert C.fixed_sequence(draws, desired, 2, 0.99)[0] == 2          # start later
    assert C.fixed_sequence([200, 400], [200, 400], 1, 0.99)[0] == 0  # 200 draws: too few
    assert C.fixed_sequence([200, 400], [200, 400], 2, 0.99)[0] == 2  # tested at 600
    # nothing after the first failure counts, however good
    assert C.fixed_sequence([300, 10, 5000], [300, 5, 5000], 1, 0.99)[0] == 1


def test_max_failures_is_the_largest_count_that_passes():
    draws = np.arange(0, 2501)
    f = C.max_failures(draws, 0.99)
    assert f[298] == -1 and f[299] == 0 and f[472] == 0 and f[473] == 1 and f[628] == 2
    assert np.all(np.diff(f) >= 0)                       # more draws never pass less
    for d in (299, 300, 473, 500, 628, 1000, 1777, 2500):
        assert C.cp_lower(d - f[d], d) >= 0.99 > C.cp_lower(d - f[d] - 1, d)


def test_extend_region_weighs_a_tail_box_against_the_draws_it_takes(monkeypatch):
    order = np.array([0, 1])
    # a good first box; a second box as good: both are worth certifying
    n, k, mass = np.array([600, 600]), np.array([600, 600]), np.array([0.3, 0.3])
    J, ev = C.extend_region(order, 1, n, k, mass, 2000, 0.99)
    assert J == 2 and ev > 0.3 * 601 / 602 + 0.2       # well above the first box alone
    # a bad second box would fail its test and only thin the first box's
    # draws: the region stays one box
    J, ev = C.extend_region(order, 1, n, np.array([600, 480]), mass, 2000, 0.99)
    assert J == 1 and 0.28 < ev <= 0.3 * 601 / 602    # it passes alone nearly always
    # a huge box behind a tiny one leaves the tiny one 20 draws, too few to
    # be tested alone: the union is tested first, and it is worth it only
    # when the huge box has a chance to pass
    tiny_huge = np.array([0.01, 0.99])
    assert C.extend_region(order, 1, n, np.array([600, 560]), tiny_huge, 2000, 0.99)[0] == 1
    assert C.extend_region(order, 1, n, np.array([600, 599]), tiny_huge, 2000, 0.99)[0] == 2
    # a gain within the simulation's noise is not worth a larger region
    near = (order, 1, np.array([600, 600]), np.array([600, 600]), np.array([0.3, 0.003]),
            2000, 0.99)
    assert C.extend_region(*near)[0] == 1
    monkeypatch.setattr(planning, "PLAN_GAIN", 0.0)
    assert C.extend_region(*near)[0] == 2
    monkeypatch.setattr(planning, "PLAN_GAIN", 0.02)
    # never fewer boxes than asked, the same answer every time
    n4, k4, m4 = np.array([400, 300, 200, 100]), np.array([399, 300, 199, 100]), np.full(4, 0.2)
    runs = {C.extend_region(np.arange(4), j, n4, k4, m4, 3000, 0.99) for j in (3, 3, 3)}
    assert len(runs) == 1 and next(iter(runs))[0] >= 3


def test_fit_beta_binomial_is_the_most_likely_prior_of_its_grid():
    from scipy.special import betaln
    k = np.array([99, 60, 40, 20, 8, 6, 4, 2])
    n = np.array([100, 60, 40, 20, 8, 6, 4, 2])
    a, b = C.fit_beta_binomial(k, n)

    def ll(A, B):
        return float((betaln(k + A, n - k + B) - betaln(A, B)).sum())
    assert a / (a + b) > 0.98 and a + b <= C.PRIOR_MAX_STRENGTH + 1e-9
    for A, B in ((a * 1.5, b), (a, b * 1.5), (a * 0.7, b * 0.7), (a * 0.9, b * 1.2)):
        if A + B <= C.PRIOR_MAX_STRENGTH:
            assert ll(A, B) <= ll(a, b) + 0.05
    # counts near 0.8 give a mean near 0.8
    a, b = C.fit_beta_binomial(np.array([16, 17, 15, 16, 40]), np.array([20, 20, 20, 20, 50]))
    assert 0.75 < a / (a + b) < 0.85


def test_box_prior_fits_each_group_and_predicts_small_boxes_from_it():
    # eight boxes pure on their growing rows: 240 scoring rows, one failure;
    # four impure ones, about 0.8 on their scoring rows
    ng = np.array([30] * 8 + [30] * 4)
    kg = np.array([30] * 8 + [27] * 4)
    n = np.array([100, 60, 40, 20, 8, 6, 4, 2, 20, 20, 20, 20])
    k = np.array([99, 60, 40, 20, 8, 6, 4, 2, 16, 17, 15, 16])
    a, b = C.box_prior(ng, kg, n, k)
    assert np.all(a[:8] == a[0]) and np.all(a[8:] == a[8])     # one prior a group
    assert (a[0], b[0]) == (C.fit_beta_binomial(k[:8], n[:8])[0], 1.0)  # failures >= 1
    assert 0.7 < a[8] / (a[8] + b[8]) < 0.9
    # a box of 4 of 4 borrows its group's rate: well above the flat 5 / 6
    p4 = (k[6] + a[6]) / (n[6] + a[6] + b[6])
    assert p4 > 0.97 > (4 + 1) / (4 + 2)
    # a large box keeps about the flat prior's caution: 99 of 100 is not
    # predicted above 0.99 + (the group's pseudo-rows) / 150
    p100 = (k[0] + a[0]) / (n[0] + a[0] + b[0])
    assert (99 + 1) / (100 + 2) < p100 < 0.995


def test_box_prior_stays_flat_for_a_group_of_too_few_boxes():
    ng, kg = np.array([30, 30, 30, 30]), np.array([30, 30, 29, 28])
    n, k = np.array([50, 40, 30, 0]), np.array([50, 40, 20, 0])
    a, b = C.box_prior(ng, kg, n, k)
    assert np.all(a == 1.0) and np.all(b == 1.0)        # two scored boxes a group


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 40), st.integers(0, 40), st.booleans()),
                min_size=1, max_size=25))
def test_box_prior_is_a_proper_beta_within_its_bounds(rows):
    n = np.array([r[0] for r in rows])
    k = np.array([min(r[1], r[0]) for r in rows])
    ng = np.full(len(rows), 10)
    kg = np.where([r[2] for r in rows], 10, 9)
    a, b = C.box_prior(ng, kg, n, k)
    assert np.all(a >= 1.0 - 1e-12) and np.all(b >= 1.0)     # at least the flat pseudo-counts
    assert np.all(a <= C.PRIOR_MAX_STRENGTH)
    assert np.all(a / (a + b) >= 0.5 - 1e-12) and np.all(a / (a + b) <= 0.999 + 1e-12)


def test_extend_region_reads_the_prior():
    # two boxes of 8 of 8 scoring rows behind a strong one: with a flat
    # prior each is predicted at 0.9 and is not worth the draws it takes;
    # with a prior fitted at 0.998 they are
    order = np.arange(3)
    n, k, mass = np.array([600, 8, 8]), np.array([600, 8, 8]), np.array([0.3, 0.15, 0.15])
    assert C.extend_region(order, 1, n, k, mass, 2000, 0.99)[0] == 1
    a, b = np.full(3, 49.9), np.full(3, 0.1)
    J, ev = C.extend_region(order, 1, n, k, mass, 2000, 0.99, a=a, b=b)
    assert J == 3 and ev > 0.5


# ---------------------------------------------------------- the region
LIM = np.array([[-500, 500]] * 12, dtype=np.int64)
LIM[2] = [100, 300]


def sample(k, seed):
    """The sampler of the synthetic tests: uniform inside LIM (SI)."""
    rng = np.random.default_rng(seed)
    lo, hi = LIM[:, 0] / 1000, LIM[:, 1] / 1000
    return lo + rng.random((k, 12)) * (hi - lo)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32), n1=st.integers(1, 300), n2=st.integers(1, 300),
       lo=st.integers(-500, 400), width=st.integers(20, 900))
def test_draws_inside_a_region_are_the_conditioned_sampler(seed, n1, n2, lo, width):
    sb = SafeBoxes(limits=LIM.tolist(), boxes=[], train_n=[], train_desired=[],
                   score_permille=[], threshold_permille=None, target=0.99)
    hi = min(lo + width, 500)
    sb.boxes = [[[-500, lo - 1]] + LIM[1:].tolist(), [[lo, hi]] + LIM[1:].tolist()]
    if hi < 500:
        sb.boxes.append([[hi + 1, 500]] + LIM[1:].tolist())
    sb.boxes = [b for b in sb.boxes if b[0][0] <= b[0][1]]
    rank = np.array([int(b[0][0] == lo) for b in sb.boxes])
    region = C.Region(sb, rank)
    a, tried = C.draw_in_region(sample, region.contains, n1, seed, 3, block=256)
    b, _ = C.draw_in_region(sample, region.contains, n2, seed, 3, block=256)
    m = min(n1, n2)
    assert len(a) == n1 and np.array_equal(a[:m], b[:m])          # row i fixed for any n
    ai = np.rint(a * 1000).astype(np.int64)
    assert region.contains(ai).all() and ((ai[:, 0] >= lo) & (ai[:, 0] <= hi)).all()
    assert tried >= n1
    # the kept candidates are exactly the in-region ones of the block stream
    cand = np.vstack([sample(256, C.block_seed(seed, 3, k)) for k in range(tried // 256)])
    kept = cand[region.contains(np.rint(cand * 1000).astype(np.int64))]
    assert np.array_equal(kept[:n1], a)


def test_peeled_region_tiles_each_box_and_orders_cores_first():
    rng = np.random.default_rng(0)
    X = rng.integers(LIM[:, 0], LIM[:, 1] + 1, size=(2000, 12))
    y = (X[:, 0] < 100).astype(int)
    sb = fit_safe_boxes(X, y, LIM, X[:0], y[:0], min_samples_leaf=25)
    rank = np.zeros(len(sb.boxes), dtype=np.int64)
    good = [b for b in range(len(sb.boxes)) if sb.boxes[b][0][1] < 100][:3]
    rank[good] = np.arange(1, len(good) + 1)
    peeled, r = C.peel_region(sb, rank)
    T = rng.integers(LIM[:, 0], LIM[:, 1] + 1, size=(20000, 12))
    old, new = sb.box_of(T), peeled.box_of(T)
    assert (new >= 0).all()
    stored = SafeBoxes.from_dict(peeled.to_dict(), 12)        # no tree: every box compared
    assert np.array_equal(stored.box_of(T), new)
    in_region = np.isin(old, good)
    assert np.array_equal(in_region, r[new] > 0)               # the region is the same set
    cores = [i for i in range(len(peeled.boxes)) if r[i] and r[i] <= len(good)]
    # cores lie strictly inside their boxes along every inner face
    for i in cores:
        parent = old[new == i][0]
        for f, (lo, hi) in enumerate(peeled.boxes[i]):
            plo, phi = sb.boxes[parent][f]
            assert plo <= lo <= hi <= phi
            if plo > LIM[f, 0] and phi - plo + 1 >= 20:
                assert lo > plo


def test_start_prefix_with_a_share_worked_by_hand():
    # masses 0.1, 0.2, 0.3, 0.4 of 1000 draws: 100, 300, 600, 1000 expected
    m = [0.1, 0.2, 0.3, 0.4]
    assert C.start_prefix(m, 1000, 0.99) == 2              # 299 draws needed
    assert C.start_prefix(m, 1000, 0.99, share=0.5) == 3   # and 500 of the 1000
    assert C.start_prefix(m, 1000, 0.99, share=0.6) == 3   # 600 expected: enough
    assert C.start_prefix(m, 1000, 0.99, share=0.61) == 4
    assert C.start_prefix([], 1000, 0.99, share=0.5) == 0


def _boosted_world(n, seed, fail_share=None):
    """Integer states over LIM; failures where x > 200 mm (or everywhere at
    ``fail_share``)."""
    rng = np.random.default_rng(seed)
    X = rng.integers(LIM[:, 0], LIM[:, 1] + 1, size=(n, 12))
    if fail_share is None:
        y = (X[:, 0] <= 200).astype(int)
    else:
        y = (rng.random(n) >= fail_share).astype(int)
    return X, y


def test_boosted_boxes_tile_the_limits_and_follow_the_score():
    X, y = _boosted_world(1500, 1)
    mc = np.rint(sample(4000, 2) * 1000).astype(np.int64)
    sb, rank, pred = C.propose_boosted(X, y, LIM, mc, 1500, 0.99)
    assert pred["proposer"] == "boosted" and pred["start_share"] == C.START_SHARE
    boxes = np.asarray(sb.boxes)
    assert len(boxes) <= C.BOOST_BOXES
    # every state of the limits lies in exactly one box, the one box_of names
    Z = np.rint(sample(3000, 3) * 1000).astype(np.int64)
    inside = (Z[:, None, :] >= boxes[None, :, :, 0]) & (Z[:, None, :] <= boxes[None, :, :, 1])
    hits = inside.all(axis=2)
    assert (hits.sum(axis=1) == 1).all()
    assert np.array_equal(np.argmax(hits, axis=1), sb.box_of(Z))
    # every box holds at least BOOST_MIN_DRAWS of the mass draws
    assert (np.bincount(sb.box_of(mc), minlength=len(boxes)) >= C.BOOST_MIN_DRAWS).all()
    # the region is a prefix 1..J; the boxes it holds lie where x <= 200 mm
    r = rank[rank > 0]
    assert sorted(r.tolist()) == list(range(1, len(r) + 1))
    region = C.Region(sb, rank)
    assert region.contains(mc).any()
    assert (mc[region.contains(mc), 0] <= 200).mean() > 0.98
    # the test starts where the region's first boxes expect half the draws
    m = np.asarray(pred["box_mass"])[region.order]
    assert pred["start"] == C.start_prefix(m, 1500, 0.99, share=C.START_SHARE)
    assert 1500 * m[:pred["start"]].sum() / m.sum() >= 0.5 * 1500
    # the same exploration gives the same region
    sb2, rank2, _ = C.propose_boosted(X, y, LIM, mc, 1500, 0.99)
    assert C.region_digest(sb, rank) == C.region_digest(sb2, rank2)


def test_boosted_region_extends_only_over_boxes_scored_at_the_target():
    # success falls from 0.9995 at x < 0 to 0.7995 at x = 500 mm: past the
    # prefix predicted to pass, the held-out rows of the union still reach
    # the target over boxes scored below it
    rng = np.random.default_rng(2)
    X = rng.integers(LIM[:, 0], LIM[:, 1] + 1, size=(3000, 12))
    y = (rng.random(3000) < np.where(X[:, 0] < 0, 0.9995, 0.9995 - 0.2 * X[:, 0] / 500)) \
        .astype(int)
    mc = np.rint(sample(4000, 2) * 1000).astype(np.int64)

    def region(floor):
        sb, rank, pred = C.propose_boosted(X, y, LIM, mc, 1500, 0.99, tail_floor=floor)
        order = C.Region(sb, rank).order
        return order, np.asarray(pred["box_score"])[order], pred

    order0, score0, pred0 = region(0.0)              # no floor: the union alone decides
    order, score, pred = region(None)                # the default: the target
    j0 = pred["planned_boxes"]
    assert pred["tail_floor"] == 0.99 and pred0["tail_floor"] == 0.0
    assert j0 == pred0["planned_boxes"] > 0
    assert (score0[j0:] < 0.99).any()                # the union's rule takes boxes below it
    assert np.array_equal(order, order0[:len(order)])  # the same order, cut shorter
    assert len(order) < len(order0)
    assert (score[j0:] >= 0.99).all()                # after the planned pass: the floor
    assert (np.diff(score0) <= 1e-12).all()          # boxes in the order of their score


def test_auto_falls_back_to_the_trees_when_boosting_predicts_no_pass():
    mc = np.rint(sample(3000, 2) * 1000).astype(np.int64)
    X, y = _boosted_world(1500, 1)
    assert C.propose(X, y, LIM, mc, 1500, 0.99, leaf_sizes=(10, 50))[2]["proposer"] == "boosted"
    # one release in ten fails wherever it starts: no prefix can pass
    X, y = _boosted_world(1500, 4, fail_share=0.1)
    sb, rank, pred = C.propose(X, y, LIM, mc, 1500, 0.99, leaf_sizes=(10, 50))
    assert pred["proposer"] == "trees"
    assert pred["candidates"][0]["proposer"] == "boosted"
    assert C.propose_boosted(X, y, LIM, mc, 1500, 0.99)[2]["planned_boxes"] == 0
    with pytest.raises(ValueError, match="proposer"):
        C.propose(X, y, LIM, mc, 1500, 0.99, proposer="forest")


# ------------------------------------------------- the guarantee (item 8)
GUARANTEE_SEEDS = 200
WRONG_SEEDS = 20
TARGET = 0.99
BUDGET = 3000
"""Each synthetic run's budget, split as ``qsrsim run`` splits it
(:func:`qsrsim.learn.certify.plan_stages`: 1500 / 500 / 1000)."""


def p_success(Xi, variant):
    """True success probability of integer states: 0.9995 inside the safe
    region, 0.9 outside (often pure in a small leaf, never safe).  The
    region is x < 100 mm and y > -200 mm (``plain``), or |td_x| < 250 mm
    (``touchdown``: where the release comes down through z = 0)."""
    if variant == "touchdown":
        inside = np.abs(touchdown(Xi, 0, 9810)[:, 0]) < 250
    else:
        inside = (Xi[:, 0] < 100) & (Xi[:, 1] > -200)
    return np.where(inside, 0.9995, 0.9)


def one_run(args):
    """One synthetic run: (true precision or None, share of the known region allowed)."""
    seed, variant, wrong = args
    rng = np.random.default_rng([seed, 99])

    def label(X):
        Xi = np.rint(X * 1000).astype(np.int64)
        return (rng.random(len(X)) < p_success(Xi, variant)).astype(float)

    o = C.explore_and_certify(sample, C.in_memory(label), LIM,
                              C.plan_stages(BUDGET, None, None),
                              run_seeds(f"guarantee-{seed}", seed), TARGET,
                              touchdown_at=(0, 9810) if variant == "touchdown" else None,
                              leaf_sizes=(10, 50), mc_draws=3000,
                              certify_on_exploration=wrong)
    big = _oracle(variant)
    allowed = o.allows(big[0], _oracle_features(o.model, variant))
    if not allowed.any():
        return None, 0.0
    known = big[1] >= TARGET
    return float(big[1][allowed].mean()), float((allowed & known).sum() / known.sum())


_ORACLE = {}
ORACLE_STATES = 50000
"""States of the oracle: a region certified at 0.99 that holds a quarter
of them has its true precision measured to within about 1e-4 (one
standard error)."""


def _oracle(variant):
    """States of the sampler (not those of any run) and their true success."""
    if variant not in _ORACLE:
        Xi = np.rint(sample(ORACLE_STATES, 123456) * 1000).astype(np.int64)
        _ORACLE[variant] = (Xi, p_success(Xi, variant))
    return _ORACLE[variant]


def _oracle_features(model, variant):
    """The oracle's states as ``model``'s boxes read them, computed once
    per feature set."""
    key = (variant, model.feature_key)
    if key not in _ORACLE:
        _ORACLE[key] = model.features(_oracle(variant)[0])
    return _ORACLE[key]


@pytest.fixture(scope="module")
def guarantee_runs():
    jobs = [(s, "plain" if s % 2 else "touchdown", False) for s in range(GUARANTEE_SEEDS)]
    jobs += [(s, "plain", True) for s in range(WRONG_SEEDS)]
    # spawned: the boosted proposal uses OpenMP (with one thread, its own
    # limit), which is not safe in a child forked after the parent used it
    with mp.get_context("spawn").Pool(2) as pool:
        out = pool.map(one_run, jobs, chunksize=4)
    return out[:GUARANTEE_SEEDS], out[GUARANTEE_SEEDS:]


@pytest.mark.slow           # a study of 220 runs (about 35 s): the whole suite runs it
def test_certified_precision_holds_in_at_least_95_percent_of_runs(guarantee_runs):
    right, _ = guarantee_runs
    below = sum(1 for prec, _ in right if prec is not None and prec < TARGET)
    # 16 is the 97.5 % quantile of Binomial(200, 0.05): a procedure whose
    # real level were 6.8 % would need 21
    assert below <= 16, below


@pytest.mark.slow           # a study of 220 runs (about 35 s): the whole suite runs it
def test_certified_regions_are_useful(guarantee_runs):
    right, _ = guarantee_runs
    useful = sum(1 for _, cov in right if cov >= 0.5)
    assert useful >= 0.8 * GUARANTEE_SEEDS, useful


@pytest.mark.slow           # a study of 220 runs (about 35 s): the whole suite runs it
def test_certifying_on_the_exploration_data_breaks_the_guarantee(guarantee_runs):
    _, wrong = guarantee_runs
    below = sum(1 for prec, _ in wrong if prec is not None and prec < TARGET)
    assert below >= 0.25 * WRONG_SEEDS, below


# ------------------------------------------- certified results in ASP
@pytest.fixture(scope="module")
def certified_results(tmp_path_factory):
    """Results whose default rule was certified (no physics: the die-like
    world of test_safe_allowed, its sampler uniform over its limits)."""
    from helpers import LIM as DIE_LIM
    from helpers import LIM_INT, world

    from qsrsim import PARAMETERS
    from qsrsim.core.params import UNIT_SCALE
    from qsrsim.learn.nbins import NBinsClassifier
    from qsrsim.learn.result_files import write_fitted_model

    def die_sample(k, seed):
        rng = np.random.default_rng(seed)
        return rng.uniform(DIE_LIM[:, 0], DIE_LIM[:, 1], size=(k, 12))

    def die_label(X):
        Xi = np.rint(X * UNIT_SCALE).astype(np.int64)
        fail = (np.abs(Xi[:, 0]) > 380) | (np.abs(Xi[:, 1]) > 200) \
            | ((Xi[:, 2] > 880) & (np.abs(Xi[:, 3]) > 120))
        return np.where(fail, 0.0, 1.0)

    o = C.explore_and_certify(die_sample, C.in_memory(die_label), LIM_INT,
                              C.plan_stages(3000, None, None), run_seeds("die", 0), 0.99,
                              leaf_sizes=(10, 50), mc_draws=3000)
    assert o.certification["prefix"] >= 1
    X, y = world(3000, 1)
    model = NBinsClassifier(limits=DIE_LIM * UNIT_SCALE, moment_scale=1e-3).fit(X, y)
    lp = tmp_path_factory.mktemp("cert") / "nbins.lp"
    result = write_fitted_model(model, PARAMETERS, "release", "die", "table", lp, safe=o.model)
    return result, lp


def test_plain_clingo_agrees_on_certified_results(certified_results, tmp_path):
    from helpers import KEY, assert_plain_clingo_agrees, edge_states
    result, lp = certified_results
    assert "safe_certified(release,die,table," in lp.read_text()
    assert "safe_threshold_permille" not in lp.read_text()
    X = edge_states(result, np.random.default_rng(8), 1200)
    assert_plain_clingo_agrees(result, lp, X, KEY, "safe", tmp_path)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_asp_agrees_with_python_on_certified_results(certified_results, seed):
    from helpers import edge_states

    from qsrsim import PARAMETERS
    from qsrsim.allow.query import allowed_batch
    result, _ = certified_results
    X = edge_states(result, np.random.default_rng(seed), 30)
    batch = allowed_batch(result, [dict(zip(PARAMETERS, map(int, r))) for r in X])
    assert [bool(b) for b in batch] == result.predict_safe(X).astype(bool).tolist()


def test_read_back_certified_results_keep_their_region(certified_results):
    from qsrsim.learn.result_files import read_results
    result, lp = certified_results
    back = read_results(lp).safe_model()
    sb = result.safe_model()
    assert back.rank == sb.rank and back.certification["prefix"] == sb.certification["prefix"]
    assert C.region_digest(back, back.rank) == sb.certification["region"]


def test_plain_clingo_agrees_on_results_keyed_by_a_plan_world(certified_results, tmp_path):
    """A pair learnt in a plan's world (issue 23) carries the world in its
    action term, release(w_<digest>): logic/allowed.lp answers it unchanged,
    plain clingo as Python, and the same facts under another world answer
    nothing for this one."""
    import dataclasses

    from helpers import assert_plain_clingo_agrees, edge_states, plain_clingo_allowed

    from qsrsim.learn.result_files import write_result
    result, _ = certified_results
    keyed = dataclasses.replace(result, action="release(w_0123456789ab)")
    lp = tmp_path / "world.lp"
    write_result(keyed, lp)
    text = lp.read_text()
    assert "safe_certified(release(w_0123456789ab),die,table," in text
    X = edge_states(keyed, np.random.default_rng(23), 600)
    assert_plain_clingo_agrees(keyed, lp, X, "release(w_0123456789ab),die,table", "safe",
                               tmp_path)
    assert plain_clingo_allowed(lp, X, "release(w_ffffffffffff),die,table", "safe",
                                tmp_path) == set()


# ------------------------------------------------ the procedure of qsrsim run
def test_run_scene_runs_the_procedure_over_plan_stages(tmp_path, monkeypatch):
    """A small real ``qsrsim run`` (run_scene -> certified_safe) reaches the
    procedure that the guarantee test runs, once, over the stages of
    plan_stages, with the run's labeller of datasets on disk and its seeds;
    what that call certified is what the run wrote."""
    import json

    from helpers import ROOT

    from qsrsim.learn.result_files import read_results
    from qsrsim.pipeline import stages as S
    from qsrsim.pipeline.run import run_scene
    from qsrsim.world.scene import load_scene

    real = C.explore_and_certify
    assert S.cert.explore_and_certify is real          # the guarantee test's function
    calls = []

    def spy(*args, **kwargs):
        out = real(*args, **kwargs)
        calls.append((args, kwargs, out))
        return out

    monkeypatch.setattr(C, "explore_and_certify", spy)
    scene = load_scene(ROOT / "scenes" / "die_table.toml")
    out = tmp_path / "die"
    run_scene(scene, n=300, budget=900, out=out, record=0, progress=False, jobs=2,
              n_fresh=600, log=lambda *a: None)
    assert len(calls) == 1
    (_, label, _, stages, seeds, target), kwargs, outcome = calls[0]
    assert stages == C.plan_stages(900, 300, None) == C.Stages(300, 150, 450)
    assert isinstance(label, S.RunLabeller) and seeds == S.run_seeds(scene.name, 0)
    assert target == 0.99 and kwargs["touchdown_at"] is not None
    assert [len(r.data.y) for r in outcome.rounds[1:]] == [
        len(read_training_rows(out / f)) for f in ("explore.parquet", "certify.parquet")]
    assert outcome.rounds[-1].source == f"certify.parquet, seed {seeds.certify}"
    safe = read_results(out / "nbins.lp").safe
    assert safe["certification"]["region"] == outcome.certification["region"]
    assert safe["certification"]["tests"] == json.loads(json.dumps(outcome.certification["tests"]))
    assert safe["calibration"]["proposal"]["stages"] == stages.as_dict()


def read_training_rows(path):
    """The usable labels of a dataset."""
    from qsrsim.sample.dataset import load_training
    return load_training(path).y
