"""Hand-made plans and small kinematic helpers for the control-core tests."""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from physint_msgs_py.records import Frame, PhysicalInteractionTask

# Grasp frame Z pointing down (world -Z), X along world +X: a handle approached from above.
G_DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


def make_plan(*, o_M_g: pin.SE3 | None = None, g_M_t: pin.SE3 | None = None,
              e_M_h: pin.SE3 | None = None, Sc=(1, 1, 1, 1, 0, 1), Sf=(0, 0, 0, 0, 0, 0),
              v_ref=(0, 0, 0.02, 0, 0, 0), f_ref=(0, 0, 0, 0, 0, 0),
              stiffness=(2000, 2000, 2000, 20, 20, 20), force_cap=15.0, travel=0.0,
              timeout=20.0, preshape='hook_power', posture='hook_power',
              joints=None, offset=0.10) -> PhysicalInteractionTask:
    """A hook-power style plan on an object whose frame O is the world frame."""
    o_M_g = o_M_g if o_M_g is not None else pin.SE3(G_DOWN, np.array([0.6, 0.0, 1.0]))
    g_M_t = g_M_t if g_M_t is not None else pin.SE3.Identity()
    e_M_h = e_M_h if e_M_h is not None else pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.11]))
    o_M_p = o_M_g * pin.SE3(np.eye(3), np.array([0.0, 0.0, -offset]))
    limits = {'force_cap_N': float(force_cap), 'timeout_s': float(timeout)}
    if travel:
        limits['travel'] = float(travel)
    joints = joints if joints is not None else {
        'spread': 0.0, 'f1_prox': 0.6, 'f1_dist': 0.6, 'f2_prox': 0.6, 'f2_dist': 0.6,
        'f3_prox': 1.6, 'f3_dist': 0.8}
    return PhysicalInteractionTask(
        object='thing', part='handle', part_class='door_handle', action='turn',
        preshape=preshape, hand='barrett', hand_posture=posture,
        hand_joint_targets={k: float(v) for k, v in joints.items()},
        hand_frame=Frame.from_se3(e_M_h), grasp_frame=Frame.from_se3(o_M_g),
        HMG_star=Frame.from_se3(pin.SE3.Identity()), Sc=list(Sc),
        task_frame=Frame.from_se3(o_M_g * g_M_t), v_ref=[float(v) for v in v_ref],
        f_ref=[float(v) for v in f_ref], Sf=list(Sf),
        stiffness=[float(v) for v in stiffness], limits=limits, pregrasp_offset_m=offset,
        pregrasp_frame=Frame.from_se3(o_M_p), approach='-Z_G', direction=[0.0, 0.0, -1.0],
        sense_known=True, gap=True, size_class='elongated')


def rot(axis, angle_deg) -> np.ndarray:
    axis = np.asarray(axis, dtype=float)
    return pin.exp3(axis / np.linalg.norm(axis) * np.radians(angle_deg))


def integrate(world_M_ee: pin.SE3, twist_ee: np.ndarray, dt: float) -> pin.SE3:
    """Kinematic flange: apply the flange twist (ee axes, about the ee origin) for dt."""
    return world_M_ee * pin.exp6(pin.Motion(np.asarray(twist_ee) * dt))


def random_se3(rng: np.random.Generator, scale: float = 0.2) -> pin.SE3:
    return pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3) * scale)
