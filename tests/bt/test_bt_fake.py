"""The fake robot's kinematics and contact model, and the scripted classifier."""

from __future__ import annotations

import math

import numpy as np
import pytest

from preempt.bt import FakeRobot, MotionState, Pose, ScriptedClassifier


def run_until_done(robot: FakeRobot, dt: float = 0.01, limit: int = 10_000) -> int:
    for steps in range(limit):
        if robot.motion_state() is not MotionState.MOVING:
            return steps
        robot.advance(dt)
    raise AssertionError("motion did not end")


def test_linear_move_takes_distance_over_speed() -> None:
    robot = FakeRobot(start=Pose(0.0, 0.0, 0.1))
    robot.move_to(Pose(0.0, 0.0, 0.05), speed=0.01)  # 5 cm at 1 cm/s
    steps = run_until_done(robot)
    assert robot.motion_state() is MotionState.REACHED
    assert steps * 0.01 == pytest.approx(5.0, abs=0.011)
    assert robot.pose().z == pytest.approx(0.05)
    assert robot.now() == pytest.approx(steps * 0.01)


def test_guarded_move_stops_in_contact_and_unguarded_faults() -> None:
    robot = FakeRobot(start=Pose(0.0, 0.0, 0.02), contact_z=0.01, contact_force=8.0)
    robot.move_to(Pose(0.0, 0.0, 0.0), speed=0.01, stop_force=5.0)
    run_until_done(robot)
    assert robot.motion_state() is MotionState.CONTACT
    assert robot.pose().z == pytest.approx(0.01)
    assert robot.wrench()[2] == pytest.approx(-8.0)
    robot.move_to(Pose(0.0, 0.0, 0.02), speed=0.01)
    run_until_done(robot)
    assert robot.wrench()[2] == 0.0
    robot.move_to(Pose(0.0, 0.0, 0.0), speed=0.01)  # no guard: a protective stop
    run_until_done(robot)
    assert robot.motion_state() is MotionState.FAULT
    # a guard above the force the contact produces does not trigger: also a fault
    robot.move_to(Pose(0.0, 0.0, 0.02), speed=0.01)
    run_until_done(robot)
    robot.move_to(Pose(0.0, 0.0, 0.0), speed=0.01, stop_force=20.0)
    run_until_done(robot)
    assert robot.motion_state() is MotionState.FAULT


def test_twists_seat_the_part_after_the_scripted_count() -> None:
    robot = FakeRobot(start=Pose(0.0, 0.0, 0.01), contact_z=0.01, seat_after_twists=2)
    for i in range(2):
        assert robot.floor() == pytest.approx(0.01)
        robot.twist(0.2 * (-1) ** i, speed=1.0)
        robot.advance(0.1)
        assert robot.wrench()[5] == pytest.approx(math.copysign(robot.twist_torque, (-1) ** i))
        run_until_done(robot)
    assert robot.seated and robot.floor() == robot.seated_z
    assert robot.pose().rz == pytest.approx(0.0)


def test_stop_cancels_a_motion_and_is_logged() -> None:
    robot = FakeRobot(start=Pose(0.0, 0.0, 0.1))
    robot.move_to(Pose(0.0, 0.0, 0.0), speed=0.01)
    robot.advance(0.5)
    robot.stop()
    z = robot.pose().z
    robot.advance(0.5)
    assert robot.pose().z == z and robot.motion_state() is MotionState.IDLE
    assert [c.kind for c in robot.commands] == ["move_to", "stop"]


def test_noise_is_seeded_and_stream_replays() -> None:
    a, b = FakeRobot(noise_sd=1.0, seed=4), FakeRobot(noise_sd=1.0, seed=4)
    for robot in (a, b):
        robot.advance(0.02)
    np.testing.assert_array_equal(a.wrench(), b.wrench())
    stream = np.arange(12.0).reshape(2, 6)
    robot = FakeRobot(wrench_stream=stream)
    np.testing.assert_array_equal(robot.wrench(), stream[0])
    robot.advance(0.02)
    robot.advance(0.02)
    np.testing.assert_array_equal(robot.wrench(), stream[1])  # the last row repeats


def test_fake_refuses_bad_arguments() -> None:
    with pytest.raises(ValueError, match="seated_z"):
        FakeRobot(contact_z=0.0, seated_z=0.01)
    with pytest.raises(ValueError, match="wrench_stream"):
        FakeRobot(wrench_stream=np.zeros((3, 5)))
    robot = FakeRobot()
    with pytest.raises(ValueError, match="speed"):
        robot.move_to(Pose(0, 0, 0), speed=0.0)
    with pytest.raises(ValueError, match="dt"):
        robot.advance(-1.0)


def test_scripted_classifier_follows_its_script() -> None:
    clf = ScriptedClassifier(decision="Pos", at=5, window=3)
    out = [clf.push(np.zeros(6)) for _ in range(7)]
    assert out == [None, None, None, None, None, "Pos", "Pos"]
    assert clf.last_output == (1.0, 0.0)
    clf.reset()
    assert clf.push(np.zeros(6)) is None and clf.last_output is None
    with pytest.raises(ValueError, match="at"):
        ScriptedClassifier(at=1, window=3)
    with pytest.raises(ValueError, match="shape"):
        clf.push(np.zeros(3))
