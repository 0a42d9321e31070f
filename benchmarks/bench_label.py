"""Step-2 throughput: `qsrsim label` against a bare pybullet loop.

Measures, for N die/table instances with J worker processes:
  * the bare loop: the same initial states released in the same pybullet
    world by J processes, nothing else (no measurement, no ASP, no file);
  * the pipeline: qsrsim.sample.label.label_dataset (simulate + measure + describe
    and label in ASP + Parquet), in process;
  * one grounding labelling all N final states (qsrsim.sample.label.label_batch);
  * the whole command `qsrsim label -n N --jobs J` as a subprocess.
Run:  python benchmarks/bench_label.py [-n 3000] [--jobs 2] [--repeats 3]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "scenes" / "die_table.toml"

_SIM = {}


def _bare_init(scene):
    from qsrsim.world.sim import Simulator
    _SIM["sim"] = Simulator(scene, updated=True)


def _bare_chunk(states):
    sim = _SIM["sim"]
    return sum(sim.release(s).steps for s in states)


def bare(scene, states, jobs):
    chunks = [states[i:i + 25] for i in range(0, len(states), 25)]
    t = time.perf_counter()
    with mp.get_context("fork").Pool(jobs, initializer=_bare_init, initargs=(scene,)) as pool:
        steps = sum(pool.imap(_bare_chunk, chunks))
    return time.perf_counter() - t, steps


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("-n", type=int, default=3000)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    from qsrsim.sample import label
    from qsrsim.describe.example import describe
    from qsrsim.sample.limits import compute_limits, sample
    from qsrsim.world.scene import load_scene

    scene = load_scene(SCENE)
    d = describe(scene)
    states = sample(compute_limits(d).si, args.n, 0)

    bare_t, pipe_t, cmd_t = [], [], []
    for r in range(args.repeats):
        t, steps = bare(scene, states, args.jobs)
        bare_t.append(t)
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            res = label.label_dataset(scene, args.n, 0, args.jobs, Path(tmp) / "d.parquet",
                                      progress=False, description=d)
            pipe_t.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "qsrsim", "label", str(SCENE), "-n", str(args.n),
                            "--jobs", str(args.jobs), "-o", str(Path(tmp) / "c.parquet")],
                           check=True, capture_output=True)
            cmd_t.append(time.perf_counter() - t0)

    from qsrsim.sample.worker import close_worker_scenes, scene_ref
    base = d.label_base()
    results = label.simulate_chunk(label.ChunkTask(scene_ref(scene, d.model, base), 0, states))
    close_worker_scenes()
    ground_t = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        label.label_batch(scene, base, results)
        ground_t.append(time.perf_counter() - t0)

    b, p, c, g = (statistics.median(x) for x in (bare_t, pipe_t, cmd_t, ground_t))
    print(f"die/table, n={args.n}, jobs={args.jobs}, median of {args.repeats} "
          f"({res.desired} desired, {res.undesired} undesired, {steps / args.n:.0f} steps/instance)")
    print(f"bare pybullet loop      {b:6.2f} s  {args.n / b:7.0f} instances/s")
    print(f"label_dataset pipeline  {p:6.2f} s  {args.n / p:7.0f} instances/s  "
          f"ratio to bare {b / p:.2f}")
    print(f"one grounding, {args.n} final states: {g * 1000:.0f} ms")
    print(f"`qsrsim label -n {args.n} --jobs {args.jobs}` command: {c:.2f} s")


if __name__ == "__main__":
    main()
