"""`qsrsim run` end to end on the die scene, and plain clingo on its results."""

import json
import subprocess
import sys

import pyarrow.parquet as pq
import pytest
from helpers import ROOT

ARTEFACTS = ["description.lp", "limits.lp", "dataset.parquet", "nbins.lp", "nbins.json",
             "domain.pddl", "problem.pddl", "rollouts.rrd", "states.png", "report.md",
             "explore.parquet", "certify.parquet", "fresh.parquet"]
RUN_ARGS = ["-n", "600", "--calibration", "1200", "--fresh-test", "600", "--jobs", "2",
            "--record", "4", "--precision", "0.97"]


@pytest.fixture(scope="module")
def die_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "die"
    r = subprocess.run([sys.executable, "-m", "qsrsim", "run",
                        str(ROOT / "scenes" / "die_table.toml"), "--out", str(out), *RUN_ARGS],
                       capture_output=True, text=True, cwd=ROOT, timeout=900)
    assert r.returncode == 0, r.stderr + r.stdout
    return out, r.stdout


def test_fresh_releases_measured_and_reported(die_run):
    out, stdout = die_run
    js = json.loads((out / "nbins.json").read_text())
    safety = js["safety"]
    assert safety["fresh"] >= 600
    assert pq.read_table(out / "fresh.parquet").num_rows >= 600
    for rule in ("safe_box", "cond1", "cond2", "cond3", "paper"):
        f = safety["rules"][rule]
        assert f["desired"] == safety["fresh_desired"]
        if f["allowed"]:
            assert f["precision_lower"] <= f["precision"] <= f["precision_upper"]
    safe = safety["rules"]["safe_box"]
    assert safe["precision"] >= 0.97 and safe["coverage"] > 0
    report = (out / "report.md").read_text()
    assert "## Allowed/3 on fresh releases" in report and "CHECK FAILED" not in report
    assert "| default (safe boxes) |" in report and "| paper mode (any of 1-3) |" in report
    assert stdout.strip().splitlines()[-1].startswith("check passed")


@pytest.mark.slow
def test_failed_check_exits_3_and_says_so(die_run, tmp_path):
    import shutil
    out, _ = die_run
    again = tmp_path / "again"
    shutil.copytree(out, again)          # the labelled data are reused, not resimulated
    args = [a if a != "0.97" else "0.9999" for a in RUN_ARGS]
    r = subprocess.run([sys.executable, "-m", "qsrsim", "run",
                        str(ROOT / "scenes" / "die_table.toml"), "--out", str(again), *args],
                       capture_output=True, text=True, cwd=ROOT, timeout=900)
    assert r.returncode == 3, r.stderr + r.stdout
    last = r.stdout.strip().splitlines()[-1]
    assert last.startswith("CHECK FAILED (exit 3)") and "nothing allowed at 0.9999" in last
    assert "best region: lower bound" in last
    assert (again / "report.md").read_text().startswith("> **CHECK FAILED**")


def test_every_artefact(die_run):
    out, stdout = die_run
    for name in ARTEFACTS:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert pq.read_table(out / "dataset.parquet").num_rows == 600
    report = (out / "report.md").read_text()
    assert "over(die,table)" in report and "on(die,table)" in report
    assert "gains the precondition `(allowed ?o ?s)`" in report
    js = json.loads((out / "nbins.json").read_text())
    assert js["object1"] == "die" and len(js["sval"]) == 12
    assert "(allowed ?o ?s)" in (out / "domain.pddl").read_text()
    assert "(allowed die table)" in (out / "problem.pddl").read_text()


def test_sval_desired_and_condition2_states_in_simulation(die_run):
    out, stdout = die_run
    report = (out / "report.md").read_text()
    assert "sVal released: **desired**" in report
    import re
    m = re.search(r"(\d+) random states inside SValLim \(Condition 2\): \*\*(\d+) desired", report)
    assert m and int(m.group(1)) == 100 and int(m.group(2)) >= 90


def _candidate(path, values):
    names = ["x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz", "wx", "wy", "wz"]
    path.write_text("".join(f"release_state(release,die,table,{p},{int(round(v * 1000))}).\n"
                            for p, v in zip(names, values)))
    return path


