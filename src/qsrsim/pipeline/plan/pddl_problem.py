"""PDDL over the worlds of a plan: the domain, the problem of what is known,
and pyperplan's search.

The domain (``plan_domain.pddl`` beside this module, written to
``DIR/domain.pddl``) is the release domain of ``scenes/release.pddl`` with
the world the releases meet.  :func:`write_problem` writes the problem: one
world object per sequence of placements (known worlds by digest, the others
``u<k>``), ``(after ?w ?o ?v)`` facts, and ``(allowed ?o ?s ?w)`` where the
pair was learnt allowed there or is not learnt yet (optimistic).
"""

from __future__ import annotations

import functools
import itertools
import logging
from pathlib import Path

from pyperplan.grounding import ground
from pyperplan.pddl.parser import Parser
from pyperplan.search import breadth_first_search

from qsrsim.allow.pddl import add_init_facts
from qsrsim.allow.pddl_writer import form, problem_text
from qsrsim.core.util import write_text_atomic
from qsrsim.pipeline.plan.digests import world_name

#: the plan's domain, shipped as package data beside this module
DOMAIN_FILE = Path(__file__).with_name("plan_domain.pddl")


@functools.cache
def domain_text() -> str:
    """The text of the plan's domain (``plan_domain.pddl``), read once."""
    return DOMAIN_FILE.read_text(encoding="utf-8")


def _prefixes(names: list[str]):
    for k in range(len(names) + 1):
        yield from itertools.permutations(names, k)


def write_problem(task, worlds: dict, knowledge: dict, path: Path) -> dict:
    """The PDDL problem of the task given what is known; returns {world
    object: prefix}.  ``worlds``: {prefix: digest} of the worlds met;
    ``knowledge``: {(digest, object): PairKnowledge}."""
    names = [o.body.name for o in task.objects]
    wname: dict[tuple, str] = {}
    unknown = 0
    for pre in _prefixes(names):
        if pre in worlds:
            wname[pre] = world_name(worlds[pre])
        else:
            unknown += 1
            wname[pre] = f"u{unknown}"
    facts = []
    for pre, w in wname.items():
        for o in names:
            if o in pre:
                continue
            facts.append(("after", w, o, wname[pre + (o,)]))
            kn = knowledge.get((worlds.get(pre), o)) if pre in worlds else None
            if kn is None or kn.usable:
                facts.append(("allowed", o, task.obj(o).target, w))
    surfaces = sorted({o.target for o in task.objects})
    init = [form("hand-empty"), form("current", wname[()])]
    init += [form("waiting", o) for o in names]
    init += [form("target", o.body.name, o.target) for o in task.objects]
    text = problem_text(
        f"qsrsim plan {task.path.name}: worlds w_<digest> are met, u<k> not yet",
        task.name, "plan-release",
        [(names, "movable"), (surfaces, "surface"), (list(wname.values()), "world")], init,
        [form("on", o.body.name, o.target) for o in task.objects])
    text = add_init_facts(text, facts, source=str(path))
    write_text_atomic(path, text)
    return {w: pre for pre, w in wname.items()}


def find_plan(domain: Path, problem: Path) -> list[tuple[str, ...]] | None:
    """pyperplan's breadth-first plan as tuples of words, or None.

    pyperplan grounds through sets, whose order follows Python's string
    hashing (another in every process); the ground operators are sorted
    by name before the search, so the same problem gives the same plan in
    every process: among the shortest plans, the first in that order.
    """
    logging.disable(logging.CRITICAL)
    try:
        parser = Parser(str(domain), str(problem))
        task = ground(parser.parse_problem(parser.parse_domain()))
        task.operators = sorted(task.operators, key=lambda op: op.name)
        found = breadth_first_search(task)
    finally:
        logging.disable(logging.NOTSET)
    if found is None:
        return None
    return [tuple(op.name.strip("()").split()) for op in found]
