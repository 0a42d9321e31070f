"""Step 4 in Python: ask ``logic/allowed.lp`` about release states.

One clingo call answers one state (:func:`query`, optionally with the
nearest allowed state from ``logic/repair.lp``) or a whole batch
(:func:`allowed_batch`, the ``candidate_state/6`` form), always against the
results' own facts.  Two modes: ``safe`` (the default, the box model of
``logic/safe_boxes.lp``) and ``paper`` (the paper's Conditions 1-3).
"""

from __future__ import annotations

import re
from functools import lru_cache

import clingo

from qsrsim.allow import DEFAULT_MARGIN, MAX_MARGIN, MODES  # noqa: F401  (re-exported)
from qsrsim.core.asp import atoms, defined_constants
from qsrsim.core.errors import InputError
from qsrsim.core.paths import logic_file
from qsrsim.core.state import parse_items, to_integer_units
from qsrsim.learn.asp_numbers import ASP_VALUE_BOUND, asp_term

ALLOWED_FILES = ("allowed.lp", "params.lp", "safe_boxes.lp", "touchdown.lp")
REPAIR_FILE = "repair.lp"


def check_asp_value(name: str, value: int, where: str = "--state") -> int:
    """``value`` (integer units) if ``|value| <= ASP_VALUE_BOUND``, else InputError."""
    if abs(value) > ASP_VALUE_BOUND:
        raise InputError(f"{where}: value of {name!r} is {value} integer units, beyond "
                         f"+-{ASP_VALUE_BOUND} (clingo computes with 32-bit integers; "
                         f"|SI value| must be at most {ASP_VALUE_BOUND // 1000})")
    return value


def parse_state(text: str, names, unit_scale: int) -> dict[str, int]:
    """``"x=0.1,y=-0.2"`` -> integer units per name; raises InputError.

    Every value must lie within ``+-ASP_VALUE_BOUND`` integer units.
    """
    values = parse_items(text, names, allow_empty=True)
    for name, v in values.items():
        if abs(v) * unit_scale > ASP_VALUE_BOUND:
            raise InputError(f"--state: value of {name!r} is {v}, beyond "
                             f"+-{ASP_VALUE_BOUND / unit_scale:g} (its integer units "
                             f"must stay within +-{ASP_VALUE_BOUND}: clingo computes "
                             "with 32-bit integers)")
    return to_integer_units(values, unit_scale)


@lru_cache(maxsize=1)
def known_consts() -> dict[str, str]:
    """``#const`` names of the files an allowed query loads, with their defaults
    (read with clingo's parser, :func:`qsrsim.core.asp.defined_constants`)."""
    found = defined_constants(logic_file(n) for n in ALLOWED_FILES + (REPAIR_FILE,))
    return {name: (c.default if not c.numeric else "0") for name, c in found.items()}


_SYMBOL = re.compile(r"^[a-z][A-Za-z0-9_']*$")


def parse_consts(items) -> dict[str, int | str]:
    """``-c NAME=VALUE`` items: VALUE an integer or a symbolic constant.

    Unknown names, values beyond the 32-bit-safe bound and unknown modes
    are an :class:`InputError`.
    """
    known = known_consts()
    out: dict[str, int | str] = {}
    for item in items:
        name, sep, value = (t.strip() for t in item.partition("="))
        if not sep or not name or not value:
            raise InputError(f"-c: expected NAME=VALUE (an integer or a symbol), got {item!r}")
        if name not in known:
            raise InputError(f"-c: unknown constant {name!r}; known: "
                             f"{', '.join(sorted(known))}")
        try:
            number = int(value)
        except ValueError:
            if not _SYMBOL.match(value):
                raise InputError(f"-c {name}: value must be an integer or a symbolic "
                                 f"constant, got {value!r}") from None
            if known[name].lstrip("-").isdigit():
                raise InputError(f"-c {name}: expects an integer, got {value!r}") from None
            if name == "allowed_mode" and value not in MODES:
                raise InputError(f"-c allowed_mode: unknown mode {value!r}; expected "
                                 f"{' or '.join(MODES)}") from None
            out[name] = value
            continue
        if not known[name].lstrip("-").isdigit():
            raise InputError(f"-c {name}: expects a symbol such as {known[name]}, "
                             f"got {value!r}")
        if abs(number) > ASP_VALUE_BOUND:
            raise InputError(f"-c {name}: {number} is beyond +-{ASP_VALUE_BOUND} "
                             "(clingo computes with 32-bit integers)")
        if name == "repair_margin_permille" and not 0 <= number <= 1000 * MAX_MARGIN:
            raise InputError(f"-c repair_margin_permille: {number} not in "
                             f"0..{int(1000 * MAX_MARGIN)}")
        if name.startswith(("sval_tol", "repair_scale")) and number < 0:
            raise InputError(f"-c {name}: must be >= 0, got {number}")
        out[name] = number
    return out


