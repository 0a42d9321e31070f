"""Parent-process CPU of one ``qsrsim run``, stage by stage.

    PYTHONPATH=TREE/src python benchmarks/run_stages.py OUT [SCENE]

Wraps the run's stage functions (those that exist in the checked-out
tree: ``label_dataset``, ``straddle_region``, ``propose``, ``fit_safe``,
``fit_training``, ``measure``, ``validate`` and others) with
``time.process_time`` and prints, at exit, the CPU seconds of each, the
import of ``qsrsim.pipeline.run``, the whole parent (``SELF``) and its
waited-for children (``CHILD``: the pool's workers).  Run it against two
worktrees to see where :mod:`run_cpu`'s difference lies.  OUT is removed
first.
"""

from __future__ import annotations

import atexit
import functools
import importlib
import resource
import runpy
import shutil
import sys
import time

STAGES = [("qsrsim.sample.sampling", "label_dataset"), ("qsrsim.pipeline.safety", "measure"),
          ("qsrsim.pipeline.fitting", "fit_training"), ("qsrsim.pipeline.fitting", "fit_safe"),
          ("qsrsim.learn.certify", "straddle_region"), ("qsrsim.learn.certify", "propose"),
          ("qsrsim.pipeline.validation", "validate"), ("qsrsim.allow.pddl", "add_allowed_file"),
          ("qsrsim.present.render", "render_states"), ("qsrsim.pipeline.run", "label_fresh")]


def main() -> None:
    out = sys.argv[1]
    scene = sys.argv[2] if len(sys.argv) > 2 else "scenes/die_table.toml"
    shutil.rmtree(out, ignore_errors=True)
    spent: dict[str, float] = {}
    t0 = time.process_time()
    importlib.import_module("qsrsim.pipeline.run")
    spent["import"] = time.process_time() - t0
    for module, name in STAGES:
        try:
            mod = importlib.import_module(module)
        except ImportError:
            continue
        fn = getattr(mod, name, None)
        if fn is None:
            continue

        def timed(*a, _fn=fn, _name=name, **k):
            t = time.process_time()
            try:
                return _fn(*a, **k)
            finally:
                spent[_name] = spent.get(_name, 0.0) + time.process_time() - t

        timed = functools.wraps(fn)(timed)
        for m in list(sys.modules.values()):      # the importers' names too
            if m is not None and getattr(m, name, None) is fn:
                setattr(m, name, timed)

    def report():
        own = resource.getrusage(resource.RUSAGE_SELF)
        kids = resource.getrusage(resource.RUSAGE_CHILDREN)
        print(" ".join(f"{k} {v:.2f}" for k, v in spent.items()),
              f"SELF {own.ru_utime + own.ru_stime:.2f}",
              f"CHILD {kids.ru_utime + kids.ru_stime:.2f}", file=sys.stderr)

    atexit.register(report)
    sys.argv = ["qsrsim", "run", scene, "--out", out, "--no-progress"]
    runpy.run_module("qsrsim", run_name="__main__")


if __name__ == "__main__":
    main()
