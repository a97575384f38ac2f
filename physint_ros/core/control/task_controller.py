"""Task controller (001 §4.3.2, eq. 5-7; 000 §V-B and §VI).

Every step, with f the wrench the hand exerts on the object in the task frame T
(docs/conventions.md: f = −(compensated wrench moved to T)):

- eq. 6: `v_T* = Sf K⁻¹ (f* − f) + (I − Sf) v*` — the generalized spring on the force
  axes (pushing harder than f* moves the hand back), the velocity reference elsewhere;
- along the task direction the speed is bounded by `cap_gain·(cap_margin·cap − f_task)`,
  so the hand slows down as the force approaches the cap (000 §VI: "the velocity
  decreases ... the force finally reaches 15 N ... the task is considered as finished"),
  and by `end_speed·v*` past `end_fraction` of the planned travel (a stop at the end of
  the joint range is met slowly: a position-controlled arm on a stiff stop overshoots
  by its speed times the loop latency);
- lateral compliance (000 §V-B): on the velocity-controlled axes other than the task
  direction, the environment's force (−f) moves the hand, `v += lateral_gain·(−f)` past a
  deadband, so tangential forces correct the trajectory (and torques its orientation);
- a turn's rotation centre (the rotational twin of 001 §6.2.1's trajectory rule): a part
  turned by a point contact off its axis (a fingertip pressed 15 mm off a knob's centre
  under a 2 cm believed error) drags the contact round the true axis, and the lateral
  compliance velocity v_c shows where that axis is: a rotation ω about a centre c (in T,
  across the axis) moves T's origin at c × ω, so c moves by (ω × v_c) / |ω|² at
  `centre_gain` per s and the twist carries c × ω from then on. Without it the tip spins
  in place, the part's face slides under it, and the sliding friction (μN · 15 mm) holds
  back the knob that the pad's torsional friction turns (the hand turned 2.36 rad, the
  knob 1.47 at the seeded draw of test_lockstep_seeded_error);
- eq. 7: `v_E = EWH·HWG·GWT·v_T*` through the *estimated* grasp link HMG.

The twist is rate-limited in the hand frame (the hand's point keeps its direction).
Phases: idle, reaching, grasping (mirroring the grasp controller), interacting, done
(force cap reached along the task direction, or the planned travel done, with
`limits.travel_turn_rad` the part's turn too, or on a force-reference task the reference
held past most of the travel), failed
(timeout, lost contact, safety stop, grasp failure). A stale wrench gives a zero twist.

Resume (issue 11): a controller whose first grasp phase seen is already `interacting` (it
was restarted, or started late, while the grasp controller held the part) counts the
travel already done from the plan's start, the task frame at O·OMT (the believed object
pose, when the inputs carry it) to the live one, and goes on to the planned travel instead
of doing it again.
"""
from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from physint_msgs_py.records import PhysicalInteractionTask, TaskStatus
from physint_ros.core.control.limits import TwistLimiter, TwistLimits
from physint_ros.core.se3 import cached_matrix, vec_norm


@dataclass
class TaskInputs:
    wrench_hand: np.ndarray | None          # compensated, sensor frame; None = stale
    hMg: pin.SE3 | None                     # grasp-link estimate HMG; None = not engaged
    grasp_phase: str                        # from the grasp controller
    world_M_ee: pin.SE3
    world_M_object: pin.SE3 | None = None   # believed O (only a resume uses it)


@dataclass
class TaskOutputs:
    twist_ee: np.ndarray                    # (6,)
    status: TaskStatus                      # phase + reason (physint_msgs_py record)
    force_along_task: float                 # N the hand exerts along the task direction
    travel: float                           # m or rad done so far (estimated from G)
    posture: np.ndarray | None = None       # arm null-space reference (rad) while interacting


