"""``qsrsim certify RESULTS SCENE -n M -o NEW_RESULTS``: certify the
candidate region of RESULTS with M releases drawn inside it.

The releases come from the scene's sampler conditioned on the region by
rejection (no simulation is spent on the rejected candidates); they are
simulated, labelled in ASP and kept in ``NEW_RESULTS.certify.parquet``
(which records the region's digest).  The nested prefixes of the region
are then tested at ``--precision`` with an exact one-sided bound
(:mod:`qsrsim.learn.certify`), and NEW_RESULTS (ASP facts and JSON) holds
the certified boxes.  The fresh-release figures of RESULTS are dropped.

Exit 0 when a prefix passes, 3 when none does, 2 on bad input (results
without a candidate region, another scene or other limits, an output that
is an input, a region whose certification failed without ``--fresh``).
"""

from __future__ import annotations

from pathlib import Path

from qsrsim.commands import (
    add_executor_arguments,
    add_progress_arguments,
    executor_from_args,
    load_scene_arg,
    share_arg,
)

HELP = "certify the candidate region of results with releases drawn inside it"


def add_arguments(p) -> None:
    p.add_argument("results", metavar="RESULTS", type=Path,
                   help="results holding a candidate region (written by qsrsim run or "
                        "qsrsim certify)")
    p.add_argument("scene", help="the scene file the results were learnt on")
    p.add_argument("-n", type=int, required=True, metavar="M",
                   help="releases to draw inside the region (1 to 1000000)")
    p.add_argument("-o", "--output", metavar="NEW_RESULTS.lp", type=Path, required=True,
                   help="certified results to write (JSON twin .json; the releases go to "
                        "NEW_RESULTS.certify.parquet)")
    p.add_argument("--precision", type=share_arg, default=0.99, metavar="P",
                   help="target precision (default 0.99)")
    p.add_argument("--seed", type=int, default=1, help="seed of the draws (default 1)")
    add_executor_arguments(p)
    add_progress_arguments(p)
    p.add_argument("--fresh", action="store_true",
                   help="start the in-region dataset over, and certify a region whose "
                        "certification failed again (at level 0.05 / attempts)")


def run(args) -> int:
    from qsrsim.learn.result_files import read_results  # deferred: start-up time
    from qsrsim.pipeline.recertify import certify_results  # deferred: start-up time
    from qsrsim.pipeline.safety import EXIT_CHECK_FAILED  # deferred: start-up time
    from qsrsim.sample.dataset_run import check_sampling  # deferred: start-up time

    check_sampling(args.n, args.seed, args.jobs)
    result = read_results(args.results)
    scene = load_scene_arg(args)
    with executor_from_args(args) as executor:
        new = certify_results(result, args.results, scene, args.n, args.output, args.seed,
                              args.precision, jobs=args.jobs, executor=executor,
                              progress=args.progress, fresh=args.fresh)
    return 0 if new.safe["certification"]["prefix"] else EXIT_CHECK_FAILED
