"""Rerun recordings (``.rrd``) of release rollouts.

One recording file holds any number of rollouts, each in its own subtree
``rollouts/<name>`` so that a user can switch between them in the viewer
(``rerun FILE.rrd``)::

    rollouts/<name>/world                      view coordinates (z up)
    rollouts/<name>/world/<object2>/mesh       object2 (static)
    rollouts/<name>/world/<object2>/markers    its surface markers (world frame)
    rollouts/<name>/world/<clutter>/mesh       clutter of the model update
    rollouts/<name>/world/<object1>            pose per physics step
    rollouts/<name>/world/<object1>/mesh       object1 in its own frame
    rollouts/<name>/world/<object1>/markers    its markers, class id = face
    rollouts/<name>/world/<object1>-path       object1's path (static)
    rollouts/<name>/description                predicates and label (Markdown)

Poses live on two timelines: ``sim_time`` (a duration, seconds of
simulated time) and ``step`` (the physics step, 0 = the release).
Everything else is static.  Recording is the caller's choice: a rollout is
recorded only when it was simulated with ``record=True`` (which keeps the
trajectory); nothing here touches the simulator.

Every stream is an explicit :class:`rerun.RecordingStream`; the global
rerun stream is never used, so recordings do not interfere with a user's
own rerun logging.
"""

from __future__ import annotations

import functools
import re
import uuid
from collections.abc import Iterable, Mapping
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
import trimesh

from qsrsim.core.errors import InputError
from qsrsim.core.params import ASPECT_NAMES, ASPECTS, PARAMETERS
from qsrsim.core.util import atomic_output
from qsrsim.world.markers import FACES
from qsrsim.world.measure import SceneModel
from qsrsim.world.meshes import shape_mesh
from qsrsim.world.model import Body, Scene
from qsrsim.world.release_record import Rollout

APPLICATION_ID = "qsrsim"
#: timelines of the pose frames
TIME_TIMELINE = "sim_time"
STEP_TIMELINE = "step"

#: colour of each face class (index into geometry.FACES)
FACE_COLORS = (
    (230, 60, 60),    # top
    (60, 90, 230),    # bottom
    (240, 170, 30),   # front
    (150, 70, 200),   # back
    (40, 180, 90),    # left
    (30, 190, 200),   # right
    (130, 130, 130),  # none
)
#: colours of object2's markers: support top / container rim, container floor
SURFACE_COLORS = ((20, 20, 20), (90, 90, 90))

_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$")


def rollout_path(name: str) -> str:
    """Entity path of a rollout's subtree: ``rollouts/<name>``."""
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(f"rollout name {name!r}: expected letters, digits, '_', '-' or '.'")
    return f"rollouts/{name}"


def _rgba(color) -> list[int]:
    return [int(round(255 * c)) for c in color]


def _mesh3d(mesh: trimesh.Trimesh, color) -> rr.Mesh3D:
    """A rerun mesh with normals that keep sharp edges sharp."""
    shaded = mesh.smooth_shaded  # splits vertices at sharp edges
    return rr.Mesh3D(vertex_positions=np.asarray(shaded.vertices, dtype=np.float32),
                     triangle_indices=np.asarray(shaded.faces, dtype=np.uint32),
                     vertex_normals=np.asarray(shaded.vertex_normals, dtype=np.float32),
                     albedo_factor=_rgba(color))


@functools.lru_cache(maxsize=64)
def body_mesh3d(body: Body) -> rr.Mesh3D:
    """All shapes of ``body`` as one :class:`rerun.Mesh3D` (object frame).

    Cached: a batch of rollouts of one scene builds each mesh once.
    """
    mesh = trimesh.util.concatenate([shape_mesh(s) for s in body.shapes])
    return _mesh3d(mesh, body.color)


def face_annotations() -> rr.AnnotationContext:
    """Class ids of object1's markers: the index into ``FACES``, named by face."""
    return rr.AnnotationContext([
        rr.ClassDescription(info=rr.AnnotationInfo(id=i, label=f, color=FACE_COLORS[i]))
        for i, f in enumerate(FACES)])


def description_text(name: str, scene: Scene, rollout: Rollout,
                     initial_holds: Mapping[str, str], final_holds: Mapping[str, str],
                     label: int | None, updated: bool, params=None) -> str:
    """The Markdown shown at ``rollouts/<name>/description``."""
    if label is None:
        label_text = "label: none (not labelled)"
    else:
        label_text = f"label: {int(label)} ({'desired' if int(label) == 1 else 'undesired'})"
    if not updated:
        model = "as in the example (no clutter)"
    elif scene.clutter:
        model = "updated (with the clutter)"
    else:
        model = "updated (the scene has no clutter)"
    dt = scene.physics.time_step
    lines = [
        f"# {name}",
        "",
        f"**{label_text}**",
        "",
        f"scene `{scene.name}`: `{scene.object1.name}` released over "
        f"`{scene.object2.name}` ({scene.object2.kind}); model {model}.",
        "",
        f"simulated {rollout.steps} steps ({rollout.steps * dt:.3f} s), "
        f"settled: {'yes' if rollout.settled else 'no'}"
        + (f", unusable: {rollout.reason}" if rollout.reason else "") + ".",
        f"labelling aspects: {', '.join(scene.label_aspects)}.",
        "",
        "| aspect | initial state | final state |",
        "|---|---|---|",
    ]
    for a in ASPECTS:
        lines.append(f"| {a} {ASPECT_NAMES[a]} | `{initial_holds.get(a, '?')}` "
                     f"| `{final_holds.get(a, '?')}` |")
    v = rollout.initial.params() if params is None else np.asarray(params, dtype=float)
    lines += ["", "release state (SI):", "",
              "| " + " | ".join(PARAMETERS) + " |",
              "|" + "---|" * len(PARAMETERS),
              "| " + " | ".join(f"{x:.4g}" for x in v) + " |", ""]
    return "\n".join(lines)


