"""Leaves and decorators of the twist-insert Preemptive Behavior Tree.

Physical actions issue one non-blocking robot command in `initialise` and poll its
progress in `update`; if the tree interrupts them (preemption, timeout) `terminate`
stops the robot, so an aborted attempt never leaves a motion running. Time is always
the robot's clock: py_trees' own `Timeout` decorator reads `time.monotonic()` (wall
time), which is meaningless for a simulation that runs faster or slower than real time,
hence `RobotClockTimeout`.
"""

from __future__ import annotations

from collections.abc import Callable, Collection

import numpy as np
import py_trees
from py_trees.common import Access, Status

from preempt.bt.robot import Classifier, Decision, MotionState, Pose, Robot

__all__ = [
    "AtZ",
    "Classification",
    "Loop",
    "Recorder",
    "Recording",
    "RobotAction",
    "RobotClockTimeout",
    "Twist",
    "guarded_move",
    "lift",
    "move_to",
]

# decision codes in the per-tick log
DECISION_CODE: dict[Decision | None, int] = {None: 0, "Pos": 1, "Neg": -1}


class RobotAction(py_trees.behaviour.Behaviour):
    """A physical action: one command, polled until the robot reports an end state.

    `command(robot)` issues the motion (it may compute the target from the robot's
    current pose, e.g. "lift 1 mm"). The action SUCCEEDS when the motion ends in one of
    `accept` and FAILS on any other end state (FAULT, or e.g. REACHED for a move that
    expected contact).
    """

    def __init__(
        self,
        name: str,
        robot: Robot,
        command: Callable[[Robot], None],
        accept: Collection[MotionState] = (MotionState.REACHED,),
    ) -> None:
        super().__init__(name=name)
        self.robot = robot
        self.command = command
        self.accept = frozenset(accept)
        self.end_state: MotionState | None = None

    def initialise(self) -> None:
        self.end_state = None
        self.command(self.robot)

    def update(self) -> Status:
        state = self.robot.motion_state()
        if state is MotionState.MOVING:
            return Status.RUNNING
        self.end_state = state
        self.feedback_message = state.value
        return Status.SUCCESS if state in self.accept else Status.FAILURE

    def terminate(self, new_status: Status) -> None:
        if new_status is Status.INVALID and self.status is Status.RUNNING:
            self.robot.stop()


def move_to(target: Pose, speed: float) -> Callable[[Robot], None]:
    """Command: unguarded linear move to a fixed pose."""
    return lambda robot: robot.move_to(target, speed=speed)


def guarded_move(z: float, speed: float, stop_force: float) -> Callable[[Robot], None]:
    """Command: move straight down (or up) to height `z`, stopping on contact."""

    def command(robot: Robot) -> None:
        here = robot.pose()
        robot.move_to(here.translated(dz=z - here.z), speed=speed, stop_force=stop_force)

    return command


def lift(dz: float, speed: float) -> Callable[[Robot], None]:
    """Command: move up by `dz` from wherever the tool is."""
    return lambda robot: robot.move_to(robot.pose().translated(dz=dz), speed=speed)


class Twist(RobotAction):
    """Twist about the tool axis by the angle the Expression nodes left under `key`.

    In the tool frame the twist's rotation vector is (0, 0, angle); the angle's sign
    alternates from iteration to iteration.
    """

    def __init__(self, name: str, robot: Robot, key: str, speed: float, namespace: str) -> None:
        super().__init__(name, robot, self._twist)
        self.key, self.speed = key, speed
        self.bb = self.attach_blackboard_client(name=name, namespace=namespace)
        self.bb.register_key(key=key, access=Access.READ)
        self.angle: float | None = None

    def _twist(self, robot: Robot) -> None:
        self.angle = float(self.bb.get(self.key))
        robot.twist(self.angle, speed=self.speed)


