"""A scripted twist-insert attempt, without the behaviour tree (for calibration and tests).

Why a script beside the tree: calibrating the hole's capture radius needs hundreds of
attempts, and the outcome is set by the physics, not by the tree's control flow. The
script issues the same commands the tree's skill does (paper, "Twist Insert BT Skill"):
move above the hole, descend until contact, then up to N iterations of {twist by a fixed
angle with alternating direction, lift 1 mm, push down, check "At Z"}. It drives the
robot through the non-blocking interface only, one tick (`sim.sensor.sample_period_s`)
at a time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from preempt.bt.robot import MotionState, Pose, Robot
from preempt.sim.config import SkillConfig

__all__ = ["AttemptResult", "run_scripted_attempt", "wait"]


@dataclass(frozen=True)
class AttemptResult:
    """Outcome of one scripted attempt: success = "At Z" held after some iteration."""

    success: bool
    iterations: int  # loop iterations run (0 if the descent failed)
    duration_s: float  # robot time from the first command to the end
    descent_state: MotionState


def wait(robot: Robot, tick: float, timeout: float) -> MotionState:
    """Advance one tick at a time until the last command has finished (or `timeout`)."""
    t_end = robot.now() + timeout
    state = robot.motion_state()
    while state is MotionState.MOVING and robot.now() < t_end:
        robot.advance(tick)
        state = robot.motion_state()
    return state


def _press_down(
    robot: Robot, bottom: float, speed: float, skill: SkillConfig, tick: float, timeout: float
) -> MotionState:
    """Move straight down towards `bottom`, stopping at the contact force (descend, push)."""
    here = robot.pose()
    robot.move_to(here.translated(dz=bottom - here.z), speed=speed, stop_force=skill.contact_force)
    return wait(robot, tick, timeout)


def run_scripted_attempt(
    robot: Robot, skill: SkillConfig, tick: float, hole: Pose | None = None
) -> AttemptResult:
    """Run one attempt on `robot` (already reset) and report whether it seated.

    `tick` is how often the skill polls the robot (`sim.sensor.sample_period_s`, the
    behaviour tree's tick too).
    """
    hole = hole if hole is not None else Pose(0.0, 0.0, 0.0)
    t0 = robot.now()
    bottom = hole.z - skill.overshoot
    timeout = 30.0
    robot.move_to(hole.translated(dz=skill.approach_height), speed=skill.approach_speed)
    wait(robot, tick, timeout)
    descent = _press_down(robot, bottom, skill.descend_speed, skill, tick, timeout)
    if descent is not MotionState.CONTACT:
        return AttemptResult(False, 0, robot.now() - t0, descent)
    angle = math.radians(skill.twist_deg)
    for i in range(skill.iterations):
        sign = 1.0 if i % 2 == 0 else -1.0
        robot.twist(sign * angle, speed=skill.twist_speed)
        wait(robot, tick, timeout)
        robot.move_to(robot.pose().translated(dz=skill.lift), speed=skill.lift_speed)
        wait(robot, tick, timeout)
        _press_down(robot, bottom, skill.push_speed, skill, tick, timeout)
        if abs(robot.pose().z - hole.z) <= skill.at_z_tolerance:
            return AttemptResult(True, i + 1, robot.now() - t0, descent)
    return AttemptResult(False, skill.iterations, robot.now() - t0, descent)
