"""``qsrsim robustness RESULTS SCENE``: the success rate of a release under
the scene's ``[uncertainty]``, and (``--pick``) the robust sVal.

The state (default sVal; ``robust_sval`` once picked; or ``x=..,y=..`` in SI
units, omitted parameters 0) is released ``k`` times, each trial with the
execution noise of ``[uncertainty.noise]`` and physical factors drawn from
``[uncertainty]``.  Prints the successes, the rate and its Wilson 95 %
interval; ``--json`` prints ``{"state", "trials", "successes", "rate",
"lower", "upper", "unusable"}``.  ``--pick`` tries the candidate states,
writes the robust sVal into RESULTS (facts ``robust_sval/5``,
``success_permille/6``) and prints both rates.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from qsrsim.core.errors import InputError
from qsrsim.core.params import PARAMETERS

HELP = "success rate of a release under the scene's uncertainty; --pick: the robust sVal"


def add_arguments(p) -> None:
    p.add_argument("results", metavar="RESULTS", type=Path,
                   help="RESULTS.lp or RESULTS.json written by `qsrsim fit` / `qsrsim run`")
    p.add_argument("scene", metavar="SCENE", help="the scene file, with an [uncertainty] table")
    p.add_argument("--state", default="sval", metavar="sval|robust_sval|P=V,...",
                   help="the release to try: sval (default), robust_sval, or a state in SI "
                        "units such as x=0.1,z=0.8 (omitted parameters are 0)")
    p.add_argument("-k", "--trials", type=int, default=200, metavar="K",
                   help="noisy releases per state (default 200)")
    p.add_argument("--seed", type=int, default=0, help="seed of the noise and factors (default 0)")
    p.add_argument("--jobs", "-j", type=int, default=os.cpu_count() or 1,
                   help="worker processes (default: all cores)")
    p.add_argument("--pick", action="store_true",
                   help="choose the robust sVal among candidate states and add it to RESULTS")
    p.add_argument("--json", action="store_true", help="print the answer as JSON")


def _state(text: str, result, results_path):
    import numpy as np  # deferred: start-up time

    from qsrsim.allow.robust import read_robust  # deferred: start-up time
    from qsrsim.core.state import parse_state  # deferred: start-up time
    if text == "sval":
        return np.array(result.int_sval(), dtype=float) / result.unit_scale
    if text == "robust_sval":
        robust = read_robust(results_path)
        if robust is None:
            raise InputError(f"{results_path}: no robust sVal yet (run `qsrsim robustness "
                             f"{results_path} SCENE --pick` first)")
        return np.array(robust["robust_sval"], dtype=float)
    return parse_state(text)


def _line(name: str, d: dict) -> str:
    state = ", ".join(f"{p}={d['state'][p]:.4g}" for p in PARAMETERS)
    extra = f", {d['unusable']} unusable" if d.get("unusable") else ""
    return (f"{name}: {d['successes']}/{d['trials']} desired, rate {d['rate']:.3f}, "
            f"Wilson 95 % [{d['lower']:.3f}, {d['upper']:.3f}]{extra}\n  state {state}")


def run(args) -> int:
    from qsrsim.describe.example import describe  # deferred: start-up time
    from qsrsim.learn.result_files import read_results  # deferred: start-up time
    from qsrsim.pipeline import robustness  # deferred: start-up time
    from qsrsim.world.scene import load_scene  # deferred: start-up time

    if args.trials <= 0:
        raise InputError(f"-k {args.trials}: the number of trials must be positive")
    if args.seed < 0:
        raise InputError(f"--seed {args.seed}: must be >= 0")
    if args.jobs <= 0:
        raise InputError(f"--jobs {args.jobs}: must be positive")
    result = read_results(args.results)
    scene = load_scene(args.scene)
    robustness.require_uncertainty(scene)
    robustness.check_match(scene, result)
    if args.pick:
        from qsrsim.allow.robust import add_robust, robust_json  # deferred: start-up time
        d = describe(scene)
        pick = robustness.pick_robust(scene, d, result, args.trials, args.seed, args.jobs)
        doc = robust_json(pick)
        add_robust(args.results, doc)
        if args.json:
            print(json.dumps(doc, indent=1))
        else:
            tried = [c for c in pick.candidates if c.success is not None]
            print(f"{len(tried)} of {len(pick.candidates)} candidates tried (allowed, inside "
                  f"the limits, matching S_init), {args.trials} trials each; picked "
                  f"{pick.pick.name} (margin {pick.pick.margin:.3f})")
            print(f"fresh {args.trials} trials each (seed {args.seed + 1}):")
            print(_line("sVal", doc["success"]["sval"]))
            print(_line("robust sVal", doc["success"]["robust_sval"]))
            print(f"wrote robust_sval/5 and success_permille/6 to {args.results}")
        return 0
    state = _state(args.state, result, args.results)
    d = describe(scene)
    rate = robustness.success_rates(scene, d, state[None, :], args.trials, args.seed,
                                    args.jobs)[0]
    doc = rate.as_json()
    print(json.dumps(doc, indent=1) if args.json else _line(args.state if args.state in
                                                            ("sval", "robust_sval")
                                                            else "state", doc))
    return 0
