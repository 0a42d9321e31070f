"""``qsrsim label SCENE -n N --seed S --jobs J -o DATA``: step 2 sampling."""

from __future__ import annotations

from qsrsim.commands import add_sampling_arguments, executor_from_args

HELP = "sample releases inside the limits, simulate and label them (step 2)"


def add_arguments(p):
    p.add_argument("scene", help="scene file (scenes/*.toml)")
    add_sampling_arguments(p)
    p.add_argument("-o", "--output", required=True, metavar="DATA",
                   help="Parquet dataset to write (an interrupted run resumes)")


def run(args) -> int:
    from pathlib import Path

    from qsrsim.sample.label import label_dataset
    from qsrsim.world.scene import load_scene

    scene = load_scene(args.scene)
    with executor_from_args(args) as executor:
        res = label_dataset(scene, args.n, args.seed, args.jobs, Path(args.output),
                            progress=args.progress, fresh=args.fresh, executor=executor)
    rate = (res.n - res.resumed) / res.seconds if res.seconds > 0 else float("nan")
    print(f"{res.path}: {res.n} instances ({res.resumed} resumed), "
          f"{res.desired} desired, {res.undesired} undesired, {res.unusable} unusable; "
          f"{res.seconds:.2f} s, {rate:.0f} instances/s")
    return 0
