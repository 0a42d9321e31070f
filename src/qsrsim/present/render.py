"""PNG renders of release states (pybullet's TinyRenderer, no GUI, no GPU).

The run report shows the suggested and the worst initial states (the
paper's Figs. 8 and 9) with :func:`render_state` or, side by side with
titles, :func:`render_states`.  :class:`Renderer` builds its own pybullet
DIRECT client holding *visual* shapes only (the simulator's world has
collision shapes only); it can render many states of one scene.

The default camera looks at the middle between object1 and the nearest
point of object2's surface from a three-quarter view above, at a distance
that keeps object1 large and the surface below it in frame.  Object1 is
drawn with its local axes as thin bars (front +x red, left +y green,
top +z blue) so that its orientation reads at a glance.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from qsrsim.core.errors import InputError
from qsrsim.core.util import atomic_output
from qsrsim.world._pybullet import Client, pb
from qsrsim.world.meshes import shape_mesh
from qsrsim.world.model import Scene, Shape
from qsrsim.world.rotations import euler_to_quat
from qsrsim.world.surfaces import object2_surface

FLOOR_RGBA = (0.82, 0.82, 0.80, 1.0)
AXIS_RGBA = ((0.9, 0.1, 0.1, 1.0), (0.1, 0.7, 0.1, 1.0), (0.1, 0.2, 0.9, 1.0))


class Renderer(Client):
    """A pybullet DIRECT client with the visual shapes of a scene.

    Parameters
    ----------
    scene : Scene
    updated : bool
        Show the clutter of the model update (as the sampled releases see it).
    axes : bool
        Draw object1's local axes.
    """

    def __init__(self, scene: Scene, updated: bool = True, axes: bool = True):
        self.scene = scene
        self.updated = updated
        super().__init__(prefix="qsrsim-render-")
        c = self.client
        floor = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[10, 10, 0.005],
                                     rgbaColor=FLOOR_RGBA, physicsClientId=c)
        pb.createMultiBody(0, -1, floor, basePosition=[0, 0, -0.005], physicsClientId=c)
        for body in (scene.object2, *(scene.clutter if updated else ())):
            for shape in body.shapes:
                pb.createMultiBody(0, -1, self._visual(shape, body.color), physicsClientId=c)
        self.object1_ids = [pb.createMultiBody(0, -1, self._visual(s, scene.object1.color),
                                               basePosition=[0, 0, -100], physicsClientId=c)
                            for s in scene.object1.shapes]
        points = np.vstack([shape_mesh(s).vertices for s in scene.object1.shapes])
        self.half = np.abs(points).max(axis=0)              # local half extents
        self.radius = float(np.linalg.norm(points, axis=1).max())
        if axes:
            self.object1_ids += self._axes()
        self.surface = object2_surface(scene.object2)
        self.drop_mesh_files()

    # -- building ------------------------------------------------------
    def _visual(self, shape: Shape, color) -> int:
        c = self.client
        kw = dict(rgbaColor=list(color), visualFramePosition=list(shape.offset),
                  visualFrameOrientation=list(euler_to_quat(shape.rpy)), physicsClientId=c)
        if shape.type == "box":
            vid = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[s / 2 for s in shape.size], **kw)
        elif shape.type == "sphere":
            vid = pb.createVisualShape(pb.GEOM_SPHERE, radius=shape.radius, **kw)
        elif shape.type == "cylinder":
            vid = pb.createVisualShape(pb.GEOM_CYLINDER, radius=shape.radius,
                                       length=shape.length, **kw)
        else:  # half cylinder, mesh: through an OBJ file
            path = self.mesh_file(shape_mesh(shape, placed=False))
            vid = pb.createVisualShape(pb.GEOM_MESH, fileName=path, meshScale=[1, 1, 1], **kw)
        if vid < 0:
            raise RuntimeError(f"pybullet could not build a visual {shape.type} shape")
        return vid

    def _axes(self) -> list[int]:
        """Thin bars along object1's local +x, +y, +z, sticking out of it."""
        ids = []
        thick = max(0.06 * float(self.half.min()), 5e-4)
        for k in range(3):
            length = 1.8 * float(self.half[k])
            half = [thick, thick, thick]
            half[k] = length / 2
            centre = [0.0, 0.0, 0.0]
            centre[k] = length / 2
            vid = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=AXIS_RGBA[k],
                                       visualFramePosition=centre, physicsClientId=self.client)
            ids.append(pb.createMultiBody(0, -1, vid, basePosition=[0, 0, -100],
                                          physicsClientId=self.client))
        return ids

    # -- rendering -----------------------------------------------------
    def place(self, params) -> None:
        """Put object1 at the pose of a release state (12 parameters, SI)."""
        v = np.asarray(params, dtype=float)
        if v.shape != (12,) or not np.all(np.isfinite(v)):
            raise InputError(f"a release state has 12 finite parameters, got {v.tolist()}")
        q = euler_to_quat(v[3:6]).tolist()
        for bid in self.object1_ids:
            pb.resetBasePositionAndOrientation(bid, v[0:3].tolist(), q,
                                               physicsClientId=self.client)

    def default_camera(self, params) -> tuple[np.ndarray, float]:
        """Camera target and distance for a state: object1 and the surface below it."""
        p = np.asarray(params, dtype=float)[0:3]
        minx, miny, maxx, maxy = self.surface.hull.bounds
        q = np.array([np.clip(p[0], minx, maxx), np.clip(p[1], miny, maxy),
                      self.surface.height])
        span = float(np.linalg.norm(p - q)) + 2 * self.radius
        diag = math.hypot(maxx - minx, maxy - miny) / 2
        distance = max(8 * self.radius, 1.5 * span, 0.25 * diag)
        return (p + q) / 2, distance

    def image(self, params, width: int = 640, height: int = 480, *, target=None,
              distance: float | None = None, yaw: float = 35.0, pitch: float = -32.0,
              fov: float = 45.0) -> np.ndarray:
        """RGB image (height, width, 3) uint8 of object1 at ``params``.

        ``target`` (m) and ``distance`` (m) default to :meth:`default_camera`;
        ``yaw``/``pitch`` (degrees) place the camera around the target.
        """
        if int(width) < 8 or int(height) < 8:
            raise InputError(f"render size {width}x{height}: expected at least 8x8 pixels")
        width, height = int(width), int(height)
        self.place(params)
        auto_target, auto_distance = self.default_camera(params)
        target = auto_target if target is None else np.asarray(target, dtype=float)
        distance = auto_distance if distance is None else float(distance)
        c = self.client
        view = pb.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=list(map(float, target)), distance=distance,
            yaw=yaw, pitch=pitch, roll=0.0, upAxisIndex=2, physicsClientId=c)
        proj = pb.computeProjectionMatrixFOV(fov=fov, aspect=width / height,
                                             nearVal=max(distance / 100, 1e-3),
                                             farVal=distance * 50 + 10, physicsClientId=c)
        _, _, rgba, _, _ = pb.getCameraImage(
            width, height, viewMatrix=view, projectionMatrix=proj,
            renderer=pb.ER_TINY_RENDERER, shadow=1, lightDirection=[0.4, -0.6, 1.0],
            lightAmbientCoeff=0.55, lightDiffuseCoeff=0.5, lightSpecularCoeff=0.1,
            physicsClientId=c)
        img = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)
        return np.ascontiguousarray(img[:, :, :3])


