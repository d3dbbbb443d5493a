"""MuJoCo simulation of the paper's bearing twist-insertion cell.

`SimRobot` implements `preempt.bt.robot.Robot`: a plate with a chamfered 36 mm hole
(a ring of convex prisms), a 36 mm bearing in a gripper on a compliant, force-limited
x/y/z/rz drive, and a 6-axis F/T sensor sampled at 50 Hz with project-side noise.
`run_scripted_attempt` runs the twist-insert skill without the tree (calibration);
`calibrate` measures success against lateral pose noise; `render_states` draws PNGs.

MuJoCo picks its OpenGL backend when first imported, so headless EGL is selected here
(unless MUJOCO_GL is already set): rendering then needs no display. The public
names are imported lazily, so the CLI's --help does not load MuJoCo.
"""

from __future__ import annotations

import logging
import os
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")
# PyOpenGL (loaded by MuJoCo's EGL backend) logs an INFO line about a missing accelerator
logging.getLogger("OpenGL").setLevel(logging.WARNING)


__all__ = ["AttemptResult", "SimConfig", "SimRobot", "run_scripted_attempt"]

_LAZY = {
    "AttemptResult": "preempt.sim.attempt",
    "run_scripted_attempt": "preempt.sim.attempt",
    "SimConfig": "preempt.sim.config",
    "SimRobot": "preempt.sim.robot",
}


def __getattr__(name: str) -> Any:
    """Import on first use, so `preempt --help` does not load MuJoCo."""
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'preempt.sim' has no attribute {name!r}")
