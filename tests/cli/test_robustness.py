"""Issue 13: the success rate of a release and the robust sVal."""

import json

import clingo
import numpy as np
import pytest
from helpers import SCENES
from hypothesis import given, settings
from hypothesis import strategies as st

from qsrsim.learn.result_format import NBinsResult
from qsrsim.pipeline.robustness import (
    Candidate,
    SuccessRate,
    box_centre,
    candidates,
    choose,
    margin,
)


def result_of(edges, strengths):
    n = len(edges)
    sval_bins = [int(np.argmax(s)) for s in strengths]
    return NBinsResult(
        action="release", object1="die", object2="table",
        parameters=[f"p{f}" for f in range(n)], weights=[1.0 / (f + 1) for f in range(n)],
        ranks=list(range(1, n + 1)), n_bins=[len(s) for s in strengths],
        edges=[[float(e) for e in row] for row in edges],
        strengths=[[float(s) for s in row] for row in strengths],
        sval=[(e[k] + e[k + 1]) / 2 for e, k in zip(edges, sval_bins)],
        sval_limits=[[e[k], e[k + 1]] for e, k in zip(edges, sval_bins)],
        worst=[e[0] for e in edges], worst_limits=[[e[0], e[1]] for e in edges],
        sval_bins=sval_bins, worst_bins=[0] * n)


# Worked by hand.  Terms strength * NB: a = [-20, 4, 8, -4] over 0..400 (width 400),
# b = [2, 6] over 0..100 (width 100).  From v = (250, 75): a reaches bins 3 and 1 at
# 50/400 = 0.125 (least term -4, sum -4 + 6 = 2 > 0), b reaches bin 0 only at 0.25,
# where b's limit is, so the margin is the limit's 0.25.  With b = [1, 1.5] (terms
# [2, 3]) the sum at 0.125 is -4 + 3 <= 0: margin 0.125.
A_EDGES, B_EDGES = [0, 100, 200, 300, 400], [0, 50, 100]


def test_margin_worked_examples():
    r = result_of([A_EDGES, B_EDGES], [[-5, 1, 2, -1], [1, 3]])
    assert margin(r, [250, 75]) == pytest.approx(0.25)
    r = result_of([A_EDGES, B_EDGES], [[-5, 1, 2, -1], [1, 1.5]])
    assert margin(r, [250, 75]) == pytest.approx(0.125)
    assert margin(r, [50, 75]) == 0.0          # refused itself (terms -20 + 3)
    assert margin(r, [400, 75]) == 0.0         # on a limit


@settings(max_examples=60, deadline=None)
@given(data=st.data())
def test_margin_is_the_distance_to_the_nearest_refused_state(data):
    """Brute force on the integer grid: the nearest refused state or limit."""
    edges, strengths = [], []
    for _ in range(2):
        nb = data.draw(st.integers(1, 5))
        cuts = sorted(data.draw(st.lists(st.integers(1, 39), min_size=nb - 1,
                                         max_size=nb - 1, unique=True)))
        edges.append([0, *cuts, 40])
        strengths.append(data.draw(st.lists(st.integers(-5, 5), min_size=nb, max_size=nb)))
    r = result_of(edges, strengths)
    v = [data.draw(st.integers(0, 40)), data.draw(st.integers(0, 40))]
    m = margin(r, v)
    grid = np.array([(a, b) for a in range(41) for b in range(41)], dtype=float)
    cs = r.cumulative_strength(grid)
    dist = np.max(np.abs(grid - v) / 40.0, axis=1)
    to_limit = min(min(x, 40 - x) for x in v) / 40.0
    brute = min([to_limit] + list(dist[cs <= 0]))
    # the grid's nearest refused point lies at most one unit beyond the exact infimum
    assert m <= brute + 1e-12
    assert brute <= m + 1 / 40.0 + 1e-12


def test_box_centre_is_the_middle_of_the_longest_favoured_run():
    r = result_of([A_EDGES, B_EDGES, [0, 10, 20, 30]],
                  [[-5, 1, 2, -1], [1, 3], [1, -1, 2]])
    # a: bins 1-2 (100..300) -> 200; b: both bins -> 50; c: runs of one bin each,
    # the stronger is bin 2 (20..30) -> 25
    assert box_centre(r) == [200, 50, 25]
    names = [n for n, _ in candidates(r, top_parameters=1, top_bins=2)]
    assert names[:2] == ["sval", "box"] and len(names) == len(set(names))


def rate(successes, trials=200):
    return SuccessRate(state=np.zeros(12), trials=trials, successes=successes)


def test_choose_takes_the_best_lower_bound_then_the_margin():
    cands = [Candidate("sure", [0], True, True, 0.05, rate(200)),
             Candidate("wide", [1], True, True, 0.30, rate(198)),     # level: 0.99 >= 0.981
             Candidate("worse", [2], True, True, 0.50, rate(190)),    # 0.95 < 0.981
             Candidate("refused", [3], False, True, 0.90, rate(200)),
             Candidate("untried", [4], True, True, 0.95, None)]
    assert choose(cands).name == "wide"
    cands[1] = Candidate("wide", [1], True, False, 0.30, rate(198))    # S_init differs
    assert choose(cands).name == "sure"


# ---------------------------------------------------------------- end to end

@pytest.fixture(scope="module")
def fitted_uncertain(tmp_path_factory):
    from helpers import run_cli
    d = tmp_path_factory.mktemp("robust")
    scene = SCENES / "die_table_uncertain.toml"
    r = run_cli("label", scene, "-n", "300", "--seed", "3", "--jobs", "2", "-o",
                d / "die.parquet", "--no-progress")
    assert r.returncode == 0, r.stderr
    r = run_cli("fit", d / "die.parquet", "-o", d / "die.lp")
    assert r.returncode == 0, r.stderr
    return d, scene


