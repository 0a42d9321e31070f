"""The ``pddl`` package's grammar, built once per process, and the parsers
of domain and problem texts that use it.

``pddl``'s own parser classes build the LALR grammar anew for every
instance (about 0.1 s each), and their transformer keeps what it read
(constants, predicates) between texts, so one parser cannot safely be
reused.  The grammar holds no such state; each text gets a fresh
transformer.  Lark keeps its analysis of the grammar in
:func:`grammar_cache` (a tenth of the time to load), keyed by the grammar
and lark's version; an entry it cannot use is analysed again, with one
warning line.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import os
from pathlib import Path

from lark import Lark
from pddl.parser import GRAMMAR_FILE, PARSERS_DIRECTORY
from pddl.parser.domain import DomainTransformer
from pddl.parser.problem import ProblemTransformer

from qsrsim.core.errors import warn_cache, why


@functools.cache
def _grammar() -> Lark:
    """The pddl package's LALR grammar, for both start symbols (``domain``
    and ``problem``), built once per process.

    Lark's cached analysis is rebuilt when the grammar or lark changes, and
    skipped when its folder cannot be written (:func:`_watched`).
    """
    cache = grammar_cache()
    with _watched(cache):
        return Lark(GRAMMAR_FILE.read_text(), parser="lalr", import_paths=[PARSERS_DIRECTORY],
                    start=["domain", "problem"], cache=cache or False)


@contextlib.contextmanager
def _watched(cache: str | None):
    """Lark keys its cache file by the grammar, its options, lark's version
    and Python's, and analyses the grammar again (rewriting the file) when
    the key differs or the file cannot be read.  It says so only in its
    log, silenced by default: while lark builds, its records are taken
    off the log, and an existing entry it did not use (damaged, unreadable
    or of another lark) gives one warning line."""
    before = _stamp(cache)
    records: list[logging.LogRecord] = []

    def take(record: logging.LogRecord) -> bool:
        records.append(record)
        return False                    # nothing of lark's own reaches the terminal

    log = logging.getLogger("lark")
    level = log.level
    log.addFilter(take)
    log.setLevel(logging.DEBUG)
    try:
        yield
    finally:
        log.setLevel(level)
        log.removeFilter(take)
    if before is None:
        return
    failed = [r for r in records if str(r.msg).startswith("Failed to load")]
    if failed:
        exc = failed[0].exc_info[1] if failed[0].exc_info else None
        warn_cache(cache, f"damaged or not readable ({why(exc) if exc else 'lark'})",
                   "lark analysed the grammar again")
    elif _stamp(cache) != before or any(str(r.msg).startswith("Saving") for r in records):
        warn_cache(cache, "of another lark, Python or grammar",
                   "lark analysed the grammar again")


def _stamp(path: str | None) -> tuple | None:
    """What tells a file rewritten: inode, size, modification time (None: no file)."""
    try:
        st = os.stat(path) if path else None
    except OSError:
        return None
    return None if st is None else (st.st_ino, st.st_size, st.st_mtime_ns)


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
