"""``qsrsim label SCENE -n N --seed S --jobs J -o DATA``: step 2 sampling."""

from __future__ import annotations

import os

HELP = "sample releases inside the limits, simulate and label them (step 2)"


def add_arguments(p):
    p.add_argument("scene", help="scene file (scenes/*.toml)")
    p.add_argument("-n", type=int, default=3000, help="number of instances (default 3000)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--jobs", "-j", type=int, default=os.cpu_count() or 1,
                   help="worker processes (default: all cores)")
    p.add_argument("-o", "--output", required=True, metavar="DATA",
                   help="Parquet dataset to write (an interrupted run resumes)")
    p.add_argument("--progress", dest="progress", action="store_true", default=None,
                   help="show the progress bar even when stderr is not a terminal")
    p.add_argument("--no-progress", dest="progress", action="store_false")


def run(args) -> int:
    from pathlib import Path

    from qsrsim.label import label_dataset
    from qsrsim.scene import load_scene

    scene = load_scene(args.scene)
    res = label_dataset(scene, args.n, args.seed, args.jobs, Path(args.output),
                        progress=args.progress)
    rate = (res.n - res.resumed) / res.seconds if res.seconds > 0 else float("nan")
    print(f"{res.path}: {res.n} instances ({res.resumed} resumed), "
          f"{res.desired} desired, {res.undesired} undesired, {res.unusable} unusable; "
          f"{res.seconds:.2f} s, {rate:.0f} instances/s")
    return 0
