"""Running clingo on the encodings of ``logic/`` plus facts from Python.

Everything that calls clingo goes through :func:`solve`: one control
object, one grounding of the whole batch, symbols copied out inside
``on_model`` (a model is invalid once the callback returns).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import clingo

from qsrsim.core.errors import InputError
from qsrsim.core.paths import logic_dir, logic_file

# ----------------------------------------------------------------------
# clingo's integers

#: clingo's integers are signed 32-bit: arithmetic beyond this wraps round
#: silently (4294967396 acts as 100).
INT32_MAX = 2**31 - 1

#: the largest magnitude of a constant or of a measured length, angle or
#: rate written for the vocabulary: floor(sqrt(2**31 - 1)) = 46340, so
#: that the product of two of them (``|V|*F/100`` in limits.lp) and sums
#: of up to 16 of them (``H+D+z_above_hi``, the ``|V-t| - |V-t-1| ...``
#: of the velocity rules) stay inside INT32_MAX.  In the units of the
#: facts: 46.34 m, 46.34 m/s, 46.34 rad, 46.34 rad/s.
INT_BOUND = 46340

#: the largest area (mm2) written for the vocabulary (1000 m2); areas are
#: only compared and subtracted pairwise (``A1 - Ov``), never multiplied.
AREA_BOUND = 10**9


def check_int(value: int, what: str, bound: int = INT_BOUND, unit: str = "") -> int:
    """``value`` when ``|value| <= bound``, else an InputError naming ``what``.

    Every integer that Python hands to clingo goes through here (scene
    constants, measurement facts, states), so that no term of the
    vocabulary can wrap round clingo's 32-bit integers.
    """
    if not -bound <= value <= bound:
        u = f" {unit}" if unit else ""
        raise InputError(f"{what} = {value}{u} is outside [-{bound}, {bound}], the range "
                         f"qsrsim allows for clingo's 32-bit integers")
    return value


# ----------------------------------------------------------------------
# the #const definitions of encodings

@dataclass(frozen=True)
class Constant:
    """One ``#const name = value.`` of an encoding."""

    name: str
    default: str          # the value as written, e.g. "60" or "paper"
    numeric: bool         # an integer (or integer arithmetic), not a symbol
    file: Path


_NUMERIC = re.compile(r"^[\s\d()+*/-]+$")


def defined_constants(paths: Iterable[Path | str]) -> dict[str, Constant]:
    """The ``#const`` definitions of ``paths``: {name: Constant}.

    Read with clingo's own parser (comments, ``[override]`` and symbolic
    values such as ``#const allowed_mode = paper.`` included).  A file that
    does not parse is an :class:`InputError` with clingo's message.
    The first definition of a name wins, as in clingo without ``[override]``.
    """
    paths = list(paths)
    if not paths:            # (clingo.ast takes some 10 ms to import)
        return {}
    import clingo.ast  # deferred: start-up time (some 10 ms; not every run has constants)

    found: dict[str, Constant] = {}
    for path in paths:
        path = Path(path)
        messages: list[str] = []

        def on_statement(stm, path=path):
            if stm.ast_type == clingo.ast.ASTType.Definition:
                text = str(stm.value)
                c = Constant(stm.name, text, bool(_NUMERIC.match(text)), path)
                if stm.name not in found or not stm.is_default:
                    found[stm.name] = c

        try:
            clingo.ast.parse_files([str(path)], on_statement,
                                   logger=lambda code, msg, messages=messages: messages.append(
                                       " ".join(msg.split())),
                                   message_limit=5)
        except RuntimeError as exc:
            detail = "; ".join(messages) or str(exc)
            raise InputError(f"ASP program rejected by clingo: {detail}") from None
    return found


@lru_cache(maxsize=4)
def _package_constants(folder: Path) -> dict[str, Constant]:
    return defined_constants(sorted(folder.glob("*.lp")))


def known_constants(extra: Iterable[Path | str] = ()) -> dict[str, Constant]:
    """Constants a user may set: those of every encoding in ``logic/``
    (``allowed.lp`` included) and of ``extra`` files (a scene's own
    ``logic = [...]``)."""
    out = dict(_package_constants(logic_dir()))
    for name, c in defined_constants(extra).items():
        out.setdefault(name, c)
    return out


