"""Whole-task feasibility at plan time: can this arm do this plan, from here, all the way?

A plan fixes where the hand must be at the pre-grasp, at the grasp, and all along the task
motion (the part moved over its planned travel, carrying the grasp frame G). Reaching is a
Cartesian servo that cannot know it will fail: it stalls at a joint limit, at the edge of
the workspace or with an arm link against the furniture, and waits for its timeout. So the
planner asks the arm first (DESIGN.md, Planner contract; issue "every interaction"):

1. Flange poses: `base_M_e = base_M_world · world_M_O · O_M_G(s) · HMG*⁻¹ · EMH⁻¹` for the
   pre-grasp P, the grasp G and `task_samples` points s of the task motion (G carried by
   the DOF joint of the plan, `ObjectModel.object_M_part_at`; a lift translates along the
   world up).
2. IK at each pose (the shared damped-least-squares solver of `grasp_selection.comfort`),
   each seeded with the previous solution, as the arm moves continuously from one to the
   next; the pre-grasp from the start configuration, the ready posture and seeded draws.
3. Every configuration must keep `joint_margin_rad` from the joint limits, a flange
   Jacobian whose smallest singular value is at least `min_singular_value` (away from
   singularities) and its arm links `arm_clearance_m` clear of every box of the scene but
   the moving part (pinocchio + coal distances, `grasp_selection.collision`), the robot's
   pedestal and the floor included: the wrist F/T cannot feel an arm link, so this check
   is the only guard against pushing one into the furniture. One-finger grasps (a book
   tipped from its top, a slider pushed by a fingertip) also keep the rest of the hand
   (every hand geometry but the link at H) that clear from the grasp on: a finger laid
   along a row of books rested its proximal link on the taller neighbour and the palm on
   the next one, and the pad never pressed the part (measured, benchmark seed 0).
4. Where the preshape leaves freedom, the rotation of the hand about the approach axis
   Z_G (a half turn, which keeps every axis of G up to its sign; any quarter turn for
   one-finger grasps, redundant about Z, and ±30° when none of those is feasible), every
   variant is checked and the most comfortable feasible one is kept: the largest
   worst-case joint-limit margin over its configurations (004's end-state comfort,
   applied to the whole interaction). When no
   variant reaches the pre-grasp itself (out of reach or near a singularity: a palm-down
   pre-grasp 10 cm above a door handle at 1.05 m from the 0.5 m pedestal), the pre-grasp
   comes closer along the approach line, to each of `short_pregrasp_m` in turn (never
   under the believed pose's error at the part; the approach from there is guarded).
5. The pre-grasp stands off: the believed pose is wrong by up to a few centimetres at
   the part (±5° about the object's frame is 3 cm at 0.35 m), and the reach path arrives
   at the pre-grasp at path speed. A pre-grasp whose hand comes within
   `pregrasp_clearance_m` of a box (a palm that slides along the door face to the
   handle, fingertips in front of a drawer) gets a stand-off: the reach path ends at the
   hand moved along ±X_G, ±Y_G or ±Z_G by `pregrasp_shifts_m`, the first pose that
   clears it, and the grasp controller servoes from there to the pre-grasp and on to G,
   slower and compliant. When none clears it, the path ends at the pre-grasp (which
   passed the check above).
6. The reach: a joint-space path from the start configuration to the approved pre-grasp
   configuration (or its stand-off), straight when the arm and the hand (flange and
   palm) stay clear of every box by the first of `path_clearance_m` (5, then 3 cm) that
   some path keeps (`arm_clearance_m` when none does) (the pre-grasp itself is checked
   so, the grasped part included), else RRT-Connect
   (`grasp_selection.path`), so the task starts in the configuration that was approved.

7. A plan that carries its own arm path (pick and place: `joint_path`, the grasp
   selection's collision-checked path from the grasp configuration on) gets only the
   reach to it (`_reach_to_path`): the pre-grasp by continuation from the path's first
   configuration, so on its IK branch, and the path of 6 to there. A Cartesian reach
   picks its own branch: from the ready posture it ended with panda_joint7 5.4 rad from
   the planned grasp's in 6 of 20 pick-and-place draws (±5° / ±2 cm, seed 1), and the
   transport's flange poses then put link4 against the pillar or joint 7 at its limit.
   When the pre-grasp or the reach is not clear, the plan goes as it is (the Cartesian
   reach), with the reason in its `feasibility`.

`FeasibilityChecker.check` returns a `Feasibility`: the chosen (possibly rotated) plan with
`reach_path` and `feasibility` filled in, or `feasible=False` with a reason that names
what is out of reach (which pose, which joint, how far). Pure numpy + pinocchio + coal.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
import copy
import math
import time
from typing import Sequence

import coal
import numpy as np
import pinocchio as pin

from physint_msgs_py.records import Frame, PhysicalInteractionTask
from physint_ros.core import geometry as geo
from physint_ros.core.grasp_selection.collision import (ArmGeometry, as_obstacles,
                                                        CollisionScene, Obstacle,
                                                        SafetyRadii)
from physint_ros.core.grasp_selection.comfort import ComfortConfig, FlangeIK
from physint_ros.core.grasp_selection.path import interpolate, PathConfig, plan_path
from physint_ros.core.kinematics import ArmKinematics, PANDA_READY
from physint_ros.core.object_model import ObjectModel

ONE_FINGER = ('one_finger_frontal', 'one_finger_precision')
# The robot's surroundings the scene builder adds (sim/scene.py): the floor plane, as a
# thick box under z = 0, and the pedestal under a raised base (0.24 m square).
FLOOR = ('floor', (6.0, 6.0, 0.2), pin.SE3(np.eye(3), np.array([0.0, 0.0, -0.1])))
PEDESTAL_HALF_WIDTH = 0.12


@dataclass(frozen=True)
class FeasibilityConfig:
    """Margins of the whole-task check (rad, m)."""

    joint_margin_rad: float = 0.05      # kept from every joint limit
    min_singular_value: float = 0.02    # smallest singular value of the flange Jacobian
    arm_clearance_m: float = 0.002      # arm links to every box but the moving part (the
    #                                     door run passes link6 3-5 mm from the door face)
    pregrasp_clearance_m: float = 0.03  # the hand at the pre-grasp, off every box: the
    #                                     believed pose may be 2-5 cm off at the part
    pregrasp_shifts_m: tuple[float, ...] = (0.02, 0.04)   # tried along each axis of G
    short_pregrasp_m: tuple[float, ...] = (0.08, 0.06, 0.05)   # the pre-grasp distance when
    #                                     the planned one (0.10 m) is out of reach
    # the robot along the reach path, the widest first where it can be: under ±5° / ±2 cm
    # the shelf's books and the cabinet's other door sit up to 6 cm from where they are
    # believed; at 3 cm a finger struck them at path speed (52 N, book_grasp seed 1
    # trial 11; 27 N, sliding_door trial 16)
    path_clearance_m: tuple[float, ...] = (0.05, 0.03)
    task_samples: int = 4               # points of the task motion (besides its start)
    ik_seeds: int = 16                  # pre-grasp IK seeds (start, ready, seeded draws)
    comfortable_margin_rad: float = 0.3  # a chain this far from every limit ends the search
    path_resolution_rad: float = 0.05   # collision check of the reach path
    seed: int = 0                       # IK seed draws and RRT (numpy Generator)


@dataclass
class PoseCheck:
    """One pose of the task: its IK solution and what (if anything) is wrong with it."""

    name: str                           # 'pre-grasp', 'grasp', 'task 50%' ...
    base_M_e: pin.SE3
    q: np.ndarray | None = None
    problem: str = ''                   # '' when the configuration is acceptable
    margin_rad: float = 0.0             # worst joint-limit margin (rad)
    sigma_min: float = 0.0
    clearance_m: float = math.inf

    def to_dict(self) -> dict:
        return {'name': self.name, 'ok': not self.problem, 'problem': self.problem,
                'q': None if self.q is None else [float(v) for v in self.q],
                'margin_rad': float(self.margin_rad), 'sigma_min': float(self.sigma_min),
                'clearance_m': float(self.clearance_m) if math.isfinite(self.clearance_m)
                else None}


@dataclass
class Feasibility:
    """Outcome of the whole-task check (module docstring)."""

    feasible: bool
    reason: str
    plan: PhysicalInteractionTask | None = None      # the chosen variant, reach_path set
    checks: list[PoseCheck] = field(default_factory=list)
    variant_deg: float = 0.0
    reach_path: list[np.ndarray] = field(default_factory=list)
    elapsed_ms: float = 0.0
    variants: dict[str, str] = field(default_factory=dict)   # variant -> ok / problem

    def summary(self) -> dict:
        """The plan record's `feasibility` entry (JSON-ready)."""
        return {'feasible': self.feasible, 'reason': self.reason,
                'variant_deg': float(self.variant_deg), 'elapsed_ms': float(self.elapsed_ms),
                'variants': dict(self.variants), 'poses': [c.to_dict() for c in self.checks]}


