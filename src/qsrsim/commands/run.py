"""``qsrsim run SCENE``: all four steps, artefacts under ``runs/<scene>/``.

Exit status 0 when the run passes its own check, 3 when it fails it (sVal
lands undesired, fewer than 100 of 100 Condition-2 states land desired,
the certification allowed nothing at ``--precision`` (the last line then
says how far it got), or the fresh releases show the default allowed/3
below ``--precision``: the one-sided 95 % upper bound of its precision on
them lies below the target); the last line and the top of ``report.md``
say why.  2 on bad input.
"""

from __future__ import annotations

from qsrsim.commands import (
    add_example_arguments,
    add_sampling_arguments,
    executor_from_args,
    load_scene_arg,
    share_arg,
)
from qsrsim.core.errors import InputError

HELP = "run steps 1-4 on a scene and write every artefact (runs/<scene>/)"


def add_arguments(p):
    p.add_argument("scene", help="scene file (scenes/*.toml)")
    add_example_arguments(p)
    add_sampling_arguments(p, None, "releases of the first exploration round, drawn over "
                           "the limits (N-Bins learns from them; default half of --budget)")
    p.add_argument("--budget", type=int, default=None, metavar="N",
                   help="simulations for exploration and certification together (default "
                        "6000, or twice -n): -n over the limits, a sixth inside the boxes "
                        "not shown unsafe, the rest inside the candidate region; the fresh "
                        "releases of the report come on top")
    p.add_argument("--out", metavar="DIR", help="output folder (default runs/<scene>)")
    p.add_argument("--record", type=int, default=20, metavar="K",
                   help="training rollouts to record in rollouts.rrd (default 20)")
    p.add_argument("--robust-trials", type=int, default=200, metavar="K",
                   help="scenes with [uncertainty]: noisy releases per candidate of the "
                        "robust sVal (default 200)")
    p.add_argument("--precision", type=share_arg, default=0.99, metavar="P",
                   help="target precision of the default allowed/3, certified as an exact "
                        "one-sided 95 %% lower bound on releases drawn inside the candidate "
                        "region (default 0.99)")
    p.add_argument("--calibration", type=int, default=None, metavar="N",
                   help="certification releases drawn inside the candidate region "
                        "(default: what the budget leaves)")
    p.add_argument("--fresh-test", type=int, default=1000, metavar="N",
                   help="fresh releases labelled to measure precision and coverage "
                        "(another seed; at least 600 usable; default 1000)")


def run(args) -> int:
    from qsrsim.pipeline.run import run_scene  # deferred: start-up time
    from qsrsim.pipeline.safety import EXIT_CHECK_FAILED, MIN_FRESH  # deferred: start-up time

    if args.fresh_test < MIN_FRESH:
        raise InputError(f"--fresh-test {args.fresh_test}: at least {MIN_FRESH}")
    if args.calibration is not None and args.calibration < 1:
        raise InputError(f"--calibration {args.calibration}: must be >= 1")
    if args.budget is not None and not 3 <= args.budget <= 3_000_000:
        raise InputError(f"--budget {args.budget}: must be between 3 and 3000000")
    scene = load_scene_arg(args)
    with executor_from_args(args) as executor:
        res = run_scene(scene, n=args.n, seed=args.seed, jobs=args.jobs, out=args.out,
                        record=args.record, progress=args.progress, fresh=args.fresh,
                        precision=args.precision, n_calibration=args.calibration,
                        n_fresh=args.fresh_test, robust_trials=args.robust_trials,
                        executor=executor, budget=args.budget)
    return EXIT_CHECK_FAILED if res.problems else 0