class AtZ(py_trees.behaviour.Behaviour):
    """Condition "At Z": is the tool within `tolerance` of the seated height?"""

    def __init__(self, name: str, robot: Robot, z: float, tolerance: float) -> None:
        super().__init__(name=name)
        self.robot, self.z, self.tolerance = robot, z, tolerance

    def update(self) -> Status:
        error = self.robot.pose().z - self.z
        self.feedback_message = f"z error {error * 1e3:+.3f} mm"
        return Status.SUCCESS if abs(error) <= self.tolerance else Status.FAILURE


class Loop(py_trees.decorators.Decorator):
    """Re-run the child until it succeeds, at most `n` times; publish the iteration.

    Like py_trees' `Retry`, but writes the 0-based iteration number to the blackboard
    (the Expression nodes use it for the alternating twist direction) and keeps
    `iterations`, the number of iterations started, for the attempt record.
    """

    def __init__(
        self, name: str, child: py_trees.behaviour.Behaviour, n: int, key: str, namespace: str
    ) -> None:
        if n < 1:
            raise ValueError(f"Loop {name!r}: n must be >= 1, got {n}")
        super().__init__(name=name, child=child)
        self.n, self.key = n, key
        self.bb = self.attach_blackboard_client(name=name, namespace=namespace)
        self.bb.register_key(key=key, access=Access.WRITE)
        self.failures = 0
        self.iterations = 0

    def initialise(self) -> None:
        self.failures = 0
        self.iterations = 1
        self.bb.set(self.key, 0)

    def update(self) -> Status:
        status = self.decorated.status
        if status is Status.FAILURE:
            self.failures += 1
            if self.failures >= self.n:
                self.feedback_message = f"{self.failures} failed iterations"
                return Status.FAILURE
            self.iterations += 1
            self.bb.set(self.key, self.failures)
            self.feedback_message = f"iteration {self.failures + 1} of {self.n}"
            return Status.RUNNING
        return status


class RobotClockTimeout(py_trees.decorators.Decorator):
    """FAIL (and stop the child) once `duration` seconds of robot time have passed.

    py_trees' `Timeout` uses the wall clock; a simulated attempt must time out in
    simulated seconds, so the deadline is read from `clock` (the robot's `now`).
    """

    def __init__(
        self,
        name: str,
        child: py_trees.behaviour.Behaviour,
        clock: Callable[[], float],
        duration: float,
    ) -> None:
        if not duration > 0:
            raise ValueError(f"RobotClockTimeout {name!r}: duration must be > 0 s, got {duration}")
        super().__init__(name=name, child=child)
        self.clock, self.duration = clock, duration
        self.deadline = float("inf")
        self.timed_out = False

    def initialise(self) -> None:
        self.deadline = self.clock() + self.duration
        self.timed_out = False

    def update(self) -> Status:
        if self.decorated.status is Status.RUNNING and self.clock() >= self.deadline:
            self.timed_out = True
            self.feedback_message = f"timed out after {self.duration} s of robot time"
            self.decorated.stop(Status.INVALID)
            return Status.FAILURE
        return self.decorated.status