def grasp_variants(preshape: str) -> tuple[float, ...]:
    """Rotations of the hand about Z_G (deg) that keep the grasp's meaning (step 4): a
    half turn keeps every axis of G up to sign (the redundant axis stays that axis; a
    hook then wraps the part from the other side), quarter turns only where Z_G itself is
    the redundant axis (one-finger grasps)."""
    if preshape in ONE_FINGER:
        return (0.0, 90.0, -90.0, 180.0)
    return (0.0, 180.0)


def fallback_variants(preshape: str) -> tuple[float, ...]:
    """Rotations about Z_G (deg) tried only when none of `grasp_variants` is feasible:
    ±30° for one-finger grasps. A finger pressing a book's top along the shelf put
    panda_joint5 or panda_joint7 within 0.05 rad of a limit in 9 of 20 draws of ±5° /
    ±2 cm where every quarter turn put the pre-grasp out of reach; turned 30° the press
    was feasible in all 9. Not among the first choices: preferred whenever feasible (it
    is more comfortable), the turned finger tipped fewer books (measured, 2 of 11 lost)."""
    return (30.0, -30.0) if preshape in ONE_FINGER else ()


def rotate_about_approach(plan: PhysicalInteractionTask, angle_deg: float
                          ) -> PhysicalInteractionTask:
    """The plan with G (and P, and T when T = G) turned by `angle_deg` about Z_G. The
    references in T are re-expressed so the task motion is unchanged."""
    if abs(angle_deg) < 1e-9:
        return plan
    Rz = pin.utils.rotate('z', math.radians(angle_deg))

    def turned(frame: Frame) -> Frame:
        oMf = frame.to_se3()                       # a frame of the plan, in O
        return _frame(pin.SE3(oMf.rotation @ Rz, oMf.translation))

    changes = {'grasp_frame': turned(plan.grasp_frame),
               'pregrasp_frame': turned(plan.pregrasp_frame),
               'notes': [*plan.notes, f'hand turned {angle_deg:+.0f} deg about Z_G '
                                      f'(whole-task feasibility)']}
    if plan.task_frame_placement == 'grasp_frame':
        changes['task_frame'] = turned(plan.task_frame)
        for key in ('v_ref', 'f_ref'):
            v = np.asarray(getattr(plan, key), dtype=float)
            changes[key] = [float(x) + 0.0 for x in
                            np.concatenate([Rz.T @ v[:3], Rz.T @ v[3:]])]
    return replace(plan, **changes)


