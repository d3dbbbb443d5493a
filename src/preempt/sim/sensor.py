"""The simulated F/T sensor: MuJoCo's noise-free wrench, re-signed, plus project noise.

Frames and signs (checked against the real data, see docs/simulator.md): the sensor
frame has x along world x, y along -world y and z pointing down the tool (the site is
rotated 180 degrees about x). The reported wrench is the one the *environment exerts on
the tool*, referred to the sensor origin, after a tare at the start of the attempt.
Pressing down on the plate therefore gives F_z < 0, and a lateral push at the tip gives
T_x ~ -L F_y, T_y ~ +L F_x with the lever L = `sensor_to_tip` (~0.18 m in the real data).

MuJoCo's `force`/`torque` sensors report what the parent (wrist) exerts on the child
(gripper), so the raw reading is negated. MuJoCo's own `noise` attribute is metadata
only, hence noise here: a per-attempt bias, white noise per sample, and quantisation to
the real sensor's resolution, all drawn from one seeded numpy generator.
"""

from __future__ import annotations

import numpy as np

from preempt.sim.config import SensorConfig

__all__ = ["SensorNoise"]


class SensorNoise:
    """Bias + white noise + quantisation for one attempt, reproducible from `rng`."""

    def __init__(self, cfg: SensorConfig, rng: np.random.Generator) -> None:
        self._rng = rng
        self._sd = np.asarray(cfg.noise_sd, dtype=np.float64)
        self._quantum = np.asarray(cfg.quantum, dtype=np.float64)
        self.bias = rng.normal(0.0, 1.0, size=6) * np.asarray(cfg.bias_sd, dtype=np.float64)

    def apply(self, wrench: np.ndarray) -> np.ndarray:
        """The reported sample (6,) for a noise-free tared wrench (6,)."""
        noisy = wrench + self.bias + self._rng.normal(0.0, 1.0, size=6) * self._sd
        q = self._quantum
        return np.where(q > 0, np.round(noisy / np.where(q > 0, q, 1.0)) * q, noisy)
