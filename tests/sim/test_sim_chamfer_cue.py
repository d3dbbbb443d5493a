"""The contact cue: a bearing caught on the chamfer lets go, one on the plate presses on.

Measured on the real training attempts (docs/dataset.md): from 0.5 s after first
contact, successes show F_z ~ -0.5 N (the bearing has slipped into the hole's mouth
while the robot holds its stopped set point) and failures keep pressing at 15-21 N.
These tests pin the contact mechanics that give the simulator the same contrast.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from preempt.bt.robot import MotionState, Pose
from preempt.sim.attempt import wait
from preempt.sim.config import SimConfig
from preempt.sim.robot import SimRobot

CFG = SimConfig()
SK = CFG.skill
#: a hole offset at which the bearing's rim lands on the chamfer, 70 % of the way out
ON_CHAMFER = CFG.geometry.clearance + 0.7 * CFG.geometry.chamfer


@pytest.fixture(scope="module")
def robot() -> SimRobot:
    return SimRobot(CFG)


def _descend_and_twist(robot: SimRobot, offset_m: float, angle: float, seed: int = 0) -> float:
    """Guarded descent as the skill does it, then one twist; returns the contact time."""
    robot.reset(seed, hole_offset=(offset_m * math.cos(angle), offset_m * math.sin(angle)))
    robot.move_to(Pose(0.0, 0.0, SK.approach_height), speed=SK.approach_speed)
    wait(robot, 0.02, 10.0)
    bottom = Pose(0.0, 0.0, -SK.overshoot)
    robot.move_to(bottom, speed=SK.descend_speed, stop_force=SK.contact_force)
    assert wait(robot, 0.02, 30.0) is MotionState.CONTACT
    t_contact = robot.now()
    robot.twist(math.radians(SK.twist_deg), speed=SK.twist_speed)
    wait(robot, 0.02, 30.0)
    return t_contact


def _last_second(robot: SimRobot) -> np.ndarray:
    true = robot.true_samples()
    return true[true[:, 0] >= robot.now() - 1.0, 1:].mean(axis=0)


@pytest.mark.parametrize("angle", [0.3, 1.0, 2.5, 4.4])
def test_bearing_on_the_chamfer_slips_into_the_mouth_and_lets_go(
    robot: SimRobot, angle: float
) -> None:
    g = CFG.geometry
    offset = ON_CHAMFER
    t_contact = _descend_and_twist(robot, offset, angle)
    # the descent stopped at the plate (within the chamfer's depth), not at the floor
    assert t_contact < 8.0
    w = _last_second(robot)
    # after the twist the bearing is in the hole's mouth, held by the stopped drive:
    # F_z has relaxed from the guard force to a fraction of it
    assert abs(w[2]) < 0.3 * SK.contact_force
    assert robot.pose().z < g.hole_depth - 1e-3
    # it leans on the wall: the lateral drive pulls it towards the nominal hole with
    # about kp_xy * (offset - clearance), well above the sensor noise (0.3-0.5 N)
    lateral = math.hypot(w[0], w[1])
    expected = CFG.drive.kp_xy * (offset - g.clearance)
    assert 0.5 * expected < lateral < 1.5 * expected
    assert lateral > 4 * max(CFG.sensor.noise_sd[:2])


@pytest.mark.parametrize("angle", [0.0, 2.0, 4.0])
def test_bearing_on_the_plate_keeps_pressing(robot: SimRobot, angle: float) -> None:
    _descend_and_twist(robot, 0.003, angle)
    w = _last_second(robot)
    assert w[2] < -0.8 * SK.contact_force  # still at the guard force after the twist
    assert robot.pose().z == pytest.approx(CFG.geometry.hole_depth, abs=3e-4)


def test_the_contrast_is_visible_through_the_sensor_noise(robot: SimRobot) -> None:
    """Noisy samples 1-6 s after contact: |mean F_z| on the chamfer << on the plate."""
    levels = []
    for offset in (ON_CHAMFER, 0.003):
        t_contact = _descend_and_twist(robot, offset, 2.5, seed=3)
        s = robot.samples()
        sel = (s[:, 0] >= t_contact + 1.0) & (s[:, 0] < t_contact + 6.0)
        levels.append(abs(s[sel, 3].mean()))
    chamfer, plate = levels
    assert plate > 3 * chamfer + 3.0
