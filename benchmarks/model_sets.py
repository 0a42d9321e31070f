"""The full sweep over pybullet_data, written to docs/model-sets.md.

    python benchmarks/model_sets.py [--out docs/model-sets.md]

Every model of benchmarks/model_sweep.py's list (139 with pybullet 3.2.7,
about 6 minutes on 2 cores) is described by ``qsrsim describe`` in a child
of its own; the table gives each model's exit, settle time, S_goal, where
its mass properties came from, peak memory and wall time.  The sweep's
rules: every outcome meets :func:`model_sweep.check`, and at most 10 % of
the models exit 2.  Exit 0 when both hold, 1 otherwise (the table is
written either way).  tests/sim/test_model_sets.py runs a subset in CI.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from importlib.metadata import version
from pathlib import Path

import model_sweep as ms

from qsrsim.core.util import write_text_atomic

ROOT = Path(__file__).resolve().parent.parent
#: where mass, centre of mass and inertia came from, as the table says it
_FROM = {"scene": "scene", "urdf": "URDF", "solid": "solid", "primitive": "primitive"}


def pybullet_version() -> str:
    """The installed pybullet's version (its pybullet_data is the model set)."""
    return version("pybullet")


def _row(o: ms.Outcome) -> str:
    """The table row of one outcome."""
    j = o.json
    if o.code == 0 and j:
        goal = j.get("S_goal", {})
        settle = f"{j.get('simulated_s', 0):.2f}" + ("" if j.get("settled") else " (not)")
        src = " / ".join(_FROM.get(j.get(k) or "", "?") for k in
                         ("mass_source", "center_of_mass_source", "inertia_source"))
        row = f"{settle} | {goal.get('p1', '')}, {goal.get('p3', '')} | {src}"
    else:
        row = f"- | refused: {o.reason or o.stderr.strip()[:80]} | -"
    return f"| {o.model} | {o.code} | {row} | {o.peak / 2 ** 20:.0f} | {o.seconds:.1f} |"


def write_table(outcomes, path: Path, version: str) -> None:
    """docs/model-sets.md: a summary of the sweep, then one row per model."""
    ok = [o for o in outcomes if o.code == 0]
    failed = [o for o in outcomes if o.code != 0]
    peak = max(outcomes, key=lambda o: o.peak)
    slow = max(outcomes, key=lambda o: o.seconds)
    lines = [
        "# Model sets: a sweep over pybullet_data",
        "",
        "Written by `python benchmarks/model_sets.py` (about 6 minutes); do not edit by hand.",
        "",
        f"pybullet {version} (its pybullet_data); {len(outcomes)} models: "
        f"{len(ok)} described (exit 0), {len(failed)} refused (exit 2). Each model is "
        f"object1 over a {ms.TABLE_SIZE} m x {ms.TABLE_SIZE} m box table, its lowest "
        f"point {ms.DROP * 100:g} cm above the middle of the top, in its own frame; "
        f"models without an `<inertial>` mass weigh {ms.MASS} kg. `qsrsim describe` ran "
        f"in a child of its own under a {ms.GUARD_AS / 1e9:g} GB address-space guard, "
        "its peak memory measured with `os.wait4` (the child and its CoACD child).",
        "",
        f"Largest peak memory: {peak.peak / 2 ** 20:.0f} MB ({peak.model}); longest "
        f"command: {slow.seconds:.1f} s ({slow.model}).",
        "",
        "Mass properties: where mass / centre of mass / inertia came from (URDF: its "
        "`<inertial>`; solid: uniform density over the collision geometry, also where "
        "a URDF's placeholder inertia was replaced; scene: the sweep's mass).",
        "",
        "| model | exit | settle time (s) | S_goal P1, P3 | mass / centre / inertia | "
        "peak (MB) | wall (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    lines += [_row(o) for o in outcomes]
    write_text_atomic(path, "\n".join(lines) + "\n")


def main(argv=None) -> int:
    """Run the full sweep, write the table; 0 when the sweep's rules hold."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "model-sets.md",
                    help="the table to write (default: docs/model-sets.md)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="model-sets-") as folder:
        outcomes, bad = ms.sweep(ms.models(), Path(folder))
    write_table(outcomes, args.out, pybullet_version())
    failed = [o for o in outcomes if o.code == 2]
    print(f"{len(outcomes)} models, {len(failed)} refused; table in {args.out}")
    for line in bad:
        print(f"rule broken: {line}", file=sys.stderr)
    if len(failed) > 0.1 * len(outcomes):
        print(f"more than 10 % refused: {[(o.model, o.reason) for o in failed]}",
              file=sys.stderr)
    return 0 if not bad and len(failed) <= 0.1 * len(outcomes) else 1


if __name__ == "__main__":
    sys.exit(main())
