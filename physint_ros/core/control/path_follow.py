"""Following a planned arm joint path through the Cartesian twist interface.

The emulator (like a real arm's Cartesian interface) takes flange twists, not joint
targets. A collision-checked joint path q_0 ... q_N is followed by tracking the flange
poses FK(q_k) of the path resampled so that no joint moves more than `resample_rad`
between waypoints. The flange poses fix six of the arm's seven joints; the seventh (the
self-motion) is held on the path by sending the current waypoint's joint vector as the
posture reference of the arm's null space (`posture`). The law is eq. 4 of 001 on the
pose error to the current waypoint, `v = λ·h(eMe*_k)` (h = translation, axis-angle),
plus a feed-forward along the segment k -> k+1; k advances on tolerance, or once the next
waypoint is nearer than the current one (the hand has passed it).
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import pinocchio as pin

from physint_ros.core.kinematics import ArmKinematics
from physint_ros.core.se3 import vec_norm


def pose_error(iMj: pin.SE3) -> np.ndarray:
    """h = (t, uθ) of iMj: translation (m) and axis-angle (rad), 001 eq. 4."""
    return np.concatenate([np.array(iMj.translation), pin.log3(np.array(iMj.rotation))])


def dense_path(joint_path: Sequence[Sequence[float]], nq: int,
               resample_rad: float) -> list[np.ndarray]:
    """The path resampled so that no joint moves more than `resample_rad` between
    consecutive points (rad)."""
    path = np.asarray(joint_path, dtype=float)
    if path.ndim != 2 or path.shape[1] != nq or len(path) < 1:
        raise ValueError(f'joint_path: expected (N, {nq}) joint angles, got shape '
                         f'{path.shape}')
    dense = [path[0]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / resample_rad)))
        dense += [a + (b - a) * (i / n) for i in range(1, n + 1)]
    return dense


def flange_waypoints(joint_path: Sequence[Sequence[float]], kin: ArmKinematics,
                     world_M_base: pin.SE3, resample_rad: float) -> list[pin.SE3]:
    """world_M_ee of the path resampled so that no joint moves more than `resample_rad`
    between consecutive waypoints (rad)."""
    return [world_M_base * kin.flange_pose(q)
            for q in dense_path(joint_path, kin.nq, resample_rad)]


class PathFollower:
    """Waypoint tracking (module docstring). `reference(world_M_ee)` gives the flange twist
    in ee axes (before any speed limit) and whether the last waypoint is reached within
    `final_tol_m` / `final_tol_deg`."""

    def __init__(self, waypoints: Sequence[pin.SE3], *, joints: Sequence[np.ndarray] = (),
                 gain: float = 3.0,
                 v_ff: float = 0.1, switch_tol_m: float = 0.015, switch_tol_deg: float = 5.0,
                 final_tol_m: float = 0.01, final_tol_deg: float = 3.0,
                 char_length_m: float = 0.1, ff_fade_m: float = 0.04):
        if not waypoints:
            raise ValueError('PathFollower: no waypoints')
        self.waypoints = list(waypoints)
        self.joints = list(joints)        # the joint vector of each waypoint, when known
        if self.joints and len(self.joints) != len(self.waypoints):
            raise ValueError(f'PathFollower: {len(self.joints)} joint vectors for '
                             f'{len(self.waypoints)} waypoints')
        self.gain, self.v_ff = float(gain), float(v_ff)
        self.switch_tol = (float(switch_tol_m), float(switch_tol_deg))
        self.final_tol = (float(final_tol_m), float(final_tol_deg))
        self.char_length, self.ff_fade = float(char_length_m), float(ff_fade_m)
        self.k = 0

    @property
    def posture(self) -> np.ndarray | None:
        """The joint vector of the current waypoint (the null-space posture reference that
        keeps the arm on the planned path's redundancy), when the path gave joints."""
        return self.joints[self.k] if self.joints else None

    @property
    def last(self) -> bool:
        return self.k == len(self.waypoints) - 1

    def distance(self, world_M_ee: pin.SE3, k: int) -> float:
        """Pose distance to waypoint k: metres + char_length x radians."""
        return self._distance_of(pose_error(world_M_ee.actInv(self.waypoints[k])))

    def _distance_of(self, h: np.ndarray) -> float:
        """`distance` from the pose error h to the waypoint."""
        return float(vec_norm(h[:3]) + self.char_length * vec_norm(h[3:]))

    def _within(self, h: np.ndarray, tol: tuple[float, float]) -> bool:
        return bool(vec_norm(h[:3]) <= tol[0]
                    and math.degrees(vec_norm(h[3:])) <= tol[1])    # (= np.degrees)

    def feed_forward(self, world_M_ee: pin.SE3, speed: float) -> np.ndarray:
        """Twist along the segment k -> k+1 at `speed` (m/s, rotations by char_length),
        in ee axes."""
        if self.last:
            return np.zeros(6)
        a, b = self.waypoints[self.k], self.waypoints[self.k + 1]
        cached = self.__dict__.get('_segment')          # the segment's own terms, per k
        if cached is None or cached[0] is not a or cached[1] is not b:
            seg = pose_error(a.actInv(b))                   # in the frame of waypoint k
            size = max(vec_norm(seg[:3]), vec_norm(seg[3:]) * self.char_length)
            cached = self._segment = (a, b, seg, size, a.rotation)
        seg, size = cached[2], cached[3]
        if size < 1e-9:
            return np.zeros(6)
        e_R_a = world_M_ee.rotation.T @ cached[4]          # waypoint axes -> ee axes
        return np.concatenate([e_R_a @ seg[:3], e_R_a @ seg[3:]]) * (speed / size)

    def advance(self, world_M_ee: pin.SE3) -> np.ndarray:
        """Switch waypoints as far as the rule allows; the pose error to the current one.
        Switch on tolerance, or when the next waypoint is no farther than the current one
        (each pose error computed once: the one of the next waypoint becomes the current
        one's when it switches)."""
        h = pose_error(world_M_ee.actInv(self.waypoints[self.k]))
        while not self.last:
            if self._within(h, self.switch_tol):
                self.k += 1
                h = pose_error(world_M_ee.actInv(self.waypoints[self.k]))
                continue
            h_next = pose_error(world_M_ee.actInv(self.waypoints[self.k + 1]))
            if self._distance_of(h_next) > self._distance_of(h):
                break
            self.k += 1
            h = h_next
        return h

    def reference(self, world_M_ee: pin.SE3, speed: float | None = None
                  ) -> tuple[np.ndarray, bool]:
        """(flange twist [v; w] in ee axes, arrived at the last waypoint)."""
        h = self.advance(world_M_ee)
        arrived = self.last and self._within(h, self.final_tol)
        ff = self.feed_forward(world_M_ee, self.v_ff if speed is None else speed)
        ff = ff * max(0.0, 1.0 - self._distance_of(h) / self.ff_fade)     # distance(k)
        return self.gain * h + ff, arrived
