"""Step-2 labelling on the local process pool against Dask, in one run.

For each size N (default 3000 and 30000 die/table instances) it times
``label_dataset`` on:
  * the local pool of 2 processes (its fork start-up included: it is part
    of every local run);
  * a local Dask cluster of 1 worker and of 2 workers (processes, one
    thread each).  Starting the cluster (processes, imports, the version
    check) is timed separately from the work, since a real cluster is
    started once and serves many runs.
Each figure is the median of --repeats runs.  Printed: seconds and
instances/s, Dask's overhead against the local pool (2 workers each) and
the 2-worker efficiency of Dask, T(1 worker) / (2 x T(2 workers)).

Run:  python benchmarks/bench_dask.py [--sizes 3000,30000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "scenes" / "die_table.toml"


def timed_label(scene, d, n, executor, folder):
    from qsrsim.sample.label import label_dataset
    out = Path(folder) / f"d-{time.perf_counter_ns()}.parquet"
    t0 = time.perf_counter()
    res = label_dataset(scene, n, 0, executor.workers, out, progress=False, description=d,
                        executor=executor)
    seconds = time.perf_counter() - t0
    assert res.n == n
    out.unlink()
    return seconds


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="3000,30000")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]

    from qsrsim.core.dask_executor import DaskExecutor
    from qsrsim.core.executor import LocalExecutor
    from qsrsim.describe.example import describe
    from qsrsim.world.scene import load_scene

    scene = load_scene(SCENE)
    d = describe(scene)
    times: dict[tuple[str, int], list[float]] = {}
    startup: dict[str, list[float]] = {"dask1": [], "dask2": []}
    with tempfile.TemporaryDirectory() as folder:
        for _ in range(args.repeats):
            for name in ("local2", "dask1", "dask2"):
                t0 = time.perf_counter()
                if name == "local2":
                    ex = LocalExecutor(2)
                else:
                    ex = DaskExecutor(jobs=int(name[-1]))
                    startup[name].append(time.perf_counter() - t0)
                with ex:
                    for n in sizes:
                        times.setdefault((name, n), []).append(timed_label(scene, d, n, ex,
                                                                           folder))
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"die/table, median of {args.repeats}; Dask cluster start-up (not in the times "
          f"below): 1 worker {statistics.median(startup['dask1']):.2f} s, "
          f"2 workers {statistics.median(startup['dask2']):.2f} s")
    print(f"{'n':>6}  {'local pool, 2':>16}  {'dask, 1 worker':>16}  {'dask, 2 workers':>16}"
          f"  {'dask overhead':>13}  {'2-worker eff.':>13}")
    for n in sizes:
        cells = [f"{med[(k, n)]:6.2f} s {n / med[(k, n)]:5.0f}/s"
                 for k in ("local2", "dask1", "dask2")]
        overhead = med[("dask2", n)] / med[("local2", n)] - 1
        eff = med[("dask1", n)] / (2 * med[("dask2", n)])
        print(f"{n:>6}  {cells[0]:>16}  {cells[1]:>16}  {cells[2]:>16}  "
              f"{overhead:>+12.1%}  {eff:>13.2f}")


if __name__ == "__main__":
    main()
