"""Frames and screws on pinocchio (DESIGN.md, Conventions).

`iMj` is the pose of frame j in frame i (a `pin.SE3`); twists are [v; w] and wrenches
[f; m], which is pinocchio's Motion / Force ordering, so `iMj.action` is the 6x6 screw
transformation `iWj` of 001 eq. 7 and `iMj.dualAction` its dual for wrenches; use
`pin.log6` / `pin.exp6` directly (test/test_se3.py pins these conventions down).
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import pinocchio as pin

# The ROS quaternion order belongs to the message layer (which never imports the core);
# re-exported here for the sim and node users of quat_xyzw.
from physint_msgs_py.quaternion import quat_xyzw  # noqa: F401


def se3_from_xyz_rpy(xyz: Sequence[float], rpy: Sequence[float]) -> pin.SE3:
    """Pose from a translation (m) and roll-pitch-yaw angles (rad, R = Rz·Ry·Rx)."""
    return pin.SE3(pin.rpy.rpyToMatrix(*map(float, rpy)), np.asarray(xyz, dtype=float))


# --- per-step vector helpers: the same floating-point operations as the numpy functions
# they stand for (so the same bits), without their argument handling, which costs more
# than the arithmetic on 3- and 6-vectors in a 500 Hz loop.
def vec_norm(v: np.ndarray) -> float:
    """np.linalg.norm of a 1-D float vector: sqrt(v.dot(v)), as numpy computes it."""
    if v.flags.c_contiguous:
        return math.sqrt(v.dot(v))
    return float(np.linalg.norm(v))


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.cross of two 3-vectors (its products and differences, in its order)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation vector (rad) of the shortest rotation taking direction a onto b (zero when
    they are parallel or opposed)."""
    a = np.asarray(a, dtype=float) / np.linalg.norm(a)
    b = np.asarray(b, dtype=float) / np.linalg.norm(b)
    axis = cross3(a, b)
    s = float(np.linalg.norm(axis))
    c = float(a @ b)
    if s < 1e-12:
        return np.zeros(3)
    return axis / s * np.arctan2(s, c)


def cached_matrix(owner: object, name: str, M: pin.SE3, which: str) -> np.ndarray:
    """`M.action`, `M.dualAction` or `M.inverse().action` (`which`: 'action', 'dualAction',
    'inverse_action'), built once and kept on `owner` under `name` for as long as the same
    SE3 object is passed (a plan's fixed frames): pinocchio rebuilds the 6x6 matrix each
    time it is asked for it."""
    cached = owner.__dict__.get(name)
    if cached is None or cached[0] is not M:
        matrix = M.inverse().action if which == 'inverse_action' else getattr(M, which)
        cached = (M, np.array(matrix))
        owner.__dict__[name] = cached
    return cached[1]
