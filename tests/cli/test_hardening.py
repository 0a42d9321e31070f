"""Issue 15, hardening: every case runs the real command (``qsrsim.cli.main``
in this process, or ``python -m qsrsim`` where two processes must race)
and checks the exit status, the one-line message and that nothing written
before was changed."""

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from helpers import ROOT, frozen, popen_cli, run_cli, wait_until

from qsrsim.cli import main
from qsrsim.core import asp

DIE = ROOT / "scenes" / "die_table.toml"

DIE_BODY = """
[object1]
name = "die"
mass = 0.02
shapes = [ {object1} ]

[object2]
name = "table"
kind = "{kind}"
shapes = [ {object2} ]

[example]
z = 0.8
{extra}
"""
BOX = '{ type = "box", size = [0.04, 0.04, 0.04] }'
TABLE = '{ type = "box", size = [1.0, 0.6, 0.04], offset = [0.0, 0.0, 0.73] }'


def scene(tmp_path, name="s", object1=BOX, object2=TABLE, kind="support", extra=""):
    path = tmp_path / f"{name}.toml"
    path.write_text(f'name = "{name}"\n' + DIE_BODY.format(
        object1=object1, object2=object2, kind=kind, extra=extra))
    return path


def fails(capsys, verb_args, verb=None, must=(), keep=()):
    """Run the CLI; assert exit 2, one error line, and that the files of
    ``keep`` (earlier outputs) are unchanged; return that line."""
    before = {Path(k): Path(k).read_bytes() for k in keep}
    capsys.readouterr()
    code = main([str(a) for a in verb_args])
    err = capsys.readouterr().err.strip()
    for k, data in before.items():
        assert k.read_bytes() == data, f"{k} changed"
    assert code == 2, err
    verb = verb or verb_args[0]
    assert err.startswith(f"qsrsim {verb}: error: "), err
    assert "\n" not in err and "Traceback" not in err, err
    for text in must:
        assert text in err, err
    return err