def closer_pregrasp(plan: PhysicalInteractionTask, offset_m: float) -> PhysicalInteractionTask:
    """The plan with its pre-grasp P moved along the line from G to P to `offset_m` from
    G (same orientation): the approach keeps its axis, only its start comes closer."""
    o_M_g, o_M_p = plan.grasp_frame.to_se3(), plan.pregrasp_frame.to_se3()
    d = o_M_p.translation - o_M_g.translation
    n = float(np.linalg.norm(d))
    if n < 1e-9:
        return plan
    moved = pin.SE3(o_M_p.rotation, o_M_g.translation + d * (offset_m / n))
    return replace(plan, pregrasp_frame=_frame(moved), pregrasp_offset_m=float(offset_m),
                   notes=[*plan.notes, f'pre-grasp {1e3 * offset_m:.0f} mm from G, not '
                                       f'{1e3 * n:.0f}: the planned one is out of reach '
                                       f'(whole-task feasibility)'])


def _g_M_e(plan: PhysicalInteractionTask) -> pin.SE3:
    """The flange in G when the hand holds G at HMG*: HMG*⁻¹ · EMH⁻¹ (a G pose times this
    is the flange pose the IK solves for)."""
    return plan.HMG_star.to_se3().inverse() * plan.hand_frame.to_se3().inverse()


def _frame(iMj: pin.SE3) -> Frame:
    return Frame([float(v) + 0.0 for v in iMj.translation],
                 [[float(v) + 0.0 for v in row] for row in iMj.rotation])


def dof_part(model: ObjectModel, plan: PhysicalInteractionTask) -> str | None:
    """The part whose joint the task moves (planner step 2): the grasped part's own joint
    for turn / move, the door of a door handle push, else the nearest jointed ancestor."""
    part = model.part(plan.part)
    if plan.action in ('turn', 'move') and part.joint is not None and part.joint.moves:
        return part.name
    start = part.parent if plan.part_class == 'door_handle' and plan.action == 'push' \
        else part.name
    if start is None:
        return None
    anc = model.jointed_ancestor(start)
    return None if anc is None else anc.name


def task_motion(model: ObjectModel, plan: PhysicalInteractionTask, samples: int
                ) -> list[tuple[str, pin.SE3]]:
    """O_M_G at `samples` evenly spaced points of the planned travel, G carried by the
    task's DOF joint in the sense of the plan's direction (or lifted along world up)."""
    o_M_g = plan.grasp_frame.to_se3()
    travel = float(plan.limits.get('travel_joint', plan.limits.get('travel', 0.0)))
    if samples <= 0 or travel <= 0.0:
        return []
    fractions = [(k + 1) / samples for k in range(samples)]
    if plan.action == 'lift':
        up = geo.world_up(model)
        return [(f'task {100 * f:.0f}%',
                 pin.SE3(o_M_g.rotation, o_M_g.translation + f * travel * up))
                for f in fractions]
    dof = dof_part(model, plan)
    if dof is None:
        return []
    o_M_part = model.object_M_part(plan.part)
    part_M_g = o_M_part.actInv(o_M_g)

    def g_at(q: float) -> pin.SE3:
        return model.object_M_part_at(plan.part, {dof: q}) * part_M_g

    sign = _joint_sign(model, plan, dof, g_at)
    lo, hi = model.part(dof).joint.range or (-math.inf, math.inf)
    out = []
    for f in fractions:
        q = float(np.clip(sign * f * travel, lo, hi))
        out.append((f'task {100 * f:.0f}%', g_at(q)))
    return out


def _joint_sign(model: ObjectModel, plan: PhysicalInteractionTask, dof: str, g_at) -> float:
    """+1 when the plan's direction moves the DOF joint toward +, else -1 (finite
    difference of G's motion against the direction; a turn compares rotation axes)."""
    eps = 1e-4
    direction = np.asarray(plan.direction, dtype=float)
    M0, M1 = g_at(0.0), g_at(eps)
    if plan.part_class == 'knob':
        along = float(pin.log3(M1.rotation @ M0.rotation.T) @ direction)
    else:
        along = float((M1.translation - M0.translation) @ direction)
    if abs(along) < 1e-12:
        lo, hi = model.part(dof).joint.range or (0.0, 1.0)
        return 1.0 if hi > -lo else -1.0
    return 1.0 if along > 0 else -1.0


class _FingerGeometry:
    """The finger links of the model file (pinocchio, the full model with the hand
    joints), placed on the flange for a given set of finger joint angles."""

    SPREAD = ('f1_spread', 'f2_spread')       # the one `spread` command drives both

    def __init__(self, kin: ArmKinematics):
        self.model = pin.buildModelFromMJCF(str(kin.model_path))
        self.data = self.model.createData()
        self.geom = pin.buildGeomFromMJCF(self.model, str(kin.model_path),
                                          pin.GeometryType.COLLISION)
        self.gdata = pin.GeometryData(self.geom)
        self.ee = self.model.getFrameId('ee')
        self.fingers = [k for k, go in enumerate(self.geom.geometryObjects)
                        if self.model.frames[go.parentFrame].name.startswith(('f1_', 'f2_',
                                                                              'f3_'))]

    def geoms(self, arm: ArmGeometry, hand_joints: dict[str, float]) -> list:
        """_RobotGeom entries (group 'hand') of the finger links at `hand_joints`."""
        from physint_ros.core.grasp_selection.collision import _RobotGeom
        q = pin.neutral(self.model)
        for name, value in hand_joints.items():
            for joint in (self.SPREAD if name == 'spread' else (name,)):
                if self.model.existJointName(joint):
                    q[self.model.joints[self.model.getJointId(joint)].idx_q] = float(value)
        pin.framesForwardKinematics(self.model, self.data, q)
        pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata, q)
        o_M_e = self.data.oMf[self.ee]
        out = []
        for k in self.fingers:
            go = self.geom.geometryObjects[k]
            e_M_box = o_M_e.actInv(self.gdata.oMg[k])
            out.append(_RobotGeom(f'hand/{go.name}', 'hand', arm.ee_joint, arm.ee_frame,
                                  arm.joint_M_ee * e_M_box, go.geometry, 'hand'))
        return out


