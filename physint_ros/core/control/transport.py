"""Transport controller of pick and place (004's path executed with 001 eq. 4 tracking).

The task phase of a plan with a `joint_path` (core.pick_place): once the grasp controller
has closed on the selected grasp (`grasp_phase == 'interacting'`), follow the flange poses
FK(q_i) of the planned joint path (resampled in joint space at `resample_rad`, so the
Cartesian references stay on the collision-checked path), with q_i as the arm's null-space
posture reference (`TaskOutputs.posture`, as core.control.path_follow does), then release
and retreat.

Stages (TransportOutputs.stage):
- wait: the grasp is not closed yet; zero twist.
- transport: from where the grasp was made (the flange's offset from the nearest
  waypoint fades out along the path, `_from_the_grasp`), reference = waypoint k
  (world_M_e*_k = world_M_base . FK(q_k)); the twist of the flange in ee axes is eq. 4
  of 001 on the pose error, `v = λ·h(eMe*_k)`
  (h = translation, axis-angle), plus a feed-forward along the segment k -> k+1 at
  `v_ff` (m/s); speed and acceleration limited (TwistLimiter). k advances when the error
  is within `switch_tol_m` / `switch_tol_deg`. The F/T is monitored: a change of the
  compensated force (or torque) from its value when the transport started beyond the
  plan's `force_cap_N` (`torque_cap_Nm`) is an unexpected contact: stop, `failed`.
- lower: the waypoints within `lower_zone_m` of the place pose (the straight descent
  onto the support, turned about the approach axis by the part's turn in the hand that
  the grasp-link estimate reads, `_place_through`): the same tracking at `v_lower`;
  the support is expected, so a force
  change beyond `place_force_N` from the wrench at the descent's start (the object
  hanging free; the one at the transport's start may still hold the hand's press on
  the pick support: 6 N of it released on the way read as the support and dropped a
  block from 3 cm, measured), or `place_offload` of the held weight taken off the hand,
  ends the descent early (placed on the support).
- release: the arm holds the place pose, the fingers go back to the preshape
  (`finger_targets`, overriding the grasp controller's) for `release_s`.
- retreat: the hand moves back along -Z_H by `retreat_m`; then `done`.

Frames: `world`, the arm base at `world_M_base`, the flange `ee`, the sensor frame at
`ee_M_sensor`, H = `plan.hand_frame` (EMH). Pure numpy + pinocchio.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any

import numpy as np
import pinocchio as pin

from physint_msgs_py.records import PhysicalInteractionTask, TaskStatus
from physint_ros.core.control.limits import TwistLimiter, TwistLimits
from physint_ros.core.control.path_follow import dense_path
from physint_ros.core.control.task_controller import TaskInputs, TaskOutputs
from physint_ros.core.kinematics import ArmKinematics
from physint_ros.core.se3 import vec_norm

STAGES = ('wait', 'transport', 'lower', 'release', 'retreat', 'done', 'failed')


@dataclass
class TransportOutputs(TaskOutputs):
    """TaskOutputs plus the stage and the finger targets while releasing (None: the grasp
    controller's targets stand)."""

    stage: str = 'wait'
    finger_targets: dict[str, float] | None = None
    waypoint: int = 0
    tracking_error_m: float = 0.0


def _h(iMj: pin.SE3) -> np.ndarray:
    """(translation (m), axis-angle (rad)) of iMj: 001 eq. 4's pose vector."""
    return np.concatenate([np.array(iMj.translation), pin.log3(np.array(iMj.rotation))])


class TransportController:
    """Follow the plan's joint path with the object held, lower, release, retreat (module
    docstring). Same step interface as TaskController (TaskInputs -> TaskOutputs).

    plan: a PhysicalInteractionTask with a non-empty `joint_path`; world_M_base: the arm
    base; kin: the arm kinematics (default: the package's Panda). Params: `DEFAULTS`.
    """

    DEFAULTS = {
        'gain': 3.0,                    # λ of eq. 4 (1/s)
        'v_ff': 0.08,                   # feed-forward speed along the path (m/s)
        'v_lower': 0.03,                # feed-forward speed of the descent (m/s)
        'v_max': 0.15, 'w_max': 0.6, 'a_max': 0.4, 'alpha_max': 1.5,
        'resample_rad': 0.03,           # joint step of the reference waypoints (rad)
        'switch_tol_m': 0.012, 'switch_tol_deg': 4.0,
        'final_tol_m': 0.002, 'final_tol_deg': 1.0,
        'final_settle_s': 0.3,          # hold at the place pose before releasing
        'lower_zone_m': 0.06,           # waypoints this close to the place pose: descent
        # support felt during the descent (force change, N). 4 N: on the 30 Hz compensated
        # wrench the nodes and the lockstep loop share, the 0.12 kg block settling on the
        # table peaks at 4-5.3 N (measured); 6 N (set on a 60 Hz signal) was never reached
        # and the hand hunted 3-5 mm above the place pose until the transport timeout.
        'place_force_N': 4.0,
        'place_offload': 0.8,           # ... or this fraction of the held weight left the hand
        'min_weight_N': 0.5,            # (only a weight the F/T resolves)
        'contact_persist_s': 0.02,      # an unexpected contact must last this long
        'release_s': 1.0, 'retreat_m': 0.08,
        'char_length_m': 0.1,           # rotation -> length in the feed-forward (m/rad)
        'ff_fade_m': 0.04,              # the feed-forward fades out with the tracking error
        'timeout_s': None,              # None: plan.limits.timeout_s (from the transport start)
    }

    def __init__(self, plan: PhysicalInteractionTask, world_M_base: pin.SE3,
                 ee_M_sensor: pin.SE3 = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.03])),
                 kin: ArmKinematics | None = None, **params: Any):
        unknown = sorted(set(params) - set(self.DEFAULTS))
        if unknown:
            raise ValueError(f'TransportController: unknown parameter(s) {unknown} '
                             f'(known: {sorted(self.DEFAULTS)})')
        if not plan.joint_path:
            raise ValueError('TransportController: the plan has no joint_path (not a '
                             'pick_place plan)')
        self.params = {**self.DEFAULTS, **params}
        prm = self.params
        self.plan = plan
        self.kin = kin or ArmKinematics()
        self.world_M_base = world_M_base
        self.ee_M_sensor = ee_M_sensor
        self.ee_M_hand = plan.hand_frame.to_se3()
        self.hMg_star = plan.HMG_star.to_se3()
        self.joints = dense_path(plan.joint_path, self.kin.nq, prm['resample_rad'])
        self.waypoints = [world_M_base * self.kin.flange_pose(q) for q in self.joints]
        final = self.waypoints[-1].translation
        self.n_transport = next((i for i, M in enumerate(self.waypoints)
                                 if i > 0 and all(np.linalg.norm(W.translation - final)
                                                  <= prm['lower_zone_m']
                                                  for W in self.waypoints[i:])),
                                len(self.waypoints) - 1)
        lim = plan.limits
        self.force_cap = float(lim.get('force_cap_N', 15.0))
        self.torque_cap = float(lim.get('torque_cap_Nm', 3.0))
        self.timeout = float(prm['timeout_s'] if prm['timeout_s'] is not None
                             else lim.get('timeout_s', 60.0))
        self.limiter = TwistLimiter(TwistLimits(prm['v_max'], prm['w_max'], prm['a_max'],
                                                prm['alpha_max']))
        self.stage = 'wait'
        self.phase = 'idle'
        self.reason = ''
        self.k = 0
        self.kind = 'transport'
        self.dir_t = np.zeros(3)            # no task direction: force_along_task = 0
        self.travel = 0.0
        self.peak_force_along_task = 0.0
        self.peak_contact_force = 0.0       # |f - f0| during the transport (N)
        self._w0: np.ndarray | None = None
        self._t_stage = 0.0
        self._t_start: float | None = None
        self._contact_since: float | None = None
        self._hold: pin.SE3 | None = None
        self._last_p: np.ndarray | None = None
        self._arrived_t: float | None = None
        self._retreat: pin.SE3 | None = None
        self.place_turn = 0.0               # the descent turned by the in-hand turn (rad)

    # --- helpers --------------------------------------------------------------------------
    def ee_M_task(self, hMg: pin.SE3 | None = None) -> pin.SE3:
        """EMT = EMH . HMG . GMT with T = G (the plan's task frame is the grasp frame)."""
        hMg = self.hMg_star if hMg is None else hMg
        return self.ee_M_hand * hMg

    def hand_on_object_in_task(self, wrench_s: np.ndarray, hMg: pin.SE3 | None = None
                               ) -> np.ndarray:
        """Wrench the hand exerts on the object, at T, in T (conventions: the negated
        compensated wrench moved from the sensor)."""
        t_M_s = self.ee_M_task(hMg).actInv(self.ee_M_sensor)
        return -(t_M_s.dualAction @ np.asarray(wrench_s, dtype=float))

    def _set_stage(self, stage: str, t: float, reason: str = '') -> None:
        if stage != self.stage:
            self.stage = stage
            self._t_stage = t
            if reason:
                self.reason = reason

    def _track(self, world_M_ee: pin.SE3, target: pin.SE3, ff: np.ndarray, t: float,
               h: np.ndarray | None = None) -> np.ndarray:
        """Eq. 4 toward `target` plus the feed-forward, limited; `h`: the pose error to the
        target when the caller has it (the same value as recomputing it)."""
        if h is None:
            h = _h(world_M_ee.actInv(target))
        v = self.params['gain'] * h + ff
        return self.limiter.step(v, t)

    def _feed_forward(self, world_M_ee: pin.SE3, k: int, speed: float) -> np.ndarray:
        if k + 1 >= len(self.waypoints):
            return np.zeros(6)
        a, b = self.waypoints[k], self.waypoints[k + 1]
        cached = self.__dict__.get('_segment')          # the segment's own terms, per k
        if cached is None or cached[0] is not a or cached[1] is not b:
            seg = _h(a.actInv(b))                           # in the frame of waypoint k
            size = max(vec_norm(seg[:3]), vec_norm(seg[3:]) * self.params['char_length_m'])
            cached = self._segment = (a, b, seg, size, a.rotation)
        seg, size = cached[2], cached[3]
        if size < 1e-9:
            return np.zeros(6)
        e_R_a = world_M_ee.rotation.T @ cached[4]          # waypoint axes -> ee axes
        seg = np.concatenate([e_R_a @ seg[:3], e_R_a @ seg[3:]])
        return seg * (speed / size)

    def _out(self, twist: np.ndarray, t: float, fingers=None, err: float = 0.0
             ) -> TransportOutputs:
        status = TaskStatus(phase=self.phase, reason=self.reason,
                            request_id=self.plan.request_id, stamp=float(t),
                            travel=float(self.travel))
        # the tracked waypoint's joints: the null-space posture that keeps the elbow on
        # the checked path (the flange poses fix six of the seven joints)
        posture = self.joints[self.k] if self.stage not in ('wait', 'done', 'failed') \
            else None
        return TransportOutputs(np.asarray(twist, dtype=float), status, 0.0, self.travel,
                                posture, stage=self.stage, finger_targets=fingers,
                                waypoint=self.k, tracking_error_m=err)

    def _fail(self, t: float, reason: str) -> TransportOutputs:
        self.phase = 'failed'
        self._set_stage('failed', t, reason)
        self.reason = reason
        return self._out(self.limiter.stop(t), t)

    def abort(self, reason: str, t: float) -> TransportOutputs:
        """Fail now with `reason` (an input lost for too long, seen by the node)."""
        return self._fail(float(t), reason)

    # --- step ------------------------------------------------------------------------------
    def step(self, inputs: TaskInputs, t: float) -> TransportOutputs:
        """One control step at time t (s): the flange twist (ee axes) and the stage."""
        prm = self.params
        t = float(t)
        world_M_ee = inputs.world_M_ee
        if self.stage == 'done':
            return self._out(self.limiter.stop(t), t, dict(self.plan.hand_joint_targets))
        if self.stage == 'failed':
            return self._out(self.limiter.stop(t), t)
        if inputs.grasp_phase == 'failed':
            return self._fail(t, 'grasp failed')
        if self.stage == 'wait':
            if inputs.grasp_phase != 'interacting' or inputs.wrench_hand is None:
                return self._out(self.limiter.stop(t), t)
            self._t_start = t
            self._w0 = np.asarray(inputs.wrench_hand, dtype=float).copy()
            self.phase = 'interacting'
            self.k = self._nearest(world_M_ee)
            self._from_the_grasp(world_M_ee, self.k)
            self._set_stage('transport', t, 'transport along the planned path')
        if self._t_start is not None and t - self._t_start > self.timeout:
            return self._fail(t, f'transport timeout after {self.timeout:.1f} s '
                                 f'(stage {self.stage}, waypoint {self.k}/'
                                 f'{len(self.waypoints) - 1})')
        if inputs.wrench_hand is None:             # stale F/T: hold still
            return self._out(self.limiter.stop(t), t)
        p = world_M_ee.translation
        if self._last_p is not None:
            self.travel += float(np.linalg.norm(p - self._last_p))
        self._last_p = np.array(p)
        w = np.asarray(inputs.wrench_hand, dtype=float)
        if self.stage == 'transport' and self.k >= self.n_transport:
            self._set_stage('lower', t, 'lowering onto the support')
            self._w0 = w.copy()
            self._place_through(inputs.hMg)
        dw = w - self._w0
        df, dm = float(np.linalg.norm(dw[:3])), float(np.linalg.norm(dw[3:]))

        if self.stage in ('transport', 'lower'):
            if self.stage == 'transport':
                self.peak_contact_force = max(self.peak_contact_force, df)
                if df > self.force_cap or dm > self.torque_cap:
                    self._contact_since = t if self._contact_since is None \
                        else self._contact_since
                    if t - self._contact_since >= prm['contact_persist_s']:
                        return self._fail(t, f'unexpected contact during the transport: '
                                             f'force change {df:.1f} N (cap '
                                             f'{self.force_cap:g}), torque change {dm:.2f} N m '
                                             f'at waypoint {self.k}/{len(self.waypoints) - 1}')
                else:
                    self._contact_since = None
            elif self.k >= len(self.waypoints) - 3 and (
                    df > prm['place_force_N'] or self._offloaded(dw)):
                self._hold = world_M_ee
                self._set_stage('release', t, f'placed: support felt ({df:.1f} N)')
                return self._out(self.limiter.stop(t), t, dict(self.plan.hand_joint_targets))
            last = self.k == len(self.waypoints) - 1
            target = self.waypoints[self.k]
            err = _h(world_M_ee.actInv(target))
            e_m, e_deg = vec_norm(err[:3]), math.degrees(vec_norm(err[3:]))
            # switch on tolerance, or once the next waypoint is nearer than the current
            # one (the hand has passed it: the feed-forward must not hold it back); each
            # pose error once: the next waypoint's becomes the current one's on a switch
            while not last:
                h_next = None
                if not (e_m <= prm['switch_tol_m'] and e_deg <= prm['switch_tol_deg']):
                    h_next = _h(world_M_ee.actInv(self.waypoints[self.k + 1]))
                    if self._distance_of(h_next) > self._distance_of(err):
                        break
                self.k += 1
                target = self.waypoints[self.k]
                last = self.k == len(self.waypoints) - 1
                err = h_next if h_next is not None else _h(world_M_ee.actInv(target))
                e_m = vec_norm(err[:3])
                e_deg = math.degrees(vec_norm(err[3:]))
            if last and e_m <= prm['final_tol_m'] and e_deg <= prm['final_tol_deg']:
                if self._settled(t):
                    self._hold = target
                    self._set_stage('release', t, 'at the place pose: releasing')
                    return self._out(self._track(world_M_ee, target, np.zeros(6), t, err),
                                     t, dict(self.plan.hand_joint_targets))
            else:
                self._arrived_t = None
            speed = prm['v_lower'] if self.stage == 'lower' else prm['v_ff']
            ff = np.zeros(6) if last else self._feed_forward(world_M_ee, self.k, speed)
            ff = ff * max(0.0, 1.0 - self._distance_of(err) / prm['ff_fade_m'])
            return self._out(self._track(world_M_ee, target, ff, t, err), t, None, e_m)

        if self.stage == 'release':
            fingers = dict(self.plan.hand_joint_targets)
            if t - self._t_stage >= prm['release_s']:
                h_M_back = pin.SE3(np.eye(3), np.array([0.0, 0.0, -prm['retreat_m']]))
                self._retreat = self._hold * self.ee_M_hand * h_M_back * \
                    self.ee_M_hand.inverse()
                self._set_stage('retreat', t, 'released: retreating')
            else:
                return self._out(self._track(world_M_ee, self._hold, np.zeros(6), t), t,
                                 fingers)

        if self.stage == 'retreat':
            fingers = dict(self.plan.hand_joint_targets)
            err = _h(world_M_ee.actInv(self._retreat))
            if np.linalg.norm(err[:3]) <= 0.005:
                self.phase = 'done'
                self._set_stage('done', t, f'placed and released; retreated '
                                           f'{prm["retreat_m"]:.2f} m')
                return self._out(self.limiter.stop(t), t, fingers)
            return self._out(self._track(world_M_ee, self._retreat, np.zeros(6), t), t,
                             fingers)
        return self._out(self.limiter.stop(t), t)

    def _from_the_grasp(self, world_M_ee: pin.SE3, k0: int) -> None:
        """Move the waypoints k0 .. the descent by the flange's offset from waypoint k0
        at the transport's start (D = W_k0⁻¹·world_M_ee, in the flange frame), in full at
        k0 and fading to none at the descent along the path's length, W_k·exp6(w_k·log6 D):
        a grasp made off the planned pose (a regrasp turned the hand 9 deg to square the
        part; an approach stopped short) lifts the part without twisting it on its
        support (an 18.8 N 'unexpected contact' at the first step, measured), and the
        place is the plan's."""
        end = max(k0, self.n_transport)
        d = pin.log6(self.waypoints[k0].actInv(world_M_ee)).vector
        steps = [float(np.linalg.norm(self.waypoints[k + 1].translation
                                      - self.waypoints[k].translation))
                 for k in range(k0, end)]
        total = float(sum(steps))
        s = 0.0
        for k in range(k0, end):
            w = 1.0 - s / total if total > 1e-9 else 0.0
            self.waypoints[k] = self.waypoints[k] * pin.exp6(w * d)
            s += steps[k - k0]

    def _place_through(self, hMg: pin.SE3 | None) -> None:
        """Turn the descent's waypoints about the approach axis by the part's turn in the
        hand that the grasp-link estimate reads (HMG against HMG*; eq. 7's task frame
        through the estimated grasp link): the part, not the hand, goes to the place
        (a block read 7.9 deg turned in the hand, 8.6 true, was placed 8-9 deg off; the
        grasp controller's hold of HMG* had fought the transport for it instead). Only
        that axis: the tactile cue reads it to a degree, and the place checks it."""
        if hMg is None:
            return
        z = np.array(self.hMg_star.rotation[:, 2])          # the approach axis, in H
        turn = float(pin.log3(np.array(hMg.rotation) @ np.array(self.hMg_star.rotation).T)
                     @ z)
        if abs(turn) < 1e-6:
            return
        D = self.ee_M_hand * pin.SE3(pin.exp3(-turn * z), np.zeros(3)) * \
            self.ee_M_hand.inverse()
        for k in range(self.k, len(self.waypoints)):
            self.waypoints[k] = self.waypoints[k] * D
        self.place_turn = turn

    def _offloaded(self, dw: np.ndarray) -> bool:
        """The support carries the object: the force change cancels `place_offload`
        of the weight the hand held at the descent's start (the compensated wrench then,
        at least `min_weight_N`). A part that settles without a press never reaches
        `place_force_N`: a block resting on the table took 1.3 N of its 1.2 N weight off
        the hand and the hand hunted above the place pose until the timeout (measured)."""
        held = self._w0[:3]
        weight = vec_norm(held)
        if weight < self.params['min_weight_N']:
            return False
        return float(-np.dot(dw[:3], held)) / weight >= self.params['place_offload'] * weight

    def _distance(self, world_M_ee: pin.SE3, k: int) -> float:
        """Pose distance to waypoint k: metres + char_length_m x radians."""
        return self._distance_of(_h(world_M_ee.actInv(self.waypoints[k])))

    def _distance_of(self, h: np.ndarray) -> float:
        """`_distance` from the pose error h to the waypoint."""
        return float(vec_norm(h[:3]) + self.params['char_length_m'] * vec_norm(h[3:]))

    def _settled(self, t: float) -> bool:
        """At the final pose long enough (final_settle_s)."""
        if self._arrived_t is None:
            self._arrived_t = t
        return t - self._arrived_t >= self.params['final_settle_s']

    def _nearest(self, world_M_ee: pin.SE3) -> int:
        """The first waypoint to track: the nearest of the first few (the grasp pose)."""
        d = [np.linalg.norm(W.translation - world_M_ee.translation)
             for W in self.waypoints[:10]]
        return int(np.argmin(d))
