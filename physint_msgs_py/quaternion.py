"""ROS-ordered quaternions (x, y, z, w) to and from pinocchio rotations.

Pure numpy + pinocchio (no message classes, no rclpy), so the message layer owns the ROS
quaternion order and the core (`physint_ros.core.se3`) re-exports it rather than the
message layer reaching up into the core.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
import pinocchio as pin


def quat_xyzw(R: np.ndarray) -> np.ndarray:
    """ROS-ordered unit quaternion (x, y, z, w) of a 3x3 rotation matrix."""
    return np.array(pin.Quaternion(np.asarray(R, dtype=float)).coeffs())


def se3_from_xyz_quat(xyz: Sequence[float], xyzw: Sequence[float]) -> pin.SE3:
    """Pose from a translation (m) and a ROS-ordered quaternion (x, y, z, w), normalised."""
    x, y, z, w = map(float, xyzw)
    quat = pin.Quaternion(w, x, y, z)
    quat.normalize()
    return pin.SE3(quat.matrix(), np.asarray(xyz, dtype=float))
