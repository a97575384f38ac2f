"""The hardware emulator's stepping logic, usable without ROS (DESIGN.md, Emulator).

`Emulator.step(commands) -> Sensors` advances the physics by one control period, so
controllers can run against it in-process, in lockstep:

    emu = Emulator.from_objects(['office_door'])
    cmd = Commands(twists={'task': TwistCommand([0, 0, 0.02, 0, 0, 0], 'base', emu.t)})
    sensors = emu.step(cmd)

Per control period (dm_control composer style, one immutable MjModel, one MjData):
  1. merge the commands into the latched state (a twist stays until replaced; finger
     targets stay until changed),
  2. sum the twists of the live channels (a channel silent for longer than its watchdog
     timeout contributes zero), unless the safety stop is latched,
  3. differential IK (core.kinematics.DifferentialIK) from the reference joints q_des
     (with no live channel the arm holds its reference: no null-space drift),
  4. before_step hooks, `n_substeps` physics steps with the servo references interpolated,
     after_step hooks,
  5. read the sensors: joints, flange pose, raw F/T with seeded noise, tactile pressure,
     object joints; trip the safety stop when the external wrench exceeds the cap.

Units: SI (m, rad, s, N, N m); tactile in kPa. Frames: docs/conventions.md.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
from pathlib import Path
import time
from typing import Callable, Mapping, Sequence

import mujoco
import numpy as np
import pinocchio as pin

from physint_ros.core.kinematics import ArmKinematics, DifferentialIK
from physint_ros.core.object_model import ObjectModel
from physint_ros.sim.scene import build_scene, FINGERS, HAND_JOINTS, Scene

CHANNELS = ('grasp', 'task')
TWIST_FRAMES = ('ee', 'base')
GRAVITY = 9.81


class CommandError(ValueError):
    """A command that is dropped: wrong length, NaN/inf, unknown frame, channel or joint."""


class ConfigError(ValueError):
    """An emulator configuration that is refused at start."""


@dataclass(frozen=True)
class TwistCommand:
    """A flange twist [v; w] (m/s, rad/s) about the flange origin, in `frame` axes ('ee' or
    'base'), received at simulation time `t` (s): the watchdog counts from `t`."""

    twist: np.ndarray
    frame: str
    t: float

    def __post_init__(self):
        twist = self.twist
        if not (type(twist) is np.ndarray and twist.dtype == np.float64
                and twist.shape == (6,)):      # (a controller's output is one already)
            twist = np.asarray(twist, dtype=float).reshape(-1) \
                if np.ndim(twist) else np.zeros(0)
        if twist.shape != (6,):
            raise CommandError(f'twist: expected 6 values [v; w], got {np.size(self.twist)}')
        if not np.isfinite(twist).all():
            raise CommandError(f'twist: non-finite value in {twist.tolist()}')
        if self.frame not in TWIST_FRAMES:
            raise CommandError(f"twist frame must be 'ee' or 'base', got {self.frame!r}")
        if not math.isfinite(self.t):
            raise CommandError(f'twist time must be finite, got {self.t!r}')
        if twist is not self.twist:
            object.__setattr__(self, 'twist', twist)


@dataclass
class Commands:
    """What arrives in one control period: the latest twist per channel (`grasp`, `task`),
    finger position targets (rad) by hand joint name (any subset of HAND_JOINTS), and
    optionally a posture reference: arm joint angles (rad, ARM_JOINTS order) that the
    differential IK's null-space term pulls toward instead of its default posture (as the
    Franka's Cartesian interface takes an elbow reference), stamped (s) and fresh for
    `posture_timeout_s`. It resolves the redundancy only: the flange follows the twists."""

    twists: dict[str, TwistCommand] = field(default_factory=dict)
    hand: dict[str, float] = field(default_factory=dict)
    posture: Sequence[float] | None = None
    posture_t: float | None = None


@dataclass(frozen=True)
class Sensors:
    """Everything the emulator measures after a step.

    arm_q (rad), arm_dq (rad/s), arm_effort (N m: servo torques) in ARM_JOINTS order;
    hand_q, hand_dq, hand_effort in HAND_JOINTS order; world_M_ee the flange pose;
    ee_twist the flange twist [v; w] in `ee` axes; wrench the raw F/T [f; m] (N, N m: the
    wrench the hand exerts on the sensor, at the sensor origin, in sensor axes, with noise);
    wrench_clean the same without noise; wrench_external the measured wrench minus the
    hand's weight (what the safety cap watches); tactile[finger] an (8, 5) pressure image
    (kPa); object_joints / object_velocities ground truth by `<object>/<part>` (rad or m);
    arm_q_command / arm_dq_command the joint servo reference the IK produced.
    """

    t: float
    arm_q: np.ndarray
    arm_dq: np.ndarray
    arm_effort: np.ndarray
    hand_q: np.ndarray
    hand_dq: np.ndarray
    hand_effort: np.ndarray
    world_M_ee: pin.SE3
    ee_twist: np.ndarray
    wrench: np.ndarray
    wrench_clean: np.ndarray
    wrench_external: np.ndarray
    tactile: dict[str, np.ndarray]
    object_joints: dict[str, float]
    object_velocities: dict[str, float]
    active_channels: tuple[str, ...]
    stopped: bool
    stop_reason: str
    arm_q_command: np.ndarray | None = None      # servo reference at the end of the step
    arm_dq_command: np.ndarray | None = None     # its velocity over the step (rad/s)

    @classmethod
    def _make(cls, **fields) -> 'Sensors':
        """The emulator's per-step constructor: every field given, set in one go (the
        frozen dataclass __init__ sets 21 fields one object.__setattr__ at a time and
        checks nothing more)."""
        s = object.__new__(cls)
        s.__dict__.update(fields)
        return s

    def hand_dict(self) -> dict[str, float]:
        return dict(zip(HAND_JOINTS, self.hand_q.tolist()))


@dataclass
class EmulatorConfig:
    """Start-up configuration (checked once, at construction).

    control_period: s per step() (a whole multiple of the physics timestep);
    watchdog: per-channel timeout (s); safety_force_cap (N) / safety_torque_cap (N m) on
    the external wrench; arm_contact_cap (N) on the contact force between an arm link
    (link1-link7, before the wrist sensor, which cannot feel them) and the world;
    limit_stop_s (s): a commanded twist the arm cannot follow for this long because a joint
    sits at its position limit latches a stop that names the joint (as a real arm's
    joint-limit reflex does; 0 disables it);
    ft_force_noise (N) / ft_torque_noise (N m): standard deviations
    of the white noise on the raw F/T; ft_bias: constant offset [f; m];
    tactile_noise (kPa std); seed of the numpy Generator; IK settings; max_following_error
    (rad) bounds how far the servo reference may lead the measured joints; finger_speed
    (rad/s) and finger_accel (rad/s^2) shape how a finger servo reference moves toward its
    target (a Barrett closes in about a second; instant steps would shake the F/T sensor).
    """

    control_period: float = 0.002
    watchdog: dict[str, float] = field(default_factory=lambda: {c: 0.05 for c in CHANNELS})
    safety_force_cap: float = 80.0
    safety_torque_cap: float = 12.0
    arm_contact_cap: float = 25.0
    limit_stop_s: float = 0.3
    posture_timeout_s: float = 0.2
    posture_ref_gain: float = 4.0
    ft_force_noise: float = 0.05
    ft_torque_noise: float = 0.002
    ft_bias: Sequence[float] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    tactile_noise: float = 0.0
    seed: int = 0
    ik_damping: float = 1e-3
    ik_damping_max: float = 0.05
    posture: Sequence[float] | None = None
    posture_gain: float = 0.5
    joint_margin: float = 0.02
    max_following_error: float = 0.05
    finger_speed: float = 1.5
    finger_accel: float = 15.0

    def check(self, timestep: float) -> int:
        """Validate; return the number of physics steps per control period."""
        if not (math.isfinite(self.control_period) and self.control_period > 0):
            raise ConfigError(f'control_period must be > 0 s, got {self.control_period!r}')
        ratio = self.control_period / timestep
        n = int(round(ratio))
        if n < 1 or abs(ratio - n) > 1e-6 * max(1.0, ratio):
            raise ConfigError(f'the control period ({self.control_period} s) must be a whole '
                              f'multiple of the physics timestep ({timestep} s), got '
                              f'{ratio:.6g} steps')
        unknown = sorted(set(self.watchdog) - set(CHANNELS))
        if unknown:
            raise ConfigError(f'watchdog: unknown channels {unknown} (known: {CHANNELS})')
        for name in ('safety_force_cap', 'safety_torque_cap', 'arm_contact_cap', 'limit_stop_s',
                     'ft_force_noise',
                     'ft_torque_noise', 'tactile_noise', 'max_following_error',
                     'finger_speed', 'finger_accel'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f'{name} must be finite and >= 0, got {value!r}')
        for channel, timeout in self.watchdog.items():
            if not (math.isfinite(timeout) and timeout > 0):
                raise ConfigError(f'watchdog.{channel} must be > 0 s, got {timeout!r}')
        if len(self.ft_bias) != 6 or not np.all(np.isfinite(self.ft_bias)):
            raise ConfigError(f'ft_bias: expected 6 finite values, got {list(self.ft_bias)}')
        return n


Hook = Callable[[mujoco.MjModel, mujoco.MjData], None]


class Emulator:
    """The stepping class. `scene` from physint_ros.sim.scene.build_scene (or use
    `Emulator.from_objects`); `config` checked at start; `rng` the noise source (default:
    numpy Generator seeded with config.seed)."""

    def __init__(self, scene: Scene, config: EmulatorConfig | None = None,
                 rng: np.random.Generator | None = None,
                 kinematics: ArmKinematics | None = None):
        self.scene = scene
        self.config = config or EmulatorConfig()
        self.n_substeps = self.config.check(scene.timestep)
        self.model = scene.model
        self.data = scene.new_data()
        self.rng = rng if rng is not None else np.random.default_rng(self.config.seed)
        self.kinematics = kinematics or ArmKinematics()
        self.ik = DifferentialIK(self.kinematics, 'ee', damping=self.config.ik_damping,
                                 damping_max=self.config.ik_damping_max,
                                 posture=self.config.posture,
                                 posture_gain=self.config.posture_gain,
                                 margin=self.config.joint_margin)
        self.watchdog = {c: float(self.config.watchdog.get(c, 0.05)) for c in CHANNELS}
        self.before_step: list[Hook] = []
        self.after_step: list[Hook] = []
        self._twists: dict[str, TwistCommand] = {}
        self._hand_targets = {n: float(scene.hand0.get(n, 0.0)) for n in HAND_JOINTS}
        self._hand_ref = np.array([self._hand_targets[n] for n in HAND_JOINTS])
        self._hand_vel = np.zeros(len(HAND_JOINTS))
        self._q_des = np.array(scene.q_arm0, dtype=float)
        self._dq_des = np.zeros(7)
        self._stopped = False
        self._stop_reason = ''
        self._active: tuple[str, ...] = ()
        self._bias = np.asarray(self.config.ft_bias, dtype=float)
        self._palm = scene.body_id('palm')
        # arm links the wrist F/T cannot feel (link0 stands on the pedestal)
        self._arm_bodies = {scene.body_id(f'link{i}'): f'link{i}' for i in range(1, 8)}
        self._contact_force = np.zeros(6)
        self._arm_contact_step = ('', '', 0.0)   # largest summed arm contact this period
        self.peak_arm_contact = 0.0              # N, largest since the start (any substep)
        self.peak_arm_contact_where = ''
        self._limited_since: float | None = None
        self._limited = ''
        self._posture_ref: tuple[np.ndarray, float] | None = None
        self._posture_default = (self.ik.posture.copy(), self.ik.posture_gain)
        self._dt = scene.timestep
        self._hand_qpos = np.array([scene.hand_qpos[n] for n in HAND_JOINTS])
        self._hand_dof = np.array([scene.hand_dof[n] for n in HAND_JOINTS])
        self._hand_act0 = np.array([scene.hand_act[n][0] for n in HAND_JOINTS])
        self._index_caches()
        self._sensors = self._read()

    def _index_caches(self) -> None:
        """Addresses and constants the per-step code uses, looked up once (the model and the
        configuration do not change after construction)."""
        sc, cfg = self.scene, self.config
        self._control_period = self.n_substeps * sc.timestep
        self._site_ids: dict[str, int] = {}          # site name -> id, as looked up
        # the arm's addresses as slices when they are runs (views, not fancy-index copies)
        self._arm_qpos = _as_slice(sc.arm_qpos)
        self._arm_dof = _as_slice(sc.arm_dof)
        self._arm_pos_ctrl = _as_slice(sc.arm_pos_act)
        self._arm_vel_ctrl = _as_slice(sc.arm_vel_act)
        self._ee_twist_order = np.array([3, 4, 5, 0, 1, 2])     # MuJoCo [w; v] -> [v; w]
        # every hand actuator and the HAND_JOINTS entry whose reference drives it
        self._hand_act_all = np.array([a for n in HAND_JOINTS for a in sc.hand_act[n]])
        self._hand_act_src = np.array([i for i, n in enumerate(HAND_JOINTS)
                                       for _ in sc.hand_act[n]])
        self._hand_target_vec = np.array([self._hand_targets[n] for n in HAND_JOINTS])
        self._fingers_moving = True
        self._ft_contiguous = sc.ft_torque_adr == sc.ft_force_adr + 3
        self._ft_noise_scale = np.array(3 * [cfg.ft_force_noise] + 3 * [cfg.ft_torque_noise])
        # (fingers, rows, cols) addresses of every taxel's depth in sensordata
        self._taxel_adr = np.stack([sc.pads[f].sensor_adr + sc.pads[f].index for f in FINGERS])
        self._k_pad = sc.hand.pad.stiffness_kpa_per_mm * 1e3     # kPa per m
        self._object_names = [j.name for j in sc.object_joints]
        self._object_qpos = np.array([j.qpos_adr for j in sc.object_joints], dtype=int)
        self._object_dof = np.array([j.dof_adr for j in sc.object_joints], dtype=int)
        self._is_arm_body = np.zeros(self.model.nbody, dtype=bool)
        self._is_arm_body[list(self._arm_bodies)] = True
        self._geom_body = np.array(self.model.geom_bodyid)

    @classmethod
    def from_objects(cls, objects: Sequence[str | Path | ObjectModel] = (),
                     world_M_base: pin.SE3 | None = None,
                     q_arm0: Sequence[float] | None = None,
                     hand0: Mapping[str, float] | None = None, timestep: float = 0.001,
                     config: EmulatorConfig | None = None,
                     rng: np.random.Generator | None = None) -> 'Emulator':
        """Build the scene from object names (config/objects/), paths or models and a robot
        base pose (default the 0.5 m pedestal), then the emulator."""
        scene = build_scene(objects, world_M_base=world_M_base, q_arm0=q_arm0, hand0=hand0,
                            timestep=timestep)
        return cls(scene, config, rng)

    # --- state ------------------------------------------------------------------------
    @property
    def t(self) -> float:
        """Simulation time (s)."""
        return float(self.data.time)

    @property
    def control_period(self) -> float:
        return self._control_period

    @property
    def stopped(self) -> bool:
        return self._stopped

    @property
    def stop_reason(self) -> str:
        return self._stop_reason

    @property
    def sensors(self) -> Sensors:
        """The sensors read at the end of the last step (or at start)."""
        return self._sensors

    @property
    def hand_targets(self) -> dict[str, float]:
        return dict(self._hand_targets)

    def clear_stop(self) -> None:
        """Release a latched safety stop (the arm holds where it is)."""
        self._stopped = False
        self._stop_reason = ''
        self._limited_since = None
        self._q_des = self.data.qpos[self.scene.arm_qpos].copy()

    def object_joint_positions(self) -> dict[str, float]:
        """Ground truth: every moving object joint by `<object>/<part>` (rad or m)."""
        return {j.name: float(self.data.qpos[j.qpos_adr]) for j in self.scene.object_joints}

    def set_object_joint(self, name: str, value: float) -> None:
        """Place an object joint (test set-up); velocities of that joint are zeroed."""
        for j in self.scene.object_joints:
            if j.name == name:
                self.data.qpos[j.qpos_adr] = float(value)
                self.data.qvel[j.dof_adr] = 0.0
                mujoco.mj_forward(self.model, self.data)
                self._sensors = self._read()
                return
        raise KeyError(f'no object joint {name!r} (joints: '
                       f'{[j.name for j in self.scene.object_joints]})')

    def body_pose(self, name: str) -> pin.SE3:
        """world_M_body of any body (object parts are `<object>/<part>`)."""
        bid = self.scene.body_id(name)
        return pin.SE3(self.data.xmat[bid].reshape(3, 3).copy(), self.data.xpos[bid].copy())

    def site_pose(self, name: str) -> pin.SE3:
        sid = self._site_ids.get(name)
        if sid is None:
            sid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, name)
            if sid < 0:
                raise KeyError(f'no site {name!r}')
            self._site_ids[name] = sid
        return pin.SE3(self.data.site_xmat[sid].reshape(3, 3), self.data.site_xpos[sid])

    # --- commands -------------------------------------------------------------------------
    def _merge(self, commands: Commands | None) -> None:
        if commands is None:
            return
        for channel, cmd in commands.twists.items():
            if channel not in CHANNELS:
                raise CommandError(f'unknown twist channel {channel!r} (channels: {CHANNELS})')
            if not isinstance(cmd, TwistCommand):
                raise CommandError(f'twists[{channel!r}]: expected a TwistCommand, '
                                   f'got {type(cmd).__name__}')
        targets = {}
        for name, value in commands.hand.items():
            if name not in HAND_JOINTS:
                raise CommandError(f'unknown hand joint {name!r} (joints: {HAND_JOINTS})')
            value = float(value)
            if not math.isfinite(value):
                raise CommandError(f'hand target {name}: non-finite value {value!r}')
            targets[name] = value
        if commands.posture is not None:
            ref = np.asarray(commands.posture, dtype=float)
            if ref.shape != (7,) or not np.isfinite(ref).all():
                raise CommandError(f'posture: expected 7 finite arm joint angles, got '
                                   f'{list(commands.posture)!r}')
            self._posture_ref = (ref, float(self.t if commands.posture_t is None
                                            else commands.posture_t))
        self._twists.update(commands.twists)
        current = self._hand_targets
        if any(current[n] != v for n, v in targets.items()):
            current.update(targets)
            self._hand_target_vec = np.array([current[n] for n in HAND_JOINTS])
            self._fingers_moving = True

    def _twist_base(self) -> np.ndarray:
        """Sum of the live channels, in base axes about the flange origin. The flange
        rotation of an `ee` twist comes from the IK's own kinematics pass at q_des (the
        Jacobian is kept in `_J_des` for the IK step: one pass, not two)."""
        total = np.zeros(6)
        active = []
        R_base_ee = None
        self._J_des = None
        t = self.t
        for channel, cmd in self._twists.items():
            if t - cmd.t > self.watchdog[channel]:
                continue
            active.append(channel)
            if cmd.frame == 'ee':
                if R_base_ee is None:
                    self._J_des, M = self.kinematics.jacobian_and_pose(
                        self._q_des, self.ik.frame, 'base', validate=False)   # (own q)
                    R_base_ee = M.rotation
                total[:3] += R_base_ee @ cmd.twist[:3]
                total[3:] += R_base_ee @ cmd.twist[3:]
            else:
                total += cmd.twist
        self._active = tuple(sorted(active))
        return total

    # --- stepping -------------------------------------------------------------------------
    def step(self, commands: Commands | None = None) -> Sensors:
        """Advance one control period; raises CommandError (state unchanged) on a bad
        command."""
        self._merge(commands)
        data, dt = self.data, self.control_period
        q_meas = data.qpos[self._arm_qpos]
        if self._stopped:
            twist = np.zeros(6)
            self._active = ()
        else:
            twist = self._twist_base()
        if self._stopped or not self._active:
            dq = np.zeros(7)      # no live channel: hold (no null-space drift either)
            self._limited = ''
        else:
            self._use_posture_reference()
            if self._J_des is not None:     # q_des, twist and dt are valid by construction
                result = self.ik.step_with_jacobian(self._q_des, twist, dt, self._J_des)
            else:
                result = self.ik.step(self._q_des, twist, dt, reference='base')
            dq = result.dq
            self._limited = self._limit_blocking(twist, result)
        q_start = self._q_des
        # per joint: q_end = clip(q_start + dq dt, q_meas -/+ lead), dq = (q_end - q_start)/dt
        # (the element-wise numpy expressions, on floats)
        lead = self.config.max_following_error
        q_end_l, dq_l = [], []
        for a, d, m in zip(q_start.tolist(), dq.tolist(), q_meas.tolist()):
            e = min(max(a + d * dt, m - lead), m + lead)
            q_end_l.append(e)
            dq_l.append((e - a) / dt)
        q_end, dq = np.array(q_end_l), np.array(dq_l)
        self._move_fingers(dt)
        ctrl = data.ctrl
        ctrl[self._hand_act_all] = self._hand_ref[self._hand_act_src]
        ctrl[self._arm_vel_ctrl] = dq
        for hook in self.before_step:
            hook(self.model, data)
        self._arm_contact_step = ('', '', 0.0)
        for k in range(self.n_substeps):
            ctrl[self._arm_pos_ctrl] = q_start + dq * ((k + 1) * self._dt)
            mujoco.mj_step(self.model, data)
            self._watch_arm_contact()
        for hook in self.after_step:
            hook(self.model, data)
        self._q_des = q_end
        self._dq_des = dq
        self._sensors = self._read()
        self._check_safety(self._sensors)
        return self._sensors

    def _move_fingers(self, dt: float) -> None:
        """Finger servo references toward the targets: speed and acceleration limited, and
        slowing down in time to stop on the target (a trapezoidal profile). References at
        rest on unchanged targets stay where they are (the profile would keep them there)."""
        if not self._fingers_moving:
            return
        target = self._hand_target_vec
        speed, accel = self.config.finger_speed, self.config.finger_accel
        if speed <= 0 or accel <= 0:
            self._hand_ref, self._hand_vel = target, np.zeros_like(target)
            return
        err = target - self._hand_ref
        v_stop = np.sign(err) * np.minimum(speed, np.sqrt(2.0 * accel * np.abs(err)))
        v = self._hand_vel + np.minimum(np.maximum(v_stop - self._hand_vel, -accel * dt),
                                        accel * dt)                       # (= np.clip)
        ref = self._hand_ref + v * dt
        arrived = np.sign(target - ref) != np.sign(err)
        ref[arrived] = target[arrived]
        v[arrived] = 0.0
        self._hand_ref, self._hand_vel = ref, v
        self._fingers_moving = not (np.array_equal(ref, target) and not v.any())

    def _check_safety(self, s: Sensors) -> None:
        if self._stopped:
            return
        f = _norm(s.wrench_external[:3])
        m = _norm(s.wrench_external[3:])
        reason = ''
        if f > self.config.safety_force_cap:
            reason = (f'safety stop: external force {f:.1f} N exceeds the cap '
                      f'{self.config.safety_force_cap:.1f} N')
        elif m > self.config.safety_torque_cap:
            reason = (f'safety stop: external torque {m:.2f} N m exceeds the cap '
                      f'{self.config.safety_torque_cap:.2f} N m')
        if not reason and self._limited and self.config.limit_stop_s > 0:
            self._limited_since = s.t if self._limited_since is None else self._limited_since
            if s.t - self._limited_since >= self.config.limit_stop_s:
                joints = self._limited.split(', ')
                where = 'at its position limit' if len(joints) == 1 else \
                    'at their position limits'
                reason = (f'kinematic limit: {self._limited} {where}, the commanded motion '
                          f'cannot be followed')
        elif not self._limited:
            self._limited_since = None
        if not reason:
            link, other, force = self._arm_contact_step
            if force > self.config.arm_contact_cap:
                reason = (f'safety stop: arm link {link} pressed on {other} at {force:.1f} N '
                          f'summed over its contacts (cap {self.config.arm_contact_cap:.1f} '
                          f'N)')
        if reason:
            self._stopped = True
            self._stop_reason = f'{reason} at t = {s.t:.3f} s'
            self._q_des = s.arm_q.copy()
            self._dq_des = np.zeros(7)
            self._sensors = _replace(s, stopped=True, stop_reason=self._stop_reason,
                                     active_channels=(), arm_q_command=self._q_des.copy(),
                                     arm_dq_command=self._dq_des.copy())

    def _use_posture_reference(self) -> None:
        """The null-space posture of the IK: a fresh posture reference (Commands.posture)
        with `posture_ref_gain`, else the configured default posture and gain."""
        ref = self._posture_ref
        if ref is not None and self.t - ref[1] <= self.config.posture_timeout_s:
            self.ik.posture, self.ik.posture_gain = ref[0], self.config.posture_ref_gain
        else:
            self.ik.posture, self.ik.posture_gain = self._posture_default

    def _limit_blocking(self, twist: np.ndarray, result) -> str:
        """The arm joint at its position limit (within the IK margin) that keeps the flange
        from following less than half of a non-trivial commanded twist, else ''."""
        v = np.asarray(twist, dtype=float)
        size = _norm(v[:3]) + 0.1 * _norm(v[3:])
        if size < 1e-3:
            return ''
        got = result.twist_achieved
        along = float(got[:3] @ v[:3] + 0.01 * got[3:] @ v[3:]) / \
            float(v[:3] @ v[:3] + 0.01 * v[3:] @ v[3:])
        if along >= 0.5:
            return ''
        kin, margin = self.kinematics, self.config.joint_margin + 1e-3
        q = self._q_des
        at = np.nonzero((q <= kin.lower + margin) | (q >= kin.upper - margin))[0]
        return ', '.join(kin.joint_names[j] for j in at)

    def arm_contact(self) -> tuple[str, str, float]:
        """(arm link, what it touches, N): the contact force on the arm links (link1-link7,
        what the wrist sensor cannot see) from anything else (the world, an object, the
        hand), summed over every such contact of the current physics state
        (mj_contactForce, normal and friction); the link and the thing named are those of
        the largest single contact."""
        model, data = self.model, self.data
        if data.ncon == 0:
            return ('', '', 0.0)
        # only the contacts between exactly one arm link and something else count
        arm = self._is_arm_body[self._geom_body[data.contact.geom]]
        ks = np.nonzero(arm[:, 0] != arm[:, 1])[0].tolist()
        if not ks:
            return ('', '', 0.0)
        total, best, best_k = 0.0, 0.0, -1
        for k in ks:
            mujoco.mj_contactForce(model, data, k, self._contact_force)
            force = _norm(self._contact_force[:3])
            total += force
            if force > best:
                best, best_k = force, k
        if best_k < 0:
            return ('', '', 0.0)
        c = data.contact[best_k]
        b1, b2 = int(model.geom_bodyid[c.geom1]), int(model.geom_bodyid[c.geom2])
        link = self._arm_bodies.get(b1) or self._arm_bodies.get(b2)
        other = b2 if b1 in self._arm_bodies else b1
        geom = c.geom2 if b1 in self._arm_bodies else c.geom1
        if other == 0:
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom) or 'world'
        else:
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, other) or \
                mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom) or 'the world'
        return (link, name, total)

    def _watch_arm_contact(self) -> None:
        """After each physics substep: keep the control period's largest summed arm-link
        contact (the safety check reads it at the end of the period)."""
        if self.data.ncon == 0:
            return
        contact = self.arm_contact()
        if contact[2] > self._arm_contact_step[2]:
            self._arm_contact_step = contact
        if contact[2] > self.peak_arm_contact:
            self.peak_arm_contact = contact[2]
            self.peak_arm_contact_where = f'{contact[0]} on {contact[1]}'

    # --- sensors --------------------------------------------------------------------------
    def hand_gravity_wrench(self, R_world_ft: np.ndarray) -> np.ndarray:
        """[f; m] the hand's weight exerts on the sensor (sensor axes, at its origin), from
        the hand configuration's mass and centre of mass (fingers straight)."""
        hand = self.scene.hand
        f = R_world_ft[2] * (-hand.mass * GRAVITY)          # R^T (0, 0, -m g)
        f0, f1, f2 = f.tolist()
        c0, c1, c2 = np.asarray(hand.center_of_mass, dtype=float).tolist()
        return np.array([f0, f1, f2, c1 * f2 - c2 * f1, c2 * f0 - c0 * f2, c0 * f1 - c1 * f0])

    def _read(self) -> Sensors:
        sc, m, d, cfg = self.scene, self.model, self.data, self.config
        q = d.qpos[self._arm_qpos].copy()
        dq = d.qvel[self._arm_dof].copy()
        force = d.actuator_force
        effort = force[self._arm_pos_ctrl] + force[self._arm_vel_ctrl]
        hand_q = d.qpos[self._hand_qpos]
        hand_dq = d.qvel[self._hand_dof]
        hand_eff = d.actuator_force[self._hand_act0]
        world_M_ee = pin.SE3(d.site_xmat[sc.ee_site].reshape(3, 3), d.site_xpos[sc.ee_site])
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, sc.ee_site, vel, 1)
        ee_twist = vel[self._ee_twist_order]               # MuJoCo is [w; v]
        # MuJoCo's force/torque sensors give what link8 exerts on the palm; the convention
        # is the wrench the hand exerts on the sensor: the opposite.
        if self._ft_contiguous:
            clean = -d.sensordata[sc.ft_force_adr:sc.ft_force_adr + 6]
        else:
            clean = -np.concatenate([d.sensordata[sc.ft_force_adr:sc.ft_force_adr + 3],
                                     d.sensordata[sc.ft_torque_adr:sc.ft_torque_adr + 3]])
        # normal(0, s, 3) for the force, then for the torque, is 0 + s * z of the next
        # standard normals z: drawn as one 6-vector (the same numbers, a third of the cost)
        noise = 0.0 + self.rng.standard_normal(6) * self._ft_noise_scale
        wrench = clean + self._bias + noise
        R_world_ft = d.site_xmat[sc.ft_site].reshape(3, 3)
        external = wrench - self.hand_gravity_wrench(R_world_ft)
        images = self._k_pad * d.sensordata[self._taxel_adr]     # (fingers, rows, cols)
        if cfg.tactile_noise > 0:       # one draw, in the order of per-finger draws
            images = np.maximum(images + self.rng.normal(0.0, cfg.tactile_noise,
                                                         images.shape), 0.0)
        images = images.astype(np.float32)
        tactile = dict(zip(FINGERS, images))
        joints = dict(zip(self._object_names, d.qpos[self._object_qpos].tolist()))
        velocities = dict(zip(self._object_names, d.qvel[self._object_dof].tolist()))
        return Sensors._make(t=float(d.time), arm_q=q, arm_dq=dq, arm_effort=effort,
                             hand_q=hand_q, hand_dq=hand_dq, hand_effort=hand_eff,
                             world_M_ee=world_M_ee, ee_twist=ee_twist, wrench=wrench,
                             wrench_clean=clean, wrench_external=external, tactile=tactile,
                             object_joints=joints, object_velocities=velocities,
                             active_channels=self._active, stopped=self._stopped,
                             stop_reason=self._stop_reason, arm_q_command=self._q_des.copy(),
                             arm_dq_command=self._dq_des.copy())


