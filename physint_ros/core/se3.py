"""Frames and screws on pinocchio (DESIGN.md, Conventions).

`iMj` is the pose of frame j in frame i (a `pin.SE3`); twists are [v; w] and wrenches
[f; m], which is pinocchio's Motion / Force ordering, so `iMj.action` is the 6x6 screw
transformation `iWj` of 001 eq. 7 and `iMj.dualAction` its dual for wrenches; use
`pin.log6` / `pin.exp6` directly (test/test_se3.py pins these conventions down).
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
import pinocchio as pin

# The ROS quaternion order belongs to the message layer (which never imports the core);
# re-exported here for the sim and node users of quat_xyzw.
from physint_msgs_py.quaternion import quat_xyzw  # noqa: F401


def se3_from_xyz_rpy(xyz: Sequence[float], rpy: Sequence[float]) -> pin.SE3:
    """Pose from a translation (m) and roll-pitch-yaw angles (rad, R = Rz·Ry·Rx)."""
    return pin.SE3(pin.rpy.rpyToMatrix(*map(float, rpy)), np.asarray(xyz, dtype=float))
