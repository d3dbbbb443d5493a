"""Parameters of the bearing-insertion simulator, grouped as in `conf/sim/default.yaml`.

Why dataclasses and not the raw config dict: the physics code reads dozens of numbers
in hot loops and in XML templates; typed, validated, frozen fields catch a misspelt or
negative value once, at construction, with the key's name in the message.
Units: metres, radians, seconds, newtons, newton-metres, kilograms.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, TypeVar

from preempt.bt.robot import Pose
from preempt.bt.runner import DEFAULT_PERIOD_S
from preempt.bt.tree import TwistInsertParams
from preempt.schema import ConfigError

__all__ = [
    "CalibrationConfig",
    "ClosedLoopConfig",
    "CollectConfig",
    "DriveConfig",
    "GeometryConfig",
    "SensorConfig",
    "SimConfig",
    "SkillConfig",
]

T = TypeVar("T")


@dataclass(frozen=True)
class GeometryConfig:
    """Plate, hole and bearing. The hole's capture radius is `clearance + chamfer`."""

    bearing_diameter: float = 0.036
    bearing_height: float = 0.012
    clearance: float = 0.00005  # radial gap between bearing and hole wall (a close fit)
    chamfer: float = 0.0007  # 45 degree chamfer: radial width = depth (calibrated)
    hole_depth: float = 0.008  # seated depth (the hole has a floor)
    ring_outer_radius: float = 0.032  # outer radius of the collision ring
    plate_size: float = 0.12  # square plate (visual beyond the ring)
    segments: int = 24  # convex pieces forming the ring around the hole
    friction: float = 0.3  # sliding friction, bearing on plate
    sensor_to_tip: float = 0.18  # lever from the F/T site to the bearing's bottom face

    @property
    def bearing_radius(self) -> float:
        return self.bearing_diameter / 2.0

    @property
    def hole_radius(self) -> float:
        return self.bearing_radius + self.clearance

    @property
    def capture_radius(self) -> float:
        """Lateral offset below which the bearing's edge lands on the chamfer.

        The offset at which half the attempts seat (`r50`, stage sim_calibration) is
        larger: the twist still walks a bearing that rests just beyond the chamfer in.
        """
        return self.clearance + self.chamfer


@dataclass(frozen=True)
class DriveConfig:
    """Compliant, force-limited end-effector drive: slides x, y, z and hinge rz.

    Each axis is a position servo (stiffness `kp_*`, damping `kv_*`) whose force is
    clipped to `force_*`: the bearing yields sideways on a chamfer instead of being
    forced through the plate, as the real SmartHand's compliant fingers do.

    Why kp_xy = 10 kN/m (was 1 kN/m): sliding down a 45 degree chamfer (friction 0.3)
    takes a lateral force of ~0.54 F_z, i.e. kp_xy * (offset - clearance). With a
    soft drive every bearing on the chamfer slid in before the 10 N guard stopped the
    descent, and the twist walked bearings on the plate millimetres sideways; so the
    F/T picture of a success-to-be and of a failure were the same until the bearing
    dropped. Stiff enough, a bearing on the chamfer's outer part stops there (as the
    real ones do: contact at ~6.6 s, F_z then relaxes) and slips into the hole's
    mouth within ~1 s of the twist, while one on the plate keeps pressing (docs/simulator.md).
    """

    kp_xy: float = 10000.0  # N/m: stiff enough that a bearing on the chamfer stops there
    kp_z: float = 5000.0  # N/m: 2 mm below the floor presses > 5 N (guarded stop)
    kp_rz: float = 5.0  # N m / rad
    damping_ratio: float = 1.0
    force_xy: float = 15.0  # N
    force_z: float = 30.0  # N
    torque_rz: float = 1.0  # N m
    carriage_mass: float = 0.5  # kg, each moving stage and the gripper
    settle_s: float = 0.5  # after the set point arrives, wait this long for the pose
    position_tolerance: float = 0.0002  # m: REACHED when the pose is this close
    angle_tolerance: float = 0.01  # rad