def snapshot(folder: Path) -> dict:
    """Every file under ``folder`` (hidden lock files aside) -> its SHA-256."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file() and not p.name.startswith(".")}


@pytest.fixture(scope="module")
def small_dataset(tmp_path_factory):
    """A 120-instance die dataset (written once for the module)."""
    out = tmp_path_factory.mktemp("data") / "d.parquet"
    assert main(["label", str(DIE), "-n", "120", "--jobs", "1", "--no-progress",
                 "-o", str(out)]) == 0
    return out


# ----------------------------------------------------------------------
# 1. one writer per output; --fresh of a second run touches nothing

def test_second_run_on_one_output_is_refused_and_first_completes(tmp_path):
    out = tmp_path / "x.parquet"
    first = popen_cli("label", DIE, "-n", "300", "--seed", "0", "--jobs", "1", "--no-progress",
                      "-o", out, env=dict(os.environ, PYTHONUNBUFFERED="1"))
    # the holder writes its pid once it has the lock; stop it there (and wait
    # until it is stopped), so the second run meets a live writer however
    # fast the machine is, and nothing of the first changes the snapshot
    wait_until((tmp_path / ".x.parquet.lock.pid").exists, first, "the lock's pid file")
    with frozen(first):
        before = snapshot(tmp_path)
        second = run_cli("label", DIE, "-n", "300", "--seed", "1", "--fresh", "--jobs", "1",
                         "--no-progress", "-o", out)
        assert second.returncode == 2, second.stderr
        err = second.stderr.strip()
        assert "\n" not in err
        assert f"another qsrsim run is writing {out} (pid {first.pid})" in err
        assert snapshot(tmp_path) == before      # --fresh deleted nothing
    stdout, stderr = first.communicate(timeout=300)
    assert first.returncode == 0, stderr
    t = pq.read_table(out)
    assert t.column("instance").to_pylist() == list(range(300))
    assert json.loads(t.schema.metadata[b"qsrsim"])["seed"] == 0
    assert not (tmp_path / "x.parquet.parts").exists()
    # the lock is free again: a later run on the same output works
    assert main(["label", str(DIE), "-n", "300", "--seed", "0", "--jobs", "1",
                 "--no-progress", "-o", str(out)]) == 0


def test_final_row_count_is_checked_against_n(tmp_path, capsys, monkeypatch):
    import qsrsim.sample.dataset_run as label
    out = tmp_path / "x.parquet"
    real = label._sorted_concat

    def lose_a_part(tables, target):   # a written part lost on the way to the merge
        return real(tables[1:] if len(tables) > 2 else tables, target)

    monkeypatch.setattr(label, "_sorted_concat", lose_a_part)
    fails(capsys, ["label", DIE, "-n", "250", "--jobs", "1", "--no-progress", "-o", out],
          must=["instances, not the 250 of -n 250", "nothing was replaced"])
    assert not out.exists()
    assert (tmp_path / "x.parquet.parts").is_dir()   # kept for the rerun


def test_lock_is_reentrant_and_names_the_holder(tmp_path):
    from qsrsim.core.errors import InputError
    from qsrsim.core.util import output_lock
    target = tmp_path / "f.lp"
    with output_lock(target):
        with output_lock(target):          # the same process may nest
            pass
        code = ("import sys; from qsrsim.core.util import output_lock\n"
                "from qsrsim.core.errors import InputError\n"
                "try:\n    output_lock(sys.argv[1]).__enter__()\n"
                "except InputError as e:\n    print(e)\n")
        r = subprocess.run([sys.executable, "-c", code, str(target)],
                           capture_output=True, text=True)
        assert f"another qsrsim run is writing {target} (pid {os.getpid()})" in r.stdout
    with output_lock(target):              # released
        pass
    assert isinstance(InputError("x"), Exception)


# ----------------------------------------------------------------------
# 2. an output that is the command's own input

def test_fit_refuses_to_overwrite_its_dataset(small_dataset, capsys):
    before = small_dataset.read_bytes()
    fails(capsys, ["fit", small_dataset, "-o", small_dataset],
          must=["is the input DATA", "refusing to overwrite"])
    twin = small_dataset.with_suffix(".json")
    assert small_dataset.read_bytes() == before and not twin.exists()


def test_fit_refuses_a_json_twin_over_its_dataset(tmp_path, small_dataset, capsys):
    data = tmp_path / "d.json"
    data.write_bytes(small_dataset.read_bytes())
    fails(capsys, ["fit", data, "-o", tmp_path / "d.lp"], must=["JSON twin", "is the input"])
    assert data.read_bytes() == small_dataset.read_bytes()
    assert not (tmp_path / "d.lp").exists()


def test_describe_record_label_refuse_their_scene(tmp_path, capsys):
    s = scene(tmp_path)
    text = s.read_text()
    fails(capsys, ["describe", s, "--facts", s], must=["--facts", "is the input SCENE"])
    fails(capsys, ["record", s, "-o", s], must=["-o", "is the input SCENE"])
    fails(capsys, ["record", s, "-o", tmp_path / "r.rrd", "--png", s], must=["--png"])
    fails(capsys, ["label", s, "-n", "5", "-o", s], must=["is the input SCENE"])
    assert s.read_text() == text
    assert sorted(p.name for p in tmp_path.iterdir() if not p.name.startswith(".")) == ["s.toml"]


def test_describe_refuses_a_mesh_of_its_scene(tmp_path, capsys):
    import trimesh
    trimesh.creation.box(extents=[0.04, 0.04, 0.04]).export(tmp_path / "die.obj")
    s = scene(tmp_path, object1='{ type = "mesh", file = "die.obj" }')
    before = snapshot(tmp_path)
    fails(capsys, ["describe", s, "--facts", tmp_path / "die.obj"], must=["is the input mesh"])
    assert snapshot(tmp_path) == before


def test_run_refuses_an_out_folder_holding_its_inputs(tmp_path, capsys):
    s = tmp_path / "report.md"          # a scene file with a name run would write
    s.write_text(scene(tmp_path).read_text())
    before = snapshot(tmp_path)
    fails(capsys, ["run", s, "-n", "20", "--out", tmp_path], must=["is the input SCENE"])
    assert snapshot(tmp_path) == before


# ----------------------------------------------------------------------
# 3. clingo's 32-bit integers

@pytest.mark.parametrize("value", ["4294967396", "46341", "-2147483648"])
def test_scene_constant_outside_the_integer_bound(tmp_path, capsys, value):
    s = scene(tmp_path, extra=f"[consts]\nz_above_hi = {value}\n")
    facts = tmp_path / "facts.lp"
    facts.write_text("% an earlier output\n")
    fails(capsys, ["limits", s], must=[f"consts.z_above_hi = {value}", "[-46340, 46340]"])
    fails(capsys, ["describe", s, "--facts", facts], must=["consts.z_above_hi"], keep=[facts])


def test_scene_constant_at_the_bound_is_used(tmp_path, capsys):
    s = scene(tmp_path, extra="[consts]\nz_above_hi = 46340\nz_above_lo = 46000\n")
    assert main(["limits", str(s), "--asp"]) == 0
    out = capsys.readouterr().out
    # top 750 mm + the constants + the origin's height above the lowest
    # point (20 mm upright, more when tilted, +-1 mm): no wrap-round
    lo, hi = map(int, out.split("limit(z,")[1].split(")")[0].split(","))
    assert lo == 750 + 46000 + 20 - 1 and 750 + 46340 + 20 < hi < 750 + 46340 + 30


def test_measurements_outside_the_bound_are_refused(tmp_path, capsys):
    # a table top of 200 m x 200 m: 4e10 mm2 does not fit
    s = scene(tmp_path, object2='{ type = "box", size = [200.0, 200.0, 0.04], '
                                'offset = [0.0, 0.0, 0.73] }')
    fails(capsys, ["describe", s], must=["s.toml: object2 table: measured surface_extent = -100000",
                                         "outside [-46340, 46340]"])


def test_record_state_outside_the_bound(tmp_path, capsys):
    out = tmp_path / "r.rrd"
    for state in ("x=1e400", "x=46.341", "vz=-100"):
        fails(capsys, ["record", DIE, "--state", state, "-o", out],
              must=["outside [-46.34, 46.34]"])
    assert not out.exists()


def test_dataset_states_outside_the_bound(tmp_path, small_dataset, capsys):
    t = pq.read_table(small_dataset)
    x = t.column("x").to_numpy().copy()
    x[3] = 1e9
    bad = tmp_path / "bad.parquet"
    from qsrsim.sample.dataset import write_table
    write_table(t.set_column(t.schema.get_field_index("x"), "x", pa.array(x)), bad)
    err = fails(capsys, ["fit", bad, "-o", tmp_path / "r.lp"], must=["instance 3: x = 1e+09"])
    assert "clingo" in err and not (tmp_path / "r.lp").exists()


def test_check_int_bound_is_safe_for_products_and_sums():
    b = asp.INT_BOUND
    assert b * b <= asp.INT32_MAX < (b + 1) * (b + 1)
    assert 16 * b <= asp.INT32_MAX and 2 * asp.AREA_BOUND <= asp.INT32_MAX


# ----------------------------------------------------------------------
# 5. simulated time

@pytest.mark.parametrize("physics, must", [
    ("time_step = 10.0", "physics.time_step: expected a time step between"),
    ("time_step = 1e-9", "physics.time_step: expected a time step between"),
    ("max_duration = 1e9", "physics.max_duration: max_duration 1e+09 s"),
])
def test_physics_bounds(tmp_path, capsys, physics, must):
    s = scene(tmp_path, extra=f"[physics]\n{physics}\n")
    out = tmp_path / "d.parquet"
    fails(capsys, ["label", s, "-n", "50", "-o", out], must=[must])
    assert not out.exists() and not (tmp_path / "d.parquet.parts").exists()
    out.write_bytes(b"an earlier output")
    fails(capsys, ["label", s, "-n", "50", "--fresh", "-o", out], must=[must], keep=[out])


def test_example_duration_bound(tmp_path, capsys):
    s = scene(tmp_path)
    s.write_text(s.read_text().replace("z = 0.8", "z = 0.8\nduration = 1e9"))
    fails(capsys, ["describe", s], must=["example.duration", "physics steps per rollout",
                                         "at most 100000"])
    s.write_text(s.read_text().replace("duration = 1e9", "duration = 0.001"))
    fails(capsys, ["describe", s], must=["shorter than one time step"])


def test_record_duration_bound(capsys, tmp_path):
    fails(capsys, ["record", DIE, "--duration", "1e6", "-o", tmp_path / "r.rrd"],
          must=["--duration 1e+06 s", "at most 100000"])


# ----------------------------------------------------------------------
# 6. tracebacks that became one line

def _mesh_scene(tmp_path, content: bytes, name: str):
    (tmp_path / name).write_bytes(content)
    return scene(tmp_path, object1=f'{{ type = "mesh", file = "{name}" }}')


@pytest.mark.parametrize("name, content, must", [
    ("empty.obj", b"", "no triangles"),
    ("garbage.obj", b"this is not a mesh\n\x00\x01", "no triangles"),
    ("noise.stl", np.random.default_rng(0).bytes(2000), "not a readable mesh"),
    ("flat.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "flat"),
])
def test_bad_mesh_files(tmp_path, capsys, name, content, must):
    s = _mesh_scene(tmp_path, content, name)
    rrd = tmp_path / "r.rrd"
    rrd.write_bytes(b"an earlier recording")
    fails(capsys, ["describe", s], must=[f"object1.shapes[0].file: {name}", must])
    fails(capsys, ["record", s, "-o", rrd], must=[name, must], keep=[rrd])


def test_object2_without_upward_face(tmp_path, capsys):
    import trimesh
    m = trimesh.creation.box(extents=[1.0, 0.6, 0.04])
    m.update_faces(m.face_normals[:, 2] < 0.5)
    m.export(tmp_path / "open.obj")
    s = scene(tmp_path, object2='{ type = "mesh", file = "open.obj", offset = [0, 0, 0.73] }')
    fails(capsys, ["describe", s], must=["no upward-facing surface"])


def test_container_without_floor(tmp_path, capsys):
    s = scene(tmp_path, kind="container")
    facts = tmp_path / "f.lp"
    facts.write_text("% an earlier output\n")
    fails(capsys, ["describe", s, "--facts", facts],
          must=["container 'table' has no floor below its rim"], keep=[facts])


def test_negative_seed_leaves_nothing_behind(tmp_path, capsys):
    out = tmp_path / "d.parquet"
    fails(capsys, ["label", DIE, "-n", "10", "--seed", "-1", "-o", out], must=["--seed -1"])
    assert [p.name for p in tmp_path.iterdir() if not p.name.startswith(".")] == []
    assert main(["label", str(DIE), "-n", "10", "--seed", "0", "--jobs", "1",
                 "--no-progress", "-o", str(out)]) == 0


def test_empty_part_folder_does_not_block_another_seed(tmp_path):
    out = tmp_path / "d.parquet"
    parts = tmp_path / "d.parquet.parts"
    parts.mkdir()
    (parts / "manifest.json").write_text(json.dumps({"seed": 5, "scene_hash": "x"}))
    assert main(["label", str(DIE), "-n", "10", "--seed", "0", "--jobs", "1",
                 "--no-progress", "-o", str(out)]) == 0


def test_huge_n(tmp_path, capsys):
    out = tmp_path / "d.parquet"
    fails(capsys, ["label", DIE, "-n", "10000000000000", "-o", out], must=["between 1 and"])
    fails(capsys, ["run", DIE, "-n", "10000000000000", "--out", tmp_path / "r"],
          must=["between 1 and"])
    assert not out.exists() and not (tmp_path / "r").exists()


def _foreign(path):
    """The table of ``path`` as another tool would rewrite it: no content hash."""
    from qsrsim.sample.dataset import HASH_KEY
    t = pq.read_table(path)
    return t.replace_schema_metadata({k: v for k, v in t.schema.metadata.items()
                                      if k != HASH_KEY})


def test_fit_on_a_string_label_column(tmp_path, small_dataset, capsys):
    t = _foreign(small_dataset)
    labels = ["good" if v == 1 else None if v is None else "bad"
              for v in t.column("label").to_pylist()]
    bad = tmp_path / "s.parquet"
    pq.write_table(t.set_column(t.schema.get_field_index("label"), "label",
                                pa.array(labels, pa.string())), bad)
    lp = tmp_path / "r.lp"
    lp.write_text("% an earlier result\n")
    fails(capsys, ["fit", bad, "-o", lp],
          must=["column 'label' holds string values, expected int8"], keep=[lp])


def test_fit_on_labels_other_than_0_1(tmp_path, small_dataset, capsys):
    t = _foreign(small_dataset)
    labels = [None if v is None else 7 * v for v in t.column("label").to_pylist()]
    bad = tmp_path / "s.parquet"
    pq.write_table(t.set_column(t.schema.get_field_index("label"), "label",
                                pa.array(labels, pa.int8())), bad)
    fails(capsys, ["fit", bad, "-o", tmp_path / "r.lp"], must=["label 7 is not 0, 1 or null"])


# ----------------------------------------------------------------------
# 7. unknown constants

def test_misspelt_scene_constant(tmp_path, capsys):
    s = scene(tmp_path, extra="[consts]\nz_above_hgi = 1000\n")
    out = tmp_path / "d.parquet"
    out.write_bytes(b"an earlier dataset")
    fails(capsys, ["label", s, "-n", "5", "--fresh", "-o", out],
          must=["consts.z_above_hgi: unknown constant", "did you mean z_above_hi?"], keep=[out])


def test_constants_of_the_scenes_own_logic_and_symbolic_ones(tmp_path, capsys):
    (tmp_path / "mine.lp").write_text("#const my_mode = strict.\n#const my_tol = 3.\n"
                                      "my_mode_is(my_mode).\n")
    s = scene(tmp_path, extra='[consts]\nmy_tol = 4\nmy_mode = "loose"\n')
    s.write_text('logic = ["mine.lp"]\n' + s.read_text())
    assert main(["limits", str(s)]) == 0
    s.write_text(s.read_text().replace('my_mode = "loose"', "my_mode = 2"))
    fails(capsys, ["limits", s], must=["consts.my_mode: expects a symbol such as strict"])
    s.write_text(s.read_text().replace("my_mode = 2", 'my_tol2 = "x"'))
    fails(capsys, ["limits", s], must=["consts.my_tol2: unknown constant"])


def test_constant_discovery_reads_every_definition(tmp_path):
    f = tmp_path / "c.lp"
    f.write_text("% #const not_this = 1.\n#const a = 1. #const b=paper.\n"
                 "#const c = -3. #const d = (2*3). [override]\n")
    found = asp.defined_constants([f])
    assert {k: (v.default, v.numeric) for k, v in found.items()} == {
        "a": ("1", True), "b": ("paper", False), "c": ("-3", True), "d": ("(2*3)", True)}
    known = asp.known_constants([f])
    assert {"z_above_hi", "sval_tol_mm", "a", "b"} <= set(known)    # logic/ and allowed.lp


# ----------------------------------------------------------------------
# 9. checksummed datasets

def test_flipped_bytes_are_refused(tmp_path, small_dataset, capsys):
    bad = tmp_path / "flipped.parquet"
    b = bytearray(small_dataset.read_bytes())
    for i in range(len(b) // 3, len(b) // 3 + 400):
        b[i] ^= 0x55
    bad.write_bytes(bytes(b))
    lp = tmp_path / "r.lp"
    lp.write_text("% an earlier result\n")
    err = fails(capsys, ["fit", bad, "-o", lp], keep=[lp])
    assert "flipped.parquet" in err and ("checksum" in err or "corrupt" in err)
    assert not (tmp_path / "r.json").exists()
    # resuming onto the damaged dataset refuses too, and leaves it for inspection
    fails(capsys, ["label", DIE, "-n", "120", "--jobs", "1", "--no-progress", "-o", bad],
          must=["flipped.parquet"], keep=[bad])


def test_changed_values_with_valid_pages_are_refused(tmp_path, small_dataset, capsys):
    t = pq.read_table(small_dataset)             # keeps the metadata and its hash
    x = t.column("x").to_numpy().copy()
    x[:51] += 0.001
    changed = tmp_path / "changed.parquet"
    pq.write_table(t.set_column(t.schema.get_field_index("x"), "x", pa.array(x)), changed,
                   write_page_checksum=True)
    fails(capsys, ["fit", changed, "-o", tmp_path / "r.lp"],
          must=["do not match the content hash"])


def test_datasets_carry_page_checksums_and_a_content_hash(small_dataset):
    from qsrsim.sample.dataset import HASH_KEY, content_hash
    t = pq.read_table(small_dataset, page_checksum_verification=True)
    md = dict(t.schema.metadata)
    want = md.pop(HASH_KEY).decode()
    assert content_hash(t.replace_schema_metadata(md)) == want
    rg = pq.ParquetFile(small_dataset).metadata.row_group(0)
    assert rg.num_rows == 120


def test_resume_redoes_a_damaged_part(tmp_path):
    from qsrsim.sample.dataset import rows_to_table, write_table
    out = tmp_path / "d.parquet"
    assert main(["label", str(DIE), "-n", "60", "--jobs", "1", "--no-progress",
                 "-o", str(out)]) == 0
    whole = pq.read_table(out)
    # leave an interrupted run: one part holding 0..29, then damage it
    parts = tmp_path / "d.parquet.parts"
    parts.mkdir()
    meta = json.loads(whole.schema.metadata[b"qsrsim"])
    meta["n"] = 60
    (parts / "manifest.json").write_text(json.dumps(meta, sort_keys=True))
    part = parts / "part-000000000.parquet"
    write_table(rows_to_table(whole.slice(0, 30).to_pylist(), meta), part)
    out.unlink()
    b = bytearray(part.read_bytes())
    b[len(b) // 4] ^= 0xFF
    part.write_bytes(bytes(b))
    assert main(["label", str(DIE), "-n", "60", "--jobs", "1", "--no-progress",
                 "-o", str(out)]) == 0
    again = pq.read_table(out)
    assert again.column("x").to_pylist() == whole.column("x").to_pylist()


# ----------------------------------------------------------------------
# 10. messages

def test_far_too_large_mesh_names_the_size_and_the_scale(tmp_path, capsys):
    import trimesh
    trimesh.creation.box(extents=[1.6, 1.6, 1.6]).export(tmp_path / "die.obj")
    s = scene(tmp_path, object1='{ type = "mesh", file = "die.obj" }')
    fails(capsys, ["describe", s], must=["die is 1.6 m across", "far too large",
                                         "object1.shapes[0].scale", "0.001"])


def test_help_states_the_bounds(capsys):
    from qsrsim.sample.dataset_run import MAX_INSTANCES
    with pytest.raises(SystemExit):
        main(["label", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert f"1 to {MAX_INSTANCES}" in text and "0 to 2**64-1" in text
