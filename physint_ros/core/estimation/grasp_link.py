"""Online estimation of the grasp link HMG (001 §4.3.3, §6.2.1; 002 §V-B).

The grasp link is never assumed: before contact it is the model's (believed object pose);
when the grasp is made it is locked to the hand (`hMg_base`: the model's rotation, the
translation of HMG*: the part is where the grasp holds it), and from then
on a rotation correction `delta` (rotation vector in hand axes, rad) is fused every step
from three cues, each a measurement of the *current* misalignment:

- tactile (002 §V-B): per fingertip pad, contact in all four XY quadrants = aligned;
  upper vs lower half only = rotation about the pad's Y; left vs right half only =
  rotation about the pad's X. The magnitude comes from a plane fit of the pad
  penetration (pressure / pad stiffness) when the contact spans the axis, else a nominal
  tilt; pad axes are mapped to hand axes by the pad's pose in the hand frame.
- F/T torque about the hand axes (at the hand frame origin) that the grasp constrains
  (Sc = 1): the object turning in the grasp twists the hand, so torque / grasp rotational
  stiffness is a misalignment.
- trajectory tangent (001 §6.2.1): the hand's motion history during interaction gives
  the true task direction; the rotation taking the predicted task direction onto the
  tangent aligns the task frame with the trajectory. It is applied about the axes the
  grasp leaves free (Sc = 0: the hinge of a door pulled by a power grasp on its handle);
  about constrained axes the hand is held on G and the F/T / tactile cues measure the
  misalignment directly (a sliding palm would otherwise show the hand's own motion), and
  only while the part moves with the hand (`grasp_closed`, else a pad in contact).

On the DOFs the grasp leaves free (Sc = 0) the object does not follow the hand: a hand
rotation about a free axis since the lock is applied, inverted, to hMg_base (G stays where
it was in the world about that axis). hMg = exp3(delta) · hMg_base' (rotation about the
hand frame origin; G's origin kept), published with a quality figure in [0, 1]: the
confidence that the estimate is right to a few degrees.
"""
from __future__ import annotations

from bisect import bisect_left
from dataclasses import dataclass, field
from functools import lru_cache
import math
from typing import Callable, Mapping

import numpy as np
import pinocchio as pin

from physint_msgs_py.records import Frame, GraspLinkEstimate, PhysicalInteractionTask, \
    SENSOR_SETS
from physint_ros.core.se3 import rotation_between

PAD_ROWS, PAD_COLS = 8, 5
_QUADRANTS = ('upper_left', 'upper_right', 'lower_left', 'lower_right')
CONTACT_STATES = ('none', 'force', 'partial', 'aligned', 'tilted_x', 'tilted_y', 'tilted_xy')


@dataclass
class GraspLinkInputs:
    world_M_ee: pin.SE3
    wrench_hand: np.ndarray | None          # compensated (6,), sensor frame; None = stale
    tactile: dict[str, np.ndarray] | None   # finger -> (8, 5) kPa; None = not used/stale
    hand_joints: dict[str, float] | None = None
    # Optional additions (docs/control_api.md):
    hMg_model: pin.SE3 | None = None        # model prior from the believed object pose
    grasp_phase: str = ''                   # the grasp controller's phase; the estimator
    #                                         locks the grasp when it becomes interacting
    grasp_closed: bool | None = None        # fingers closed on the part (contact / stall);
    #                                         None: judged from the tactile pads


@dataclass
class GraspLinkState:
    hMg: pin.SE3
    quality: float                          # 0..1
    sources: list[str]                      # which cues contributed this step
    contact: str                            # none | force | partial | aligned | tilted_x ...
    delta: np.ndarray = field(default_factory=lambda: np.zeros(3))  # rad, hand axes
    engaged: bool = False                   # grasp locked (interaction)
    cues: dict[str, np.ndarray] = field(default_factory=dict)   # per-cue rotation (rad)

    def to_record(self, stamp: float) -> GraspLinkEstimate:
        return GraspLinkEstimate(HMG=Frame.from_se3(self.hMg), quality=float(self.quality),
                                 sources=list(self.sources), contact=self.contact,
                                 stamp=float(stamp))


