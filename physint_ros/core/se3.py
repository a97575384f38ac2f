"""Frames and screws on pinocchio (DESIGN.md, Conventions).

`iMj` is the pose of frame j in frame i (a `pin.SE3`); twists are [v; w] and wrenches
[f; m], which is pinocchio's Motion / Force ordering, so `iMj.action` is the 6x6 screw
transformation `iWj` of 001 eq. 7 and `iMj.dualAction` its dual for wrenches.
"""
from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import pinocchio as pin

# The ROS quaternion order belongs to the message layer (which never imports the core);
# re-exported here for the sim and node users of quat_xyzw.
from physint_msgs_py.quaternion import quat_xyzw  # noqa: F401


def se3_from_xyz_rpy(xyz: Sequence[float], rpy: Sequence[float]) -> pin.SE3:
    """Pose from a translation (m) and roll-pitch-yaw angles (rad, R = Rz·Ry·Rx)."""
    return pin.SE3(pin.rpy.rpyToMatrix(*map(float, rpy)), np.asarray(xyz, dtype=float))


def se3_from_xyz_R(xyz: Sequence[float], R: Sequence[Sequence[float]]) -> pin.SE3:
    """Pose from a translation (m) and a 3x3 rotation matrix (rows)."""
    return pin.SE3(np.asarray(R, dtype=float), np.asarray(xyz, dtype=float))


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