def _key(result) -> str:
    return ",".join(asp_term(t) for t in (result.action, result.object1, result.object2))


def _solve(programs, facts: str, consts, optimise: bool):
    """Ground and solve; the shown atoms of the last (with ``optimise``,
    the proven optimal) model."""
    args = ["--warn=none"] + [f"-c{k}={v}" for k, v in (consts or {}).items()]
    if optimise:
        args += ["--opt-mode=opt", "--models=0"]
    messages: list[str] = []
    ctl = clingo.Control(args, logger=lambda c, m: messages.append(" ".join(m.split())),
                         message_limit=20)
    try:
        for p in programs:
            ctl.load(str(p))
        ctl.add("base", [], facts)
        ctl.ground([("base", [])])
    except RuntimeError as exc:
        raise InputError(f"ASP program rejected by clingo: {'; '.join(messages) or exc}") \
            from None
    best: dict = {}

    def on_model(model):
        best["atoms"] = list(model.symbols(shown=True))

    res = ctl.solve(on_model=on_model)
    if not res.satisfiable:
        raise InputError("ASP program has no answer set (inconsistent facts)")
    if optimise and not res.exhausted:  # pragma: no cover - clingo was interrupted
        raise RuntimeError("clingo stopped before proving the repair optimal")
    return sorted(best.get("atoms", []))


def _mode(consts) -> str:
    return str((consts or {}).get("allowed_mode", "safe"))


def query(result, state: dict[str, int], consts=None, repair: bool = False,
          margin: float | None = None) -> dict:
    """Solve Allowed/3 for an integer-unit state; return the answer as a dict.

    ``consts`` may set ``allowed_mode`` to ``paper``; ``repair`` adds
    ``logic/repair.lp`` (with ``margin``, a share of the target region's
    width) and returns the nearest allowed state of a refused one.
    """
    consts = dict(consts or {})
    for p, v in state.items():
        check_asp_value(p, v)
    if margin is not None:
        if not 0 <= margin <= MAX_MARGIN:
            raise InputError(f"--margin {margin}: must be between 0 and {MAX_MARGIN}")
        consts["repair_margin_permille"] = int(round(margin * 1000))
    key = _key(result)
    candidate = "".join(f"release_state({key},{asp_term(p)},{v}).\n"
                        for p, v in state.items())
    programs = [logic_file("allowed.lp")] + ([logic_file(REPAIR_FILE)] if repair else [])
    shown = _solve(programs, result.to_asp() + candidate, consts, optimise=repair)
    u = float(result.unit_scale)
    scale, sum_nb = result.strength_scale, sum(result.n_bins)
    lims = dict(zip(result.parameters, result.int_svallim()))
    values = {p: state.get(p, 0) for p in result.parameters}
    total = [s.arguments[3].number for s in atoms(shown, "cumulative_strength", 4)]
    outside = {str(s.arguments[3]).strip('"') for s in atoms(shown, "outside_svallim", 4)}
    preferred = [s.arguments[3].name for s in atoms(shown, "preferred_condition", 4)]
    ans = {
        "action": result.action, "object1": result.object1, "object2": result.object2,
        "mode": _mode(consts),
        "allowed": bool(atoms(shown, "allowed", 3)),
        "allowed_by": sorted(s.arguments[3].name for s in atoms(shown, "allowed_by", 4)),
        "conditions": sorted(s.arguments[3].name for s in atoms(shown, "condition_holds", 4)),
        "preferred_condition": preferred[0] if preferred else None,
        "cumulative_strength_scaled": total[0] if total else None,
        "cumulative_strength": (total[0] / (scale * sum_nb)) if total else None,
        "strength_scale": scale,
        "state": {p: values[p] / u for p in result.parameters},
        "outside_svallim": {p: {"value": values[p] / u,
                                "svallim": [lims[p][0] / u, lims[p][1] / u]}
                            for p in result.parameters if p in outside},
        "why_not": _why_not(shown, result),
        "touchdown": {str(s.arguments[3]): s.arguments[4].number / u
                      for s in atoms(shown, "touchdown_point", 5)},
        "admitted_by": [{"box": s.arguments[3].number, "draws": s.arguments[4].number,
                         "failures": s.arguments[5].number}
                        for s in atoms(shown, "admitted_by", 6)],
        "certification": [{"prefix": a[3].number, "draws": a[4].number,
                           "desired": a[5].number, "lower": a[6].number / 1000,
                           "attempts": a[7].number}
                          for a in (s.arguments for s in atoms(shown, "certification", 8))],
    }
    if repair:
        moves = {str(s.arguments[3]).strip('"'): s.arguments[4].number
                 for s in atoms(shown, "repair", 5)}
        ans["repair"] = [{"parameter": p, "from": values[p] / u, "to": moves[p] / u}
                         for p in result.parameters if p in moves]
        ans["repair_region"] = [str(s.arguments[3]) for s in atoms(shown, "repair_choice", 4)]
        ans["repair_state"] = {p: moves.get(p, values[p]) / u for p in result.parameters}
        ans["no_repair"] = bool(atoms(shown, "no_repair", 3))
    return ans


