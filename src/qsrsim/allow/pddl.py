"""Step 4, planning side: put the learnt ``allowed`` test into a PDDL operator.

The paper places ``Allowed(action, object1, object2)`` in the precondition of
the robot's releasing action.  In PDDL the action is implicit (the predicate
sits in that action's precondition), so the atom is ``(allowed ?o1 ?o2)`` over
the action's two object parameters: the object released and the object it is
released over.  A planner then applies the release only for pairs whose
``(allowed o1 o2)`` fact is in the problem's ``:init``; the pipeline adds those
facts with :func:`add_init_facts` when the ASP query says the release is
allowed.

How the domain is edited
------------------------
The domain is parsed with the ``pddl`` package to check it and to read the
action's parameters and their types, but the output is *not* printed by the
``pddl`` formatter (which drops comments and reorders predicates and actions).
Instead the original text is edited in place at the positions of an
s-expression reading of it: one declaration is inserted into ``:predicates``
and one literal into the action's precondition.  Everything else (comments,
order, layout, other actions, requirements, types, constants) is kept byte for
byte.  The result is parsed with ``pddl`` again before it is returned.

Both edits are idempotent: a declaration of the predicate that is already
there is reused, and a literal that is already a conjunct is not added again.
"""

from __future__ import annotations

import functools
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

from lark import Lark
from pddl.logic.base import And
from pddl.logic.predicates import Predicate
from pddl.parser import GRAMMAR_FILE, PARSERS_DIRECTORY
from pddl.parser.domain import DomainTransformer
from pddl.parser.problem import ProblemTransformer

from qsrsim.core.errors import InputError
from qsrsim.core.util import write_text_atomic

__all__ = [
    "OperatorEdit",
    "add_allowed",
    "add_allowed_file",
    "add_init_facts",
    "edit_domain",
    "write_atomic",
]

# A PDDL name as the ``pddl`` package's grammar reads it.
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_-]*\Z")
# Words that cannot be a predicate's name.
_RESERVED = {"and", "or", "not", "imply", "exists", "forall", "when",
             "either", "oneof", "define", "domain", "problem", "object"}


# --------------------------------------------------------------------------
# A small s-expression reader that remembers where everything is in the text.

@dataclass
class _Atom:
    text: str
    start: int
    end: int

    @property
    def key(self) -> str:
        return self.text.lower()


@dataclass
class _List:
    start: int          # index of "("
    end: int            # index just after ")"
    items: list         # of _Atom | _List

    def head(self) -> str | None:
        if self.items and isinstance(self.items[0], _Atom):
            return self.items[0].key
        return None

    def lists(self, head: str) -> list["_List"]:
        return [i for i in self.items if isinstance(i, _List) and i.head() == head]


def _read_sexp(text: str, source: str) -> list:
    """All top-level forms of ``text``; ``;`` starts a comment to line end."""
    stack: list[_List] = []
    top: list = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c == ";":
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif c.isspace():
            i += 1
        elif c == "(":
            stack.append(_List(i, -1, []))
            i += 1
        elif c == ")":
            if not stack:
                raise InputError(f"{source}: unbalanced ')' at {_where(text, i)}")
            node = stack.pop()
            node.end = i + 1
            (stack[-1].items if stack else top).append(node)
            i += 1
        else:
            j = i
            while j < n and not text[j].isspace() and text[j] not in "();":
                j += 1
            (stack[-1].items if stack else top).append(_Atom(text[i:j], i, j))
            i = j
    if stack:
        raise InputError(f"{source}: unbalanced '(' at {_where(text, stack[-1].start)}")
    return top


def _where(text: str, pos: int) -> str:
    line = text.count("\n", 0, pos) + 1
    col = pos - (text.rfind("\n", 0, pos) + 1) + 1
    return f"line {line} column {col}"


