"""Do repaired releases land desired?  Measured in simulation.

For a finished ``qsrsim run`` folder: take up to ``-k`` (default 100) fresh
releases (``fresh.parquet``) that the default allowed/3 refuses, repair each
with ``logic/repair.lp`` (one clingo optimisation per state, ``--margin``),
release the repaired states in the updated model, label them in ASP and
print how many landed desired, with the Wilson 95 % interval.

    python benchmarks/safe_repair.py scenes/die_table.toml runs/die_table [-k 100] [--margin 0.1]

Writes nothing; prints one line per scene (and ``--json`` the figures).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene")
    ap.add_argument("run", type=Path)
    ap.add_argument("-k", type=int, default=100)
    ap.add_argument("--margin", type=float, default=0.1)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)

    from qsrsim.allow.query import query
    from qsrsim.core.stats import wilson_interval
    from qsrsim.describe.example import describe
    from qsrsim.learn.result_files import read_results
    from qsrsim.pipeline.validation import simulate_states
    from qsrsim.sample.batch_labels import describe_rollouts
    from qsrsim.sample.dataset import load_training
    from qsrsim.world.scene import load_scene

    scene = load_scene(args.scene)
    result = read_results(args.run / "nbins.lp")
    fresh = load_training(args.run / "fresh.parquet")
    u = result.unit_scale
    X = np.rint(fresh.X * u).astype(np.int64)
    refused = np.flatnonzero(result.predict_safe(X) == 0)[: args.k]
    t0 = time.perf_counter()
    repaired, moved = [], []
    for i in refused:
        ans = query(result, dict(zip(result.parameters, map(int, X[i]))), repair=True,
                    margin=args.margin)
        if ans["allowed"] or ans["no_repair"]:
            continue
        repaired.append([ans["repair_state"][p] for p in result.parameters])
        moved.append(len(ans["repair"]))
    solve_s = time.perf_counter() - t0
    figures = {"scene": scene.name, "refused": int(len(refused)), "repaired": len(repaired),
               "margin": args.margin}
    if repaired:
        d = describe(scene)
        states = np.array(repaired)
        assert result.predict_safe(np.rint(states * u)).all(), "a repair is not allowed"
        labels = [lab for _, _, lab in describe_rollouts(scene, d, simulate_states(scene, states))]
        good = sum(1 for v in labels if v == 1)
        usable = sum(1 for v in labels if v is not None)
        lo, hi = wilson_interval(good, usable)
        figures.update(desired=good, usable=usable, rate=good / usable if usable else None,
                       lower=lo, upper=hi, mean_parameters_moved=float(np.mean(moved)),
                       seconds_per_repair=solve_s / len(refused))
        print(f"{scene.name}: {len(refused)} refused fresh releases, {len(repaired)} repaired "
              f"(margin {args.margin}), {good} of {usable} landed desired "
              f"({good / usable:.3f}, Wilson 95 % [{lo:.3f}, {hi:.3f}]); "
              f"{np.mean(moved):.1f} parameters moved on average; "
              f"{1000 * solve_s / len(refused):.0f} ms per repair query")
    else:
        print(f"{scene.name}: {len(refused)} refused fresh releases, none repaired "
              "(the default allowed/3 has no safe box)")
    if args.json:
        print(json.dumps(figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
