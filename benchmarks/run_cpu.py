"""CPU time of ``qsrsim run`` at two commits, in alternating pairs.

    python benchmarks/run_cpu.py --before ab4cf2b [--after HEAD] [--pairs 5]
        [--scene scenes/die_table.toml] [--jobs 2] [--work /tmp/qsrsim-cpu]

Each commit is checked out into a detached git worktree under ``--work``
and run from there with this interpreter (``PYTHONPATH`` pointing at the
worktree's ``src``, so the installed environment supplies the
dependencies).  A pair runs ``before`` then ``after`` into fresh output
folders; the CPU time of a run is user + system time of the whole process
tree (``resource.getrusage(RUSAGE_CHILDREN)`` around the call: the run's
pool workers are waited for by the run, so their time is included).
Prints one line per run, the ratio per pair, their median and the ratio
of the totals.  Issue 21 asks for a median of at most 1.05 on the die.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def worktree(ref: str, work: Path) -> Path:
    sha = subprocess.run(["git", "-C", str(ROOT), "rev-parse", ref], check=True,
                         capture_output=True, text=True).stdout.strip()
    path = work / sha[:12]
    if not path.exists():
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "-q", "--detach",
                        str(path), sha], check=True)
    return path


def cpu_of_run(tree: Path, scene: str, out: Path, jobs: int) -> tuple[float, float, int]:
    """(CPU seconds, wall seconds, exit status) of one ``qsrsim run``."""
    import time
    shutil.rmtree(out, ignore_errors=True)
    env = dict(os.environ, PYTHONPATH=str(tree / "src"))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "qsrsim", "run", scene, "--out", str(out),
                           "--jobs", str(jobs)], cwd=tree, env=env,
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall, proc.returncode


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", required=True)
    ap.add_argument("--after", default="HEAD")
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--scene", default="scenes/die_table.toml")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--work", type=Path, default=Path("/tmp/qsrsim-cpu"))
    args = ap.parse_args()
    args.work.mkdir(parents=True, exist_ok=True)
    trees = {"before": worktree(args.before, args.work), "after": worktree(args.after, args.work)}
    ratios, totals = [], {"before": 0.0, "after": 0.0}
    for i in range(1, args.pairs + 1):
        cpu = {}
        for side in ("before", "after"):
            c, w, rc = cpu_of_run(trees[side], args.scene, args.work / f"run-{side}", args.jobs)
            cpu[side] = c
            totals[side] += c
            print(f"pair {i} {side:6s} cpu {c:7.2f} s  wall {w:7.2f} s  exit {rc}", flush=True)
        ratios.append(cpu["after"] / cpu["before"])
        print(f"pair {i} ratio {ratios[-1]:.3f}", flush=True)
    print(f"ratios {', '.join(f'{r:.3f}' for r in ratios)}; "
          f"median {statistics.median(ratios):.3f}; "
          f"ratio of totals {totals['after'] / totals['before']:.3f}")


if __name__ == "__main__":
    main()
