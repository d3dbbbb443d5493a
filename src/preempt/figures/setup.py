"""Fig. 4A: the simulated robot setup, annotated (hole plate, bearing, gripper, F/T frame).

The paper's Fig. 4A is a photo of a UR5 with an OptoForce F/T sensor and a SmartHand.
Our cell (`preempt.sim`) replaces the arm by a compliant x/y/z/rz drive carrying the
gripper; the bearing is held above the hole at the start of an attempt. The image is an
offscreen MuJoCo render from a free camera that shows the whole tool; each part is
labelled with an arrow to its position projected into the image, and the F/T sensor's
frame (the `ft` site whose force and torque the attempts record) is drawn as three
arrows along its axes, so a reader can see which way F_x..T_z point (its z axis points
down the tool, as on a downward-facing wrist sensor).

Inputs: none (params `sim`, `seed`). Needs MUJOCO_GL=egl (or osmesa).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from matplotlib import patheffects

from preempt import config
from preempt.bt.robot import Pose
from preempt.figures.detector_traces import CHANNEL_COLOURS
from preempt.figures.sequence import sim_config
from preempt.figures.sim_view import offscreen, on_white, project
from preempt.figures.style import Style, save_figure
from preempt.sim.attempt import wait
from preempt.sim.robot import SimRobot

__all__ = ["AXIS_COLOURS", "draw", "project", "render_setup"]

#: pixels; the scene allows offscreen buffers up to 1280 x 960
WIDTH, HEIGHT = 800, 960
#: free camera: look-at (m), distance (m), azimuth and elevation (deg)
CAMERA = {"lookat": (0.0, 0.0, 0.095), "distance": 0.46, "azimuth": -60.0, "elevation": -16.0}
AXIS_LENGTH_M = 0.045
#: where its axes are drawn, from the sensor (shares of the image width, height)
TRIAD_SHIFT = (0.3, -0.1)
#: F/T axes x, y, z: the channel colours of Fig. 5's force and torque traces
AXIS_COLOURS = CHANNEL_COLOURS


def render_setup(params: Mapping[str, Any]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The render (H, W, 3) and the pixel positions of the labelled parts and F/T axes."""
    cfg = sim_config(params)
    seed = int(config.section(dict(params), "seed"))
    robot = SimRobot(cfg, seed=seed, hole_offset=(0.0, 0.0))
    sk = cfg.skill
    robot.move_to(Pose(0.0, 0.0, sk.approach_height), speed=sk.approach_speed)
    wait(robot, cfg.sensor.sample_period_s, 10.0)
    renderer = offscreen(robot.model, WIDTH, HEIGHT)
    try:
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = CAMERA["lookat"]
        cam.distance = CAMERA["distance"]
        cam.azimuth = CAMERA["azimuth"]
        cam.elevation = CAMERA["elevation"]
        renderer.update_scene(robot.data, camera=cam)
        image = on_white(renderer)
        gl_cams = list(renderer.scene.camera)
        d, g = robot.data, cfg.geometry
        ft = d.site("ft")
        ft_pos = ft.xpos.copy()
        ft_axes = ft.xmat.reshape(3, 3).T  # rows: the site's x, y, z axes in world
        tcp = d.site("tcp").xpos.copy()
        half = g.plate_size / 2
        world = {
            "bearing": tcp + np.array([g.bearing_radius, 0.0, g.bearing_height / 2]),
            "finger": tcp + np.array([-(g.bearing_radius + 0.005), 0.0, g.bearing_height + 0.02]),
            "plate": np.array([-half * 0.5, half * 0.7, 0.0]),
            "hole": np.array([0.0, -g.hole_radius, 0.0]),
            "ft": ft_pos,
            **{f"ft_{a}": ft_pos + AXIS_LENGTH_M * ft_axes[k] for k, a in enumerate("xyz")},
        }
        pixels = {
            k: project(np.asarray(v, float), gl_cams, WIDTH, HEIGHT)[0] for k, v in world.items()
        }
    finally:
        renderer.close()
    return image, pixels


def annotate(image: np.ndarray, pixels: Mapping[str, np.ndarray], cfg: Any, style: Style) -> Any:
    """The labelled figure (matplotlib Figure) for a render and its part positions."""
    # a white rim keeps arrows and letters visible on the dark housing and the light floor
    rim = patheffects.withStroke(linewidth=2.5, foreground="white")
    g = cfg.geometry
    fig, ax = style.print_figure("single", 4.6)
    ax.imshow(image, interpolation="antialiased")
    ax.set_axis_off()
    box = {"boxstyle": "round,pad=0.3", "facecolor": "white", "edgecolor": "0.3", "alpha": 0.95}
    arrow = {"arrowstyle": "->", "color": "black", "lw": 1.0}
    labels = {
        "ft": (
            f"F/T sensor, {g.sensor_to_tip * 1000:g} mm\nabove the bearing's face\n"
            "(its axes drawn beside it)",
            (0.02, 0.16),
        ),
        "finger": ("gripper (fingers)", (0.70, 0.52)),
        "bearing": (f"bearing, Ø {g.bearing_diameter * 1000:g} mm", (0.02, 0.74)),
        "hole": (
            f"hole, Ø {g.hole_radius * 2000:.1f} mm,\n{g.chamfer * 1000:g} mm chamfer",
            (0.62, 0.68),
        ),
        "plate": ("hole plate (moves by the\nlateral pose noise)", (0.60, 0.90)),
    }
    h, w = image.shape[:2]
    for key, (text, (fx, fy)) in labels.items():
        note = ax.annotate(
            text,
            xy=tuple(pixels[key]),
            xytext=(fx * w, fy * h),
            fontsize=style.small_font,
            bbox=box,
            arrowprops=arrow,
            va="center",
        )
        note.arrow_patch.set_path_effects([rim])
    # the triad beside the housing, on the empty background, joined to the sensor by a
    # dotted leader: drawn at the sensor itself, its z arrow ran down over the dark body
    origin = pixels["ft"] + np.array(TRIAD_SHIFT) * (w, h)
    ax.plot(*np.transpose([pixels["ft"], origin]), color="0.3", lw=0.8, ls=":")
    for k, axis in enumerate("xyz"):
        tip = pixels[f"ft_{axis}"] - pixels["ft"] + origin
        ax.annotate(
            "",
            xy=tuple(tip),
            xytext=tuple(origin),
            arrowprops={"arrowstyle": "-|>", "color": AXIS_COLOURS[k], "lw": 2.2},
        ).arrow_patch.set_path_effects([rim])
        ax.text(
            *(tip + (tip - origin) * 0.18),
            axis,
            color=AXIS_COLOURS[k],
            fontsize=style.large_font,
            fontweight="bold",
            ha="center",
            va="center",
            path_effects=[rim],
        )
    ax.set_title(
        "MuJoCo simulation rendering, not a photograph: a compliant\n"
        "x/y/z/rz drive stands in for the UR5; forces Fx, Fy, Fz and\n"
        "torques Tx, Ty, Tz are measured in the F/T frame drawn",
        loc="left",
        fontsize=style.small_font,
    )
    return fig


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig4a_setup`: render the cell and label its parts."""
    del name, inputs  # one figure, no file inputs
    image, pixels = render_setup(params)
    return save_figure(annotate(image, pixels, sim_config(params), style), out, style)
