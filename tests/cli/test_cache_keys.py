"""Caches keyed by what changes their result: each kind of input edited in
turn (the scene or task file, a URDF, a mesh under it, a mesh, a logic
file, a const) and nothing cached before is reused; untouched, it is.
``label`` resumes only a dataset of its own identity (qsrsim's version
included); ``plan`` learns every pair again after a URDF under its task
is edited.  A damaged part manifest is not trusted.

Real commands on real files (``qsrsim.cli.main`` in this process, ``python
-m qsrsim`` for the plan)."""

from __future__ import annotations

import json

import pyarrow.parquet as pq
import pytest
from helpers import SCENE_INPUTS, edited, keyed_world, run_cli

from qsrsim.cli import main

LABEL = ["--jobs", "1", "--no-progress", "-n", "12"]


def _label(capsys, scene, out, *extra):
    capsys.readouterr()
    code = main(["label", str(scene), *LABEL, "-o", str(out), *extra])
    text = capsys.readouterr()
    return code, text.out, text.err


def test_label_reuses_a_dataset_only_while_every_input_is_unchanged(tmp_path, capsys):
    scene, _ = keyed_world(tmp_path)
    out = tmp_path / "d.parquet"
    code, said, err = _label(capsys, scene, out)
    assert code == 0, err
    before = out.read_bytes()
    for kind in SCENE_INPUTS:
        with edited(tmp_path, kind):
            code, said, err = _label(capsys, scene, out)
        assert code == 2, (kind, err)
        assert "another scene (or an edited scene file)" in err and "--fresh" in err, err
        assert len(err.strip().splitlines()) == 1 and out.read_bytes() == before, kind
    rows = pq.read_table(out, columns=["instance", "x", "label"]).to_pylist()
    code, said, err = _label(capsys, scene, out)       # all put back: reused whole
    assert code == 0 and "(12 resumed)" in said, (said, err)
    assert pq.read_table(out, columns=["instance", "x", "label"]).to_pylist() == rows


def test_label_refuses_a_dataset_of_another_qsrsim_version(tmp_path, capsys):
    scene, _ = keyed_world(tmp_path)
    out = tmp_path / "d.parquet"
    assert _label(capsys, scene, out)[0] == 0
    _set_version(out, "0.0.1")
    code, said, err = _label(capsys, scene, out)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert f"{out}: holds a run of qsrsim 0.0.1; refusing to mix it" in err, err
    code, said, err = _label(capsys, scene, out, "--fresh")
    assert code == 0 and "(0 resumed)" in said, (said, err)


def _set_version(out, version):
    """Make the dataset ``out`` one labelled by qsrsim ``version``: its
    metadata edited (the content hash covers the values only: it still
    verifies)."""
    table = pq.read_table(out)
    md = dict(table.schema.metadata)
    meta = json.loads(md[b"qsrsim"])
    meta["version"] = version
    md[b"qsrsim"] = json.dumps(meta, sort_keys=True).encode()
    pq.write_table(table.replace_schema_metadata(md), out, write_page_checksum=True)


def _interrupted(out):
    """Turn the finished dataset ``out`` into an interrupted run: a part
    folder holding instances 0..5 and its manifest, no dataset."""
    from qsrsim.sample.dataset import rows_to_table, write_table
    whole = pq.read_table(out)
    meta = {**json.loads(whole.schema.metadata[b"qsrsim"]), "n": 12}
    parts = out.with_name(out.name + ".parts")
    parts.mkdir()
    (parts / "manifest.json").write_text(json.dumps(meta, sort_keys=True))
    write_table(rows_to_table(whole.slice(0, 6).to_pylist(), meta),
                parts / "part-000000000.parquet")
    out.unlink()
    return whole, parts


