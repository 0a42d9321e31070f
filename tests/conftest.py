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
