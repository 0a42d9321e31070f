"""What a run shows of its rollouts: the recording and the renders.

:func:`record_and_render` picks the rollouts of ``rollouts.rrd`` (the
example, sVal, the worst state and a few training releases, simulated again
with their trajectories) and the states of ``states.png``, and hands them
to the writers of :mod:`qsrsim.present`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from qsrsim.describe.example import Description
from qsrsim.pipeline.validation import simulate_states
from qsrsim.present.record import RolloutItem, record_file
from qsrsim.present.render import render_states
from qsrsim.sample.batch_labels import describe_rollouts
from qsrsim.world.model import Scene


def shown_states(sval, worst, robust) -> list:
    """The states ``states.png`` renders: sVal, the worst and the robust sVal."""
    shown = [("sVal (suggested)", sval), ("worst", worst)]
    if robust is not None:
        shown.append(("robust sVal", np.array(robust["robust_sval"])))
    return shown


def record_and_render(scene: Scene, d: Description, data, special, out: Path, record: int,
                      files: list, shown: list, log=print) -> None:
    """Write ``rollouts.rrd`` (:func:`recorded`, ``record`` training
    rollouts) and ``states.png`` of ``shown`` in ``out``, adding their names
    to ``files``; a renderer failure is logged, not raised."""
    record_file(out / "rollouts.rrd", recorded(scene, d, data, special, record),
                recording_name=f"qsrsim {scene.name}")
    files.append("rollouts.rrd")
    try:
        render_states(scene, shown, out / "states.png")
        files.append("states.png")
    except Exception as exc:  # a renderer failure must not lose the run
        log(f"    no render: {exc}")


def recorded(scene: Scene, d: Description, data, special, k: int) -> list[RolloutItem]:
    """Example, sVal, worst and up to ``k`` training rollouts, half of each label.

    ``special``: the ``(name, state, rollout, (initial holds, final holds,
    label))`` of sVal and the worst state from
    :func:`qsrsim.pipeline.validation.validate`."""
    labels = data.y
    pos = np.flatnonzero(labels == 1)[: (k + 1) // 2]
    neg = np.flatnonzero(labels == 0)[: k // 2]
    picked = sorted(np.concatenate([pos, neg]).astype(int).tolist())[:k]
    train = simulate_states(scene, data.X[picked], record=True) if picked else []
    described = describe_rollouts(scene, d, train) if train else []
    items = [RolloutItem("example", scene, d.model, d.rollout, d.s_init, d.s_goal, 1,
                         updated=False)]
    for name, _, rollout, (ih, fh, lab) in special:
        items.append(RolloutItem(name, scene, d.model, rollout, ih, fh, lab))
    for row, rollout, (ih, fh, lab) in zip(picked, train, described):
        items.append(RolloutItem(f"train_{int(data.instances[row]):05d}", scene, d.model,
                                 rollout, ih, fh, lab))
    return items
