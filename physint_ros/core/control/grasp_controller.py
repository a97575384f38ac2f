"""Grasp controller (001 §4.3.1, eq. 4; 000 §V-A two-step reaching; 002 §IV eq. 5).

The arm law is eq. 4 of 001, `v_H = λ·h(HMH*)` with `HMH* = HMG·(HMG*)⁻¹`, where h is
the pose vector (translation t, axis-angle uθ) of HMH*: the position-based servoing law
of 002 eq. 5 with s = (t, uθ), whose L_w⁻¹·uθ = uθ. The twist is that of the hand frame,
about its origin, in hand axes; the origin moves on a straight line in the world. It is
rate-limited in the hand frame and sent to the flange as `v_E = EWH·v_H`.

Phases (GraspOutputs.phase; `step` in GraspOutputs.stage):
- reaching: first (`path`), with a plan whose whole-task check approved a reach path
  (`plan.reach_path`, core.feasibility) and the arm base given, along that joint path's
  flange poses (core.control.path_follow) to the approved pre-grasp configuration; then
  to the pre-grasp (hand at OMP·HMG*⁻¹: G moved back along the approach axis; from the
  path's stand-off at approach speed), fingers preshaped; then along the approach axis
  (the line from the pre-grasp to G) to the grasp (`approach`), and on hook and
  one-finger preshapes a guarded overtravel until the F/T feels the part (`guarded`).
  Reaching uses the model grasp link from the believed object pose; a plan with its own
  arm path (pick and place, `plan.joint_path`) holds the arm's redundancy at the path's
  first configuration off the reach path (`GraspOutputs.posture`), so the transport
  starts on the branch the selection planned. Contact search
  (`retreat`): a hook pushed back on its way in, or an enclosing grasp closed on air,
  backs off, moves the believed G by a search step and approaches again. Edge search
  (`edge`, plans with `limits.free_edge_y_m` and / or `free_edge_x_m`: a free face of
  the part, with nothing beyond it, at that y or x of O): landed on a top face, the
  finger slides along it toward that edge, pressing lightly, until it falls off; G is
  then put at its planned distance from the edge felt, and the hand lands again (then
  the next edge: y first, then x). A row of books, where the belief can put the finger
  in front of the spines or on the neighbour. A guarded overtravel of such a plan that
  meets nothing went down beyond a free face: at that depth the finger moves toward the
  part until it feels the face from beside (`feel`; the free edges and
  `limits.free_face_*_m`, one face at a time), G goes its planned distance from the face
  felt and the hand lands again; nothing felt: G steps 30 mm away from the free edge
  (`_miss_next`). Face probe (`probe`, side pushes with `limits.parent_face_probe_m`): a
  guarded overtravel that met nothing passed in front of the part; the fingertip feels
  toward the parent face at two points, G takes the deeper face's depth and the hand
  approaches again from the pre-grasp.
- grasping: the arm holds the pose where the approach ended (with
  `limits.yield_while_closing`, a lift's, it backs off along the approach axis by
  `close_compliance` per N of push on the hand: the squeeze must not press the part into
  its support); each finger closes toward its
  `close` target until its tactile pad reports contact or its joint stalls. An enclosing
  posture (hand config `contact: enclose`) whose fingers all closed on air is a failed
  grasp, not an interaction. Hook, face and point postures (and hook / one-finger
  preshapes) get the guarded overtravel. With `limits.part_extent_y_m` (pick and place)
  the part's pose in the hand is read from the pads (core.control.in_hand) once the
  fingers settle; a part turned or off centre is let go and grasped again (`_regrasp`).
- interacting: keeps HMG at HMG* on the DOFs Sc constrains, from the *estimated* grasp
  link, until the task controller reports done or failed; the free DOFs are left alone
  within `free_limit_deg` / `free_limit_m` of HMG* and pulled back to that edge beyond.
  A plan with its own arm path (pick and place) gets no twist here: the transport
  carries the part.
  With `limits.release_m` in the plan (a step of an object task another one follows), a
  done task is followed by `release` (fingers to the preshape) and `depart` (back along
  the approach axis): the grasp is done when the hand is clear.
A stale wrench (None), or missing tactile when the closing needs it, gives a zero twist.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
import math
from typing import Any, Callable, Mapping

import numpy as np
import pinocchio as pin

from physint_msgs_py.records import PhysicalInteractionTask
from physint_ros.core.control.in_hand import finger_roles, pad_turn, pair_offset
from physint_ros.core.control.limits import TwistLimiter, TwistLimits
from physint_ros.core.control.path_follow import dense_path, PathFollower
from physint_ros.core.estimation.grasp_link import GraspLinkState
from physint_ros.core.kinematics import ArmKinematics
from physint_ros.core.se3 import cached_matrix, vec_norm

HOOK_LIKE = ('hook_power', 'hook_precision', 'one_finger_frontal', 'one_finger_precision')


@dataclass
class GraspInputs:
    world_M_ee: pin.SE3
    world_M_object: pin.SE3                 # believed pose of O
    hand_joints: dict[str, float]
    tactile: dict[str, np.ndarray] | None
    wrench_hand: np.ndarray | None          # compensated, sensor frame; None = stale
    grasp_link: GraspLinkState | None       # estimate (None before contact)
    task_phase: str = 'idle'                # the task controller's phase


@dataclass
class GraspOutputs:
    twist_ee: np.ndarray                    # (6,) [v; w] of the flange in ee axes
    finger_targets: dict[str, float]        # hand/command targets
    phase: str                              # idle | reaching | grasping | interacting | done | failed
    reason: str = ''
    # Optional additions (docs/control_api.md):
    stage: str = ''                         # pregrasp | approach | guarded | closing | holding
    hMg_model: pin.SE3 | None = None        # model grasp link from the believed object pose
    twist_hand: np.ndarray = field(default_factory=lambda: np.zeros(6))  # v_H, hand axes
    posture: np.ndarray | None = None       # arm null-space reference (rad) on the reach path


_X = np.array([1.0, 0.0, 0.0])
_Z = np.array([0.0, 0.0, 1.0])


def _unit_or(vec: np.ndarray, default: np.ndarray, min_norm: float = 0.01) -> np.ndarray:
    """vec / |vec|, or `default` when vec is shorter than `min_norm`."""
    norm = vec_norm(vec)
    return vec / norm if norm >= min_norm else default


def _deadband(vec: np.ndarray, width: float) -> np.ndarray:
    norm = vec_norm(vec)
    if norm <= width or norm < 1e-12:
        return np.zeros_like(vec)
    return vec * ((norm - width) / norm)


def _across(world_M_object: pin.SE3, world_M_hand: pin.SE3, v_o: np.ndarray,
            axis: np.ndarray) -> np.ndarray:
    """A vector of O in hand axes, without its part along the approach axis (a move
    across it, at the depth the hand is)."""
    v = np.array(world_M_hand.rotation).T @ np.array(world_M_object.rotation) @ v_o
    return v - float(v @ axis) * axis


def pose_vector(iMj: pin.SE3) -> np.ndarray:
    """h = (t, uθ) of iMj: translation (m) and axis-angle rotation (rad), 001 eq. 4."""
    return np.concatenate([np.array(iMj.translation), pin.log3(np.array(iMj.rotation))])


def close_targets_from_hand(hand: Any, posture: str) -> dict[str, float]:
    """The `close` joint targets of `posture` from a hand config mapping
    (config/hands/*.yaml) or a HandAdaptor-like object (`postures` by posture name, each
    with a `close` mapping, or a `config` mapping)."""
    if hand is None:
        return {}
    cfg = hand if isinstance(hand, Mapping) else getattr(hand, 'config', None)
    postures = None
    if isinstance(cfg, Mapping):
        postures = cfg.get('postures')
    if postures is None:
        postures = getattr(hand, 'postures', None)
    if not isinstance(postures, Mapping) or posture not in postures:
        raise ValueError(f'GraspController: hand has no posture {posture!r} '
                         f'(postures: {sorted(postures) if isinstance(postures, Mapping) else postures})')
    entry = postures[posture]
    close = entry.get('close', {}) if isinstance(entry, Mapping) else getattr(entry, 'close', {})
    return {k: float(v) for k, v in (close or {}).items()}


def posture_contact_from_hand(hand: Any, posture: str) -> str | None:
    """The `contact` of `posture` (config/hands/*.yaml: postures.<p>.contact: enclose, hook,
    face, point) from a hand config mapping or a HandAdaptor-like object; None when the
    config does not say."""
    if hand is None:
        return None
    cfg = hand if isinstance(hand, Mapping) else getattr(hand, 'config', None)
    postures = cfg.get('postures') if isinstance(cfg, Mapping) else None
    if postures is None:
        postures = getattr(hand, 'postures', None)
    entry = postures.get(posture) if isinstance(postures, Mapping) else None
    if entry is None:
        return None
    return entry.get('contact') if isinstance(entry, Mapping) else getattr(entry, 'contact', None)


def finger_size_from_hand(hand: Any) -> tuple[float, float]:
    """(distal length, width) of a finger (m) from a HandAdaptor or a hand config mapping
    (`geometry.distal_length`, `geometry.finger_width`); 0 where it does not say."""
    if hand is None or not isinstance(hand, Mapping):
        return (float(getattr(hand, 'distal_length', 0.0) or 0.0),
                float(getattr(hand, 'finger_width', 0.0) or 0.0))
    geometry = hand.get('geometry')
    geometry = geometry if isinstance(geometry, Mapping) else {}
    return (float(geometry.get('distal_length') or 0.0),
            float(geometry.get('finger_width') or 0.0))


def pad_spec_from_hand(hand: Any) -> tuple[float, float] | None:
    """(pitch (m), stiffness (kPa/mm)) of the fingertip pads from a HandAdaptor (`pad`)
    or a hand config mapping (`geometry.pad`); None for a hand without pads."""
    if isinstance(hand, Mapping):
        geometry = hand.get('geometry')
        pad = geometry.get('pad') if isinstance(geometry, Mapping) else None
        if not isinstance(pad, Mapping):
            return None
        return float(pad['pitch']), float(pad['stiffness_kpa_per_mm'])
    pad = getattr(hand, 'pad', None)
    return None if pad is None else (float(pad.pitch), float(pad.stiffness_kpa_per_mm))


def splay_from_hand(hand: Any) -> dict[str, float]:
    """The hand's `splay` joints (rad) from a HandAdaptor or a hand config mapping."""
    splay = hand.get('splay') if isinstance(hand, Mapping) else getattr(hand, 'splay', None)
    return {k: float(v) for k, v in (splay or {}).items()}


@dataclass
class _Finger:
    joints: list[str]
    start: dict[str, float]
    goal: dict[str, float]
    command: dict[str, float]
    state: str = 'closing'                  # closing | contact | stalled | closed
    stall_since: float | None = None


class GraspController:
    """Reach, preshape, grasp and hold the grasp link (module docstring).

    plan: the PhysicalInteractionTask; hand: the hand config mapping or a HandAdaptor
    (for the `close` targets of the plan's posture; None: no closing).
    Params: see `DEFAULTS` (gains 1/s, speeds m/s and rad/s, accelerations, tolerances in
    m and deg, forces in N, pressures in kPa, times in s).
    """

    DEFAULTS = {
        'gain': 1.5,                     # λ of eq. 4 while reaching (1/s)
        'hold_gain': 2.0,                # λ of eq. 4 while interacting (1/s)
        'v_max': 0.15, 'w_max': 0.6, 'a_max': 0.4, 'alpha_max': 1.5,
        'v_approach': 0.03,              # speed along the approach axis (m/s)
        'v_guarded': 0.01,               # speed of the guarded overtravel (m/s)
        'v_hold': 0.03, 'w_hold': 0.3,   # limits while holding the grasp link
        'free_limit_deg': 15.0,          # free DOFs (Sc = 0) are left alone within this ...
        'free_limit_m': 0.01,            # ... (rotation, translation) of HMG*
        'pregrasp_tol_m': 0.004, 'pregrasp_tol_deg': 2.0,
        'pregrasp_blocked_tol_m': 0.04,  # held by contact this close to the pre-grasp: on
        #                                  (the believed pose's error at the part)
        'grasp_tol_m': 0.002, 'grasp_tol_deg': 1.0,
        'guarded_overtravel_m': None,    # None: 0.02 on hook/one-finger preshapes, else 0
        'contact_force_N': 3.0,          # push back along the approach axis = contact ...
        'contact_persist_s': 0.02,       # ... seen that long without a break, and more than
        'contact_cone': 2.5,             # this times the lateral force: not a face's friction,
        #                                  which holds up to the pads' 1.2 times the normal
        #                                  force (a hook finger stuck on the drawer front
        #                                  read 9.6 N of push with 6.3 N lateral, measured)
        'reach_compliance': 0.01,        # m/s per N of environment force while reaching
        'reach_deadband_N': 1.0,
        'blocked_time_s': 0.3,           # lateral contact without motion = goal blocked
        'stall_window_s': 1.0,           # no progress for this long ...
        'stall_tol_factor': 3.0,         # ... within this x the tolerance = arrived
        'reach_collision_force_N': 15.0, # unexpected contact before the pre-grasp ...
        'reach_collision_persist_s': 0.03,  # ... held this long: the inertial spike of a
                                            # watchdog stop at 0.15 m/s is 18 N for 8 ms
        'close_speed': 1.0,              # finger closing rate (rad/s)
        'close_compliance': 0.01,        # m/s per N of push back while closing, on plans
        #                                  with limits.yield_while_closing (lifts)
        'tactile_contact_kpa': 5.0,      # a pad taxel above this = finger contact
        'squeeze_rad': 0.08,             # extra closing past the contact (grip force)
        'stall_error_rad': 0.12, 'stall_time_s': 0.15,
        'settle_s': 0.2,                 # wait after the last finger stops
        'use_tactile': True,             # False: fingers stop on stall only
        'preshape_time_s': 0.0,          # minimum preshape time before the approach
        'close_targets': None,           # override of the posture's `close` targets
        'reach_timeout_s': 30.0, 'grasp_timeout_s': 6.0,
        'path_gain': 3.0,                # λ of eq. 4 along the reach path (1/s)
        'path_speed': 0.12,              # feed-forward along the reach path (m/s)
        'path_resample_rad': 0.05,       # joint step between reach-path waypoints (rad)
        'search_step_m': 0.015,          # contact search (_search_next): a hook stopped
        'search_steps': 4,               # on its way in, or fingers closed on air: back
        'search_retreat_m': 0.02,        # off, shift G by -/+ one step, then two; retry
        'enclose_search_step_m': 0.008,  # closed on air: the tip pinch takes a 20 mm strip
        'enclose_search_steps': 6,       # in 30 mm, +-5 mm, so the windows must overlap
        'search_leg_timeout_s': 2.0,     # a back-off or across move held this long: go on
        'landed_short_m': 0.004,         # an enclosing approach stopped this far short of
        'landed_top_step_m': 0.006,      # a pinch at the face landing this much deeper than
        #                                  one before is on the face (half the 12 mm strip)
        'landed_offset_m': 0.008,        # the grasp by a contact this far off H along X_G:
        #                                  a fingertip on the part (_landed_side; 4 mm, not
        #                                  10: a tip on the 12 mm handle strip of the
        #                                  sliding door stopped 4.6-4.9 mm short, measured)
        'edge_speed': 0.02,              # edge search (_edge_step): sliding speed (m/s),
        'edge_force_N': 2.0,             # the light press held while sliding,
        'edge_admittance': 0.002,        # m/s along the approach axis per N of press error,
        'edge_drop_m': 0.02,             # fell this far below the last support = off the
        #                                  edge (the bookshelf's neighbours differ 10 mm),
        'edge_sweep_m': 0.10,            # slid this far without an edge: give up,
        #                                  unless falling then (1.5 x edge_drop_m more)
        'edge_block_N': 4.0,             # resisted this much along the slide, with under
        #                                  1 mm of it in blocked_time_s: a step up
        'edge_friction': 1.2,            # less the pad's friction, this much times the
        #                                  press (the books: 2.2 N against a 1.9 N press,
        #                                  measured; landing on a lower book after a fall,
        #                                  12 N of press came with 9.5 N of it)
        'miss_step_m': 0.03,             # no contact past G beside a free edge (_miss_next):
        'miss_steps': 3,                 # G this much away from it, this many times
        'rigid_contact_N': 5.0,          # a side push's approach stopped this hard did
        'rigid_lift_m': 0.025,           # not meet a part that gives way: lift this much
        #                                  (_lift_off_rigid; the sliding door gave 3.3-3.4 N
        #                                  at contact, the cabinet's fixed body 6.1-8.1 N)
        'feel_speed': 0.02,              # a missed landing feels for the part's faces
        'feel_force_N': 3.0,             # from beside (_feel_step) at this speed, up to
        'feel_sweep_m': 0.12,            # this far, until this lateral force
        'release_s': 0.5,                # a plan with limits.release_m (a step another one
        #                                  follows): fingers to the preshape this long, ...
        'release_timeout_s': 6.0,        # ... then back off along the approach axis
        'regrasps': 2,                   # a plan with limits.part_extent_y_m (pick and
        'regrasp_turn_deg': 2.5,         # place): the part read this far turned about the
        'regrasp_offset_m': 0.006,       # approach axis or off centre along the finger
        'regrasp_back_m': 0.02,          # pair (core.control.in_hand) is grasped again,
        'regrasp_clear_m': 0.008,        # the hand backed off this much, turned and moved
        'regrasp_settle_rad': 0.02,      # (the fingers back at the preshape to this;
        'regrasp_speed': 0.06,           # the legs at this speed and eq. 4 gain, 1/s: 6-7 s
        'regrasp_gain': 3.0,             # a regrasp at approach speed ran into the 60 s
        #                                  scenario limit, measured)
        #                                  onto it (_regrasp), at most `regrasps` times
    }

    def __init__(self, plan: PhysicalInteractionTask, hand: Any = None, *,
                 ee_M_sensor: pin.SE3 = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.03])),
                 world_M_base: pin.SE3 | None = None, kin: ArmKinematics | None = None,
                 pad_frames: Callable[[Mapping[str, float] | None], Mapping[str, pin.SE3]]
                 | None = None, **params):
        unknown = set(params) - set(self.DEFAULTS)
        if unknown:
            raise ValueError(f'GraspController: unknown parameters {sorted(unknown)}; '
                             f'expected some of {sorted(self.DEFAULTS)}')
        self.params = {**self.DEFAULTS, **params}
        prm = self.params
        self.plan = plan
        self.ee_M_hand = plan.hand_frame.to_se3()
        self.hMg_star = plan.HMG_star.to_se3()
        self.o_M_g = plan.grasp_frame.to_se3()
        self._o_M_g0 = self.o_M_g               # the planned G (the hook search moves G)
        self._search_origin = self.o_M_g        # what the contact search's steps are from
        #                                         (the planned G; a regrasp's, once made)
        self._search_k = 0
        self._search_tried: list[float] = []       # the G offsets the search tried (m)
        self._landed_side_last = 0.0               # the side of the last landed move
        self._stop_x = 0.0       # where along X_H the contact that ended the approach was
        self._search_first = -1.0                  # the side the contact search tries first
        self._top_depth: float | None = None       # the shallowest landing on the part's top
        # the retreat's poses to go through, each with the finger targets to take there
        # first (None: keep them); a regrasp's legs run faster (_regrasp)
        self._search_via: list[tuple[pin.SE3, dict[str, float] | None]] = []
        self._regrasp_legs = False
        self._opening_since: float | None = None   # a search waits for the hand to open
        self._open_tol = self.HAND_OPEN_TOL_RAD    # ... to within this of its targets
        self.o_M_p = plan.pregrasp_frame.to_se3()
        self.Sc = np.asarray(plan.Sc, dtype=float)
        self.preshape = {k: float(v) for k, v in plan.hand_joint_targets.items()}
        self.close = (close_targets_from_hand(hand, plan.hand_posture)
                      if prm['close_targets'] is None
                      else {k: float(v) for k, v in prm['close_targets'].items()})
        self.contact = posture_contact_from_hand(hand, plan.hand_posture)
        # An enclosing posture (or, when the config does not say, one with closing targets)
        # is a grasp only once fingers touch the part: closing on air is a failed grasp.
        self.needs_finger_contact = self.contact == 'enclose' or (
            self.contact is None and bool(self.close))
        self.at_face = bool(plan.limits.get('tips_at_parent_face'))
        overtravel = prm['guarded_overtravel_m']
        if overtravel is None:
            # pushes, and a pinch made at the parent face (the planner's
            # `tips_at_parent_face`: a door further than believed leaves the fingertips
            # closing in front of the part; 50 mm: the sliding door's strip, 5 degrees
            # and 2 cm off, was 37 mm deeper than believed, seed 7 trial 17)
            pushes = plan.preshape in HOOK_LIKE or self.contact in ('hook', 'face', 'point')
            overtravel = 0.05 if self.at_face else 0.02 if pushes else 0.0
        self.overtravel = float(overtravel)
        self.release_m = float(plan.limits.get('release_m', 0.0))
        self.yield_while_closing = bool(plan.limits.get('yield_while_closing'))
        # a side push beside a parent face whose overtravel met nothing feels for that
        # face's depth (_start_probe)
        self.face_probe_m = float(plan.limits.get('parent_face_probe_m', 0.0))
        self.tip_clearance_m = float(plan.limits.get('tip_clearance_m', 0.0))
        self._probe: dict[str, Any] | None = None  # the face probe in progress (or done)
        self._lifted = False                       # _lift_off_rigid done
        # the edge search: (O axis, the free face's coordinate on it, how far from it the
        # finger may reach: limits.edge_room_<axis>_m, default twice G's distance to it)
        g_o = np.array(self.o_M_g.translation)
        self.edges: list[tuple[int, float, float]] = []
        for k in (1, 0):
            edge = plan.limits.get(f'free_edge_{"xy"[k]}_m')
            if edge is not None:
                room = plan.limits.get(f'edge_room_{"xy"[k]}_m',
                                       2.0 * abs(float(edge) - g_o[k]))
                self.edges.append((k, float(edge), float(room)))
        # faces a missed landing feels for from beside (_start_feel): the free edges and
        # limits.free_face_<axis>_m (felt, never slid to)
        self.faces = [(k, float(plan.limits[f'free_{w}_{"xy"[k]}_m'])) for k in (0, 1)
                      for w in ('edge', 'face') if f'free_{w}_{"xy"[k]}_m' in plan.limits]
        self._faces_left = list(self.faces)        # faces not felt for yet
        self._feel: dict[str, Any] | None = None   # the feel in progress
        # the finger on a top face: the distal link along X_H, the pad under H
        length, width = finger_size_from_hand(hand)
        self.footprint_half = np.array([0.5 * length, 0.5 * width])
        # the part squared and centred in the hand by touch before the task (_in_hand_fix):
        # a plan that gives the part's extent along Y_G, with the pads' poses and model
        extent = plan.limits.get('part_extent_y_m')
        self.part_extent_y = None if extent is None else float(extent)
        self.pad_frames = pad_frames
        self._pad = pad_spec_from_hand(hand)
        # the planned approach axis in H (P is straight behind G along Z_G): the axis the
        # part is squared about (the last approach's can be tilted by a short leg)
        self._approach_h = np.array(self.hMg_star.rotation[:, 2])
        self.splay = splay_from_hand(hand)
        self._first_touch: dict[str, tuple[np.ndarray, dict[str, float]]] = {}
        self._regrasps = 0
        self._edge: dict[str, Any] | None = None   # the edge search in progress
        self._edges_left = list(self.edges)        # edges not searched yet
        self._misses = 0                           # approaches that met nothing (_miss_next)
        self.reach_limits = TwistLimits(prm['v_max'], prm['w_max'], prm['a_max'],
                                        prm['alpha_max'])
        self.limiter = TwistLimiter(self.reach_limits)
        self.phase = 'idle'
        self.stage = ''
        self.reason = ''
        self._t_phase = 0.0
        self._t_stage = 0.0
        self._world_M_hand_goal: pin.SE3 | None = None
        self._fingers: dict[str, _Finger] = {}
        self._targets = dict(self.preshape)
        self._settle_since: float | None = None
        self._touch_since: float | None = None
        self._collision_since: float | None = None
        self._axis = _Z                     # approach axis in H (set at the pre-grasp)
        self._progress: deque = deque()
        self._err_hist: deque = deque()
        self.h_M_s = self.ee_M_hand.actInv(ee_M_sensor)
        # a plan with its own arm path (pick and place): off the reach path, the arm's
        # redundancy is held at the path's grasp configuration (the transport's branch)
        self.grasp_q = np.asarray(plan.joint_path[0], dtype=float) if plan.joint_path \
            else None
        # the approved reach (plan.reach_path) needs the arm base to become flange poses
        self.path: PathFollower | None = None
        if plan.reach_path and world_M_base is not None:
            kin = kin or ArmKinematics()
            joints = dense_path(plan.reach_path, kin.nq, prm['path_resample_rad'])
            self.path = PathFollower([world_M_base * kin.flange_pose(q) for q in joints],
                                     joints=joints, gain=prm['path_gain'],
                                     v_ff=prm['path_speed'])

    # -- helpers -----------------------------------------------------------------------
    def _hMg_star_inv(self) -> pin.SE3:
        """HMG*⁻¹, computed once per HMG* object."""
        cached = self.__dict__.get('_hMg_star_inv_cache')
        if cached is None or cached[0] is not self.hMg_star:
            cached = self._hMg_star_inv_cache = (self.hMg_star, self.hMg_star.inverse())
        return cached[1]

    def model_hMg(self, world_M_ee: pin.SE3, world_M_object: pin.SE3) -> pin.SE3:
        """HMG from the believed object pose: (wMe·EMH)⁻¹ · wMo · OMG. The last result is
        kept for the same pose objects (a lockstep step asks twice: for the estimator's
        prior and in `step`); a copy is returned each time."""
        c = self.__dict__.get('_model_hMg_cache')
        if c is None or c[0] is not world_M_ee or c[1] is not world_M_object \
                or c[2] is not self.ee_M_hand or c[3] is not self.o_M_g:
            c = self._model_hMg_cache = (world_M_ee, world_M_object, self.ee_M_hand,
                                         self.o_M_g, (world_M_ee * self.ee_M_hand).actInv(
                                             world_M_object * self.o_M_g))
        return c[4].copy()

    def _servo(self, hMh_star: pin.SE3, gain: float, Sc: np.ndarray | None = None) -> np.ndarray:
        v_h = gain * pose_vector(hMh_star)
        if Sc is not None:
            v_h = Sc * v_h
        return v_h

    def _limits(self, v_max: float, w_max: float, a_max: float,
                alpha_max: float) -> TwistLimits:
        """TwistLimits(v_max, w_max, a_max, alpha_max), made (and checked) once per set of
        values instead of every step."""
        cache = self.__dict__.setdefault('_limits_cache', {})
        key = (v_max, w_max, a_max, alpha_max)
        lim = cache.get(key)
        if lim is None:
            lim = cache[key] = TwistLimits(v_max, w_max, a_max, alpha_max)
        return lim

    def _set_phase(self, phase: str, t: float, reason: str = '') -> None:
        if phase != self.phase:
            self.phase = phase
            self._t_phase = t
        self.reason = reason

    def abort(self, reason: str, t: float) -> None:
        """Fail now with `reason` (an input lost for too long, seen by the node); the step
        then commands zero."""
        if self.phase not in ('done', 'failed'):
            self._set_phase('failed', float(t), reason)

    def _set_stage(self, stage: str, t: float) -> None:
        if stage != self.stage:
            self.stage = stage
            self._t_stage = t

    def _out(self, v_h: np.ndarray | None, t: float, hMg_model: pin.SE3 | None,
             limits: TwistLimits | None = None) -> GraspOutputs:
        if v_h is None:
            v_h_cmd = self.limiter.stop(t)
        else:
            if limits is not None:
                self.limiter.limits = limits
            v_h_cmd = self.limiter.step(v_h, t)
        twist_ee = cached_matrix(self, '_ee_W_h', self.ee_M_hand, 'action') @ v_h_cmd
        out = GraspOutputs(twist_ee, dict(self._targets), self.phase, self.reason, self.stage,
                           hMg_model, v_h_cmd)
        if self.grasp_q is not None and self.phase in ('reaching', 'grasping'):
            out.posture = self.grasp_q       # the path stage sends its waypoint's instead
        return out

    def _within(self, hMh_star: pin.SE3, tol_m: float, tol_deg: float) -> bool:
        return self._within_h(pose_vector(hMh_star), tol_m, tol_deg)

    @staticmethod
    def _within_h(h: np.ndarray, tol_m: float, tol_deg: float) -> bool:
        return (vec_norm(h[:3]) <= tol_m
                and math.degrees(vec_norm(h[3:])) <= tol_deg)      # (= np.degrees)

    def _start_closing(self, joints_now: Mapping[str, float]) -> None:
        groups: dict[str, list[str]] = {}
        for name in self.close:
            finger = name.split('_')[0]
            groups.setdefault(finger, []).append(name)
        self._fingers = {}
        self._first_touch = {}
        for finger, names in groups.items():
            start = {n: float(self._targets.get(n, joints_now.get(n, 0.0))) for n in names}
            self._fingers[finger] = _Finger(names, start, {n: self.close[n] for n in names},
                                            dict(start))
        self._settle_since = None

    def _close_fingers(self, inputs: GraspInputs, t: float, dt: float) -> bool:
        """Advance every finger; True when all have stopped (contact, stall or closed)."""
        prm = self.params
        joints = inputs.hand_joints or {}
        for finger, f in self._fingers.items():
            if f.state != 'closing':
                continue
            pad = None if inputs.tactile is None else inputs.tactile.get(finger)
            touched = (prm['use_tactile'] and pad is not None
                       and float(np.nanmax(np.asarray(pad, dtype=float)))
                       > prm['tactile_contact_kpa'])
            lag = max((abs(f.command[n] - joints.get(n, f.command[n])) for n in f.joints),
                      default=0.0)
            if lag > prm['stall_error_rad']:
                f.stall_since = t if f.stall_since is None else f.stall_since
            else:
                f.stall_since = None
            stalled = f.stall_since is not None and t - f.stall_since >= prm['stall_time_s']
            if touched or stalled:
                f.state = 'contact' if touched else 'stalled'
                if touched:             # where the pad first met the part (_in_hand_fix)
                    self._first_touch[finger] = (np.array(pad, dtype=float), dict(joints))
                for n in f.joints:
                    q = joints.get(n, f.command[n])
                    sense = np.sign(f.goal[n] - f.start[n]) or 1.0
                    f.command[n] = float(q + sense * prm['squeeze_rad'])
                continue
            done = True
            for n in f.joints:
                step = prm['close_speed'] * dt
                err = f.goal[n] - f.command[n]
                f.command[n] += float(min(max(err, -step), step))       # (= np.clip)
                done &= abs(f.goal[n] - f.command[n]) < 1e-9
            if done:
                f.state = 'closed'
        for f in self._fingers.values():
            self._targets.update(f.command)
        return all(f.state != 'closing' for f in self._fingers.values())

    def _closed_on_air(self) -> bool:
        """An enclosing grasp whose fingers all reached their closing targets without a
        touch (tactile) or a stall (a finger held by the part): nothing is in the hand."""
        return (self.needs_finger_contact and bool(self._fingers)
                and all(f.state == 'closed' for f in self._fingers.values()))

    HAND_OPEN_TOL_RAD = 0.1

    def _hand_open(self, joints: dict[str, float]) -> bool:
        """Every finger joint within `_open_tol` (HAND_OPEN_TOL_RAD unless a regrasp says)
        of its opening target (the preshape's, or the splay of a regrasp; joints not
        reported count as open)."""
        return all(abs(joints.get(k, v) - v) <= self._open_tol
                   for k, v in self._targets.items() if k in self.preshape)

    def _pinch_off_centre(self) -> bool:
        """A two-finger pinch (an enclosing posture that closes two opposing fingers, the
        tip pinch) with one finger closed on air: the other pushes the part alone, so the
        part sits off the closing axis's centre and slips out as soon as the task pulls
        (measured: sliding_door_unknown_sense, f1 closed, f2 stalled, lost contact)."""
        states = [f.state for f in self._fingers.values()]
        return (self.needs_finger_contact and len(states) == 2 and 'closed' in states
                and any(s != 'closed' for s in states))

    def _in_hand_fix(self, inputs: GraspInputs
                     ) -> tuple[float, np.ndarray, str, str | None] | None:
        """(turn about the approach axis (rad), shift along the pair (m, in H), why, the
        pair finger closed on air or None) that squares and centres the part in the hand,
        read from the pads (core.control.in_hand:
        the lone finger's pad for the turn; the pair's first touches, or a pair finger
        closed on air, for the offset along the pair, read only when the part is square:
        a turned face also touches a pad on one side); None when it sits within
        `regrasp_turn_deg` / `regrasp_offset_m`, the plan gives no extent or no regrasp
        is left."""
        prm = self.params
        if self.part_extent_y is None or self.pad_frames is None or self._pad is None \
                or not prm['use_tactile'] or inputs.tactile is None \
                or self._regrasps >= prm['regrasps']:
            return None
        # which finger is which, from the pads as preshaped (a finger of the pair closed
        # on air has turned its pad away)
        opened = self.pad_frames(self.preshape)
        roles = finger_roles({f: opened[f] for f in self._fingers if f in opened})
        if roles is None or roles.lone not in inputs.tactile:
            return None
        frames = self.pad_frames(inputs.hand_joints)
        pitch, stiffness = self._pad
        threshold = prm['tactile_contact_kpa']
        axis = self._approach_h
        lone = (np.asarray(inputs.tactile[roles.lone], dtype=float), frames[roles.lone])
        turn = pad_turn(*lone, axis, threshold, pitch, stiffness) or 0.0
        a, b = roles.pair
        spread = np.array(opened[a].translation - opened[b].translation)
        spread = _unit_or(spread - float(spread @ axis) * axis, np.array([0.0, 1.0, 0.0]))
        on_air = [f for f in roles.pair if self._fingers[f].state == 'closed']
        square = abs(turn) <= math.radians(prm['regrasp_turn_deg'])
        offset = None
        if len(on_air) == 1 or square:
            touches = {f: (image, self.pad_frames(joints)[f])
                       for f, (image, joints) in self._first_touch.items() if f in roles.pair}
            offset = pair_offset(touches, on_air[0] if len(on_air) == 1 else None, opened, roles,
                                 self.part_extent_y, spread, threshold, pitch, lone)
        offset = 0.0 if offset is None else offset
        if square and abs(offset) <= prm['regrasp_offset_m']:
            return None
        why = (f'the part sits {math.degrees(turn):+.1f} deg about the approach axis and '
               f'{1e3 * offset:+.0f} mm along {a}-{b} in the hand')
        return turn, offset * spread, why, on_air[0] if len(on_air) == 1 else None

    def _uncurl_on_air(self) -> None:
        """A plan whose part is squared in the hand (limits.part_extent_y_m): a finger
        that closed on air beside the part, while the others hold it, goes back to the
        preshape now. Curled past the part's end, it sweeps the end's corner when the hand
        opens at the place (it turned a block placed within 1 deg by 37 deg, measured);
        now the part is held by the others while it passes."""
        if self.part_extent_y is None:
            return
        held = [f for f in self._fingers.values() if f.state in ('contact', 'stalled')]
        if len(held) < 2:
            return
        for f in self._fingers.values():
            if f.state == 'closed':
                f.command.update({n: self.preshape.get(n, f.start[n]) for n in f.joints})
                self._targets.update(f.command)

    def _regrasp(self, world_M_hand: pin.SE3, turn: float, shift: np.ndarray, why: str,
                 on_air: str | None, t: float, hMg_model: pin.SE3) -> GraspOutputs:
        """Let go and grasp again `turn` about the approach axis and `shift` across it
        (H): the fingers splay (the hand's `splay`), the hand backs off
        `regrasp_back_m`, turns and moves, the fingers come back to the preshape, the hand
        approaches and closes; G moves with it (HMG* kept), so the new grasp
        holds the part where the plan's does. A finger of the pair that closed on air is
        curled beside the part's end: it opens only once the hand has moved
        `regrasp_clear_m` away from the part (swept through the end's corner, it turned
        the block 40 deg, measured), and the move across makes that up."""
        prm = self.params
        self._regrasps += 1
        axis = self._approach_h
        splayed = {**self.preshape, **{k: v for k, v in self.splay.items() if k in self.preshape}}
        shift = np.asarray(shift, dtype=float)
        if on_air is not None:
            side = _unit_or(shift, np.zeros(3), 1e-9)
            away = world_M_hand * pin.SE3(np.eye(3), -prm['regrasp_clear_m'] * side)
            shift = shift + prm['regrasp_clear_m'] * side
            curled = {n: self._targets[n] for n in self._fingers[on_air].joints}
        else:
            away, curled = world_M_hand, {}
        M = pin.SE3(pin.exp3(turn * axis), shift)
        self.o_M_g = self.o_M_g * self._hMg_star_inv() * M * self.hMg_star
        self._search_origin = self.o_M_g          # a contact search now steps from here
        back = away * pin.SE3(np.eye(3), -prm['regrasp_back_m'] * axis)
        # the fingers preshaped again before the approach (closing from the splay, the
        # proximal links met the block's top edge first and tipped it 17 deg, measured)
        self._retreat(away, [away, back, back * M, back * M], t,
                      opens=[splayed if curled else None, None, None, dict(self.preshape)])
        self._targets = {**splayed, **curled}
        self._opening_since = t
        self._fingers = {}
        self._set_phase('reaching', t)
        self.reason = f'regrasp {self._regrasps}: {why}'
        return self._out(None, t, hMg_model)

    @property
    def finger_states(self) -> dict[str, str]:
        return {k: f.state for k, f in self._fingers.items()}

    @property
    def g_shift(self) -> np.ndarray:
        """How far the contact and edge searches moved G from the plan's (m, in O)."""
        return np.array(self.o_M_g.translation - self._o_M_g0.translation)

    # -- step --------------------------------------------------------------------------
    def step(self, inputs: GraspInputs, t: float) -> GraspOutputs:
        """One control step at time t (s): the flange twist and the finger targets."""
        prm = self.params
        t = float(t)
        dt = 0.0 if not hasattr(self, '_t_last') else max(0.0, t - self._t_last)
        self._t_last = t
        hMg_model = self.model_hMg(inputs.world_M_ee, inputs.world_M_object)
        world_M_hand = inputs.world_M_ee * self.ee_M_hand

        if self.phase in ('done', 'failed'):
            return self._out(None, t, hMg_model)
        if inputs.task_phase == 'failed' and self.phase == 'interacting':
            self._set_phase('failed', t, 'task controller failed')
            return self._out(None, t, hMg_model)
        if inputs.task_phase == 'done' and self.phase == 'interacting' and \
                self.stage not in ('release', 'depart'):
            if self.release_m <= 0.0:
                self._set_phase('done', t, 'task done')
                return self._out(None, t, hMg_model)
            self._targets = dict(self.preshape)          # open to the preshape
            self._world_M_hand_goal = world_M_hand
            self._set_stage('release', t)
        if self.phase == 'idle':
            self._set_phase('reaching', t)
            self._set_stage('path' if self.path is not None else 'pregrasp', t)
            self._targets = dict(self.preshape)
        if inputs.wrench_hand is None:
            self.reason = 'wrench stale: holding still'
            return self._out(None, t, hMg_model)
        wrench = np.asarray(inputs.wrench_hand, dtype=float)
        force = vec_norm(wrench[:3])
        w_env_h = cached_matrix(self, '_h_Wd_s', self.h_M_s, 'dualAction') @ wrench

        if self.phase == 'reaching':
            return self._reach(inputs, t, hMg_model, world_M_hand, force, w_env_h)

        if self.phase == 'grasping':
            if t - self._t_phase > prm['grasp_timeout_s']:
                self._set_phase('failed', t, f'grasp timeout after {prm["grasp_timeout_s"]} s')
                return self._out(None, t, hMg_model)
            needs_tactile = prm['use_tactile'] and any(
                f.state == 'closing' for f in self._fingers.values())
            if needs_tactile and inputs.tactile is None:
                self.reason = 'tactile stale: holding still'
                return self._out(None, t, hMg_model)
            all_stopped = self._close_fingers(inputs, t, dt)
            if all_stopped:
                self._settle_since = t if self._settle_since is None else self._settle_since
                if t - self._settle_since >= prm['settle_s']:
                    states = ', '.join(f'{k}: {v}' for k, v in self.finger_states.items())
                    if self._closed_on_air():
                        if self.at_face and abs(self._stop_x) > prm['landed_offset_m']:
                            # a pinch at the parent face stopped off centre by a tip on
                            # the part's top (a 12 mm strip under f1, measured): search
                            # that side first, and remember how deep the top is
                            if self._search_k == 0:
                                self._search_first = math.copysign(1.0, self._stop_x)
                            self._note_top(self._depth(inputs.world_M_object, world_M_hand))
                        return self._search_next(world_M_hand, self._axis, t, hMg_model,
                                                 f'every finger closed on air ({states})')
                    if self._pinch_off_centre():
                        return self._search_next(world_M_hand, self._axis, t, hMg_model,
                                                 f'a pinch finger closed on air ({states})')
                    fix = self._in_hand_fix(inputs)
                    if fix is not None:
                        return self._regrasp(world_M_hand, *fix, t, hMg_model)
                    self._uncurl_on_air()
                    self._set_phase('interacting', t, f'grasped ({states})' if states
                                    else 'grasped')
                    self._set_stage('holding', t)
            hMh_star = world_M_hand.actInv(self._world_M_hand_goal)
            lim = self._limits(prm['v_hold'], prm['w_hold'], prm['a_max'], prm['alpha_max'])
            v_h = self._servo(hMh_star, prm['gain'])
            if self.yield_while_closing:
                # the squeeze's own push of the part into its support is yielded to, back
                # along the approach axis only; not for every plan: a pinch whose tips
                # must reach a parent face closed on air, and a block to be placed turned
                # further in the grasp (seed 7, 4 and 3 of 20, yielding everywhere)
                push = -float(w_env_h[:3] @ self._axis)
                v_h[:3] -= prm['close_compliance'] * max(0.0, push - prm['reach_deadband_N']) \
                    * self._axis
            return self._out(v_h, t, hMg_model, lim)

        if self.stage in ('release', 'depart'):
            return self._release(t, hMg_model, world_M_hand, w_env_h)
        if self.grasp_q is not None:
            # a part carried along the plan's own arm path (pick and place): the transport
            # moves the hand and the part goes with it, so holding HMG* would only fight
            # it (a part read 3.8 deg turned in the hand held the arm still at a waypoint
            # until the timeout, the two twists cancelling, measured)
            return self._out(np.zeros(6), t, hMg_model)
        # interacting: eq. 4 on the constrained DOFs, from the estimated grasp link; the free
        # DOFs are free within +-free_limit (beyond it they are pulled back to its edge, so
        # a steady torque about a free axis cannot roll the hand off the part)
        hMg = inputs.grasp_link.hMg if inputs.grasp_link is not None else hMg_model
        hMh_star = hMg * self._hMg_star_inv()
        h = pose_vector(hMh_star)
        bound = np.concatenate([np.full(3, prm['free_limit_m']),
                                np.full(3, math.radians(prm['free_limit_deg']))])
        excess = h - np.minimum(np.maximum(h, -bound), bound)      # (= np.clip)
        v_h = prm['hold_gain'] * (self.Sc * h + (1.0 - self.Sc) * excess)
        lim = self._limits(prm['v_hold'], prm['w_hold'], prm['a_max'], prm['alpha_max'])
        return self._out(v_h, t, hMg_model, lim)

    def _reach(self, inputs: GraspInputs, t: float, hMg_model: pin.SE3,
               world_M_hand: pin.SE3, force: float, w_env_h: np.ndarray) -> GraspOutputs:
        """Two-step reaching (000 §V-A) with a compliant hand: the environment's force
        on the hand (past a deadband) moves it aside, laterally to the approach axis once
        descending, so a grazed door face or a part met off its believed place is
        followed instead of pushed; a lateral goal that contact blocks counts as reached."""
        prm = self.params
        if t - self._t_phase > prm['reach_timeout_s']:
            self._set_phase('failed', t, f'reach timeout after {prm["reach_timeout_s"]} s')
            return self._out(None, t, hMg_model)
        if self.stage == 'retreat' and self._opening_since is not None:
            # a search from a squeeze (a pinch off centre): open first, then back off, so
            # the hand neither drags the part nor reads the squeeze as a collision
            if not self._hand_open(inputs.hand_joints) and \
                    t - self._opening_since <= prm['search_leg_timeout_s']:
                self._collision_since = None
                self.reason = 'contact search: opening the hand'
                return self._out(np.zeros(6), t, hMg_model)
            self._opening_since, self._t_stage = None, t
            self._open_tol = self.HAND_OPEN_TOL_RAD
        if force <= prm['reach_collision_force_N'] or self.stage == 'edge':
            # (an edge search slides pressing on the part: its own step judges the force)
            self._collision_since = None
        elif self._collision_since is None:
            self._collision_since = t
        if self._collision_since is not None and \
                t - self._collision_since >= prm['reach_collision_persist_s']:
            self._set_phase('failed', t, f'unexpected contact while reaching ({force:.1f} N '
                                         f'for {1e3 * (t - self._collision_since):.0f} ms)')
            return self._out(None, t, hMg_model)
        self.reason = ''
        if self.stage == 'path':
            v_e, arrived = self.path.reference(inputs.world_M_ee)
            if not arrived:
                v_h = cached_matrix(self, '_h_W_ee', self.ee_M_hand, 'inverse_action') @ v_e
                out = self._out(v_h, t, hMg_model, self.reach_limits)
                out.posture = self.path.posture
                return out
            self._set_stage('pregrasp', t)
        f_env = _deadband(w_env_h[:3], prm['reach_deadband_N'])
        if self.stage == 'pregrasp':
            # the pre-grasp is a waypoint: held off it by contact (a face met where the
            # belief put free space), the hand goes on to the approach from where it is
            blocked = self._lateral_blocked(world_M_hand, f_env, t)
            world_M_goal = inputs.world_M_object * self.o_M_p * self._hMg_star_inv()
            hMh_star = world_M_hand.actInv(world_M_goal)
            h = pose_vector(hMh_star)
            held_off = blocked and vec_norm(h[:3]) <= prm['pregrasp_blocked_tol_m'] and \
                math.degrees(vec_norm(h[3:])) <= prm['pregrasp_tol_deg']
            if (held_off or self._arrived(hMh_star, prm['pregrasp_tol_m'],
                                          prm['pregrasp_tol_deg'], False, _Z, t)) \
                    and t - self._t_phase >= prm['preshape_time_s']:
                self._progress.clear()
                self._start_approach(hMg_model, t)
            else:
                v_h = self._servo(hMh_star, prm['gain'])
                v_h[:3] += prm['reach_compliance'] * f_env
                # after the reach path only its stand-off is left (core.feasibility): the
                # last centimetres near the part go at approach speed
                lim = self.reach_limits if self.path is None else self._limits(
                    prm['v_approach'], prm['w_max'], prm['a_max'], prm['alpha_max'])
                return self._out(v_h, t, hMg_model, lim)
        axis = self._axis if self.stage == 'approach' else _Z
        blocked = self._lateral_blocked(world_M_hand, f_env - float(f_env @ axis) * axis, t)
        if self.stage == 'retreat':
            hMh_star = world_M_hand.actInv(self._world_M_hand_goal)
            if self._within(hMh_star, prm['grasp_tol_m'], prm['grasp_tol_deg']) or \
                    t - self._t_stage > prm['search_leg_timeout_s']:
                if self._search_via:               # backed off: now across
                    self._world_M_hand_goal, targets = self._search_via.pop(0)
                    if targets is not None:        # move these fingers there first
                        self._targets = dict(targets)
                        self._opening_since = t
                        # the last leg's (back to the preshape) all the way before the
                        # approach: f3's last 0.09 rad, moving as the approach ran, shoved
                        # a block 12 mm and read 20 N, a collision (measured)
                        self._open_tol = self.HAND_OPEN_TOL_RAD if self._search_via \
                            else prm['regrasp_settle_rad']
                    self._t_stage = t
                    return self._out(np.zeros(6), t, hMg_model)
                self._start_approach(hMg_model, t)
                return self._out(np.zeros(6), t, hMg_model)
            # a regrasp's legs run with the fingers splayed clear of the part: faster (the
            # last, onto the preshaped fingers' pose, at approach speed)
            fast = self._regrasp_legs and bool(self._search_via)
            speed, gain = (prm['regrasp_speed'], prm['regrasp_gain']) if fast \
                else (prm['v_approach'], prm['gain'])
            lim = self._limits(speed, prm['w_max'], prm['a_max'], prm['alpha_max'])
            v_h = self._servo(hMh_star, gain)
            v_h[:3] += prm['reach_compliance'] * f_env      # off a face it rubs on
            return self._out(v_h, t, hMg_model, lim)
        if self.stage == 'edge':
            return self._edge_step(inputs, t, hMg_model, world_M_hand, w_env_h)
        if self.stage == 'feel':
            return self._feel_step(inputs, t, hMg_model, world_M_hand, w_env_h)
        if self.stage == 'probe':
            return self._probe_step(inputs, t, hMg_model, world_M_hand, w_env_h)
        # contact along the approach axis (the line from the pre-grasp to the grasp, in
        # H; Z_H for a pre-grasp straight behind G): the part pushes the hand back along
        # it; on the way in, more than sideways (a grazed face's friction is no contact
        # with the part); past the believed grasp (guarded, along Z_H), any push back
        f_axis = float(w_env_h[:3] @ axis)
        push = -f_axis
        touching = push > prm['contact_force_N'] and (
            self.stage == 'guarded'
            or push > prm['contact_cone'] * vec_norm(w_env_h[:3] - f_axis * axis))
        if not touching:
            self._touch_since = None
        elif self._touch_since is None:
            self._touch_since = t
        if touching and t - self._touch_since >= prm['contact_persist_s'] and \
                self.stage == 'approach' and self.contact == 'hook':
            # a hook is stopped behind the part (guarded, along Z_H), never on its way in:
            # this is the top of the part (or of its parent), not the gap behind it
            return self._search_next(world_M_hand, axis, t, hMg_model,
                                     'the hook met the part on its way in')
        if touching and t - self._touch_since >= prm['contact_persist_s'] and \
                self.stage == 'approach' and self.contact == 'enclose':
            side = self._landed_side(w_env_h, push, hMg_model, axis)
            depth = self._depth(inputs.world_M_object, world_M_hand)
            if side and self.at_face and self._top_depth is not None and \
                    depth > self._top_depth + prm['landed_top_step_m']:
                # deeper than a tip on the part's top went: the tips straddle the part and
                # one met the parent face first (tilted by the pose error; sliding door
                # seed 7 trial 0 read it as a landing and moved off the strip): close here
                side = 0.0
            elif side and side == -self._landed_side_last:
                # felt on the other side after a move toward the first: the part is
                # between the fingers (a tip pinch round a 20 mm strip, one tip on the door
                # face beside it, swung G -8, 0, -8, 0 mm, measured): close here
                side = 0.0
            if side:
                # a fingertip stopped on the part's top, off H along X_G: the part lies
                # under that finger, so G moves toward it (closing there grasps air)
                self._note_top(depth)
                return self._search_next(world_M_hand, axis, t, hMg_model,
                                         'a fingertip landed on the part', toward=side)
        if touching and t - self._touch_since >= prm['contact_persist_s']:
            if self._edges_left:
                return self._start_edge(inputs.world_M_object, world_M_hand, axis, t,
                                        hMg_model)
            if self.face_probe_m > 0.0 and self._probe is None and not self._lifted and \
                    push > prm['rigid_contact_N']:
                return self._lift_off_rigid(world_M_hand, axis, t, hMg_model, push)
            self._world_M_hand_goal = world_M_hand
            self._stop_x = float(w_env_h[4]) / push       # (_landed_side)
            self._enter_grasping(inputs, t, 'contact on approach')
            return self._out(None, t, hMg_model)   # guarded move: stop at once
        lateral = prm['reach_compliance'] * (f_env - float(f_env @ axis) * axis)
        if self.stage == 'approach':
            hMh_grasp = hMg_model * self._hMg_star_inv()
            if self._arrived(hMh_grasp, prm['grasp_tol_m'], prm['grasp_tol_deg'], blocked,
                             axis, t):
                if self.overtravel > 0.0:
                    self._set_stage('guarded', t)
                    self._err_hist.clear()
                    self._err_window_full = False
                    self._world_M_hand_goal = world_M_hand * pin.SE3(
                        np.eye(3), np.array([0.0, 0.0, self.overtravel]))
                else:
                    self._world_M_hand_goal = world_M_hand
                    self._enter_grasping(inputs, t, 'at the grasp pose')
                    return self._out(np.zeros(6), t, hMg_model)
            else:
                lim = self._limits(prm['v_approach'], prm['w_max'], prm['a_max'],
                                   prm['alpha_max'])
                v_h = self._servo(hMh_grasp, prm['gain'])
                if blocked:        # only the motion along the approach axis is left
                    v_h[:3] = float(v_h[:3] @ axis) * axis
                return self._out(v_h + np.concatenate([lateral, np.zeros(3)]), t, hMg_model,
                                 lim)
        # guarded overtravel along the approach axis from where the approach ended
        hMh_star = world_M_hand.actInv(self._world_M_hand_goal)
        if self._within(hMh_star, prm['grasp_tol_m'], prm['grasp_tol_deg']):
            return self._met_nothing(inputs, t, hMg_model, world_M_hand, axis,
                                     'guarded overtravel done without contact')
        if self._no_progress(vec_norm(np.array(hMh_star.translation)), t):
            # held short of the overtravel by what it pushes (a handle that yields on its
            # spring below the contact force): the part is there
            self._world_M_hand_goal = world_M_hand
            self._enter_grasping(inputs, t, 'guarded overtravel held by the part')
            return self._out(np.zeros(6), t, hMg_model)
        lim = self._limits(prm['v_guarded'], prm['w_max'], prm['a_max'], prm['alpha_max'])
        v_h = self._servo(hMh_star, prm['gain']) + np.concatenate([lateral, np.zeros(3)])
        return self._out(v_h, t, hMg_model, lim)

    def _release(self, t: float, hMg_model: pin.SE3, world_M_hand: pin.SE3,
                 w_env_h: np.ndarray) -> GraspOutputs:
        """A step of an object task that another one follows (plan `limits.release_m`,
        set by the planner from the request's `release`): with the task done, the fingers
        go back to the preshape for `release_s` while the hand holds still (following
        what pushes it: a handle returning on its spring), then the hand backs off
        `release_m` along the approach axis, away from the part, and the grasp is done.
        The next plan then starts from a hand clear of the object, so the F/T is tared
        free of contact and the reach is planned from where the arm is."""
        prm = self.params
        f_env = _deadband(w_env_h[:3], prm['reach_deadband_N'])
        hMh_star = world_M_hand.actInv(self._world_M_hand_goal)
        if self.stage == 'release' and t - self._t_stage >= prm['release_s']:
            self._world_M_hand_goal = world_M_hand * pin.SE3(
                np.eye(3), -self.release_m * self._axis)
            self._set_stage('depart', t)
            hMh_star = world_M_hand.actInv(self._world_M_hand_goal)
        elif self.stage == 'depart' and (
                self._within(hMh_star, prm['pregrasp_tol_m'], prm['pregrasp_tol_deg'])
                or t - self._t_stage > prm['release_timeout_s']):
            moved = 'backed off' if self._within(hMh_star, prm['pregrasp_tol_m'], 180.0) \
                else 'held short of'
            self._set_phase('done', t, f'task done; released and {moved} '
                                       f'{1e3 * self.release_m:.0f} mm along the approach')
            return self._out(None, t, hMg_model)
        v_h = self._servo(hMh_star, prm['gain'])
        v_h[:3] += prm['reach_compliance'] * f_env
        lim = self._limits(prm['v_approach'], prm['w_max'], prm['a_max'], prm['alpha_max'])
        return self._out(v_h, t, hMg_model, lim)

    def _start_approach(self, hMg_model: pin.SE3, t: float) -> None:
        """Into the approach: its axis is the line from where the hand is to the grasp
        (in H), and the stall window starts afresh."""
        self._set_stage('approach', t)
        self._stop_x = 0.0
        self._axis = _unit_or(np.array((hMg_model * self._hMg_star_inv()).translation), _Z)
        self._err_hist.clear()
        self._err_window_full = False

    def _depth(self, world_M_object: pin.SE3, world_M_hand: pin.SE3) -> float:
        """How far along the planned approach axis Z_G the hand is, in O (m): the
        believed pose is the same between approaches, so landings compare on it."""
        return float(np.asarray(world_M_object.actInv(world_M_hand).translation)
                     @ self._o_M_g0.rotation[:, 2])

    def _note_top(self, depth: float) -> None:
        """A tip stopped on the part's top at `depth` (`_depth`): keep the shallowest."""
        self._top_depth = depth if self._top_depth is None else min(self._top_depth, depth)

    def _landed_side(self, w_env_h: np.ndarray, push: float, hMg_model: pin.SE3,
                     axis: np.ndarray) -> float:
        """+1 / -1 when the approach of an enclosing grasp is stopped short of the grasp
        (more than `landed_short_m` to go) by a contact off H along X_G (more than
        `landed_offset_m`: a fingertip, not the palm on the part's top), on that side; else
        0. The contact's offset is read from the F/T: a push p back along the approach at
        x along X_G gives the torque m_y = x·p about Y_H."""
        prm = self.params
        to_go = float(np.asarray((hMg_model * self._hMg_star_inv()).translation) @ axis)
        if to_go <= prm['landed_short_m'] or push <= 0.0:
            return 0.0
        x = float(w_env_h[4]) / push
        return math.copysign(1.0, x) if abs(x) > prm['landed_offset_m'] else 0.0

    def _search_next(self, world_M_hand: pin.SE3, axis: np.ndarray, t: float,
                     hMg_model: pin.SE3, why: str, toward: float = 0.0) -> GraspOutputs:
        """Contact search (issue "robust to model errors"): when the part is not where it
        was believed, back off along the approach axis, move the believed grasp point G
        by one search step along -/+ the search axis of G, then two, and approach again.
        A hook stopped on its way in sits on the part's top: it searches along Z_G (toward
        the gap behind the part, then away); an enclosing grasp that closed on air
        missed the part sideways: along X_G, its opening axis. `toward` (+1 / -1): the
        side the part was felt on (a fingertip landed on it, `_landed_side`): G moves one
        step from where it is that way instead. No step left: a failed grasp, with the
        offsets tried."""
        prm = self.params
        col = 2 if self.contact == 'hook' else 0
        step, n = (prm['search_step_m'], int(prm['search_steps'])) if col == 2 else \
            (prm['enclose_search_step_m'], int(prm['enclose_search_steps']))
        first = self._search_first
        offsets = [sign * step * (1 + k // 2) for k, sign in zip(range(n), (first, -first) * n)]
        k = self._search_k
        if k >= len(offsets):
            tried = ', '.join(f'{1e3 * o:+.0f}' for o in self._search_tried)
            self._set_phase('failed', t, f'grasp failed: {why} at every offset along '
                                         f'{"XYZ"[col]}_G ({tried} mm)')
            return self._out(None, t, hMg_model)
        self._search_k = k + 1
        current = np.array(self._search_origin.actInv(self.o_M_g).translation)   # offset now
        shift = np.zeros(3)
        if toward:
            self._landed_side_last = toward
        shift[col] = current[col] + toward * step if toward else offsets[k]
        self._search_tried.append(shift[col])
        moved = shift - current
        self.o_M_g = self._search_origin * pin.SE3(np.eye(3), shift)
        # back off, then across (G's axes are H's near the grasp, HMG* = I), so the next
        # approach runs straight along its axis: a diagonal one cuts the part's edge
        self._back_off_across(world_M_hand, axis, prm['search_retreat_m'], moved, t)
        self._targets = dict(self.preshape)          # open again
        self._opening_since = t if any(f.state != 'closed' for f in self._fingers.values()) \
            else None                                # a finger held by the part: wait
        self._fingers = {}
        self._set_phase('reaching', t)
        self.reason = f'contact search: {why}; G {1e3 * shift[col]:+.0f} mm along ' \
                      f'{"XYZ"[col]}_G'
        return self._out(None, t, hMg_model)

    def _start_edge(self, world_M_object: pin.SE3, world_M_hand: pin.SE3, axis: np.ndarray,
                    t: float, hMg_model: pin.SE3) -> GraspOutputs:
        """Landed: slide toward the next free edge (`_edge_step`) from this pose: along
        the O axis of the edge, toward it from G, across the approach axis, in H. Stops
        at once, as a guarded move does on contact."""
        k, edge, room = self._edges_left.pop(0)
        g_o = np.array(self.o_M_g.translation)
        d_o = np.zeros(3)
        d_o[k] = math.copysign(1.0, edge - g_o[k])
        d = _across(world_M_object, world_M_hand, d_o, axis)
        d /= vec_norm(d)
        extent = self._extent(d)
        self._edge = {'M0': world_M_hand, 'M0_t': t, 'axis': np.array(axis), 'd': d,
                      'd_o': d_o, 'planned': abs(edge - g_o[k]), 'room': room,
                      'extent': extent, 'top': 0.0, 'lost': None, 'trail': deque(),
                      'name': f'{"xy"[k]} = {edge:+.3f} of O'}
        self._set_stage('edge', t)
        self.reason = f'edge search: sliding toward the free edge at {self._edge["name"]}'
        return self._out(None, t, hMg_model)

    def _edge_step(self, inputs: GraspInputs, t: float, hMg_model: pin.SE3,
                   world_M_hand: pin.SE3, w_env_h: np.ndarray) -> GraspOutputs:
        """Slide along d (toward the free edge) at `edge_speed`, pressing
        `edge_force_N` along the approach axis (admittance), the orientation and the third
        axis held at the landing pose. The part ends where the hand falls `edge_drop_m`
        below the last support (a step down to a lower neighbour is met again before
        that): the footprint's rear left the edge where the press was lost, so the edge is
        there, the footprint's extent behind the hand's centre. No edge within
        `edge_sweep_m`, or the slide held back by `edge_block_N` beyond the pad's friction
        (by a taller neighbour; at once beyond 2.5 times that, or the force on the hand
        past `reach_collision_force_N`): grasp where the hand is, as without the search."""
        prm = self.params
        e = self._edge
        axis, d = e['axis'], e['d']
        p = np.array(e['M0'].actInv(world_M_hand).translation)
        depth, s = float(p @ axis), float(p @ d)
        push = -float(w_env_h[:3] @ axis)
        # held back along the slide beyond the pad's friction: a step up in the way
        resist = -float(w_env_h[:3] @ d) - prm['edge_friction'] * max(push, 0.0)
        if push >= 0.8 * prm['edge_force_N']:         # supported: the level of the support
            e['top'], e['lost'] = depth, None
        elif push < 0.5 * prm['edge_force_N'] and e['lost'] is None:
            e['lost'] = s                              # where the support ended
        if depth - e['top'] > prm['edge_drop_m']:
            return self._edge_found(world_M_hand, inputs.world_M_object, t, hMg_model,
                                    depth, s)
        trail = e['trail']
        trail.append((t, s))
        while t - trail[0][0] > prm['blocked_time_s']:
            trail.popleft()
        # or the slide's first step held by the landing's grip: the pad's static friction
        # under the landing press (10 N, 1.2 x that) rose past the reach's collision force
        # before the 2.5 x edge_block_N (book_grasp: 16.5 N at 9.7 N against the slide,
        # read as an unexpected contact, measured)
        stuck = resist > 2.5 * prm['edge_block_N'] or (
            resist > prm['edge_block_N'] and t - e['M0_t'] > prm['blocked_time_s'] and
            s - trail[0][1] < 1e-3) or vec_norm(w_env_h[:3]) > prm['reach_collision_force_N']
        # falling at the sweep's end (the edge just before it): the fall decides
        sweep = prm['edge_sweep_m'] + (1.5 * prm['edge_drop_m'] if e['lost'] is not None
                                       else 0.0)
        if s > sweep or stuck:
            self._edges_left = []
            why = f'no edge within {1e3 * prm["edge_sweep_m"]:.0f} mm' if not stuck else \
                f'edge search blocked ({resist:.1f} N against the slide)'
            self._world_M_hand_goal = world_M_hand
            self._enter_grasping(inputs, t, why)
            return self._out(None, t, hMg_model)
        goal = e['M0'] * pin.SE3(np.eye(3), depth * axis + s * d)
        v_h = self._servo(world_M_hand.actInv(goal), prm['gain'])
        v_press = min(max(prm['edge_admittance'] * (prm['edge_force_N'] - push),
                          -2.0 * prm['edge_speed']), 2.0 * prm['edge_speed'])
        if e['lost'] is not None:      # nothing under: fall, at the sliding speed (twice
            v_press = prm['edge_speed']   # that, landing 10 mm lower on the next book hit
            #                               it with 19.6 N: a collision, measured)
        v_h[:3] += prm['edge_speed'] * d + v_press * axis
        lim = self._limits(prm['v_approach'], prm['w_max'], prm['a_max'], prm['alpha_max'])
        return self._out(v_h, t, hMg_model, lim)

    def _edge_found(self, world_M_hand: pin.SE3, world_M_object: pin.SE3, t: float,
                    hMg_model: pin.SE3, depth: float, s: float) -> GraspOutputs:
        """The edge search's end (`_edge_step`). G goes its planned distance back from the
        felt edge, or less where the footprint would reach past the edge's room (the
        neighbour beyond the part), along the edge's O axis; the hand backs off above the
        last support, moves across and approaches again."""
        prm = self.params
        e = self._edge
        axis, d, extent = e['axis'], e['d'], e['extent']
        s_edge = (e['lost'] if e['lost'] is not None else s) - extent
        s_goal = max(s_edge - e['planned'], s_edge - e['room'] + extent)
        world_M_g = e['M0'] * pin.SE3(np.eye(3), s_goal * d) * self.hMg_star
        # the shift of G along the edge's O axis (G's other coordinates stay)
        o_p = np.array(world_M_object.actInv(world_M_g).translation)
        shift = float((o_p - np.array(self.o_M_g.translation)) @ e['d_o'])
        self._move_g(shift * e['d_o'])
        back = world_M_hand * pin.SE3(
            np.eye(3), -(prm['search_retreat_m'] + depth - e['top']) * axis)
        self._retreat(back, [back * pin.SE3(np.eye(3), (s_goal - s) * d)], t)
        self.reason = (f'edge search: the edge at {e["name"]} felt {1e3 * s_edge:.0f} mm '
                       f'from the landing; G moved {1e3 * shift:+.0f} mm toward it')
        return self._out(None, t, hMg_model)

    def _met_nothing(self, inputs: GraspInputs, t: float, hMg_model: pin.SE3,
                     world_M_hand: pin.SE3, axis: np.ndarray, why: str) -> GraspOutputs:
        """Nothing where the part should be (a guarded overtravel, a feel's sweep): feel
        for the next face (never once a landing started an edge search: the top is known
        then, a miss is a believed top above the true one and the task's press finds
        it), else the 30 mm steps, else grasp where the hand is. A side push beside a
        parent face passed in front of the part: feel for the face's depth first."""
        if self.face_probe_m > 0.0 and self._probe is None:
            return self._start_probe(world_M_hand, t, hMg_model)
        if self._faces_left and self._edge is None:
            return self._start_feel(inputs.world_M_object, world_M_hand, axis, t,
                                    hMg_model)
        if self._edges_left and self._misses < int(self.params['miss_steps']):
            return self._miss_next(inputs.world_M_object, world_M_hand, axis, t, hMg_model)
        self._world_M_hand_goal = world_M_hand
        self._enter_grasping(inputs, t, why)
        return self._out(np.zeros(6), t, hMg_model)

    def _lift_off_rigid(self, world_M_hand: pin.SE3, axis: np.ndarray, t: float,
                        hMg_model: pin.SE3, push: float) -> GraspOutputs:
        """A side push's approach (plan `limits.parent_face_probe_m`) stopped by what does
        not give way (past `rigid_contact_N` within `contact_persist_s`; the part slides or
        turns at the contact force): the parent face is nearer than believed, and the tip,
        planned 3 mm off it, met the fixed body beyond the part's parent (the sliding
        door's cabinet: the task's force cap fired at once, seed 8 trials 7, 9 and 17).
        Back off, lift `rigid_lift_m` away from the face (G with it) and approach again:
        the tip meets the part's side or the door's edge, or passes in front of them and
        its guarded overtravel feels for the face (`_start_probe`)."""
        prm = self.params
        self._lifted = True
        lift = np.array([-prm['rigid_lift_m'], 0.0, 0.0])
        self._move_g_and_p(lift)
        self._back_off_across(world_M_hand, axis, prm['search_retreat_m'], lift, t)
        self._t_phase = t
        self.reason = (f'contact search: the approach met something that does not give way '
                       f'({push:.1f} N); lifting {1e3 * prm["rigid_lift_m"]:.0f} mm off the '
                       f'face')
        return self._out(None, t, hMg_model)

    PROBE_SPACING_M = 0.03        # the second probe this far on along the approach
    PROBE_LIFT_M = 0.005          # between the probes, this far back from the first's start

    def _start_probe(self, world_M_hand: pin.SE3, t: float, hMg_model: pin.SE3
                     ) -> GraspOutputs:
        """The guarded overtravel of a side push (plan `limits.parent_face_probe_m`) met
        nothing: the fingertip, planned `tip_clearance_m` off the parent face, passed in
        front of the part (5 degrees of yaw put the sliding door's strip, 0.36 m from O,
        31 mm deeper: measured). Where it is, past the part's believed side, and
        PROBE_SPACING_M on, it moves along X_H (toward the face: the grasp frame rule
        signs X_G toward it) until it feels a face (`_probe_step`). The deeper of the two
        is the parent face (one may land on the part's top)."""
        # (up and across 5 mm back from the face: the tip may rest on it already, and the
        # face tilted into the way pressed it at 16 N, measured)
        back = pin.SE3(np.eye(3), np.array([-self.PROBE_LIFT_M, 0.0, 0.0]))
        ahead = world_M_hand * pin.SE3(np.eye(3), self.PROBE_SPACING_M * self._axis)
        self._probe = {'at': [world_M_hand, ahead], 'up': [world_M_hand * back, ahead * back],
                       'k': 0, 'leg': 'down', 'felt': []}
        self._touch_since = None
        self._t_phase = t                        # the reach's clock starts afresh
        self._set_stage('probe', t)
        self.reason = 'contact search: nothing past G; feeling for the parent face'
        return self._out(None, t, hMg_model)

    def _probe_step(self, inputs: GraspInputs, t: float, hMg_model: pin.SE3,
                    world_M_hand: pin.SE3, w_env_h: np.ndarray) -> GraspOutputs:
        """The probes of `_start_probe`: down along X_H at `feel_speed` until a push back
        along it past `contact_force_N` (held `contact_persist_s`) or
        `parent_face_probe_m`, back up, across to the next point. Then G moves along X_G
        by how much deeper than believed the face is, and the hand goes back up, to the
        pre-grasp, down to the new depth and approaches again. No face felt: grasp where
        the hand is, as without the probe. A push back along the approach on the way
        across is the part's side: grasp there."""
        prm = self.params
        e = self._probe
        at = e['at'][e['k']]
        lim = self._limits(prm['v_approach'], prm['w_max'], prm['a_max'], prm['alpha_max'])
        if e['leg'] == 'across' and -float(w_env_h[:3] @ self._axis) > prm['contact_force_N']:
            # on along the approach at the depth it came: what it meets is the part's side
            self._touch_since = t if self._touch_since is None else self._touch_since
            if t - self._touch_since >= prm['contact_persist_s']:
                self._world_M_hand_goal = world_M_hand
                self._enter_grasping(inputs, t, 'contact on approach (probing)')
                return self._out(None, t, hMg_model)
        elif e['leg'] == 'across':
            self._touch_since = None
        if e['leg'] in ('up', 'across'):
            hMh_star = world_M_hand.actInv(e['up'][e['k']])
            if self._within(hMh_star, prm['pregrasp_tol_m'], prm['pregrasp_tol_deg']) or \
                    t - self._t_stage > prm['search_leg_timeout_s']:
                if e['leg'] == 'up' and e['k'] + 1 < len(e['at']):
                    e['k'], e['leg'] = e['k'] + 1, 'across'
                elif e['leg'] == 'across':
                    e['leg'] = 'down'
                else:
                    return self._probed(inputs, t, hMg_model, world_M_hand)
                self._t_stage = t
                return self._out(np.zeros(6), t, hMg_model)
            return self._out(self._servo(hMh_star, prm['gain']), t, hMg_model, lim)
        s = float(np.array(at.actInv(world_M_hand).translation) @ _X)
        if -float(w_env_h[0]) <= prm['contact_force_N']:
            self._touch_since = None
        elif self._touch_since is None:
            self._touch_since = t
        felt = self._touch_since is not None and \
            t - self._touch_since >= prm['contact_persist_s']
        if felt or s > self.face_probe_m:
            if felt:
                e['felt'].append(s)
            e['leg'] = 'up'
            self._touch_since = None
            self._t_stage = t
            return self._out(None, t, hMg_model)
        goal = at * pin.SE3(np.eye(3), (s + 0.01) * _X)
        v_h = self._servo(world_M_hand.actInv(goal), prm['gain'])
        v_h[:3] += prm['feel_speed'] * _X - float(v_h[0]) * _X
        return self._out(v_h, t, hMg_model, lim)

    def _probed(self, inputs: GraspInputs, t: float, hMg_model: pin.SE3,
                world_M_hand: pin.SE3) -> GraspOutputs:
        """The probes' end (`_probe_step`)."""
        e = self._probe
        if not e['felt']:
            self._world_M_hand_goal = world_M_hand
            self._enter_grasping(inputs, t, 'no parent face felt past G')
            return self._out(np.zeros(6), t, hMg_model)
        shift = max(e['felt']) - self.tip_clearance_m
        pre = inputs.world_M_object * self.o_M_p * self._hMg_star_inv()
        self._move_g_and_p(shift * _X)
        self._retreat(pre, [pre * pin.SE3(np.eye(3), shift * _X)], t)
        self._t_phase = t
        self.reason = (f'contact search: the parent face felt {1e3 * shift:+.0f} mm along '
                       f'X_G from where it was believed (probes: '
                       f'{", ".join(f"{1e3 * v:.0f}" for v in e["felt"])} mm)')
        return self._out(None, t, hMg_model)

    def _start_feel(self, world_M_object: pin.SE3, world_M_hand: pin.SE3,
                    axis: np.ndarray, t: float, hMg_model: pin.SE3) -> GraspOutputs:
        """The guarded overtravel met nothing: the finger went down beyond a free face of
        the part (beside the row's end, or in front of the spines; the part and its taller
        neighbours would have stopped it). At that depth, below the believed top, it moves
        across toward the part, away from the next face in `faces` (x first: a move into
        the shelf first put the palm on the red spine beside the finger, measured), until
        it feels that face from beside (`_feel_step`)."""
        k, face = self._faces_left.pop(0)
        d_o = np.zeros(3)
        d_o[k] = math.copysign(1.0, float(self._o_M_g0.translation[k]) - face)   # inward
        d = _across(world_M_object, world_M_hand, d_o, axis)
        d /= vec_norm(d)
        # the next face from where the first feel started (12 cm along the row, in front
        # of the spines, the move into the shelf passed the row's end: measured)
        M0 = world_M_hand if self._feel is None else self._feel['M0']
        self._feel = {'M0': M0, 'd': d, 'axis': np.array(axis), 'k': k, 'face': face,
                      'inward': d_o[k]}
        self._touch_since = None
        self._t_phase = t
        self._set_stage('feel', t)
        self.reason = (f'contact search: nothing past G; feeling for the face at '
                       f'{"xy"[k]} = {face:+.3f} of O from beside')
        return self._out(None, t, hMg_model)

    def _feel_step(self, inputs: GraspInputs, t: float, hMg_model: pin.SE3,
                   world_M_hand: pin.SE3, w_env_h: np.ndarray) -> GraspOutputs:
        """Across at `feel_speed`, the depth held. A lateral force past `feel_force_N`
        (held `contact_persist_s`) is the face, the footprint's extent beyond H along the
        move; G goes its planned distance from it (the model's face and G) along that O
        axis, the hand backs off above the believed top, moves across and lands again.
        Nothing within `feel_sweep_m`: the next face from where the first feel began,
        then the 30 mm steps (`_miss_next`)."""
        prm = self.params
        e = self._feel
        axis, d = e['axis'], e['d']
        p = np.array(e['M0'].actInv(world_M_hand).translation)
        s = float(p @ d)
        f_lat = w_env_h[:3] - float(w_env_h[:3] @ axis) * axis
        if vec_norm(f_lat) <= prm['feel_force_N']:
            self._touch_since = None
        elif self._touch_since is None:
            self._touch_since = t
        if self._touch_since is not None and t - self._touch_since >= prm['contact_persist_s']:
            k, face = e['k'], e['face']
            h_o = np.array(inputs.world_M_object.actInv(world_M_hand).translation)
            felt = h_o[k] + e['inward'] * self._extent(d)
            target = felt + (float(self._o_M_g0.translation[k]) - face)
            shift_o = np.zeros(3)
            shift_o[k] = target - float(self.o_M_g.translation[k])
            self._move_g(shift_o)
            # off the face along the feel, up above the believed top, across to above
            # the new G (a diagonal approach would cut the part's edge), then land
            r = prm['search_retreat_m']
            off = world_M_hand * pin.SE3(np.eye(3), -r * d)
            up = off * pin.SE3(np.eye(3), -(r + self.overtravel) * axis)
            at_g = inputs.world_M_object * self.o_M_g * self._hMg_star_inv()
            self._retreat(off, [up, at_g * pin.SE3(np.eye(3), -r * axis)], t)
            self.reason = (f'contact search: felt the face at {"xy"[k]} = {felt:+.3f} of O '
                           f'from beside; G {1e3 * shift_o[k]:+.0f} mm along {"xy"[k]} of O')
            return self._out(None, t, hMg_model)
        if s > prm['feel_sweep_m']:
            return self._met_nothing(inputs, t, hMg_model, world_M_hand, axis,
                                     f'no face felt within '
                                     f'{1e3 * prm["feel_sweep_m"]:.0f} mm beside')
        goal = e['M0'] * pin.SE3(np.eye(3), (s + 0.01) * d)
        v_h = self._servo(world_M_hand.actInv(goal), prm['gain'])
        v_h[:3] += prm['feel_speed'] * d - float(v_h[:3] @ d) * d
        lim = self._limits(prm['v_approach'], prm['w_max'], prm['a_max'], prm['alpha_max'])
        return self._out(v_h, t, hMg_model, lim)

    def _miss_next(self, world_M_object: pin.SE3, world_M_hand: pin.SE3, axis: np.ndarray,
                   t: float, hMg_model: pin.SE3) -> GraspOutputs:
        """The guarded overtravel of a plan with a free edge met nothing: the finger went
        down beyond the part's free face (the part and its taller neighbours would have
        stopped it; the bookshelf: a believed pose 40-60 mm off along the row, measured).
        G moves `miss_step_m` away from that face along its O axis, the hand backs off
        above the believed top, moves across and approaches again; landed, the edge search
        finds the face. After `miss_steps` misses, grasp where the hand is, as without
        it. The reach's clock starts afresh, as for a contact search."""
        prm = self.params
        k, edge, _ = self._edges_left[0]
        d_o = np.zeros(3)
        d_o[k] = -math.copysign(1.0, edge - float(self.o_M_g.translation[k]))
        shift_o = prm['miss_step_m'] * d_o
        self._move_g(shift_o)
        self._misses += 1
        d = _across(world_M_object, world_M_hand, shift_o, axis)
        self._back_off_across(world_M_hand, axis, prm['search_retreat_m'] + self.overtravel,
                              d, t)
        self._t_phase = t
        self.reason = (f'contact search: nothing {1e3 * self.overtravel:.0f} mm past G '
                       f'(beyond the free edge at {"xy"[k]} = {edge:+.3f} of O?); G '
                       f'{1e3 * prm["miss_step_m"] * d_o[k]:+.0f} mm along {"xy"[k]} of O')
        return self._out(None, t, hMg_model)

    def _extent(self, d: np.ndarray) -> float:
        """How far the finger's footprint reaches from H along d (in H; a finger turned
        about the approach axis, fallback_variants' 30 deg, covers more of the face)."""
        return float(self.footprint_half @ np.abs(d[:2]))

    def _move_g(self, shift_o: np.ndarray) -> None:
        """Move the believed G by shift_o (m, in O), its orientation kept."""
        self.o_M_g = pin.SE3(self.o_M_g.rotation, self.o_M_g.translation + shift_o)

    def _move_g_and_p(self, shift: np.ndarray) -> None:
        """Move G and the pre-grasp P together by `shift` (m), each along its own axes
        (P stands straight behind G: the approach is kept)."""
        M = pin.SE3(np.eye(3), shift)
        self.o_M_g = self.o_M_g * M
        self.o_M_p = self.o_M_p * M

    def _retreat(self, goal: pin.SE3, via: list[pin.SE3], t: float,
                 opens: list[dict[str, float] | None] | None = None) -> None:
        """Into `retreat`: the hand to `goal`, then through `via` (backed off, then
        across), then a fresh approach (`_reach`). `opens` (a regrasp's): per via, the
        finger targets the hand takes, holding still, before it moves there."""
        self._world_M_hand_goal = goal
        self._search_via = list(zip(via, opens if opens is not None else [None] * len(via)))
        self._regrasp_legs = opens is not None
        self._touch_since = None
        self._set_stage('retreat', t)

    def _back_off_across(self, world_M_hand: pin.SE3, axis: np.ndarray, back_m: float,
                         across: np.ndarray, t: float) -> None:
        """`_retreat` back `back_m` along the approach axis, then across by `across` (m, in
        H), so the next approach runs straight along its axis."""
        back = world_M_hand * pin.SE3(np.eye(3), -back_m * axis)
        self._retreat(back, [back * pin.SE3(np.eye(3), across)], t)

    def _lateral_blocked(self, world_M_hand: pin.SE3, f_lateral: np.ndarray, t: float
                         ) -> bool:
        """True when a lateral contact force (across the approach axis, past the deadband)
        has held the hand for `blocked_time_s` with less than 1 mm of motion."""
        prm = self.params
        if vec_norm(f_lateral) <= 0.0:
            self._progress.clear()
            return False
        p = np.array(world_M_hand.translation)
        self._progress.append((t, p))
        while self._progress and t - self._progress[0][0] > prm['blocked_time_s']:
            self._progress.popleft()
            self._blocked_window_full = True
        if not getattr(self, '_blocked_window_full', False) or len(self._progress) < 2:
            return False
        return vec_norm(p - self._progress[0][1]) < 1e-3

    def _arrived(self, hMh_star: pin.SE3, tol_m: float, tol_deg: float, blocked: bool,
                 axis: np.ndarray | None = None, t: float | None = None) -> bool:
        """Within tolerance; or, with the lateral goal blocked by contact, within it along
        the approach axis and in rotation; or stalled (no progress for `stall_window_s`)
        within `stall_tol_factor` x the tolerance (an arm that cannot close the last
        millimetres, e.g. near a singular configuration)."""
        h = pose_vector(hMh_star)
        if self._within_h(h, tol_m, tol_deg):
            return True
        along = h[2] if axis is None else float(h[:3] @ axis)
        if blocked and abs(along) <= tol_m and math.degrees(vec_norm(h[3:])) <= tol_deg:
            return True
        if t is None:
            return False
        k = self.params['stall_tol_factor']
        return self._no_progress(vec_norm(h[:3]) + vec_norm(h[3:]) * 0.1, t) and \
            self._within_h(h, k * tol_m, k * tol_deg)

    def _no_progress(self, err: float, t: float) -> bool:
        """True when `err` (m) fell by less than 0.5 mm over the last `stall_window_s`."""
        hist = self._err_hist
        hist.append((t, err))
        while hist and t - hist[0][0] > self.params['stall_window_s']:
            hist.popleft()
            self._err_window_full = True
        return getattr(self, '_err_window_full', False) and hist[0][1] - err < 5e-4

    def _enter_grasping(self, inputs: GraspInputs, t: float, why: str) -> None:
        self._set_phase('grasping', t, why)
        self._set_stage('closing', t)
        self._start_closing(inputs.hand_joints or {})
