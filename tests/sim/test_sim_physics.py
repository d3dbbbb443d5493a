"""The simulated cell: outcomes, sensor conventions, determinism, force limit."""

from __future__ import annotations

import math
import tarfile

import mujoco
import numpy as np
import pytest

from preempt.bt.robot import MotionState, Pose, Robot
from preempt.sim.attempt import run_scripted_attempt, wait
from preempt.sim.config import SimConfig
from preempt.sim.robot import SimRobot
from preempt.sim.scene import ring_segment_vertices

CFG = SimConfig()


@pytest.fixture(scope="module")
def robot() -> SimRobot:
    return SimRobot(CFG)


def test_implements_the_robot_protocol(robot: SimRobot) -> None:
    assert isinstance(robot, Robot)
    assert robot.now() == 0.0
    assert robot.motion_state() is MotionState.IDLE
    assert robot.wrench().shape == (6,)


def test_ring_inscribed_radius_is_the_hole_radius() -> None:
    g = CFG.geometry
    v = ring_segment_vertices(CFG, 0)
    inner = v[np.isclose(v[:, 2], 0.0)]
    # the chord's midpoint (angle 0) lies on the hole circle; its ends lie outside it
    mid = inner[np.argmin(inner[:, 0])]
    assert mid[0] == pytest.approx(g.hole_radius, rel=1e-9)
    top = v[np.isclose(v[:, 2], g.hole_depth)]
    assert top[:, 0].min() == pytest.approx(g.hole_radius + g.chamfer, rel=1e-9)


@pytest.mark.slow  # over ~7 s: make test runs it, make check does not
def test_noise_free_attempts_succeed(robot: SimRobot) -> None:
    # no pose noise: only the sensor noise (and so the guarded stops) differs per seed
    successes = 0
    for seed in range(20):
        robot.reset(seed, hole_offset=(0.0, 0.0))
        result = run_scripted_attempt(robot, CFG.skill, CFG.sensor.sample_period_s)
        successes += result.success
        assert result.success == robot.seated()
    assert successes >= 19


@pytest.mark.parametrize("angle", [0.0, math.pi / 2, 1.25 * math.pi])
def test_three_mm_offsets_fail(robot: SimRobot, angle: float) -> None:
    robot.reset(0, hole_offset=(0.003 * math.cos(angle), 0.003 * math.sin(angle)))
    result = run_scripted_attempt(robot, CFG.skill, CFG.sensor.sample_period_s)
    assert not result.success
    assert result.iterations == CFG.skill.iterations
    # the bearing rests on the plate's top face, not in the hole
    assert robot.pose().z == pytest.approx(CFG.geometry.hole_depth, abs=2e-4)


def _press_on_plate(robot: SimRobot, seed: int = 0) -> None:
    robot.reset(seed, hole_offset=(0.003, 0.0))
    robot.move_to(Pose(0.0, 0.0, -0.002), speed=0.005, stop_force=5.0)
    assert wait(robot, 0.02, 10.0) is MotionState.CONTACT


def test_pressing_down_gives_negative_fz(robot: SimRobot) -> None:
    _press_on_plate(robot)
    true = robot.true_wrench()
    assert true[2] < -4.0  # the real data's sign at contact (see the mirror test below)
    assert abs(true[2]) > 5 * max(abs(true[0]), abs(true[1]))
    assert np.linalg.norm(robot.wrench()[:3]) >= 5.0  # the guarded stop saw the force


def test_sensor_frame_and_lever_from_a_known_force(robot: SimRobot) -> None:
    """A known world force at the TCP reads as F_s = (Fx, -Fy, -Fz), T = r x F."""
    robot.reset(0, hole_offset=(0.0, 0.0))
    force = np.array([2.0, -3.0, 4.0])
    body = robot.model.body("gripper").id
    d = robot.data
    com = d.xipos[body].copy()
    tcp = d.site("tcp").xpos.copy()
    d.xfrc_applied[body, :3] = force
    d.xfrc_applied[body, 3:] = np.cross(tcp - com, force)  # the force acts at the TCP
    robot.advance(1.0)
    d.xfrc_applied[:] = 0.0
    lever = CFG.geometry.sensor_to_tip
    w = robot.true_wrench()
    np.testing.assert_allclose(w[:3], [2.0, 3.0, -4.0], atol=0.02)
    # T_x = -L F_y(sensor), T_y = +L F_x(sensor), as in the real data
    np.testing.assert_allclose(w[3:], [-lever * w[1], lever * w[0], 0.0], atol=0.005)


