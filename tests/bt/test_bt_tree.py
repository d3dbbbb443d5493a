"""The twist-insert PBT on the fake robot: tick order, loop exits, preemption, timeouts."""

from __future__ import annotations

import math
import time

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from preempt.bt import (
    DEFAULT_PERIOD_S,
    Classifier,
    FakeRobot,
    Pose,
    Robot,
    ScriptedClassifier,
    TwistInsertParams,
    build_tree,
    run_attempt,
)
from preempt.bt.behaviours import RobotClockTimeout
from preempt.bt.fake import Command

ITERATION_LEAVES = ["Twist sign", "Twist angle", "Twist", "Lift 1 mm", "Push down", "At Z"]
NEVER = ScriptedClassifier(at=None, window=50)
PARAMS = TwistInsertParams()


def phases(commands: list[Command], params: TwistInsertParams = PARAMS) -> list[str]:
    """Name each robot command by what it does, from its arguments alone."""
    names = []
    above_z = params.hole.z + params.approach_height
    for c in commands:
        if c.kind == "twist":
            names.append("twist+" if c.angle > 0 else "twist-")
        elif c.kind == "stop":
            names.append("stop")
        elif c.stop_force is None and math.isclose(c.target.z, above_z):
            names.append("above")
        elif c.stop_force is None:
            names.append("lift")
        elif names and names[-1] == "above":
            names.append("descend")
        else:
            names.append("push")
    return names


def iteration_events(events: list[tuple[float, str, str]]) -> list[list[tuple[str, str]]]:
    """Split the leaf events into loop iterations (each starts with "Twist sign")."""
    out: list[list[tuple[str, str]]] = []
    for _, name, status in events:
        if name == "Twist sign":
            out.append([])
        if out:
            out[-1].append((name, status))
    return out


def test_fakes_satisfy_the_protocols() -> None:
    assert isinstance(FakeRobot(), Robot)
    assert isinstance(ScriptedClassifier(), Classifier)


@pytest.mark.parametrize("k", [1, 2, 3, 4, 5, 6])
def test_success_on_iteration_k_exits_the_loop(k: int) -> None:
    robot = FakeRobot(seat_after_twists=k)
    record = run_attempt(robot, NEVER)
    assert record.outcome == "success" and record.reason == "seated"
    assert record.iterations == k
    expected = ["above", "descend"]
    for i in range(k):
        expected += ["twist+" if i % 2 == 0 else "twist-", "lift", "push"]
    assert phases(robot.commands) == expected  # nothing after the seating push
    iterations = iteration_events(record.events)
    assert len(iterations) == k
    for i, it in enumerate(iterations):
        at_z = "SUCCESS" if i == k - 1 else "FAILURE"
        # physical actions always succeed; only "At Z" decides
        assert it == [(n, "SUCCESS") for n in ITERATION_LEAVES[:-1]] + [("At Z", at_z)]
    assert [name for _, name, _ in record.events[:2]] == ["Move above hole", "Descend to contact"]
    assert robot.pose().z == pytest.approx(PARAMS.hole.z)
    assert record.label == 1


def test_twists_alternate_with_the_configured_angle() -> None:
    robot = FakeRobot(seat_after_twists=None)
    run_attempt(robot, NEVER, TwistInsertParams(twist_deg=10.0))
    angles = [c.angle for c in robot.commands if c.kind == "twist"]
    assert angles == pytest.approx([math.radians(10.0) * (-1) ** i for i in range(6)])
    assert robot.pose().rz == pytest.approx(0.0, abs=1e-12)  # six alternating twists cancel


@pytest.mark.parametrize(("n", "seat"), [(6, None), (6, 7), (3, None), (3, 4), (1, 2)])
def test_n_failed_iterations_fail_the_attempt(n: int, seat: int | None) -> None:
    robot = FakeRobot(seat_after_twists=seat)
    record = run_attempt(robot, NEVER, TwistInsertParams(iterations=n))
    assert record.outcome == "failure"
    assert record.reason == f"{n} failed iterations"
    assert record.iterations == n
    assert sum(c.kind == "twist" for c in robot.commands) == n
    assert [s for _, name, s in record.events if name == "At Z"] == ["FAILURE"] * n
    assert record.label == 0


def test_no_contact_fails_before_the_loop() -> None:
    # the part meets nothing down to the guarded move's target: the descent "reaches"
    robot = FakeRobot(contact_z=-0.01, seated_z=-0.01, seat_after_twists=None)
    record = run_attempt(robot, NEVER)
    assert record.outcome == "failure"
    assert record.reason == "Descend to contact failed"
    assert phases(robot.commands) == ["above", "descend"]


