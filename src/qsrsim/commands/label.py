"""``qsrsim label SCENE -n N --seed S --jobs J -o DATA``: step 2 sampling."""

from __future__ import annotations

from pathlib import Path

from qsrsim.commands import (
    add_example_arguments,
    add_sampling_arguments,
    executor_from_args,
    load_scene_arg,
)

HELP = "sample releases inside the limits, simulate and label them (step 2)"


def add_arguments(p):
    p.add_argument("scene", help="scene file (scenes/*.toml)")
    add_example_arguments(p)
    add_sampling_arguments(p)
    p.add_argument("-o", "--output", required=True, metavar="DATA",
                   help="Parquet dataset to write (an interrupted run resumes)")


def run(args) -> int:
    from qsrsim.sample.sampling import label_dataset  # deferred: start-up time

    scene = load_scene_arg(args)
    with executor_from_args(args) as executor:
        res = label_dataset(scene, args.n, args.seed, args.jobs, Path(args.output),
                            progress=args.progress, fresh=args.fresh, executor=executor)
    rate = (res.n - res.resumed) / res.seconds if res.seconds > 0 else float("nan")
    print(f"{res.path}: {res.n} instances ({res.resumed} resumed), "
          f"{res.desired} desired, {res.undesired} undesired, {res.unusable} unusable; "
          f"{res.seconds:.2f} s, {rate:.0f} instances/s"
          + ("" if res.start_match is None
             else f"; starts matching S_init {res.start_match:.1%}")
          + (f"; {res.redraws} penetrating starts drawn again" if res.redraws else ""))
    return 0