@dataclass
class PadReading:
    """The quadrant rule on one 8x5 pad (docs/conventions.md, Tactile pads)."""

    contact: str                            # none | partial | aligned | tilted_x | ...
    quadrants: dict[str, bool]              # upper_left, upper_right, lower_left, ...
    tilt: np.ndarray                        # (rot about pad X, rot about pad Y), rad
    n_taxels: int


def taxel_xy(pitch: float) -> tuple[np.ndarray, np.ndarray]:
    """Pad-frame x, y (m) of every taxel: x = (3.5 − i)·pitch, y = (2 − j)·pitch."""
    rows = np.arange(PAD_ROWS, dtype=float)
    cols = np.arange(PAD_COLS, dtype=float)
    x = np.repeat(((3.5 - rows) * pitch)[:, None], PAD_COLS, axis=1)
    y = np.repeat(((2.0 - cols) * pitch)[None, :], PAD_ROWS, axis=0)
    return x, y


try:        # numpy's LAPACK least-squares gufunc, the one np.linalg.lstsq calls
    from numpy.linalg import _umath_linalg
    _LSTSQ = _umath_linalg.lstsq
except (ImportError, AttributeError):       # pragma: no cover - other numpy layouts
    _LSTSQ = None
_EPS = float(np.finfo(float).eps)