def test_plain_clingo_allowed_for_sval_not_worst(die_run, tmp_path):
    out, _ = die_run
    js = json.loads((out / "nbins.json").read_text())
    for which, expect in (("sval", True), ("worst", False)):
        cand = _candidate(tmp_path / f"{which}.lp", js[which])
        r = subprocess.run([sys.executable, "-m", "clingo", "logic/allowed.lp",
                            str(out / "nbins.lp"), str(cand), "-c", "allowed_mode=paper"],
                           capture_output=True, text=True, cwd=ROOT)
        assert ("allowed(release,die,table)" in r.stdout) is expect, r.stdout


def test_plan_contains_release(die_run):
    out, _ = die_run
    report = (out / "report.md").read_text()
    assert "plan `(move-above die table) ; (release die table)`" in report


def test_recording_has_the_rollouts(die_run):
    out, _ = die_run
    from helpers import read_rrd, rrd_verify
    r = rrd_verify(out / "rollouts.rrd")
    assert r.returncode == 0, r.stderr
    paths = set(read_rrd(out / "rollouts.rrd"))
    for name in ("example", "sval", "worst"):
        assert any(p.startswith(f"rollouts/{name}/") for p in paths), name
    descriptions = [p for p in paths
                    if p.startswith("rollouts/train_") and p.endswith("/description")]
    assert len(descriptions) == 4, sorted(paths)


def test_bad_out(tmp_path, cli):
    f = tmp_path / "file"
    f.write_text("x")
    r = cli("run", ROOT / "scenes" / "die_table.toml", "-n", "10", "--out", f)
    assert r.returncode == 2 and "Traceback" not in r.stderr and "--out" in r.stderr


def test_run_points_to_the_report_and_the_report_defines_its_terms(die_run):
    """Issue 15: the run's last line says to open report.md first; the report
    defines each of the paper's terms it uses in a line of its own."""
    out, stdout = die_run
    assert f"open {out / 'report.md'} first" in stdout.strip().splitlines()[-1]
    lines = (out / "report.md").read_text().splitlines()
    for term in ("sVal", "SValLim", "W_f", "NB_f", "Condition 1", "Condition 2", "Condition 3"):
        defining = [ln for ln in lines if ln.startswith(f"- **{term}**: ")]
        assert len(defining) == 1, term