@pytest.mark.parametrize("damage", ["truncated", "not a table", "deeply nested", "binary"])
def test_a_damaged_manifest_is_not_trusted_the_parts_own_metadata_are(tmp_path, capsys,
                                                                      damage):
    scene, _ = keyed_world(tmp_path)
    out = tmp_path / "d.parquet"
    assert _label(capsys, scene, out)[0] == 0
    whole, parts = _interrupted(out)
    manifest = parts / "manifest.json"
    text = manifest.read_text()
    manifest.write_bytes({"truncated": text[:len(text) // 2].encode(),
                          "not a table": b"[1, 2, 3]", "deeply nested": b"[" * 100_000,
                          "binary": b"\xff\xfe\x00"}[damage])
    code, said, err = _label(capsys, scene, out)
    assert code == 0, err
    warned = [line for line in err.splitlines() if "qsrsim: warning:" in line]
    assert len(warned) == 1 and "manifest.json: damaged" in warned[0], err
    assert "(6 resumed)" in said, said                 # the verified parts were kept
    assert pq.read_table(out).column("x").to_pylist() == whole.column("x").to_pylist()


def test_parts_of_another_scene_under_a_damaged_manifest_are_refused(tmp_path, capsys):
    scene, _ = keyed_world(tmp_path)
    out = tmp_path / "d.parquet"
    assert _label(capsys, scene, out)[0] == 0
    _, parts = _interrupted(out)
    (parts / "manifest.json").write_text("{")
    with edited(tmp_path, "const"):
        code, said, err = _label(capsys, scene, out)
    assert code == 2 and "part-000000000.parquet: holds a run of another scene" in err, err
    assert (parts / "part-000000000.parquet").exists()        # left for --fresh


# ------------------------------------------------------------------ the plan

PLAN = ["--budget", "3", "--precision", "0.9", "--jobs", "1", "-k", "1"]


def _plan(task, out):
    proc = run_cli("plan", task, "--out", out, *PLAN, timeout=600)
    assert proc.returncode in (0, 3), proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    pairs = {str(p.parent.relative_to(out)) for p in (out / "worlds").rglob("pair.json")}
    return proc.stdout, pairs


def _worlds(pairs) -> set[str]:
    """The world folders (``w_<digest>``) of pair folders ``worlds/w_.../o_t``."""
    return {p.split("/")[1] for p in pairs}


@pytest.mark.slow
def test_plan_learns_every_pair_again_after_a_urdf_under_its_task_is_edited(tmp_path):
    _, task = keyed_world(tmp_path / "in")
    out = tmp_path / "plan"
    said, first = _plan(task, out)
    assert "learnt before" not in said and len(first) >= 2, said     # both objects
    said, again = _plan(task, out)                # untouched: every pair reused
    assert again == first and said.count("learnt before") == len(first), said
    for kind in ("URDF", "mesh under the URDF"):
        with edited(tmp_path / "in", kind):
            said, now = _plan(task, out)
        assert "learnt before" not in said, (kind, said)
        new = now - again                         # new worlds: the task digest changed
        assert len(new) == len(first) and _worlds(new).isdisjoint(_worlds(again)), \
            (kind, sorted(now))
        again = now
    said, _ = _plan(task, out)                    # put back: the first worlds again
    assert said.count("learnt before") == len(first), said
    # a pair learnt by another qsrsim version: learnt again from the start
    # with one warning (its dataset, of that version, is not refused)
    pair = out / sorted(first)[0]
    doc = json.loads((pair / "pair.json").read_text())
    doc["key"]["version"] = "0.0.1"
    (pair / "pair.json").write_text(json.dumps(doc))
    _set_version(pair / "dataset.parquet", "0.0.1")
    proc = run_cli("plan", task, "--out", out, *PLAN, timeout=600)
    assert proc.returncode in (0, 3), proc.stderr
    warned = [line for line in proc.stderr.splitlines() if "qsrsim: warning:" in line]
    assert len(warned) == 1 and "learnt by qsrsim 0.0.1" in warned[0], proc.stderr
    assert proc.stdout.count("learnt before") == len(first) - 1, proc.stdout
    assert json.loads((pair / "pair.json").read_text())["key"]["version"] != "0.0.1"
