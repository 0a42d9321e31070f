"""Step-2 labelling on the local process pool against Dask, in one run.

For each size N (default 3000 and 30000 die/table instances) it times
``label_dataset`` on:
  * the local pool of 2 processes (its fork start-up included: it is part
    of every local run);
  * a local Dask cluster of 1 worker and of 2 workers (processes, one
    thread each), through :class:`qsrsim.core.dask_executor.DaskExecutor`.
    Starting the cluster (processes, imports, the version check) is timed
    separately from the work, since a real cluster is started once and
    serves many runs;
  * with ``--local1``, the calling process alone (``--jobs 1``), the
    baseline of the 1-worker cluster.
One executor serves every size of a repeat, in the order given (so the
first size also pays for building each worker's simulator, on every
executor alike).  The configurations alternate within each repeat, so a
change of the machine's load spreads over all of them.

Besides wall time it reads, for each timed run, the CPU seconds of the
calling process (client; for the local cluster also the scheduler and the
nannies, which run in it as threads) and of its child processes (the
workers), and the 1-minute load average before and after.  That shows
whether the scheduler competes with the workers for the cores, and how much
CPU each instance costs on each executor.  With other sessions busy the CPU
figures are the ones to read: Linux (``kernel.sched_autogroup_enabled``)
shares the cores between sessions, so this benchmark's workers together
get its session's share whether they are 1 or 2, and wall-time efficiency
falls towards 0.5 whatever the executor does.

Printed: seconds and instances/s (median of --repeats), Dask's overhead
against the local pool (2 workers each), the 2-worker efficiency of Dask
T(1 worker) / (2 x T(2 workers)), and the CPU split.

Run:  python benchmarks/bench_dask.py [--sizes 3000,30000] [--repeats 3] [--local1]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import psutil  # a dependency of distributed

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "scenes" / "die_table.toml"


def _children_cpu() -> dict[int, float]:
    out = {}
    for p in psutil.Process().children(recursive=True):
        try:
            t = p.cpu_times()
            out[p.pid] = t.user + t.system
        except psutil.Error:
            pass
    return out


def timed_label(scene, d, n, executor, folder) -> dict:
    """One ``label_dataset`` run: wall and CPU seconds, load before and after."""
    from qsrsim.sample.sampling import label_dataset
    out = Path(folder) / f"d-{time.perf_counter_ns()}.parquet"
    load0 = os.getloadavg()[0]
    kids0 = _children_cpu()
    cpu0 = time.process_time()
    t0 = time.perf_counter()
    res = label_dataset(scene, n, 0, executor.workers, out, progress=False, description=d,
                        executor=executor)
    seconds = time.perf_counter() - t0
    client_cpu = time.process_time() - cpu0
    kids1 = _children_cpu()
    # worker processes: what each used during the run (a new one from 0)
    workers_cpu = sum(v - kids0.get(pid, 0.0) for pid, v in kids1.items())
    assert res.n == n
    out.unlink()
    return {"seconds": seconds, "client_cpu": client_cpu, "workers_cpu": workers_cpu,
            "load": (load0, os.getloadavg()[0])}


def _med(runs, key):
    return statistics.median(r[key] for r in runs)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="3000,30000")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--local1", action="store_true",
                    help="also time the calling process alone (--jobs 1)")
    args = ap.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]

    from qsrsim.core.dask_executor import DaskExecutor
    from qsrsim.core.executor import LocalExecutor
    from qsrsim.describe.example import describe
    from qsrsim.world.scene import load_scene

    scene = load_scene(SCENE)
    d = describe(scene)
    names = (["local1"] if args.local1 else []) + ["local2", "dask1", "dask2"]
    runs: dict[tuple[str, int], list[dict]] = {}
    startup: dict[str, list[float]] = {"dask1": [], "dask2": []}
    loads = [os.getloadavg()]
    t_all = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        for rep in range(args.repeats):
            # rotate the order so no configuration always runs first
            order = names[rep % len(names):] + names[:rep % len(names)]
            for name in order:
                t0 = time.perf_counter()
                if name.startswith("local"):
                    ex = LocalExecutor(int(name[-1]))
                else:
                    ex = DaskExecutor(jobs=int(name[-1]))
                    startup[name].append(time.perf_counter() - t0)
                with ex:
                    for n in sizes:
                        r = timed_label(scene, d, n, ex, folder)
                        runs.setdefault((name, n), []).append(r)
                        print(f"  repeat {rep + 1} {name:>6} n={n:>6}: {r['seconds']:7.2f} s, "
                              f"client CPU {r['client_cpu']:6.2f} s, workers CPU "
                              f"{r['workers_cpu']:7.2f} s, load {r['load'][0]:.2f} -> "
                              f"{r['load'][1]:.2f}", flush=True)
    loads.append(os.getloadavg())

    print()
    print(f"die/table, median of {args.repeats}; {os.cpu_count()} cores; load average "
          f"(1, 5, 15 min) at start {', '.join(f'{v:.2f}' for v in loads[0])}, at end "
          f"{', '.join(f'{v:.2f}' for v in loads[1])}; whole run "
          f"{time.perf_counter() - t_all:.0f} s")
    print(f"Dask cluster start-up (not in the times below): 1 worker "
          f"{statistics.median(startup['dask1']):.2f} s, 2 workers "
          f"{statistics.median(startup['dask2']):.2f} s")
    head = "".join(f"  {k:>17}" for k in names)
    print(f"{'n':>6}{head}  {'dask overhead':>13}  {'2-worker eff.':>13}")
    for n in sizes:
        cells = "".join(f"  {_med(runs[(k, n)], 'seconds'):7.2f} s "
                        f"{n / _med(runs[(k, n)], 'seconds'):5.0f}/s" for k in names)
        overhead = _med(runs[("dask2", n)], "seconds") / _med(runs[("local2", n)], "seconds") - 1
        eff = _med(runs[("dask1", n)], "seconds") / (2 * _med(runs[("dask2", n)], "seconds"))
        print(f"{n:>6}{cells}  {overhead:>+12.1%}  {eff:>13.2f}")
    print()
    print("CPU (medians): client process = client (+ scheduler and nannies for Dask); "
          "workers = the worker processes")
    print(f"{'n':>6}  {'executor':>8}  {'client CPU s':>12}  {'share of cores':>14}  "
          f"{'workers CPU s':>13}  {'worker ms/inst.':>15}")
    for n in sizes:
        for k in names:
            rs = runs[(k, n)]
            wall, client, workers = (_med(rs, "seconds"), _med(rs, "client_cpu"),
                                     _med(rs, "workers_cpu"))
            if k == "local1":      # the work runs in the calling process itself
                client, workers = 0.0, client
            share = client / (wall * (os.cpu_count() or 1))
            print(f"{n:>6}  {k:>8}  {client:>12.2f}  {share:>14.1%}  {workers:>13.2f}  "
                  f"{1000 * workers / n:>15.3f}")
    print()
    print("In CPU seconds (what the wall times become when other sessions take the "
          "cores: Linux shares CPU between sessions, so a second worker then splits its "
          "session's share instead of adding a core):")
    for n in sizes:
        cpu = {k: _med(runs[(k, n)], "client_cpu") + _med(runs[(k, n)], "workers_cpu")
               for k in names}
        w = {k: _med(runs[(k, n)], "workers_cpu") for k in names}
        busy = {k: w[k] / _med(runs[(k, n)], "seconds") for k in names}
        print(f"{n:>6}: Dask's CPU overhead (client + workers, 2 workers against the local "
              f"pool of 2) {cpu['dask2'] / cpu['local2'] - 1:+.1%}; worker CPU per instance "
              f"1 worker / 2 workers {w['dask1'] / w['dask2']:.2f}; cores the workers kept "
              "busy: " + ", ".join(f"{k} {busy[k]:.2f}" for k in names))


if __name__ == "__main__":
    main()
