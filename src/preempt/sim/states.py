"""The scripted run behind the figures' renders: the cell's six characteristic states.

Why a generator: a figure needs the same few states every time (a seeded scripted run:
a captured offset for contact, twist and seated, a failed one beyond the chamfer), but
each figure renders them its own way. `scripted_states` drives the robot and yields the
name of each state (and the scene camera that shows it best) when the robot is in it;
the caller renders, then the run goes on: `preempt.sim.render.render_states` writes
plain PNGs, `preempt.figures.sequence` draws Fig. 1.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterator

from preempt.bt.robot import MotionState, Pose
from preempt.sim.attempt import run_scripted_attempt, wait
from preempt.sim.config import SimConfig
from preempt.sim.robot import SimRobot

__all__ = ["STATES", "scripted_states"]

log = logging.getLogger(__name__)

STATES = ("setup", "approach", "contact", "twist", "seated", "failed")


def scripted_states(
    robot: SimRobot,
    cfg: SimConfig,
    seed: int,
    captured_offset: tuple[float, float],
    failed_offset: tuple[float, float],
) -> Iterator[tuple[str, str]]:
    """Yield (state, camera) for each of STATES, with `robot` in that state."""
    sk, tick = cfg.skill, cfg.sensor.sample_period_s
    yield "setup", "side"
    robot.move_to(Pose(0.0, 0.0, sk.approach_height), speed=sk.approach_speed)
    wait(robot, tick, 10.0)
    yield "approach", "close"
    robot.reset(seed, hole_offset=captured_offset)
    robot.move_to(Pose(0.0, 0.0, sk.approach_height), speed=sk.approach_speed)
    wait(robot, tick, 10.0)
    here = robot.pose()
    robot.move_to(
        here.translated(dz=-sk.overshoot - here.z),
        speed=sk.descend_speed,
        stop_force=sk.contact_force,
    )
    wait(robot, tick, 30.0)
    yield "contact", "close"
    robot.twist(math.radians(sk.twist_deg), speed=sk.twist_speed)
    robot.advance(math.radians(sk.twist_deg) / sk.twist_speed / 2)
    yield "twist", "close"
    if robot.motion_state() is MotionState.MOVING:
        wait(robot, tick, 10.0)
    if not run_scripted_attempt(robot, sk, tick).success:
        log.warning("render: the captured offset %s did not seat", captured_offset)
    yield "seated", "close"
    robot.reset(seed, hole_offset=failed_offset)
    if run_scripted_attempt(robot, sk, tick).success:
        log.warning("render: the failed offset %s seated", failed_offset)
    yield "failed", "close"
