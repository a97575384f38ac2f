"""Arm kinematics with pinocchio, loaded from the emulator's MJCF model (DESIGN.md, Emulator).

The same file `physint_ros/models/panda_barrett.xml` is loaded by MuJoCo for physics and here
by `pin.buildModelFromMJCF` for kinematics, so the two cannot disagree. Joints that are not
arm joints (the hand's) are locked at a reference configuration with
`pin.buildReducedModel`, so every frame of the file (`ee`, `ft_sensor`, `palm`, the pads
`f1_pad`...) has a forward kinematics in the arm's joint space.

Frames: pinocchio's universe is the arm base `base` (Panda `link0`); `ee` is the flange.
Twists are [v; w] (m/s, rad/s). Two reference frames for a twist of frame F, both about F's
origin (docs/conventions.md, Twists):
  'local' — expressed in F's axes (pinocchio LOCAL; the `ee` frame_id of the twist topics),
  'base'  — expressed in the base axes (pinocchio LOCAL_WORLD_ALIGNED; frame_id `base`).

No MuJoCo here (DESIGN.md, Architecture: core never imports the simulator).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
import pinocchio as pin

MODEL_FILE = Path(__file__).resolve().parent.parent / 'models' / 'panda_barrett.xml'
ARM_JOINTS = tuple(f'panda_joint{i}' for i in range(1, 8))
# Franka Emika Panda datasheet: maximum joint velocities (rad/s); pinocchio's MJCF parser
# does not read them (the model file carries them as the velocity actuators' ctrlrange).
PANDA_VELOCITY_LIMITS = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
# A comfortable posture (Panda "ready" pose, elbow up, flange pointing down).
PANDA_READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
REFERENCES = ('local', 'base')
_PIN_REFERENCE = {'local': pin.LOCAL, 'base': pin.LOCAL_WORLD_ALIGNED}
try:        # numpy's LAPACK SVD gufunc, the one np.linalg.svd calls (full matrices)
    from numpy.linalg import _umath_linalg
    _SVD_FULL = _umath_linalg.svd_f
except (ImportError, AttributeError):       # pragma: no cover - other numpy layouts
    _SVD_FULL = None


def _svd_full(J: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """np.linalg.svd(J) of a float64 matrix, the same gufunc called directly: the
    wrapper's checks and error-state context cost about as much as a 6x7 SVD. When the
    SVD did not converge (the gufunc returns NaN) the wrapper is called, which raises."""
    if _SVD_FULL is not None and J.dtype == np.float64 and J.ndim == 2:
        u, s, vh = _SVD_FULL(J, signature='d->ddd')
        if s.size == 0 or s[0] == s[0]:
            return u, s, vh
    U, s, Vt = np.linalg.svd(J)
    return U, s, Vt


class ArmKinematics:
    """Forward kinematics and Jacobians of any frame of the model, in the arm joint space.

    `model_path`: the MJCF file (default: the package's panda_barrett.xml).
    `arm_joints`: joint names kept as the configuration (order of q); every other joint is
    locked at `locked_q` (by name, rad; missing ones at 0 = fingers straight).
    `velocity_limits`: rad/s per arm joint (default: the Panda datasheet values).
    """

    def __init__(self, model_path: str | Path | None = None,
                 arm_joints: Sequence[str] = ARM_JOINTS,
                 locked_q: Mapping[str, float] | None = None,
                 velocity_limits: Sequence[float] | None = None):
        path = Path(model_path) if model_path is not None else MODEL_FILE
        if not path.is_file():
            raise FileNotFoundError(f'ArmKinematics: no model file {path}')
        full = pin.buildModelFromMJCF(str(path))
        names = list(full.names)
        unknown = [j for j in arm_joints if j not in names]
        if unknown:
            raise ValueError(f'ArmKinematics: joints {unknown} not in {path.name} '
                             f'(joints: {names[1:]})')
        locked_q = dict(locked_q or {})
        bad = sorted(set(locked_q) - set(names))
        if bad:
            raise ValueError(f'ArmKinematics: locked_q names {bad} are not joints of {path.name}')
        q_ref = pin.neutral(full)
        lock_ids = []
        for jid in range(1, full.njoints):
            name = names[jid]
            if name in arm_joints:
                continue
            lock_ids.append(jid)
            if name in locked_q:
                if full.joints[jid].nq != 1:
                    raise ValueError(f'ArmKinematics: joint {name!r} is not one-DOF')
                q_ref[full.joints[jid].idx_q] = float(locked_q[name])
        self.model = pin.buildReducedModel(full, lock_ids, q_ref) if lock_ids else full
        self.data = self.model.createData()
        self._frame_ids: dict[str, int] = {}
        self.model_path = path
        self.joint_names = tuple(self.model.names[1:])
        if list(self.joint_names) != list(arm_joints):
            # The reduced model keeps the file's order; report it rather than reorder silently.
            raise ValueError(f'ArmKinematics: arm_joints {list(arm_joints)} must follow the '
                             f'order of the model file, got {list(self.joint_names)}')
        self.nq = self.model.nq
        self.lower = np.array(self.model.lowerPositionLimit, dtype=float)
        self.upper = np.array(self.model.upperPositionLimit, dtype=float)
        if velocity_limits is None:
            if self.nq != len(PANDA_VELOCITY_LIMITS):
                raise ValueError('ArmKinematics: velocity_limits required for a non-Panda arm')
            velocity_limits = PANDA_VELOCITY_LIMITS
        self.velocity_limits = _vector(velocity_limits, self.nq, 'velocity_limits')
        if np.any(self.velocity_limits <= 0):
            raise ValueError(f'ArmKinematics: velocity limits must be > 0, got '
                             f'{self.velocity_limits.tolist()}')

    # --- frames -----------------------------------------------------------------------
    def has_frame(self, name: str) -> bool:
        return self.model.existFrame(name)

    def frame_id(self, name: str) -> int:
        fid = self._frame_ids.get(name)
        if fid is not None:
            return fid
        if not self.model.existFrame(name):
            frames = sorted({f.name for f in self.model.frames})
            raise ValueError(f'ArmKinematics: no frame {name!r} (frames: {", ".join(frames)})')
        fid = self._frame_ids[name] = self.model.getFrameId(name)
        return fid

    def check_q(self, q: Sequence[float]) -> np.ndarray:
        return _vector(q, self.nq, 'q')

    def fk(self, q: Sequence[float], frame: str = 'ee') -> pin.SE3:
        """base_M_frame at joint angles q (rad)."""
        q = self.check_q(q)
        fid = self.frame_id(frame)
        pin.framesForwardKinematics(self.model, self.data, q)
        return pin.SE3(self.data.oMf[fid])

    def flange_pose(self, q: Sequence[float]) -> pin.SE3:
        """base_M_ee: the flange (Panda link8) pose."""
        return self.fk(q, 'ee')

    def jacobian(self, q: Sequence[float], frame: str = 'ee',
                 reference: str = 'local') -> np.ndarray:
        """6 x nq Jacobian mapping dq (rad/s) to the frame's twist [v; w] about its origin,
        expressed in the frame ('local') or in the base axes ('base')."""
        return self.jacobian_and_pose(q, frame, reference)[0]

    def jacobian_and_pose(self, q: Sequence[float], frame: str = 'ee',
                          reference: str = 'local', *, validate: bool = True
                          ) -> tuple[np.ndarray, pin.SE3]:
        """(`jacobian(q, frame, reference)`, `fk(q, frame)`) from one kinematics pass: the
        pose is the one the Jacobian pass leaves in the frame placements (the same bits as
        `fk`'s, checked in test_kinematics.py), for a caller needing both per step.
        `validate=False`: q is the caller's own finite float vector of nq (not checked)."""
        if validate:
            q = self.check_q(q)
        if reference not in REFERENCES:
            raise ValueError(f'jacobian: reference must be one of {REFERENCES}, got {reference!r}')
        fid = self.frame_id(frame)
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacement(self.model, self.data, fid)    # (the one frame J needs)
        # getFrameJacobian returns a new array: no copy needed
        return (pin.getFrameJacobian(self.model, self.data, fid, _PIN_REFERENCE[reference]),
                self.data.oMf[fid].copy())

    def reach_bound(self) -> tuple[np.ndarray, float] | None:
        """(shoulder, r): no configuration puts the flange origin further than r (m) from
        the shoulder point (base frame), or None when the arm's layout gives no such
        bound. For the Panda the shoulder is joint 2's origin and r the sum of three
        distances that no joint changes: joint 2 to joint 4 (joints 2 and 3 turn about
        axes through joint 2's origin), joint 4 to joint 6 (the same for 4 and 5) and
        joint 6 to the flange (joint 6 turns about its origin, joint 7 about the flange's
        axis): 0.858 m. Each is checked on random configurations when first asked."""
        if '_reach_bound' in self.__dict__:
            return self._reach_bound
        self._reach_bound = None
        if self.nq != 7:
            return None
        data = self.model.createData()
        fid = self.frame_id('ee')

        def points(q: np.ndarray) -> list[np.ndarray]:
            pin.framesForwardKinematics(self.model, data, q)
            return [data.oMi[j].translation.copy() for j in (2, 4, 6)] + \
                [data.oMf[fid].translation.copy()]

        def segments(p: list[np.ndarray]) -> np.ndarray:
            return np.array([np.linalg.norm(b - a) for a, b in zip(p, p[1:])])

        p0 = points(np.zeros(self.nq))
        lengths = segments(p0)
        rng = np.random.default_rng(0)
        for _ in range(20):
            q = rng.uniform(self.lower, self.upper)
            p = points(q)
            if not np.allclose(segments(p), lengths, atol=1e-9) or \
                    not np.allclose(p[0], p0[0], atol=1e-9):
                return None
        self._reach_bound = (p0[0], float(lengths.sum()))
        return self._reach_bound

    def within_limits(self, q: Sequence[float], tol: float = 1e-9) -> bool:
        q = self.check_q(q)
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))