def _save_png(image: Image.Image, path: str | Path) -> Path:
    """Write a PNG through a temporary file and a rename."""
    with atomic_output(path) as tmp:
        image.save(tmp, format="PNG")
    return Path(path)


def render_image(scene: Scene, params, updated: bool = True, width: int = 640,
                 height: int = 480, **camera) -> np.ndarray:
    """RGB array (height, width, 3) uint8 of the initial pose of a release."""
    with Renderer(scene, updated=updated) as r:
        return r.image(params, width, height, **camera)


def render_state(scene: Scene, params, path_png: str | Path, updated: bool = True,
                 width: int = 640, height: int = 480, **camera) -> Path:
    """Render the initial pose of a release to a PNG file; returns its path.

    ``camera`` keywords (``target``, ``distance``, ``yaw``, ``pitch``,
    ``fov``) are those of :meth:`Renderer.image`.
    """
    if Path(path_png).is_dir():
        raise InputError(f"{path_png}: is a directory")
    return _save_png(Image.fromarray(render_image(scene, params, updated, width, height,
                                                  **camera)), path_png)


def render_states(scene: Scene, states, path_png: str | Path, updated: bool = True,
                  width: int = 480, height: int = 360, **camera) -> Path:
    """Several states side by side, each titled, in one PNG.

    states : sequence of (title, params), e.g.
        ``[("sVal", sval), ("worst", worst)]``
    """
    states = list(states)
    if not states:
        raise InputError("render_states: no states to render")
    band = 22
    canvas = Image.new("RGB", (width * len(states), height + band), "white")
    draw = ImageDraw.Draw(canvas)
    with Renderer(scene, updated=updated) as r:
        for i, (title, params) in enumerate(states):
            canvas.paste(Image.fromarray(r.image(params, width, height, **camera)),
                         (i * width, band))
            draw.text((i * width + 6, 5), str(title), fill="black")
    return _save_png(canvas, path_png)


__all__ = ["Renderer", "render_image", "render_state", "render_states"]