# ------------------------------------------------------------ qsrsim certify
@pytest.mark.slow
def test_certify_round_trip_and_refusals(die_run, tmp_path, cli):
    """qsrsim certify on the run's region: plain clingo, qsrsim allowed and
    the Python model agree on the new results; a dataset drawn for other
    boxes, a failed region without --fresh and region data in fit are refused."""
    import re
    import shutil

    import numpy as np
    from helpers import plain_clingo_allowed

    from qsrsim.learn.result_files import read_results

    out, _ = die_run
    scene = ROOT / "scenes" / "die_table.toml"
    new = tmp_path / "cert.lp"
    r = cli("certify", out / "nbins.lp", scene, "-n", 400, "--seed", 3, "-o", new,
            "--precision", "0.97", "--jobs", 2)
    assert r.returncode == 0, r.stderr + r.stdout
    assert re.search(r"certified \d+ of \d+ candidate boxes at target 0.97", r.stdout)
    assert pq.read_table(tmp_path / "cert.certify.parquet").num_rows == 400
    res = read_results(new)
    c = res.safe["certification"]
    assert c["prefix"] >= 1 and c["attempts"] == 2 and c["alpha"] == 0.025
    assert res.safety is None                    # the run's fresh figures are dropped
    # 1200 states inside and around the limits: ASP (plain clingo) == Python
    sb = res.safe_model()
    lim = np.asarray(sb.limits)
    rng = np.random.default_rng(4)
    X = rng.integers(lim[:, 0] - 20, lim[:, 1] + 21, size=(1200, 12))
    inside = rng.integers(0, 1200, size=600)
    X[inside] = np.asarray(read_training_ints(tmp_path / "cert.certify.parquet"))[
        rng.integers(0, 400, size=600)]
    key = f"{res.action},{res.object1},{res.object2}"
    got = plain_clingo_allowed(new, X, key, "safe", tmp_path)
    expected = res.predict_safe(X).astype(bool)
    assert 50 < expected.sum() < len(X) - 50
    assert got == set(np.flatnonzero(expected).tolist())
    # qsrsim allowed names the certification of the box that admits a state
    k = int(np.flatnonzero(expected)[0])
    state = ",".join(f"{p}={v / 1000}" for p, v in zip(res.parameters, X[k]))
    a = cli("allowed", new, "--state", state)
    assert a.returncode == 0 and "certified: box" in a.stdout, a.stdout + a.stderr
    assert re.search(r"took \d+ certification releases drawn inside the candidate region, "
                     r"\d+ failed", a.stdout)

    # a dataset drawn for other boxes (round 2's straddle region) is refused
    other = tmp_path / "other.lp"
    shutil.copy(out / "explore.parquet", tmp_path / "other.certify.parquet")
    r = cli("certify", out / "nbins.lp", scene, "-n", 50, "-o", other, "--jobs", 1)
    assert r.returncode == 2 and "drawn for region" in r.stderr and "Traceback" not in r.stderr
    # an in-region dataset is no training or calibration data
    r = cli("fit", out / "dataset.parquet", "--calibration", tmp_path / "cert.certify.parquet",
            "-o", tmp_path / "fit.lp")
    assert r.returncode == 2 and "drawn inside candidate region" in r.stderr
    # -o may not be the results it reads
    r = cli("certify", new, scene, "-n", 50, "-o", new)
    assert r.returncode == 2 and "Traceback" not in r.stderr

    # a region that failed is refused without --fresh, then paid for
    failed = tmp_path / "failed.lp"
    r = cli("certify", new, scene, "-n", 60, "--seed", 5, "-o", failed, "--precision",
            "0.9999", "--jobs", 2)
    assert r.returncode == 3 and "nothing allowed at 0.9999" in r.stdout, r.stdout + r.stderr
    again = tmp_path / "again.lp"
    r = cli("certify", failed, scene, "-n", 60, "--seed", 6, "-o", again, "--jobs", 2)
    assert r.returncode == 2 and "--fresh" in r.stderr and "3 attempt(s)" in r.stderr
    r = cli("certify", failed, scene, "-n", 60, "--seed", 6, "-o", again, "--jobs", 2,
            "--fresh", "--precision", "0.9")
    assert r.returncode in (0, 3), r.stderr
    c = read_results(again).safe["certification"]
    assert c["attempts"] == 4 and c["alpha"] == pytest.approx(0.05 / 4)


def read_training_ints(path):
    import numpy as np

    from qsrsim.sample.dataset import load_training
    return np.rint(load_training(path).X * 1000).astype(np.int64)


def test_run_settings_are_one_frozen_record_behind_run_scenes_keywords():
    """run_scene keeps its keywords (the CLI, tests and README call them);
    what it hands down is one frozen RunSettings with the sampling record."""
    import dataclasses
    import inspect

    from qsrsim.pipeline.run import RunSettings, run_scene
    from qsrsim.sample.sampling import Sampling

    keywords = list(inspect.signature(run_scene).parameters)
    assert keywords == ["scene", "n", "seed", "jobs", "out", "record", "progress", "log",
                        "fresh", "precision", "n_calibration", "n_fresh", "robust_trials",
                        "executor", "budget"]
    settings = RunSettings(seed=3)
    assert isinstance(settings.sampling, Sampling) and settings.sampling.jobs == 2
    with pytest.raises(dataclasses.FrozenInstanceError):
        settings.seed = 4


def test_bad_settings_are_refused_before_anything_is_written(tmp_path):
    from qsrsim.core.errors import InputError
    from qsrsim.pipeline.run import RunSettings, check_settings

    check_settings(RunSettings(n=10))
    for bad, what in ((dict(record=-1), "--record"), (dict(robust_trials=0), "--robust-trials"),
                      (dict(precision=1.0), "--precision"), (dict(n_fresh=10), "fresh")):
        with pytest.raises(InputError, match=what):
            check_settings(RunSettings(n=10, **bad))
