"""A scene's own ASP files (`logic = [...]`): loaded with the vocabulary, errors named."""

import textwrap

import pyarrow.parquet as pq
from helpers import ROOT

DIE = (ROOT / "scenes" / "die_table.toml").read_text()
BASE = "\n".join(l for l in DIE.splitlines() if not l.startswith(("operator", "problem")))


def scene_with(tmp_path, lp_text, name="extra.lp"):
    (tmp_path / name).write_text(textwrap.dedent(lp_text))
    text = BASE.replace('action = "release"', f'action = "release"\nlogic = ["{name}"]')
    path = tmp_path / "s.toml"
    path.write_text(text)
    return path


def test_own_rules_change_labels_and_limits(tmp_path, cli):
    # a stricter customer: only releases in the west half of the table count as
    # desired, and the constant of the release band is overridden in ASP
    scene = scene_with(tmp_path, """
        #const z_above_hi = 40. [override]
        label_mismatch(I,p1) :- instance(I), origin_xy(final(I),_,X,_), X > 0.
    """)
    r = cli("limits", scene, "--json")
    assert r.returncode == 0, r.stderr
    import json
    # the lowest point at most 40 mm above the top (0.75 m); the origin is
    # 20 mm (upright) up to half the die's diagonal above the lowest point
    above = json.loads(r.stdout)["limits"]["z"][1] - 0.75 - 0.04
    assert 0.02 <= above <= 0.02 * 3 ** 0.5 + 0.0011
    out = tmp_path / "d.parquet"
    r = cli("label", scene, "-n", 200, "-o", out)
    assert r.returncode == 0, r.stderr
    rows = pq.read_table(out).to_pylist()
    assert rows and all(row["label"] == 0 for row in rows if row["x"] > 0.01)
    assert any(row["label"] == 1 for row in rows if row["x"] < -0.01)


def test_redefined_constant_is_one_clear_error(tmp_path, cli):
    scene = scene_with(tmp_path, "#const z_above_hi = 40.\n", name="clash.lp")
    r = cli("limits", scene)
    lines = [l for l in r.stderr.splitlines() if l.strip()]
    assert r.returncode == 2 and len(lines) == 1
    assert "clash.lp" in lines[0] and "redefinition of constant" in lines[0]


def test_bad_user_lp_is_one_clear_error(tmp_path, cli):
    scene = scene_with(tmp_path, "holds(S,p1,broken :- state(S).\n", name="broken.lp")
    r = cli("describe", scene)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = [l for l in r.stderr.splitlines() if l.strip()]
    assert len(lines) == 1 and "broken.lp" in lines[0]


def test_missing_user_lp(tmp_path, cli):
    path = tmp_path / "s.toml"
    path.write_text(BASE.replace('action = "release"', 'action = "release"\nlogic = ["nope.lp"]'))
    r = cli("describe", path)
    assert r.returncode == 2 and "logic" in r.stderr and "nope.lp" in r.stderr