def record_rollout(stream: rr.RecordingStream, name: str, scene: Scene,
                   model: SceneModel, rollout: Rollout,
                   initial_holds: Mapping[str, str], final_holds: Mapping[str, str],
                   label: int | None, *, updated: bool = True, params=None) -> str:
    """Log one rollout under ``rollouts/<name>`` of ``stream``.

    Parameters
    ----------
    stream : rerun.RecordingStream
        An explicit stream (e.g. from :class:`Recorder`).
    name : str
        Subtree name: ``example``, ``sval``, ``worst``, ``train_00017``...
    scene, model : the scene and its :class:`SceneModel` (markers).
    rollout : Rollout
        Simulated with ``record=True``; its trajectory gives one pose frame
        per physics step plus the release (``steps + 1`` frames).  Without a
        trajectory only the initial and the final pose are logged (the
        initial pose alone for a state that was not simulated).
    initial_holds, final_holds : {aspect: predicate}
        The predicates of the initial and the final state.
    label : 1, 0 or None (not labelled).
    updated : bool
        The rollout ran in the updated model: the clutter is shown.
    params : (12,) float, optional
        The release parameters as given (shown in the description; by
        default recovered from the initial state).

    Returns
    -------
    str
        The subtree's entity path.
    """
    root = rollout_path(name)
    world = f"{root}/world"
    _log_bodies(stream, world, scene, model, updated)
    _log_poses(stream, world, scene, rollout)
    stream.log(f"{root}/description",
               rr.TextDocument(description_text(name, scene, rollout, initial_holds,
                                                final_holds, label, updated, params),
                               media_type=rr.MediaType.MARKDOWN),
               static=True)
    return root