def _why_not(shown, result) -> dict:
    """What refuses the given state (empty when allowed)."""
    u = float(result.unit_scale)
    scale, sum_nb = result.strength_scale, sum(result.n_bins)
    out: dict = {}
    lim = result.safe_model().limits if result.safe is not None else None
    names = list(result.parameters)
    outside = [str(s.arguments[3]).strip('"') for s in atoms(shown, "refused_outside_limits", 4)]
    if outside:
        out["outside_limits"] = {p: [lim[names.index(p)][0] / u, lim[names.index(p)][1] / u]
                                 for p in outside}
    box = atoms(shown, "refused_in_box", 7)
    if box:
        b = box[0].arguments
        out["unsafe_box"] = {"box": b[3].number, "score": b[4].number / 1000,
                             "desired": b[5].number, "instances": b[6].number,
                             "bounds": {str(s.arguments[3]).strip('"'):
                                        [s.arguments[4].number / u, s.arguments[5].number / u]
                                        for s in atoms(shown, "refused_box_bound", 6)}}
    bins = atoms(shown, "refusing_bin", 6)
    if bins:
        out["bad_bins"] = sorted(({"parameter": str(s.arguments[3]).strip('"'),
                                   "bin": s.arguments[4].number,
                                   "contribution": s.arguments[5].number / (scale * sum_nb)}
                                  for s in bins), key=lambda d: d["contribution"])
    if atoms(shown, "no_safe_model", 3):
        out["no_safe_model"] = True
    return out


def allowed_batch(result, states: list[dict[str, int]], consts=None) -> list[list[str]]:
    """What allows each integer-unit state, in one grounding.

    Uses the batch form ``candidate_state/6`` of ``allowed.lp`` (candidate
    ``K`` = the state's index); returns, per state, the sorted names of
    ``candidate_allowed_by`` (``safe_box``, or ``cond1``..``cond3`` in mode
    paper; empty when refused).
    """
    return [sorted(a) for a, _ in answers_batch(result, states, consts)]


def answers_batch(result, states: list[dict[str, int]], consts=None) -> list[tuple]:
    """Both answers of every integer-unit state, in one grounding of
    ``allowed.lp``: per state, ``(allowed_by, conditions)``, the unsorted
    names of ``candidate_allowed_by`` and ``candidate_condition``."""
    key = _key(result)
    for state in states:
        for p, v in state.items():
            check_asp_value(p, v, "candidate state")
    candidates = "".join(f"candidate_state({k},{key},{asp_term(p)},{v}).\n"
                         for k, state in enumerate(states) for p, v in state.items())
    shown = _solve([logic_file("allowed.lp")], result.to_asp() + candidates, consts,
                   optimise=False)
    by: list[list[str]] = [[] for _ in states]
    cond: list[list[str]] = [[] for _ in states]
    for s in atoms(shown, "candidate_allowed_by", 5):
        by[s.arguments[0].number].append(s.arguments[4].name)
    for s in atoms(shown, "candidate_condition", 5):
        cond[s.arguments[0].number].append(s.arguments[4].name)
    return list(zip(by, cond))


def conditions_batch(result, states: list[dict[str, int]], consts=None) -> list[list[int]]:
    """The paper's conditions (1, 2, 3) that hold for each state, in one grounding
    (whatever the mode)."""
    return [sorted(int(c[-1]) for c in conds)
            for _, conds in answers_batch(result, states, consts)]
