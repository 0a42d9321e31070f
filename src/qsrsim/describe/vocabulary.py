"""The description vocabulary of ``logic/``: which files derive what.

The encodings live in the top-level ``logic/`` folder (see
:func:`qsrsim.core.paths.logic_dir`).  Each list below is complete for its
job and ends with the file of its ``#show`` directives, so
``asp.solve(encoding_paths(LIST), facts)`` returns exactly the atoms the
job reads:

``DESCRIPTION_FILES``
    measurement facts -> ``holds(S, Aspect, Pred)`` for every state S.
``LABEL_FILES``
    plus ``labels.lp``: ``label(I, 0|1)`` and ``label_mismatch(I, A)``
    for every ``instance(I)`` against the state ``goal``.
``LIMIT_FILES``
    plus ``limits.lp``: ``limit(Param, Lo, Hi)`` / ``limit_error(Param)``
    from the state ``init`` and the scene facts.
``BOUND_FILES``
    ``LIMIT_FILES`` plus ``show/bounds.lp``: also ``bound/4``, the
    reasons of the limits.
``BATCH_FILES``
    the labelling rules with ``show/batch_rows.lp`` instead of
    ``show.lp``: one row term per instance (``label_batch``), without
    ``compact_tuples.lp`` (loaded again when a scene has its own files).
``VOCABULARY_FILES``
    ``DESCRIPTION_FILES`` plus ``show/vocabulary.lp``: the
    ``vocabulary/4`` facts.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import clingo

from qsrsim.core import asp
from qsrsim.core.paths import logic_dir, logic_file

#: files that define a vocabulary/4 fact for each predicate, in the
#: order ``qsrsim vocabulary`` lists them
ASPECT_FILES = ("connectedness.lp", "direction.lp", "orientation.lp",
                "linear_velocity.lp", "angular_velocity.lp")

#: the input schema, what is read of a state, and the rules deciding
#: holds/3 (no #show)
_RULES = ["schema.lp", "state_input.lp", "params.lp", "rcc8.lp", *ASPECT_FILES]
#: the tuples of the compact states for a user's own rules (the rules of
#: _RULES read measured/23 directly); the batch loads them only with a
#: scene's own logic files
COMPACT_TUPLE_FILES = ["compact_tuples.lp"]
DESCRIPTION_FILES = _RULES + COMPACT_TUPLE_FILES + ["show.lp"]
LABEL_FILES = DESCRIPTION_FILES + ["labels.lp", "start.lp"]
LIMIT_FILES = DESCRIPTION_FILES + ["limits.lp"]
BOUND_FILES = LIMIT_FILES + ["show/bounds.lp"]
BATCH_FILES = _RULES + ["labels.lp", "start.lp", "show/batch_rows.lp"]
VOCABULARY_FILES = DESCRIPTION_FILES + ["show/vocabulary.lp"]


@dataclass(frozen=True)
class Predicate:
    """One predicate of the vocabulary, e.g. ``p1 over/2``."""

    aspect: str
    name: str
    arity: int
    meaning: str

    def __iter__(self):  # unpack as (aspect, name, arity, meaning)
        return iter((self.aspect, self.name, self.arity, self.meaning))

    @property
    def signature(self) -> str:
        return f"{self.name}/{self.arity}"

    def as_fact(self) -> str:
        meaning = self.meaning.replace("\\", "\\\\").replace('"', '\\"')
        return f'vocabulary({self.aspect},{self.name},{self.arity},"{meaning}").'


def _fact_positions() -> dict[tuple[str, str], tuple[int, int]]:
    """(aspect, name) -> (file index, line) of each vocabulary/4 fact."""
    from clingo import ast  # deferred: start-up time (some 10 ms; only listings need it)
    positions: dict[tuple[str, str], tuple[int, int]] = {}
    for index, name in enumerate(ASPECT_FILES):
        def on_statement(stm, index=index):
            if stm.ast_type != ast.ASTType.Rule or stm.body:
                return
            head = stm.head
            if head.ast_type != ast.ASTType.Literal:
                return
            atom = head.atom
            if atom.ast_type != ast.ASTType.SymbolicAtom:
                return
            term = atom.symbol
            if (term.ast_type == ast.ASTType.Function and term.name == "vocabulary"
                    and len(term.arguments) == 4):
                key = (str(term.arguments[0]), str(term.arguments[1]))
                positions.setdefault(key, (index, stm.location.begin.line))
        ast.parse_files([str(logic_file(name))], on_statement)
    return positions


def load_vocabulary() -> list[Predicate]:
    """All predicates of the vocabulary, derived by clingo.

    The ``vocabulary(Aspect, Name, Arity, Meaning)`` atoms of a grounding
    of ``DESCRIPTION_FILES`` (with no facts), sorted by aspect and then
    by where they are declared in ``logic/``.
    """
    symbols = asp.solve(asp.encoding_paths(VOCABULARY_FILES), "")
    positions = _fact_positions()
    found = []
    for sym in asp.atoms(symbols, "vocabulary", 4):
        aspect, name, arity, meaning = sym.arguments
        if arity.type != clingo.SymbolType.Number or meaning.type != clingo.SymbolType.String:
            raise ValueError(f"malformed vocabulary fact: {sym}")
        found.append(Predicate(str(aspect), str(name), arity.number, meaning.string))
    far = (len(ASPECT_FILES), 0)
    found.sort(key=lambda p: (p.aspect, positions.get((p.aspect, p.name), far), p.name))
    return found


def vocabulary_hash() -> str:
    """sha256 (hex) over the bytes of all ``.lp`` files of ``logic/`` (and
    its subfolders), by relative path."""
    digest = hashlib.sha256()
    root = logic_dir()
    for path in sorted(root.rglob("*.lp"), key=lambda p: p.relative_to(root).as_posix()):
        digest.update(path.read_bytes())
    return digest.hexdigest()
