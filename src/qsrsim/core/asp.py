"""Running clingo on the encodings of ``logic/`` plus facts from Python.

Everything that calls clingo goes through :func:`solve`: one control
object, one grounding of the whole batch, symbols copied out inside
``on_model`` (a model is invalid once the callback returns).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import clingo

from qsrsim.core.errors import InputError
from qsrsim.core.paths import logic_file


def encoding_paths(names: Iterable[str], extra: Iterable[Path] = ()) -> list[Path]:
    """Paths of encodings of ``logic/`` given by file name, then ``extra``
    files (a scene's own ``logic = [...]``)."""
    return [logic_file(n) for n in names] + [Path(p) for p in extra]


def solve(programs: Sequence[Path | str],
          facts: str | Iterable[clingo.Symbol] = "",
          consts: Mapping[str, int | str] | None = None,
          extra_text: str = "", sort: bool = True) -> list[clingo.Symbol]:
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
            with ctl.backend() as backend:
                for sym in facts:
                    atom = backend.add_atom(sym)
                    backend.add_rule([atom])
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
