"""Step-2 throughput: `qsrsim label` against the bare physics (issue 16).

For N die/table instances with J worker processes, median of R runs in
one run of this script, each of the first three timed as a whole process:
  * bare: ``benchmarks/bare_release.py STATES.npy --jobs J``, a program in
    plain pybullet (no qsrsim code) releasing the very states the command
    samples (written to STATES.npy first) with the same physics and rest
    rule; its physics steps are checked against the dataset's ``steps``;
  * command: ``qsrsim label scenes/die_table.toml -n N --jobs J``;
  * start-up: ``qsrsim label scenes/die_table.toml -n 2 --jobs 1``, and
    for reference the floor under it: a process that only imports the
    libraries the command needs (numpy, pyarrow.parquet, shapely, clingo,
    pybullet);
and in process:
  * pipeline: ``qsrsim.sample.sampling.label_dataset`` (simulate, measure,
    describe and label in ASP, Parquet);
  * grounding: one ``label_batch`` of the N instances as the workers
    write them (final state and start, ``measured/23``), and of their N
    final states alone (the issue's measure, from before starts were
    described).
and, since this machine's speed drifts, the two side by side: bare and
command with one worker each started together, so that both run on
their own core under the same conditions (``--jobs 1``; the ratio of
their wall times is the command's cost per release, start-up included).
Prints the medians, min and max, and the ratios to bare; as this
machine's speed drifts from minute to minute, also the median of the
ratios of each repeat's command to the bare run just before it (paired);
for the whole
processes also the CPU seconds (user + system, the process and its
workers: less sensitive than wall time to others using the machine) and,
for the command, the peak resident memory of its parent process and of
its largest worker.  Before timing, qsrsim's modules are compiled to
bytecode (``compileall``), as ``pip install`` does: with
``PYTHONDONTWRITEBYTECODE`` set, an editable install would otherwise
compile them at every start.  Not a test: the figures depend on the
machine (and on who else uses it); the load average is printed.

Run:  python benchmarks/bench_label.py [-n 3000] [--jobs 2] [--repeats 3]
"""

from __future__ import annotations

import argparse
import compileall
import dataclasses
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "scenes" / "die_table.toml"
BARE = ROOT / "benchmarks" / "bare_release.py"


