"""``qsrsim campaign``: three scenes into one knowledge base, resumed after a
kill (training, calibration and fresh datasets alike), the precision columns
from each pair's fresh releases, duplicate pairs refused."""

import json
import os
import re
import signal
import subprocess
import sys

import numpy as np
import pddl
import pyarrow.parquet as pq
import pytest
from helpers import ROOT, SCENES, run_cli, wait_until

from qsrsim.core.stats import wilson_interval
from qsrsim.learn.result_files import read_results
from qsrsim.pipeline import safety
from qsrsim.pipeline.run import DEFAULT_FRESH
from qsrsim.sample.dataset import load_training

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


def _rows(files):
    return sum(pq.read_table(f).num_rows for f in files)


def _assert_the_datasets(out, n):
    """Each pair's datasets: numbered from 0, of their sizes (the fresh
    and certification ones may be topped up), and a report."""
    for pair in PAIRS:
        # round 2 and the certification releases (n = 600: budget 1200, a
        # sixth for round 2, the rest certifies), drawn pair by pair
        for name, size in (("dataset", n), ("explore", 200), ("certify", 400),
                           ("fresh", DEFAULT_FRESH)):
            if name == "explore" and not (out / pair / "explore.parquet").exists():
                continue                      # no box could be safe: no round 2
            ids = pq.read_table(out / pair / f"{name}.parquet").column("instance").to_pylist()
            assert ids == list(range(len(ids))) and len(ids) >= size
            assert (len(ids) == size) or name in ("fresh", "certify")   # topped up
        assert (out / pair / "report.md").exists()


def _assert_the_precision_columns(out, md, failed):
    """The precision columns of ``md`` (campaign.md) are each pair's fresh
    figures, recomputed from fresh.parquet."""
    for pair in PAIRS:
        row = next(line for line in md.splitlines() if line.startswith(f"| [{pair}]"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        res = read_results(out / pair / "nbins.json")
        test = load_training(out / pair / "fresh.parquet")
        got = safety.measure(res, np.rint(test.X * res.unit_scale), test.y)["rules"]
        for cell, rule in ((cells[5], "safe_box"), (cells[7], "paper")):
            f = got[rule]
            if f["allowed"] == 0:
                assert cell == "none allowed"
                continue
            lo, hi = wilson_interval(f["allowed_desired"], f["allowed"])
            assert cell == (f"{f['allowed_desired'] / f['allowed']:.3f} "
                            f"({f['allowed_desired']}/{f['allowed']}) [{lo:.3f}, {hi:.3f}]")
        f = got["safe_box"]
        assert cells[6] == f"{f['allowed_desired'] / f['desired']:.3f} " \
                           f"({f['allowed_desired']}/{f['desired']})"
        assert cells[8] == f"{len(test.y)} ({int((test.y == 1).sum())} desired)"
        assert cells[9] == ("passed" if pair not in failed else "FAILED: " + "; ".join(
            json.loads((out / pair / "pair.json").read_text())["problems"]))
        assert res.safety["rules"]["paper"] == got["paper"]


def _assert_kb_answers_every_pair(out, tmp_path, md):
    """kb.lp answers allowed/3 for the sVal of every pair in one plain
    clingo call, and the PDDL problem lists what the default allows."""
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
    # the problem lists (allowed o1 o2) exactly for the pairs whose sVal the
    # default allowed/3 allows, as plain clingo answers it from kb.lp (with
    # 600 releases the default may allow no pair's sVal)
    d = subprocess.run([sys.executable, "-m", "clingo", str(ROOT / "logic" / "allowed.lp"),
                        str(out / "kb.lp"), str(tmp_path / "cand.lp")],
                       capture_output=True, text=True)
    assert "SATISFIABLE" in d.stdout, d.stderr
    by_default = {f"(allowed {o1} {o2})"
                  for _, o1, o2 in re.findall(r"\ballowed\((\w+),(\w+),(\w+)\)", d.stdout)}
    assert {f for f in facts if f.startswith("(allowed ")} == by_default
    assert all(f"[{pair}]" in md for pair in PAIRS)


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
    # killed once some fresh rows are on disk: round 1 and the fresh
    # releases of every pair are labelled in one schedule
    wait_until(lambda: any(out.glob("*/fresh.parquet.parts/part-*")),
               p, "fresh rows on disk", 400)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    finished = {k: _rows(out.glob(f"*/{k}.parquet.parts/part-*.parquet"))
                for k in ("dataset", "fresh")}
    assert finished["fresh"] > 0 and not (out / "kb.lp").exists()
    total = {"dataset": 3 * n, "fresh": 3 * DEFAULT_FRESH}
    assert all(finished[k] < total[k] for k in total), finished

    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    # at 600 releases the carton's default allows nothing (issue 12): its
    # check fails, and so the campaign exits 3 and names it
    failed = {pair for pair in PAIRS
              if json.loads((out / pair / "pair.json").read_text())["problems"]}
    assert "release-carton-table" in failed
    assert r.returncode == 3, r.stderr
    assert r.stdout.splitlines()[-1].startswith("CHECK FAILED (exit 3): ")
    assert all(pair in r.stdout.splitlines()[-1] for pair in failed)
    left = {k: total[k] - finished[k] for k in total}
    # nothing finished is redone, in either dataset of the first schedule
    assert (f"[2] {sum(left.values())} instances of 3 pair(s)" in r.stdout
            and f"({left['dataset']} round-1 exploration, {left['fresh']} fresh; "
                "the later rounds follow pair by pair)" in r.stdout), r.stdout
    assert "3 pair(s), 3 run now" in r.stdout
    _assert_the_datasets(out, n)

    # the precision columns are each pair's fresh figures: recomputed here from
    # fresh.parquet through allowed.lp (ASP), they match campaign.md
    md = (out / "campaign.md").read_text()
    _assert_the_precision_columns(out, md, failed)

    _assert_kb_answers_every_pair(out, tmp_path, md)

    # a third run: every pair is finished, nothing is touched
    stamps = {f: f.stat().st_mtime_ns for pair in PAIRS
              for f in (out / pair / "dataset.parquet", out / pair / "certify.parquet",
                        out / pair / "fresh.parquet", out / pair / "nbins.lp")}
    r = run_cli("campaign", cat, "--out", out, "--jobs", 2)
    assert r.returncode == 3 and "3 pair(s), 0 run now" in r.stdout, r.stderr
    assert r.stdout.count("already done") == 3
    assert {f: f.stat().st_mtime_ns for f in stamps} == stamps
