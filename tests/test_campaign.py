"""``qsrsim campaign``: three scenes into one knowledge base, resumed after a
kill, duplicate pairs refused."""

import os
import re
import signal
import subprocess
import sys
import time

import pddl
import pyarrow.parquet as pq
import pytest
from conftest import ROOT, SCENES, run_cli

from qsrsim.learn.results import read_results

PAIRS = ("release-die-table", "release-carton-table", "release-ball-basket")


def _catalog(tmp_path, names, extra=""):
    cat = tmp_path / "catalog.toml"
    files = ", ".join(f'"{os.path.relpath(SCENES / n, tmp_path)}"' for n in names)
    cat.write_text(f"scenes = [{files}]\n{extra}")
    return cat


def test_duplicate_pair_refused_naming_both_files(tmp_path):
    cat = _catalog(tmp_path, ["die_table.toml", "carton_table.toml", "die_halfround.toml"])
    r = run_cli("campaign", cat, "--out", tmp_path / "out")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "die_table.toml" in r.stderr and "die_halfround.toml" in r.stderr
    assert "release(die, table)" in r.stderr and not (tmp_path / "out").exists()


@pytest.mark.parametrize("text,words", [
    ('scenes = []\n', "scenes"),
    ('scenes = ["die_table.toml"]\nsize = 3\n', "size: unknown key"),
    ('scenes = ["die_table.toml"]\nn = 0\n', "n: expected an integer >= 1"),
    ('scenes = ["nowhere.toml"]\n', "nowhere.toml"),
])
def test_bad_catalog_is_one_line(tmp_path, text, words):
    cat = tmp_path / "c.toml"
    cat.write_text(text.replace("die_table.toml", str(SCENES / "die_table.toml")))
    r = run_cli("campaign", cat, "--out", tmp_path / "out")
    assert r.returncode == 2 and words in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_campaign_resumes_and_kb_answers_every_pair(tmp_path):
    n = 600
    cat = _catalog(tmp_path, ["die_table.toml", "carton_table.toml", "ball_basket.toml"],
                   f"n = {n}\nseed = 1\n")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "qsrsim", "campaign", str(cat), "--out", str(out),
           "--jobs", "2"]
    p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         start_new_session=True)
    deadline = time.time() + 300
    while time.time() < deadline and not list(out.glob("*/dataset.parquet.parts/part-*")):
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    finished = sum(pq.read_table(f).num_rows
                   for f in out.glob("*/dataset.parquet.parts/part-*.parquet"))
    assert 0 < finished < 3 * n and not (out / "kb.lp").exists()

    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert f"[2] {3 * n - finished} instances of 3 pair(s)" in r.stdout  # nothing redone
    assert "3 pair(s), 3 run now" in r.stdout
    for pair in PAIRS:
        t = pq.read_table(out / pair / "dataset.parquet")
        assert t.column("instance").to_pylist() == list(range(n))
        assert (out / pair / "report.md").exists()

    # kb.lp: one plain clingo call answers allowed/3 for the sVal of every pair
    cands = []
    for pair in PAIRS:
        res = read_results(out / pair / "nbins.json")
        cands += [f"release_state({res.action},{res.object1},{res.object2},{p},{v})."
                  for p, v in zip(res.parameters, res.int_sval())]
    (tmp_path / "cand.lp").write_text("\n".join(cands) + "\n")
    # the paper's mode: with 600 releases the safe default may allow nothing
    # for a pair (issue 12), while sVal always satisfies Conditions 1 and 2
    q = subprocess.run([sys.executable, "-m", "clingo", str(ROOT / "logic" / "allowed.lp"),
                        str(out / "kb.lp"), str(tmp_path / "cand.lp"),
                        "-c", "allowed_mode=paper"],
                       capture_output=True, text=True)
    allowed = set(re.findall(r"\ballowed\((\w+),(\w+),(\w+)\)", q.stdout))
    assert allowed == {("release", "die", "table"), ("release", "carton", "table"),
                       ("release", "ball", "basket")}, q.stdout
    domain = pddl.parse_domain(out / "domain.pddl")
    release = next(a for a in domain.actions if a.name == "release")
    assert "allowed" in str(release.precondition)
    problem = pddl.parse_problem(out / "problem.pddl")
    facts = {str(f) for f in problem.init}
    # the problem lists (allowed o1 o2) for the pairs whose sVal the default
    # allowed/3 allows; with 600 releases that is the die's at least
    assert "(allowed die table)" in facts
    assert {f for f in facts if f.startswith("(allowed ")} <= {
        "(allowed die table)", "(allowed carton table)", "(allowed ball basket)"}
    md = (out / "campaign.md").read_text()
    assert all(f"[{pair}]" in md for pair in PAIRS)

    # a third run: every pair is finished, nothing is touched
    stamps = {f: f.stat().st_mtime_ns for pair in PAIRS
              for f in (out / pair / "dataset.parquet", out / pair / "nbins.lp")}
    r = run_cli("campaign", cat, "--out", out, "--jobs", 2)
    assert r.returncode == 0 and "3 pair(s), 0 run now" in r.stdout, r.stderr
    assert r.stdout.count("already done") == 3
    assert {f: f.stat().st_mtime_ns for f in stamps} == stamps
