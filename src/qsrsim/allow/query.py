"""Step 4 in Python: ask ``logic/allowed.lp`` about release states.

One clingo call answers one state (:func:`query`) or a whole batch
(:func:`conditions_batch`, the ``candidate_state/6`` form), always against
the results' own facts.
"""

from __future__ import annotations

from qsrsim.core.asp import atoms, solve
from qsrsim.core.errors import InputError
from qsrsim.core.paths import logic_file
from qsrsim.core.state import parse_items, to_integer_units
from qsrsim.learn.results import asp_term


def parse_state(text: str, names, unit_scale: int) -> dict[str, int]:
    """``"x=0.1,y=-0.2"`` -> integer units per name; raises InputError."""
    return to_integer_units(parse_items(text, names, allow_empty=True), unit_scale)


def parse_consts(items) -> dict[str, int]:
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            if not sep or not name.strip():
                raise ValueError
            out[name.strip()] = int(value)
        except ValueError:
            raise InputError(f"-c: expected NAME=INTEGER, got {item!r}") from None
    return out


def query(result, state: dict[str, int], consts=None) -> dict:
    """Solve Allowed/3 for an integer-unit state; return the answer as a dict."""
    key = ",".join(asp_term(t) for t in (result.action, result.object1, result.object2))
    candidate = "".join(f"release_state({key},{asp_term(p)},{v}).\n"
                        for p, v in state.items())
    shown = solve([logic_file("allowed.lp")], facts=result.to_asp() + candidate,
                  consts=consts)
    conditions = sorted(s.arguments[3].number for s in atoms(shown, "allowed_by", 4))
    preferred = [s.arguments[3].number for s in atoms(shown, "preferred_condition", 4)]
    total = [s.arguments[3].number for s in atoms(shown, "cumulative_strength", 4)]
    outside = {str(s.arguments[3]).strip('"') for s in atoms(shown, "outside_svallim", 4)}
    scale, u = result.strength_scale, float(result.unit_scale)
    sum_nb = sum(result.n_bins)
    lims = dict(zip(result.parameters, result.int_svallim()))
    values = {p: state.get(p, 0) for p in result.parameters}
    return {
        "action": result.action, "object1": result.object1, "object2": result.object2,
        "allowed": bool(atoms(shown, "allowed", 3)),
        "conditions": conditions,
        "preferred_condition": preferred[0] if preferred else None,
        "cumulative_strength_scaled": total[0] if total else None,
        "cumulative_strength": (total[0] / (scale * sum_nb)) if total else None,
        "strength_scale": scale,
        "state": {p: values[p] / u for p in result.parameters},
        "outside_svallim": {p: {"value": values[p] / u,
                                "svallim": [lims[p][0] / u, lims[p][1] / u]}
                            for p in result.parameters if p in outside},
    }


def conditions_batch(result, states: list[dict[str, int]], consts=None) -> list[list[int]]:
    """The conditions that hold for each integer-unit state, in one grounding.

    Uses the batch form ``candidate_state/6`` of ``allowed.lp`` (candidate
    ``K`` = the state's index); returns, per state, the sorted conditions
    (empty when refused).
    """
    key = ",".join(asp_term(t) for t in (result.action, result.object1, result.object2))
    candidates = "".join(f"candidate_state({k},{key},{asp_term(p)},{v}).\n"
                         for k, state in enumerate(states) for p, v in state.items())
    shown = solve([logic_file("allowed.lp")], facts=result.to_asp() + candidates,
                  consts=consts)
    out: list[list[int]] = [[] for _ in states]
    for s in atoms(shown, "candidate_allowed_by", 5):
        out[s.arguments[0].number].append(s.arguments[4].number)
    return [sorted(c) for c in out]
