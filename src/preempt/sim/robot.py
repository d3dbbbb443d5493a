"""`SimRobot`: the MuJoCo bearing cell behind the behaviour tree's `Robot` interface.

Why non-blocking: the tree ticks at 50 Hz and the world must move between ticks. A
command only sets a *set-point trajectory* (linear in x, y, z, rz at the given speed);
`advance(dt)` steps the physics (1 ms steps), moving the set point of the compliant,
force-limited drive along it, sampling the F/T sensor every 20 ms and deciding the
motion's state at each sample:

- guarded move: CONTACT as soon as the sampled contact force |F| reaches `stop_force`;
  the set point then stays where it was, so the drive keeps pressing (a compliant arm
  that stops its motion);
- otherwise REACHED once the set point has arrived and the pose is within tolerance;
  FAULT if the pose is still off `settle_s` later (blocked: the drive's force limit),
  after which the set point snaps to the pose (a protective stop).

`move_to` starts from the current pose; `twist` rotates about the tool axis from the
current angle and keeps the x, y, z set points (a twist while pressing keeps pressing).
The drive has no tilt: a target's rx, ry are ignored and `pose()` reports them as 0.
One `SimRobot` is reused across attempts: `reset(seed)` draws the hole's lateral offset
N(0, lateral_sd) and the sensor bias, and puts the tool back at its start pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from preempt.bt.robot import MotionState, Pose
from preempt.sim.config import SimConfig
from preempt.sim.scene import build_model
from preempt.sim.sensor import SensorNoise

__all__ = ["SimRobot"]

_DEFAULT_TURN_SPEED = 1.0  # rad/s for the rz part of a move_to


@dataclass
class _Motion:
    start: np.ndarray  # set point (x, y, z, rz) at t0
    goal: np.ndarray
    t0: float
    duration: float
    stop_force: float | None


class SimRobot:
    """Simulated UR-like arm with a compliant drive, gripper, bearing and F/T sensor.

    Args:
        cfg: simulator parameters (defaults: `SimConfig()`).
        seed: seed of the first attempt (see `reset`).
        hole_offset: fixed lateral offset (m) of the hole for the first attempt instead
            of a draw from N(0, lateral_sd).
        model: a compiled model to share (else built from `cfg`).
    """

    def __init__(
        self,
        cfg: SimConfig | None = None,
        *,
        seed: int = 0,
        hole_offset: tuple[float, float] | None = None,
        model: mujoco.MjModel | None = None,
    ) -> None:
        self.cfg = cfg if cfg is not None else SimConfig()
        self.model = model if model is not None else build_model(self.cfg)
        self.data = mujoco.MjData(self.model)
        self._sensor_adr = (
            self.model.sensor("ft_force").adr[0],
            self.model.sensor("ft_torque").adr[0],
        )
        self._spp = self.cfg.steps_per_sample
        self.reset(seed, hole_offset=hole_offset)

    # --- attempts -------------------------------------------------------------------
    def start_pose(self) -> Pose:
        """Where each attempt starts: above the approach point."""
        sk = self.cfg.skill
        return Pose(0.0, 0.0, self.cfg.geometry.hole_depth + sk.approach_height)

    def reset(self, seed: int, *, hole_offset: tuple[float, float] | None = None) -> None:
        """Start a new attempt: new hole offset and sensor bias from `seed`, tool at start."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        if hole_offset is None:
            offset = np.random.default_rng([seed, 0]).normal(0.0, self.cfg.lateral_sd, size=2)
        else:
            offset = np.asarray(hole_offset, dtype=np.float64)
            if offset.shape != (2,) or not np.all(np.isfinite(offset)):
                raise ValueError(f"hole_offset must be two finite numbers, got {hole_offset!r}")
        self.hole_offset = offset
        d.mocap_pos[0] = [offset[0], offset[1], 0.0]
        start = self.start_pose()
        d.qpos[:4] = [start.x, start.y, start.z, start.rz]
        self._setpoint = d.qpos[:4].copy()
        d.ctrl[:] = self._setpoint
        mujoco.mj_forward(m, d)
        self._tare = self._raw_wrench()
        self._noise = SensorNoise(self.cfg.sensor, np.random.default_rng([seed, 1]))
        self._steps = 0
        self._goal_steps = 0
        self._motion: _Motion | None = None
        self._state = MotionState.IDLE
        self._settle_until = math.inf
        self._times: list[float] = []
        self._rows: list[np.ndarray] = []
        self._true_rows: list[np.ndarray] = []
        self._sample()

    # --- Robot protocol -------------------------------------------------------------
    def now(self) -> float:
        return self._steps * self.cfg.timestep

    def pose(self) -> Pose:
        x, y, z, rz = (float(v) for v in self.data.qpos[:4])
        return Pose(x, y, z, 0.0, 0.0, rz)

    def wrench(self) -> np.ndarray:
        return self._rows[-1].copy()

    def motion_state(self) -> MotionState:
        return self._state

    def move_to(self, target: Pose, *, speed: float, stop_force: float | None = None) -> None:
        if not speed > 0:
            raise ValueError(f"move_to: speed must be > 0 m/s, got {speed}")
        if stop_force is not None and not stop_force > 0:
            raise ValueError(f"move_to: stop_force must be > 0 N or None, got {stop_force}")
        start = self.data.qpos[:4].copy()
        goal = np.array([target.x, target.y, target.z, target.rz])
        duration = max(
            float(np.linalg.norm(goal[:3] - start[:3])) / speed,
            abs(goal[3] - start[3]) / _DEFAULT_TURN_SPEED,
        )
        self._begin(_Motion(start, goal, self.now(), duration, stop_force))

    def twist(self, angle: float, *, speed: float) -> None:
        if not speed > 0:
            raise ValueError(f"twist: speed must be > 0 rad/s, got {speed}")
        if not math.isfinite(angle):
            raise ValueError(f"twist: angle must be finite, got {angle}")
        start = self._setpoint.copy()
        start[3] = self.data.qpos[3]
        goal = start.copy()
        goal[3] += angle
        self._begin(_Motion(start, goal, self.now(), abs(angle) / speed, None))

    def stop(self) -> None:
        self._motion = None
        self._setpoint = self.data.qpos[:4].copy()
        if self._state is MotionState.MOVING:
            self._state = MotionState.IDLE

    def advance(self, dt: float) -> None:
        if not dt > 0:
            raise ValueError(f"advance: dt must be > 0 s, got {dt}")
        # whole physics steps; any dt > 0 moves the clock on by at least one step
        target = max(self._steps + 1, round((self.now() + dt) / self.cfg.timestep))
        self._goal_steps = max(self._goal_steps, target)
        m, d = self.model, self.data
        while self._steps < self._goal_steps:
            to_sample = self._spp - self._steps % self._spp
            n = min(to_sample, self._goal_steps - self._steps)
            if self._motion is None:
                d.ctrl[:] = self._setpoint
                mujoco.mj_step(m, d, nstep=n)
                self._steps += n
            else:
                # the chunk's set points at once (vectorised), then one physics step each
                times = (self._steps + np.arange(1, n + 1)) * self.cfg.timestep
                points = self._interpolate(self._motion, times)
                for point in points:
                    d.ctrl[:] = point
                    mujoco.mj_step(m, d)
                self._steps += n
                self._setpoint = points[-1].copy()
            if self._steps % self._spp == 0:
                self._sample()
                self._update_state()

    # --- ground truth and records (not part of the Robot protocol) ------------------
    def seated(self, tolerance: float | None = None) -> bool:
        """Ground truth: is the bearing at the hole's floor (within `tolerance`)?"""
        tol = self.cfg.skill.at_z_tolerance if tolerance is None else tolerance
        return bool(self.data.qpos[2] <= tol)

    def true_wrench(self) -> np.ndarray:
        """Latest noise-free tared wrench (6,), in the sensor frame."""
        return self._true_rows[-1].copy()

    def samples(self) -> np.ndarray:
        """All F/T samples of this attempt so far: (n, 7) time, F_x .. T_z."""
        return np.column_stack([np.asarray(self._times), np.vstack(self._rows)])

    def true_samples(self) -> np.ndarray:
        """Noise-free counterpart of `samples()`: (n, 7)."""
        return np.column_stack([np.asarray(self._times), np.vstack(self._true_rows)])

    def setpoint(self) -> np.ndarray:
        """The drive's current set point (x, y, z, rz)."""
        return self._setpoint.copy()

    # --- internals ------------------------------------------------------------------
    def _begin(self, motion: _Motion) -> None:
        self._motion = motion
        self._state = MotionState.MOVING
        self._settle_until = motion.t0 + motion.duration + self.cfg.drive.settle_s
        if motion.duration <= 0.0 and self._at(motion.goal):
            self._setpoint = motion.goal.copy()
            self._motion = None
            self._state = MotionState.REACHED

    @staticmethod
    def _interpolate(motion: _Motion, times: np.ndarray) -> np.ndarray:
        """Set points (len(times), 4) of the linear trajectory at robot times `times`."""
        if motion.duration <= 0.0:
            return np.broadcast_to(motion.goal, (len(times), 4)).copy()
        frac = np.clip((times - motion.t0) / motion.duration, 0.0, 1.0)
        return motion.start + np.outer(frac, motion.goal - motion.start)

    def _at(self, goal: np.ndarray) -> bool:
        q = self.data.qpos[:4]
        drv = self.cfg.drive
        return bool(
            np.linalg.norm(q[:3] - goal[:3]) <= drv.position_tolerance
            and abs(q[3] - goal[3]) <= drv.angle_tolerance
        )

    def _raw_wrench(self) -> np.ndarray:
        f, t = self._sensor_adr
        sd = self.data.sensordata
        # MuJoCo: wrist on gripper; reported: environment on tool (see preempt.sim.sensor)
        return -np.concatenate([sd[f : f + 3], sd[t : t + 3]])

    def _sample(self) -> None:
        true = self._raw_wrench() - self._tare
        self._times.append(self.now())
        self._true_rows.append(true)
        self._rows.append(self._noise.apply(true))

    def _update_state(self) -> None:
        motion = self._motion
        if motion is None:
            return
        t = self.now()
        force = float(np.linalg.norm(self._rows[-1][:3]))
        if motion.stop_force is not None and force >= motion.stop_force:
            self._motion = None  # hold the set point: keep pressing
            self._state = MotionState.CONTACT
            return
        if t + 1e-12 >= motion.t0 + motion.duration:
            if self._at(motion.goal):
                self._motion = None
                self._setpoint = motion.goal.copy()
                self._state = MotionState.REACHED
            elif t + 1e-12 >= self._settle_until:
                self._motion = None
                self._setpoint = self.data.qpos[:4].copy()  # protective stop
                self._state = MotionState.FAULT
