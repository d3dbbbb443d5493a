"""Fig. 1: the assembly sequence, rendered offscreen from the MuJoCo cell (`preempt.sim`).

The paper's Fig. 1 is a photo series of the real cell: the bearing presented and picked
up (A, B), brought to the plate (C), the hole located by force and torque (D), the
insertion completed (E), and a failure (F). The simulator has no jig and no pick, so
its six characteristic states stand in, in the same order and with the same letters:
A the cell, bearing above the hole; B approach; C first contact on the plate; D the
twist search; E seated (success); F a failed attempt with the hole 3 mm off (more than
the chamfer can capture), still on the plate after its twist iterations.

The frames come from `preempt.sim.render.render_states` (seeded, scripted attempts, so
the figure is the same every run); this module only lays them out and labels them.
Inputs: none (params `sim`, `seed`). Rendering needs MUJOCO_GL=egl (or osmesa); without
an offscreen OpenGL context `RenderUnavailableError` says how to get one.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib.image
import numpy as np

from preempt import config
from preempt.figures.style import Style, save_figure
from preempt.sim.config import SimConfig
from preempt.sim.render import render_states

__all__ = ["CAPTURED_OFFSET_M", "FAILED_OFFSET_M", "PANELS", "captions", "draw", "layout"]

#: hole offsets (m) of the scripted attempts: captured by the chamfer / beyond it
CAPTURED_OFFSET_M = (0.0008, 0.0)
FAILED_OFFSET_M = (0.003, 0.0)
#: (letter, state of `preempt.sim.render.STATES`, caption line)
PANELS = (
    ("A", "setup", "the cell: bearing in the gripper,\nabove the hole plate"),
    ("B", "approach", "approach: bearing held\nabove the hole"),
    ("C", "contact", "contact: the descent stops on\nthe plate (hole {captured_mm:g} mm off)"),
    ("D", "twist", "search: twist ({twist_deg:g}°, alternating)\nlocates the hole"),
    ("E", "seated", "insertion complete:\nthe bearing is seated"),
    (
        "F",
        "failed",
        "failure: hole {failed_mm:g} mm off, the bearing\n"
        "stays on the plate after {iterations} twists",
    ),
)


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


def render_frames(params: Mapping[str, Any], width: int, height: int) -> dict[str, np.ndarray]:
    """The six states as RGB arrays (height, width, 3), from the simulator's renderer."""
    cfg = sim_config(params)
    seed = int(config.section(dict(params), "seed"))
    with tempfile.TemporaryDirectory(prefix="preempt_fig1_") as tmp:
        paths = render_states(
            Path(tmp),
            cfg,
            width=width,
            height=height,
            seed=seed,
            captured_offset=CAPTURED_OFFSET_M,
            failed_offset=FAILED_OFFSET_M,
        )
        return {k: matplotlib.image.imread(p)[..., :3].copy() for k, p in paths.items()}


def layout(
    frames: Mapping[str, np.ndarray], texts: list[str], out: Path, style: Style
) -> dict[str, Path]:
    """Lay the frames out 2 x 3 with the paper's letters and a caption each."""
    fig, axes = style.figure(nrows=2, ncols=3, figsize=(11.0, 7.0))
    for ax, (letter, state, _), text in zip(axes.flat, PANELS, texts, strict=True):
        ax.imshow(frames[state], interpolation="antialiased")
        ax.set_axis_off()
        ax.text(
            0.02,
            0.97,
            letter,
            transform=ax.transAxes,
            fontsize=style.font_size + 6,
            fontweight="bold",
            va="top",
            ha="left",
            color="black",
            bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.85, "pad": 2},
        )
        ax.set_title(text, fontsize=style.font_size, loc="left")
    fig.suptitle(
        "Twist insertion in the simulated cell (MuJoCo, offscreen render)",
        x=0.01,
        ha="left",
        fontsize=style.font_size + 1,
    )
    fig.tight_layout()
    return save_figure(fig, out, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig1_sequence`: render the six states and lay them out."""
    del name, inputs  # one figure, no file inputs
    frames = render_frames(params, width=640, height=480)
    return layout(frames, captions(sim_config(params)), out, style)
