"""Allowed/3 in ASP (logic/allowed.lp) against N-Bins, and the fit/allowed verbs."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest
from helpers import KEY, LIM, LIMITS, ROOT, cli, synthetic

from qsrsim import PARAMETERS
from qsrsim.core.asp import atoms, solve
from qsrsim.core.params import UNIT_SCALE
from qsrsim.core.paths import logic_file
from qsrsim.learn.asp_numbers import bin_int_bounds
from qsrsim.learn.nbins import NBinsClassifier
from qsrsim.learn.result_files import read_results, write_fitted_model
from qsrsim.learn.result_format import NBinsResult
from qsrsim.sample.dataset import rows_to_table, write_table


def write_dataset(path, X, y):
    rows = [dict(instance=i, label=int(y[i]), reason="",
                 **{p: float(X[i, j]) for j, p in enumerate(PARAMETERS)})
            for i in range(len(y))]
    meta = dict(scene="die_table.toml", seed=7, n=len(y), version="test",
                action="release", object1="die", object2="table",
                label_aspects=["p1", "p3"],
                limits={p: list(LIMITS[p]) for p in PARAMETERS})
    write_table(rows_to_table(rows, meta), path)


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    X, y = synthetic()
    model = NBinsClassifier(limits=LIM * UNIT_SCALE).fit(X * UNIT_SCALE, y)
    folder = tmp_path_factory.mktemp("results")
    lp = folder / "nbins.lp"
    result = write_fitted_model(model, PARAMETERS, "release", "die", "table", lp)
    return model, result, lp


def facts_of(state: dict) -> str:
    return "".join(f"release_state({KEY},{p},{v})." for p, v in state.items())


def ask(result, state: dict, **consts):
    consts.setdefault("allowed_mode", "paper")
    shown = solve([logic_file("allowed.lp")], facts=result.to_asp() + facts_of(state),
                  consts=consts)
    return {
        "allowed": bool(atoms(shown, "allowed", 3)),
        "by": sorted(int(s.arguments[3].name[-1]) for s in atoms(shown, "allowed_by", 4)),
        "preferred": [int(s.arguments[3].name[-1])
                      for s in atoms(shown, "preferred_condition", 4)],
        "sum": [s.arguments[3].number for s in atoms(shown, "cumulative_strength", 4)],
        "outside": sorted(s.arguments[3].name for s in atoms(shown, "outside_svallim", 4)),
        "refused": bool(atoms(shown, "refused", 3)),
    }


# ------------------------------------------------------------- the facts
def test_integer_bin_bounds_follow_ceil_convention():
    edges = [-2.5, -1.0, 0.4, 3.0]
    # bin 1: ceil(-2.5) = -2 .. ceil(-1)-1 = -2; bin 2: -1 .. 0; last: 1 .. floor(3)
    assert bin_int_bounds(edges) == [(-2, -2), (-1, 0), (1, 3)]


def test_results_round_trip_and_scale(fitted):
    model, result, lp = fitted
    again = read_results(lp)
    assert again == result
    assert read_results(lp.with_suffix(".json")) == result
    doc = json.loads(lp.with_suffix(".json").read_text())
    for key in ("action", "object1", "object2", "parameters", "sval", "sval_limits",
                "worst", "worst_limits", "weights", "n_bins", "edges", "strengths"):
        assert key in doc
    assert doc["parameters"] == list(PARAMETERS)
    sug = model.suggest()
    assert doc["sval"] == pytest.approx(sug.sval / 1000)       # SI units
    assert doc["sval_limits"] == pytest.approx(sug.sval_limits / 1000)
    s = result.strength_scale
    text = lp.read_text()
    assert f"strength_scale({KEY},{s})." in text
    peak = max(abs(v) for row in result.scaled_strengths() for v in row)
    assert sum(result.n_bins) * peak < 2 ** 31 // 4            # margin in 32 bits


def test_read_results_errors(tmp_path):
    from qsrsim.core.errors import InputError
    with pytest.raises(InputError, match="nope.json"):
        read_results(tmp_path / "nope.lp")
    bad = tmp_path / "bad.json"
    bad.write_text("{\"a\": 1}")
    with pytest.raises(InputError, match="bad.json"):
        read_results(bad)


# ------------------------------------------- Condition 3 == N-Bins predict
def batch_states(result, rng):
    """>= 1000 integer states: random, at bin edges, and out of range."""
    lo, hi = LIM[:, 0] * 1000, LIM[:, 1] * 1000
    width = hi - lo
    states = []
    for _ in range(400):                                       # random, some out of range
        states.append(np.rint(rng.uniform(lo - 0.3 * width, hi + 0.3 * width)))
    for _ in range(500):                                       # values on the edges
        v = np.rint(rng.uniform(lo, hi))
        for f in rng.choice(12, size=rng.integers(1, 13), replace=False):
            e = float(rng.choice(result.edges[f]))
            v[f] = rng.choice([math.trunc(e), math.ceil(e), math.floor(e),
                               math.ceil(e) - 1, math.floor(e) + 1])
        states.append(v)
    for _ in range(100):                                       # far out of range
        states.append(np.rint(rng.choice([-1, 1], size=12) * rng.uniform(1.5, 20, 12)
                              * np.maximum(np.abs(lo), np.abs(hi))))
    for _ in range(50):                                        # the edge bins' limits
        v = np.where(rng.random(12) < 0.5, np.ceil(lo), np.floor(hi))
        states.append(v)
    return np.array(states, dtype=np.int64)


def test_condition3_agrees_with_predict_in_one_grounding(fitted):
    model, result, _ = fitted
    rng = np.random.default_rng(11)
    S = batch_states(result, rng)
    assert len(S) >= 1000
    omit = rng.random(S.shape) < 0.05           # omitted parameters count as 0
    lines = []
    for k, row in enumerate(S):
        for f, p in enumerate(PARAMETERS):
            if not omit[k, f]:
                lines.append(f"candidate_state({k},{KEY},{p},{int(row[f])}).")
    shown = solve([logic_file("allowed.lp")], facts=result.to_asp() + "\n".join(lines))
    X = np.where(omit, 0, S).astype(float)
    expected = model.predict(X)
    cond3 = {s.arguments[0].number for s in atoms(shown, "candidate_condition", 5)
             if s.arguments[4].name == "cond3"}
    got = np.array([1 if k in cond3 else 0 for k in range(len(S))])
    assert 0 < expected.sum() < len(S)          # both answers occur
    assert got.tolist() == expected.tolist()
    sums = {s.arguments[0].number: s.arguments[4].number
            for s in atoms(shown, "candidate_cumulative_strength", 5)}
    assert len(sums) == len(S)
    asp_cs = np.array([sums[k] for k in range(len(S))]) / (
        result.strength_scale * sum(result.n_bins))
    assert asp_cs == pytest.approx(model.decision_function(X),
                                   abs=1 / result.strength_scale)
    # the bins ASP picked are exactly the bins of Python
    assert result.cumulative_strength(X) == pytest.approx(model.decision_function(X))


# ------------------------------------------------------- Conditions 1, 2
def test_conditions_batch_agrees_with_single_queries(fitted):
    from qsrsim.allow.query import conditions_batch, query
    _, result, _ = fitted
    rng = np.random.default_rng(11)
    lims = np.array(result.int_svallim(), dtype=float)
    states = [dict(zip(PARAMETERS, map(int, np.rint(row))))
              for row in batch_states(result, rng)[:120]]
    states += [dict(zip(PARAMETERS,
                        map(int, np.rint(lims[:, 0] + rng.random(12) * (lims[:, 1] - lims[:, 0])))))
               for _ in range(30)]                         # inside SValLim: Condition 2
    states.append(dict(zip(PARAMETERS, result.int_sval())))  # Condition 1
    batch = conditions_batch(result, states)
    assert batch == [[int(c[-1]) for c in query(result, s)["conditions"]] for s in states]
    assert {(1, 2, 3), ()} <= {tuple(c) for c in batch} and any(2 in c for c in batch)


def test_sval_allowed_by_condition_1(fitted):
    _, result, _ = fitted
    sval = dict(zip(PARAMETERS, result.int_sval()))
    ans = ask(result, sval)
    assert ans["allowed"] and not ans["refused"]
    assert ans["by"][:2] == [1, 2] and ans["preferred"] == [1]
    assert ans["outside"] == []
    # within the tolerance (1 unit) still Condition 1; beyond it not
    assert 1 in ask(result, {**sval, "x": sval["x"] + 1})["by"]
    assert 1 not in ask(result, {**sval, "x": sval["x"] + 2})["by"]
    assert 1 in ask(result, {**sval, "x": sval["x"] + 2}, sval_tol_mm=2)["by"]


def test_inside_svallim_not_at_sval_is_condition_2(fitted):
    _, result, _ = fitted
    sval = dict(zip(PARAMETERS, result.int_sval()))
    lims = dict(zip(PARAMETERS, result.int_svallim()))
    state = dict(sval)
    for p in ("x", "yaw", "vz"):                 # move to the bin's far end
        lo, hi = lims[p]
        state[p] = lo if sval[p] - lo > hi - sval[p] else hi
        assert abs(state[p] - sval[p]) > 1
    ans = ask(result, state)
    assert ans["allowed"] and 1 not in ans["by"] and 2 in ans["by"]
    assert ans["preferred"] == [2]
    # one unit past SValLim: Condition 2 fails and says which parameter
    lo, hi = lims["x"]
    out = ask(result, {**state, "x": hi + 1})
    assert 2 not in out["by"] and out["outside"] == ["x"]


def test_worst_state_refused(fitted):
    model, result, _ = fitted
    worst = dict(zip(PARAMETERS, result.int_worst()))
    ans = ask(result, worst)
    assert not ans["allowed"] and ans["refused"]
    assert ans["by"] == [] and ans["preferred"] == []
    assert ans["sum"][0] < 0
    assert set(ans["outside"]) >= {"x", "y"}
    assert model.predict([result.int_worst()])[0] == 0


def test_missing_parameters_count_as_zero(fitted):
    _, result, _ = fitted
    part = {"x": 120, "y": -30, "z": 860}
    full = {p: part.get(p, 0) for p in PARAMETERS}
    assert ask(result, part) == ask(result, full)


def test_malformed_candidates_not_allowed(fitted):
    _, result, _ = fitted
    sval = dict(zip(PARAMETERS, result.int_sval()))
    text = result.to_asp() + facts_of(sval)
    shown = solve([logic_file("allowed.lp")], facts=text + f"release_state({KEY},speed,3).")
    assert not atoms(shown, "allowed", 3)
    assert atoms(shown, "unknown_parameter", 4)
    shown = solve([logic_file("allowed.lp")],
                  facts=text + f"release_state({KEY},x,{sval['x'] + 500}).")
    assert not atoms(shown, "allowed", 3)
    assert [str(s) for s in atoms(shown, "conflicting_value", 4)] == [
        f"conflicting_value({KEY},x)"]


def test_clingo_command_line(fitted, tmp_path):
    _, result, lp = fitted

    def run(state):
        cand = tmp_path / "candidate.lp"
        cand.write_text("\n".join(f"release_state({KEY},{p},{v})." for p, v in state.items()))
        proc = subprocess.run([sys.executable, "-m", "clingo", "logic/allowed.lp",
                               str(lp), str(cand), "-c", "allowed_mode=paper"], cwd=ROOT,
                              capture_output=True, text=True, timeout=60)
        assert proc.returncode in (0, 10, 30), proc.stderr
        assert "info" not in proc.stderr and "error" not in proc.stderr, proc.stderr
        return proc.stdout

    good = run(dict(zip(PARAMETERS, result.int_sval())))
    assert re.search(r"(^|\s)allowed\(release,die,table\)(\s|$)", good)
    assert "preferred_condition(release,die,table,cond1)" in good
    assert "allowed_by(release,die,table,cond2)" in good
    bad = run(dict(zip(PARAMETERS, result.int_worst())))
    assert not re.search(r"(^|\s)allowed\(release,die,table\)(\s|$)", bad)
    assert "refused(release,die,table)" in bad


# --------------------------------------------------------------- the CLI
@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    path = tmp_path_factory.mktemp("data") / "die_table.parquet"
    X, y = synthetic(n=1200, seed=3)
    write_dataset(path, X, y)
    return path


@pytest.fixture(scope="module")
def fitted_cli(dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "nbins.lp"
    proc = cli("fit", dataset, "-o", out)
    assert proc.returncode == 0, proc.stderr
    return out, proc.stdout


def test_fit_cli_prints_table_and_writes_twins(fitted_cli):
    out, stdout = fitted_cli
    for p in PARAMETERS:
        assert re.search(rf"^{p}\s", stdout, re.M)
    assert "sVal" in stdout and "SValLim" in stdout and "worst" in stdout
    doc = json.loads(out.with_suffix(".json").read_text())
    assert doc["action"] == "release" and doc["object2"] == "table"
    assert len(doc["n_bins"]) == 12 and max(doc["n_bins"]) == 25
    assert "nbins_model(release,die,table)." in out.read_text()


def test_allowed_cli_sval_and_worst(fitted_cli, capsys):
    out, _ = fitted_cli
    doc = json.loads(out.with_suffix(".json").read_text())
    res = NBinsResult.from_json(out.with_suffix(".json").read_text())
    sval = ",".join(f"{p}={v / 1000}" for p, v in zip(PARAMETERS, res.int_sval()))
    proc = cli("allowed", out, "--state", sval, "--mode", "paper")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("ALLOWED") and "allowed_by cond1, cond2, cond3" in proc.stdout
    assert "preferred (strictest) condition: cond1" in proc.stdout
    worst = ",".join(f"{p}={v}" for p, v in zip(PARAMETERS, doc["worst"]))
    from qsrsim.cli import main
    assert main(["allowed", str(out), "--state", worst, "-c", "allowed_mode=paper"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("REFUSED")
    assert "outside SValLim" in text and re.search(r"^\s+x = ", text, re.M)
    assert main(["allowed", str(out.with_suffix(".json")), "--state", worst,
                 "--check", "--json", "--mode", "paper"]) == 3
    ans = json.loads(capsys.readouterr().out)
    assert ans["allowed"] is False and ans["conditions"] == []
    assert ans["cumulative_strength"] < 0 and "x" in ans["outside_svallim"]


def in_process(capsys, *args):
    """``qsrsim ARGS`` through :func:`qsrsim.cli.main` (same code, no new process)."""
    from qsrsim.cli import main
    code = main([str(a) for a in args])
    return code, capsys.readouterr().err


@pytest.mark.parametrize("state, word", [
    ("x0.1", "malformed"), ("x=0.1,speed=2", "speed"), ("x=0.1,x=0.2", "twice"),
    ("x=abc", "abc"), ("y=nan", "finite"), ("x=0.1,", "malformed"),
])
def test_allowed_bad_state(fitted_cli, capsys, state, word):
    out, _ = fitted_cli
    code, err = in_process(capsys, "allowed", out, "--state", state)
    assert code == 2 and word in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_allowed_cli_bad_input_subprocess(fitted_cli, tmp_path):
    out, _ = fitted_cli
    for args, word in (([tmp_path / "none.lp", "--state", "x=0"], "none.json"),):
        proc = cli("allowed", *args)
        assert proc.returncode == 2 and word in proc.stderr
        assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_fit_cli_bad_input_keeps_old_results(fitted_cli, tmp_path, capsys):
    out, _ = fitted_cli
    before = (out.read_bytes(), out.with_suffix(".json").read_bytes())
    X, y = synthetic(n=50)
    single = tmp_path / "single.parquet"
    write_dataset(single, X, np.ones(50, dtype=int))
    notdata = tmp_path / "notdata.parquet"
    notdata.write_text("hello")
    proc = cli("fit", single, "-o", out)
    assert proc.returncode == 2 and "one class" in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    for args, word in (([notdata, "-o", out], "notdata"),
                       ([tmp_path / "missing", "-o", out], "missing"),
                       ([dataset_path(tmp_path), "-o", tmp_path / "no" / "dir.lp"], "dir.lp")):
        code, err = in_process(capsys, "fit", *args)
        assert code == 2 and word in err, err
        assert len(err.strip().splitlines()) == 1
    assert (out.read_bytes(), out.with_suffix(".json").read_bytes()) == before


def dataset_path(folder):
    path = folder / "small.parquet"
    X, y = synthetic(n=200)
    write_dataset(path, X, y)
    return path


def test_fit_unwritable_output_leaves_nothing(tmp_path, capsys):
    data = dataset_path(tmp_path)
    (tmp_path / "nbins.lp").mkdir()                 # the target is a folder
    (tmp_path / "nbins.json").write_text("old")
    code, err = in_process(capsys, "fit", data, "-o", tmp_path / "nbins.lp")
    assert code == 2 and "cannot write" in err and "nbins.lp" in err
    assert (tmp_path / "nbins.json").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["nbins.json", "nbins.lp",
                                                           "small.parquet"]