def _define(forms: list, kind: str, source: str) -> _List:
    for f in forms:
        if isinstance(f, _List) and f.head() == "define":
            return f
    raise InputError(f"{source}: no (define ({kind} ...) ...) form")


def _same_atom(node, words: Sequence[str]) -> bool:
    """Whether ``node`` is the list ``(w0 w1 ...)``, case-insensitively."""
    return (isinstance(node, _List) and len(node.items) == len(words)
            and all(isinstance(a, _Atom) and a.key == w.lower()
                    for a, w in zip(node.items, words)))


def _insertion(text: str, node: _List, items: list[str]) -> tuple[int, str]:
    """Where and what to insert so ``items`` become ``node``'s last elements.

    A list laid out one element per line gets one new line per item at the
    indentation of its last element (after a comment that ends that line, so
    the comment stays with its element); a one-line list gets the items
    appended on the same line.
    """
    if len(node.items) <= 1:
        return node.end - 1, "".join(" " + s for s in items)
    last = node.items[-1]
    body = text[node.start:node.end]
    if "\n" not in body:
        return last.end, "".join(" " + s for s in items)
    line_start = text.rfind("\n", 0, last.start) + 1
    lead = text[line_start:last.start]
    indent = lead if lead.strip() == "" else re.match(r"[ \t]*", lead).group(0)
    pos = last.end
    newline = text.find("\n", last.end, node.end)
    if newline >= 0:
        rest = text[last.end:newline]
        if rest.strip() == "" or rest.lstrip().startswith(";"):
            pos = newline
    return pos, "".join("\n" + indent + s for s in items)


def _apply(text: str, edits: list[tuple[int, int, str]]) -> str:
    """Replace ``text[start:end]`` by ``new`` for each edit (non-overlapping)."""
    for start, end, new in sorted(edits, key=lambda e: e[0], reverse=True):
        text = text[:start] + new + text[end:]
    return text


def _one_line(exc: BaseException) -> str:
    lines = [s.strip() for s in str(exc).splitlines() if s.strip()]
    return lines[0] if lines else type(exc).__name__


# --------------------------------------------------------------------------
# Domain

@dataclass(frozen=True)
class OperatorEdit:
    """What :func:`edit_domain` did.

    ``declaration`` and ``literal`` are the texts added, or ``None`` when that
    part was already present (then ``text`` may equal the input).
    """

    text: str
    domain: str
    action: str
    predicate: str
    params: tuple[str, str]
    declaration: str | None
    literal: str | None

    @property
    def changed(self) -> bool:
        return self.declaration is not None or self.literal is not None


