"""The one writer of PDDL text: every domain and problem that qsrsim writes
is made here, by text edits at the positions of an s-expression reading
(:mod:`qsrsim.allow.sexpr`), or, for a problem qsrsim makes itself, from a
fixed layout that later edits extend.

An edit is ``(start, end, new)``: ``text[start:end]`` becomes ``new``.
Nothing outside the edits changes, so a user's file keeps its comments,
order and layout byte for byte.  Items added to a list laid out one per
line get one line each at the indentation of its last item (after a
comment that ends that line, so the comment stays with its item); items
added to a one-line list are appended on that line.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence

from qsrsim.allow.sexpr import Form

#: ``text[start:end]`` is replaced by ``new``
Edit = tuple[int, int, str]


def form(*words: str) -> str:
    """The PDDL list of ``words``: ``form("on", "?o", "?s")`` is ``(on ?o ?s)``."""
    return "(" + " ".join(words) + ")"


def apply_edits(text: str, edits: Iterable[Edit]) -> str:
    """``text`` with each edit made (the edits must not overlap)."""
    for start, end, new in sorted(edits, key=lambda e: e[0], reverse=True):
        text = text[:start] + new + text[end:]
    return text


def append_items(text: str, node: Form, items: list[str]) -> Edit:
    """The edit that makes ``items`` ``node``'s last elements (see the module's
    layout rule)."""
    if len(node.items) <= 1:
        return node.end - 1, node.end - 1, "".join(" " + s for s in items)
    last = node.items[-1]
    body = text[node.start:node.end]
    if "\n" not in body:
        return last.end, last.end, "".join(" " + s for s in items)
    line_start = text.rfind("\n", 0, last.start) + 1
    lead = text[line_start:last.start]
    indent = lead if lead.strip() == "" else re.match(r"[ \t]*", lead).group(0)
    pos = last.end
    newline = text.find("\n", last.end, node.end)
    if newline >= 0:
        rest = text[last.end:newline]
        if rest.strip() == "" or rest.lstrip().startswith(";"):
            pos = newline
    return pos, pos, "".join("\n" + indent + s for s in items)


def add_section(text: str, parent: Form, section: str, before: Sequence[str]) -> Edit:
    """The edit that puts ``section`` (a whole form) into ``parent`` before its
    first form whose head is in ``before``, or at its end.

    Before a form that starts its own line, the section gets a line of its own
    at that form's indentation; elsewhere it is set off by spaces.
    """
    later = [i for i in parent.items if isinstance(i, Form) and i.head() in before]
    anchor = later[0].start if later else parent.end - 1
    line_start = text.rfind("\n", 0, anchor) + 1
    lead = text[line_start:anchor]
    if lead.strip() == "" and later:
        new = f"{section}\n{lead}"
    else:
        new = f" {section} "
    return anchor, anchor, new


def add_conjunct(text: str, action: Form, literal: str) -> Edit:
    """The edit that adds ``literal`` to the precondition of ``action`` (an
    ``(:action ...)`` form).

    An ``(and ...)`` gets it as its last conjunct, an empty ``()`` becomes
    ``(and literal)``, one other formula becomes ``(and formula literal)``, and
    an action without a precondition gets one right after its parameter list.
    """
    pre = action.after(":precondition")
    if isinstance(pre, Form) and pre.head() == "and":
        return append_items(text, pre, [literal])
    if isinstance(pre, Form) and not pre.items:                 # ()
        return pre.start, pre.end, form("and", literal)
    if pre is not None:                                         # one formula
        return pre.start, pre.end, form("and", text[pre.start:pre.end], literal)
    params = action.after(":parameters")
    after = params.end if params is not None else action.items[1].end
    return after, after, " :precondition " + form("and", literal)


def problem_text(comment: str, name: str, domain: str,
                 objects: Sequence[tuple[Sequence[str], str]], init: Sequence[str],
                 goals: Sequence[str]) -> str:
    """A new problem in qsrsim's layout: a ``;`` comment line, the objects
    ``[(names, type), ...]`` one type per line, one ``:init`` atom per line,
    and the conjunction of ``goals``."""
    objs = "\n    ".join(" ".join(names) + " - " + kind for names, kind in objects)
    return (f"; {comment}\n"
            f"(define (problem {name})\n  (:domain {domain})\n"
            f"  (:objects\n    {objs})\n  (:init\n    " + "\n    ".join(init) + ")\n"
            f"  (:goal (and {' '.join(goals)})))\n")

