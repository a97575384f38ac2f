"""Converters between numpy / pinocchio values and standard ROS messages.

Imports message classes only (geometry_msgs, sensor_msgs, std_msgs, builtin_interfaces):
no rclpy, so the core and tests can use them without a ROS graph.
"""
from __future__ import annotations

from typing import Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import (Point, Pose, PoseStamped, Quaternion, Twist, TwistStamped,
                               Vector3, Wrench, WrenchStamped)
import numpy as np
import pinocchio as pin
from std_msgs.msg import Header

from physint_msgs_py.quaternion import quat_xyzw, se3_from_xyz_quat


def time_msg(t: float) -> Time:
    """builtin_interfaces/Time from seconds (t >= 0)."""
    if not np.isfinite(t) or t < 0:
        raise ValueError(f'time_msg: expected finite seconds >= 0, got {t!r}')
    sec = int(t)
    return Time(sec=sec, nanosec=min(int(round((t - sec) * 1e9)), 999_999_999))


def time_from_msg(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def header(frame_id: str, t: float) -> Header:
    return Header(frame_id=frame_id, stamp=time_msg(t))


def _finite(values: np.ndarray, what: str) -> np.ndarray:
    if not np.all(np.isfinite(values)):
        raise ValueError(f'{what}: non-finite value in {values.tolist()}')
    return values


def pose_msg(iMj: pin.SE3) -> Pose:
    """Pose message of iMj (the frame_id of a stamped message names frame i)."""
    x, y, z, w = quat_xyzw(iMj.rotation)
    px, py, pz = (float(v) for v in iMj.translation)
    return Pose(position=Point(x=px, y=py, z=pz),
                orientation=Quaternion(x=float(x), y=float(y), z=float(z), w=float(w)))


def se3_from_pose_msg(msg: Pose) -> pin.SE3:
    """pin.SE3 from a Pose; raises ValueError on a non-finite or zero quaternion."""
    p, q = msg.position, msg.orientation
    xyz = _finite(np.array([p.x, p.y, p.z]), 'Pose.position')
    quat = _finite(np.array([q.x, q.y, q.z, q.w]), 'Pose.orientation')
    if np.linalg.norm(quat) < 1e-9:
        raise ValueError('Pose.orientation: zero quaternion')
    return se3_from_xyz_quat(xyz, quat)


def pose_stamped_msg(iMj: pin.SE3, frame_id: str, t: float) -> PoseStamped:
    """PoseStamped of iMj with frame_id = frame i, stamped t (s)."""
    return PoseStamped(header=header(frame_id, t), pose=pose_msg(iMj))


def _vec3(v: Sequence[float]) -> Vector3:
    return Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _arr3(v: Vector3) -> np.ndarray:
    return np.array([v.x, v.y, v.z], dtype=float)


def twist_msg(twist: Sequence[float]) -> Twist:
    """Twist from [v; w] (m/s, rad/s)."""
    twist = np.asarray(twist, dtype=float)
    if twist.shape != (6,):
        raise ValueError(f'twist_msg: expected 6 values [v; w], got shape {twist.shape}')
    return Twist(linear=_vec3(twist[:3]), angular=_vec3(twist[3:]))


def twist_from_msg(msg: Twist) -> np.ndarray:
    """[v; w] from a Twist; raises ValueError on NaN/inf."""
    return _finite(np.concatenate([_arr3(msg.linear), _arr3(msg.angular)]), 'Twist')


def twist_stamped_msg(twist: Sequence[float], frame_id: str, t: float) -> TwistStamped:
    return TwistStamped(header=header(frame_id, t), twist=twist_msg(twist))


def wrench_msg(wrench: Sequence[float]) -> Wrench:
    """Wrench from [f; m] (N, N·m)."""
    wrench = np.asarray(wrench, dtype=float)
    if wrench.shape != (6,):
        raise ValueError(f'wrench_msg: expected 6 values [f; m], got shape {wrench.shape}')
    return Wrench(force=_vec3(wrench[:3]), torque=_vec3(wrench[3:]))


def wrench_from_msg(msg: Wrench) -> np.ndarray:
    """[f; m] from a Wrench; raises ValueError on NaN/inf."""
    return _finite(np.concatenate([_arr3(msg.force), _arr3(msg.torque)]), 'Wrench')


def wrench_stamped_msg(wrench: Sequence[float], frame_id: str, t: float) -> WrenchStamped:
    return WrenchStamped(header=header(frame_id, t), wrench=wrench_msg(wrench))
