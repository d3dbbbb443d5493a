"""A deterministic kinematic robot and a scripted classifier, for tests and examples.

`FakeRobot` implements `preempt.bt.robot.Robot` with straight-line kinematics and a
one-dimensional contact model: below the tool lies a "floor" at `contact_z` (the part
resting on the hole's edge) until the insertion is scripted to succeed, after which the
floor drops to `seated_z` (the part falls into the hole). A guarded move stops at the
floor in CONTACT; an unguarded one stops there in FAULT (a protective stop). Insertion
success is scripted by `seat_after_twists`: the floor drops once that many twists have
completed (so the push of that iteration seats the part), or never (None). The wrench is either a
replayed stream (`wrench_stream`, one row per `advance`) or a simple model: the pressing
force on F_z while in contact, a torque on T_z while twisting in contact, plus seeded
Gaussian noise. Every command is logged in `commands`, so tests can check the order in
which a tree drives the robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from preempt.bt.robot import Decision, MotionState, Pose

__all__ = ["Command", "FakeRobot", "ScriptedClassifier"]

_EPS = 1e-12


@dataclass(frozen=True)
class Command:
    """One logged robot command: when, what, and its arguments."""

    t: float
    kind: str  # "move_to" | "twist" | "stop"
    target: Pose | None = None
    angle: float | None = None
    stop_force: float | None = None


@dataclass(eq=False)
class FakeRobot:
    """Kinematic fake of a robot arm with an F/T sensor (see the module docstring).

    Args:
        start: initial tool pose.
        contact_z: height at which the held part touches the hole's edge.
        seated_z: height of the tool when the part is fully seated.
        seat_after_twists: the floor drops to `seated_z` after this many completed twists (0: the
            part drops straight in on the first descent; None: it never seats).
        contact_force: |F_z| (N) the sensor reads while pressing on the floor.
        twist_torque: |T_z| (N·m) read while twisting in contact.
        noise_sd: standard deviation of the Gaussian noise added to every wrench axis.
        wrench_stream: optional (n, 6) array replayed instead of the model, one row per
            `advance` (the last row repeats).
        seed: seed of the noise generator.
    """

    start: Pose = field(default_factory=lambda: Pose(0.0, 0.0, 0.10))
    contact_z: float = 0.010
    seated_z: float = 0.0
    seat_after_twists: int | None = 1
    contact_force: float = 10.0
    twist_torque: float = 0.2
    noise_sd: float = 0.0
    wrench_stream: np.ndarray | None = None
    seed: int = 0
    commands: list[Command] = field(default_factory=list, init=False)

    def __post_init__(self) -> None:
        if self.seated_z > self.contact_z:
            raise ValueError(
                f"seated_z ({self.seated_z}) must not be above contact_z ({self.contact_z})"
            )
        if self.seat_after_twists is not None and self.seat_after_twists < 0:
            raise ValueError(
                f"seat_after_twists must be >= 0 or None, got {self.seat_after_twists}"
            )
        if self.wrench_stream is not None:
            stream = np.asarray(self.wrench_stream, dtype=np.float64)
            if stream.ndim != 2 or stream.shape[1] != 6 or len(stream) == 0:
                raise ValueError(f"wrench_stream must have shape (n, 6), got {stream.shape}")
            self.wrench_stream = stream
        self._rng = np.random.default_rng(self.seed)
        self._t = 0.0
        self._steps = 0
        self._pos = self.start.position()
        self._rz = self.start.rz
        self._state = MotionState.IDLE
        self._kind: str | None = None
        self._target = self.start
        self._speed = 0.0
        self._stop_force: float | None = None
        self._angle_left = 0.0
        self._twists = 0
        self._wrench = np.zeros(6)
        self._update_wrench()

    # --- Robot protocol -------------------------------------------------------------
    def now(self) -> float:
        return self._t

    def pose(self) -> Pose:
        x, y, z = (float(v) for v in self._pos)
        return Pose(x, y, z, self.start.rx, self.start.ry, self._rz)

    def wrench(self) -> np.ndarray:
        return self._wrench.copy()

    def motion_state(self) -> MotionState:
        return self._state

    def move_to(self, target: Pose, *, speed: float, stop_force: float | None = None) -> None:
        if not speed > 0:
            raise ValueError(f"move_to: speed must be > 0 m/s, got {speed}")
        self.commands.append(Command(self._t, "move_to", target=target, stop_force=stop_force))
        self._kind, self._target, self._speed, self._stop_force = "move", target, speed, stop_force
        self._state = MotionState.MOVING
        self._settle()

    def twist(self, angle: float, *, speed: float) -> None:
        if not speed > 0:
            raise ValueError(f"twist: speed must be > 0 rad/s, got {speed}")
        self.commands.append(Command(self._t, "twist", angle=angle))
        self._kind, self._angle_left, self._speed = "twist", float(angle), speed
        self._state = MotionState.MOVING
        self._settle()

    def stop(self) -> None:
        self.commands.append(Command(self._t, "stop"))
        self._kind = None
        if self._state is MotionState.MOVING:
            self._state = MotionState.IDLE

    def advance(self, dt: float) -> None:
        if not dt > 0:
            raise ValueError(f"advance: dt must be > 0 s, got {dt}")
        self._t += dt
        self._steps += 1
        if self._state is MotionState.MOVING and self._kind == "move":
            self._step_move(dt)
        elif self._state is MotionState.MOVING and self._kind == "twist":
            turn = math.copysign(min(abs(self._angle_left), self._speed * dt), self._angle_left)
            self._rz += turn
            self._angle_left -= turn
            self._settle()
        self._update_wrench()

    # --- model ----------------------------------------------------------------------
    @property
    def seated(self) -> bool:
        """Whether the floor has dropped (the insertion has been scripted to succeed)."""
        return self.seat_after_twists is not None and self._twists >= self.seat_after_twists

    def floor(self) -> float:
        """Height below which the tool cannot go right now."""
        return self.seated_z if self.seated else self.contact_z

    def in_contact(self) -> bool:
        """Whether the part rests on the floor (within 1 µm)."""
        return bool(self._pos[2] <= self.floor() + 1e-6)

    def _settle(self) -> None:
        """Finish a command that needs no time (already at the target)."""
        if self._kind == "move" and np.linalg.norm(self._target.position() - self._pos) < _EPS:
            self._rz = self._target.rz
            self._state = MotionState.REACHED
        elif self._kind == "twist" and abs(self._angle_left) < _EPS:
            self._state = MotionState.REACHED
            self._kind = None
            self._twists += 1  # a completed twist counts towards seating

    def _step_move(self, dt: float) -> None:
        goal = self._target.position()
        delta = goal - self._pos
        dist = float(np.linalg.norm(delta))
        step = min(dist, self._speed * dt)
        new = self._pos + delta * (step / dist) if dist > _EPS else goal
        floor = self.floor()
        if new[2] < floor - _EPS:
            # stop where the straight line meets the floor
            frac = (self._pos[2] - floor) / (self._pos[2] - new[2])
            self._pos = self._pos + (new - self._pos) * max(0.0, frac)
            self._pos[2] = floor
            guarded = self._stop_force is not None and self.contact_force >= self._stop_force
            self._state = MotionState.CONTACT if guarded else MotionState.FAULT
            self._kind = None
            return
        self._pos = new
        if step >= dist - _EPS:
            self._pos = goal
            self._rz = self._target.rz
            self._state = MotionState.REACHED
            self._kind = None

    def _update_wrench(self) -> None:
        if self.wrench_stream is not None:
            row = min(self._steps, len(self.wrench_stream) - 1)
            self._wrench = self.wrench_stream[row].copy()
            return
        w = np.zeros(6)
        if self.in_contact():
            w[2] = -self.contact_force
            if self._kind == "twist" and self._state is MotionState.MOVING:
                w[5] = math.copysign(self.twist_torque, self._angle_left)
        if self.noise_sd > 0:
            w += self._rng.normal(0.0, self.noise_sd, size=6)
        self._wrench = w


@dataclass
class ScriptedClassifier:
    """A classifier whose verdict is scripted: `decision` from push number `at` on.

    Models the streaming detector's interface: no output before `window` samples, then
    (0.5, 0.5) until push `at` (0-based, >= window - 1), then the decision with
    probability 1. `at=None` never decides.
    """

    decision: Decision = "Neg"
    at: int | None = None
    window: int = 350
    pushes: int = field(default=0, init=False)
    _output: tuple[float, float] | None = field(default=None, init=False)

    def __post_init__(self) -> None:
        if self.decision not in ("Pos", "Neg"):
            raise ValueError(f"decision must be 'Pos' or 'Neg', got {self.decision!r}")
        if self.window < 1:
            raise ValueError(f"window must be >= 1, got {self.window}")
        if self.at is not None and self.at < self.window - 1:
            raise ValueError(f"at ({self.at}) must be >= window - 1 ({self.window - 1})")

    def reset(self) -> None:
        self.pushes = 0
        self._output = None

    @property
    def last_output(self) -> tuple[float, float] | None:
        return self._output

    def push(self, sample: np.ndarray) -> Decision | None:
        if np.shape(sample) != (6,):
            raise ValueError(f"push: a sample has shape (6,), got {np.shape(sample)}")
        index = self.pushes
        self.pushes += 1
        if index < self.window - 1:
            self._output = None
            return None
        if self.at is not None and index >= self.at:
            self._output = (1.0, 0.0) if self.decision == "Pos" else (0.0, 1.0)
            return self.decision
        self._output = (0.5, 0.5)
        return None