@functools.cache
def _grammar() -> Lark:
    """The pddl package's LALR grammar, for both start symbols (``domain``
    and ``problem``), built once per process.

    ``pddl``'s own parser classes build it anew for every instance (about
    0.1 s each), and their transformer keeps what it read (constants,
    predicates) between texts, so one parser cannot safely be reused.  The
    grammar holds no such state; each text gets a fresh transformer.  Lark
    keeps its analysis of the grammar in :func:`grammar_cache` (a tenth of
    the time to load; rebuilt when the grammar or lark changes, skipped
    when that folder cannot be written).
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


def _parse_domain(text: str, source: str):
    try:
        return parse_domain_text(text)
    except Exception as exc:  # lark and pddl raise many kinds
        raise InputError(
            f"{source}: not a PDDL domain the pddl parser accepts: "
            f"{_missing_part(text) or _one_line(exc)}") from None


def _missing_part(text: str) -> str | None:
    """Name an action without :precondition or :effect, if there is one.

    pddl 0.5.1 fails on such an action with a bare ``TypeError``; this turns
    that into a message that says what to change.
    """
    try:
        forms = _read_sexp(text, "")
    except InputError:
        return None
    for top in forms:
        if not (isinstance(top, _List) and top.head() == "define"):
            continue
        for act in top.lists(":action"):
            keys = {i.key for i in act.items if isinstance(i, _Atom)}
            name = act.items[1].text if len(act.items) > 1 and isinstance(
                act.items[1], _Atom) else "?"
            for part in (":precondition", ":effect"):
                if part not in keys:
                    return (f"action {name!r} has no {part} (the pddl parser "
                            f"needs one; write '{part} ()' for none)")
    return None


def _type_text(tags) -> str | None:
    tags = sorted(str(t) for t in tags)
    if not tags:
        return None
    if len(tags) == 1:
        return tags[0]
    return "(either " + " ".join(tags) + ")"


def _ancestors(t: str, types) -> set[str]:
    seen = {t.lower(), "object"}
    parents = {str(k).lower(): (str(v).lower() if v else "object")
               for k, v in (types or {}).items()}
    while t.lower() in parents and parents[t.lower()] not in seen:
        t = parents[t.lower()]
        seen.add(t)
    return seen


def _fits(param_tags, decl_tags, types) -> bool:
    """Whether a parameter of types ``param_tags`` may fill a slot ``decl_tags``."""
    if not decl_tags:
        return True
    decl = {str(t).lower() for t in decl_tags}
    if not param_tags:
        return "object" in decl
    return all(_ancestors(str(t), types) & decl for t in param_tags)


def _check_predicate_name(predicate: str, where: str) -> None:
    if not _NAME.match(predicate or "") or predicate.lower() in _RESERVED:
        raise InputError(f"{where}: {predicate!r} is not a usable PDDL predicate name")


def edit_domain(domain_text: str, action: str, predicate: str = "allowed",
                params: Sequence[str] | None = None,
                source: str = "<domain>") -> OperatorEdit:
    """Add ``(predicate ?o1 ?o2)`` to ``action``'s precondition.

    ``params`` names the two action parameters (``"?o"`` or ``"o"``): the
    object released and the object it is released over.  By default they are
    the action's first two parameters.  The predicate is declared in
    ``:predicates`` with those parameters' types unless a two-place
    declaration of it is already there.  ``source`` names the domain in error
    messages (a file name).
    """
    where = f"{source}: action {action!r}"
    _check_predicate_name(predicate, source)
    domain = _parse_domain(domain_text, source)

    matches = [a for a in domain.actions if a.name.lower() == action.lower()]
    if not matches:
        names = ", ".join(sorted(a.name for a in domain.actions)) or "none"
        raise InputError(f"{where}: no such action in domain "
                         f"{domain.name!r} (actions: {names})")
    act = matches[0]
    variables = list(act.parameters)

    if params is None:
        if len(variables) < 2:
            raise InputError(
                f"{where}: has {len(variables)} parameter(s); the "
                f"{predicate} precondition needs two object parameters "
                "(the object released and the object it is released over)")
        chosen = variables[:2]
    else:
        names = [p.strip().lstrip("?") for p in params]
        if len(names) != 2 or not all(names):
            raise InputError(f"{where}: give exactly two parameters for "
                             f"{predicate}, got {list(params)!r}")
        if names[0].lower() == names[1].lower():
            raise InputError(f"{where}: the two parameters must differ, "
                             f"got ?{names[0]} twice")
        by_name = {v.name.lower(): v for v in variables}
        chosen = []
        for nm in names:
            if nm.lower() not in by_name:
                have = " ".join("?" + v.name for v in variables) or "none"
                raise InputError(f"{where}: has no parameter ?{nm} "
                                 f"(its parameters: {have})")
            chosen.append(by_name[nm.lower()])
    pnames = tuple("?" + v.name for v in chosen)

    # The predicate: reuse a declaration if there is one.
    declared = [p for p in domain.predicates if p.name.lower() == predicate.lower()]
    declaration = None
    if declared:
        decl = declared[0]
        if decl.arity != 2:
            raise InputError(
                f"{source}: predicate {predicate!r} is already declared with "
                f"{decl.arity} argument(s); the {predicate} precondition needs two")
        for v, slot in zip(chosen, decl.terms):
            if not _fits(v.type_tags, slot.type_tags, domain.types):
                raise InputError(
                    f"{where}: parameter ?{v.name} of type "
                    f"{_type_text(v.type_tags) or 'object'} does not fit the "
                    f"declared ({predicate} ...) argument of type "
                    f"{_type_text(slot.type_tags)}")
    else:
        parts = [predicate]
        for v in chosen:
            t = _type_text(v.type_tags)
            parts.append(f"?{v.name} - {t}" if t else f"?{v.name}")
        declaration = "(" + " ".join(parts) + ")"
    literal_words = (predicate, *pnames)
    literal = "(" + " ".join(literal_words) + ")"

    # Locate the places to edit in the text.
    top = _define(_read_sexp(domain_text, source), "domain", source)
    edits: list[tuple[int, int, str]] = []

    if declaration is not None:
        preds = top.lists(":predicates")
        if preds:
            pos, new = _insertion(domain_text, preds[0], [declaration])
            edits.append((pos, pos, new))
        else:
            # A new section goes before the first :functions, :action or
            # :derived form (the order the PDDL grammar requires).
            later = [i for i in top.items if isinstance(i, _List)
                     and i.head() in (":functions", ":action", ":derived")]
            anchor = later[0].start if later else top.end - 1
            line_start = domain_text.rfind("\n", 0, anchor) + 1
            lead = domain_text[line_start:anchor]
            if lead.strip() == "" and later:
                new = f"(:predicates {declaration})\n{lead}"
            else:
                new = f" (:predicates {declaration}) "
            edits.append((anchor, anchor, new))

    act_nodes = [i for i in top.lists(":action")
                 if len(i.items) > 1 and isinstance(i.items[1], _Atom)
                 and i.items[1].key == act.name.lower()]
    if not act_nodes:  # pddl found it, so this would be a bug here
        raise AssertionError(f"action {act.name} not found in the text")
    node = act_nodes[0]
    keys = [i.key if isinstance(i, _Atom) else None for i in node.items]
    added_literal: str | None = literal
    if ":precondition" in keys and keys.index(":precondition") + 1 < len(node.items):
        pre = node.items[keys.index(":precondition") + 1]
        if isinstance(pre, _List) and pre.head() == "and":
            if any(_same_atom(c, literal_words) for c in pre.items[1:]):
                added_literal = None
            else:
                pos, new = _insertion(domain_text, pre, [literal])
                edits.append((pos, pos, new))
        elif isinstance(pre, _List) and not pre.items:          # ()
            edits.append((pre.start, pre.end, f"(and {literal})"))
        elif _same_atom(pre, literal_words):
            added_literal = None
        else:                                                   # one formula
            old = domain_text[pre.start:pre.end]
            edits.append((pre.start, pre.end, f"(and {old} {literal})"))
    else:
        # No precondition: add one right after the parameter list.
        if ":parameters" in keys and keys.index(":parameters") + 1 < len(node.items):
            after = node.items[keys.index(":parameters") + 1].end
        else:
            after = node.items[1].end
        edits.append((after, after, f" :precondition (and {literal})"))

    text = _apply(domain_text, edits)
    _verify(text, act.name, literal_words, source)
    return OperatorEdit(text=text, domain=str(domain.name), action=str(act.name),
                        predicate=predicate, params=pnames,
                        declaration=declaration, literal=added_literal)


def _verify(text: str, action: str, literal_words: Sequence[str], source: str) -> None:
    """The edited domain parses and the action's precondition has the literal."""
    try:
        dom = _parse_domain(text, source)
    except InputError as exc:  # an edit that breaks the domain is a bug here
        raise AssertionError(f"edited domain does not parse: {exc}") from None
    act = next(a for a in dom.actions if a.name == action)
    pre = act.precondition
    conj = list(pre.operands) if isinstance(pre, And) else [pre]
    want = [w.lower() for w in literal_words]
    ok = any(isinstance(c, Predicate)
             and [str(c.name).lower(), *("?" + str(t.name).lower() for t in c.terms)] == want
             for c in conj)
    if not ok:
        raise AssertionError(f"edited precondition of {action} lacks {literal_words}")


