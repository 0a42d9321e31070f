"""``qsrsim allowed RESULTS --state x=..,y=..``: step 4, query Allowed/3.

The state is given in SI units (m, rad, m/s, rad/s); omitted parameters are
0.  Each value is rounded to the integer units of the ASP facts (x 1000,
half to even) and the candidate ``release_state/5`` is solved with
``logic/allowed.lp`` and the results' facts in one clingo call.

Prints ALLOWED or REFUSED, every condition that holds and the preferred
(strictest) one, the cumulative strength, and the parameters outside
SValLim.  Exit status 0 for both answers; with ``--check`` a refusal exits
with status 3 (so shell scripts can branch on it); bad input exits 2.
"""

from __future__ import annotations

import json
from pathlib import Path

from qsrsim.asp import atoms, solve
from qsrsim.errors import InputError
from qsrsim.paths import logic_file
from qsrsim.results import asp_term, read_results, si_unit

HELP = "step 4: is a release state allowed (Conditions 1-3 of Allowed/3)?"

EXIT_REFUSED = 3

CONDITIONS = {1: "state equals sVal within tolerance",
              2: "every parameter inside SValLim",
              3: "N-Bins predicts desired (cumulative strength > 0)"}


def add_arguments(parser) -> None:
    parser.add_argument("results", metavar="RESULTS", type=Path,
                        help="RESULTS.lp or RESULTS.json written by `qsrsim fit` "
                             "(the JSON twin is read)")
    parser.add_argument("--state", required=True, metavar="P=V,...",
                        help="release state in SI units, e.g. x=0.1,z=0.8,yaw=0.3; "
                             "omitted parameters are 0; values are rounded to "
                             "mm, mrad, mm/s, mrad/s")
    parser.add_argument("--check", action="store_true",
                        help=f"exit with status {EXIT_REFUSED} (not 0) when the state is "
                             "refused; bad input always exits 2")
    parser.add_argument("--json", action="store_true", help="print the answer as JSON")
    parser.add_argument("-c", "--const", action="append", default=[], metavar="NAME=INT",
                        help="override a #const of allowed.lp, e.g. -c sval_tol_mm=5")


def parse_state(text: str, names, unit_scale: int) -> dict[str, int]:
    """``"x=0.1,y=-0.2"`` -> integer units per name; raises InputError."""
    from qsrsim.state import parse_items, to_integer_units
    return to_integer_units(parse_items(text, names, allow_empty=True), unit_scale)


def _consts(items) -> dict[str, int]:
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


def format_answer(ans: dict) -> str:
    head = f"{ans['action']}({ans['object1']}, {ans['object2']})"
    lines = []
    if ans["allowed"]:
        lines.append(f"ALLOWED {head}: preferred Condition {ans['preferred_condition']}")
    else:
        lines.append(f"REFUSED {head}: no condition holds")
    for c, meaning in CONDITIONS.items():
        mark = "holds" if c in ans["conditions"] else "fails"
        lines.append(f"  Condition {c} ({meaning}): {mark}")
    if ans["cumulative_strength"] is not None:
        lines.append(f"  cumulative strength {ans['cumulative_strength']:.6g} "
                     f"(ASP sum {ans['cumulative_strength_scaled']}, "
                     f"strength scale {ans['strength_scale']})")
    if ans["outside_svallim"]:
        lines.append("  outside SValLim:")
        for p, d in ans["outside_svallim"].items():
            lo, hi = d["svallim"]
            lines.append(f"    {p} = {d['value']:g} {si_unit(p)} not in [{lo:g}, {hi:g}]")
    return "\n".join(lines)


def run(args) -> int:
    result = read_results(args.results)
    state = parse_state(args.state, result.parameters, result.unit_scale)
    ans = query(result, state, _consts(args.const))
    if args.json:
        print(json.dumps(ans, indent=1))
    else:
        print(format_answer(ans))
    if args.check and not ans["allowed"]:
        return EXIT_REFUSED
    return 0
