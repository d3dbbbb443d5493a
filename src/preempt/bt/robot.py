"""The small interfaces the Preemptive Behavior Tree talks to: a robot and a classifier.

Why an interface: the same tree must drive a MuJoCo simulation (a later part), the
deterministic fake in `preempt.bt.fake` (tests, examples) and, in principle, a real cell
such as the paper's UR5 + OptoForce. Motions are therefore *non-blocking commands*: a
behaviour issues a command once and polls `motion_state()` on every tick, because the
world (simulator steps or a real controller) advances between ticks. Time is the
robot's clock (`now()`), never the wall clock, so a simulated attempt takes simulated
seconds and tests are instantaneous and deterministic.

Units: metres, radians, seconds, newtons, newton-metres. The wrench is
(F_x, F_y, F_z, T_x, T_y, T_z) in the sensor frame, the dataset's column order.
"""

from __future__ import annotations

import enum
import math
import numbers
from dataclasses import dataclass, replace
from typing import Literal, Protocol, runtime_checkable

import numpy as np

#: A classifier's verdict on the ongoing attempt (the paper's "Pos" / "Neg").
Decision = Literal["Pos", "Neg"]
DECISIONS: tuple[Decision, ...] = ("Pos", "Neg")


@dataclass(frozen=True)
class Pose:
    """A tool pose: position (m) and orientation as a rotation vector (rad), UR style.

    The twist-insert skill keeps the tool axis vertical, so the fake robot only uses
    `rz` (rotation about the tool axis); a simulator or real cell may use all six.
    """

    x: float
    y: float
    z: float
    rx: float = 0.0
    ry: float = 0.0
    rz: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "z", "rx", "ry", "rz"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise TypeError(f"Pose.{name} must be a real number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"Pose.{name} must be finite, got {value!r}")
            object.__setattr__(self, name, float(value))

    def translated(self, dx: float = 0.0, dy: float = 0.0, dz: float = 0.0) -> Pose:
        """The same orientation, moved by (dx, dy, dz) in the base frame."""
        return replace(self, x=self.x + dx, y=self.y + dy, z=self.z + dz)

    def position(self) -> np.ndarray:
        """Position as a float64 array (3,)."""
        return np.array([self.x, self.y, self.z], dtype=np.float64)


class MotionState(enum.Enum):
    """Progress of the last motion command, polled once per tick.

    IDLE: no command yet (or stopped). MOVING: still executing. REACHED: the target was
    reached. CONTACT: a guarded motion stopped because the contact force exceeded its
    `stop_force`. FAULT: the motion could not complete (unguarded collision, protective
    stop, joint limit ...).
    """

    IDLE = "idle"
    MOVING = "moving"
    REACHED = "reached"
    CONTACT = "contact"
    FAULT = "fault"


@runtime_checkable
class Robot(Protocol):
    """What the twist-insert tree needs from a robot (simulated or real).

    Commands (`move_to`, `twist`) return at once; each replaces any motion in progress.
    `advance(dt)` lets `dt` seconds of robot time pass: a simulator steps its physics,
    a real cell waits until its clock has moved on. The runner calls it between ticks.
    """

    def now(self) -> float:
        """Robot (simulation) time in seconds; monotonic."""
        ...

    def advance(self, dt: float) -> None:
        """Let `dt` seconds of robot time pass (the world moves; commands progress)."""
        ...

    def pose(self) -> Pose:
        """Current tool pose."""
        ...

    def wrench(self) -> np.ndarray:
        """Latest F/T sample, float64 (6,) F_x F_y F_z T_x T_y T_z."""
        ...

    def move_to(self, target: Pose, *, speed: float, stop_force: float | None = None) -> None:
        """Start a linear move to `target` at `speed` m/s.

        With `stop_force` (N) the move is guarded: it ends in CONTACT as soon as the
        contact force magnitude reaches `stop_force`.
        """
        ...

    def twist(self, angle: float, *, speed: float) -> None:
        """Start a rotation by `angle` rad about the tool axis at `speed` rad/s."""
        ...

    def motion_state(self) -> MotionState:
        """Progress of the last command."""
        ...

    def stop(self) -> None:
        """Cancel the motion in progress (the robot holds its current pose)."""
        ...


@runtime_checkable
class Classifier(Protocol):
    """A streaming outcome predictor fed one F/T sample per tick.

    `push` returns None until the classifier has a full window and is confident, then
    "Pos" (predicted success) or "Neg" (predicted failure). `last_output` is the latest
    (P(success), P(failure)), or None before the first full window; it is what the
    dataset's "Detector Output" column records.
    """

    def reset(self) -> None:
        """Forget everything: a new attempt starts."""
        ...

    def push(self, sample: np.ndarray) -> Decision | None:
        """Feed one wrench sample (6,); return the current decision, if any."""
        ...

    @property
    def last_output(self) -> tuple[float, float] | None:
        """(P(success), P(failure)) after the last push, None before a full window."""
        ...
