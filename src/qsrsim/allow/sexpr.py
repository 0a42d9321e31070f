"""A small s-expression reader for PDDL text that remembers where every
atom and list starts and ends, so that the text can be edited in place.

``;`` starts a comment that runs to the end of its line.  Atoms keep their
spelling; :attr:`Atom.key` is the lower-case form PDDL compares by.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from qsrsim.core.errors import InputError


@dataclass
class Atom:
    """A word of the text and its span ``text[start:end]``."""

    text: str
    start: int
    end: int

    @property
    def key(self) -> str:
        """The word in lower case (PDDL names are case-insensitive)."""
        return self.text.lower()


@dataclass
class Form:
    """A parenthesised list: ``start`` is the index of "(", ``end`` the index
    just after its ")", ``items`` the atoms and forms inside, in order."""

    start: int
    end: int
    items: list         # of Atom | Form

    def head(self) -> str | None:
        """The first item's key when it is an atom, else None."""
        if self.items and isinstance(self.items[0], Atom):
            return self.items[0].key
        return None

    def lists(self, head: str) -> list[Form]:
        """The forms among the items whose head is ``head``, in order."""
        return [i for i in self.items if isinstance(i, Form) and i.head() == head]

    def after(self, keyword: str):
        """The item that follows the first atom ``keyword`` (such as
        ``:precondition``), or None when there is none."""
        keys = [i.key if isinstance(i, Atom) else None for i in self.items]
        if keyword in keys and keys.index(keyword) + 1 < len(self.items):
            return self.items[keys.index(keyword) + 1]
        return None


def read_sexp(text: str, source: str) -> list:
    """All top-level forms of ``text``; ``;`` starts a comment to line end.

    Raises :class:`InputError` naming ``source`` and the line and column of
    an unbalanced parenthesis.
    """
    stack: list[Form] = []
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
            stack.append(Form(i, -1, []))
            i += 1
        elif c == ")":
            if not stack:
                raise InputError(f"{source}: unbalanced ')' at {where(text, i)}")
            node = stack.pop()
            node.end = i + 1
            (stack[-1].items if stack else top).append(node)
            i += 1
        else:
            j = i
            while j < n and not text[j].isspace() and text[j] not in "();":
                j += 1
            (stack[-1].items if stack else top).append(Atom(text[i:j], i, j))
            i = j
    if stack:
        raise InputError(f"{source}: unbalanced '(' at {where(text, stack[-1].start)}")
    return top


def where(text: str, pos: int) -> str:
    """``line L column C`` (both from 1) of the index ``pos`` in ``text``."""
    line = text.count("\n", 0, pos) + 1
    col = pos - (text.rfind("\n", 0, pos) + 1) + 1
    return f"line {line} column {col}"


def define_form(forms: list, kind: str, source: str) -> Form:
    """The first ``(define ...)`` form; ``kind`` (domain, problem) names what
    was expected in the error raised when there is none."""
    for f in forms:
        if isinstance(f, Form) and f.head() == "define":
            return f
    raise InputError(f"{source}: no (define ({kind} ...) ...) form")


def same_atom(node, words: Sequence[str]) -> bool:
    """Whether ``node`` is the list ``(w0 w1 ...)``, case-insensitively."""
    return (isinstance(node, Form) and len(node.items) == len(words)
            and all(isinstance(a, Atom) and a.key == w.lower()
                    for a, w in zip(node.items, words)))
