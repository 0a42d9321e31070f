"""qsrsim: simulation-based avoidance of external faults in release actions.

The package follows the four steps of the paper "Simulation-based approach
for avoiding external faults": describe an example simulation in ASP
(``qsrsim.describe``), derive parameter limits and label sampled releases
(``qsrsim.sample``), learn N-Bins (``qsrsim.learn``), and assert the result
back into ASP and PDDL as ``allowed/3`` (``qsrsim.allow``).
``qsrsim.world`` holds the scene and the simulator, ``qsrsim.pipeline``
chains the steps, ``qsrsim.present`` writes recordings and reports, and
``qsrsim.commands`` is the command line.

The names below are the public API; they are imported on first use so that
``import qsrsim`` (and the CLI's start-up) stays light.
"""

from __future__ import annotations

import importlib

from qsrsim.core.params import PARAMETERS

__version__ = "0.1.0"

_PUBLIC = {
    "NBinsClassifier": "qsrsim.learn.nbins",
    "NBinsResult": "qsrsim.learn.results",
    "read_results": "qsrsim.learn.results",
    "Simulator": "qsrsim.world.sim",
    "Scene": "qsrsim.world.scene",
    "load_scene": "qsrsim.world.scene",
    "Description": "qsrsim.describe.example",
    "compute_limits": "qsrsim.sample.limits",
    "label_dataset": "qsrsim.sample.sampling",
    "load_training": "qsrsim.sample.dataset",
    "run_scene": "qsrsim.pipeline.run",
    "evaluate_scene": "qsrsim.pipeline.evaluate",
    "query": "qsrsim.allow.query",
    "add_allowed_file": "qsrsim.allow.pddl",
    "Recorder": "qsrsim.present.record",
    "InputError": "qsrsim.core.errors",
}

__all__ = ["PARAMETERS", "__version__", *_PUBLIC]


def __getattr__(name: str):
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'qsrsim' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(__all__)
