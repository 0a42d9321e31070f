"""``qsrsim campaign CATALOG.toml --out DIR``: steps 1-4 for many pairs, one knowledge base."""

from __future__ import annotations

from qsrsim.commands import add_executor_arguments, executor_from_args
from qsrsim.core.errors import InputError

HELP = ("steps 1-4 for every scene of a catalog on one executor; one ASP knowledge base "
        "(kb.lp), one PDDL domain and problem, campaign.md")


def add_arguments(p):
    p.add_argument("catalog", help="catalog file: scenes = [\"a.toml\", ...], optional n, seed")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="output folder: DIR/<action>-<object1>-<object2>/ per pair, "
                        "DIR/kb.lp, DIR/domain.pddl, DIR/problem.pddl, DIR/campaign.md "
                        "(a rerun resumes and redoes nothing finished)")
    p.add_argument("-n", type=int, default=None,
                   help="instances per pair (default: the catalog's n, else 3000)")
    p.add_argument("--seed", type=int, default=None,
                   help="random seed (default: the catalog's seed, else 0)")
    add_executor_arguments(p)
    p.add_argument("--record", type=int, default=0, metavar="K",
                   help="training rollouts to record per pair in rollouts.rrd (default 0)")
    p.add_argument("--fresh", action="store_true",
                   help="discard what DIR holds for these pairs and start over")
    p.add_argument("--progress", dest="progress", action="store_true", default=None,
                   help="show the progress bar even when stderr is not a terminal")
    p.add_argument("--no-progress", dest="progress", action="store_false",
                   help="never show the progress bar")


def run(args) -> int:
    from qsrsim.pipeline.campaign import run_campaign  # deferred: start-up time
    from qsrsim.pipeline.catalog import load_catalog  # deferred: start-up time

    if args.record < 0:
        raise InputError(f"--record {args.record}: must be >= 0")
    catalog = load_catalog(args.catalog, n=args.n, seed=args.seed)
    with executor_from_args(args) as executor:
        res = run_campaign(catalog, args.out, executor, record=args.record,
                           progress=args.progress, fresh=args.fresh)
    from qsrsim.pipeline.safety import EXIT_CHECK_FAILED  # deferred: start-up time

    print(f"{len(res.pairs)} pair(s), {len(res.redone)} run now; wrote "
          f"{', '.join(res.files)} to {res.out}/ in {res.seconds:.1f} s "
          f"(open campaign.md first)")
    failed = [p.pair for p in res.pairs if p.problems]
    if failed:
        print(f"CHECK FAILED (exit {EXIT_CHECK_FAILED}): {len(failed)} of {len(res.pairs)} "
              f"pair(s) failed their own check: {', '.join(failed)} (see campaign.md)")
        return EXIT_CHECK_FAILED
    print(f"check passed: all {len(res.pairs)} pair(s)")
    return 0
