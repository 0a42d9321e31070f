"""qsrsim plan (issue 23): task files, a step's world with the objects
earlier releases left, planning and replanning over worlds, verification
in one world, the knowledge base in plain clingo, the recording.

Real pybullet, clingo, pyperplan and rerun throughout.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest
from helpers import ROOT, run_cli

TASKS = ROOT / "scenes" / "tasks"
TWO = TASKS / "two_in_bin.toml"
#: a small budget: 1500 simulations per pair and world, certified at 0.9
SMALL = ["--budget", "1500", "--precision", "0.9", "--jobs", "2", "-k", "10"]


# ---------------------------------------------------------------- task files

GOOD = TWO.read_text()


@pytest.mark.parametrize("edit, field", [
    (lambda t: t.replace('"inside(brick,bin)"', '"inside(cup,bin)"'), "goal[1]"),
    (lambda t: t.replace('"inside(brick,bin)"', '"flying(brick)"'), "goal[1]"),
    (lambda t: t.replace('"inside(brick,bin)"', '"inside(brick,bin,bin)"'), "goal[1]"),
    (lambda t: t.replace("[object.example]\nz = 0.16\n", ""), "object[1].example"),
    (lambda t: t.replace('target = "bin"', 'target = "shelf"', 1), "object[0].target"),
    (lambda t: t.replace('mass = 0.2', 'mass = "heavy"'), "object[1].mass"),
    (lambda t: t.replace('goal = [', 'gaol = ['), "gaol"),
    (lambda t: t.replace('goal = ["inside(ball,bin)", "inside(brick,bin)"]', 'goal = []'),
     "goal"),
])
def test_bad_task_file_is_one_line_and_exit_2(tmp_path, edit, field):
    bad = tmp_path / "bad.toml"
    bad.write_text(edit(GOOD))
    proc = run_cli("plan", bad, "--out", tmp_path / "out", timeout=120)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert str(bad) in lines[0] and f": {field}:" in lines[0], lines[0]
    assert not (tmp_path / "out" / "plan.json").exists()


def test_task_file_reads_as_documented():
    from qsrsim.describe.vocabulary import load_vocabulary
    from qsrsim.world.task import DEFAULT_K, load_task
    task = load_task(TASKS / "bin_and_table.toml", load_vocabulary())
    assert [o.body.name for o in task.objects] == ["ball", "brick", "die"]
    assert {o.target for o in task.objects} == {"bin", "table"}
    assert [(g.aspect, g.text) for g in task.goal] == [
        ("p1", "inside(ball,bin)"), ("p1", "inside(brick,bin)"), ("p1", "on(die,table)")]
    assert task.k == DEFAULT_K and task.noise_is_default and task.noise["x"] > 0
    scene = task.pair_scene("brick")
    assert scene.object2.name == "bin" and scene.consts["edge_margin"] == 50
    assert {b.name for b in scene.clutter} == {"table"}     # the other surfaces


def test_plan_help():
    proc = run_cli("plan", "--help", timeout=60)
    assert proc.returncode == 0
    for flag in ("--out", "--seed", "--budget", "--precision", "--jobs", "--executor",
                 "-k", "--target"):
        assert flag in proc.stdout


# ------------------------------------------------- a step's world and labels

def test_an_earlier_object_that_loses_its_goal_makes_a_release_undesired():
    """The labelling describes the placed objects in ASP: the same release of
    the die, desired in the world with the ball at rest in the bin, is
    undesired when the ball starts where it cannot stay (above the table's
    edge, so it falls off), though the die itself lands as in S_goal."""
    from qsrsim.describe.example import describe
    from qsrsim.describe.vocabulary import load_vocabulary
    from qsrsim.pipeline.plan import describe_step, placed_items
    from qsrsim.world.sim import Simulator
    from qsrsim.world.task import load_task
    task = load_task(TASKS / "bin_and_table.toml", load_vocabulary())
    release = [0.5, 0.0, 0.33, 0, 0, 0, 0, 0, 0, 0, 0, 0]
    labels = {}
    for where, pos in (("in the bin", (0, 0, 4.5e-2)), ("over nothing", (0.3, 0.3, 0.5))):
        items = placed_items(task, [("ball", tuple(int(v * 1000) for v in pos), (0, 0, 0))])
        scene = task.pair_scene("die", items)
        d = describe(scene)
        sim = Simulator(scene, updated=True)
        try:
            rollout = sim.release(release)
        finally:
            sim.close()
        assert len(rollout.others) == 1
        label, final, broken = describe_step(scene, d, rollout)
        assert final["p1"] == "on(die,table)"
        labels[where] = (label, broken)
    assert labels == {"in the bin": (1, []), "over nothing": (0, ["ball"])}


def test_starts_inside_an_earlier_object_are_redrawn():
    """A start that penetrates a placed object is drawn again, as for clutter."""
    from qsrsim.describe.example import describe
    from qsrsim.describe.vocabulary import load_vocabulary
    from qsrsim.pipeline.plan import placed_items
    from qsrsim.sample.chunks import ChunkTask, simulate_chunk
    from qsrsim.sample.limits import compute_limits
    from qsrsim.sample.worker import scene_ref
    from qsrsim.world.task import load_task
    task = load_task(TASKS / "bin_and_table.toml", load_vocabulary())
    items = placed_items(task, [("ball", (500, 0, 335), (0, 0, 0))])   # on the table
    scene = task.pair_scene("die", items)
    d = describe(scene)
    ref = scene_ref(scene, d.model, d.label_base())
    inside = np.array([[0.5, 0.0, 0.335, 0, 0, 0, 0, 0, 0, 0, 0, 0]])    # in the ball
    out = simulate_chunk(ChunkTask(ref, 0, inside, redraw=(compute_limits(d), 7)))
    assert out[0].redraws >= 1 and out[0].state is not None
    assert not out[0].reason


# ------------------------------------------------------------- end to end

@pytest.fixture(scope="module")
def two_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan") / "out"
    proc = run_cli("plan", TWO, "--out", out, *SMALL, timeout=600)
    return out, proc


@pytest.mark.slow
def test_two_objects_end_to_end(two_run):
    """Learning per world, replanning, verification and the exit status: the
    order tried first (ball, brick) stops at the brick in the world the ball
    left; the replanned order is learnt in its own worlds and verified."""
    out, proc = two_run
    plan = json.loads((out / "plan.json").read_text())
    first, *rest = plan["attempts"]
    assert first["order"] == ["ball", "brick"] and first["reached"] == 1
    assert first["stopped"] and first["world"] != plan["initial_world"]
    assert "stopped at step 2 (brick)" in proc.stdout and "replanning" in proc.stdout
    assert rest and rest[-1]["order"] == plan["plan"] and not rest[-1]["stopped"]
    # every pair of every world met has its folder and its cache
    worlds = {p["world"] for p in plan["pairs"]}
    assert len(worlds) >= 2
    for p in plan["pairs"]:
        assert (out / "worlds" / f"w_{p['world']}" / f"{p['object1']}_{p['object2']}"
                / "pair.json").exists()
    refused = [p for p in plan["pairs"] if not p["allowed"] or p["label"] != 1]
    assert any(p["object1"] == "brick" for p in refused)
    # each step was learnt in the world the steps before it left
    steps = plan["steps"]
    assert [s["object1"] for s in steps] == plan["plan"]
    assert steps[1]["world"] != steps[0]["world"]
    v = plan["verification"]
    assert v["runs"] == 10 and 0 <= v["successes"] <= 10 and v["noise_default"]
    assert proc.returncode == (0 if v["rate"] >= 0.98 else 3), proc.stdout + proc.stderr
    assert (out / "domain.pddl").exists() and (out / "problem.pddl").exists()
    assert "(release " in (out / "plan.txt").read_text()
    assert "## Orders tried" in (out / "report.md").read_text()


@pytest.mark.slow
def test_a_second_run_reuses_every_pair_and_plans_the_same(two_run):
    out, proc = two_run
    again = run_cli("plan", TWO, "--out", out, *SMALL, timeout=600)
    assert again.returncode == proc.returncode
    assert "learnt before" in again.stdout
    assert "certified" not in again.stdout      # nothing learnt again
    orders = lambda text: re.findall(r"^plan \d+: (.*)$", text, flags=re.M)  # noqa: E731
    assert orders(again.stdout) == orders(proc.stdout)


@pytest.mark.slow
def test_plain_clingo_allows_in_the_empty_world_and_refuses_later(two_run, tmp_path):
    """kb.lp with logic/allowed.lp, nothing else: the brick's chosen release is
    allowed in the world it was learnt in (the empty bin) and refused, the
    same state, in the world the ball left."""
    out, _ = two_run
    plan = json.loads((out / "plan.json").read_text())
    brick = next(s for s in plan["steps"] if s["object1"] == "brick")
    ball_world = plan["attempts"][0]["world"]
    assert brick["world"] != ball_world[2:]
    cand = tmp_path / "cand.lp"
    rows = []
    for w in (f"w_{brick['world']}", ball_world):
        rows += [f"release_state(release({w}),brick,bin,{p},{int(round(v * 1000))}).\n"
                 for p, v in zip(("x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz",
                                  "wx", "wy", "wz"), brick["state"])]
    cand.write_text("".join(rows))
    proc = subprocess.run([sys.executable, "-m", "clingo", "logic/allowed.lp",
                           str(out / "kb.lp"), str(cand), "--outf=0", "-V0"], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert "SATISFIABLE" in proc.stdout, proc.stderr
    allowed = set(re.findall(r"allowed\(release\((w_[0-9a-f]+)\),brick,bin\)", proc.stdout))
    assert allowed == {f"w_{brick['world']}"}


@pytest.mark.slow
def test_recording_holds_the_whole_plan_on_one_timeline(two_run):
    """plan.rrd, read back with rerun's reader: the task's world as entity
    paths world/<object>/..., every object's poses on the one sim_time
    timeline, the second release after the first."""
    from helpers import column, read_rrd
    out, _ = two_run
    plan = json.loads((out / "plan.json").read_text())
    chunks = read_rrd(out / "plan.rrd")
    for p in ("world/bin/mesh", "world/ball/mesh", "world/brick/mesh", "plan/steps",
              "plan/description"):
        assert p in chunks, sorted(chunks)
    first, second = plan["plan"]
    t1 = column(chunks[f"world/{first}"], "sim_time", static=False)
    t2 = column(chunks[f"world/{second}"], "sim_time", static=False)
    assert t1 and t2 and min(t2) > min(t1) and max(t2) >= max(t1)
    # the first object stays in the world (and is logged) while the second moves
    assert max(t1) >= min(t2)
    assert len(column(chunks["plan/steps"], "sim_time", static=False)) == 3


@pytest.mark.slow
def test_same_seed_same_plan_on_dask(two_run, tmp_path):
    """The same task and seed on a local Dask cluster: the same orders, worlds,
    release states and verification as on the local pool."""
    pytest.importorskip("distributed")
    out, _ = two_run
    dask_out = tmp_path / "dask"
    proc = run_cli("plan", TWO, "--out", dask_out, *SMALL, "--executor", "dask",
                   timeout=900)
    a = json.loads((out / "plan.json").read_text())
    b = json.loads((dask_out / "plan.json").read_text())
    assert proc.returncode in (0, 3), proc.stderr
    for key in ("plan", "actions", "attempts", "worlds", "verification"):
        assert a[key] == b[key], key
    assert [s["state"] for s in a["steps"]] == [s["state"] for s in b["steps"]]
