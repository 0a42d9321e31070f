"""`qsrsim run` end to end on the die scene, and plain clingo on its results."""

import json
import subprocess
import sys

import pyarrow.parquet as pq
import pytest
from conftest import ROOT

ARTEFACTS = ["description.lp", "limits.lp", "dataset.parquet", "nbins.lp", "nbins.json",
             "domain.pddl", "problem.pddl", "rollouts.rrd", "states.png", "report.md",
             "explore.parquet", "certify.parquet", "fresh.parquet"]
RUN_ARGS = ["-n", "600", "--calibration", "1200", "--fresh-test", "600", "--jobs", "2",
            "--record", "4", "--precision", "0.97"]


@pytest.fixture(scope="module")
def die_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "die"
    r = subprocess.run([sys.executable, "-m", "qsrsim", "run", str(ROOT / "scenes" / "die_table.toml"),
                        "--out", str(out), *RUN_ARGS],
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
    from test_record import read_rrd, rrd_verify
    r = rrd_verify(out / "rollouts.rrd")
    assert r.returncode == 0, r.stderr
    paths = set(read_rrd(out / "rollouts.rrd"))
    for name in ("example", "sval", "worst"):
        assert any(p.startswith(f"rollouts/{name}/") for p in paths), name
    descriptions = [p for p in paths if p.startswith("rollouts/train_") and p.endswith("/description")]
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
