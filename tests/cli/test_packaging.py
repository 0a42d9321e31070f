"""The wheel ships logic/ as package data, found by qsrsim.core.paths.logic_dir()."""

import os
import subprocess
import sys
import zipfile

import pytest
from helpers import ROOT


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    pytest.importorskip("hatchling")
    out = tmp_path_factory.mktemp("wheel")
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                        "-q", "-w", str(out), str(ROOT)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    (whl,) = out.glob("qsrsim-*.whl")
    return whl


def test_wheel_contains_every_encoding(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    lps = list((ROOT / "logic").rglob("*.lp"))
    assert any(lp.parent.name == "show" for lp in lps)  # subfolders ship too
    for lp in lps:
        assert f"qsrsim/logic/{lp.relative_to(ROOT / 'logic').as_posix()}" in names


def test_installed_copy_works_outside_the_checkout(wheel, tmp_path):
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    env = dict(os.environ, PYTHONPATH=str(site))
    r = subprocess.run([sys.executable, "-c",
                        "from qsrsim.core.paths import logic_dir; print(logic_dir())"],
                       capture_output=True, text=True, cwd=tmp_path, env=env)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == str(site / "qsrsim" / "logic")
    r = subprocess.run([sys.executable, "-m", "qsrsim", "vocabulary", "--aspect", "p2"],
                       capture_output=True, text=True, cwd=tmp_path, env=env)
    assert r.returncode == 0 and len(r.stdout.splitlines()) == 9, r.stderr
