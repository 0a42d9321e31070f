"""``qsrsim evaluate SCENE``: the paper's Fig. 10 protocol and the validation of sVal.

Writes ``accuracy.csv``, ``accuracy.md``, ``accuracy.png`` and
``validation.md`` (plus the test pool and training datasets, which a rerun
resumes) under ``runs/<scene>/evaluation`` or ``--out``; prints a summary.
See :mod:`qsrsim.pipeline.evaluate` for the protocol.
"""

from __future__ import annotations

from pathlib import Path

from qsrsim.commands import (
    add_example_arguments,
    add_executor_arguments,
    executor_from_args,
    load_scene_arg,
)
from qsrsim.core.errors import InputError
from qsrsim.core.util import output_lock, prepare_folder, refuse_overwriting_inputs

HELP = "accuracy of N-Bins and other learners on an unseen balanced test set (Fig. 10)"


def add_arguments(p):
    p.add_argument("scene", help="scene file (scenes/*.toml)")
    add_example_arguments(p)
    p.add_argument("--sizes", default="100,250,500,1000,2000,3000", metavar="N,N,...",
                   help="training set sizes (default 100,250,500,1000,2000,3000)")
    p.add_argument("--seeds", type=int, default=3, metavar="K",
                   help="training seeds 1..K, one training dataset each (default 3)")
    p.add_argument("--test", type=int, default=1000, metavar="M",
                   help="balanced test set size, half desired, half undesired (default 1000)")
    p.add_argument("--test-budget", type=int, default=None, metavar="B",
                   help="most samples simulated to fill the test set "
                        "(default 50 x --test)")
    p.add_argument("--methods", default=None, metavar="KEY,...",
                   help="only these methods: nbins, nbins_cv, tree, knn, mlp, svm, gnb, "
                        "forest (default all)")
    p.add_argument("--cv-scoring", default="balanced_accuracy",
                   choices=["balanced_accuracy", "accuracy"],
                   help="model-selection score of the cross-validation "
                        "(default balanced_accuracy)")
    p.add_argument("--no-validation", dest="validation", action="store_false",
                   help="skip simulating sVal, Condition-2 and Condition-3 states")
    add_executor_arguments(p, "simulation and model selection")
    p.add_argument("--out", metavar="DIR",
                   help="output folder (default runs/<scene>/evaluation)")
    p.add_argument("--progress", dest="progress", action="store_true", default=None,
                   help="progress bars even when stderr is not a terminal")
    p.add_argument("--no-progress", dest="progress", action="store_false")


def parse_sizes(text: str) -> list[int]:
    """``"100,250,500"`` -> ``[100, 250, 500]``; raises InputError.

    Sizes must be positive integers without duplicates; they are sorted.
    """
    items = [t.strip() for t in str(text).split(",")]
    if not text or not str(text).strip() or all(not t for t in items):
        raise InputError("--sizes: empty; give training sizes like 100,250,500")
    sizes = []
    for t in items:
        if not t:
            raise InputError(f"--sizes {text!r}: an empty item between commas")
        try:
            v = int(t)
        except ValueError:
            raise InputError(f"--sizes {text!r}: {t!r} is not an integer") from None
        if v <= 0:
            raise InputError(f"--sizes {text!r}: {v} is not a positive number of instances")
        sizes.append(v)
    dup = sorted({v for v in sizes if sizes.count(v) > 1})
    if dup:
        raise InputError(f"--sizes {text!r}: {', '.join(map(str, dup))} given more than once")
    return sorted(sizes)


def run(args) -> int:
    from qsrsim.pipeline.evaluate import check_arguments, evaluate_scene  # deferred: start-up time
    from qsrsim.pipeline.methods import default_methods, pick_methods  # deferred: start-up time
    from qsrsim.present.evaluation_report import summary_text  # deferred: start-up time

    sizes = parse_sizes(args.sizes)
    check_arguments(sizes, args.seeds, args.test, args.jobs, args.test_budget,
                    args.cv_scoring)
    methods = pick_methods(default_methods(), args.methods)
    scene = load_scene_arg(args)
    out = Path(args.out) if args.out else Path("runs") / scene.name / "evaluation"
    names = ["test.parquet", "test_set.csv", "accuracy.csv", "accuracy.md", "accuracy.png",
             "validation.md"] + [f"train-seed{k}.parquet" for k in range(1, args.seeds + 1)]
    refuse_overwriting_inputs([("--out", out / f) for f in names], scene.input_files)
    prepare_folder(out)
    with output_lock(out, "--out"), executor_from_args(args) as executor:
        ev = evaluate_scene(scene, sizes=sizes, seeds=args.seeds, test=args.test,
                            jobs=args.jobs, out=out, budget=args.test_budget,
                            methods=methods, scoring=args.cv_scoring,
                            validate=args.validation, progress=args.progress,
                            executor=executor)
    print(summary_text(ev.summary, ev.methods, ev.sizes))
    c = ev.check
    if c is not None:
        lab = {1: "desired", 0: "undesired", None: "unusable"}
        print(f"sVal simulated: {lab[c.sval_label]}; Condition-2 states desired "
              f"{c.cond2_desired}/{c.cond2_states}; Condition-3-only states desired "
              f"{c.cond3_only_desired}/{c.cond3_only}")
    print(f"wrote {', '.join(ev.files)} to {ev.out}/ in {ev.seconds['total']:.1f} s")
    return 0
