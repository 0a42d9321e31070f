"""``qsrsim run SCENE``: all four steps, artefacts under ``runs/<scene>/``."""

from __future__ import annotations

import os

HELP = "run steps 1-4 on a scene and write every artefact (runs/<scene>/)"


def add_arguments(p):
    p.add_argument("scene", help="scene file (scenes/*.toml)")
    p.add_argument("-n", type=int, default=3000, help="training instances (default 3000)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--jobs", "-j", type=int, default=os.cpu_count() or 1,
                   help="worker processes (default: all cores)")
    p.add_argument("--out", metavar="DIR", help="output folder (default runs/<scene>)")
    p.add_argument("--record", type=int, default=20, metavar="K",
                   help="training rollouts to record in rollouts.rrd (default 20)")
    p.add_argument("--progress", dest="progress", action="store_true", default=None,
                   help="progress bar even when stderr is not a terminal")
    p.add_argument("--no-progress", dest="progress", action="store_false")


def run(args) -> int:
    from qsrsim.run import run_scene
    from qsrsim.scene import load_scene

    scene = load_scene(args.scene)
    run_scene(scene, n=args.n, seed=args.seed, jobs=args.jobs, out=args.out,
              record=args.record, progress=args.progress)
    return 0
