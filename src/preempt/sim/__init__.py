"""MuJoCo simulation of the paper's bearing twist-insertion cell.

`preempt.sim.robot.SimRobot` implements `preempt.bt.robot.Robot`: a plate with a
chamfered 36 mm hole (a ring of convex prisms), a 36 mm bearing in a gripper on a
compliant, force-limited x/y/z/rz drive, and a 6-axis F/T sensor sampled every
`sim.sensor.sample_period_s` with project-side noise. `preempt.sim.attempt` runs the
twist-insert skill without the tree (calibration), `preempt.sim.calibrate` measures
success against lateral pose noise, `preempt.sim.collect` runs the behaviour tree into
dataset CSVs, `preempt.sim.closed_loop` runs both policies with a detector, and
`preempt.sim.render` draws PNGs.

MuJoCo picks its OpenGL backend when first imported, so headless EGL is selected here
(unless MUJOCO_GL is already set), before any submodule imports MuJoCo: rendering then
needs no display.
"""

from __future__ import annotations

import logging
import os

os.environ.setdefault("MUJOCO_GL", "egl")
# PyOpenGL (loaded by MuJoCo's EGL backend) logs an INFO line about a missing accelerator
logging.getLogger("OpenGL").setLevel(logging.WARNING)
