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
            lines.append(f"    {p} = {d['value']:g} {_si_unit(p)} not in [{lo:g}, {hi:g}]")
    return "\n".join(lines)


def _si_unit(name: str) -> str:
    from qsrsim.learn.results import si_unit
    return si_unit(name)


def run(args) -> int:
    # imported here: every verb module is imported to build the parser, and
    # clingo and numpy would add about a second to `qsrsim --help`
    from qsrsim.allow.query import parse_consts, parse_state, query
    from qsrsim.learn.results import read_results

    result = read_results(args.results)
    state = parse_state(args.state, result.parameters, result.unit_scale)
    ans = query(result, state, parse_consts(args.const))
    if args.json:
        print(json.dumps(ans, indent=1))
    else:
        print(format_answer(ans))
    if args.check and not ans["allowed"]:
        return EXIT_REFUSED
    return 0