@pytest.mark.slow
def test_robustness_cli_pick_and_rates(fitted_uncertain, cli):
    d, scene = fitted_uncertain
    r = cli("robustness", d / "die.lp", scene, "-k", "12", "--jobs", "2", "--json")
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    assert set(got) >= {"state", "trials", "successes", "rate", "lower", "upper"}
    assert got["trials"] == 12 and 0 <= got["successes"] <= 12
    assert got["rate"] == pytest.approx(got["successes"] / 12)
    assert got["lower"] <= got["rate"] <= got["upper"]
    again = json.loads(cli("robustness", d / "die.lp", scene, "-k", "12", "--jobs", "1",
                           "--json").stdout)
    assert again == got                      # same seed, any --jobs: the same trials

    r = cli("robustness", d / "die.lp", scene, "-k", "12", "--jobs", "2", "--pick")
    assert r.returncode == 0, r.stderr
    assert "robust sVal" in r.stdout and "wrote robust_sval/5" in r.stdout
    lp = (d / "die.lp").read_text()
    doc = json.loads((d / "die.json").read_text())["robust"]
    # the facts parse with clingo beside allowed.lp and give one value per parameter
    ctl = clingo.Control(["--warn=none"])
    from qsrsim.core.paths import logic_file
    ctl.load(str(logic_file("allowed.lp")))
    ctl.add("base", [], lp + "#show robust_sval/5. #show success_permille/6.")
    ctl.ground([("base", [])])
    shown = []
    ctl.solve(on_model=lambda m: shown.extend(m.symbols(shown=True)))
    robust = {str(s.arguments[3]): s.arguments[4].number for s in shown
              if s.name == "robust_sval"}
    assert list(robust) and len(robust) == 12
    assert [robust[p] / 1000 for p in doc["parameters"]] == pytest.approx(doc["robust_sval"])
    permille = {str(s.arguments[3]): (s.arguments[4].number, s.arguments[5].number)
                for s in shown if s.name == "success_permille"}
    lo, hi = permille["robust_sval"]
    assert lo <= 1000 * doc["success"]["robust_sval"]["rate"] <= hi
    # the robust sVal is one of the candidates tried, and an allowed one
    picked = [c for c in doc["candidates"] if c["name"] == doc["picked"]][0]
    assert picked["allowed"] and picked["matches_init"] and picked["trials"] == 12
    best_lower = max(c["lower"] for c in doc["candidates"] if "lower" in c)
    assert picked["rate"] >= best_lower

    # picking again replaces the block; --state robust_sval reads it back
    r = cli("robustness", d / "die.lp", scene, "-k", "12", "--jobs", "2", "--pick")
    assert (d / "die.lp").read_text().count("robust sVal (qsrsim") == 1
    r = cli("robustness", d / "die.lp", scene, "-k", "5", "--state", "robust_sval", "--json")
    assert r.returncode == 0, r.stderr
    assert [json.loads(r.stdout)["state"][p] for p in doc["parameters"]] == \
        pytest.approx(doc["robust_sval"])


@pytest.mark.slow
def test_robustness_bad_input_exits_2(fitted_uncertain, cli, tmp_path):
    d, scene = fitted_uncertain
    cases = [
        (["-k", "0"], "-k 0"),
        (["--seed", "-3"], "--seed -3"),
        (["--state", "x=0.1,height=2"], "height"),
        ([], "no [uncertainty]"),                 # the plain die scene
    ]
    for extra, words in cases:
        target = SCENES / "die_table.toml" if not extra else scene
        r = cli("robustness", d / "die.lp", target, *extra)
        assert r.returncode == 2, (extra, r.stderr)
        assert words in r.stderr and len(r.stderr.strip().splitlines()) == 1
    r = cli("robustness", d / "die.lp", SCENES / "carton_table_uncertain.toml")
    assert r.returncode == 2 and "results are for release(die, table)" in r.stderr
    fresh = tmp_path / "fresh.lp"
    fresh.write_text((d / "die.lp").read_text())
    # results as written before the robust pick (and before results had a
    # content hash: a hashed pair edited by hand would be refused)
    (tmp_path / "fresh.json").write_text(json.dumps(
        {k: v for k, v in json.loads((d / "die.json").read_text()).items()
         if k not in ("robust", "qsrsim_sha256")}))
    r = cli("robustness", fresh, scene, "--state", "robust_sval")
    assert r.returncode == 2 and "--pick" in r.stderr


@pytest.mark.slow
def test_run_on_an_uncertain_scene_picks_and_reports(tmp_path, cli):
    out = tmp_path / "run"
    r = cli("run", SCENES / "die_table_uncertain.toml", "-n", "300", "--record", "0",
            "--robust-trials", "8", "--out", out, "--no-progress", "--jobs", "2")
    # exit 3: finished, but with 300 releases the safe allowed/3 may allow
    # nothing (issue 12); the run says so in its last line
    assert r.returncode in (0, 3), r.stderr
    if r.returncode == 3:
        assert r.stdout.strip().splitlines()[-1].startswith("CHECK FAILED")
    assert "robust sVal under uncertainty: " in r.stdout
    report = (out / "report.md").read_text()
    assert "## Robustness under the scene's uncertainty" in report
    assert "| sVal (the paper's) | " in report and "| robust sVal | " in report
    assert "robust_sval(release,die,table,x," in (out / "nbins.lp").read_text()
    doc = json.loads((out / "nbins.json").read_text())
    assert doc["robust"]["trials"] == 8
    import pyarrow.parquet as pq
    assert "friction_factor" in pq.read_schema(out / "dataset.parquet").names