def test_real_data_has_the_same_signs(mirror) -> None:  # type: ignore[no-untyped-def]
    """On real training attempts: F_z < 0 at contact, T_y ~ +L F_x, T_x ~ -L F_y."""
    archive = next(mirror.glob("*.tar.gz"))
    rows = []
    with tarfile.open(archive, "r:gz") as tar:
        for member in tar:
            if "/Twist-Training/" in member.name and member.name.endswith(".csv"):
                fh = tar.extractfile(member)
                assert fh is not None
                values = np.loadtxt(fh, delimiter=",", usecols=range(1, 7))
                rows.append(values)
                if len(rows) == 15:
                    break
    data = np.vstack(rows)
    contact = data[np.linalg.norm(data[:, :3], axis=1) > 3.0]
    assert np.mean(contact[:, 2] < 0) > 0.7
    slope_ty = np.polyfit(contact[:, 0], contact[:, 4], 1)[0]
    slope_tx = np.polyfit(contact[:, 1], contact[:, 3], 1)[0]
    lever = CFG.geometry.sensor_to_tip
    assert slope_ty == pytest.approx(lever, rel=0.35)
    assert slope_tx == pytest.approx(-lever, rel=0.35)


def test_same_seed_same_wrench_stream(robot: SimRobot) -> None:
    streams = []
    for _ in range(2):
        robot.reset(7)
        run_scripted_attempt(robot, CFG.skill, CFG.sensor.sample_period_s)
        streams.append(robot.samples())
    np.testing.assert_array_equal(streams[0], streams[1])
    robot.reset(8)
    run_scripted_attempt(robot, CFG.skill, CFG.sensor.sample_period_s)
    other = robot.samples()
    n = min(len(other), len(streams[0]))
    assert not np.array_equal(other[:n, 1:], streams[0][:n, 1:])


def test_samples_at_50_hz(robot: SimRobot) -> None:
    robot.reset(0)
    robot.advance(1.0)
    times = robot.samples()[:, 0]
    assert len(times) == 51
    np.testing.assert_allclose(np.diff(times), CFG.sensor.sample_period_s, atol=1e-12)


def test_force_limit_holds(robot: SimRobot) -> None:
    """An unguarded move 20 mm into the plate presses with at most force_z, then faults."""
    robot.reset(0, hole_offset=(0.003, 0.0))
    robot.move_to(Pose(0.0, 0.0, -0.02), speed=0.02)
    peak = 0.0
    state = MotionState.MOVING
    while state is MotionState.MOVING and robot.now() < 10.0:
        robot.advance(0.02)
        peak = max(peak, -robot.true_wrench()[2])
        state = robot.motion_state()
    limit = CFG.drive.force_z
    assert state is MotionState.FAULT
    assert limit * 0.9 < peak <= limit * 1.05  # it reaches the limit, and no more
    assert robot.pose().z > CFG.geometry.hole_depth - 5e-4  # not forced through the plate
    robot.advance(0.1)  # a protective stop holds the pose: the drive stops pushing
    assert robot.data.actuator_force[2] == pytest.approx(0.0, abs=1.0)


def test_lateral_drive_is_compliant_and_limited() -> None:
    cfg = SimConfig()
    robot = SimRobot(cfg, hole_offset=(0.0, 0.0))
    robot.move_to(Pose(0.1, 0.0, 0.02), speed=0.5)  # far beyond what the limit allows fast
    robot.advance(0.02)
    assert np.all(np.abs(robot.data.actuator_force[:2]) <= cfg.drive.force_xy + 1e-9)
    assert mujoco.mj_name2id(robot.model, mujoco.mjtObj.mjOBJ_ACTUATOR, "a_x") == 0


def test_bad_arguments_are_rejected(robot: SimRobot) -> None:
    with pytest.raises(ValueError, match="speed"):
        robot.move_to(Pose(0, 0, 0.02), speed=0.0)
    with pytest.raises(ValueError, match="dt"):
        robot.advance(0.0)
    with pytest.raises(ValueError, match="hole_offset"):
        robot.reset(0, hole_offset=(0.0, float("nan")))
