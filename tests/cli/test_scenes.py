"""The experiment scenes end to end: `qsrsim run` on each, and the model
update of the carton and ball scenes (clutter in the sampled world only).

Each scene runs once per module with few instances (-n 400); the full
3000-instance figures are in the scenes' reports (see the scene comments).
"""

import re
import subprocess
import sys

import numpy as np
import pyarrow.parquet as pq
import pytest
from helpers import ROOT, SCENES

ARTEFACTS = ["description.lp", "limits.lp", "dataset.parquet", "nbins.lp", "nbins.json",
             "domain.pddl", "problem.pddl", "rollouts.rrd", "states.png", "report.md"]

#: scene -> (S_init, S_goal) of the aspects that label (p1, p3) and of p2, p4
EXPECTED = {
    "die_table": (
        {"p1": "over(die,table)", "p2": "central_to(die,table)",
         "p3": "straight_along_z(die)", "p4": "at_rest(die)"},
        {"p1": "on(die,table)", "p3": "straight_along_z(die)", "p4": "at_rest(die)"}),
    "carton_table": (
        {"p1": "over(carton,table)", "p2": "central_to(carton,table)",
         "p3": "straight_along_z(carton)", "p4": "at_rest(carton)"},
        {"p1": "on(carton,table)", "p3": "straight_along_z(carton)", "p4": "at_rest(carton)"}),
    "ball_basket": (
        {"p1": "above_beside(ball,basket)", "p2": "west_of(ball,basket)",
         "p3": "orientation_free(ball)", "p4": "rising_east(ball)"},
        {"p1": "inside(ball,basket)", "p3": "orientation_free(ball)", "p4": "at_rest(ball)"}),
    "bottle_table": (
        {"p1": "over(bottle,table)", "p2": "central_to(bottle,table)",
         "p3": "straight_along_z(bottle)", "p4": "at_rest(bottle)"},
        {"p1": "on(bottle,table)", "p3": "straight_along_z(bottle)", "p4": "at_rest(bottle)"}),
    "die_halfround": (
        {"p1": "over(die,table)", "p3": "straight_along_z(die)", "p4": "at_rest(die)"},
        {"p1": "on(die,table)", "p3": "straight_along_z(die)", "p4": "at_rest(die)"}),
    "rock_table": (          # an irregular mesh: no flat face along an axis
        {"p1": "over(rock,table)", "p2": "central_to(rock,table)",
         "p3": "straight_along_z(rock)", "p4": "at_rest(rock)"},
        {"p1": "on(rock,table)", "p3": "straight_along_z(rock)", "p4": "at_rest(rock)"}),
    "toy_urdf_table": (      # a URDF: scaled mesh, fixed joint, inertial origin
        {"p1": "over(toy,table)", "p2": "central_to(toy,table)",
         "p3": "straight_along_z(toy)", "p4": "at_rest(toy)"},
        {"p1": "on(toy,table)", "p3": "straight_along_z(toy)", "p4": "at_rest(toy)"}),
}

_HOLDS = re.compile(r"^holds\((init|goal),(p[1-5]),(.*)\)\.$")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """`qsrsim run` on every scene: {scene: (out folder, stdout)}."""
    base = tmp_path_factory.mktemp("scenes")
    done = {}
    for name in EXPECTED:
        out = base / name
        r = subprocess.run([sys.executable, "-m", "qsrsim", "run", str(SCENES / f"{name}.toml"),
                            "-n", "400", "--record", "2", "--out", str(out), "--no-progress"],
                           capture_output=True, text=True, cwd=ROOT, timeout=300)
        # exit 3: the run finished but failed its own check; with 400 training
        # releases the safe allowed/3 may allow nothing (issue 12), and says so
        assert r.returncode in (0, 3), f"{name}: {r.stderr[-2000:]}"
        if r.returncode == 3:
            assert r.stdout.strip().splitlines()[-1].startswith("CHECK FAILED"), name
        done[name] = (out, r.stdout)
    return done


def read_description(path):
    """S_init and S_goal from a run's description.lp: ({aspect: pred}, {aspect: pred})."""
    states = {"init": {}, "goal": {}}
    for line in path.read_text().splitlines():
        m = _HOLDS.match(line.strip())
        if m:
            states[m.group(1)][m.group(2)] = m.group(3)
    return states["init"], states["goal"]


