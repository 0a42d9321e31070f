"""A sweep over a real model set, pybullet_data (issue 22, item 8).

Every free-body model of pybullet_data (see tests/model_sweep.py for how
the list is built from the files) is dropped on a 1.2 m x 1.2 m box table
and described by ``qsrsim describe`` in a child of its own, under the
machine's guard (3 GB of address space), with its peak memory measured
by ``os.wait4``.  Each must finish within the decomposition cap plus 30 s
and 2 GB, exit 0, or exit 2 with one line for a listed reason; at most
10 % exit 2; no line of a third-party parser reaches the output.

The CI subset is every SUBSET_STEP-th model of the list (20 models, 58 s
measured); the full sweep (139 models, about 6 minutes) is marked slow,
runs when QSRSIM_FULL_SWEEP=1 is set (``QSRSIM_FULL_SWEEP=1 pytest -m slow
tests/test_model_sets.py``) and writes docs/model-sets.md.
"""

from __future__ import annotations

import os
from pathlib import Path

import model_sweep as ms
import pytest

from qsrsim.world.decompose import default_caps

ROOT = Path(__file__).resolve().parent.parent
#: the CI subset: models 0, SUBSET_STEP, 2 * SUBSET_STEP, ... (at most SUBSET_MAX)
SUBSET_STEP = 7
SUBSET_MAX = 20


@pytest.fixture(scope="module")
def all_models():
    found = ms.models()
    assert len(found) >= 60, [m.name for m in found]
    names = {m.name for m in found}
    # the list covers each kind of source the issue names
    assert "duck_vhacd.urdf" in names and "random_urdfs/019/019.urdf" in names
    assert any(n.startswith("objects/") for n in names)           # an object folder
    assert any(n.endswith(".obj (x0.015)") for n in names)         # an OBJ a URDF uses
    assert "teddy2_VHACD_CHs.obj (x1)" in names or any("teddy" in n for n in names)
    return found


def check(outcome: ms.Outcome, limit_s: float) -> str:
    """'' when the outcome meets the sweep's rules, else what is wrong."""
    problems = []
    if outcome.seconds > limit_s:
        problems.append(f"took {outcome.seconds:.1f} s > {limit_s:g} s")
    if outcome.peak > ms.PEAK_LIMIT:
        problems.append(f"peak {outcome.peak / 2 ** 20:.0f} MB > 2 GB")
    if outcome.code == 2:
        lines = outcome.stderr.strip().splitlines()
        errors = [x for x in lines if x.startswith("qsrsim describe: error:")]
        if len(errors) != 1 or not outcome.reason:
            problems.append(f"exit 2 for no listed reason: {outcome.stderr.strip()[:300]}")
    elif outcome.code != 0:
        problems.append(f"exit {outcome.code}: {outcome.stderr.strip()[-300:]}")
    # every line on the terminal is qsrsim's own
    foreign = [x for x in outcome.stderr.splitlines() if x and not x.startswith("qsrsim")]
    if foreign:
        problems.append(f"third-party output: {foreign[0][:200]}")
    return "; ".join(problems)


def sweep(selected, folder: Path):
    limit_s = default_caps().time_s + 30
    outcomes, bad = [], []
    for model in selected:
        o = ms.run_describe(ms.prepare(model, folder), limit_s)
        o.model = model.name
        outcomes.append(o)
        why = check(o, limit_s)
        if why:
            bad.append(f"{model.name}: {why}")
    return outcomes, bad


def test_ci_subset_of_pybullet_data(all_models, tmp_path):
    subset = all_models[::SUBSET_STEP][:SUBSET_MAX]
    outcomes, bad = sweep(subset, tmp_path)
    assert not bad, "\n".join(bad)
    # the share of refusals is the full sweep's to meet (20 models are too
    # few for 10 %: this subset holds three of its eleven refusals)
    assert sum(o.code == 0 for o in outcomes) >= len(outcomes) - 3


@pytest.mark.slow
@pytest.mark.skipif(not os.environ.get("QSRSIM_FULL_SWEEP"),
                    reason="the full sweep of pybullet_data takes about 6 minutes, which "
                           "CI's 30 cannot spare: QSRSIM_FULL_SWEEP=1 runs it")
def test_full_sweep_of_pybullet_data(all_models, tmp_path):
    outcomes, bad = sweep(all_models, tmp_path)
    write_table(outcomes, ROOT / "docs" / "model-sets.md", pybullet_version())
    assert not bad, "\n".join(bad)
    failed = [o for o in outcomes if o.code == 2]
    assert len(failed) <= 0.1 * len(outcomes), [(o.model, o.reason) for o in failed]


def pybullet_version() -> str:
    from importlib.metadata import version
    return version("pybullet")


_FROM = {"scene": "scene", "urdf": "URDF", "solid": "solid", "primitive": "primitive"}


def write_table(outcomes, path: Path, version: str) -> None:
    """docs/model-sets.md: one row per model."""
    ok = [o for o in outcomes if o.code == 0]
    failed = [o for o in outcomes if o.code != 0]
    peak = max(outcomes, key=lambda o: o.peak)
    slow = max(outcomes, key=lambda o: o.seconds)
    lines = [
        "# Model sets: a sweep over pybullet_data",
        "",
        "Written by `tests/test_model_sets.py::test_full_sweep_of_pybullet_data` "
        "(`QSRSIM_FULL_SWEEP=1 pytest -m slow tests/test_model_sets.py`); do not edit by hand.",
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
    for o in outcomes:
        j = o.json
        if o.code == 0 and j:
            goal = j.get("S_goal", {})
            settle = f"{j.get('simulated_s', 0):.2f}" + ("" if j.get("settled") else " (not)")
            src = " / ".join(_FROM.get(j.get(k) or "", "?") for k in
                             ("mass_source", "center_of_mass_source", "inertia_source"))
            row = f"{settle} | {goal.get('p1', '')}, {goal.get('p3', '')} | {src}"
        else:
            row = f"- | refused: {o.reason or o.stderr.strip()[:80]} | -"
        lines.append(f"| {o.model} | {o.code} | {row} | {o.peak / 2 ** 20:.0f} | "
                     f"{o.seconds:.1f} |")
    from qsrsim.core.util import write_text_atomic
    write_text_atomic(path, "\n".join(lines) + "\n")
