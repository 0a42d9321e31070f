"""``qsrsim record SCENE [--state ...] -o FILE.rrd``: record one release.

The release is simulated (the example's state by default), its initial
and final states are described with the vocabulary, it is labelled
against the example's S_goal by ``logic/labels.lp`` (desired when the
scene's labelling aspects, p1 and p3 by default, match), and it is logged
to a rerun recording under ``rollouts/<name>``.  ``rerun FILE.rrd`` opens it.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path

from qsrsim.commands import add_example_arguments, load_scene_arg
from qsrsim.core.errors import InputError
from qsrsim.core.params import PARAMETERS
from qsrsim.core.util import output_lock, refuse_overwriting_inputs

# Heavy modules (rerun, pybullet, trimesh, clingo) are imported in the
# functions: the CLI imports every verb module to build its parser.

HELP = "simulate one release and write a rerun recording (.rrd) of it"


def add_arguments(p):
    p.add_argument("scene", help="scene file (scenes/*.toml)")
    add_example_arguments(p)
    p.add_argument("--state", metavar="x=..,y=..,...",
                   help="release state, SI units (m, rad, m/s, rad/s), omitted parameters 0; "
                        f"names: {', '.join(PARAMETERS)}.  Default: the scene's example")
    p.add_argument("-o", "--output", required=True, metavar="FILE.rrd",
                   help="recording to write (replaced only once complete)")
    model = p.add_mutually_exclusive_group()
    model.add_argument("--updated", dest="updated", action="store_true", default=None,
                       help="simulate in the updated model (with the clutter); "
                            "the default when --state is given")
    model.add_argument("--original", dest="updated", action="store_false",
                       help="simulate in the model as it was in the example (no clutter); "
                            "the default without --state")
    p.add_argument("--duration", type=float, metavar="S",
                   help="simulated seconds at most (default: the example's duration "
                        "for the example, the scene's physics budget otherwise)")
    p.add_argument("--name", help="name of the rollout's subtree rollouts/NAME "
                                  "(default: example, or release with --state)")
    p.add_argument("--png", metavar="FILE.png",
                   help="also render the initial pose to this PNG")


def label_release(scene, description, rollout):
    """Describe a release's initial and final state and label it (one grounding).

    Returns (initial holds, final holds, label or None when unusable).
    """
    from qsrsim.sample.batch_labels import describe_rollouts  # deferred: start-up time
    return describe_rollouts(scene, description, [rollout])[0]


def _same_output(a, b) -> bool:
    return os.path.realpath(a) == os.path.realpath(b)


def run(args) -> int:
    from qsrsim.core.state import parse_state  # deferred: start-up time
    from qsrsim.describe.example import conjunction, describe  # deferred: start-up time
    from qsrsim.present.record import Recorder, rollout_path  # deferred: start-up time
    from qsrsim.world.sim import Simulator  # deferred: start-up time

    state = parse_state(args.state) if args.state is not None else None
    out = Path(args.output)
    if out.is_dir():
        raise InputError(f"-o {out}: is a directory")
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise InputError(f"--duration {args.duration:g}: expected a positive number of seconds")
    scene = load_scene_arg(args)
    if args.duration is not None:
        from qsrsim.world.scene import check_steps  # deferred: start-up time
        try:
            check_steps(args.duration, scene.physics.time_step, "--duration")
        except ValueError as exc:
            raise InputError(str(exc)) from None
    refuse_overwriting_inputs([("-o", out), ("--png", args.png)], scene.input_files)
    if args.png is not None and _same_output(out, args.png):
        raise InputError(f"--png {args.png}: is the recording -o {out}; give two files")
    params = state if state is not None else scene.example.vector
    updated = (args.state is not None) if args.updated is None else args.updated
    name = args.name or ("example" if args.state is None else "release")
    try:
        rollout_path(name)
    except ValueError as exc:
        raise InputError(f"--name: {exc}") from None

    t0 = time.perf_counter()
    is_example = args.state is None and not updated and args.duration is None
    d = describe(scene, record=is_example)
    if is_example:
        rollout = d.rollout
    else:
        duration = args.duration
        if duration is None:
            duration = scene.example.duration if args.state is None else scene.physics.max_duration
        with Simulator(scene, updated=updated) as sim:
            rollout = sim.release(params, duration=duration, record=True)
    initial, final, label = label_release(scene, d, rollout)
    t1 = time.perf_counter()
    with output_lock(out, "-o"), Recorder(out, recording_name=f"{scene.name} {name}") as rec:
        rec.add(name, scene, d.model, rollout, initial, final, label,
                updated=updated, params=params)
    t2 = time.perf_counter()
    if args.png:
        from qsrsim.present.render import render_state  # deferred: start-up time
        render_state(scene, params, args.png, updated=updated)

    dt = scene.physics.time_step
    what = {None: "not labelled (" + (rollout.reason or "no label") + ")",
            1: "label 1 (desired)", 0: "label 0 (undesired)"}[label]
    print(f"{rollout_path(name)}: {what}; {rollout.steps} steps ({rollout.steps * dt:.3f} s), "
          f"settled={rollout.settled}, model={'updated' if updated else 'original'}")
    print(f"  initial: {conjunction(initial)}")
    print(f"  final:   {conjunction(final)}")
    print(f"wrote {out} (simulate+describe {t1 - t0:.2f} s, record {t2 - t1:.2f} s); "
          f"open it with: rerun {out}")
    if args.png:
        print(f"wrote {args.png}")
    return 0