def test_neg_preempts_under_the_preemptive_policy() -> None:
    clf = ScriptedClassifier(decision="Neg", at=240, window=200)
    robot = FakeRobot(seat_after_twists=None)
    record = run_attempt(robot, clf, policy="preemptive")
    assert record.outcome == "preempted" and record.reason == "classifier Neg"
    assert record.decision == "Neg"
    # the Neg arrives on the 241st tick (push index 240), and the attempt ends on it
    assert record.decision_time == pytest.approx(240 * DEFAULT_PERIOD_S)
    assert record.end_time == pytest.approx(record.decision_time)
    assert len(record.samples["t"]) == 241
    # the running motion was cancelled, and nothing ran after the preemption
    assert robot.commands[-1].kind == "stop"
    assert robot.commands[-1].t == pytest.approx(record.end_time)
    assert robot.motion_state().value != "moving"
    # the recording logged the Neg on its last row, and nothing before the window
    decision = record.samples["decision"]
    assert decision[-1] == -1 and (decision[:-1] == 0).all()
    detector = record.samples["detector"]
    assert np.isnan(detector[:199]).all() and not np.isnan(detector[199:]).any()
    assert tuple(detector[-1]) == (0.0, 1.0)


def test_neg_is_only_recorded_under_the_reactive_policy() -> None:
    clf = ScriptedClassifier(decision="Neg", at=240, window=200)
    preempted = run_attempt(FakeRobot(seat_after_twists=None), clf, policy="preemptive")
    robot = FakeRobot(seat_after_twists=None)
    record = run_attempt(robot, clf, policy="reactive")
    assert record.outcome == "failure" and record.reason == "6 failed iterations"
    assert record.decision == "Neg"
    assert record.decision_time == pytest.approx(preempted.decision_time)
    assert record.duration_s > preempted.duration_s
    assert "stop" not in phases(robot.commands)
    decision = record.samples["decision"]
    assert (decision[240:] == -1).all() and (decision[:240] == 0).all()


def test_a_false_negative_preempts_an_attempt_that_would_succeed() -> None:
    # seated after 6 twists (~11 s); the classifier says Neg at 5 s: an FN under
    # the preemptive policy, a success (with a Neg on record) under the reactive one
    clf = ScriptedClassifier(decision="Neg", at=250, window=200)
    assert run_attempt(FakeRobot(seat_after_twists=6), clf).outcome == "preempted"
    reactive = run_attempt(FakeRobot(seat_after_twists=6), clf, policy="reactive")
    assert reactive.outcome == "success" and reactive.decision == "Neg"


def test_seating_on_the_tick_of_a_neg_is_a_success() -> None:
    last = len(run_attempt(FakeRobot(seat_after_twists=2), NEVER).samples["t"]) - 1
    clf = ScriptedClassifier(decision="Neg", at=last, window=50)
    record = run_attempt(FakeRobot(seat_after_twists=2), clf)
    assert record.decision == "Neg" and record.decision_time == pytest.approx(record.end_time)
    assert record.outcome == "success"
    early = run_attempt(FakeRobot(seat_after_twists=2), ScriptedClassifier(at=last - 1, window=50))
    assert early.outcome == "preempted"


def test_pos_never_preempts() -> None:
    clf = ScriptedClassifier(decision="Pos", at=200, window=200)
    record = run_attempt(FakeRobot(seat_after_twists=None), clf, policy="preemptive")
    assert record.outcome == "failure" and record.decision == "Pos"
    assert record.decision_time == pytest.approx(200 * DEFAULT_PERIOD_S)


def test_success_before_the_classifier_decides() -> None:
    clf = ScriptedClassifier(decision="Neg", at=10_000, window=200)
    record = run_attempt(FakeRobot(seat_after_twists=1), clf)
    assert record.outcome == "success" and record.decision is None


def test_recording_logs_one_row_per_tick_at_50_hz() -> None:
    robot = FakeRobot(seat_after_twists=None, noise_sd=0.01, seed=1)
    record = run_attempt(robot, NEVER)
    s = record.samples
    n = len(s["t"])
    assert n == round(record.duration_s / DEFAULT_PERIOD_S) + 1
    assert np.diff(s["t"]) == pytest.approx(np.full(n - 1, DEFAULT_PERIOD_S))
    assert s["wrench"].shape == (n, 6) and s["detector"].shape == (n, 2)
    # pressing on the edge reads about -contact_force on F_z; in free air about 0
    resting = np.isclose(s["z"], robot.contact_z, atol=1e-6)
    assert resting.any() and (~resting).any()
    assert np.abs(s["wrench"][resting, 2] + robot.contact_force).max() < 0.5
    assert np.abs(s["wrench"][s["z"] > robot.contact_z + 1e-4, 2]).max() < 0.5
    # while twisting on the edge, T_z follows the twist's direction
    twisting = resting & (np.abs(s["wrench"][:, 5]) > robot.twist_torque / 2)
    signs = np.sign(s["wrench"][twisting, 5])
    assert (signs[s["iteration"][twisting] % 2 == 0] > 0).all()
    assert (signs[s["iteration"][twisting] % 2 == 1] < 0).all()
    # the loop's iteration is logged: -1 before the loop, then 0..5
    assert s["iteration"][0] == -1 and set(np.unique(s["iteration"])) == set(range(-1, 6))
    frame = record.frame()
    assert list(frame.columns) == [
        "Timestamp",
        *("F_x", "F_y", "F_z", "T_x", "T_y", "T_z"),
        *("label", "p_success", "p_failure", "decision"),
    ]
    assert (frame["label"] == 0).all() and len(frame) == n