def add_allowed(domain_text: str, action: str, predicate: str = "allowed",
                params: Sequence[str] | None = None,
                source: str = "<domain>") -> str:
    """The domain text with ``(predicate ?o1 ?o2)`` in ``action``'s precondition.

    See :func:`edit_domain`; this returns only the new text.
    """
    return edit_domain(domain_text, action, predicate, params, source).text


def _read_text(path: Path, what: str) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: no such {what} file") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory, not a {what} file") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text ({exc.reason} at byte "
                         f"{exc.start})") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror}") from None


def write_atomic(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically (see :func:`qsrsim.core.util.atomic_output`)."""
    write_text_atomic(path, text)


def add_allowed_file(domain_path: str | os.PathLike, action: str,
                     out_path: str | os.PathLike, predicate: str = "allowed",
                     params: Sequence[str] | None = None) -> OperatorEdit:
    """Read a domain file, add the precondition, write ``out_path`` atomically.

    ``out_path`` may be ``domain_path`` itself (an explicit in-place edit);
    nothing is written when any check fails.
    """
    domain_path = Path(domain_path)
    text = _read_text(domain_path, "PDDL domain")
    edit = edit_domain(text, action, predicate, params, source=str(domain_path))
    write_atomic(out_path, edit.text)
    return edit


# --------------------------------------------------------------------------
# Problem

def add_init_facts(problem_text: str, facts: Iterable[Sequence[str]],
                   constants: Iterable[str] = (),
                   source: str = "<problem>") -> str:
    """The problem text with ground atoms such as ``("allowed", "die", "table")``
    added to its ``:init``.

    Each argument must be an object of the problem (or one of ``constants``,
    for the domain's constants).  Atoms already in ``:init`` are not added
    again; the rest of the text is kept as it is.
    """
    try:
        problem = parse_problem_text(problem_text)
    except Exception as exc:
        raise InputError(f"{source}: not a PDDL problem the pddl parser "
                         f"accepts: {_one_line(exc)}") from None
    known = {str(o.name).lower() for o in problem.objects}
    known |= {str(c).lower() for c in constants}

    atoms: list[tuple[str, ...]] = []
    for fact in facts:
        if isinstance(fact, str) or not fact:
            raise InputError(f"{source}: a fact is a non-empty tuple of names "
                             f"such as ('allowed', 'die', 'table'), got {fact!r}")
        words = tuple(str(w) for w in fact)
        _check_predicate_name(words[0], source)
        for w in words[1:]:
            if not _NAME.match(w):
                raise InputError(f"{source}: fact {words!r}: {w!r} is not a PDDL name")
            if w.lower() not in known:
                raise InputError(f"{source}: fact ({' '.join(words)}): {w!r} is "
                                 "not an object of the problem")
        if not any(tuple(x.lower() for x in a) == tuple(x.lower() for x in words)
                   for a in atoms):
            atoms.append(words)

    top = _define(_read_sexp(problem_text, source), "problem", source)
    inits = top.lists(":init")
    if not inits:  # the pddl grammar requires :init, so a bug if reached
        raise AssertionError("problem has no :init")
    init = inits[0]
    new = [a for a in atoms if not any(_same_atom(c, a) for c in init.items[1:])]
    if not new:
        return problem_text
    pos, ins = _insertion(problem_text, init, ["(" + " ".join(a) + ")" for a in new])
    text = _apply(problem_text, [(pos, pos, ins)])
    try:
        parse_problem_text(text)
    except Exception as exc:
        raise AssertionError(f"edited problem does not parse: {exc}") from None
    return text
