"""Frames and screws on pinocchio (DESIGN.md, Conventions).

`iMj` is the pose of frame j in frame i (a `pin.SE3`); twists are [v; w] and wrenches
[f; m], which is pinocchio's Motion / Force ordering, so `iMj.action` is the 6x6 screw
transformation `iWj` of 001 eq. 7 and `iMj.dualAction` its dual for wrenches.
"""
from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np
import pinocchio as pin


def se3_from_xyz_rpy(xyz: Sequence[float], rpy: Sequence[float]) -> pin.SE3:
    """Pose from a translation (m) and roll-pitch-yaw angles (rad, R = Rz·Ry·Rx)."""
    return pin.SE3(pin.rpy.rpyToMatrix(*map(float, rpy)), np.asarray(xyz, dtype=float))


def se3_from_xyz_R(xyz: Sequence[float], R: Sequence[Sequence[float]]) -> pin.SE3:
    """Pose from a translation (m) and a 3x3 rotation matrix (rows)."""
    return pin.SE3(np.asarray(R, dtype=float), np.asarray(xyz, dtype=float))


def se3_from_xyz_quat(xyz: Sequence[float], xyzw: Sequence[float]) -> pin.SE3:
    """Pose from a translation and a ROS-ordered quaternion (x, y, z, w)."""
    x, y, z, w = map(float, xyzw)
    quat = pin.Quaternion(w, x, y, z)
    quat.normalize()
    return pin.SE3(quat.matrix(), np.asarray(xyz, dtype=float))


def quat_xyzw(R: np.ndarray) -> np.ndarray:
    """ROS-ordered unit quaternion (x, y, z, w) of a rotation matrix."""
    return np.array(pin.Quaternion(np.asarray(R, dtype=float)).coeffs())


def twist_transform(iMj: pin.SE3) -> np.ndarray:
    """iWj: the 6x6 matrix taking a twist [v; w] expressed in j to the same twist in i."""
    return iMj.action


def wrench_transform(iMj: pin.SE3) -> np.ndarray:
    """The dual action: takes a wrench [f; m] expressed in j to the same wrench in i."""
    return iMj.dualAction


def log6(iMj: pin.SE3) -> np.ndarray:
    """Twist [v; w] whose unit-time exponential is iMj (pinocchio's log6)."""
    return np.array(pin.log6(iMj).vector)


def exp6(twist: Sequence[float]) -> pin.SE3:
    """Pose reached after a unit time at constant twist [v; w] (pinocchio's exp6)."""
    return pin.exp6(pin.Motion(np.asarray(twist, dtype=float)))


def frame_from_z(z_axis: Sequence[float], x_hint: Sequence[float],
                 origin: Sequence[float] = (0.0, 0.0, 0.0)) -> pin.SE3:
    """Right-handed frame with Z along `z_axis` and X as close to `x_hint` as possible.

    Raises ValueError when `x_hint` is parallel to `z_axis` or either is zero.
    """
    z = np.asarray(z_axis, dtype=float)
    nz = np.linalg.norm(z)
    if nz < 1e-12:
        raise ValueError(f'frame_from_z: z_axis must be non-zero, got {list(z_axis)}')
    z = z / nz
    x = np.asarray(x_hint, dtype=float)
    x = x - z * float(x @ z)
    nx = np.linalg.norm(x)
    if nx < 1e-9:
        raise ValueError(f'frame_from_z: x_hint {list(x_hint)} is parallel to z {list(z)}')
    x = x / nx
    y = np.cross(z, x)
    return pin.SE3(np.column_stack([x, y, z]), np.asarray(origin, dtype=float))


def frame_to_dict(iMj: pin.SE3) -> dict:
    """JSON form of a frame used by plans: {"xyz": [3], "R": [3x3 rows]}."""
    return {'xyz': [float(v) for v in iMj.translation],
            'R': [[float(v) for v in row] for row in iMj.rotation]}


def frame_from_dict(data: Mapping, where: str = 'frame') -> pin.SE3:
    """Inverse of frame_to_dict; accepts {"xyz", "R"} or {"xyz", "rpy"}.

    Raises ValueError naming `where` when the shape or the rotation is not valid.
    """
    if not isinstance(data, Mapping) or 'xyz' not in data:
        raise ValueError(f'{where}: expected a mapping with "xyz" and "R" or "rpy", got {data!r}')
    xyz = np.asarray(data['xyz'], dtype=float)
    if xyz.shape != (3,) or not np.all(np.isfinite(xyz)):
        raise ValueError(f'{where}.xyz: expected 3 finite numbers, got {data["xyz"]!r}')
    if 'R' in data:
        R = np.asarray(data['R'], dtype=float)
        if R.shape != (3, 3) or not np.allclose(R @ R.T, np.eye(3), atol=1e-6) \
                or np.linalg.det(R) < 0:
            raise ValueError(f'{where}.R: expected a 3x3 rotation matrix, got {data["R"]!r}')
        return pin.SE3(R, xyz)
    if 'rpy' in data:
        rpy = np.asarray(data['rpy'], dtype=float)
        if rpy.shape != (3,) or not np.all(np.isfinite(rpy)):
            raise ValueError(f'{where}.rpy: expected 3 finite angles, got {data["rpy"]!r}')
        return se3_from_xyz_rpy(xyz, rpy)
    raise ValueError(f'{where}: expected "R" or "rpy" next to "xyz", got keys {sorted(data)}')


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
