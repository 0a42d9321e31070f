"""``qsrsim allowed RESULTS --state x=..,y=..``: step 4, query Allowed/3.

The state is given in SI units (m, rad, m/s, rad/s); omitted parameters are
0.  Each value is rounded to the integer units of the ASP facts (x 1000,
half to even; at most +-1000 SI units, so every ASP term stays inside
clingo's 32-bit integers) and the candidate ``release_state/5`` is solved
with ``logic/allowed.lp`` and the results' facts in one clingo call.

Mode ``safe`` (default): allowed only inside the step-2 limits and in a box
whose measured success reached the target precision (``safe_box``).  Mode
``paper`` (``--mode paper`` or ``-c allowed_mode=paper``): the paper's
Conditions 1-3.  Prints ALLOWED or REFUSED, what allowed it
(``allowed_by``), and for a refusal why: the parameters outside the limits
and the unsafe box (mode safe) or the bins of negative strength (mode
paper).  ``--repair`` adds ``logic/repair.lp`` and prints the nearest
allowed state ("move x from 0.490 to 0.412").

Exit status 0 for both answers; with ``--check`` a refusal exits with
status 3 (so shell scripts can branch on it); bad input exits 2.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from qsrsim.allow import DEFAULT_MARGIN, MAX_MARGIN, MODES
from qsrsim.core.errors import InputError

HELP = "step 4: is a release state allowed (the safe default, or the paper's Conditions 1-3)?"

EXIT_REFUSED = 3

RULES = {"safe_box": "inside the limits and in a box certified (or calibrated) at the "
                     "target precision",
         "cond1": "Condition 1: state equals sVal within tolerance",
         "cond2": "Condition 2: every parameter inside SValLim",
         "cond3": "Condition 3: N-Bins predicts desired (cumulative strength > 0)"}


def _margin(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not 0 <= v <= MAX_MARGIN:
        raise argparse.ArgumentTypeError(f"must be between 0 and {MAX_MARGIN}: {text!r}")
    return v


def add_arguments(parser) -> None:
    parser.add_argument("results", metavar="RESULTS", type=Path,
                        help="RESULTS.lp or RESULTS.json written by `qsrsim fit` "
                             "(the JSON twin is read)")
    parser.add_argument("--state", required=True, metavar="P=V,...",
                        help="release state in SI units, e.g. x=0.1,z=0.8,yaw=0.3; "
                             "omitted parameters are 0; values are rounded to "
                             "mm, mrad, mm/s, mrad/s and must stay within +-1000")
    parser.add_argument("--mode", choices=MODES, default=None,
                        help="safe (default: the calibrated box model) or paper "
                             "(Conditions 1-3); same as -c allowed_mode=MODE")
    parser.add_argument("--repair", action="store_true",
                        help="for a refused state, print the nearest allowed state "
                             "(clingo optimisation over range-scaled changes, logic/repair.lp)")
    parser.add_argument("--margin", type=_margin, default=None, metavar="SHARE",
                        help=f"with --repair: keep this share of the target region's width "
                             f"from its sides (a safe box; SValLim in mode paper); default "
                             f"{DEFAULT_MARGIN}")
    parser.add_argument("--check", action="store_true",
                        help=f"exit with status {EXIT_REFUSED} (not 0) when the state is "
                             "refused; bad input always exits 2")
    parser.add_argument("--json", action="store_true", help="print the answer as JSON")
    parser.add_argument("-c", "--const", action="append", default=[], metavar="NAME=VALUE",
                        help="override a #const of allowed.lp / repair.lp, an integer or a "
                             "symbol, e.g. -c sval_tol_mm=5 or -c allowed_mode=paper")


def format_answer(ans: dict) -> str:
    head = f"{ans['action']}({ans['object1']}, {ans['object2']})"
    lines = []
    if ans["allowed"]:
        lines.append(f"ALLOWED {head} (mode {ans['mode']}): allowed_by "
                     f"{', '.join(ans['allowed_by'])}")
    else:
        lines.append(f"REFUSED {head} (mode {ans['mode']})")
    for rule in ans["allowed_by"]:
        lines.append(f"  {rule}: {RULES.get(rule, rule)}")
    cert = (ans.get("certification") or [None])[0]
    for a in ans.get("admitted_by") or []:
        lines.append(f"  certified: box {a['box']} took {a['draws']} certification releases "
                     f"drawn inside the candidate region, {a['failures']} failed; the "
                     + (f"{cert['prefix']} certified boxes together: {cert['draws']} "
                        f"releases, {cert['draws'] - cert['desired']} failed, exact lower "
                        f"bound {cert['lower']:.3f} (certification {cert['attempts']})"
                        if cert else "region passed"))
    if ans["mode"] == "paper" and ans["preferred_condition"]:
        lines.append(f"  preferred (strictest) condition: {ans['preferred_condition']}")
    lines.append(f"  paper conditions that hold: {', '.join(ans['conditions']) or 'none'}")
    if ans["cumulative_strength"] is not None:
        lines.append(f"  cumulative strength {ans['cumulative_strength']:.6g} "
                     f"(ASP sum {ans['cumulative_strength_scaled']}, "
                     f"strength scale {ans['strength_scale']})")
    if ans.get("touchdown"):
        td = ans["touchdown"]
        lines.append("  comes down through object2's surface height at "
                     + ", ".join(f"{f} = {td[f]:g} m" for f in ("td_x", "td_y") if f in td)
                     + (f", {td['td_margin']:g} m inside its outline"
                        if "td_margin" in td else "")
                     + (f", {td['td_clear']:g} m outside the nearest clutter footprint"
                        if "td_clear" in td else ""))
    why = ans["why_not"]
    if not ans["allowed"]:
        lines.append("  why not:")
        if why.get("no_safe_model") and cert is not None:
            lines.append("    these results have no safe box (the certification of the "
                         "candidate region passed no prefix): mode safe allows nothing")
        elif why.get("no_safe_model"):
            lines.append("    these results have no safe box (no box reached the target "
                         "precision on the calibration data): mode safe allows nothing")
        for p, (lo, hi) in why.get("outside_limits", {}).items():
            lines.append(f"    {p} = {ans['state'][p]:g} {_si_unit(p)} is outside the step-2 "
                         f"limits [{lo:g}, {hi:g}]")
        box = why.get("unsafe_box")
        if box:
            bounds = ", ".join(f"{p} in [{lo:g}, {hi:g}]" for p, (lo, hi) in box["bounds"].items())
            where = bounds or "the whole limits"
            if cert is not None:
                lines.append(f"    the state lies in box {box['box']} ({where}), outside the "
                             f"certified region: {box['desired']} of {box['instances']} "
                             f"exploration releases scored there landed desired (lower "
                             f"bound {box['score']:.3f})")
            else:
                lines.append(f"    the state lies in box {box['box']} ({where}): "
                             f"{box['desired']} of {box['instances']} training releases "
                             f"there landed desired (lower bound {box['score']:.3f})"
                             + ("" if why.get("no_safe_model") else ", below the threshold"))
        for b in why.get("bad_bins", []):
            lines.append(f"    {b['parameter']} = {ans['state'][b['parameter']]:g} falls in bin "
                         f"{b['bin']}, contribution {b['contribution']:.4g}")
    if ans["outside_svallim"] and ans["mode"] == "paper":
        lines.append("  outside SValLim:")
        for p, d in ans["outside_svallim"].items():
            lo, hi = d["svallim"]
            lines.append(f"    {p} = {d['value']:g} {_si_unit(p)} not in [{lo:g}, {hi:g}]")
    if "repair" in ans and not ans["allowed"]:
        if ans["no_repair"]:
            lines.append("  no repair: no allowed region can take this state in this mode")
        else:
            lines.append(f"  nearest allowed state (region {', '.join(ans['repair_region'])}):")
            for m in ans["repair"]:
                lines.append(f"    move {m['parameter']} from {m['from']:.3f} to {m['to']:.3f}")
    return "\n".join(lines)


def _si_unit(name: str) -> str:
    from qsrsim.learn.asp_numbers import si_unit  # deferred: start-up time
    return si_unit(name)


def run(args) -> int:
    # imported here: every verb module is imported to build the parser, and
    # clingo and numpy would add about a second to `qsrsim --help`
    from qsrsim.allow.query import parse_consts, parse_state, query  # deferred: start-up time
    from qsrsim.learn.result_files import read_results  # deferred: start-up time

    result = read_results(args.results)
    state = parse_state(args.state, result.parameters, result.unit_scale)
    consts = parse_consts(args.const)
    if args.mode is not None:
        if consts.get("allowed_mode", args.mode) != args.mode:
            raise InputError(f"--mode {args.mode} contradicts -c allowed_mode="
                             f"{consts['allowed_mode']}")
        consts["allowed_mode"] = args.mode
    if args.margin is not None and not args.repair:
        raise InputError("--margin needs --repair")
    ans = query(result, state, consts, repair=args.repair, margin=args.margin)
    if args.json:
        print(json.dumps(ans, indent=1))
    else:
        print(format_answer(ans))
    if args.check and not ans["allowed"]:
        return EXIT_REFUSED
    return 0
