"""qsrsim plan when no order reaches the goal (issue 23): exit 3, the orders
tried and why each stopped; and a world too full for any release."""

from __future__ import annotations

import json

from helpers import ROOT, run_cli

TWO = ROOT / "scenes" / "tasks" / "two_in_bin.toml"

#: a block filling the bin up to its rim: no ball or brick can get inside
FULL = """
[[clutter]]
name = "block"
shapes = [ { type = "box", size = [0.14, 0.14, 0.095], offset = [0.0, 0.0, 0.0675] } ]
"""


def test_no_order_reaches_the_goal_exits_3(tmp_path):
    task = tmp_path / "full_bin.toml"
    text = TWO.read_text()
    at = text.index("[[object]]")
    task.write_text(text[:at] + FULL.lstrip() + "\n" + text[at:])
    out = tmp_path / "out"
    proc = run_cli("plan", task, "--out", out, "--budget", "300", "--precision", "0.9",
                   "--jobs", "2", timeout=600)
    assert proc.returncode == 3, proc.stdout + proc.stderr
    plan = json.loads((out / "plan.json").read_text())
    assert plan["plan"] is None and plan["verification"] is None
    # each object was refused in the empty world: two orders tried, each
    # stopped at its first step there, then no plan is left
    tried = [a["order"] for a in plan["attempts"]]
    assert tried == [["ball", "brick"], ["brick", "ball"]]
    assert all(a["reached"] == 0 and a["world"] == plan["initial_world"]
               for a in plan["attempts"])
    assert "plan 3: none" in proc.stdout
    assert "PLAN FAILED (exit 3)" in proc.stdout.splitlines()[-1]
    assert not (out / "plan.rrd").exists()
    # the refusals are in the knowledge base's report and in plan.json
    assert all(not p["allowed"] for p in plan["pairs"])
    assert "## Orders tried" in (out / "report.md").read_text()


def test_out_is_locked_while_a_plan_writes_it(tmp_path):
    """A second qsrsim plan on the same DIR is refused (exit 2, one line)."""
    from qsrsim.core.util import output_lock
    out = tmp_path / "out"
    out.mkdir()
    with output_lock(out, "--out"):
        proc = run_cli("plan", TWO, "--out", out, "--budget", "300", timeout=120)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    line, = proc.stderr.strip().splitlines()
    assert "another qsrsim run is writing" in line and str(out) in line
    assert not (out / "plan.json").exists()
