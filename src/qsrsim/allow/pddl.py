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
Instead the original text is edited in place by :mod:`qsrsim.allow.pddl_writer`
at the positions of an s-expression reading of it
(:mod:`qsrsim.allow.sexpr`): one declaration is inserted into ``:predicates``
and one literal into the action's precondition.  Everything else (comments,
order, layout, other actions, requirements, types, constants) is kept byte for
byte.  The result is parsed with ``pddl`` again before it is returned.

Both edits are idempotent: a declaration of the predicate that is already
there is reused, and a literal that is already a conjunct is not added again.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from pddl.logic.base import And
from pddl.logic.predicates import Predicate

from qsrsim.allow.pddl_grammar import parse_domain_text, parse_problem_text
from qsrsim.allow.pddl_writer import add_conjunct, add_section, append_items, apply_edits, form
from qsrsim.allow.sexpr import Atom, Form, define_form, read_sexp, same_atom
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
# The domain sections that must come after :predicates (the PDDL grammar's order).
_AFTER_PREDICATES = (":functions", ":action", ":derived")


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
        """Whether the edit added anything to the domain."""
        return self.declaration is not None or self.literal is not None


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
        forms = read_sexp(text, "")
    except InputError:
        return None
    for top in forms:
        if not (isinstance(top, Form) and top.head() == "define"):
            continue
        for act in top.lists(":action"):
            keys = {i.key for i in act.items if isinstance(i, Atom)}
            name = act.items[1].text if len(act.items) > 1 and isinstance(
                act.items[1], Atom) else "?"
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
    act = _find_action(domain, action, where)
    chosen = _chosen_parameters(list(act.parameters), params, predicate, where)
    pnames = tuple("?" + v.name for v in chosen)
    declaration = _declaration(domain, predicate, chosen, where, source)
    literal_words = (predicate, *pnames)
    literal = form(*literal_words)

    top = define_form(read_sexp(domain_text, source), "domain", source)
    edits = [] if declaration is None else [_declare(domain_text, top, declaration)]
    node = _action_form(top, act.name)
    added_literal: str | None = None
    if not _has_conjunct(node, literal_words):
        edits.append(add_conjunct(domain_text, node, literal))
        added_literal = literal

    text = apply_edits(domain_text, edits)
    _verify(text, act.name, literal_words, source)
    return OperatorEdit(text=text, domain=str(domain.name), action=str(act.name),
                        predicate=predicate, params=pnames,
                        declaration=declaration, literal=added_literal)


def _find_action(domain, action: str, where: str):
    """The action of ``domain`` named ``action`` (case-insensitively)."""
    matches = [a for a in domain.actions if a.name.lower() == action.lower()]
    if not matches:
        names = ", ".join(sorted(a.name for a in domain.actions)) or "none"
        raise InputError(f"{where}: no such action in domain "
                         f"{domain.name!r} (actions: {names})")
    return matches[0]


def _chosen_parameters(variables: list, params: Sequence[str] | None, predicate: str,
                       where: str) -> list:
    """The two parameters of the action that ``params`` names (default: its first two)."""
    if params is None:
        if len(variables) < 2:
            raise InputError(
                f"{where}: has {len(variables)} parameter(s); the "
                f"{predicate} precondition needs two object parameters "
                "(the object released and the object it is released over)")
        return variables[:2]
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
    return chosen


def _declaration(domain, predicate: str, chosen: list, where: str,
                 source: str) -> str | None:
    """The declaration to add to ``:predicates``, or None when a fitting
    two-place declaration of ``predicate`` is already there."""
    declared = [p for p in domain.predicates if p.name.lower() == predicate.lower()]
    if not declared:
        parts = [predicate]
        for v in chosen:
            t = _type_text(v.type_tags)
            parts.append(f"?{v.name} - {t}" if t else f"?{v.name}")
        return form(*parts)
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
    return None


def _declare(text: str, top: Form, declaration: str):
    """The edit that adds ``declaration`` to ``:predicates`` (made when missing)."""
    preds = top.lists(":predicates")
    if preds:
        return append_items(text, preds[0], [declaration])
    return add_section(text, top, form(":predicates", declaration), _AFTER_PREDICATES)


def _action_form(top: Form, name: str) -> Form:
    """The ``(:action name ...)`` form of the domain's text."""
    nodes = [i for i in top.lists(":action")
             if len(i.items) > 1 and isinstance(i.items[1], Atom)
             and i.items[1].key == name.lower()]
    if not nodes:  # pddl found it, so this would be a bug here
        raise AssertionError(f"action {name} not found in the text")
    return nodes[0]


def _has_conjunct(action: Form, literal_words: Sequence[str]) -> bool:
    """Whether the action's precondition is the literal or a conjunction holding it."""
    pre = action.after(":precondition")
    if isinstance(pre, Form) and pre.head() == "and":
        return any(same_atom(c, literal_words) for c in pre.items[1:])
    return same_atom(pre, literal_words)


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

    top = define_form(read_sexp(problem_text, source), "problem", source)
    inits = top.lists(":init")
    if not inits:  # the pddl grammar requires :init, so a bug if reached
        raise AssertionError("problem has no :init")
    init = inits[0]
    new = [a for a in atoms if not any(same_atom(c, a) for c in init.items[1:])]
    if not new:
        return problem_text
    text = apply_edits(problem_text, [append_items(problem_text, init, [form(*a) for a in new])])
    try:
        parse_problem_text(text)
    except Exception as exc:
        raise AssertionError(f"edited problem does not parse: {exc}") from None
    return text