def _approved_postures(plan: PhysicalInteractionTask) -> list[tuple[float, np.ndarray]]:
    """(fraction of the planned travel, arm joints) of the whole-task check's approved
    configurations at the grasp (0) and the task samples ('task 50%' -> 0.5)."""
    out = []
    for pose in (plan.feasibility or {}).get('poses', []):
        name, q = pose.get('name', ''), pose.get('q')
        if q is None or not pose.get('ok'):
            continue
        if name == 'grasp':
            out.append((0.0, np.asarray(q, dtype=float)))
        elif name.startswith('task ') and name.endswith('%'):
            out.append((float(name[5:-1]) / 100.0, np.asarray(q, dtype=float)))
    return sorted(out, key=lambda item: item[0])


def _deadband(vec: np.ndarray, width: float) -> np.ndarray:
    """Shrink a vector's norm by `width` (zero inside the band), keeping its direction."""
    norm = vec_norm(vec)
    if norm <= width or norm < 1e-12:
        return np.zeros_like(vec)
    return vec * ((norm - width) / norm)


class TaskController:
    """Compliant execution of the task part {T, v*, f*, Sf} of a plan (module docstring).

    plan: the PhysicalInteractionTask (limits: force_cap_N, travel, timeout_s, and
    optionally torque_cap_Nm, safety_force_N, safety_torque_Nm, rotational_compliance: a
    factor on the rotational compliance, 0 for a point contact, travel_to_stop: 1 when the
    travel runs to the end of the joint's range, lateral_compliance: the same on the
    lateral compliance, 0 for a palm pushing a lever); ee_M_sensor: the F/T
    sensor in the flange.
    Params: see `DEFAULTS` (gains in m/s per N and rad/s per N·m, speeds m/s, rad/s).
    """

    DEFAULTS = {
        'cap_gain': 0.002,               # m/s per N of margin to the cap along the task
        'cap_margin': 1.1,               # the slow-down aims at margin·cap (crosses the cap)
        'end_fraction': 0.75,            # past this fraction of the planned travel ...
        'end_speed': 0.2,                # ... the task speed is at most this fraction of v*
        #                                  (a stop at the end of the range is met slowly)
        'lateral_gain': 0.004,           # m/s per N on the lateral velocity axes
        'lateral_deadband_N': 0.5,
        'rot_gain': 0.5,                 # rad/s per N·m on the rotational velocity axes
        'rot_deadband_Nm': 0.03,
        'centre_gain': 2.0,              # 1/s: a turn's rotation centre follows the lateral
        'centre_max_m': 0.05,            # compliance (module docstring), within this of T
        'centre_min_w': 0.02,            # rad/s: below this rotation it is not updated
        'v_max': 0.05, 'w_max': 0.5, 'a_max': 0.3, 'alpha_max': 1.5,
        'a_brake': 2.0, 'alpha_brake': 6.0,   # slowing down may be faster than speeding up
        'timeout_s': None,               # None: plan limits.timeout_s, else 30 s
        'engaged_force_N': 2.0,          # contact is established above this |f|
        'lost_force_N': 0.3,             # and lost below this for lost_time_s
        'lost_time_s': 1.5,
        'safety_force_N': None,          # None: limits.safety_force_N, else 3·cap (or 60 N)
        'safety_torque_Nm': None,        # None: limits.safety_torque_Nm, else 2·torque cap
        #                                  (or 5 N·m)
        'require_grasp_link': True,      # stop when no estimate arrives (else use HMG*)
        'relieve_after_done': True,      # done: back off while the force exceeds the cap
        'force_hold_s': 1.0,             # a force-reference task (button push) is done
        'force_hold_tol': 0.1,           # when |f - f*| <= tol x |f*| along the task axis
        #                                  has held this long (DESIGN.md: "pressed through
        #                                  its travel with the force reference held"; the
        #                                  travel itself is judged on ground truth)
        'travel_margin': 1.0,            # done on travel at margin x the planned travel: a
        #                                  translation's travel is the path length of the
        #                                  estimated G, the part's own
        'turn_overrun': 1.5,             # with limits.travel_turn_rad, the turn and the travel
        #                                  end the task, the travel alone past this x the plan
        'turn_travel_margin': 1.5,       # ... and a turn's (the hand's rotation through the
        #                                  grasp link overestimates a part turned by friction:
        #                                  a tip press slips, 135 deg of hand for 116 of knob)
        #                                  or a force reference's (it ends when f* is held; a
        #                                  button pressed 7.2 of its 8 mm through ROS when its
        #                                  travel ended it at 1.0), or a travel to the stop
    }

    def __init__(self, plan: PhysicalInteractionTask,
                 ee_M_sensor: pin.SE3 = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.03])),
                 **params):
        unknown = set(params) - set(self.DEFAULTS)
        if unknown:
            raise ValueError(f'TaskController: unknown parameters {sorted(unknown)}; '
                             f'expected some of {sorted(self.DEFAULTS)}')
        self.params = {**self.DEFAULTS, **params}
        prm = self.params
        self.plan = plan
        self.ee_M_sensor = ee_M_sensor
        self.ee_M_hand = plan.hand_frame.to_se3()
        self.hMg_star = plan.HMG_star.to_se3()
        self.gMt = plan.grasp_frame.to_se3().actInv(plan.task_frame.to_se3())
        self.Sf = np.asarray(plan.Sf, dtype=float)
        self.v_ref = np.asarray(plan.v_ref, dtype=float)
        self.f_ref = np.asarray(plan.f_ref, dtype=float)
        K = np.asarray(plan.stiffness, dtype=float)
        if np.any((self.Sf > 0) & ~(K > 0)):
            raise ValueError(f'TaskController: stiffness must be > 0 on the force axes '
                             f'Sf={plan.Sf}, got {plan.stiffness}')
        self.K_inv = np.where(self.Sf > 0, 1.0 / np.where(K > 0, K, 1.0), 0.0)
        limits = dict(plan.limits)
        self.postures = _approved_postures(plan) \
            if plan.limits.get('follow_approved_postures') else []
        self.force_cap = float(limits.get('force_cap_N', 0.0)) or None
        # the plan may scale the rotational compliance (0: a point contact passes no torque)
        self.rot_compliance = float(limits.get('rotational_compliance', 1.0))
        # and the lateral one (0: a palm pushing a lever, which holds nothing)
        self.lat_compliance = float(limits.get('lateral_compliance', 1.0))
        # a travel that runs to the end of the joint's range ends at the stop (force cap):
        # the estimate ends it only past the loose margin
        self.to_stop = bool(limits.get('travel_to_stop', 0.0))
        self.torque_cap = float(limits.get('torque_cap_Nm', 0.0)) or None
        self.travel_goal = float(limits.get('travel', 0.0)) or None
        # a push that tips a hinged part at a pad kept flat on its face (the book): the
        # part's turn, read as T's rotation about d x n (the force axis n pointing into
        # the part, toward its hinge), must be done too (limits.travel_turn_rad). Each
        # overstates the tip: the pad creeps along the top (17 mm of 80) and the hand's
        # travel ran ahead of the book; a pad near the spine rocks over its edge and T
        # turned 17 deg for the book's 13. The task ends when both are done.
        self.turn_goal = float(limits.get('travel_turn_rad', 0.0)) or None
        self.turn = 0.0
        self._turn_axis_t: np.ndarray | None = None
        self._turn_R0: np.ndarray | None = None
        timeout = prm['timeout_s'] if prm['timeout_s'] is not None \
            else limits.get('timeout_s', 30.0)
        self.timeout = float(timeout)
        safety = prm['safety_force_N'] if prm['safety_force_N'] is not None \
            else limits.get('safety_force_N', 3.0 * self.force_cap if self.force_cap else 60.0)
        self.safety_force = float(safety)
        safety_m = prm['safety_torque_Nm'] if prm['safety_torque_Nm'] is not None \
            else limits.get('safety_torque_Nm', 2.0 * self.torque_cap if self.torque_cap
                            else 5.0)
        self.safety_torque = float(safety_m)
        # task direction in T: linear velocity axis, else angular, else the force reference
        v_lin = (1.0 - self.Sf[:3]) * self.v_ref[:3]
        v_rot = (1.0 - self.Sf[3:]) * self.v_ref[3:]
        f_lin = self.Sf[:3] * self.f_ref[:3]
        self.kind = 'none'
        self.dir_t = np.zeros(3)
        if np.linalg.norm(v_lin) > 1e-9:
            self.kind, self.dir_t = 'linear', v_lin / np.linalg.norm(v_lin)
        elif np.linalg.norm(v_rot) > 1e-9:
            self.kind, self.dir_t = 'angular', v_rot / np.linalg.norm(v_rot)
        elif np.linalg.norm(f_lin) > 1e-9:
            self.kind, self.dir_t = 'force', f_lin / np.linalg.norm(f_lin)
        # a straight task motion (limits.straight_travel: a lift, a prismatic part, the
        # planner says) counts its travel as the displacement along the direction it
        # started in, not as a path length: the path of the estimated T also counts the
        # lateral compliance and the jitter (a lift's T went 114 mm for 99 mm of rise,
        # and the box stayed 3 mm short of its 0.10 m)
        self.straight = self.kind == 'linear' and bool(limits.get('straight_travel', 0.0))
        if self.turn_goal and self.kind == 'linear' and np.linalg.norm(f_lin) > 1e-9:
            axis = np.cross(self.dir_t, f_lin / np.linalg.norm(f_lin))
            if np.linalg.norm(axis) > 1e-6:
                self._turn_axis_t = axis / np.linalg.norm(axis)
        if self.turn_goal and (self._turn_axis_t is None or not self.travel_goal):
            # (without a travel the turn, which ends the task only with it, never would)
            raise ValueError('TaskController: limits.travel_turn_rad needs a linear task '
                             'direction, a force axis across it (Sf, f_ref) and '
                             'limits.travel')
        self._travel_origin: tuple[np.ndarray, np.ndarray, float] | None = None
        self.limits = TwistLimits(prm['v_max'], prm['w_max'], prm['a_max'], prm['alpha_max'],
                                  prm['a_brake'], prm['alpha_brake'])
        self.limiter = TwistLimiter(self.limits)
        self.phase = 'idle'
        self.reason = ''
        self.travel = 0.0
        self.peak_force_along_task = 0.0
        self._t_start: float | None = None
        self._engaged = False
        self._low_since: float | None = None
        self._held_since: float | None = None
        self._last_world_M_task: pin.SE3 | None = None
        self._first_grasp_phase: str | None = None
        self.resumed_from: float | None = None   # travel found done on a resume
        self.last_wrench_t = np.zeros(6)     # f (hand on object) in T, last step
        self.centre = np.zeros(3)            # a turn's rotation centre in T (m, across d)
        self._v_c = np.zeros(3)              # lateral compliance velocity, last twist
        self._t_last: float | None = None    # time and rotation of the last twist
        self._w_last = np.zeros(3)

    # -- frames ------------------------------------------------------------------------
    def _ee_W_h(self) -> np.ndarray:
        """EMH.action (the twist map from H to the flange), built once."""
        return cached_matrix(self, '_ee_W_h_cache', self.ee_M_hand, 'action')

    def ee_M_task(self, hMg: pin.SE3) -> pin.SE3:
        """EMT = EMH · HMG · GMT (001 §4.3.3), through the given grasp link."""
        return self.ee_M_hand * hMg * self.gMt

    def hand_on_object_in_task(self, wrench_s: np.ndarray, hMg: pin.SE3) -> np.ndarray:
        """f: the wrench the hand exerts on the object, at T's origin, in T's axes. The
        wrench map of the last grasp link object is kept: a step asks for it twice (the
        controller, the scoring) with the same estimate."""
        c = self.__dict__.get('_t_Wd_s')
        if c is None or c[0] is not hMg or c[1] is not self.ee_M_sensor \
                or c[2] is not self.ee_M_hand or c[3] is not self.gMt:
            t_M_s = self.ee_M_task(hMg).actInv(self.ee_M_sensor)
            c = self._t_Wd_s = (hMg, self.ee_M_sensor, self.ee_M_hand, self.gMt,
                                t_M_s.dualAction)
        return -(c[4] @ np.asarray(wrench_s, dtype=float))

    def task_twist(self, f_t: np.ndarray) -> np.ndarray:
        """v_T* of eq. 6 with the cap slow-down and the lateral compliance (in T)."""
        prm = self.params
        v_t = self.Sf * self.K_inv * (self.f_ref - f_t) + (1.0 - self.Sf) * self.v_ref
        vel = 1.0 - self.Sf
        d = self.dir_t
        near_end = self._progress() >= prm['end_fraction']
        if self.kind == 'linear':
            speed = float(self.v_ref[:3] @ d)
            target = speed * (prm['end_speed'] if near_end else 1.0)
            if self.force_cap:
                f_task = float(f_t[:3] @ d)
                target = min(target, prm['cap_gain'] * (prm['cap_margin'] * self.force_cap
                                                        - f_task))
            v_t[:3] += (min(max(target, 0.0), speed) - speed) * d     # (= np.clip)
        if self.kind == 'angular':
            speed = float(self.v_ref[3:] @ d)
            target = speed * (prm['end_speed'] if near_end else 1.0)
            if self.torque_cap:
                m_task = float(f_t[3:] @ d)
                target = min(target, prm['rot_gain'] * (prm['cap_margin'] * self.torque_cap
                                                        - m_task))
            v_t[3:] += (min(max(target, 0.0), speed) - speed) * d
        # lateral compliance on the velocity-controlled axes, the task axis excluded
        f_lin = vel[:3] * f_t[:3]
        m = vel[3:] * f_t[3:]
        if self.kind in ('linear', 'force'):
            f_lin = f_lin - float(f_lin @ d) * d
        if self.kind == 'angular':
            m = m - float(m @ d) * d
        # near the end of the travel the compliant motions slow down with the task motion
        scale = prm['end_speed'] if near_end else 1.0
        v_c = vel[:3] * (-prm['lateral_gain'] * self.lat_compliance * scale
                         * _deadband(f_lin, prm['lateral_deadband_N']))
        self._v_c = v_c
        v_t[:3] += v_c
        v_t[3:] += vel[3:] * (-prm['rot_gain'] * self.rot_compliance * scale
                              * _deadband(m, prm['rot_deadband_Nm']))
        if self.kind == 'angular':
            v_t[:3] += vel[:3] * np.cross(self.centre, v_t[3:])   # rotation about c
        return v_t

    def _adapt_centre(self, w_t: np.ndarray, dt: float) -> None:
        """A turn's rotation centre c (module docstring): c += centre_gain·dt·(ω × v_c) /
        |ω|², kept across the task axis and within centre_max_m of T's origin. ω is the
        rotation the last twist asked for, v_c the lateral compliance it carried."""
        prm = self.params
        w2 = float(w_t @ w_t)
        if self.kind != 'angular' or dt <= 0.0 or w2 < prm['centre_min_w'] ** 2:
            return
        c = self.centre + (prm['centre_gain'] * dt / w2) * np.cross(w_t, self._v_c)
        c -= float(c @ self.dir_t) * self.dir_t
        size = vec_norm(c)
        if size > prm['centre_max_m']:
            c *= prm['centre_max_m'] / size
        self.centre = c

    # -- status ------------------------------------------------------------------------
    def _status(self, twist: np.ndarray, t: float, f_task: float) -> TaskOutputs:
        status = TaskStatus(phase=self.phase, reason=self.reason,
                            request_id=self.plan.request_id, stamp=float(t),
                            travel=float(self.travel))
        return TaskOutputs(twist, status, float(f_task), float(self.travel),
                           self.posture_reference())

    def posture_reference(self) -> np.ndarray | None:
        """While interacting, the arm configuration the whole-task check approved at this
        fraction of the planned travel (linear between its samples, the last beyond): the
        null-space reference that keeps the arm on the approved branch, away from the joint
        limits the redundancy would otherwise drift into. None without approved samples or
        when the plan does not ask for it (limits.follow_approved_postures: straight task
        motions)."""
        if self.phase != 'interacting' or not self.postures or not self.travel_goal:
            return None
        c = self.__dict__.get('_posture_cache')
        if c is None or c[0] is not self.postures:    # the fractions and segment steps
            c = self._posture_cache = (self.postures, [f for f, _ in self.postures], {})
        fractions, steps = c[1], c[2]
        # = np.clip and np.searchsorted(side='right') on these floats
        f = min(max(self.travel / self.travel_goal, fractions[0]), fractions[-1])
        k = bisect_right(fractions, f) - 1
        if k >= len(self.postures) - 1:
            return self.postures[-1][1].copy()
        (f0, q0), (f1, q1) = self.postures[k], self.postures[k + 1]
        step = steps.get(k)
        if step is None:
            step = steps[k] = q1 - q0
        return q0 + step * ((f - f0) / (f1 - f0))

    def _progress(self) -> float:
        """The fraction of the task done: of the planned travel, and with a turn goal the
        smaller of that and the turn's (0 without a travel)."""
        if not self.travel_goal:
            return 0.0
        done = self.travel / self.travel_goal
        return min(done, self.turn / self.turn_goal) if self.turn_goal else done

    def _update_turn(self, world_M_task: pin.SE3) -> None:
        """The part's turn (`turn_goal`): T's rotation since the task began, about d x n
        of T as it was then."""
        R = np.array(world_M_task.rotation)
        if self._turn_R0 is None:
            self._turn_R0 = R
        self.turn = float(pin.log3(R @ self._turn_R0.T) @ (self._turn_R0 @ self._turn_axis_t))

    def _finish(self, phase: str, reason: str, t: float, f_task: float) -> TaskOutputs:
        self.phase, self.reason = phase, reason
        return self._status(self.limiter.stop(t), t, f_task)

    def abort(self, reason: str, t: float) -> TaskOutputs:
        """Fail now with `reason` (an input lost for too long, seen by the node): zero
        twist from here on."""
        return self._finish('failed', reason, float(t), 0.0)

    TRAVEL_STEP_M = 0.001          # travel advances in steps of this chord (m) ...
    TRAVEL_STEP_RAD = 0.01         # ... or of this rotation (rad)

    def _update_travel(self, world_M_hand: pin.SE3, world_M_task: pin.SE3) -> None:
        """Travel of the part, estimated from the grasp link: the motion of the task frame
        T = H·HMG·GMT (the estimated G carries T), not of the hand alone. It advances in
        chords of TRAVEL_STEP_M (a rotation in steps of TRAVEL_STEP_RAD about the task
        axis) from the last counted pose, signed by the task direction: an arc (a door on
        its hinge) counts its length, not its chord projected on the initial direction
        (short by 1 - sin(θ)/θ), while jitter of the pose and of the estimate below a step
        counts nothing. A straight motion (`straight`) counts T's displacement along the
        task direction it started in."""
        last = self._last_world_M_task
        if last is None or self.kind == 'none':
            self._last_world_M_task = world_M_task
            return
        d_w = np.array(world_M_task.rotation) @ self.dir_t
        if self.straight:
            if self._travel_origin is None:      # from the first counted pose on
                self._travel_origin = (np.array(last.translation), d_w, self.travel)
            p0, d0, base = self._travel_origin
            self.travel = base + float((np.array(world_M_task.translation) - p0) @ d0)
            return
        if self.kind == 'angular':
            w = pin.log3(np.array(world_M_task.rotation) @ np.array(last.rotation).T)
            if vec_norm(w) >= self.TRAVEL_STEP_RAD - 1e-9:
                self.travel += float(w @ d_w)
                self._last_world_M_task = world_M_task
        else:
            step = np.array(world_M_task.translation - last.translation)
            size = vec_norm(step)
            if size >= self.TRAVEL_STEP_M - 1e-9:
                self.travel += float(np.copysign(size, float(step @ d_w)))
                self._last_world_M_task = world_M_task

    def travel_since_plan(self, world_M_object: pin.SE3, world_M_task: pin.SE3) -> float:
        """Travel from the plan's task frame (world_M_object · OMT, where T was when the
        task started) to `world_M_task`, along the task direction: the rotation about it
        (angular) or the displacement along it (otherwise; a chord, so an arc is counted
        short by 1 - sin(θ)/θ)."""
        start = world_M_object * self.plan.task_frame.to_se3()
        d_w = np.array(start.rotation) @ self.dir_t
        if self.kind == 'angular':
            w = pin.log3(np.array(world_M_task.rotation) @ np.array(start.rotation).T)
            return float(w @ d_w)
        return float(np.array(world_M_task.translation - start.translation) @ d_w)

    def _relieve(self, inputs: TaskInputs, t: float) -> TaskOutputs:
        """Done: come to rest at the braking limit (`a_brake`: an instant stop of a sliding
        hand jolts the wrist sensor with the hand's inertia), except that a force above
        the cap along the task direction (a position-controlled arm stops a little into a
        stiff stop) backs the hand off along -d at `cap_gain` per N of excess, so the held
        force settles at the cap. A stale wrench or grasp link stops at once."""
        prm = self.params
        if inputs.wrench_hand is None or inputs.hMg is None:
            return self._status(self.limiter.stop(t), t, 0.0)
        if not prm['relieve_after_done'] or self.kind != 'linear' or not self.force_cap:
            rest = self.limiter.step(np.zeros(6), t)   # brake to rest, not a jolt
            return self._status(self._ee_W_h() @ rest, t, 0.0)
        hMg = inputs.hMg
        f_t = self.hand_on_object_in_task(inputs.wrench_hand, hMg)
        f_task = float(f_t[:3] @ self.dir_t)
        excess = f_task - self.force_cap
        if excess <= 0.0:
            rest = self.limiter.step(np.zeros(6), t)
            return self._status(self._ee_W_h() @ rest, t, f_task)
        v_t = np.zeros(6)
        v_t[:3] = -min(prm['cap_gain'] * excess, float(np.linalg.norm(self.v_ref[:3]))) \
            * self.dir_t
        v_h = self.limiter.step((hMg * self.gMt).action @ v_t, t)
        return self._status(self._ee_W_h() @ v_h, t, f_task)

    def _force_held(self, f_task: float, t: float) -> bool:
        """Done test of a force-reference task (001 eq. 6 with Sf on the task axis): the
        force along the task direction within `force_hold_tol`·|f*| of f* for
        `force_hold_s`. With the generalized spring (K on the force axis) a held force
        means the hand is at rest: the button is at its stop or its spring balances f*.
        The hand's own travel is no test: the guarded approach may already have pressed
        most of a soft button's travel before the interaction starts (5 of 8 mm, measured),
        and a hand travel with no force is the closing-on-air failure. Velocity tasks end
        on the cap or the travel instead."""
        prm = self.params
        if self.kind != 'force':
            return False
        f_star = float(self.f_ref[:3] @ self.dir_t)
        if abs(f_task - f_star) > prm['force_hold_tol'] * abs(f_star):
            self._held_since = None
            return False
        self._held_since = t if self._held_since is None else self._held_since
        return t - self._held_since >= prm['force_hold_s']

    # -- step --------------------------------------------------------------------------
    def step(self, inputs: TaskInputs, t: float) -> TaskOutputs:
        """One control step at time t (s)."""
        prm = self.params
        t = float(t)
        if self.phase == 'done':
            return self._relieve(inputs, t)
        if self.phase == 'failed':
            return self._status(self.limiter.stop(t), t, 0.0)
        if self._first_grasp_phase is None:
            self._first_grasp_phase = inputs.grasp_phase
        if inputs.grasp_phase == 'failed':
            return self._finish('failed', 'grasp controller failed', t, 0.0)
        if inputs.grasp_phase in ('idle', 'reaching', 'grasping'):
            self.phase, self.reason = inputs.grasp_phase, ''
            return self._status(self.limiter.stop(t), t, 0.0)
        if inputs.grasp_phase == 'done' and self.phase != 'interacting':
            return self._finish('failed', 'grasp controller done before the task', t, 0.0)
        if self.phase != 'interacting':
            self.phase, self.reason = 'interacting', ''
            self._t_start = t
        if t - self._t_start > self.timeout:
            return self._finish('failed', f'timeout after {self.timeout:.1f} s of interaction',
                                t, 0.0)
        if inputs.hMg is not None:
            hMg = inputs.hMg
        elif not prm['require_grasp_link']:
            hMg = self.hMg_star
        else:
            self.reason = 'grasp link missing: holding still'
            return self._status(self.limiter.stop(t), t, 0.0)
        world_M_hand = inputs.world_M_ee * self.ee_M_hand
        world_M_task = world_M_hand * hMg * self.gMt
        if self._last_world_M_task is None and self.kind != 'none' and \
                self._first_grasp_phase == 'interacting' and inputs.world_M_object is not None:
            self.travel = self.resumed_from = \
                self.travel_since_plan(inputs.world_M_object, world_M_task)
            if self.turn_goal:
                self._turn_R0 = np.array((inputs.world_M_object *
                                          self.plan.task_frame.to_se3()).rotation)
        self._update_travel(world_M_hand, world_M_task)
        if self.turn_goal:
            self._update_turn(world_M_task)
        if inputs.wrench_hand is None:
            self.reason = 'wrench stale: holding still'
            return self._status(self.limiter.stop(t), t, 0.0)
        self.reason = ''
        f_t = self.hand_on_object_in_task(inputs.wrench_hand, hMg)
        self.last_wrench_t = f_t
        f_task = float(f_t[:3] @ self.dir_t) if self.kind != 'angular' else 0.0
        m_task = float(f_t[3:] @ self.dir_t) if self.kind == 'angular' else 0.0
        self.peak_force_along_task = max(self.peak_force_along_task, f_task)
        f_norm = vec_norm(f_t[:3])
        m_norm = vec_norm(f_t[3:])
        if f_norm > self.safety_force:
            return self._finish('failed', f'safety stop: |f| = {f_norm:.1f} N > '
                                          f'{self.safety_force:.1f} N', t, f_task)
        if m_norm > self.safety_torque:
            return self._finish('failed', f'safety stop: |m| = {m_norm:.2f} N·m > '
                                          f'{self.safety_torque:.2f} N·m', t, f_task)
        if self.force_cap and self.kind != 'angular' and f_task >= self.force_cap:
            self.phase = 'done'
            self.reason = f'force cap reached ({f_task:.1f} N >= {self.force_cap:.1f} N)'
            return self._relieve(inputs, t)
        if self.torque_cap and self.kind == 'angular' and m_task >= self.torque_cap:
            return self._finish('done', f'torque cap reached ({m_task:.2f} N·m)', t, m_task)
        margin = prm['turn_travel_margin'] if self.kind in ('angular', 'force') or \
            self.to_stop else prm['travel_margin']
        if self.turn_goal and self.turn >= self.turn_goal and self.travel_goal and \
                self.travel >= margin * self.travel_goal:
            return self._finish('done', f'turn and travel done ({self.turn:.3f} >= '
                                        f'{self.turn_goal:.3f} rad, {self.travel:.3f} >= '
                                        f'{self.travel_goal:.3f})', t, f_task)
        if self.turn_goal:      # past `turn_overrun` times the travel, whatever the turn
            margin = prm['turn_overrun']
        if self.travel_goal and self.travel >= margin * self.travel_goal:
            turned = f', turned {self.turn:.3f} rad' if self.turn_goal else ''
            return self._finish('done', f'travel done ({self.travel:.3f} >= '
                                        f'{margin * self.travel_goal:.3f}{turned})', t, f_task)
        if self._force_held(f_task, t):
            return self._finish('done', f'force reference held ({f_task:.2f} N for '
                                        f'{prm["force_hold_s"]:.1f} s, travel '
                                        f'{self.travel:.4f})', t, f_task)
        # lost contact: force had been established and has vanished for a while
        if f_norm > prm['engaged_force_N']:
            self._engaged = True
        if self._engaged and f_norm < prm['lost_force_N']:
            self._low_since = t if self._low_since is None else self._low_since
            if t - self._low_since >= prm['lost_time_s']:
                return self._finish('failed', 'lost contact', t, f_task)
        else:
            self._low_since = None
        if self._t_last is not None and self._engaged:
            self._adapt_centre(self._w_last, t - self._t_last)
        v_t = self.task_twist(f_t)
        self._t_last, self._w_last = t, v_t[3:].copy()
        h_M_t = hMg * self.gMt
        v_h = self.limiter.step(h_M_t.action @ v_t, t)
        return self._status(self._ee_W_h() @ v_h, t,
                            m_task if self.kind == 'angular' else f_task)