@dataclass
class IKResult:
    """One differential-IK step: joint velocities dq (rad/s) held for dt, the next joint
    vector q_next = q + dq dt (rad), the twist actually produced J dq (same reference as the
    request), and the joints whose velocity ended on a bound (limit or velocity cap)."""

    dq: np.ndarray
    q_next: np.ndarray
    twist_achieved: np.ndarray
    saturated: np.ndarray


class _StepResult(IKResult):
    """The IKResult of `DifferentialIK.step`: `q_next` and `saturated` are worked out when
    first read (from the step's own dq, q, dt and bounds, so the same values), since the
    emulator's 500 Hz loop reads neither."""

    def __init__(self, dq: np.ndarray, twist_achieved: np.ndarray, q: np.ndarray, dt: float,
                 lo: np.ndarray, hi: np.ndarray, tol: float):
        self.dq, self.twist_achieved = dq, twist_achieved
        self._lazy = (dq, q, dt, lo, hi, tol)

    def __getattr__(self, name: str):
        if name not in ('q_next', 'saturated') or '_lazy' not in self.__dict__:
            raise AttributeError(name)
        dq, q, dt, lo, hi, tol = self._lazy
        lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        if name == 'q_next':
            value = q + dq * dt
        else:
            value = (dq <= lo + tol) & (lo < 0) | (dq >= hi - tol) & (hi > 0) | \
                ((lo == 0) & (hi == 0))
        self.__dict__[name] = value
        return value


