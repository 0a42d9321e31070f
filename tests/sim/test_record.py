"""Rerun recordings: real pybullet rollouts, read back with rerun's own tools."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import SCENES, column, read_rrd, rrd_verify

from qsrsim.commands.record import label_release
from qsrsim.core.errors import InputError
from qsrsim.core.state import parse_state
from qsrsim.describe.example import describe
from qsrsim.present.record import Recorder, RolloutItem, record_file
from qsrsim.world.markers import FACES
from qsrsim.world.scene import load_scene
from qsrsim.world.sim import Simulator

CLUTTERED = SCENES.joinpath("die_table.toml").read_text().replace(
    'operator = "release.pddl"\nproblem = "release_problem.pddl"\n', "") + """
[[clutter]]
name = "crate"
shapes = [ { type = "box", size = [0.1, 0.1, 0.1], offset = [0.3, 0.15, 0.8] } ]
"""


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    path = tmp_path_factory.mktemp("scene") / "die_clutter.toml"
    path.write_text(CLUTTERED)
    return load_scene(path)


@pytest.fixture(scope="module")
def recorded(scene, tmp_path_factory):
    """Two short real rollouts (the example, a tilted release near the edge)."""
    d = describe(scene)
    tilted = parse_state("x=0.47,z=0.8,roll=0.4,vx=0.5")
    with Simulator(scene, updated=False) as sim:
        example = sim.release(scene.example.vector, duration=0.5, record=True)
    with Simulator(scene, updated=True) as sim:
        release = sim.release(tilted, duration=0.3, record=True)
    items = []
    for name, ro, updated, params in (("example", example, False, scene.example.vector),
                                      ("train_00017", release, True, tilted)):
        init, final, label = label_release(scene, d, ro)
        items.append(RolloutItem(name, scene, d.model, ro, init, final, label,
                                 updated=updated, params=params))
    path = tmp_path_factory.mktemp("rec") / "rollouts.rrd"
    assert record_file(path, items) == path
    return path, items


def test_file_verifies_with_rerun_cli(recorded):
    path, _ = recorded
    result = rrd_verify(path)
    assert result.returncode == 0, result.stderr


def test_entity_paths_mirror_the_scene(recorded, scene):
    path, _ = recorded
    ents = read_rrd(path)
    for name in ("example", "train_00017"):
        world = f"rollouts/{name}/world"
        for sub in ("table/mesh", "table/markers", "die", "die/mesh", "die/markers", "die-path"):
            assert f"{world}/{sub}" in ents, (name, sub, sorted(ents))
        assert f"rollouts/{name}/description" in ents
    # the clutter belongs to the updated model only
    assert "rollouts/train_00017/world/crate/mesh" in ents
    assert "rollouts/example/world/crate/mesh" not in ents
    # static scene data, per-step poses
    for ent in ("rollouts/example/world/table/mesh", "rollouts/example/world/die/markers"):
        assert all(ch.is_static for ch in ents[ent])
    assert column(ents["rollouts/example/world/table/mesh"], "Mesh3D:vertex_positions")


def test_one_pose_frame_per_step(recorded):
    path, items = recorded
    ents = read_rrd(path)
    for item in items:
        chunks = ents[f"rollouts/{item.name}/world/die"]
        steps = column(chunks, "step", static=False)
        times = column(chunks, "sim_time", static=False)
        trans = column(chunks, "Transform3D:translation", static=False)
        quats = column(chunks, "Transform3D:quaternion", static=False)
        n = item.rollout.steps + 1
        assert len(steps) == len(times) == len(trans) == len(quats) == n
        assert sorted(steps) == list(range(n))
        dt_ns = item.scene.physics.time_step * 1e9
        assert max(times) == pytest.approx(item.rollout.steps * dt_ns, abs=2)
        # the last frame is the final state of the rollout
        last = np.array(trans[int(np.argmax(steps))][0])
        assert np.allclose(last, item.rollout.final.position, atol=1e-5)
        first = np.array(trans[int(np.argmin(steps))][0])
        assert np.allclose(first, item.rollout.initial.position, atol=1e-5)


def test_description_holds_predicates_and_label(recorded):
    path, items = recorded
    ents = read_rrd(path)
    by_name = {i.name: i for i in items}
    assert by_name["example"].label == 1
    assert by_name["train_00017"].label == 0
    for name, item in by_name.items():
        text = column(ents[f"rollouts/{name}/description"], "TextDocument:text")[0][0]
        expected = "label: 1 (desired)" if item.label == 1 else "label: 0 (undesired)"
        assert expected in text
        for pred in (*item.initial_holds.values(), *item.final_holds.values()):
            assert f"`{pred}`" in text
        assert len(item.initial_holds) == len(item.final_holds) == 5


def test_markers_carry_face_classes(recorded, scene):
    path, items = recorded
    ents = read_rrd(path)
    model = items[0].model
    ids = column(ents["rollouts/example/world/die/markers"], "Points3D:class_ids")[0]
    assert ids == [int(f) for f in model.markers.faces]
    ctx = column(ents["rollouts/example/world/die"], "AnnotationContext:context")[0][0]
    labels = {c["class_id"]: c["class_description"]["info"]["label"] for c in ctx}
    assert labels == dict(enumerate(FACES))
    pts = column(ents["rollouts/example/world/table/markers"], "Points3D:positions")[0]
    assert np.allclose(np.array(pts), model.surface.markers.points, atol=1e-6)


def test_recorder_is_atomic_and_rejects_duplicates(recorded, tmp_path):
    path, items = recorded
    target = tmp_path / "keep.rrd"
    target.write_bytes(b"old")
    with pytest.raises(ValueError, match="twice"):
        with Recorder(target) as rec:
            rec.add(**_kw(items[0]))
            rec.add(**_kw(items[0]))
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["keep.rrd"]
    with pytest.raises(ValueError, match="rollout name"):
        record_file(tmp_path / "bad.rrd", [dict(_kw(items[0]), name="a/b")])
    assert not (tmp_path / "bad.rrd").exists()


def _kw(item: RolloutItem) -> dict:
    return dict(name=item.name, scene=item.scene, model=item.model, rollout=item.rollout,
                initial_holds=item.initial_holds, final_holds=item.final_holds,
                label=item.label, updated=item.updated, params=item.params)


def test_parse_state():
    v = parse_state(" x=0.1, z=8e-1 ,wz=-2")
    assert v.shape == (12,)
    assert v[0] == 0.1 and v[2] == 0.8 and v[11] == -2 and v[1] == 0
    for bad, word in (("x=1,q=2", "'q'"), ("x", "'x'"), ("x=1,x=2", "twice"),
                      ("y=abc", "'abc'"), ("z=inf", "finite"), ("", "empty"),
                      ("x=1,", "malformed")):
        with pytest.raises(InputError, match=word):
            parse_state(bad)


def test_cli_record_writes_a_verified_file(cli, tmp_path):
    out = tmp_path / "one.rrd"
    r = cli("record", SCENES / "die_table.toml", "--state", "x=0.1,z=0.8,yaw=0.3",
            "--duration", "0.3", "--name", "train_00003", "-o", out)
    assert r.returncode == 0, r.stderr
    assert "rollouts/train_00003" in r.stdout
    assert rrd_verify(out).returncode == 0
    ents = read_rrd(out)
    assert "rollouts/train_00003/world/die/mesh" in ents
    assert len(column(ents["rollouts/train_00003/world/die"], "step", static=False)) >= 2


def test_cli_record_bad_state_exits_2(cli, tmp_path):
    out = tmp_path / "kept.rrd"
    out.write_bytes(b"old")
    r = cli("record", SCENES / "die_table.toml", "--state", "x=0.1,spin=3", "-o", out)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "spin" in lines[0], r.stderr
    assert "Traceback" not in r.stderr
    assert out.read_bytes() == b"old"


def test_unusable_state_is_recorded_without_label(scene, tmp_path):
    """A release inside the table top is not simulated: one frame, no label."""
    d = describe(scene)
    with Simulator(scene, updated=True) as sim:
        ro = sim.release(parse_state("z=0.74"), record=True)
    assert ro.reason == "penetrating" and ro.steps == 0
    init, final, label = label_release(scene, d, ro)
    assert label is None
    path = record_file(tmp_path / "bad.rrd",
                       [RolloutItem("penetrating", scene, d.model, ro, init, final, label)])
    assert rrd_verify(path).returncode == 0
    ents = read_rrd(path)
    assert column(ents["rollouts/penetrating/world/die"], "step", static=False) == [0]
    text = column(ents["rollouts/penetrating/description"], "TextDocument:text")[0][0]
    assert "label: none" in text and "penetrating" in text