def _lstsq(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.linalg.lstsq(A, b, rcond=None)[0] of a float64 (m, n) A and (m,) b, the same
    gufunc with the same rcond called directly (the wrapper costs more than the fit of a
    few taxels); the wrapper when the fit did not converge (NaN), which raises."""
    if _LSTSQ is not None and A.dtype == np.float64 and b.dtype == np.float64:
        m, n = A.shape
        x = _LSTSQ(A, b[:, None], _EPS * max(n, m), signature='ddd->ddid')[0][:, 0]
        if x.size == 0 or x[0] == x[0]:
            return x.copy()
    return np.linalg.lstsq(A, b, rcond=None)[0]


@lru_cache(maxsize=8)
def _taxel_xy_cached(pitch: float) -> tuple[np.ndarray, np.ndarray]:
    """taxel_xy(pitch), made once per pitch (read_pad only indexes the arrays)."""
    return taxel_xy(pitch)


def _spans(values: np.ndarray, pitch: float) -> bool:
    """At least two distinct taxel coordinates (in pitches, to 1e-3): what
    `np.unique(np.round(values / pitch, 3)).size >= 2` tells, without the sort."""
    r = np.round(values / pitch, 3)
    return r.size >= 2 and bool((r != r[0]).any())


def read_pad(pressure_kpa: np.ndarray, threshold_kpa: float = 5.0, pitch: float = 0.0045,
             stiffness_kpa_per_mm: float = 40.0, nominal_tilt: float = np.radians(2.0),
             max_tilt: float = np.radians(10.0)) -> PadReading:
    """The quadrant rule of 002 §V-B on one pad, with a tilt estimate.

    Upper half = rows 0-3 (pad x > 0), left half = columns 0-1 (pad y > 0). Contact only
    on the upper (lower) half means the surface is nearer the tip (base) end: the grasp
    frame is rotated by +theta (-theta) about the pad Y. Contact only on the left (right)
    half: rotated by -phi (+phi) about the pad X. The magnitude is the slope of a plane fit
    of the penetration depth over the touching taxels when they span that axis, else
    `nominal_tilt`; clipped to `max_tilt`. Aligned (all four quadrants) gives zero.
    """
    p = np.asarray(pressure_kpa, dtype=float)
    if p.shape != (PAD_ROWS, PAD_COLS):
        raise ValueError(f'tactile pad must have shape ({PAD_ROWS}, {PAD_COLS}), got {p.shape}')
    above = p > threshold_kpa
    if not above.any():             # no taxel over the threshold (the usual case): no contact
        return PadReading('none', dict.fromkeys(_QUADRANTS, False), np.zeros(2), 0)
    touch = np.isfinite(p) & above
    quadrants = {'upper_left': bool(touch[:4, :2].any()), 'upper_right': bool(touch[:4, 3:].any()),
                 'lower_left': bool(touch[4:, :2].any()), 'lower_right': bool(touch[4:, 3:].any())}
    n = int(touch.sum())
    tilt = np.zeros(2)
    if n == 0:
        return PadReading('none', quadrants, tilt, 0)
    if all(quadrants.values()):
        return PadReading('aligned', quadrants, tilt, n)
    # Halves compared by touched quadrants (a half with no quadrant but the centre column /
    # rows still counts as touched); three quadrants = a tilt toward the two-quadrant sides.
    q = quadrants
    n_upper = q['upper_left'] + q['upper_right'] or int(touch[:4].any())
    n_lower = q['lower_left'] + q['lower_right'] or int(touch[4:].any())
    n_left = q['upper_left'] + q['lower_left'] or int(touch[:, :2].any())
    n_right = q['upper_right'] + q['lower_right'] or int(touch[:, 3:].any())
    upper, left = n_upper > n_lower, n_left > n_right
    tilt_y = n_upper != n_lower     # rotation about pad Y
    tilt_x = n_left != n_right      # rotation about pad X
    if not (tilt_x or tilt_y):
        return PadReading('partial', quadrants, tilt, n)
    x, y = _taxel_xy_cached(pitch)
    depth = p[touch] / stiffness_kpa_per_mm * 1e-3          # m of penetration
    xs, ys = x[touch], y[touch]
    span_x = _spans(xs, pitch)
    span_y = _spans(ys, pitch)
    slope = np.zeros(2)
    cols = [np.ones_like(xs)]
    if span_x:
        cols.append(xs)
    if span_y:
        cols.append(ys)
    if len(cols) > 1:
        sol = _lstsq(np.column_stack(cols), depth)
        k = 1
        if span_x:
            slope[0] = sol[k]
            k += 1
        if span_y:
            slope[1] = sol[k]
    if tilt_y:
        sign = 1.0 if upper else -1.0
        mag = abs(np.arctan(slope[0])) if span_x else nominal_tilt
        tilt[1] = sign * min(mag, max_tilt)
    if tilt_x:
        sign = -1.0 if left else 1.0
        mag = abs(np.arctan(slope[1])) if span_y else nominal_tilt
        tilt[0] = sign * min(mag, max_tilt)
    label = 'tilted_xy' if (tilt_x and tilt_y) else ('tilted_x' if tilt_x else 'tilted_y')
    return PadReading(label, quadrants, tilt, n)


class GraspLinkEstimator:
    """HMG estimate from F/T, tactile and the trajectory of the hand (module docstring).

    plan: the PhysicalInteractionTask (hand frame EMH, HMG*, task frame, v*, f*).
    sensor_set: 'ft' or 'ft_tactile' (which sensor inputs are used; for ablations).
    ee_M_sensor: pose of the F/T sensor in the flange frame.
    Params (all optional): see `DEFAULTS`. `pad_frames(hand_joints) -> {finger: hand_M_pad}`
    gives the pad poses in the hand frame (default: every pad is the hand frame, as for
    002's book grasp where H is on the pad).
    """

    DEFAULTS = {
        'tactile_threshold_kpa': 5.0,
        'pad_pitch_m': 0.0045,
        'pad_stiffness_kpa_per_mm': 40.0,
        'tactile_nominal_tilt_deg': 2.0,
        'tactile_max_tilt_deg': 10.0,
        'tactile_weight': 1.0,
        'ft_rot_stiffness_Nm_per_rad': 3.0,   # rotational stiffness of the grasp contact
        'ft_torque_deadband_Nm': 0.05,
        'ft_max_tilt_deg': 10.0,
        'ft_weight': 0.5,
        'contact_force_N': 2.0,               # |F| above this = in contact (F/T)
        'use_trajectory': True,
        'traj_window_m': 0.006,               # chord length of the tangent (m)
        'traj_max_angle_deg': 60.0,
        'traj_gain': 1.0,
        'traj_weight': 1.0,
        'filter_tau_s': 0.03,                 # low-pass of the fused correction
    }

    def __init__(self, plan: PhysicalInteractionTask, sensor_set: str = 'ft_tactile',
                 ee_M_sensor: pin.SE3 = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.03])),
                 pad_frames: Callable[[Mapping[str, float] | None], Mapping[str, pin.SE3]]
                 | None = None,
                 **params):
        if sensor_set not in SENSOR_SETS:
            raise ValueError(f'GraspLinkEstimator: sensor_set must be one of {SENSOR_SETS}, '
                             f'got {sensor_set!r}')
        unknown = set(params) - set(self.DEFAULTS)
        if unknown:
            raise ValueError(f'GraspLinkEstimator: unknown parameters {sorted(unknown)}; '
                             f'expected some of {sorted(self.DEFAULTS)}')
        self.params = {**self.DEFAULTS, **params}
        self.plan = plan
        self.sensor_set = sensor_set
        self.ee_M_sensor = ee_M_sensor
        self.pad_frames = pad_frames
        self.ee_M_hand = plan.hand_frame.to_se3()
        self.hMg_star = plan.HMG_star.to_se3()
        self.Sc = np.asarray(plan.Sc, dtype=float)
        self.gMt = plan.grasp_frame.to_se3().actInv(plan.task_frame.to_se3())
        v_ref = np.asarray(plan.v_ref, dtype=float)
        Sf = np.asarray(plan.Sf, dtype=float)
        v_lin = (1.0 - Sf[:3]) * v_ref[:3]
        self._dir_t = v_lin / np.linalg.norm(v_lin) if np.linalg.norm(v_lin) > 1e-9 else None
        self.reset()

    # -- state -------------------------------------------------------------------------
    def reset(self, hMg: pin.SE3 | None = None) -> None:
        """hMg given: the grasp is made now with this link (locks it to the hand).
        None: back to the free (pre-contact) state."""
        self._engaged = hMg is not None
        self._hMg_base = pin.SE3(hMg) if hMg is not None else pin.SE3(self.hMg_star)
        self._hMg_eff = pin.SE3(self._hMg_base)     # base with the free-DOF motion applied
        self._world_R_hand_lock: np.ndarray | None = None
        self._delta = np.zeros(3)
        self._t: float | None = None
        # the path of H: world positions and their cumulative lengths from `_path_start`
        # on (the entries before it are dropped; lists + a start index keep the window
        # searchable without rebuilding an array every step)
        self._path_pts: list[np.ndarray] = []
        self._path_lens: list[float] = []
        self._path_start = 0
        self._path_len = 0.0
        self._tangent_w: np.ndarray | None = None
        self._last_phase = ''

    @property
    def engaged(self) -> bool:
        return self._engaged

    def lock_from_model(self, hMg_model: pin.SE3) -> pin.SE3:
        """The grasp link at the moment the grasp is made: the model's rotation, and the
        translation of HMG*: the part is where the grasp holds it (the contact stopped the
        hand along the approach; closed fingers centre the part; a palm stopped beside its
        believed place by a face it met is not to be pulled on toward it)."""
        return pin.SE3(np.array(hMg_model.rotation), np.array(self.hMg_star.translation))

    # -- cues --------------------------------------------------------------------------
    def _h_dual_s(self) -> np.ndarray:
        """(EMH⁻¹·EMS).dualAction: the wrench map from the sensor to H, computed once per
        pair of frames (they are fixed for a plan)."""
        key = (self.ee_M_hand, self.ee_M_sensor)
        cached = getattr(self, '_h_dual_s_cache', None)
        if cached is None or cached[0][0] is not key[0] or cached[0][1] is not key[1]:
            cached = self._h_dual_s_cache = (key, self.ee_M_hand.actInv(
                self.ee_M_sensor).dualAction)
        return cached[1]

    def _tactile_cue(self, tactile: Mapping[str, np.ndarray],
                     hand_joints: Mapping[str, float] | None):
        prm = self.params
        frames = None           # the pad poses, asked for once a pad is in contact
        nominal = math.radians(prm['tactile_nominal_tilt_deg'])   # (= np.radians)
        max_tilt = math.radians(prm['tactile_max_tilt_deg'])
        num = den = None
        labels = []
        threshold = prm['tactile_threshold_kpa']
        for finger, pad in tactile.items():
            p = np.asarray(pad, dtype=float)
            if p.shape == (PAD_ROWS, PAD_COLS) and not (p > threshold).any():
                continue                    # read_pad's 'none' (no taxel over the threshold)
            reading = read_pad(p, threshold, prm['pad_pitch_m'],
                               prm['pad_stiffness_kpa_per_mm'], nominal, max_tilt)
            if reading.contact == 'none':
                continue
            if frames is None:
                frames = self.pad_frames(hand_joints) if self.pad_frames is not None else {}
                num, den = np.zeros(3), np.zeros(3)
            labels.append(reading.contact)
            hR_pad = np.array(frames[finger].rotation) if finger in frames else np.eye(3)
            delta_h = hR_pad @ np.array([reading.tilt[0], reading.tilt[1], 0.0])
            mask = 1.0 - hR_pad[:, 2] ** 2           # hand axes the pad's X/Y inform
            w = float(reading.n_taxels)
            num += w * mask * delta_h
            den += w * mask
        if not labels:
            return None, 'none'
        delta = np.divide(num, den, out=np.zeros(3), where=den > 1e-9)
        mask = den / max(float(den.max()), 1e-9)
        if all(lbl == 'aligned' for lbl in labels):
            contact = 'aligned'
        else:
            tilted = [lbl for lbl in labels if lbl.startswith('tilted')]
            contact = tilted[0] if tilted else 'partial'
        return (delta, mask), contact

    def _ft_cue(self, wrench_s: np.ndarray):
        prm = self.params
        w_h = self._h_dual_s() @ np.asarray(wrench_s, dtype=float)   # env on hand, at H
        force = math.sqrt(w_h[:3].dot(w_h[:3]))        # = np.linalg.norm, the same bits
        if force < prm['contact_force_N']:
            return None, force
        m = w_h[3:]
        db = prm['ft_torque_deadband_Nm']
        m = np.sign(m) * np.maximum(np.abs(m) - db, 0.0)
        lim = math.radians(prm['ft_max_tilt_deg'])                   # (= np.radians)
        delta = np.minimum(np.maximum(m / prm['ft_rot_stiffness_Nm_per_rad'], -lim), lim)
        # only where the grasp carries the object: a torque about a free axis (Sc = 0) is
        # the contact's lever arm, not a misalignment of the grasp link
        mask = self.Sc[3:].copy()
        return (delta * mask, mask), force

    def _trajectory_cue(self, world_M_hand: pin.SE3):
        prm = self.params
        if self._dir_t is None or not prm['use_trajectory']:
            return None
        p = np.array(world_M_hand.translation)
        pts, lens = self._path_pts, self._path_lens
        if len(pts) > self._path_start:
            step = math.sqrt((d := p - pts[-1]).dot(d))      # = np.linalg.norm(p - last)
            if step > 1e-6:
                self._path_len += step
                pts.append(p)
                lens.append(self._path_len)
        else:
            pts.append(p)
            lens.append(0.0)
        L = prm['traj_window_m']
        start = self._path_start
        while len(pts) - start > 2 and self._path_len - lens[start + 1] >= 2.0 * L:
            start += 1
        if start > 256 and 2 * start > len(pts):        # drop the consumed entries
            del pts[:start], lens[:start]
            start = 0
        self._path_start = start
        if self._path_len - lens[start] >= 2.0 * L * 0.999:
            # two chords over the last 2L of path: tangent extrapolated to now
            i_mid = bisect_left(lens, self._path_len - L, start) - start
            i_mid = min(max(i_mid, 1), len(pts) - start - 2)
            c1 = pts[start + i_mid] - pts[start]
            c2 = pts[-1] - pts[start + i_mid]
            if np.linalg.norm(c1) > 1e-6 and np.linalg.norm(c2) > 1e-6:
                c1 /= np.linalg.norm(c1)
                c2 /= np.linalg.norm(c2)
                tangent = c2 + 0.5 * (c2 - c1)
                self._tangent_w = tangent / np.linalg.norm(tangent)
        if self._tangent_w is None:
            return None
        d_pred_h = np.array(self._hMg_eff.rotation) @ np.array(self.gMt.rotation) @ self._dir_t
        t_h = np.array(world_M_hand.rotation).T @ self._tangent_w
        if float(d_pred_h @ t_h) <= 0.0:
            return None
        delta = prm['traj_gain'] * rotation_between(d_pred_h, t_h)
        if np.linalg.norm(delta) > math.radians(prm['traj_max_angle_deg']):
            return None
        # Only about the axes the grasp leaves free: on the constrained ones the hand is
        # held on G (so its motion shows the hand, not the mechanism, when it slides) and
        # the F/T and tactile cues measure the misalignment directly.
        mask = (1.0 - d_pred_h ** 2) * (1.0 - self.Sc[3:])
        return delta * (mask > 1e-9), mask

    # -- step --------------------------------------------------------------------------
    def step(self, inputs: GraspLinkInputs, t: float) -> GraspLinkState:
        """One estimation step at time t (s)."""
        prm = self.params
        if inputs.grasp_phase == 'interacting' and self._last_phase != 'interacting' \
                and not self._engaged:
            prior = inputs.hMg_model if inputs.hMg_model is not None else self.hMg_star
            self.reset(self.lock_from_model(prior))
        self._last_phase = inputs.grasp_phase
        world_M_hand = inputs.world_M_ee * self.ee_M_hand

        use_tactile = self.sensor_set == 'ft_tactile' and inputs.tactile is not None
        tactile_cue, contact = (self._tactile_cue(inputs.tactile, inputs.hand_joints)
                                if use_tactile else (None, 'none'))
        ft_cue, force = (self._ft_cue(inputs.wrench_hand) if inputs.wrench_hand is not None
                         else (None, 0.0))
        if contact == 'none' and force >= prm['contact_force_N']:
            contact = 'force'

        if not self._engaged:
            self._t = float(t)
            if inputs.hMg_model is not None:
                return GraspLinkState(pin.SE3(inputs.hMg_model), 0.2, ['model'], contact)
            return GraspLinkState(pin.SE3(self.hMg_star), 0.0, [], contact)

        # Free DOFs (Sc = 0): the grasp does not carry the object along them, so a hand
        # rotation about a free axis since the lock leaves G where it was in the world.
        world_R_hand = np.array(world_M_hand.rotation)
        if self._world_R_hand_lock is None:
            self._world_R_hand_lock = world_R_hand.copy()
        phi = pin.log3(self._world_R_hand_lock.T @ world_R_hand)
        phi_free = (1.0 - self.Sc[3:]) * phi
        self._hMg_eff = pin.SE3(pin.exp3(-phi_free) @ np.array(self._hMg_base.rotation),
                                np.array(self._hMg_base.translation))
        # The trajectory shows the mechanism only when the part moves with the hand: fingers
        # closed on it (or, without that input, a pad touching it). A palm pushing on a
        # part can slide over it, and its own sliding would feed back into the estimate.
        carried = inputs.grasp_closed if inputs.grasp_closed is not None \
            else (tactile_cue is not None)
        traj_cue = self._trajectory_cue(world_M_hand) if carried else None
        cues = []
        sources = []
        quality = 0.2
        if tactile_cue is not None:
            cues.append((tactile_cue, prm['tactile_weight']))
            sources.append('tactile')
            quality += 0.4 if contact == 'aligned' else 0.25
        if ft_cue is not None:
            cues.append((ft_cue, prm['ft_weight']))
            sources.append('ft_torque')
            quality += 0.25
        if traj_cue is not None:
            cues.append((traj_cue, prm['traj_weight']))
            sources.append('trajectory')
            quality += 0.2
        num, den = np.zeros(3), np.zeros(3)
        for (delta, mask), weight in cues:
            num += weight * mask * delta
            den += weight * mask
        measured = np.divide(num, den, out=np.zeros(3), where=den > 1e-9)
        dt = 0.0 if self._t is None else max(0.0, float(t) - self._t)
        self._t = float(t)
        alpha = 1.0 if prm['filter_tau_s'] <= 0 else dt / (dt + prm['filter_tau_s'])
        self._delta = self._delta + alpha * (measured - self._delta)
        hMg = pin.SE3(pin.exp3(self._delta) @ np.array(self._hMg_eff.rotation),
                      np.array(self._hMg_eff.translation))
        if not cues:
            quality = 0.2 if inputs.wrench_hand is not None else 0.0
        per_cue = {name: np.array(cue[0][0]) for name, cue in zip(sources, cues)}
        return GraspLinkState(hMg, float(min(quality, 1.0)), sources, contact,
                              self._delta.copy(), True, per_cue)