def _log_bodies(stream: rr.RecordingStream, world: str, scene: Scene, model: SceneModel,
                updated: bool) -> None:
    """The static part under ``world``: object2 and its markers, the clutter
    (``updated`` only), object1's mesh and its markers coloured by face."""
    o1, o2 = scene.object1.name, scene.object2.name
    stream.log(world, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

    # object2, its markers, the clutter
    stream.log(f"{world}/{o2}/mesh", body_mesh3d(scene.object2), static=True)
    surf = model.surface.markers
    stream.log(f"{world}/{o2}/markers",
               rr.Points3D(surf.points.astype(np.float32), radii=0.003,
                           colors=[SURFACE_COLORS[min(int(f), 1)] for f in surf.faces]),
               static=True)
    if updated:
        for body in scene.clutter:
            stream.log(f"{world}/{body.name}/mesh", body_mesh3d(body), static=True)

    # object1 in its own frame; its markers coloured and named by face
    o1_path = f"{world}/{o1}"
    stream.log(o1_path, face_annotations(), static=True)
    stream.log(f"{o1_path}/mesh", body_mesh3d(scene.object1), static=True)
    stream.log(f"{o1_path}/markers",
               rr.Points3D(model.markers.points.astype(np.float32), radii=0.0015,
                           class_ids=model.markers.faces.astype(np.uint16)),
               static=True)


def _pose_frames(scene: Scene, rollout: Rollout):
    """``(times, positions, orientations)`` of object1: the trajectory, or
    the initial and final pose (the initial alone when not simulated)."""
    if rollout.trajectory is not None:
        return rollout.trajectory
    if rollout.steps == 0:  # not simulated (an unusable initial state)
        return (np.array([0.0]), np.array([rollout.initial.position]),
                np.array([rollout.initial.orientation]))
    return (np.array([0.0, rollout.steps * scene.physics.time_step]),
            np.array([rollout.initial.position, rollout.final.position]),
            np.array([rollout.initial.orientation, rollout.final.orientation]))


def _log_poses(stream: rr.RecordingStream, world: str, scene: Scene, rollout: Rollout) -> None:
    """object1's pose on both timelines and its path (static)."""
    o1_path = f"{world}/{scene.object1.name}"
    times, positions, orientations = _pose_frames(scene, rollout)
    times = np.asarray(times, dtype=float)
    steps = np.rint(times / scene.physics.time_step).astype(np.int64)
    stream.send_columns(
        o1_path,
        indexes=[rr.TimeColumn(TIME_TIMELINE, duration=times),
                 rr.TimeColumn(STEP_TIMELINE, sequence=steps)],
        columns=rr.Transform3D.columns(translation=np.asarray(positions, dtype=np.float32),
                                       quaternion=np.asarray(orientations, dtype=np.float32)))
    if len(positions) >= 2:
        stream.log(f"{o1_path}-path", rr.LineStrips3D([np.asarray(positions, dtype=np.float32)],
                                                      radii=0.001, colors=[(60, 60, 60)]),
                   static=True)


@dataclass
class RolloutItem:
    """One rollout to record with :func:`record_file` (arguments of
    :func:`record_rollout`)."""

    name: str
    scene: Scene
    model: SceneModel
    rollout: Rollout
    initial_holds: Mapping[str, str]
    final_holds: Mapping[str, str]
    label: int | None
    updated: bool = True
    params: object = None


def blueprint(names: Iterable[str]) -> rrb.Blueprint:
    """One tab per rollout: its 3-D world beside its description."""
    tabs = [rrb.Horizontal(
        rrb.Spatial3DView(origin=f"{rollout_path(n)}/world", name=f"{n} world"),
        rrb.TextDocumentView(origin=f"{rollout_path(n)}/description", name=f"{n} description"),
        column_shares=[3, 1], name=n) for n in names]
    if not tabs:
        return rrb.Blueprint(rrb.Spatial3DView(origin="/"))
    return rrb.Blueprint(rrb.Tabs(*tabs), collapse_panels=False)


class Recorder:
    """A recording file being written; replaces ``path`` only when complete.

    ::

        with Recorder("runs/die_table/rollouts.rrd") as rec:
            rec.add(name, scene, model, rollout, init_holds, final_holds, label)

    The stream (:attr:`stream`) writes to the temporary file of
    :func:`qsrsim.core.util.atomic_output` beside ``path``; :meth:`close`
    adds a blueprint (a tab per rollout), flushes, and lets it replace
    ``path``.  On an exception inside the ``with`` block the temporary file
    is removed and an existing ``path`` is left as it was.
    """

    def __init__(self, path: str | Path, recording_id: str | None = None,
                 recording_name: str | None = None):
        self.path = Path(path)
        self._output = ExitStack()
        self.tmp = self._output.enter_context(atomic_output(self.path))
        self.recording_id = recording_id or str(uuid.uuid4())
        self.stream = rr.RecordingStream(application_id=APPLICATION_ID,
                                         recording_id=self.recording_id)
        try:
            self.stream.save(str(self.tmp))
        except Exception as exc:  # rerun reports unwritable paths as errors of its own
            self._output.close()
            raise InputError(f"{self.path}: cannot write ({exc})") from None
        self.stream.send_recording_name(recording_name or self.path.stem)
        self.names: list[str] = []
        self._open = True

    def add(self, name: str, scene: Scene, model: SceneModel, rollout: Rollout,
            initial_holds: Mapping[str, str], final_holds: Mapping[str, str],
            label: int | None, *, updated: bool = True, params=None) -> str:
        """Record one rollout (see :func:`record_rollout`)."""
        if name in self.names:
            raise ValueError(f"rollout {name!r} recorded twice in {self.path}")
        root = record_rollout(self.stream, name, scene, model, rollout, initial_holds,
                              final_holds, label, updated=updated, params=params)
        self.names.append(name)
        return root

    def close(self) -> Path:
        """Finish the file and move it into place; returns its path."""
        if not self._open:
            return self.path
        self._open = False
        with self._output:   # the file replaces ``path`` when this block ends
            try:
                self.stream.send_blueprint(blueprint(self.names), make_active=True,
                                           make_default=True)
                self.stream.flush()
                self.stream.disconnect()
            except OSError as exc:
                raise InputError(f"{self.path}: cannot write ({exc.strerror})") from None
        return self.path

    def abort(self) -> None:
        """Drop the recording; an existing file at ``path`` stays."""
        if self._open:
            self._open = False
            try:
                self.stream.disconnect()
            finally:
                # atomic_output drops its temporary file when its block fails
                self._output.__exit__(RuntimeError, RuntimeError("aborted"), None)

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        else:
            self.abort()


def record_file(path: str | Path, items: Iterable[RolloutItem | Mapping],
                recording_id: str | None = None, recording_name: str | None = None) -> Path:
    """Record ``items`` (RolloutItem or dicts of its fields) into one ``.rrd``.

    The file is written atomically: an existing ``path`` is replaced only
    once the new recording is complete.  Returns ``path``.
    """
    with Recorder(path, recording_id=recording_id, recording_name=recording_name) as rec:
        for item in items:
            if isinstance(item, Mapping):
                item = RolloutItem(**item)
            rec.add(item.name, item.scene, item.model, item.rollout, item.initial_holds,
                    item.final_holds, item.label, updated=item.updated, params=item.params)
    return Path(path)


__all__ = ["Recorder", "RolloutItem", "record_rollout", "record_file", "rollout_path",
           "blueprint", "body_mesh3d", "face_annotations", "description_text",
           "TIME_TIMELINE", "STEP_TIMELINE", "APPLICATION_ID"]
