"""Velocity and acceleration limiting of twists, shared by the grasp and task controllers.

Twists are [v; w] (m/s, rad/s). The linear and the angular parts are limited separately,
each by scaling its vector (the direction of motion is kept, only its speed changes), so
a limited straight-line reach stays a straight line.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physint_ros.core.se3 import vec_norm


def _clip_norm(vec: np.ndarray, max_norm: float) -> np.ndarray:
    norm = vec_norm(vec)
    if norm > max_norm > 0.0:
        return vec * (max_norm / norm)
    if max_norm <= 0.0:
        return np.zeros_like(vec)
    return vec


def clip_twist(twist: np.ndarray, v_max: float, w_max: float) -> np.ndarray:
    """Scale the linear part to at most `v_max` (m/s) and the angular to `w_max` (rad/s)."""
    if type(twist) is not np.ndarray or twist.dtype != np.float64:
        twist = np.asarray(twist, dtype=float)
    if twist.shape != (6,):
        raise ValueError(f'clip_twist: twist must have shape (6,), got {twist.shape}')
    return np.concatenate([_clip_norm(twist[:3], v_max), _clip_norm(twist[3:], w_max)])


def _clip_halves(vec: np.ndarray, max_lin: float, max_ang: float) -> np.ndarray:
    """`clip_twist` of a (6,) float array for the limiter's own use: the array itself when
    neither half is scaled (its values are what the concatenation would copy)."""
    lin, ang = vec[:3], vec[3:]
    c_lin, c_ang = _clip_norm(lin, max_lin), _clip_norm(ang, max_ang)
    if c_lin is lin and c_ang is ang:
        return vec
    return np.concatenate([c_lin, c_ang])


@dataclass
class TwistLimits:
    """Speed (m/s, rad/s) and acceleration (m/s², rad/s²) bounds of one twist channel.

    `a_brake` / `alpha_brake` bound the rate while the speed decreases (None: the same as
    `a_max` / `alpha_max`), so a controller can stop faster than it starts.
    """

    v_max: float = 0.10
    w_max: float = 0.5
    a_max: float = 0.5
    alpha_max: float = 2.0
    a_brake: float | None = None
    alpha_brake: float | None = None

    def __post_init__(self) -> None:
        for name in ('v_max', 'w_max', 'a_max', 'alpha_max', 'a_brake', 'alpha_brake'):
            value = getattr(self, name)
            if value is None and name in ('a_brake', 'alpha_brake'):
                continue
            if not np.isfinite(value) or value <= 0.0:
                raise ValueError(f'TwistLimits.{name} must be a positive number, got {value!r}')


class TwistLimiter:
    """Rate limiter for a twist channel: speed clip, then acceleration clip per step.

    `step(twist, t)` returns the twist actually commanded. The first call, and the first
    call after `reset()`, starts from rest (zero twist), so a command never jumps.
    """

    def __init__(self, limits: TwistLimits | None = None):
        self.limits = limits or TwistLimits()
        self._last = np.zeros(6)
        self._t: float | None = None

    @property
    def last(self) -> np.ndarray:
        return self._last.copy()

    def reset(self, twist: np.ndarray | None = None) -> None:
        """Forget the history; the next step ramps from `twist` (default: rest)."""
        self._last = np.zeros(6) if twist is None else np.asarray(twist, dtype=float).copy()
        self._t = None

    def stop(self, t: float) -> np.ndarray:
        """Immediate stop (stale input, safety): zero twist, and the next command ramps up
        from rest."""
        self._last = np.zeros(6)
        self._t = float(t)
        return np.zeros(6)

    def step(self, twist: np.ndarray, t: float) -> np.ndarray:
        lim = self.limits
        if type(twist) is np.ndarray and twist.dtype == np.float64 and twist.shape == (6,):
            wanted = _clip_halves(twist, lim.v_max, lim.w_max)
        else:
            wanted = clip_twist(twist, lim.v_max, lim.w_max)
        dt = 0.0 if self._t is None else max(0.0, float(t) - self._t)
        if self._t is None:
            # First command after a reset: one nominal millisecond of acceleration.
            dt = 1e-3
        self._t = float(t)
        delta = wanted - self._last
        a = lim.a_max
        if lim.a_brake is not None and vec_norm(wanted[:3]) < vec_norm(self._last[:3]):
            a = max(a, lim.a_brake)
        alpha = lim.alpha_max
        if lim.alpha_brake is not None \
                and vec_norm(wanted[3:]) < vec_norm(self._last[3:]):
            alpha = max(alpha, lim.alpha_brake)
        delta = _clip_halves(delta, a * dt, alpha * dt)
        self._last = self._last + delta
        return self._last.copy()
