"""What a worker spends per release besides the physics (issue 16).

In one process, die/table (or the scene given): N sampled states are
released once in a worker's world (the physics, CPU seconds), then the
same rollouts are replayed R times through the worker's own steps without
the physics: measuring the final states and the starts into measured/23's
integers (``simulate_chunk`` with the releases replayed), one labelling
grounding of the chunk (``label_batch``) and the chunk's Arrow table
(``chunk_table``).  Prints the minimum over the R replays of each, in µs
per release and as a share of the physics.  CPU time (``process_time``),
not wall time: the machine's speed drifts, and the minimum is the least
disturbed replay.  Not a test; the figures depend on the machine.

Run:  python benchmarks/bench_worker.py [-n 3000] [--repeats 5] [--scene scenes/die_table.toml]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "die_table.toml"))
    args = ap.parse_args()

    from qsrsim.describe.example import describe
    from qsrsim.sample import batch_labels, chunks
    from qsrsim.sample.limits import compute_limits
    from qsrsim.sample.worker import scene_ref, worker_scene
    from qsrsim.world.scene import load_scene

    scene = load_scene(args.scene)
    d = describe(scene)
    states = np.asarray(compute_limits(d).sample(args.n, 0), dtype=float)
    ref = scene_ref(scene, d.model, d.label_base())
    w = worker_scene(ref)
    release = w.sim.release
    t = time.process_time()
    rollouts = [release(s) for s in states]
    physics = time.process_time() - t
    task = chunks.ChunkTask(ref, 0, states)
    best: dict[str, float] = {}
    try:
        for _ in range(args.repeats):
            replay = iter(rollouts)
            w.sim.release = lambda params, replay=replay: next(replay)
            t = time.process_time()
            results = chunks.simulate_chunk(task)
            measured = time.process_time() - t
            t = time.process_time()
            labels = batch_labels.label_batch(w.scene, w.base, results)
            grounding = time.process_time() - t
            t = time.process_time()
            chunks.chunk_table(states, results, labels, 0, None, ())
            table = time.process_time() - t
            for k, v in (("measure finals and starts", measured),
                         ("label_batch (one grounding)", grounding), ("chunk_table", table)):
                best[k] = min(best.get(k, float("inf")), v)
    finally:
        w.sim.release = release
    n = args.n
    print(f"{scene.name}, {n} releases: physics {physics:.2f} CPU s "
          f"({physics / n * 1e6:.0f} µs per release); besides it, minimum of "
          f"{args.repeats} replays:")
    for k, v in best.items():
        print(f"  {k:<30} {v / n * 1e6:6.0f} µs per release ({v / physics:.3f} of the physics)")
    total = sum(best.values())
    print(f"  {'all':<30} {total / n * 1e6:6.0f} µs per release "
          f"({total / physics:.3f} of the physics)")


if __name__ == "__main__":
    main()