class DifferentialIK:
    """Damped-least-squares differential IK with joint position and velocity limits and a
    null-space posture term.

    dq = J#(v) + (I - J# J) k_p (q_posture - q), with J# the damped pseudo-inverse
    V diag(s / (s^2 + lambda^2)) U^T; lambda grows near singularities
    (lambda^2 = lambda_0^2 + lambda_max^2 (1 - (s_min / eps)^2) when s_min < eps).
    Joint bounds for one step: |dq_i| <= velocity limit and q_i + dq_i dt inside
    [lower + margin, upper - margin] (a joint already inside the margin may only move back).
    A violated bound saturates that joint and the task is re-solved with the others
    (saturation in the null space, Flacco et al. 2012); if nothing is left, the result is
    clipped into the bounds. A result whose flange twist points against the command (the
    remaining joints cannot produce it) is replaced by holding still, and the posture term
    goes in the null space of the free joints' task afterwards, scaled so that it never
    saturates a joint: saturation never moves the flange the wrong way.

    `frame`: the controlled frame (default the flange `ee`).
    `posture`: comfortable joint vector (rad; default the Panda ready pose).
    `posture_gain`: 1/s, `posture_speed_max`: rad/s cap of the posture term.
    `margin`: rad kept from the position limits. `velocity_scale`: fraction of the joint
    velocity limits used.
    """

    def __init__(self, kinematics: ArmKinematics, frame: str = 'ee',
                 damping: float = 1e-3, damping_max: float = 0.05,
                 singular_threshold: float = 0.05,
                 posture: Sequence[float] | None = None, posture_gain: float = 1.0,
                 posture_speed_max: float = 0.5, margin: float = 0.02,
                 velocity_scale: float = 1.0):
        self.kin = kinematics
        kinematics.frame_id(frame)
        self.frame = frame
        for name, value in (('damping', damping), ('damping_max', damping_max),
                            ('singular_threshold', singular_threshold),
                            ('posture_gain', posture_gain),
                            ('posture_speed_max', posture_speed_max), ('margin', margin)):
            if not np.isfinite(value) or value < 0:
                raise ValueError(f'DifferentialIK: {name} must be finite and >= 0, got {value!r}')
        if not 0 < velocity_scale <= 1:
            raise ValueError(f'DifferentialIK: velocity_scale must be in (0, 1], '
                             f'got {velocity_scale!r}')
        self.damping = float(damping)
        self.damping_max = float(damping_max)
        self.singular_threshold = float(singular_threshold)
        default = PANDA_READY if kinematics.nq == len(PANDA_READY) else \
            (kinematics.lower + kinematics.upper) / 2
        self.posture = _vector(default if posture is None else posture, kinematics.nq,
                               'posture')
        self.posture_gain = float(posture_gain)
        self.posture_speed_max = float(posture_speed_max)
        self.margin = float(margin)
        self.velocity_max = kinematics.velocity_limits * float(velocity_scale)

    def bounds(self, q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Per-joint dq bounds (rad/s) for one step of dt seconds; lo <= 0 <= hi."""
        lower_m, upper_m, neg_vmax = self._bound_terms()
        lo = (lower_m - q) / dt
        hi = (upper_m - q) / dt
        lo = np.minimum(np.maximum(lo, neg_vmax), 0.0)
        hi = np.maximum(np.minimum(hi, self.velocity_max), 0.0)
        return lo, hi

    def _bound_terms(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lower + margin, upper - margin, -velocity_max), kept while the limits, the
        margin and the velocity caps are the same objects and value."""
        key = (self.kin.lower, self.kin.upper, self.margin, self.velocity_max)
        cached = self.__dict__.get('_bound_cache')
        if cached is None or cached[0][0] is not key[0] or cached[0][1] is not key[1] \
                or cached[0][2] != key[2] or cached[0][3] is not key[3]:
            cached = self._bound_cache = (key, (self.kin.lower + self.margin,
                                                self.kin.upper - self.margin,
                                                -self.velocity_max))
        return cached[1]

    def pinv(self, J: np.ndarray) -> np.ndarray:
        """Damped pseudo-inverse of J with singularity-adaptive damping."""
        return self._damped_pinv(*np.linalg.svd(J, full_matrices=False))

    def _damped_pinv(self, U: np.ndarray, s: np.ndarray, Vt: np.ndarray) -> np.ndarray:
        lam2 = self.damping ** 2
        s_min = s[-1] if s.size else 0.0
        if s_min < self.singular_threshold and self.singular_threshold > 0:
            lam2 += self.damping_max ** 2 * (1.0 - (s_min / self.singular_threshold) ** 2)
        return (Vt.T * (s / (s ** 2 + lam2))) @ U.T

    def step(self, q: Sequence[float], twist: Sequence[float], dt: float,
             reference: str = 'local') -> IKResult:
        """Joint velocities that produce `twist` ([v; w], m/s and rad/s, of `self.frame`
        about its origin, in 'local' or 'base' axes) for one step of `dt` seconds."""
        q = self.kin.check_q(q)
        v = _vector(twist, 6, 'twist')
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f'DifferentialIK.step: dt must be > 0, got {dt!r}')
        return self.step_with_jacobian(q, v, dt, self.kin.jacobian(q, self.frame, reference))

    def step_with_jacobian(self, q: np.ndarray, v: np.ndarray, dt: float,
                           J: np.ndarray) -> IKResult:
        """`step` with the Jacobian of `self.frame` at q already computed (in the reference
        of the twist v), for a caller that needs the kinematics at q anyway; q, v and dt
        are taken as valid (float arrays of nq and 6, dt > 0)."""
        if J.shape[0] <= J.shape[1]:
            result = self._step_unsaturated(q, v, dt, J)
            if result is not None:
                return result
        return self._step_general(q, v, dt, J)

    def _step_unsaturated(self, q: np.ndarray, v: np.ndarray, dt: float,
                          J: np.ndarray) -> IKResult | None:
        """The usual step, when the task solution with every joint free is inside the
        bounds (None otherwise: `_step_general` does the saturation). The same operations
        as `_step_general` in the same order, the element-wise ones on Python floats per
        joint (one pass instead of some thirty small numpy calls; IEEE arithmetic and
        min / max give the same bits on finite values), the products and the SVD in
        numpy as there (test_kinematics.py compares the two on random steps)."""
        lower_m, upper_m, neg_vmax = self._bound_terms()
        vmax = self.velocity_max
        gain, s_max = self.posture_gain, self.posture_speed_max
        tol = 1e-9
        lo, hi, dq_posture = [], [], []
        for lm, um, nv, vm, qi, pi in zip(lower_m.tolist(), upper_m.tolist(),
                                          neg_vmax.tolist(), vmax.tolist(), q.tolist(),
                                          self.posture.tolist()):
            lo.append(min(max((lm - qi) / dt, nv), 0.0))
            hi.append(max(min((um - qi) / dt, vm), 0.0))
            dq_posture.append(gain * (pi - qi))
        peak = max(abs(x) for x in dq_posture) if dq_posture else 0.0
        if peak > s_max > 0:
            c = s_max / peak
            dq_posture = [x * c for x in dq_posture]
        m = J.shape[0]
        n = len(lo)
        U, sv, Vt = _svd_full(J)
        dq = (self._damped_pinv(U, sv, Vt[:m]) @ (v - J @ np.zeros(n))).tolist()
        for d, l, h in zip(dq, lo, hi):
            if max(l - d, d - h) > tol:
                return None                 # a bound is hit: saturation needed
        dq = [min(max(d, l), h) for d, l, h in zip(dq, lo, hi)]
        if any(dq_posture):
            svl = sv.tolist()
            threshold = 1e-6 * max(1.0, svl[0] if svl else 1.0)
            rank = sum(1 for x in svl if x > threshold)
            basis = Vt[rank:]                       # rows span the null space
            step = (basis.T @ (basis @ np.array(dq_posture))).tolist()
            scale = 1.0
            ratios = [max(0.0, ((h - d) if st > 0 else (l - d)) / st)
                      for st, d, l, h in zip(step, dq, lo, hi) if abs(st) > 1e-12]
            if ratios:
                scale = min(scale, min(ratios))
            dq = [d + scale * st for d, st in zip(dq, step)]
        return _StepResult(*_never_backward(J, np.array(dq), v, tol), q, dt, lo, hi, tol)

    def _step_general(self, q: np.ndarray, v: np.ndarray, dt: float,
                      J: np.ndarray) -> IKResult:
        """`step_with_jacobian` in numpy, with saturation in the null space."""
        lo, hi = self.bounds(q, dt)
        dq_posture = self.posture_gain * (self.posture - q)
        peak = float(np.abs(dq_posture).max()) if dq_posture.size else 0.0
        if peak > self.posture_speed_max > 0:
            dq_posture *= self.posture_speed_max / peak
        n = self.kin.nq
        m = J.shape[0]
        free = np.ones(n, dtype=bool)
        dq_fixed = np.zeros(n)
        dq = np.zeros(n)
        tol = 1e-9
        # One full SVD of J serves both the task's pseudo-inverse and the posture's null
        # space while every joint is free (the usual step): LAPACK's full and thin SVDs of
        # a wide J give the same U, s and leading rows of V^T, bit for bit
        # (test_kinematics.py), so this is the thin-SVD pinv, with one SVD fewer.
        svd_all = None
        # 1. the task, with saturation in the null space: a joint that would leave its
        #    bounds is fixed at the bound and the task re-solved with the others
        for _ in range(n):
            if free.all():                      # (only the first pass: dq_fixed = 0)
                if m <= n:
                    svd_all = np.linalg.svd(J)
                    pinv = self._damped_pinv(svd_all[0], svd_all[1], svd_all[2][:m])
                else:
                    pinv = self.pinv(J)
                dq = pinv @ (v - J @ dq_fixed)
            else:
                dq = dq_fixed.copy()
                dq[free] = self.pinv(J[:, free]) @ (v - J @ dq_fixed)
            excess = np.maximum(lo - dq, dq - hi)
            excess[~free] = 0.0
            if (excess <= tol).all():
                break
            j = int(np.argmax(excess))
            dq_fixed[j] = np.clip(dq[j], lo[j], hi[j])
            free[j] = False
            if not free.any():
                dq = dq_fixed.copy()
                break
        dq = np.minimum(np.maximum(dq, lo), hi)          # = np.clip, without its dispatch
        # 2. the posture term only in the exact null space of the free joints' task, scaled
        #    so that it saturates nothing (a secondary task must not disturb the first)
        if free.any() and dq_posture.any():
            all_free = free.all()
            if all_free and svd_all is not None:
                _, sv, Vt = svd_all
            else:
                _, sv, Vt = np.linalg.svd(J if all_free else J[:, free])
            rank = int(np.sum(sv > 1e-6 * max(1.0, float(sv[0]) if sv.size else 1.0)))
            basis = Vt[rank:]                       # rows span the null space
            null = basis.T @ (basis @ (dq_posture if all_free else dq_posture[free]))
            if all_free:
                step = null
            else:
                step = np.zeros(n)
                step[free] = null
            # the largest scale in [0, 1] that keeps every moving joint inside its bounds
            moving = np.abs(step) > 1e-12
            scale = 1.0
            if moving.any():
                room = np.where(step > 0, hi - dq, lo - dq)[moving]
                scale = min(scale, float(np.maximum(0.0, room / step[moving]).min()))
            dq = dq + scale * step
        # 3. never a motion against the command (_never_backward)
        return _StepResult(*_never_backward(J, dq, v, tol), q, dt, lo, hi, tol)