@dataclass(frozen=True)
class SensorConfig:
    """The F/T sensor: sample period, white noise, per-attempt bias, quantisation.

    Defaults measured on the real training data (samples 5-60 of every 5th file,
    before contact): median per-attempt SD and SD of per-attempt means; the real
    values are quantised to 0.1 N and 0.001 N m.
    """

    sample_period_s: float = DEFAULT_PERIOD_S  # the tree's tick: one F/T sample
    noise_sd: tuple[float, ...] = (0.26, 0.47, 0.62, 0.027, 0.024, 0.013)
    bias_sd: tuple[float, ...] = (0.27, 0.48, 0.65, 0.028, 0.028, 0.012)
    quantum: tuple[float, ...] = (0.1, 0.1, 0.1, 0.001, 0.001, 0.001)


@dataclass(frozen=True)
class SkillConfig:
    """The twist-insert skill on the simulator: the scripted attempt and the tree's params.

    Speeds and force are tuned so that simulated attempts take as long as the real ones
    and press as hard (docs/simulator.md): first contact ~6.5 s after the start
    (real training 6.5 s), one iteration ~10.3 s (real ~10.4 s: a failed attempt of
    N = 6 iterations lasts ~68 s, real MTF 68.4 s), F_z median ~-9.4 N while in contact
    (real -8.8 N). `tree_params()` gives the behaviour tree the same numbers.
    """

    approach_height: float = 0.02
    approach_speed: float = 0.05
    descend_speed: float = 0.0022  # 12 mm to the plate in ~5.5 s
    contact_force: float = 10.0  # guarded stops; the real cell pressed ~9-20 N
    overshoot: float = 0.003  # kp_z 5000 N/m x 3 mm = 15 N > contact_force at the floor
    twist_deg: float = 15.0
    twist_speed: float = math.radians(2.0)  # the real T_z ramps over ~7 s per twist
    lift: float = 0.001
    lift_speed: float = 0.001
    push_speed: float = 0.002
    at_z_tolerance: float = 0.0005
    iterations: int = 6
    timeout_s: float = 120.0  # robot-clock limit on the tree's insertion process

    def tree_params(self, hole: Pose | None = None) -> TwistInsertParams:
        """The behaviour tree's `TwistInsertParams` with these numbers."""
        return TwistInsertParams(
            hole=hole if hole is not None else Pose(0.0, 0.0, 0.0),
            **{f.name: getattr(self, f.name) for f in fields(self)},
        )


@dataclass(frozen=True)
class CalibrationConfig:
    """Success rate against lateral noise: `attempts` scripted attempts per noise level."""

    noise_levels_mm: tuple[float, ...] = (0.0, 0.5, 0.875, 1.25, 1.75)
    attempts: int = 60
    workers: int = 2

    def __post_init__(self) -> None:
        if self.attempts < 1 or self.workers < 1 or not self.noise_levels_mm:
            raise ValueError(
                "sim.calibration: need attempts >= 1, workers >= 1 and >= 1 noise level"
            )
        if any(not (math.isfinite(v) and v >= 0) for v in self.noise_levels_mm):
            raise ValueError(
                f"sim.calibration.noise_levels_mm must be >= 0: {self.noise_levels_mm}"
            )


@dataclass(frozen=True)
class CollectConfig:
    """Stage `collect`: how many attempts and episodes, on how many processes, seed.

    The paper's sizes: 250 training attempts and 120 episodes per verification
    experiment (~8 min on two cores here; the CI test runs a few attempts).
    """

    training_attempts: int = 250
    reactive_episodes: int = 120
    workers: int = 2
    seed: int = 0

    def __post_init__(self) -> None:
        if self.training_attempts < 0 or self.reactive_episodes < 0 or self.workers < 1:
            raise ValueError("sim.collect: counts must be >= 0 and workers >= 1")


@dataclass(frozen=True)
class ClosedLoopConfig:
    """Stage `sim_closed_loop`: detector trained on simulated training data, then episodes.

    `max_epochs` caps the paper's training budget (the simulated training set is small);
    `reactive_episodes` / `preemptive_episodes` are run live with that detector. `model`
    and `train` are the detector's own (conf/model, conf/train, composed into params by
    conf/sim/default.yaml), so the train stage's experiments leave the simulator alone.
    """

    model: dict[str, Any] = field(default_factory=dict)
    train: dict[str, Any] = field(default_factory=dict)
    max_epochs: int = 60
    reactive_episodes: int = 120
    preemptive_episodes: int = 120
    workers: int = 2
    seed: int = 1

    def __post_init__(self) -> None:
        if min(self.max_epochs, self.reactive_episodes, self.preemptive_episodes) < 1:
            raise ValueError("sim.closed_loop: epochs and episode counts must be >= 1")
        if self.workers < 1:
            raise ValueError("sim.closed_loop.workers must be >= 1")
        for key in ("model", "train"):
            if not isinstance(getattr(self, key), Mapping):
                raise ValueError(f"sim.closed_loop.{key} must be a mapping (conf/{key})")


