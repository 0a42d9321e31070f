"""``qsrsim run SCENE``: all four steps, artefacts under ``runs/<scene>/``."""

from __future__ import annotations

from qsrsim.commands import add_sampling_arguments, executor_from_args

HELP = "run steps 1-4 on a scene and write every artefact (runs/<scene>/)"


def add_arguments(p):
    p.add_argument("scene", help="scene file (scenes/*.toml)")
    add_sampling_arguments(p)
    p.add_argument("--out", metavar="DIR", help="output folder (default runs/<scene>)")
    p.add_argument("--record", type=int, default=20, metavar="K",
                   help="training rollouts to record in rollouts.rrd (default 20)")


def run(args) -> int:
    from qsrsim.pipeline.run import run_scene
    from qsrsim.world.scene import load_scene

    scene = load_scene(args.scene)
    with executor_from_args(args) as executor:
        run_scene(scene, n=args.n, seed=args.seed, jobs=args.jobs, out=args.out,
                  record=args.record, progress=args.progress, fresh=args.fresh,
                  executor=executor)
    return 0
