"""Force/torque conditioning (DESIGN.md, Topics: ft/wrench_compensated; conventions.md).

The raw wrist reading is the wrench the hand exerts *on the sensor*, at the sensor
origin, in sensor axes: quasi-statically the hand's weight plus the external load.
`FTConditioner.step` returns the wrench the *environment exerts on the hand*, at the
sensor origin, in sensor axes: raw − gravity wrench of the hand (mass, centre of mass
in the sensor frame, sensor orientation in the world) − tare bias, low-passed.
"""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np


def _as_vec(value: Any, n: int, where: str) -> np.ndarray:
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (n,):
        if not np.isfinite(value).all():         # (the per-step case: a float vector)
            raise ValueError(f'{where}: expected {n} finite numbers, got {value!r}')
        return value
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ValueError(f'{where}: expected {n} finite numbers, got {value!r}')
    return arr


class FTConditioner:
    """Tare, first-order low-pass and hand-weight compensation of a wrist F/T sensor.

    mass (kg) and com_sensor (m, in the sensor frame) describe everything beyond the
    sensor; `cutoff_hz` is the low-pass cutoff (Hz, <= 0 disables the filter);
    `gravity_world` (m/s²) is gravity in world axes.
    """

    def __init__(self, mass: float, com_sensor: np.ndarray, cutoff_hz: float = 30.0,
                 gravity_world: np.ndarray = np.array([0.0, 0.0, -9.81])):
        if not np.isfinite(mass) or mass < 0.0:
            raise ValueError(f'FTConditioner: mass must be >= 0 kg, got {mass!r}')
        if not np.isfinite(cutoff_hz):
            raise ValueError(f'FTConditioner: cutoff_hz must be finite, got {cutoff_hz!r}')
        self.mass = float(mass)
        self.com_sensor = _as_vec(com_sensor, 3, 'FTConditioner.com_sensor')
        self.gravity_world = _as_vec(gravity_world, 3, 'FTConditioner.gravity_world')
        self.cutoff_hz = float(cutoff_hz)
        self.bias = np.zeros(6)
        self._tare_left = 0
        self._tare_sum = np.zeros(6)
        self._tare_count = 0
        self._filtered: np.ndarray | None = None
        self._t: float | None = None
        self.last_unfiltered = np.zeros(6)   # compensated, tared, before the low-pass

    @classmethod
    def from_hand_config(cls, hand: Mapping | Any, **kw) -> 'FTConditioner':
        """From a hand config mapping (config/hands/*.yaml: mass, center_of_mass) or any
        object carrying `mass` and `center_of_mass` (or a `config` mapping with them)."""
        cfg = hand
        if not isinstance(cfg, Mapping):
            cfg = getattr(hand, 'config', None)
            if not isinstance(cfg, Mapping):
                cfg = {'mass': getattr(hand, 'mass', None),
                       'center_of_mass': getattr(hand, 'center_of_mass', None)}
        if cfg.get('mass') is None or cfg.get('center_of_mass') is None:
            raise ValueError('FTConditioner.from_hand_config: the hand config needs "mass" and '
                             f'"center_of_mass", got keys {sorted(cfg)}')
        return cls(float(cfg['mass']), np.asarray(cfg['center_of_mass'], dtype=float), **kw)

    @property
    def taring(self) -> bool:
        """True while tare samples are still being collected."""
        return self._tare_left > 0

    def gravity_wrench(self, world_R_sensor: np.ndarray) -> np.ndarray:
        """Wrench [f; m] (N, N·m) the hand's weight puts on the sensor, in sensor axes."""
        R = np.asarray(world_R_sensor, dtype=float)
        if R.shape != (3, 3):
            raise ValueError(f'world_R_sensor must be 3x3, got shape {R.shape}')
        f_s = self.mass * (R.T @ self.gravity_world)
        f0, f1, f2 = f_s.tolist()             # [f; c x f], c x f as np.cross computes it
        c0, c1, c2 = self.com_sensor.tolist()
        return np.array([f0, f1, f2, c1 * f2 - c2 * f1, c2 * f0 - c0 * f2, c0 * f1 - c1 * f0])

    def tare(self, samples: int = 50) -> None:
        """Bias = mean residual (raw − gravity) of the next `samples` readings; the output
        stays at zero meanwhile (the hand must be free of contact)."""
        if samples < 1:
            raise ValueError(f'FTConditioner.tare: samples must be >= 1, got {samples}')
        self._tare_left = int(samples)
        self._tare_sum = np.zeros(6)
        self._tare_count = 0

    def reset_filter(self) -> None:
        self._filtered = None
        self._t = None

    def step(self, raw: np.ndarray, world_R_sensor: np.ndarray, t: float) -> np.ndarray:
        """Compensated wrench (environment on hand, sensor origin, sensor axes)."""
        raw = _as_vec(raw, 6, 'FTConditioner.step raw')
        residual = raw - self.gravity_wrench(world_R_sensor)
        if self._tare_left > 0:
            self._tare_sum += residual
            self._tare_count += 1
            self._tare_left -= 1
            if self._tare_left == 0:
                self.bias = self._tare_sum / self._tare_count
                self.reset_filter()
            self.last_unfiltered = np.zeros(6)
            self._t = float(t)
            return np.zeros(6)
        value = residual - self.bias
        self.last_unfiltered = value.copy()
        if self.cutoff_hz <= 0.0 or self._filtered is None or self._t is None:
            self._filtered = value
        else:
            dt = max(0.0, float(t) - self._t)
            tau = 1.0 / (2.0 * np.pi * self.cutoff_hz)
            alpha = dt / (dt + tau)
            self._filtered = self._filtered + alpha * (value - self._filtered)
        self._t = float(t)
        return self._filtered.copy()
