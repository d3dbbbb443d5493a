"""Fig. 1: the assembly sequence, rendered offscreen from the MuJoCo cell (`preempt.sim`).

The paper's Fig. 1 is a photo series of the real cell: the bearing presented and picked
up (A, B), brought to the plate (C), the hole located by force and torque (D), the
insertion completed (E), and a failure (F). The simulator has no jig and no pick, so
its six characteristic states stand in, in the same order and with the same letters:
A the cell, bearing above the hole; B approach; C first contact on the plate; D the
twist search; E seated (success); F a failed attempt with the hole 3 mm off (more than
the chamfer can capture), still on the plate after its twist iterations.

The figure says in the image that these are simulation renderings. What tells success
from failure is millimetres, which a side view hides, so each state from contact on
carries a top-down inset over the hole with the hole's rim (dashed) and the bearing's
(solid) drawn where they are, the offset between their centres printed, and the
bearing's height above its seat read from the simulator; the twist (the bearing is a
plain ring, so its rotation cannot be seen) is drawn as an arrow with its angle.

The frames come from a seeded scripted run (`preempt.sim.states.scripted_states`, the
steps of `preempt.sim.render.render_states`) rendered with this module's renderer (no
shadows, see `preempt.figures.sim_view`), so the figure is the same every run.
Inputs: none (params `sim`, `seed`). Rendering needs MUJOCO_GL=egl (or osmesa); without
an offscreen OpenGL context `RenderUnavailableError` says how to get one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, FancyArrowPatch

from preempt import config
from preempt.figures.sim_view import offscreen, on_white, project, top_camera
from preempt.figures.style import OKABE_ITO, Style, save_figure
from preempt.sim.config import SimConfig
from preempt.sim.robot import SimRobot
from preempt.sim.states import scripted_states

__all__ = ["CAPTURED_OFFSET_M", "FAILED_OFFSET_M", "PANELS", "Snapshot", "captions", "draw"]

#: hole offsets (m) of the scripted attempts: captured by the chamfer / beyond it
CAPTURED_OFFSET_M = (0.0008, 0.0)
FAILED_OFFSET_M = (0.003, 0.0)
#: (letter, state, caption line)
PANELS = (
    ("A", "setup", "the cell: bearing in the gripper\nabove the hole plate"),
    ("B", "approach", "approach: bearing held\nabove the hole"),
    ("C", "contact", "contact: the descent stops on\nthe plate (hole {captured_mm:g} mm off)"),
    ("D", "twist", "search: twist ±{twist_deg:g}°, alternating,\nlocates the hole"),
    ("E", "seated", "success: the chamfer captured\nthe offset, the bearing is seated"),
    (
        "F",
        "failed",
        "failure: hole {failed_mm:g} mm off; still on the\nplate after {iterations} twists, "
        "not pulled further off",
    ),
)
#: the states with a top-down inset (from first contact on)
INSET_STATES = ("contact", "twist", "seated", "failed")
#: top camera height above the hole (m): the inset spans about the bearing and its rim
TOP_DISTANCE_M = 0.05
#: the close views' upper fraction shown (below it is empty plate)
CROP = 0.74
WIDTH, HEIGHT = 640, 480
TOP_SIZE = 360
#: the colours of the hole's and the bearing's rims in the insets
HOLE_COLOUR, BEARING_COLOUR = OKABE_ITO["bluish_green"], OKABE_ITO["vermillion"]


@dataclass(frozen=True)
class Snapshot:
    """One state: the close view, the top view and where the parts are in it."""

    close: np.ndarray  # (H, W, 3) close view
    top: np.ndarray  # (S, S, 3) top view over the hole
    height_mm: float  # the bearing's face above its seat
    seated: bool  # the simulator's ground truth (within the "At Z" tolerance)
    offset_mm: float  # bearing axis to hole centre, in the plane
    hole_px: np.ndarray  # top view: hole centre, and a point on its rim
    bearing_px: np.ndarray  # top view: bearing centre, and a point on its rim
    twist_px: np.ndarray  # close view: points of an arc around the bearing (twist arrow)


def sim_config(params: Mapping[str, Any]) -> Any:
    """`SimConfig` from params `sim`."""
    return SimConfig.from_mapping(config.section(dict(params), "sim"))


def captions(cfg: Any) -> list[str]:
    """Each panel's caption, with the numbers of the scripted attempts filled in."""
    values = {
        "captured_mm": 1000 * math.hypot(*CAPTURED_OFFSET_M),
        "failed_mm": 1000 * math.hypot(*FAILED_OFFSET_M),
        "twist_deg": cfg.skill.twist_deg,
        "iterations": cfg.skill.iterations,
    }
    return [text.format(**values) for _, _, text in PANELS]