def timed(cmd) -> tuple[float, str, float]:
    """Wall seconds, stdout and CPU seconds (the process and its children)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    t = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode:
        sys.exit(f"{' '.join(map(str, cmd))} failed: {r.stderr.strip()}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return t, r.stdout + r.stderr, cpu


#: runs ``qsrsim`` as ``python -m qsrsim`` does, then reports the peak
#: resident memory of this (parent) process and of its largest worker
MEASURED_MAIN = ("import resource, sys\n"
                 "from qsrsim.cli import main\n"
                 "rc = main(sys.argv[1:])\n"
                 "me = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
                 "kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss\n"
                 "print(f'maxrss {me} {kids}', file=sys.stderr)\n"
                 "sys.exit(rc)\n")


#: the libraries `qsrsim label` cannot start without, imported and nothing else
FLOOR = ("import os, sys\n"
         "import numpy, pyarrow, pyarrow.parquet, shapely, clingo\n"
         "null = os.open(os.devnull, os.O_WRONLY); saved = os.dup(1); os.dup2(null, 1)\n"
         "import pybullet\n"
         "os.dup2(saved, 1)\n")


def label_cmd(n, jobs, out):
    return [sys.executable, "-c", MEASURED_MAIN, "label", str(SCENE), "-n", str(n),
            "--seed", "0", "--jobs", str(jobs), "--fresh", "--no-progress", "-o", str(out)]


def side_by_side(a, b) -> tuple[float, float]:
    """Wall seconds of two commands started at the same moment."""
    t0 = time.perf_counter()
    pa_ = subprocess.Popen(a, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=ROOT)
    pb_ = subprocess.Popen(b, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=ROOT)
    done = {}
    while len(done) < 2:
        for name, proc in (("a", pa_), ("b", pb_)):
            if name not in done and proc.poll() is not None:
                done[name] = time.perf_counter() - t0
                if proc.returncode:
                    sys.exit(f"{a if name == 'a' else b} failed: {proc.stderr.read().decode()}")
        time.sleep(0.01)
    return done["a"], done["b"]


def maxrss(text: str) -> tuple[float, float]:
    """(parent, largest worker) peak resident memory in MB from MEASURED_MAIN."""
    me, kids = next(ln for ln in text.splitlines() if ln.startswith("maxrss")).split()[1:]
    return int(me) / 1024, int(kids) / 1024


def line(name, xs, bare=None):
    m = statistics.median(xs)
    text = f"{name:<34} {m:7.3f} s  (min {min(xs):.3f}, max {max(xs):.3f})"
    if bare is not None:
        text += f"  ratio to bare {m / bare:.2f}"
    return text


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", type=int, default=3000)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    import pyarrow.parquet as pq

    from qsrsim import PARAMETERS
    from qsrsim.describe.example import describe
    from qsrsim.sample import batch_labels, chunks, sampling
    from qsrsim.sample.limits import compute_limits
    from qsrsim.sample.worker import close_worker_scenes, scene_ref
    from qsrsim.world.scene import load_scene

    compileall.compile_dir(str(ROOT / "src" / "qsrsim"), quiet=1)
    scene = load_scene(SCENE)
    d = describe(scene)
    states = np.asarray(compute_limits(d).sample(args.n, 0), dtype=float)  # as the command
    times = {k: [] for k in ("bare", "command", "startup", "pipeline", "grounding",
                             "grounding_final")}
    cpu = {k: [] for k in ("bare", "command", "startup", "floor")}
    times["floor"] = []
    side: list[float] = []
    memory = []
    loads = [os.getloadavg()]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        npy = tmp / "states.npy"
        np.save(npy, states)
        bare_steps = cmd_steps = None
        for r in range(args.repeats):
            t, out, c = timed([sys.executable, str(BARE), str(npy), "--jobs", str(args.jobs)])
            times["bare"].append(t)
            cpu["bare"].append(c)
            bare_steps = int(out.split()[-1])
            t, out, c = timed(label_cmd(args.n, args.jobs, tmp / "c.parquet"))
            times["command"].append(t)
            cpu["command"].append(c)
            memory.append(maxrss(out))
            t, _, c = timed(label_cmd(2, 1, tmp / "s.parquet"))
            times["startup"].append(t)
            cpu["startup"].append(c)
            t, _, c = timed([sys.executable, "-c", FLOOR])
            times["floor"].append(t)
            cpu["floor"].append(c)
            tb, tc = side_by_side([sys.executable, str(BARE), str(npy), "--jobs", "1"],
                                  label_cmd(args.n, 1, tmp / "side.parquet"))
            side.append(tc / tb)
            loads.append(os.getloadavg())
            t0 = time.perf_counter()
            res = sampling.label_dataset(scene, args.n, 0, args.jobs, tmp / f"p{r}.parquet",
                                      progress=False, description=d)
            times["pipeline"].append(time.perf_counter() - t0)
        table = pq.read_table(tmp / "c.parquet").sort_by("instance")
        same_states = np.array_equal(
            np.column_stack([table.column(p).to_numpy() for p in PARAMETERS]), states)
        cmd_steps = int(np.sum(table.column("steps").to_numpy()))

    base = d.label_base()
    results = chunks.simulate_chunk(chunks.ChunkTask(scene_ref(scene, d.model, base), 0,
                                                   list(states)))
    close_worker_scenes()
    finals = [dataclasses.replace(r, compact=(r.compact[0], None)) if r.compact else r
              for r in results]
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        batch_labels.label_batch(scene, base, results)
        times["grounding"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        batch_labels.label_batch(scene, base, finals)
        times["grounding_final"].append(time.perf_counter() - t0)

    loads.append(os.getloadavg())
    b = statistics.median(times["bare"])
    bc = statistics.median(cpu["bare"])
    print(f"die/table, n={args.n}, jobs={args.jobs}, median of {args.repeats} "
          f"({res.desired} desired, {res.undesired} undesired)")
    print(f"physics steps: bare {bare_steps}, command {cmd_steps} "
          f"({'same' if bare_steps == cmd_steps else 'DIFFERENT'}; "
          f"{cmd_steps / args.n:.0f} per instance); "
          f"states {'same' if same_states else 'DIFFERENT'}")
    print("load average (1 min) during the run: "
          + " ".join(f"{a[0]:.1f}" for a in loads) + f" ({os.cpu_count()} cores)")
    print(line("bare_release.py (process)", times["bare"]))
    print(line(f"qsrsim label -n {args.n} (process)", times["command"], b))
    paired = [c / r for c, r in zip(times["command"], times["bare"])]
    paired_cpu = [c / r for c, r in zip(cpu["command"], cpu["bare"])]
    print(f"{'command / bare, paired by repeat':<34} median {statistics.median(paired):.2f} "
          f"(min {min(paired):.2f}, max {max(paired):.2f}); CPU median "
          f"{statistics.median(paired_cpu):.2f}")
    print(f"{'side by side, one worker each':<34} command / bare median "
          f"{statistics.median(side):.2f} (min {min(side):.2f}, max {max(side):.2f})")
    print(line("start-up, qsrsim label -n 2", times["startup"], b))
    print(line("import floor (numpy, pyarrow, ...)", times["floor"], b))
    print(line("CPU s, bare_release.py", cpu["bare"]))
    print(line(f"CPU s, qsrsim label -n {args.n}", cpu["command"], bc))
    print(line("CPU s, start-up", cpu["startup"]))
    print(line("CPU s, import floor", cpu["floor"]))
    print(f"peak memory of qsrsim label -n {args.n}: parent "
          f"{max(m[0] for m in memory):.0f} MB, largest worker {max(m[1] for m in memory):.0f} MB")
    print(line("label_dataset pipeline (in process)", times["pipeline"], b))
    print(line(f"one grounding, {args.n} instances", times["grounding"], b))
    print(line(f"one grounding, {args.n} final states", times["grounding_final"], b))


if __name__ == "__main__":
    main()
