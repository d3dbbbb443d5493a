"""Offscreen views of the simulated cell for Fig. 1 and 4A: renderer, cameras, projection.

Why here and not in `preempt.sim.render`: the figures need views that only matter for
pictures. A top-down camera over the hole shows what a side view hides: how far the
bearing sits off the hole. `project` maps world points into a render, so outlines and
arrows can be drawn where the parts are. The scene's lights cast no shadows
(`preempt.sim.scene`), so every render, here and in `preempt.sim.render`, is free of
the shadow map's stripes on the plate.
"""

from __future__ import annotations

import os
from typing import Any

import mujoco
import numpy as np

from preempt.sim.render import RenderUnavailableError

__all__ = ["PAPER_WHITE", "offscreen", "on_white", "project", "top_camera"]


def offscreen(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """An offscreen renderer of `model`, or an error that names the GL fix."""
    try:
        renderer = mujoco.Renderer(model, height=height, width=width)
    except Exception as err:  # the GL backends raise assorted types
        raise RenderUnavailableError(
            f"MuJoCo offscreen rendering failed with MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}:"
            f" {err}. Fix: MUJOCO_GL=egl (libEGL) or osmesa, set before MuJoCo is imported."
        ) from err
    return renderer


#: the colour the empty sky is drawn in: a printed page's, not the scene's black
PAPER_WHITE = (255, 255, 255)


def on_white(renderer: mujoco.Renderer) -> np.ndarray:
    """The last scene `renderer` was given, rendered with its empty background (no geom
    behind the pixel: MuJoCo's black sky) painted white, so a print shows no black band."""
    image = renderer.render().copy()
    renderer.enable_segmentation_rendering()
    try:
        geom = renderer.render()[..., 0]
    finally:
        renderer.disable_segmentation_rendering()
    image[geom < 0] = PAPER_WHITE
    return image


def top_camera(lookat: np.ndarray, distance: float) -> mujoco.MjvCamera:
    """A free camera straight above `lookat`, image right = world +x, image up = world +y."""
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = lookat
    cam.distance = distance
    cam.azimuth = 90.0
    cam.elevation = -90.0
    return cam


def project(points: np.ndarray, cameras: Any, width: int, height: int) -> np.ndarray:
    """Pixel coordinates (N, 2) (column, row from the top) of world points (N, 3).

    `cameras` are the two `mjvGLCamera` eyes of the scene MuJoCo rendered
    (`renderer.scene.camera`): a mono render uses their mean, a perspective frustum at
    `pos` looking along `forward` with `up`, whose horizontal extent follows the
    image's aspect ratio (`frustum_width` 0). The eyes sit apart by the model's
    interpupillary distance, so one eye alone is off by a few centimetres.
    """
    camera = cameras[0]
    pos = np.mean([np.asarray(c.pos, dtype=float) for c in cameras], axis=0)
    forward = np.mean([np.asarray(c.forward, dtype=float) for c in cameras], axis=0)
    up = np.mean([np.asarray(c.up, dtype=float) for c in cameras], axis=0)
    right = np.cross(forward, up)
    d = np.atleast_2d(points) - pos
    depth = d @ forward
    if (depth <= 0).any():
        raise ValueError("a point lies behind the camera")
    near = float(camera.frustum_near)
    top, bottom = float(camera.frustum_top), float(camera.frustum_bottom)
    half_w = (top - bottom) / 2 * width / height
    centre = float(camera.frustum_center)
    x = (d @ right) * near / depth
    y = (d @ up) * near / depth
    col = (x - (centre - half_w)) / (2 * half_w) * width
    row = (top - y) / (top - bottom) * height
    return np.column_stack([col, row])