def check_constants(values: Mapping[str, object], extra: Iterable[Path | str] = (),
                    where=lambda name: f"-c {name}") -> None:
    """InputError for a constant no encoding defines (a typo), for an
    integer where a symbol is expected or the reverse, and for an integer
    outside :data:`INT_BOUND`.  ``values``: {name: int or str}; ``where(name)``
    says where the value was given (default ``-c NAME``)."""
    if not values:       # nothing to check; a user's file must still parse
        defined_constants(extra)
        return
    known = known_constants(extra)
    for name, value in values.items():
        c = known.get(name)
        if c is None:
            import difflib  # deferred: start-up time (only a misspelt constant needs it)
            close = difflib.get_close_matches(name, known, n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            raise InputError(f"{where(name)}: unknown constant{hint}; the encodings define "
                             f"{', '.join(sorted(known))}")
        if isinstance(value, bool):
            raise InputError(f"{where(name)}: expected an integer, got {value!r}")
        if isinstance(value, int):
            if not c.numeric:
                raise InputError(f"{where(name)}: expects a symbol such as {c.default} "
                                 f"(see {c.file.name}), got the integer {value}")
            check_int(value, where(name))
        elif c.numeric:
            raise InputError(f"{where(name)}: expects an integer such as {c.default} "
                             f"(see {c.file.name}), got {value!r}")


def encoding_paths(names: Iterable[str], extra: Iterable[Path] = ()) -> list[Path]:
    """Paths of encodings of ``logic/`` given by file name, then ``extra``
    files (a scene's own ``logic = [...]``)."""
    return [logic_file(n) for n in names] + [Path(p) for p in extra]


def solve(programs: Sequence[Path | str],
          facts: str | Iterable[clingo.Symbol] = "",
          consts: Mapping[str, int | str] | None = None,
          extra_text: str = "", sort: bool = True,
          symbols: Iterable[clingo.Symbol] = ()) -> list[clingo.Symbol]:
    """Ground and solve ``programs`` with ``facts``; return the shown atoms.

    Parameters
    ----------
    programs : sequence of path
        ``.lp`` files to load (``logic_file(...)`` or a user's file).
    facts : str or iterable of clingo.Symbol
        Facts as ASP text, or as symbols added through the backend.
    consts : mapping, optional
        ``#const`` overrides, as ``-c name=value`` on the command line.
    extra_text : str
        More ASP text (rules or facts) to add.
    sort : bool
        Sort the shown atoms (default).  ``False`` returns them in the
        model's order, which saves a Python comparison per pair for a
        large model.
    symbols : iterable of clingo.Symbol
        More facts, added through the backend (with text ``facts`` too):
        no parsing, and the grounder sees them as facts like the text's.

    Returns
    -------
    list of clingo.Symbol
        The shown atoms of the first model, sorted (unless ``sort`` is False).

    Raises
    ------
    InputError
        When a program does not parse or ground (named with clingo's
        message) or has no model.
    """
    messages: list[str] = []

    def logger(code, message):
        messages.append(" ".join(message.split()))  # one line per message

    args = ["--warn=none"]
    for name, value in (consts or {}).items():
        args.append(f"-c{name}={value}")
    ctl = clingo.Control(args, logger=logger, message_limit=20)
    try:
        for path in programs:
            path = Path(path)
            if not path.is_file():
                raise InputError(f"{path}: no such ASP file")
            ctl.load(str(path))
        if isinstance(facts, str):
            if facts:
                ctl.add("base", [], facts)
        else:
            symbols = [*facts, *symbols]
        if symbols:
            with ctl.backend() as backend:
                add_atom, add_rule = backend.add_atom, backend.add_rule
                for sym in symbols:
                    add_rule([add_atom(sym)])
        if extra_text:
            ctl.add("base", [], extra_text)
        ctl.ground([("base", [])])
    except RuntimeError as exc:
        detail = "; ".join(messages) or str(exc)
        raise InputError(f"ASP program rejected by clingo: {detail}") from None

    shown: list[clingo.Symbol] = []

    def on_model(model: clingo.Model) -> None:
        shown.extend(model.symbols(shown=True))

    result = ctl.solve(on_model=on_model)
    if not result.satisfiable:
        raise InputError("ASP program has no answer set (inconsistent facts)")
    return sorted(shown) if sort else shown


def atoms(symbols: Iterable[clingo.Symbol], name: str, arity: int | None = None):
    """Filter ``symbols`` to the atoms named ``name`` (with ``arity``)."""
    return [s for s in symbols
            if s.type == clingo.SymbolType.Function and s.name == name
            and (arity is None or len(s.arguments) == arity)]