class _Camera:
    """Renders the robot's current state: close view, top view, projected outlines."""

    def __init__(self, robot: SimRobot, cfg: SimConfig) -> None:
        self.robot, self.cfg = robot, cfg
        self.close = offscreen(robot.model, WIDTH, HEIGHT)
        self.top = offscreen(robot.model, TOP_SIZE, TOP_SIZE)

    def close_all(self) -> None:
        self.close.close()
        self.top.close()

    def snap(self, camera: str = "close") -> Snapshot:
        d, g = self.robot.data, self.cfg.geometry
        self.close.update_scene(d, camera=camera)
        close = on_white(self.close)
        tcp = d.site("tcp").xpos.copy()
        rim = g.bearing_radius * 1.1
        arc = np.radians(np.linspace(-150.0, -30.0, 24))  # the front of the bearing
        ring = tcp + np.column_stack(
            [rim * np.cos(arc), rim * np.sin(arc), np.full(arc.size, g.bearing_height * 0.5)]
        )
        twist_px = project(ring, list(self.close.scene.camera), WIDTH, HEIGHT)
        hole = np.array([*self.robot.hole_offset, 0.0])
        self.top.update_scene(d, camera=top_camera(hole, TOP_DISTANCE_M + g.bearing_height))
        top = self.top.render().copy()
        eyes = list(self.top.scene.camera)
        face = np.array([tcp[0], tcp[1], 0.0])  # the bearing's axis at the plate's face
        along_x = np.array([1.0, 0.0, 0.0])
        pts = np.array(
            [hole, hole + g.hole_radius * along_x, face, face + g.bearing_radius * along_x]
        )
        px = project(pts, eyes, TOP_SIZE, TOP_SIZE)
        return Snapshot(
            close=close,
            top=top,
            height_mm=1000 * float(d.qpos[2]),
            seated=self.robot.seated(),
            offset_mm=1000 * float(np.hypot(*(tcp[:2] - hole[:2]))),
            hole_px=px[:2],
            bearing_px=px[2:],
            twist_px=twist_px,
        )


def capture(params: Mapping[str, Any]) -> dict[str, Snapshot]:
    """The six states of the seeded scripted run (`preempt.sim.states.scripted_states`)."""
    cfg = sim_config(params)
    seed = int(config.section(dict(params), "seed"))
    robot = SimRobot(cfg, seed=seed, hole_offset=(0.0, 0.0))
    camera = _Camera(robot, cfg)
    try:
        return {
            state: camera.snap(view)
            for state, view in scripted_states(robot, cfg, seed, CAPTURED_OFFSET_M, FAILED_OFFSET_M)
        }
    finally:
        camera.close_all()


def _letter(ax: Any, letter: str, style: Style) -> None:
    """A panel's letter, bold in a white box at its top left."""
    ax.text(
        0.02,
        0.96,
        letter,
        transform=ax.transAxes,
        fontsize=style.large_font + 1,
        fontweight="bold",
        va="top",
        ha="left",
        bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.85, "pad": 1.5},
    )


