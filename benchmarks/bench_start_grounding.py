"""Grounding cost of the starts (issue 16): label N die/table instances
with and without their start states.

Simulates N releases once in process (``simulate_chunk``, the workers'
code: final and start measurements as the workers give them), then times
``label_batch`` on them as they are, and on the same results with the
start measurements removed (final states only).  Prints medians in ms and the
ratio.  Not a test: the figures depend on the machine.

Run:  python benchmarks/bench_start_grounding.py [-n 3000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    from qsrsim.describe.example import describe
    from qsrsim.sample import batch_labels, chunks
    from qsrsim.sample.limits import compute_limits, sample
    from qsrsim.sample.worker import close_worker_scenes, scene_ref
    from qsrsim.world.scene import load_scene
    scene = load_scene(ROOT / "scenes" / "die_table.toml")
    d = describe(scene)
    base = d.label_base()
    states = sample(compute_limits(d).si, args.n, 0)
    ref = scene_ref(scene, d.model, base)
    with_starts = chunks.simulate_chunk(chunks.ChunkTask(ref, 0, states))
    close_worker_scenes()

    def final_only(r):      # the workers' compact measurements without the start
        if r.compact is None:
            return r
        return dataclasses.replace(r, compact=(r.compact[0], None))
    without = [final_only(r) for r in with_starts]
    facts = [len(batch_labels.label_symbols(rs)) for rs in (with_starts, without)]
    times = {"with starts": [], "final only": []}
    for _ in range(args.repeats):
        for name, rs in (("with starts", with_starts), ("final only", without)):
            t0 = time.perf_counter()
            batch_labels.label_batch(scene, base, rs)
            times[name].append(time.perf_counter() - t0)
    w, f = (statistics.median(times[k]) * 1000 for k in ("with starts", "final only"))
    print(f"label_batch, {args.n} die/table instances, median of {args.repeats}")
    print(f"  with starts  {w:7.0f} ms  ({facts[0]} measured/23 facts)")
    print(f"  final only   {f:7.0f} ms  ({facts[1]} measured/23 facts)")
    print(f"  ratio        {w / f:7.2f}")


if __name__ == "__main__":
    main()
