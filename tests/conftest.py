"""Fixtures and hooks of the whole suite; the plain helpers are in helpers.py."""

import os

import pytest
from helpers import SCENES, run_cli


@pytest.fixture
def cli():
    return run_cli


@pytest.fixture(scope="session")
def die_scene():
    from qsrsim.world.scene import load_scene
    return load_scene(SCENES / "die_table.toml")


@pytest.fixture(autouse=True, scope="session")
def _caches_under_tmp(tmp_path_factory):
    """Every cache the tests fill goes to folders of the session, not ~/.cache:
    CoACD's results (``QSRSIM_CACHE``) and the PDDL grammar's analysis
    (``XDG_CACHE_HOME``); child processes inherit both."""
    os.environ["QSRSIM_CACHE"] = str(tmp_path_factory.mktemp("qsrsim-cache"))
    os.environ["XDG_CACHE_HOME"] = str(tmp_path_factory.mktemp("xdg-cache"))
    yield