@dataclass(frozen=True)
class SimConfig:
    """Everything the simulator needs; `from_mapping(params["sim"])` builds it."""

    timestep: float = 0.001
    lateral_sd: float = 0.000875  # the paper's N(0, 0.875 mm) in X and Y
    geometry: GeometryConfig = field(default_factory=GeometryConfig)
    drive: DriveConfig = field(default_factory=DriveConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    skill: SkillConfig = field(default_factory=SkillConfig)
    calibration: CalibrationConfig = field(default_factory=CalibrationConfig)
    collect: CollectConfig = field(default_factory=CollectConfig)
    closed_loop: ClosedLoopConfig = field(default_factory=ClosedLoopConfig)

    def __post_init__(self) -> None:
        if not 0 < self.timestep <= 0.005:
            raise ValueError(f"sim.timestep must be in (0, 0.005] s, got {self.timestep}")
        steps = self.sensor.sample_period_s / self.timestep
        if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
            raise ValueError(
                "sim.sensor.sample_period_s must be a whole number of sim.timestep, got "
                f"{self.sensor.sample_period_s} / {self.timestep}"
            )
        if self.lateral_sd < 0:
            raise ValueError(f"sim.lateral_sd must be >= 0, got {self.lateral_sd}")
        g = self.geometry
        if g.chamfer >= g.hole_depth or g.clearance < 0 or g.chamfer < 0:
            raise ValueError(
                "sim.geometry: need 0 <= chamfer < hole_depth and clearance >= 0, got "
                f"chamfer={g.chamfer}, hole_depth={g.hole_depth}, clearance={g.clearance}"
            )
        if g.ring_outer_radius <= g.hole_radius + g.chamfer or g.segments < 8:
            raise ValueError(
                "sim.geometry: ring_outer_radius must exceed hole radius + chamfer and "
                f"segments must be >= 8, got {g.ring_outer_radius}, {g.segments}"
            )
        for name in ("noise_sd", "bias_sd", "quantum"):
            if len(getattr(self.sensor, name)) != 6:
                raise ValueError(f"sim.sensor.{name} needs 6 values (F_x..T_z)")

    @property
    def steps_per_sample(self) -> int:
        return round(self.sensor.sample_period_s / self.timestep)

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any]) -> SimConfig:
        """Build from the `sim` section of params.yaml; unknown keys are an error.

        A bad value is a `ConfigError` (one line naming the key, exit 2 from `preempt`).
        """
        try:
            return cls._from_mapping(mapping)
        except ValueError as err:
            raise ConfigError(str(err)) from err

    @classmethod
    def _from_mapping(cls, mapping: Mapping[str, Any]) -> SimConfig:
        top = dict(mapping)
        top.pop("name", None)
        parts = {
            "geometry": GeometryConfig,
            "drive": DriveConfig,
            "sensor": SensorConfig,
            "skill": SkillConfig,
            "calibration": CalibrationConfig,
            "collect": CollectConfig,
            "closed_loop": ClosedLoopConfig,
        }
        kwargs: dict[str, Any] = {}
        for key, value in top.items():
            if key in parts:
                kwargs[key] = _build(parts[key], value, f"sim.{key}")
            elif key in ("timestep", "lateral_sd"):
                kwargs[key] = float(value)
            else:
                raise ValueError(f"params.yaml: unknown key sim.{key} (see conf/sim/default.yaml)")
        return cls(**kwargs)


def _build(kind: type[T], value: Any, where: str) -> T:
    if not isinstance(value, Mapping):
        raise ValueError(f"params.yaml: {where} must be a mapping, got {type(value).__name__}")
    known = {f.name: f for f in fields(kind)}  # type: ignore[arg-type]
    kwargs: dict[str, Any] = {}
    for key, item in value.items():
        if key not in known:
            raise ValueError(f"params.yaml: unknown key {where}.{key} (see conf/sim/default.yaml)")
        kwargs[key] = tuple(float(v) for v in item) if isinstance(item, list | tuple) else item
    return kind(**kwargs)
