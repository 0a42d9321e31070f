"""The ``pddl`` package's grammar, built once per process, and the parsers
of domain and problem texts that use it.

``pddl``'s own parser classes build the LALR grammar anew for every
instance (about 0.1 s each), and their transformer keeps what it read
(constants, predicates) between texts, so one parser cannot safely be
reused.  The grammar holds no such state; each text gets a fresh
transformer.  Lark keeps its analysis of the grammar in
:func:`grammar_cache` (a tenth of the time to load).
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

from lark import Lark
from pddl.parser import GRAMMAR_FILE, PARSERS_DIRECTORY
from pddl.parser.domain import DomainTransformer
from pddl.parser.problem import ProblemTransformer


@functools.cache
def _grammar() -> Lark:
    """The pddl package's LALR grammar, for both start symbols (``domain``
    and ``problem``), built once per process.

    Lark's cached analysis is rebuilt when the grammar or lark changes, and
    skipped when its folder cannot be written.
    """
    return Lark(GRAMMAR_FILE.read_text(), parser="lalr", import_paths=[PARSERS_DIRECTORY],
                start=["domain", "problem"], cache=grammar_cache() or False)


def grammar_cache() -> str | None:
    """File for lark's cached grammar analysis: ``qsrsim/pddl-grammar.lark``
    under ``$XDG_CACHE_HOME`` (default ``~/.cache``); None when the folder
    cannot be made or written."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    folder = Path(base) / "qsrsim"
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    return str(folder / "pddl-grammar.lark") if os.access(folder, os.W_OK) else None


def parse_domain_text(text: str):
    """A :class:`pddl.core.Domain` from PDDL text (raises as lark and pddl do)."""
    return DomainTransformer().transform(_grammar().parse(text, start="domain"))


def parse_problem_text(text: str):
    """A :class:`pddl.core.Problem` from PDDL text (raises as lark and pddl do)."""
    return ProblemTransformer().transform(_grammar().parse(text, start="problem"))