class Classification(py_trees.behaviour.Behaviour):
    """The classification process: feed each tick's F/T sample to the classifier.

    It reads the sample once per tick from the robot and posts it on the blackboard
    (`sample_key`: (t, wrench)) so the recording process logs exactly the sample the
    classifier saw. The first decision and its robot time are kept. Under the
    preemptive policy a "Neg" makes this process FAIL, which fails the top-level
    parallel and so preempts the insertion; under the reactive policy it only records.
    """

    def __init__(
        self,
        name: str,
        robot: Robot,
        classifier: Classifier,
        *,
        preemptive: bool,
        sample_key: str,
        namespace: str,
    ) -> None:
        super().__init__(name=name)
        self.robot, self.classifier, self.preemptive = robot, classifier, preemptive
        self.sample_key = sample_key
        self.bb = self.attach_blackboard_client(name=name, namespace=namespace)
        self.bb.register_key(key=sample_key, access=Access.WRITE)
        self.decision: Decision | None = None
        self.first_decision: Decision | None = None
        self.first_decision_time: float | None = None
        self.preempted = False

    def initialise(self) -> None:
        self.classifier.reset()
        self.decision = self.first_decision = None
        self.first_decision_time = None
        self.preempted = False

    def update(self) -> Status:
        t = self.robot.now()
        wrench = np.asarray(self.robot.wrench(), dtype=np.float64)
        if wrench.shape != (6,):
            raise ValueError(
                f"robot.wrench() returned shape {wrench.shape}; expected (6,) F_x..T_z"
            )
        self.bb.set(self.sample_key, (t, wrench))
        decision = self.classifier.push(wrench)
        if decision is not None and decision not in ("Pos", "Neg"):
            raise ValueError(f"classifier returned {decision!r}; expected None, 'Pos' or 'Neg'")
        self.decision = decision
        if decision is not None and self.first_decision is None:
            self.first_decision, self.first_decision_time = decision, t
        if decision == "Neg" and self.preemptive:
            self.preempted = True
            self.feedback_message = f"Neg at t={t:.3f} s: preempt"
            return Status.FAILURE
        self.feedback_message = f"decision {decision}"
        return Status.RUNNING


class Recorder:
    """Per-tick log: time, wrench, classifier output (the dataset's columns) and more.

    Rows are appended one per tick (there is one sample per tick, so this is not a loop
    over samples) and turned into arrays once, by `arrays()`.
    """

    def __init__(self) -> None:
        self.t: list[float] = []
        self.wrench: list[np.ndarray] = []
        self.output: list[tuple[float, float]] = []
        self.decision: list[int] = []
        self.iteration: list[int] = []
        self.z: list[float] = []

    def __len__(self) -> int:
        return len(self.t)

    def append(
        self,
        t: float,
        wrench: np.ndarray,
        output: tuple[float, float] | None,
        decision: Decision | None,
        iteration: int,
        z: float,
    ) -> None:
        self.t.append(t)
        self.wrench.append(wrench)
        self.output.append(output if output is not None else (np.nan, np.nan))
        self.decision.append(DECISION_CODE[decision])
        self.iteration.append(iteration)
        self.z.append(z)

    def arrays(self) -> dict[str, np.ndarray]:
        """Columns: t (n,), wrench (n, 6), detector (n, 2) P(success), P(failure) with
        NaN before the classifier's first output, decision (n,) int8 (0 none, 1 Pos,
        -1 Neg), iteration (n,) (-1 before the loop), z (n,) tool height."""
        n = len(self)
        return {
            "t": np.asarray(self.t, dtype=np.float64),
            "wrench": np.asarray(self.wrench, dtype=np.float64).reshape(n, 6),
            "detector": np.asarray(self.output, dtype=np.float64).reshape(n, 2),
            "decision": np.asarray(self.decision, dtype=np.int8),
            "iteration": np.asarray(self.iteration, dtype=np.int16),
            "z": np.asarray(self.z, dtype=np.float64),
        }


class Recording(py_trees.behaviour.Behaviour):
    """The recording process: log this tick's sample and classifier output; never ends."""

    def __init__(
        self,
        name: str,
        robot: Robot,
        recorder: Recorder,
        classification: Classification,
        *,
        sample_key: str,
        iteration_key: str,
        namespace: str,
    ) -> None:
        super().__init__(name=name)
        self.robot, self.recorder, self.classification = robot, recorder, classification
        self.sample_key, self.iteration_key = sample_key, iteration_key
        self.bb = self.attach_blackboard_client(name=name, namespace=namespace)
        self.bb.register_key(key=sample_key, access=Access.READ)
        self.bb.register_key(key=iteration_key, access=Access.READ)

    def update(self) -> Status:
        t, wrench = self.bb.get(self.sample_key)
        iteration = self.bb.get(self.iteration_key) if self.bb.exists(self.iteration_key) else -1
        self.recorder.append(
            t,
            wrench,
            self.classification.classifier.last_output,
            self.classification.decision,
            int(iteration),
            self.robot.pose().z,
        )
        return Status.RUNNING
