"""``qsrsim plan TASK.toml --out DIR``: plan several releases towards a goal,
learn each step in the world the earlier steps leave, replan when a step
has no allowed release, and verify the plan in one simulated world.

Exit 0 when a plan reached the goal and its verification met ``--target``;
3 when no order reaches the goal or the verification fell below it; 2 on
bad input (a bad task file names the file and the key).
"""

from __future__ import annotations

from pathlib import Path

from qsrsim.commands import add_executor_arguments, executor_from_args, share_arg
from qsrsim.core.params import PLAN_BUDGET as DEFAULT_BUDGET
from qsrsim.core.params import PLAN_TARGET as DEFAULT_TARGET

HELP = "plan several releases (PDDL), learn each in the world the earlier ones leave, verify"


def add_arguments(p) -> None:
    p.add_argument("task", metavar="TASK.toml", help="the task file (see the README)")
    p.add_argument("--out", required=True, type=Path, metavar="DIR",
                   help="folder of the artefacts (locked while the command runs; a rerun "
                        "reuses every pair learnt there)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--budget", type=int, default=DEFAULT_BUDGET, metavar="N",
                   help=f"simulations per pair and world, exploration and certification "
                        f"as qsrsim run --budget (default {DEFAULT_BUDGET})")
    p.add_argument("--precision", type=share_arg, default=0.99, metavar="P",
                   help="target precision of each certified allowed/3 (default 0.99)")
    p.add_argument("-k", type=int, default=None, metavar="K",
                   help="noisy executions of the final plan (default: the task's k, 50)")
    p.add_argument("--target", type=share_arg, default=DEFAULT_TARGET, metavar="T",
                   help=f"least share of the K executions that must reach the goal "
                        f"(default {DEFAULT_TARGET:g}: 49 of 50)")
    add_executor_arguments(p)


def run(args) -> int:
    from qsrsim.describe.vocabulary import load_vocabulary  # deferred: start-up time
    from qsrsim.pipeline.plan import plan_task  # deferred: start-up time
    from qsrsim.sample.dataset_run import check_sampling  # deferred: start-up time
    from qsrsim.world.task import load_task  # deferred: start-up time

    check_sampling(1, args.seed, args.jobs)
    task = load_task(args.task, load_vocabulary())
    with executor_from_args(args) as executor:
        res = plan_task(task, args.out, seed=args.seed, budget=args.budget,
                        precision=args.precision, jobs=args.jobs, executor=executor,
                        k=args.k, target=args.target)
    return res.exit_status
