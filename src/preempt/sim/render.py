"""Offscreen renders of the cell for figures: setup, approach, contact, twist, seated, failed.

Why scripted snapshots: a figure needs the same few characteristic states every time,
so each frame is taken at a defined point of a seeded scripted attempt (a captured
offset for contact/twist/seated, a 3 mm offset for the failed one).
Rendering uses MuJoCo's offscreen `Renderer` with MUJOCO_GL=egl (set by `preempt.sim`
on import); on a machine without EGL it raises `RenderUnavailableError` naming the fix.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

import matplotlib.image
import mujoco
import numpy as np

from preempt import io
from preempt.sim.config import SimConfig
from preempt.sim.robot import SimRobot
from preempt.sim.states import STATES, scripted_states

__all__ = ["STATES", "RenderUnavailableError", "render_states"]

log = logging.getLogger(__name__)


class RenderUnavailableError(RuntimeError):
    """No offscreen OpenGL context could be made."""


def _renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as err:  # the GL backends raise assorted types
        raise RenderUnavailableError(
            f"MuJoCo offscreen rendering failed with MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}: "
            f"{err}. Fix: run with MUJOCO_GL=egl (needs libEGL and a GPU or Mesa's EGL) or "
            "MUJOCO_GL=osmesa (needs libOSMesa), set before Python imports mujoco."
        ) from err


def render_states(
    out_dir: Path,
    cfg: SimConfig | None = None,
    *,
    width: int = 640,
    height: int = 480,
    seed: int = 0,
    captured_offset: tuple[float, float] = (0.0008, 0.0),
    failed_offset: tuple[float, float] = (0.003, 0.0),
    plate_alpha: float = 1.0,
) -> dict[str, Path]:
    """Render the six STATES to `out_dir/<state>.png`; return state -> path.

    With `plate_alpha` < 1 the plate is drawn translucent, so that the bearing's depth in the
    hole shows; colours only, the physics is untouched.
    """
    cfg = cfg if cfg is not None else SimConfig()
    robot = SimRobot(cfg, seed=seed, hole_offset=(0.0, 0.0))
    plate = robot.model.body("plate").id
    robot.model.geom_rgba[robot.model.geom_bodyid == plate, 3] = plate_alpha
    renderer = _renderer(robot.model, width, height)
    frames: dict[str, np.ndarray] = {}
    try:
        for state, camera in scripted_states(robot, cfg, seed, captured_offset, failed_offset):
            renderer.update_scene(robot.data, camera=camera)
            frames[state] = renderer.render().copy()
    finally:
        renderer.close()

    out_dir = Path(out_dir)
    paths = {}
    for name in STATES:
        path = out_dir / f"{name}.png"
        with io.atomic_path(path) as tmp:
            matplotlib.image.imsave(tmp, frames[name], format="png")
        paths[name] = path
    return paths