@pytest.mark.slow
@pytest.mark.parametrize("name", list(EXPECTED))
def test_run_describes_labels_and_writes_everything(runs, name):
    out, stdout = runs[name]
    for artefact in ARTEFACTS:
        assert (out / artefact).is_file() and (out / artefact).stat().st_size > 0, artefact
    s_init, s_goal = read_description(out / "description.lp")
    want_init, want_goal = EXPECTED[name]
    for aspect, pred in want_init.items():
        assert s_init.get(aspect) == pred, (aspect, s_init)
    for aspect, pred in want_goal.items():
        assert s_goal.get(aspect) == pred, (aspect, s_goal)
    assert sorted(s_init) == sorted(s_goal) == ["p1", "p2", "p3", "p4", "p5"]
    report = (out / "report.md").read_text()
    assert want_init["p1"] in report and want_goal["p1"] in report
    table = pq.read_table(out / "dataset.parquet")
    assert table.num_rows == 400
    labels = [v for v in table.column("label").to_pylist() if v is not None]
    assert len(labels) >= 390                      # hardly any unusable rollout
    assert labels.count(0) > 0 and labels.count(1) > 0, name
    assert "sVal released:" in report and "(Condition 2):" in report
    # the start of each usable row is decided against S_init in ASP (P1, P2
    # may differ near the edge), and sVal's start matches S_init
    matches = [v for v in table.column("start_match").to_pylist() if v is not None]
    assert len(matches) == len(labels) and sum(matches) > 0.5 * len(matches)
    assert "matches S_init in all five aspects" in report
    # the suggested sVal is a start that S_init describes, in all five aspects
    assert "its start `" in report and "does not match" not in report


def test_every_scene_file_is_run():
    """Every scene file runs here, except the [uncertainty] variants of a scene
    that does (tests/test_robustness.py runs one of those end to end)."""
    stems = sorted(p.stem for p in SCENES.glob("*.toml"))
    variants = [s for s in stems if s.endswith("_uncertain")]
    assert all(s[: -len("_uncertain")] in EXPECTED for s in variants)
    assert sorted(EXPECTED) == [s for s in stems if s not in variants]


# ----------------------------------------------------------------------
# the model update: clutter is in the sampled world, not in the example

def _release_both_ways(scene_file, state):
    """Label one release in the updated model and in the example's model."""
    from qsrsim.describe.example import describe
    from qsrsim.sample.batch_labels import describe_rollouts
    from qsrsim.world.scene import load_scene
    from qsrsim.world.sim import Simulator
    scene = load_scene(scene_file)
    d = describe(scene)
    rollouts = []
    for updated in (True, False):
        with Simulator(scene, updated=updated) as sim:
            assert bool(sim.clutter_ids) is updated
            rollouts.append(sim.release(np.array(state, dtype=float)))
    assert all(r.ok for r in rollouts)
    (_, upd, lab_upd), (_, orig, lab_orig) = describe_rollouts(scene, d, rollouts)
    return scene, (upd, lab_upd), (orig, lab_orig)


def test_carton_dropped_onto_the_book_fails_only_in_the_updated_model():
    # at rest, standing, its bottom 3 cm above the centre of the book (top 0.775 m)
    state = [0.27, 0.15, 0.905] + [0.0] * 9
    scene, (upd, lab_upd), (orig, lab_orig) = _release_both_ways(
        SCENES / "carton_table.toml", state)
    assert [c.name for c in scene.clutter] == ["book", "coaster", "notepad"]
    assert lab_orig == 1 and orig["p1"] == "on(carton,table)"
    assert lab_upd == 0 and upd["p1"] != "on(carton,table)"


def test_ball_dropped_onto_the_block_fails_only_in_the_updated_model():
    # at rest 5 cm above the block's top (0.28 m, above the 0.23 m rim)
    state = [0.09, -0.06, 0.3625] + [0.0] * 9
    scene, (upd, lab_upd), (orig, lab_orig) = _release_both_ways(
        SCENES / "ball_basket.toml", state)
    assert [c.name for c in scene.clutter] == ["block", "tin"]
    assert lab_orig == 1 and orig["p1"] == "inside(ball,basket)"
    assert lab_upd == 0 and upd["p1"] != "inside(ball,basket)"