def _norm(v: np.ndarray) -> float:
    """np.linalg.norm of a contiguous float vector, without its dispatch: the same
    sqrt(v.dot(v)), so the same bits."""
    return math.sqrt(v.dot(v))


def _as_slice(index: np.ndarray) -> slice | np.ndarray:
    """slice(a, b) for the index array a, a + 1, ..., b - 1 (the same elements), else the
    array."""
    idx = np.asarray(index)
    if idx.ndim == 1 and idx.size and np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
        return slice(int(idx[0]), int(idx[0]) + idx.size)
    return idx


def _replace(s: Sensors, **changes) -> Sensors:
    values = {k: getattr(s, k) for k in s.__dataclass_fields__}
    values.update(changes)
    return Sensors(**values)


class RealTimePacer:
    """Keeps simulation time at `rtf` times wall time (rtf <= 0: as fast as possible).

    `wait(t_sim)` sleeps until the wall time at which t_sim is due and returns the lag (s of
    wall time behind schedule, 0 when on time). After falling behind by more than
    `max_lag` the schedule is re-anchored instead of racing to catch up.
    """

    def __init__(self, rtf: float = 1.0, max_lag: float = 0.2,
                 clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], None] = time.sleep):
        if not math.isfinite(rtf):
            raise ConfigError(f'real-time factor must be finite, got {rtf!r}')
        self.rtf = float(rtf)
        self.max_lag = float(max_lag)
        self._clock, self._sleep = clock, sleep
        self._anchor_wall: float | None = None
        self._anchor_sim = 0.0
        self.resets = 0

    def wait(self, t_sim: float) -> float:
        now = self._clock()
        if self._anchor_wall is None:
            self._anchor_wall, self._anchor_sim = now, t_sim
            return 0.0
        if self.rtf <= 0:
            return 0.0
        due = self._anchor_wall + (t_sim - self._anchor_sim) / self.rtf
        if due > now:
            self._sleep(due - now)
            return 0.0
        lag = now - due
        if lag > self.max_lag:
            self._anchor_wall, self._anchor_sim = now, t_sim
            self.resets += 1
        return lag
