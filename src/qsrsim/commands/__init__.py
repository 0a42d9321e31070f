"""One module per CLI verb.

Each module defines ``HELP`` (one line), ``add_arguments(parser)`` and
``run(args) -> int``.  ``qsrsim.cli`` registers the verbs listed in
``VERBS`` in that order.
"""

import argparse
import os
from dataclasses import replace

VERBS = ("describe", "vocabulary", "limits", "label", "fit", "certify", "allowed",
         "operator", "record", "run", "evaluate", "robustness", "campaign", "plan")


def add_executor_arguments(p, what: str = "simulation") -> None:
    """``--jobs``, ``--executor`` and ``--scheduler`` (every sampling verb)."""
    from qsrsim.core.executor import JOBS_HELP  # deferred: start-up time
    p.add_argument("--jobs", "-j", type=int, default=os.cpu_count() or 1,
                   help=f"{what}: {JOBS_HELP}; with --executor dask the number of local "
                        "Dask workers; ignored with --scheduler")
    p.add_argument("--executor", choices=["local", "dask"], default=None,
                   help="where chunks run: local (process pool, the default) or dask "
                        "(a local Dask cluster, or the one at --scheduler; needs "
                        "pip install 'qsrsim[dask]')")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                   help="a running Dask scheduler to send the chunks to (implies "
                        "--executor dask)")


def executor_from_args(args):
    """The executor the arguments name (a context manager)."""
    from qsrsim.core.executor_choice import make_executor  # deferred: start-up time
    from qsrsim.sample.chunks import WORKER_SIDE  # deferred: start-up time
    return make_executor(args.executor, args.jobs, args.scheduler, side=WORKER_SIDE)


def add_sampling_arguments(p, n_default: int | None = 3000, n_help: str | None = None) -> None:
    """``-n``, ``--seed``, the executor and the progress switches (label, run)."""
    p.add_argument("-n", type=int, default=n_default,
                   help=n_help or f"number of training instances, 1 to 1000000 (default "
                                  f"{n_default})")
    p.add_argument("--seed", type=int, default=0,
                   help="random seed, 0 to 2**64-1 (default 0)")
    add_executor_arguments(p)
    add_progress_arguments(p)
    p.add_argument("--fresh", action="store_true",
                   help="discard an existing dataset (or interrupted run) and start over; "
                        "by default a run resumes, and refuses a dataset of another run")


def add_progress_arguments(p) -> None:
    """``--progress`` / ``--no-progress`` (every verb that simulates many releases)."""
    p.add_argument("--progress", dest="progress", action="store_true", default=None,
                   help="show the progress bar even when stderr is not a terminal")
    p.add_argument("--no-progress", dest="progress", action="store_false",
                   help="never show the progress bar")


def add_example_arguments(p) -> None:
    """``--accept-unsettled`` (every verb that runs the example)."""
    p.add_argument("--accept-unsettled", action="store_true",
                   help="go on with an example release that did not go right (not at rest "
                        "within its duration, ending inside a solid, moving or rotating); "
                        "by default such an example is refused (exit 2)")


def load_scene_arg(args):
    """The scene of ``args.scene``, with ``--accept-unsettled`` applied."""
    from qsrsim.world.scene import load_scene  # deferred: start-up time
    scene = load_scene(args.scene)
    return replace(scene, accept_unsettled=bool(getattr(args, "accept_unsettled", False)))


def share_arg(text: str) -> float:
    """argparse type: a number strictly between 0 and 1 (a target precision)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not 0 < value < 1:
        raise argparse.ArgumentTypeError(f"must be between 0 and 1 (exclusive): {text!r}")
    return value
