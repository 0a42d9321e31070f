"""The shared artefacts of a campaign: one knowledge base, one PDDL domain
and problem, and the campaign page.

:func:`write_knowledge` reads every pair's ``nbins.lp`` into ``kb.lp``
(with ``logic/allowed.lp`` it answers ``allowed(A,O1,O2)`` for any pair in
one clingo call), adds the ``allowed`` precondition to every action of the
catalog's domain (``domain.pddl``), joins the pairs' tasks into
``problem.pddl`` with the ``(allowed o1 o2)`` facts that hold for sVal,
and writes ``campaign.md`` (:mod:`qsrsim.present.campaign_table`).
"""

from __future__ import annotations

from pathlib import Path

from pddl import parse_problem
from pddl.core import Problem
from pddl.formatter import problem_to_string
from pddl.logic import Predicate, constants
from pddl.logic.base import And

from qsrsim.allow.pddl import add_allowed
from qsrsim.core.util import write_text_atomic
from qsrsim.pipeline.catalog import Catalog, pair_name
from qsrsim.present.campaign_table import campaign_md


def write_knowledge(catalog: Catalog, out: Path, pairs: list) -> list[str]:
    """kb.lp, domain.pddl, problem.pddl and campaign.md from the pairs' folders."""
    kb = [f"% qsrsim campaign {catalog.path}: the N-Bins results of {len(pairs)} pair(s).",
          "% Query: python -m clingo logic/allowed.lp kb.lp CANDIDATES.lp", ""]
    for p in pairs:
        kb += [f"% ---- {p.pair} ({p.scene})", (out / p.pair / "nbins.lp").read_text(), ""]
    write_text_atomic(out / "kb.lp", "\n".join(kb))
    files = ["kb.lp"]
    files += _write_pddl(catalog, out, pairs)
    write_text_atomic(out / "campaign.md", campaign_md(catalog, pairs))
    files.append("campaign.md")
    return files


def _write_pddl(catalog: Catalog, out: Path, pairs: list) -> list[str]:
    """One domain with ``allowed`` in every action of the catalog, one problem."""
    by_pair = {p.pair: p for p in pairs}
    with_op = [s for s in catalog.scenes if s.operator is not None]
    if not with_op:
        return []
    domain_file = with_op[0].operator
    text = domain_file.read_text(encoding="utf-8")
    for action in dict.fromkeys(s.action for s in with_op if s.operator == domain_file):
        text = add_allowed(text, action, source=str(domain_file))
    write_text_atomic(out / "domain.pddl", text)
    files = ["domain.pddl"]

    objects, init, goals, domain_name = {}, set(), [], None
    for s in with_op:
        if s.problem is None or s.operator != domain_file:
            continue
        prob = parse_problem(str(s.problem))
        domain_name = domain_name or prob.domain_name
        for o in prob.objects:
            objects.setdefault(str(o.name), o)
        init |= set(prob.init)
        if prob.goal is not None:
            goals.append(prob.goal)
        if by_pair[pair_name(s)].sval_allowed:
            o1, o2 = constants(f"{s.object1.name} {s.object2.name}")
            init.add(Predicate("allowed", o1, o2))
    if domain_name is None:
        return files
    problem = Problem("campaign", domain_name=domain_name, objects=list(objects.values()),
                      init=init, goal=And(*goals) if len(goals) > 1 else goals[0])
    write_text_atomic(out / "problem.pddl",
                      f"; qsrsim campaign {catalog.path}: every pair's task; (allowed o1 o2)"
                      " where the pair's sVal is allowed\n" + problem_to_string(problem) + "\n")
    files.append("problem.pddl")
    return files
