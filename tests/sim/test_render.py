"""PNG renders of release states with pybullet's TinyRenderer."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from qsrsim.core.errors import InputError
from qsrsim.present.render import Renderer, render_state, render_states


def _pixels(path) -> np.ndarray:
    with Image.open(path) as im:
        assert im.format == "PNG"
        return np.asarray(im.convert("RGB"), dtype=float)


def test_render_state_png(die_scene, tmp_path):
    path = render_state(die_scene, die_scene.example.vector, tmp_path / "ex.png",
                        width=160, height=120)
    assert path == tmp_path / "ex.png"
    img = _pixels(path)
    assert img.shape == (120, 160, 3)
    assert img.std() > 10.0                       # not blank
    # object1 (red) fills a visible part of the view
    red = (img[..., 0] > 150) & (img[..., 1] < 80) & (img[..., 2] < 80)
    assert red.mean() > 0.02
    assert not list(tmp_path.glob(".*.tmp"))


def test_object1_is_visible(die_scene):
    """Same camera; object1 at the release vs. far out of view."""
    v = die_scene.example.vector
    away = v.copy()
    away[0] = 30.0
    camera = dict(target=v[0:3], distance=0.3)
    with Renderer(die_scene, updated=False) as r:
        here = r.image(v, 96, 72, **camera).astype(float)
        gone = r.image(away, 96, 72, **camera).astype(float)
        again = r.image(v, 96, 72, **camera).astype(float)
    assert np.array_equal(here, again)            # deterministic
    changed = np.abs(here - gone).max(axis=2) > 30
    assert changed.mean() > 0.02
    # the change is around the image centre, where the camera looks
    h, w = changed.shape
    assert changed[h // 4: 3 * h // 4, w // 4: 3 * w // 4].mean() > changed.mean()


def test_render_states_side_by_side(die_scene, tmp_path):
    v = die_scene.example.vector
    tilted = v.copy()
    tilted[3] = 0.6
    path = render_states(die_scene, [("sVal", v), ("worst", tilted)], tmp_path / "two.png",
                         width=80, height=60)
    img = _pixels(path)
    assert img.shape[1] == 160 and img.shape[0] > 60
    left, right = img[-60:, :80], img[-60:, 80:]
    assert np.abs(left - right).mean() > 1.0


def test_bad_inputs(die_scene, tmp_path):
    with pytest.raises(InputError, match="12 finite"):
        render_state(die_scene, [0.0, 0.0], tmp_path / "x.png")
    with pytest.raises(InputError, match="is a directory"):
        render_state(die_scene, die_scene.example.vector, tmp_path, width=16, height=16)
    with pytest.raises(InputError, match="at least"):
        render_state(die_scene, die_scene.example.vector, tmp_path / "y.png", width=2)