def test_classifier_sees_exactly_the_recorded_samples() -> None:
    stream = np.arange(6000, dtype=np.float64).reshape(1000, 6)

    class Spy(ScriptedClassifier):
        def push(self, sample):  # type: ignore[override]
            self.seen.append(np.array(sample))
            return super().push(sample)

    spy = Spy(at=None, window=10)
    spy.seen = []
    record = run_attempt(FakeRobot(seat_after_twists=3, wrench_stream=stream), spy)
    seen = np.array(spy.seen)
    np.testing.assert_array_equal(seen, record.samples["wrench"])
    np.testing.assert_array_equal(seen, stream[: len(seen)])


def test_robot_clock_timeout_uses_robot_time_not_wall_time(monkeypatch) -> None:
    now = [0.0]
    child = py_trees.behaviours.Running(name="forever")
    node = RobotClockTimeout("timeout", child, clock=lambda: now[0], duration=2.0)
    node.tick_once()
    assert node.status is Status.RUNNING
    # a day of wall time passes: irrelevant
    wall = time.monotonic() + 86_400.0
    monkeypatch.setattr(time, "monotonic", lambda: wall)
    now[0] = 1.99
    node.tick_once()
    assert node.status is Status.RUNNING
    now[0] = 2.0
    node.tick_once()
    assert node.status is Status.FAILURE and node.timed_out
    assert child.status is Status.INVALID  # the child was stopped
    # re-entering resets the deadline from the robot clock
    node.tick_once()
    assert node.status is Status.RUNNING and node.deadline == pytest.approx(4.0)


def test_attempt_times_out_in_robot_seconds() -> None:
    robot = FakeRobot(seat_after_twists=None)
    start = time.perf_counter()
    record = run_attempt(robot, NEVER, TwistInsertParams(timeout_s=5.0))
    assert time.perf_counter() - start < 5.0  # simulated seconds, not wall seconds
    assert record.outcome == "failure" and record.reason == "timeout"
    assert record.duration_s == pytest.approx(5.0, abs=DEFAULT_PERIOD_S)
    assert robot.commands[-1].kind == "stop"


def test_runs_are_deterministic() -> None:
    def run(seed: int):
        robot = FakeRobot(seat_after_twists=4, noise_sd=0.3, seed=seed)
        record = run_attempt(robot, ScriptedClassifier(at=None, window=20))
        return record, robot.commands

    (a, ca), (b, cb), (c, _) = run(7), run(7), run(8)
    assert ca == cb and a.events == b.events
    for key in a.samples:
        np.testing.assert_array_equal(a.samples[key], b.samples[key])
    assert not np.array_equal(a.samples["wrench"], c.samples["wrench"])
    assert a.outcome == c.outcome == "success"


def test_blackboard_is_cleaned_up_after_each_attempt() -> None:
    keys = set(py_trees.blackboard.Blackboard.keys())
    clients = dict(py_trees.blackboard.Blackboard.clients)
    for k in (1, None):
        run_attempt(FakeRobot(seat_after_twists=k), NEVER)
    run_attempt(FakeRobot(seat_after_twists=None), ScriptedClassifier(at=60, window=50))
    assert set(py_trees.blackboard.Blackboard.keys()) == keys
    assert dict(py_trees.blackboard.Blackboard.clients) == clients


def test_a_closed_tree_cannot_be_ticked() -> None:
    tree = build_tree(FakeRobot(), NEVER)
    tree.close()
    with pytest.raises(RuntimeError, match="closed"):
        tree.tick()


class StuckClock(FakeRobot):
    def advance(self, dt: float) -> None:  # the world never moves on
        pass


def test_runner_refuses_a_clock_that_does_not_advance() -> None:
    with pytest.raises(RuntimeError, match="did not advance"):
        run_attempt(StuckClock(), NEVER)


def test_bad_arguments_are_refused() -> None:
    with pytest.raises(ValueError, match="policy"):
        build_tree(FakeRobot(), NEVER, policy="optimistic")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="period_s"):
        run_attempt(FakeRobot(), NEVER, period_s=0.0)
    with pytest.raises(ValueError, match="iterations"):
        TwistInsertParams(iterations=0)
    with pytest.raises(ValueError, match="twist_speed"):
        TwistInsertParams(twist_speed=-1.0)
    with pytest.raises(ValueError, match="finite"):
        Pose(0.0, 0.0, math.nan)


def test_hole_offset_moves_the_whole_skill() -> None:
    hole = Pose(0.003, -0.002, 0.0)
    robot = FakeRobot(seat_after_twists=1)
    record = run_attempt(robot, NEVER, TwistInsertParams(hole=hole))
    assert record.outcome == "success"
    assert robot.commands[0].target == hole.translated(dz=PARAMS.approach_height)
    assert (robot.pose().x, robot.pose().y) == pytest.approx((0.003, -0.002))