def _top_view(
    ax: Any, letter: str, shot: Snapshot, style: Style, start_mm: float | None = None
) -> None:
    """A state's top view: both rims where they are, their centres, the offset, the height;
    with `start_mm`, the offset at contact beside it (the failure: its twists did not pull
    the bearing further off)."""
    ax.imshow(shot.top, interpolation="antialiased")
    ax.set_axis_off()
    for (centre, edge), colour, ls in (
        (shot.hole_px, HOLE_COLOUR, (0, (3, 2))),
        (shot.bearing_px, BEARING_COLOUR, "-"),
    ):
        radius = float(np.hypot(*(edge - centre)))
        ax.add_patch(Circle(tuple(centre), radius, fill=False, ec=colour, lw=1.0, ls=ls))
        ax.plot(*centre, marker="+", color=colour, ms=5, mew=1.0)
    _letter(ax, f"{letter}′", style)
    where = "seated" if shot.seated else f"{shot.height_mm:.1f} mm above its seat"
    moved = "" if start_mm is None else f" ({start_mm:.1f} at contact)"
    ax.set_title(
        f"from above: {shot.offset_mm:.1f} mm off{moved},\nbearing {where}",
        loc="left",
        fontsize=style.small_font,
    )


def _twist_arrow(ax: Any, shot: Snapshot, twist_deg: float, style: Style) -> None:
    """An arrow around the bearing: the twist (a plain ring's rotation does not show)."""
    pts = shot.twist_px
    ax.plot(pts[:-2, 0], pts[:-2, 1], color=OKABE_ITO["blue"], lw=1.5)
    ax.add_patch(
        FancyArrowPatch(
            tuple(pts[-3]),
            tuple(pts[-1]),
            arrowstyle="-|>",
            mutation_scale=8,
            color=OKABE_ITO["blue"],
            lw=1.5,
        )
    )
    ax.text(
        *pts[len(pts) // 2] + (0, 14),
        f"twist ±{twist_deg:g}°",
        color=OKABE_ITO["blue"],
        ha="center",
        va="top",
        fontsize=style.small_font,
        bbox={"fc": "white", "ec": "none", "alpha": 0.85, "pad": 0.6},
    )


def layout(
    shots: Mapping[str, Snapshot], texts: list[str], twist_deg: float, out: Path, style: Style
) -> dict[str, Path]:
    """The six states 2 x 3 at double-column width, under them the top views from contact on.

    The close views are cropped to their upper `CROP` (the rest is empty plate).
    """
    fig = style.print_figure("double", 5.6)[0]
    fig.clf()
    upper, lower = fig.subfigures(2, 1, height_ratios=[2.35, 1.0])
    axes = upper.subplots(2, 3)
    for ax, (letter, state, _), text in zip(axes.flat, PANELS, texts, strict=True):
        shot = shots[state]
        ax.imshow(shot.close[: int(CROP * shot.close.shape[0])], interpolation="antialiased")
        ax.set_axis_off()
        _letter(ax, letter, style)
        ax.set_title(text, fontsize=style.small_font, loc="left")
        if state == "twist":
            _twist_arrow(ax, shot, twist_deg, style)
    legend = [
        Line2D([], [], color=HOLE_COLOUR, ls=(0, (3, 2)), lw=1.0, marker="+", label="hole rim"),
        Line2D([], [], color=BEARING_COLOUR, lw=1.0, marker="+", label="bearing rim"),
    ]
    letters = dict((state, letter) for letter, state, _ in PANELS)
    for ax, state in zip(lower.subplots(1, len(INSET_STATES)), INSET_STATES, strict=True):
        start = 1000 * float(np.hypot(*FAILED_OFFSET_M)) if state == "failed" else None
        _top_view(ax, letters[state], shots[state], style, start)
    lower.legend(handles=legend, loc="outside right center", frameon=False)
    fig.suptitle(
        "MuJoCo simulation renderings (not photographs) of the twist insertion",
        x=0.0,
        ha="left",
        fontsize=style.font_size,
    )
    return save_figure(fig, out, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig1_sequence`: render the six states and lay them out."""
    del name, inputs  # one figure, no file inputs
    cfg = sim_config(params)
    return layout(capture(params), captions(cfg), cfg.skill.twist_deg, out, style)
