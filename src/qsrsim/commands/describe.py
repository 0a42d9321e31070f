"""``qsrsim describe SCENE``: step 1, S_init and S_goal of the example."""

from __future__ import annotations

import json
from pathlib import Path

from qsrsim.commands import add_example_arguments, load_scene_arg
from qsrsim.core.errors import InputError
from qsrsim.core.params import ASPECT_NAMES, ASPECTS
from qsrsim.core.util import output_lock, refuse_overwriting_inputs, write_text_atomic

HELP = "run the example simulation and print S_init and S_goal (step 1)"


_SOURCES = {"primitive": "the primitive's centre", "solid": "from the solid, uniform density",
            "urdf": "the URDF's <inertial>", "scene": "the scene's center_of_mass / inertia"}
#: where object1's mass, centre of mass and inertia came from, in words
_FROM = {"scene": "the scene file", "urdf": "the URDF's <inertial>",
         "solid": "the solid (uniform density)", "primitive": "pybullet's, of the primitive"}


def mass_properties_line(scene) -> str:
    """``mass ... from ...; centre of mass ... from ...; inertia ... from ...``."""
    o1 = scene.object1
    inertial = o1.inertial
    com = ", ".join(f"{round(v, 5) + 0.0:g}" for v in inertial.center)
    if inertial.inertia is None:
        moments = ""
    else:
        import numpy as np  # deferred: start-up time
        moments = " [" + ", ".join(f"{v:.3g}" for v in np.linalg.eigvalsh(
            np.asarray(inertial.inertia))) + "] kg m^2"
    center_from = "the primitive's centre" if inertial.source == "primitive" \
        else _FROM[inertial.source]
    return (f"{o1.name}: mass {o1.mass:g} kg from {_FROM[inertial.mass_source]}; centre of "
            f"mass [{com}] m from {center_from}; inertia{moments} from "
            f"{_FROM[inertial.inertia_source or inertial.source]}")


def add_arguments(p):
    p.add_argument("scene", help="scene file (scenes/*.toml)")
    add_example_arguments(p)
    p.add_argument("--facts", metavar="FILE",
                   help="write the measurement facts; `python -m clingo logic/*.lp FILE` "
                        "then prints the same holds/3 atoms")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


def run(args) -> int:
    from qsrsim.describe.example import describe  # deferred: start-up time

    scene = load_scene_arg(args)
    if args.facts and Path(args.facts).is_dir():
        raise InputError(f"--facts {args.facts}: is a directory")
    refuse_overwriting_inputs([("--facts", args.facts)], scene.input_files)
    d = describe(scene)
    if args.facts:
        with output_lock(args.facts, "--facts"):
            write_text_atomic(Path(args.facts), d.facts, what="--facts")
    if args.json:
        inertial = scene.object1.inertial
        print(json.dumps({"scene": scene.name, "S_init": d.s_init, "S_goal": d.s_goal,
                          "center_of_mass": list(inertial.center) if inertial else None,
                          "center_of_mass_source": inertial.source if inertial else None,
                          "mass_source": inertial.mass_source if inertial else None,
                          "inertia_source": inertial.inertia_source if inertial else None,
                          "settled": d.rollout.settled,
                          "simulated_s": d.rollout.steps * scene.physics.time_step},
                         indent=2))
        return 0
    print(f"scene {scene.name}: {scene.object1.name} released over {scene.object2.name} "
          f"({scene.object2.kind}); example settled={d.rollout.settled} after "
          f"{d.rollout.steps * scene.physics.time_step:.3f} s")
    inertial = scene.object1.inertial
    if inertial is not None and inertial.source != "primitive":   # a primitive: its centre
        com = ", ".join(f"{round(v, 5) + 0.0:g}" for v in inertial.center)
        print(f"{scene.object1.name}: the release parameters place its frame origin; its "
              f"centre of mass is at [{com}] m in that frame ({_SOURCES[inertial.source]})")
    if inertial is not None:
        print(mass_properties_line(scene))
    width = max(len(v) for v in (*d.s_init.values(), *d.s_goal.values(), "S_init"))
    print(f"{'aspect':<22} {'S_init':<{width}}  S_goal")
    for a in ASPECTS:
        print(f"{a + ' ' + ASPECT_NAMES[a]:<22} {d.s_init.get(a, '?'):<{width}}  "
              f"{d.s_goal.get(a, '?')}")
    return 0