class _ArmSpace:
    """Arm and hand clear of the obstacles: the PathSpace of the reach path (RRT)."""

    def __init__(self, checker: 'FeasibilityChecker', scene: CollisionScene,
                 clearance: float):
        self.checker, self.scene, self.clearance = checker, scene, clearance
        self.lower, self.upper = scene.kin.lower, scene.kin.upper

    def is_valid(self, q: np.ndarray) -> bool:
        return self.scene.kin.within_limits(q) and \
            self.checker.arm_clearance(self.scene, q, 'robot') >= self.clearance

    def cost(self, q: np.ndarray) -> float:
        return 1.0


class FeasibilityChecker:
    """The whole-task check (module docstring). One per process: it loads the arm."""

    def __init__(self, kin: ArmKinematics | None = None,
                 config: FeasibilityConfig = FeasibilityConfig()):
        self.kin = kin or ArmKinematics()
        self.config = config
        self.ik = FlangeIK(self.kin, ComfortConfig(ik_iterations=100), margin=0.01)
        self._data = self.kin.model.createData()
        self._ee = self.kin.frame_id('ee')
        self.arm = ArmGeometry(self.kin)
        self._fingers = _FingerGeometry(self.kin)
        self._arms: dict[tuple, ArmGeometry] = {}

    # --- per configuration ------------------------------------------------------------
    FOLLOW_ITERATIONS = 12          # Newton steps from the previous sample's solution
    FOLLOW_MAX_STEP = 0.4           # rad per step at most (the linear range)

    def follow(self, base_M_e: pin.SE3, q_near: np.ndarray) -> np.ndarray | None:
        """IK of a flange pose near the previous one (the next sample of a continuous
        motion): plain Newton steps with damped least squares from `q_near` (pinocchio's
        CLIK), a few iterations; the limit-aware shared solver when that does not converge
        inside the joint limits."""
        model, data, fid = self.kin.model, self._data, self._ee
        q = np.asarray(q_near, dtype=float).copy()
        for _ in range(self.FOLLOW_ITERATIONS):
            pin.framesForwardKinematics(model, data, q)
            err = pin.log6(data.oMf[fid].actInv(base_M_e)).vector
            if float(np.linalg.norm(err)) < 1e-6:
                if self.kin.within_limits(q, -0.01):
                    return q
                break
            J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)
            dq = J.T @ np.linalg.solve(J @ J.T + 1e-8 * np.eye(6), err)
            peak = float(np.max(np.abs(dq)))
            q = q + (dq if peak <= self.FOLLOW_MAX_STEP else dq * (self.FOLLOW_MAX_STEP / peak))
        return self.ik.solve(base_M_e, q_near)

    def arm_with_fingers(self, hand_joints: dict[str, float]) -> ArmGeometry:
        """The arm's geometry with the fingers of the model file at `hand_joints` (the
        preshape the hand keeps while it reaches), rigid on the flange."""
        key = tuple(sorted((k, round(float(v), 4)) for k, v in hand_joints.items()))
        if key not in self._arms:
            arm = copy.copy(self.arm)
            arm.geoms = [*self.arm.geoms, *self._fingers.geoms(self.arm, hand_joints)]
            self._arms[key] = arm
        return self._arms[key]

    @staticmethod
    def _rows(scene: CollisionScene, which: str) -> np.ndarray:
        """The moving arm links ('arm': link0 stands on the pedestal), or those and the
        hand with its fingers ('robot'), as a mask over the scene's robot geometries."""
        if which == 'arm':
            return np.array([g.group == 'arm' and g.link != 'link0' for g in scene.robot])
        return np.array([g.link != 'link0' for g in scene.robot])

    def arm_clearance(self, scene: CollisionScene, q: np.ndarray, which: str = 'arm'
                      ) -> float:
        """Smallest distance (m) from an arm link ('arm') or any robot geometry
        ('robot': the hand and its fingers too) to an obstacle box at q."""
        d = scene.min_distances(q)
        arm = d[self._rows(scene, which)]
        return float(np.min(arm)) if arm.size else math.inf

    def _judge(self, check: PoseCheck, scene: CollisionScene, which: str) -> None:
        cfg = self.config
        q = check.q
        lower, upper = self.kin.lower, self.kin.upper
        room = np.minimum(q - lower, upper - q)
        j = int(np.argmin(room))
        check.margin_rad = float(room[j])
        check.sigma_min = float(np.linalg.svd(self.ik.jacobian(q), compute_uv=False)[-1])
        check.clearance_m = self.arm_clearance(scene, q, which)
        if check.margin_rad < cfg.joint_margin_rad:
            side = 'lower' if q[j] - lower[j] < upper[j] - q[j] else 'upper'
            check.problem = (f'{check.name}: {self.kin.joint_names[j]} at {q[j]:.3f} rad, '
                             f'{check.margin_rad:.3f} rad from its {side} limit (margin '
                             f'{cfg.joint_margin_rad:g})')
        elif check.sigma_min < cfg.min_singular_value:
            check.problem = (f'{check.name}: arm near a singularity (smallest singular value '
                             f'{check.sigma_min:.3f} < {cfg.min_singular_value:g})')
        elif check.clearance_m < cfg.arm_clearance_m:
            what = 'an arm link' if which == 'arm' else 'the arm or the hand'
            check.problem = (f'{check.name}: {what} {1e3 * check.clearance_m:.0f} mm '
                             f'from {self._nearest_obstacle(scene, q, which)} (clearance '
                             f'{1e3 * cfg.arm_clearance_m:.0f} mm)')

    @staticmethod
    def _hand_rows(scene: CollisionScene, plan: PhysicalInteractionTask) -> np.ndarray:
        """The hand's geometries but the one at H (the link whose pad touches the part),
        as a mask over the scene's robot geometries."""
        arm = scene.arm
        j_M_h = arm.joint_M_ee * plan.hand_frame.to_se3()
        point = coal.Sphere(1e-4)
        at_h = coal.Transform3s(np.eye(3), np.array(j_M_h.translation))
        hand = [k for k, g in enumerate(scene.robot) if g.group == 'hand']
        gap = [coal.distance(point, at_h, scene.robot[k].shape, coal.Transform3s(
            np.array(scene.robot[k].placement.rotation),
            np.array(scene.robot[k].placement.translation)), coal.DistanceRequest(),
            coal.DistanceResult()) for k in hand]
        rows = np.zeros(len(scene.robot), dtype=bool)
        rows[hand] = True
        if hand:
            rows[hand[int(np.argmin(gap))]] = False
        return rows

    def _judge_hand(self, check: PoseCheck, scene: CollisionScene, rows: np.ndarray
                    ) -> None:
        """A one-finger grasp's hand (`_hand_rows`) `arm_clearance_m` clear of every box
        but the moving part at check.q: the finger along a row of books put its proximal
        link on the taller neighbour and the palm against the next (measured)."""
        d = scene.min_distances(check.q)[rows]
        gap = float(np.min(d)) if d.size else math.inf
        if gap < self.config.arm_clearance_m:
            check.problem = (f'{check.name}: the hand {1e3 * gap:.0f} mm from '
                             f'{self._nearest_obstacle(scene, check.q, rows)} (clearance '
                             f'{1e3 * self.config.arm_clearance_m:.0f} mm; one finger on '
                             f'the part)')

    def _nearest_obstacle(self, scene: CollisionScene, q: np.ndarray,
                          which: str | np.ndarray) -> str:
        d = scene.pair_distances(q)
        rows = self._rows(scene, which) if isinstance(which, str) else which
        best, name = math.inf, '?'
        gm = scene.geom_model
        for k in range(scene.n_pairs):
            if scene.pair_self[k] or not rows[scene.pair_robot[k]]:
                continue
            if d[k] < best:
                pair = gm.collisionPairs[k]
                best = d[k]
                name = (f'{gm.geometryObjects[pair.second].name.removeprefix("obstacle/")} '
                        f'({gm.geometryObjects[pair.first].name})')
        return name

    def _unreachable(self, name: str, base_M_e: pin.SE3) -> str:
        bound = self.kin.reach_bound()
        shoulder, reach = bound if bound is not None else (np.array([0.0, 0.0, 0.333]), 0.85)
        dist = float(np.linalg.norm(base_M_e.translation - shoulder))
        xyz = ', '.join(f'{v:.2f}' for v in base_M_e.translation)
        return (f'{name}: no IK solution for the flange at ({xyz}) m in the base frame, '
                f'{dist:.2f} m from the shoulder (the arm reaches about {reach:.2f} m)')

    def _beyond_reach(self, targets: Sequence[tuple[str, pin.SE3]]) -> int | None:
        """The index of the first flange target further from the shoulder than any
        configuration reaches (`ArmKinematics.reach_bound`), else None: no IK seed can
        get there, so none is tried (a door 0.6 m too far was rejected after 1.2 s of
        failing IK on 2 cores, measured)."""
        bound = self.kin.reach_bound()
        if bound is None:
            return None
        shoulder, reach = bound
        return next((k for k, (_, M) in enumerate(targets)
                     if float(np.linalg.norm(M.translation - shoulder)) > reach), None)

    # --- the check ----------------------------------------------------------------------
    def scene(self, world_M_base: pin.SE3, models: Sequence[ObjectModel],
              world_M_object: dict[str, pin.SE3], moving: dict[str, set[str]],
              extra: Sequence[Obstacle] = (), arm: ArmGeometry | None = None
              ) -> CollisionScene:
        """Collision scene: every box of `models` at its (believed) pose but the parts in
        `moving[name]`, the floor, the pedestal under a raised base, and `extra`."""
        obstacles = [Obstacle(FLOOR[0], ((FLOOR[0], np.asarray(FLOOR[1]), FLOOR[2]),))]
        z = float(world_M_base.translation[2])
        if z > 0.02:
            # the pedestal's top is the base plane: keep 1 cm under it (link0 sits on it)
            xy = world_M_base.translation[:2]
            obstacles.append(Obstacle.box(
                'pedestal', (2 * PEDESTAL_HALF_WIDTH, 2 * PEDESTAL_HALF_WIDTH, z - 0.01),
                pin.SE3(np.eye(3), np.array([xy[0], xy[1], (z - 0.01) / 2]))))
        for model in models:
            wMo = world_M_object.get(model.name, model.world_M_object())
            skip = moving.get(model.name, set())
            boxes = tuple((p.name, np.asarray(p.size, dtype=float),
                           wMo * model.object_M_part(p.name)) for p in model
                          if p.name not in skip)
            if boxes:
                obstacles.append(Obstacle(model.name, boxes))
        obstacles += as_obstacles(list(extra))
        return CollisionScene(arm or self.arm, obstacles, world_M_base,
                              radii=SafetyRadii(arm=0.0, hand=0.0, object=0.0))

    def choose(self, plans: Sequence[PhysicalInteractionTask], model: ObjectModel,
               world_M_object: pin.SE3, world_M_base: pin.SE3,
               q_start: Sequence[float] | None = None,
               others: Sequence[ObjectModel] = ()) -> Feasibility:
        """The first of `plans` (the hand's posture alternatives, in its preference order:
        planner.plan_alternatives) the arm can carry out, checked as `check` does; when
        none can, the reason names each posture's problem."""
        if not plans:
            raise ValueError('FeasibilityChecker.choose: no plans')
        results = []
        for plan in plans:
            result = self.check(plan, model, world_M_object, world_M_base, q_start, others)
            if result.feasible:
                if results:
                    skipped = '; '.join(f'{p.hand_posture}: {r.reason}'
                                        for p, r in zip(plans, results))
                    result.plan.notes.append(f'posture {plan.hand_posture} (out of reach '
                                             f'with {skipped})')
                    result.plan.feasibility['passed_over'] = skipped
                    result.elapsed_ms += sum(r.elapsed_ms for r in results)
                return result
            results.append(result)
        if len(plans) == 1:
            return results[0]
        first = plans[0]
        where = f'{first.object}/{first.part} {first.action}'
        out = Feasibility(False, f'{where}: out of reach with every posture: ' + '; '.join(
            f'{p.hand_posture}: {r.reason.split(": out of reach: ", 1)[-1]}'
            for p, r in zip(plans, results)))
        out.elapsed_ms = sum(r.elapsed_ms for r in results)
        return out

    def check(self, plan: PhysicalInteractionTask, model: ObjectModel,
              world_M_object: pin.SE3, world_M_base: pin.SE3,
              q_start: Sequence[float] | None = None,
              others: Sequence[ObjectModel] = ()) -> Feasibility:
        """Check `plan` on `model` (believed at `world_M_object`) for the arm at
        `world_M_base` starting from `q_start` (default: the ready posture), with the
        other object models `others` as obstacles (module docstring)."""
        t0 = time.perf_counter()
        cfg = self.config
        q_start = np.asarray(PANDA_READY if q_start is None else q_start, dtype=float)
        if plan.joint_path:
            return self._reach_to_path(plan, model, world_M_object, world_M_base, q_start,
                                       others, t0)
        moving_root = dof_part(model, plan) or plan.part
        moving = {model.name: {moving_root, *(p.name for p in model.descendants(moving_root))}}
        models = [model, *[m for m in others if m.name != model.name]]
        poses = {model.name: world_M_object}
        scene = self.scene(world_M_base, models, poses, moving)     # the task: arm links
        # reach and pre-grasp: the arm, the hand and its preshaped fingers clear everything
        scene_all = self.scene(world_M_base, models, poses, {},
                               arm=self.arm_with_fingers(plan.hand_joint_targets))
        # one finger on the part: the rest of the hand clear of everything else (the
        # hand's rows once: no variant moves H on the hand)
        hand = None
        if plan.preshape in ONE_FINGER:
            scene_hand = self.scene(world_M_base, models, poses, moving,
                                    arm=self.arm_with_fingers(plan.hand_joint_targets))
            hand = (scene_hand, self._hand_rows(scene_hand, plan))
        base_M_o = world_M_base.actInv(world_M_object)
        rng = np.random.default_rng(cfg.seed)
        seeds = [q_start, PANDA_READY.copy()] + [rng.uniform(self.kin.lower, self.kin.upper)
                                                 for _ in range(max(0, cfg.ik_seeds - 2))]
        variants: dict[str, str] = {}
        best, first_problem = self._best_variant(plan, model, base_M_o, seeds, scene,
                                                 scene_all, variants, '', hand)
        closer = best is None and first_problem.startswith('pre-grasp') and \
            self._grasp_reachable(plan, base_M_o, seeds)   # else no closer one can help
        for d in cfg.short_pregrasp_m:
            if best is not None or not closer or d >= plan.pregrasp_offset_m - 1e-9:
                continue
            best, _ = self._best_variant(closer_pregrasp(plan, d), model, base_M_o, seeds,
                                         scene, scene_all, variants,
                                         f', pre-grasp {1e3 * d:.0f} mm', hand)
        elapsed = lambda: (time.perf_counter() - t0) * 1e3   # noqa: E731
        if best is None:
            where = f'{plan.object}/{plan.part} {plan.action}'
            result = Feasibility(False, f'{where}: out of reach: {first_problem}',
                                 variants=variants)
            result.elapsed_ms = elapsed()
            return result
        _, variant, checks, angle = best
        variant, q_reach = self._stand_off(variant, base_M_o, checks[0], scene_all)
        path = self._reach_path(scene_all, q_start, q_reach, rng)
        if path is None:
            where = f'{plan.object}/{plan.part} {plan.action}'
            result = Feasibility(False, f'{where}: no collision-free arm path from the start '
                                        f'configuration to the pre-grasp', checks=checks,
                                 variant_deg=angle, variants=variants)
            result.elapsed_ms = elapsed()
            return result
        result = Feasibility(True, 'feasible', None, checks, angle, path, variants=variants)
        result.elapsed_ms = elapsed()
        result.plan = replace(variant, reach_path=[[float(v) for v in q] for q in path],
                              feasibility=result.summary())
        return result

    PATH_PREGRASP_STEPS = 5      # continuation steps from the grasp back to the pre-grasp

    def _reach_to_path(self, plan: PhysicalInteractionTask, model: ObjectModel,
                       world_M_object: pin.SE3, world_M_base: pin.SE3, q_start: np.ndarray,
                       others: Sequence[ObjectModel], t0: float) -> Feasibility:
        """Step 7 of the module docstring: the reach of a plan with its own joint path."""
        models = [model, *[m for m in others if m.name != model.name]]
        scene_all = self.scene(world_M_base, models, {model.name: world_M_object}, {},
                               arm=self.arm_with_fingers(plan.hand_joint_targets))
        base_M_o = world_M_base.actInv(world_M_object)
        g_M_e = _g_M_e(plan)
        o_M_g, o_M_p = plan.grasp_frame.to_se3(), plan.pregrasp_frame.to_se3()
        q = np.asarray(plan.joint_path[0], dtype=float)
        n = self.PATH_PREGRASP_STEPS
        for k in range(1, n + 1):        # G -> P by continuation: the grasp's IK branch
            o_M_k = pin.SE3.Interpolate(o_M_g, o_M_p, k / n)
            q = self.follow(base_M_o * o_M_k * g_M_e, q)
            if q is None:
                break
        check = PoseCheck('pre-grasp', base_M_o * o_M_p * g_M_e, q)
        path = None
        if q is None:
            reason = 'the pre-grasp has no IK solution on the planned grasp\'s branch'
        else:       # clear of every box (the joint margins are the selection's own)
            check.clearance_m = self.arm_clearance(scene_all, q, 'robot')
            reason = '' if check.clearance_m >= self.config.arm_clearance_m else \
                (f'pre-grasp: the arm or the hand {1e3 * check.clearance_m:.0f} mm from '
                 f'{self._nearest_obstacle(scene_all, q, "robot")}')
            if not reason:
                path = self._reach_path(scene_all, q_start, q,
                                        np.random.default_rng(self.config.seed))
                reason = '' if path is not None else \
                    'no collision-free arm path from the start configuration to the pre-grasp'
        result = Feasibility(True, 'feasible' if path is not None else
                             f'feasible (the selection\'s path); Cartesian reach: {reason}',
                             checks=[check] if q is not None else [],
                             reach_path=path or [])
        result.elapsed_ms = (time.perf_counter() - t0) * 1e3
        result.plan = replace(plan, reach_path=[[float(v) for v in qk] for qk in path or []],
                              feasibility=result.summary())
        return result

    def _grasp_reachable(self, plan: PhysicalInteractionTask, base_M_o: pin.SE3,
                         seeds: Sequence[np.ndarray]) -> bool:
        """Has the grasp pose itself (any rotation about the approach) an IK solution from
        one of the seeds? (a cheap test before the closer pre-grasps: a part out of reach
        is rejected at once.)"""
        for angle in grasp_variants(plan.preshape):
            variant = rotate_about_approach(plan, angle)
            base_M_e = base_M_o * variant.grasp_frame.to_se3() * _g_M_e(variant)
            if self._beyond_reach([('grasp', base_M_e)]) == 0:
                continue
            if any(self.ik.solve(base_M_e, seed) is not None for seed in seeds):
                return True
        return False

    def _best_variant(self, plan: PhysicalInteractionTask, model: ObjectModel,
                      base_M_o: pin.SE3, seeds: Sequence[np.ndarray], scene: CollisionScene,
                      scene_all: CollisionScene, variants: dict[str, str], suffix: str,
                      hand: tuple[CollisionScene, np.ndarray] | None = None
                      ) -> tuple[tuple | None, str]:
        """((comfort, variant, checks, angle) of the most comfortable feasible rotation
        about the approach, or None; the first problem met), each variant's outcome in
        `variants` under its angle and `suffix` (module docstring, 4)."""
        best = None
        first_problem = ''
        first = grasp_variants(plan.preshape)
        for angle in (*first, *fallback_variants(plan.preshape)):
            if best is not None and angle not in first:
                break              # a first choice is feasible: no fallback
            variant = rotate_about_approach(plan, angle)
            checks = self._chain(variant, model, base_M_o, seeds, scene, scene_all, hand)
            problems = [c.problem for c in checks if c.problem]
            variants[f'{angle:+.0f} deg{suffix}'] = problems[0] if problems else 'ok'
            if problems:
                first_problem = first_problem or problems[0]
                continue
            comfort = min(c.margin_rad for c in checks)
            if best is None or comfort > best[0] + 1e-9:
                best = (comfort, variant, checks, angle)
            if comfort >= self.config.comfortable_margin_rad:
                break              # comfortable enough: the other variants cannot matter
        return best, first_problem

    def _chain(self, plan: PhysicalInteractionTask, model: ObjectModel, base_M_o: pin.SE3,
               seeds: Sequence[np.ndarray], scene: CollisionScene,
               scene_all: CollisionScene,
               hand: tuple[CollisionScene, np.ndarray] | None = None) -> list[PoseCheck]:
        """IK along pre-grasp -> grasp -> task samples from each pre-grasp seed in turn; the
        acceptable chain with the largest worst joint-limit margin wins (the search stops
        at the first one `comfortable_margin_rad` from every limit), else the chain that
        got furthest (its problem is the reason). `hand` (one-finger grasps: the scene
        without the part, `_hand_rows`): from the grasp on, the hand but the link at H
        also clears every box but the part."""
        g_M_e = _g_M_e(plan)
        poses = [('pre-grasp', plan.pregrasp_frame.to_se3()), ('grasp', plan.grasp_frame.to_se3()),
                 *task_motion(model, plan, self.config.task_samples)]
        targets = [(name, base_M_o * o_M_g * g_M_e) for name, o_M_g in poses]
        furthest: list[PoseCheck] | None = None
        best: tuple[float, list[PoseCheck]] | None = None
        beyond = self._beyond_reach(targets)
        for seed in seeds:
            checks = []
            q_prev = seed
            for k, (name, base_M_e) in enumerate(targets):
                check = PoseCheck(name, base_M_e)
                checks.append(check)
                if k == beyond:
                    check.problem = self._unreachable(name, base_M_e)
                    break
                # the pre-grasp from the seed with the limit-aware solver (its damped steps
                # stay on the seed's branch, as the arm's own differential IK does); the
                # rest of the motion by continuation from the previous configuration
                q = self.ik.solve(base_M_e, q_prev) if name == 'pre-grasp' else \
                    self.follow(base_M_e, q_prev)
                if q is None and name != 'pre-grasp':
                    q = self.ik.solve(base_M_e, seed)
                if q is None:
                    check.problem = self._unreachable(name, base_M_e)
                    break
                check.q = q
                if name == 'pre-grasp':      # the hand clears everything, the part too
                    self._judge(check, scene_all, 'robot')
                else:
                    self._judge(check, scene, 'arm')
                    if not check.problem and hand is not None:
                        self._judge_hand(check, *hand)
                if check.problem:
                    break
                q_prev = q
            if not any(c.problem for c in checks):
                comfort = min(c.margin_rad for c in checks)
                if best is None or comfort > best[0] + 1e-9:
                    best = (comfort, checks)
                if comfort >= self.config.comfortable_margin_rad:
                    break
            elif furthest is None or len(checks) > len(furthest):
                furthest = checks
            if beyond is not None and furthest is not None and len(furthest) > beyond:
                break                  # no seed gets past the target out of reach
        if best is not None:
            return best[1]
        return furthest or [PoseCheck('pre-grasp', targets[0][1], problem='no IK seeds')]

    def _stand_off(self, plan: PhysicalInteractionTask, base_M_o: pin.SE3, check: PoseCheck,
                   scene_all: CollisionScene) -> tuple[PhysicalInteractionTask, np.ndarray]:
        """(plan, the configuration the reach path ends in): the approved pre-grasp's, or
        a stand-off near it, the hand moved along an axis of G until it clears every box
        by `pregrasp_clearance_m` (module docstring, 5; the first clearing shift, smallest
        first). The hand then goes from the stand-off to the planned pre-grasp and on to
        the grasp at approach speed, so a hook still goes straight down behind its part."""
        cfg = self.config
        if check.clearance_m >= cfg.pregrasp_clearance_m:
            return plan, check.q
        g_M_e = _g_M_e(plan)
        o_M_p = plan.pregrasp_frame.to_se3()
        R = o_M_p.rotation
        for d in cfg.pregrasp_shifts_m:
            for axis, sign in ((0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0), (2, 1.0), (2, -1.0)):
                shifted = pin.SE3(R, o_M_p.translation + sign * d * R[:, axis])
                base_M_e = base_M_o * shifted * g_M_e
                q = self.follow(base_M_e, check.q)
                if q is None:
                    continue
                trial = PoseCheck('pre-grasp stand-off', base_M_e, q)
                self._judge(trial, scene_all, 'robot')
                if trial.problem or trial.clearance_m < cfg.pregrasp_clearance_m:
                    continue
                label = f'{"+" if sign > 0 else "-"}{"XYZ"[axis]}_G'
                return replace(plan, notes=[
                    *plan.notes, f'reach path to a stand-off {1e3 * d:.0f} mm along {label} '
                    f'of the pre-grasp: the hand {1e3 * check.clearance_m:.0f} mm from a box '
                    f'there, {1e3 * trial.clearance_m:.0f} mm here (pregrasp_clearance_m '
                    f'{1e3 * cfg.pregrasp_clearance_m:.0f} mm)']), q
        return plan, check.q

    def _reach_path(self, scene: CollisionScene, q_start: np.ndarray, q_goal: np.ndarray,
                    rng: np.random.Generator) -> list[np.ndarray] | None:
        """Straight joint-space segment when the robot stays clear, else RRT-Connect: first
        each of `path_clearance_m` off every box in turn (the believed pose is centimetres
        off; a finger that passes 2 mm over a book in the belief strikes it), or as much
        as the ends have; then, when no such path is found, `arm_clearance_m`."""
        cfg = self.config
        ends = min(self.arm_clearance(scene, q, 'robot') for q in (q_start, q_goal))
        wide = sorted({min(c, ends) for c in cfg.path_clearance_m
                       if min(c, ends) > cfg.arm_clearance_m}, reverse=True)
        pts = interpolate(q_start, q_goal, cfg.path_resolution_rad)
        for clearance in (*wide, cfg.arm_clearance_m):
            space = _ArmSpace(self, scene, clearance)
            if all(space.is_valid(q) for q in pts[1:]):
                return [q_start.copy(), q_goal.copy()]
            result = plan_path(space, q_start, q_goal, rng,
                               PathConfig(resolution=cfg.path_resolution_rad,
                                          fine_resolution=cfg.path_resolution_rad / 2,
                                          shortcut_rounds=20))
            if result.path is not None:
                return result.path
        return None


__all__ = ['Feasibility', 'FeasibilityChecker', 'FeasibilityConfig', 'PoseCheck',
           'closer_pregrasp', 'dof_part', 'grasp_variants', 'rotate_about_approach',
           'task_motion']
