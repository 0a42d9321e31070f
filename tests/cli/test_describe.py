"""Step 1 end to end: the die example, and plain clingo agreeing with qsrsim."""

import re
import subprocess
import sys

from helpers import ROOT

from qsrsim.describe.example import describe, example_facts


def test_die_example_description(die_scene):
    d = describe(die_scene)
    assert d.rollout.settled and d.rollout.ok
    assert d.s_init["p1"] == "over(die,table)"
    assert d.s_init["p3"] == "straight_along_z(die)"
    assert d.s_goal["p1"] == "on(die,table)"
    assert d.s_goal["p3"] == "straight_along_z(die)"
    assert d.s_init["p4"] == "at_rest(die)" and d.s_goal["p4"] == "at_rest(die)"
    assert d.s_goal["p2"] == "central_to(die,table)"
    assert set(d.s_init) == set(d.s_goal) == {"p1", "p2", "p3", "p4", "p5"}


def test_a_description_holds_its_facts_once_and_no_limits(die_scene):
    """The labelling base is the description's facts (one writer of them),
    and the step-2 limits are not computed by the description."""
    d = describe(die_scene)
    assert d.label_base() == example_facts(d.scene, d.model, d.rollout) == d.facts
    assert not hasattr(d, "limits")


def _holds(text):
    return sorted(set(re.findall(r"holds\((?:[^()]|\([^()]*\))*\)", text)))


def test_cli_describe_and_plain_clingo_agree(tmp_path, cli):
    facts = tmp_path / "facts.lp"
    r = cli("describe", ROOT / "scenes" / "die_table.toml", "--facts", facts)
    assert r.returncode == 0, r.stderr
    assert "over(die,table)" in r.stdout and "on(die,table)" in r.stdout
    lp = sorted(str(p) for p in (ROOT / "logic").glob("*.lp"))
    out = subprocess.run([sys.executable, "-m", "clingo", *lp, str(facts)],
                         capture_output=True, text=True, cwd=ROOT)
    assert out.returncode in (0, 10, 30), out.stderr  # SAT (python -m clingo exits 0)
    plain = _holds(out.stdout)
    assert "holds(init,p1,over(die,table))" in plain
    assert "holds(goal,p1,on(die,table))" in plain
    j = cli("describe", ROOT / "scenes" / "die_table.toml", "--json")
    import json
    data = json.loads(j.stdout)
    ours = sorted(f"holds({s},{a},{p})" for s, key in (("init", "S_init"), ("goal", "S_goal"))
                  for a, p in data[key].items())
    assert plain == ours


def test_describe_facts_unwritable(tmp_path, cli):
    r = cli("describe", ROOT / "scenes" / "die_table.toml", "--facts",
            tmp_path / "no" / "x" / "f.lp")
    # parent folders are created; a path under a file cannot be
    (tmp_path / "file").write_text("x")
    r = cli("describe", ROOT / "scenes" / "die_table.toml", "--facts", tmp_path / "file" / "f.lp")
    assert r.returncode == 2 and "Traceback" not in r.stderr and "--facts" in r.stderr


def test_example_starting_inside_the_table_is_a_clear_error(tmp_path, cli):
    text = (ROOT / "scenes" / "die_table.toml").read_text()
    text = "\n".join(l for l in text.splitlines() if not l.startswith(("operator", "problem")))
    bad = tmp_path / "sunk.toml"
    bad.write_text(text.replace("z = 0.80", "z = 0.74"))
    r = cli("describe", bad)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert str(bad) in r.stderr and "penetrating" in r.stderr
