"""The recording of a plan of several releases, ``plan.rrd``.

The recording holds the plan executed once as chosen, in one world, on
one timeline (``sim_time``, seconds of simulated time since the plan's
first release; each release starts where the one before came to rest)::

    world                         view coordinates (z up)
    world/<surface>/mesh          every surface of the task (static)
    world/<clutter>/mesh          the clutter (static)
    world/<object>                each object's pose from its release on
    world/<object>/mesh           the object in its own frame
    plan/steps                    one text entry per release and at the end
    plan/description              the plan and the final predicates (Markdown)
"""

from __future__ import annotations

import uuid

import numpy as np
import rerun as rr

from qsrsim.core.params import PARAMETERS
from qsrsim.core.util import atomic_output
from qsrsim.present.record import APPLICATION_ID, TIME_TIMELINE, body_mesh3d

#: simulated seconds shown between two releases (the hand moving on)
PAUSE = 0.25


def record_plan(path, task, nominal, final_holds: dict, reached: bool) -> None:
    """Write ``path`` (.rrd): every release of ``nominal`` = [(object,
    state, steps, settled, trajectories, states after)] on one timeline."""
    with atomic_output(path) as tmp:
        stream = rr.RecordingStream(application_id=APPLICATION_ID,
                                    recording_id=str(uuid.uuid4()))
        stream.save(str(tmp))
        stream.send_recording_name(f"qsrsim plan {task.name}")
        stream.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for body in (*task.surfaces, *task.clutter):
            stream.log(f"world/{body.name}/mesh", body_mesh3d(body), static=True)
        for o in task.objects:
            stream.log(f"world/{o.body.name}/mesh", body_mesh3d(o.body), static=True)
        t0 = 0.0
        for j, (name, state, steps, settled, traj, _after) in enumerate(nominal):
            times = None
            for obj, (ts, pos, orn) in traj.items():
                times = np.asarray(ts, dtype=float) + t0
                stream.send_columns(
                    f"world/{obj}",
                    indexes=[rr.TimeColumn(TIME_TIMELINE, duration=times)],
                    columns=rr.Transform3D.columns(
                        translation=np.asarray(pos, dtype=np.float32),
                        quaternion=np.asarray(orn, dtype=np.float32)))
            stream.set_time(TIME_TIMELINE, duration=t0)
            shown = ", ".join(f"{p}={v:.4g}" for p, v in zip(PARAMETERS, state) if v)
            stream.log("plan/steps", rr.TextLog(
                f"step {j + 1}: release {name} over {task.obj(name).target} at {shown}; "
                f"{steps} physics steps, {'at rest' if settled else 'not at rest'}"))
            t0 = (float(times[-1]) if times is not None and len(times) else t0) + PAUSE
        stream.set_time(TIME_TIMELINE, duration=t0)
        ends = "; ".join(f"{o}: {', '.join(f'{a} {p}' for a, p in sorted(h.items()))}"
                         for o, h in sorted(final_holds.items()))
        stream.log("plan/steps", rr.TextLog(
            f"end: goal {'reached' if reached else 'NOT reached'}; {ends}"))
        lines = [f"# Plan of {task.name}", "",
                 "Order: " + " then ".join(n for n, *_ in nominal), "",
                 "Goal: " + ", ".join(g.text for g in task.goal), "",
                 f"Reached as chosen: {'yes' if reached else 'no'}", "", "Final state:", ""]
        lines += [f"- {o}: " + ", ".join(f"{a} `{p}`" for a, p in sorted(h.items()))
                  for o, h in sorted(final_holds.items())]
        stream.log("plan/description", rr.TextDocument("\n".join(lines) + "\n",
                                                       media_type=rr.MediaType.MARKDOWN),
                   static=True)
        stream.flush()
        stream.disconnect()
