"""``qsrsim operator``: add the ``allowed`` precondition to a PDDL action."""

from __future__ import annotations

import argparse
from pathlib import Path

from qsrsim.core.errors import InputError

HELP = ("step 4 (PDDL): add the allowed precondition to the release action "
        "of a PDDL domain")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("domain", metavar="DOMAIN", type=Path,
                        help="PDDL domain file to read (left unchanged unless "
                             "OUT is the same path)")
    parser.add_argument("--action", default="release",
                        help="the releasing action (default: release)")
    parser.add_argument("-o", "--out", metavar="OUT", type=Path, required=True,
                        help="where to write the new domain (written "
                             "atomically; may be DOMAIN itself to edit in place)")
    parser.add_argument("--predicate", default="allowed",
                        help="name of the precondition predicate (default: allowed)")
    parser.add_argument("--params", metavar="?O1,?O2", default=None,
                        help="the action's parameters for the object released "
                             "and the object released over (default: its first "
                             "two); the '?' may be left out")


def run(args: argparse.Namespace) -> int:
    from qsrsim.allow.pddl import add_allowed_file  # deferred: start-up time (pddl, lark)

    params = None
    if args.params is not None:
        params = [p.strip() for p in args.params.split(",")]
        if len(params) != 2 or not all(p.lstrip("?") for p in params):
            raise InputError(f"--params: give two parameter names separated "
                             f"by a comma, such as ?o,?s; got {args.params!r}")
    edit = add_allowed_file(args.domain, args.action, args.out,
                            predicate=args.predicate, params=params)
    print(f"{args.domain} -> {args.out}: domain {edit.domain}, "
          f"action {edit.action}, parameters {' '.join(edit.params)}")
    if edit.declaration:
        print(f"  added to :predicates: {edit.declaration}")
    else:
        print(f"  :predicates already declares ({edit.predicate} ...)")
    if edit.literal:
        print(f"  added to the precondition of {edit.action}: {edit.literal}")
    else:
        print(f"  the precondition of {edit.action} already has "
              f"({edit.predicate} {' '.join(edit.params)})")
    return 0
