import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCENES = ROOT / "scenes"


def run_cli(*args, cwd=None, timeout=600, input=None):
    """Run ``python -m qsrsim ARGS``; returns the CompletedProcess."""
    env = dict(os.environ)
    env.setdefault("PYTHONUNBUFFERED", "1")
    return subprocess.run([sys.executable, "-m", "qsrsim", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd or ROOT,
                          timeout=timeout, env=env, input=input)


@pytest.fixture
def cli():
    return run_cli


@pytest.fixture(scope="session")
def die_scene():
    from qsrsim.world.scene import load_scene
    return load_scene(SCENES / "die_table.toml")


#: the smallest valid scene file (a die over a table top), for tests to extend
MINIMAL_SCENE = """
name = "t"
[object1]
name = "die"
mass = 0.02
shapes = [ { type = "box", size = [0.04, 0.04, 0.04] } ]
[object2]
name = "table"
shapes = [ { type = "box", size = [1.0, 0.6, 0.04], offset = [0.0, 0.0, 0.73] } ]
[example]
z = 0.8
"""


@pytest.fixture(autouse=True, scope="session")
def _decomposition_cache(tmp_path_factory):
    """CoACD results of the tests go to a folder of the session, not ~/.cache."""
    os.environ["QSRSIM_CACHE"] = str(tmp_path_factory.mktemp("qsrsim-cache"))
    yield
