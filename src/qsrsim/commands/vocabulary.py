"""``qsrsim vocabulary``: list the predicates of the description vocabulary."""

from __future__ import annotations

import argparse

from qsrsim.core.params import ASPECT_NAMES

HELP = "list the description vocabulary: aspect, predicate/arity and meaning"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--aspect", choices=sorted(ASPECT_NAMES),
                        help="list only this aspect ("
                             + ", ".join(f"{a} {n}" for a, n in ASPECT_NAMES.items()) + ")")
    parser.add_argument("--format", choices=("text", "asp"), default="text",
                        help="text: one aligned line per predicate (default); "
                             "asp: the vocabulary/4 facts")


def run(args: argparse.Namespace) -> int:
    from qsrsim.describe.vocabulary import load_vocabulary  # deferred: start-up time

    preds = [p for p in load_vocabulary()
             if args.aspect is None or p.aspect == args.aspect]
    if args.format == "asp":
        for p in preds:
            print(p.as_fact())
        return 0
    width = max((len(p.signature) for p in preds), default=0)
    for p in preds:
        print(f"{p.aspect}  {p.signature:<{width}}  {p.meaning}")
    return 0
