"""``qsrsim limits SCENE``: the step-2 limits of the twelve parameters."""

from __future__ import annotations

import json

from qsrsim.commands import add_example_arguments, load_scene_arg
from qsrsim.core.params import PARAMETERS, UNITS_SI

HELP = "print the limits of the release parameters derived from S_init (step 2)"


def add_arguments(p):
    p.add_argument("scene", help="scene file (scenes/*.toml)")
    add_example_arguments(p)
    p.add_argument("--json", action="store_true", help="print JSON (SI units)")
    p.add_argument("--asp", action="store_true",
                   help="print limit/3 facts in integer units (mm, mrad, mm/s, mrad/s)")


def run(args) -> int:
    from qsrsim.describe.example import conjunction, describe  # deferred: start-up time
    from qsrsim.sample.limits import compute_limits  # deferred: start-up time

    scene = load_scene_arg(args)
    d = describe(scene)
    lim = compute_limits(d)
    if args.json:
        print(json.dumps({"scene": scene.name, "S_init": d.s_init, "limits": lim.as_dict()},
                         indent=2))
        return 0
    if args.asp:
        print(lim.asp_facts(), end="")
        return 0
    print(f"S_init = {conjunction(d.s_init)}")
    print(f"{'param':<6} {'lo':>10} {'hi':>10}  unit   from")
    for p, (a, b), u in zip(PARAMETERS, lim.si, UNITS_SI):
        print(f"{p:<6} {a:>10.4f} {b:>10.4f}  {u:<6} {', '.join(lim.why[p])}")
    return 0