def _never_backward(J: np.ndarray, dq: np.ndarray, v: np.ndarray,
                    tol: float) -> tuple[np.ndarray, np.ndarray]:
    """(dq, J dq), or zero motion when J dq points against the command `v` (or moves the
    flange on a zero command): when saturated joints leave the others unable to produce
    the twist, a least-squares answer can point backward; the arm then holds still."""
    achieved = J @ dq
    if float(achieved @ v) < -tol * max(1.0, float(v @ v)) or \
            (not v.any() and (np.abs(achieved) > tol).any()):
        dq = np.zeros(dq.shape[0])
        achieved = J @ dq
    return dq, achieved


def _vector(values: Sequence[float], n: int, what: str) -> np.ndarray:
    if type(values) is np.ndarray and values.dtype == np.float64 and values.shape == (n,):
        # the per-step case (a float vector already): only the finiteness check
        if not np.isfinite(values).all():
            raise ValueError(f'{what}: non-finite value in {values.tolist()}')
        return values
    out = np.asarray(values, dtype=float).reshape(-1) if np.ndim(values) else None
    if out is None or out.shape != (n,):
        raise ValueError(f'{what}: expected {n} values, got {values!r}')
    if not np.all(np.isfinite(out)):
        raise ValueError(f'{what}: non-finite value in {out.tolist()}')
    return out
