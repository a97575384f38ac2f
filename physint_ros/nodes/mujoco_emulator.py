"""mujoco_emulator: the robot hardware, emulated (DESIGN.md, Emulator and Topics).

A thin node around physint_ros.sim.emulator.Emulator: a stepping thread advances the
physics one control period at a time, paced at `real_time_factor` x wall time, and
publishes each stream when it is due (rates in simulation time); subscriptions only
convert and queue commands.

Subscribes (commands, reliable):
  physint/grasp/twist, physint/task/twist  geometry_msgs/TwistStamped, frame_id `ee` or
      `base` (anything else is rejected with a log); the two channels are summed, each with
      its own watchdog (silent longer than watchdog_<channel> s: contributes zero)
  physint/hand/command                     sensor_msgs/JointState, position targets by name
  physint/arm/posture_reference            sensor_msgs/JointState, the IK's null-space posture
                                           (arm joints by name; fresh for posture_timeout_s)
Publishes (sensor data QoS unless noted):
  physint/arm/joint_states, physint/hand/joint_states   sensor_msgs/JointState
  physint/ee_pose            geometry_msgs/PoseStamped world_M_ee, frame_id world
  physint/ft/wrench          geometry_msgs/WrenchStamped raw, frame_id ft_sensor
  physint/tactile/<finger>   sensor_msgs/Image 32FC1 8x5 kPa, frame_id <finger>_pad
  physint/sim/object_joints  sensor_msgs/JointState ground truth `<object>/<part>`
  physint/sim/objects/<name>/pose  geometry_msgs/PoseStamped ground-truth world_M_O
  physint/emulator/status    std_msgs/String JSON (reliable): stopped, reason, rtf, ...
  /clock                     rosgraph_msgs/Clock, when sim_time is true
  /diagnostics               diagnostic_msgs/DiagnosticArray at diagnostics_rate_hz (wall):
      `mujoco_emulator: rates` (achieved control steps and stream publishes per wall
      second against the configured rates x real_time_factor; below 80 %: WARN),
      `mujoco_emulator: watchdog <channel>` per twist channel (idle / active / stale:
      commanded before but silent longer than its watchdog, contributes zero: WARN),
      `mujoco_emulator: safety` (a safety stop: ERROR), `mujoco_emulator: dropped
      messages` (rejected commands by topic; new ones since the last report: WARN)
Service: physint/emulator/reset_safety (std_srvs/Trigger) releases a safety stop.

Commands are checked before they are queued: a twist with NaN/inf, another frame_id or
faster than max_twist_linear / max_twist_angular (the Panda's Cartesian limits), hand
targets with mismatched sizes, NaN, unknown or repeated joints, a posture reference that
is not the seven arm joints: dropped, logged once a second per topic, counted on
/diagnostics. The safety stop latches on the external wrist wrench (safety_force_cap,
safety_torque_cap) and on the arm links' contacts with anything else, summed over
contacts at every physics step (arm_contact_cap_N: the wrist F/T cannot feel those).
Fault injection: `fault_mute` (settable at run time) names streams that are not
published while named (a pulled sensor cable; the emulator keeps stepping); the status
JSON carries `muted` and `peak_arm_contact_N`.

Stamps are simulation time when `sim_time` is true (and /clock is published), else the
node's wall clock.
"""
from __future__ import annotations

from array import array
import json
import math
import sys
import threading
import time

from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
import numpy as np
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger

from physint_msgs_py.convert import time_msg, twist_from_msg
from physint_ros.core.kinematics import ARM_JOINTS, PANDA_READY
from physint_ros.core.object_model import ObjectModelError
from physint_ros.core.se3 import quat_xyzw, se3_from_xyz_rpy
from physint_ros.nodes.common import (check_startup_parameters, declare, non_negative,
                                      positive, QOS_COMMAND, QOS_SENSOR, QOS_STATUS, run_node,
                                      topic, validate_parameters)
from physint_ros.sim import scenario_scene
from physint_ros.sim.emulator import (CHANNELS, CommandError, Commands, ConfigError, Emulator,
                                      RealTimePacer, TWIST_FRAMES,
                                      TwistCommand)
from physint_ros.sim.scene import build_scene, FINGERS, HAND_JOINTS, SceneError
from physint_ros.sim.emulator_params import emulator_config
from physint_ros.nodes.viz import diagnostic_array_msg, diagnostics_publisher
from physint_ros.viz import diagnostics as diag

NODE_NAME = 'mujoco_emulator'
STREAMS = ('joint_states', 'ee_pose', 'wrench', 'tactile', 'object_joints', 'clock', 'status')
DEFAULT_RATES = {'joint_states': 100.0, 'ee_pose': 100.0, 'wrench': 250.0, 'tactile': 50.0,
                 'object_joints': 50.0, 'clock': 100.0, 'status': 2.0}
_LITTLE_ENDIAN = sys.byteorder == 'little'


class _Messages:
    """Message objects built once and refilled before each publish (the rosidl setters'
    checks dominate the cost of building messages field by field at these rates)."""

    def __init__(self, object_joint_names):
        self.arm = JointState(name=list(ARM_JOINTS))
        self.hand = JointState(name=list(HAND_JOINTS))
        self.objects = JointState(name=list(object_joint_names))
        self.ee_pose = PoseStamped()
        self.ee_pose.header.frame_id = 'world'
        self.wrench = WrenchStamped()
        self.wrench.header.frame_id = 'ft_sensor'
        self.tactile = {}
        for finger in FINGERS:
            msg = Image(height=8, width=5, encoding='32FC1',
                        is_bigendian=int(not _LITTLE_ENDIAN), step=5 * 4)
            msg.header.frame_id = f'{finger}_pad'
            self.tactile[finger] = msg
        self.object_poses = {}

    @staticmethod
    def joint_state(msg: JointState, stamp, position, velocity, effort=None) -> JointState:
        msg.header.stamp = stamp
        msg.position = array('d', position)
        msg.velocity = array('d', velocity)
        if effort is not None:
            msg.effort = array('d', effort)
        return msg

    @staticmethod
    def pose(msg: PoseStamped, stamp, world_M_frame) -> PoseStamped:
        msg.header.stamp = stamp
        x, y, z, w = quat_xyzw(world_M_frame.rotation)
        p, q = msg.pose.position, msg.pose.orientation
        p.x, p.y, p.z = (float(v) for v in world_M_frame.translation)
        q.x, q.y, q.z, q.w = float(x), float(y), float(z), float(w)
        return msg

    def image(self, finger: str, stamp, pressure: np.ndarray) -> Image:
        msg = self.tactile[finger]
        msg.header.stamp = stamp
        img = np.ascontiguousarray(pressure, dtype=np.float32)
        if img.shape != (msg.height, msg.width):
            msg.height, msg.width = img.shape
            msg.step = img.shape[1] * 4
        msg.data = img.tobytes()
        return msg


class MujocoEmulatorNode(Node):

    def __init__(self):
        super().__init__(NODE_NAME)
        p = {}
        p['scenario'] = declare(self, 'scenario', '', 'scenario name (config/scenarios) or '
                                'path: its objects, poses, robot base and joints; wins over '
                                '"objects"', read_only=True)
        p['objects'] = declare(self, 'objects', ['office_door'], 'object model names '
                               '(config/objects) or paths, when scenario is empty ([""]: none)',
                               read_only=True)
        p['object_poses'] = declare(self, 'object_poses', [0.0], 'world pose per object: x y z '
                                    'roll pitch yaw (6 numbers each); [0.0]: the models\'',
                                    read_only=True)
        p['robot_base'] = declare(self, 'robot_base', [0.0, 0.0, 0.5, 0.0, 0.0, 0.0],
                                  'arm base pose in world: x y z (m) roll pitch yaw (rad); '
                                  'a scenario\'s robot.base wins', read_only=True)
        p['initial_joints'] = declare(self, 'initial_joints', [float(v) for v in PANDA_READY],
                                      'initial arm joints (rad, 7); a scenario\'s robot.joints '
                                      'wins', read_only=True)
        p['initial_posture'] = declare(self, 'initial_posture', '', 'initial hand posture '
                                       '(config/hands/<hand>.yaml postures); "": fingers '
                                       'straight', read_only=True)
        p['hand'] = declare(self, 'hand', 'barrett', 'hand configuration (config/hands)',
                            read_only=True)
        p['timestep'] = declare(self, 'timestep', 0.001, 'physics timestep (s)',
                                read_only=True, minimum=1e-5, maximum=0.01)
        p['control_period'] = declare(self, 'control_period', 0.002, 'control period (s): '
                                      'IK and commands; a whole multiple of the timestep',
                                      read_only=True, minimum=1e-5, maximum=0.1)
        for stream, rate in DEFAULT_RATES.items():
            p[f'rate_{stream}'] = declare(self, f'rate_{stream}', rate,
                                          f'publish rate of the {stream} stream (Hz, '
                                          f'simulation time)', read_only=True,
                                          minimum=0.1, maximum=10000.0)
        for channel in CHANNELS:
            p[f'watchdog_{channel}'] = declare(self, f'watchdog_{channel}', 0.05,
                                               f'{channel}/twist watchdog timeout (s)',
                                               read_only=True, minimum=1e-4, maximum=10.0)
        p['safety_force_cap'] = declare(self, 'safety_force_cap', 80.0, 'external force on '
                                        'the hand (N) beyond which the arm stops',
                                        read_only=True, minimum=0.0)
        p['safety_torque_cap'] = declare(self, 'safety_torque_cap', 12.0, 'external torque '
                                         'at the F/T sensor (N m) beyond which the arm stops',
                                         read_only=True, minimum=0.0)
        p['arm_contact_cap_N'] = declare(self, 'arm_contact_cap_N', 25.0, 'contact force on '
                                         'the arm links (link1-link7, unseen by the wrist '
                                         'F/T) from anything else, summed over contacts (N), '
                                         'beyond which the arm stops', read_only=True,
                                         minimum=0.0)
        p['max_twist_linear'] = declare(self, 'max_twist_linear', 1.7, 'a twist command '
                                        'faster than this (m/s; the Panda\'s Cartesian '
                                        'limit) is rejected', read_only=True, minimum=0.0)
        p['max_twist_angular'] = declare(self, 'max_twist_angular', 2.5, 'a twist command '
                                         'turning faster than this (rad/s; the Panda\'s '
                                         'Cartesian limit) is rejected', read_only=True,
                                         minimum=0.0)
        p['fault_mute'] = declare(self, 'fault_mute', [''], 'fault injection: streams '
                                  f'({", ".join(STREAMS)}) not published while named here, '
                                  'as a sensor cable pulled out ([""]: none); settable at '
                                  'run time')
        p['ft_force_noise'] = declare(self, 'ft_force_noise', 0.05, 'F/T force noise std (N)',
                                      read_only=True, minimum=0.0)
        p['ft_torque_noise'] = declare(self, 'ft_torque_noise', 0.002, 'F/T torque noise std '
                                       '(N m)', read_only=True, minimum=0.0)
        p['tactile_noise'] = declare(self, 'tactile_noise', 0.0, 'tactile noise std (kPa)',
                                     read_only=True, minimum=0.0)
        p['finger_speed'] = declare(self, 'finger_speed', 1.5, 'top speed of the finger servo '
                                    'references toward hand/command targets (rad/s)',
                                    read_only=True, minimum=0.01)
        p['real_time_factor'] = declare(self, 'real_time_factor', 1.0, 'simulation seconds '
                                        'per wall second; <= 0: as fast as possible',
                                        read_only=True)
        p['seed'] = declare(self, 'seed', 0, 'seed of the sensor-noise Generator',
                            read_only=True, minimum=0)
        p['diagnostics_rate_hz'] = declare(self, 'diagnostics_rate_hz', 1.0, '/diagnostics '
                                           'publish rate (Hz, wall clock)', read_only=True,
                                           minimum=0.01, maximum=100.0)
        p['sim_time'] = declare(self, 'sim_time', False, 'publish /clock and stamp messages '
                                'with simulation time (other nodes: use_sim_time)',
                                read_only=True)
        rules = {f'rate_{s}': positive for s in STREAMS}
        rules.update({f'watchdog_{c}': positive for c in CHANNELS})
        rules['fault_mute'] = _mute_rule
        rules.update({k: non_negative for k in ('safety_force_cap', 'safety_torque_cap',
                                                'arm_contact_cap_N', 'max_twist_linear',
                                                'max_twist_angular',
                                                'ft_force_noise', 'ft_torque_noise',
                                                'tactile_noise')})
        rules.update({'timestep': positive, 'control_period': positive,
                      'finger_speed': positive, 'diagnostics_rate_hz': positive})
        check_startup_parameters(self, rules)
        self.add_on_set_parameters_callback(lambda ps: validate_parameters(rules, ps))
        self.add_post_set_parameters_callback(self._after_set)
        self._p = p
        self._muted = _muted(p['fault_mute'])

        self.emulator = self._make_emulator(p)
        period = self.emulator.control_period
        for stream in STREAMS:
            rate = p[f'rate_{stream}']
            if rate > 1.0 / period + 1e-9:
                raise ValueError(f'{NODE_NAME}: parameter rate_{stream}: {rate:g} Hz is faster '
                                 f'than the control rate {1.0 / period:g} Hz')
        self._sim_time = bool(p['sim_time'])
        self._rtf = float(p['real_time_factor'])
        if not math.isfinite(self._rtf):
            raise ValueError(f'{NODE_NAME}: parameter real_time_factor must be finite')
        if not self._sim_time and self._rtf > 0 and abs(self._rtf - 1.0) > 1e-9:
            self.get_logger().warning(
                f'real_time_factor {self._rtf:g} with wall-clock stamps: set sim_time:=true '
                'so that stamps and /clock follow the simulation')

        # publishers
        self._pub = {
            'arm': self.create_publisher(JointState, topic('arm/joint_states'), QOS_SENSOR),
            'hand': self.create_publisher(JointState, topic('hand/joint_states'), QOS_SENSOR),
            'ee_pose': self.create_publisher(PoseStamped, topic('ee_pose'), QOS_SENSOR),
            'wrench': self.create_publisher(WrenchStamped, topic('ft/wrench'), QOS_SENSOR),
            'object_joints': self.create_publisher(JointState, topic('sim/object_joints'),
                                                   QOS_SENSOR),
            'status': self.create_publisher(String, topic('emulator/status'), QOS_STATUS),
        }
        self._tactile_pub = {f: self.create_publisher(Image, topic(f'tactile/{f}'), QOS_SENSOR)
                             for f in FINGERS}
        self._object_names = [m.name for m in self.emulator.scene.objects]
        self._object_pose_pub = {
            name: self.create_publisher(PoseStamped, topic(f'sim/objects/{name}/pose'),
                                        QOS_SENSOR) for name in self._object_names}
        self._clock_pub = self.create_publisher(Clock, '/clock', QOS_SENSOR) \
            if self._sim_time else None
        self._roots = {m.name: m.root for m in self.emulator.scene.objects}
        self._msgs = _Messages([j.name for j in self.emulator.scene.object_joints])

        # commands
        self._lock = threading.Lock()
        self._pending = Commands()
        self._twist_subs = [
            self.create_subscription(TwistStamped, topic(f'{c}/twist'),
                                     lambda msg, c=c: self._on_twist(c, msg), QOS_COMMAND)
            for c in CHANNELS]
        self._hand_sub = self.create_subscription(JointState, topic('hand/command'),
                                                  self._on_hand, QOS_COMMAND)
        self._posture_sub = self.create_subscription(
            JointState, topic('arm/posture_reference'), self._on_posture, QOS_COMMAND)
        self._reset_srv = self.create_service(Trigger, topic('emulator/reset_safety'),
                                              self._on_reset)
        self._reset_requested = False

        # stepping thread
        self._period = {s: 1.0 / p[f'rate_{s}'] for s in STREAMS}
        self._due = {s: 0.0 for s in STREAMS}
        self._stop = threading.Event()
        self._stats = {'steps': 0, 'wall0': time.perf_counter(), 'sim0': self.emulator.t,
                       'rtf': 0.0, 'lag': 0.0, 'step_s': 0.0, 'publish_s': 0.0, 'dropped': 0}
        self._was_stopped = False
        # diagnostics: per-channel last command (simulation time) and count, rejected
        # commands, rate meters on the wall clock
        self._last_twist: dict[str, float | None] = {c: None for c in CHANNELS}
        self._twists_received = {c: 0 for c in CHANNELS}
        self._drops = diag.DropCounter()
        wall0 = time.perf_counter()
        self._step_rate = diag.RateMeter(wall0)
        self._stream_rate = {k: diag.RateMeter(wall0) for k in STREAMS}
        self._diagnostics_pub = diagnostics_publisher(self)
        self.create_timer(1.0 / p['diagnostics_rate_hz'], self._publish_diagnostics)
        self._thread = threading.Thread(target=self._run, name='emulator-step', daemon=True)
        self._thread.start()
        objs = ', '.join(self._object_names) or 'no objects'
        self.get_logger().info(
            f'emulating {objs}; timestep {self.emulator.scene.timestep:g} s, control period '
            f'{period:g} s, real-time factor {self._rtf:g}, '
            f'{"sim" if self._sim_time else "wall"}-clock stamps')

    # --- configuration ----------------------------------------------------------------------
    def _make_emulator(self, p) -> Emulator:
        try:
            if p['scenario']:
                setup = scenario_scene.from_scenario(p['scenario'])
            else:
                base = p['robot_base']
                if len(base) != 6:
                    raise ValueError(f'parameter robot_base: expected 6 numbers, got {len(base)}')
                poses = [] if list(p['object_poses']) == [0.0] else list(p['object_poses'])
                setup = scenario_scene.from_objects(p['objects'], poses,
                                                    se3_from_xyz_rpy(base[:3], base[3:]))
            q0 = setup.q_arm0 if setup.q_arm0 is not None else \
                np.asarray(p['initial_joints'], dtype=float)
            scene = build_scene(setup.objects, world_M_base=setup.world_M_base, q_arm0=q0,
                                hand=p['hand'], timestep=p['timestep'])
            hand0 = scene.hand.posture_targets(p['initial_posture']) \
                if p['initial_posture'] else {}
            if hand0:
                scene = build_scene(setup.objects, world_M_base=setup.world_M_base, q_arm0=q0,
                                    hand0=hand0, hand=scene.hand, timestep=p['timestep'])
            config = emulator_config(p)      # the lockstep loop builds the same
            return Emulator(scene, config)
        except (ConfigError, SceneError, ObjectModelError, FileNotFoundError) as err:
            raise ValueError(f'{NODE_NAME}: {err}') from None
        except ValueError as err:
            raise ValueError(f'{NODE_NAME}: {err}') from None

    def _after_set(self, params) -> None:
        for param in params:
            if param.name == 'fault_mute':
                self._muted = _muted(param.value)
                self.get_logger().warning(
                    f'fault injection: muted streams {sorted(self._muted) or "none"}')

    # --- commands (executor thread) ---------------------------------------------------------
    def _on_twist(self, channel: str, msg: TwistStamped) -> None:
        frame = msg.header.frame_id
        if frame not in TWIST_FRAMES:
            self._drop(f'{channel}/twist', f'frame_id {frame!r} rejected (expected "ee" or '
                       f'"base")')
            return
        try:
            cmd = TwistCommand(twist_from_msg(msg.twist), frame, self.emulator.t)
            v, w = float(np.linalg.norm(cmd.twist[:3])), float(np.linalg.norm(cmd.twist[3:]))
            if v > self._p['max_twist_linear'] or w > self._p['max_twist_angular']:
                raise CommandError(f'twist beyond the arm\'s limits ({v:.3g} m/s > '
                                   f'{self._p["max_twist_linear"]:g} or {w:.3g} rad/s > '
                                   f'{self._p["max_twist_angular"]:g})')
        except (ValueError, CommandError) as err:
            self._drop(f'{channel}/twist', str(err))
            return
        with self._lock:
            self._pending.twists[channel] = cmd
            self._last_twist[channel] = cmd.t
            self._twists_received[channel] += 1

    def _on_hand(self, msg: JointState) -> None:
        names, positions = list(msg.name), list(msg.position)
        if len(names) != len(positions) or not names:
            self._drop('hand/command', f'{len(names)} names for {len(positions)} positions')
            return
        unknown = [n for n in names if n not in HAND_JOINTS]
        bad = [n for n, v in zip(names, positions) if not math.isfinite(v)]
        repeated = len(set(names)) != len(names)
        if unknown or bad or repeated:
            self._drop('hand/command', f'unknown joints {unknown} (known: '
                                       f'{", ".join(HAND_JOINTS)})' if unknown else
                       f'non-finite targets for {bad}' if bad else
                       f'repeated joint names in {names}')
            return
        with self._lock:
            self._pending.hand.update({n: float(v) for n, v in zip(names, positions)})

    def _on_posture(self, msg: JointState) -> None:
        q = dict(zip(msg.name, msg.position))
        if len(msg.name) != len(msg.position) or len(q) != len(msg.name) or \
                set(q) != set(ARM_JOINTS) or \
                not all(math.isfinite(v) for v in q.values()):
            self._drop('arm/posture_reference', f'expected finite positions for '
                                                f'{", ".join(ARM_JOINTS)}, got {list(msg.name)}')
            return
        with self._lock:
            self._pending.posture = [q[n] for n in ARM_JOINTS]
            self._pending.posture_t = self.emulator.t

    def _drop(self, what: str, why: str) -> None:
        """Count a rejected command and log it (at most once a second per topic)."""
        self._drops.drop(what)
        if self._drops.log_due(what, time.monotonic()):
            self.get_logger().warning(f'{what} dropped: {why} ({self._drops.counts[what]} '
                                      f'dropped in all)')

    def _on_reset(self, request, response):
        with self._lock:
            self._reset_requested = True
        response.success = True
        response.message = 'safety stop released' if self.emulator.stopped else 'not stopped'
        return response

    # --- stepping thread --------------------------------------------------------------------
    def _run(self) -> None:
        pacer = RealTimePacer(self._rtf)
        emu = self.emulator
        self._publish(emu.sensors, force=True)
        pacer.wait(emu.t)
        while not self._stop.is_set():
            with self._lock:
                commands, self._pending = self._pending, Commands()
                reset, self._reset_requested = self._reset_requested, False
            if reset and emu.stopped:
                emu.clear_stop()
                self.get_logger().info('safety stop released')
            t0 = time.perf_counter()
            try:
                sensors = emu.step(commands)
            except CommandError as err:
                self.get_logger().warning(f'commands dropped: {err}', throttle_duration_sec=1.0)
                self._stats['dropped'] += 1
                self._drops.drop('commands (step)')
                sensors = emu.step()
            self._stats['step_s'] += time.perf_counter() - t0
            self._stats['steps'] += 1
            if sensors.stopped and not self._was_stopped:
                self.get_logger().error(sensors.stop_reason)
                self._publish_status(sensors)
            self._was_stopped = sensors.stopped
            t1 = time.perf_counter()
            try:
                self._publish(sensors)
            except Exception as err:  # noqa: BLE001 - the context is going down
                if self._stop.is_set() or not self.context.ok():
                    break
                raise err
            self._stats['publish_s'] += time.perf_counter() - t1
            lag = pacer.wait(emu.t)
            self._stats['lag'] = max(self._stats['lag'] * 0.99, lag)

    def _stamp(self, t_sim: float):
        if self._sim_time:
            return time_msg(t_sim)
        return self.get_clock().now().to_msg()

    def _publish(self, s, force: bool = False) -> None:
        t = s.t
        due = [k for k in STREAMS if force or t >= self._due[k] - 1e-9]
        if not due:
            return
        for k in due:
            nxt = self._due[k] + self._period[k]
            self._due[k] = nxt if nxt > t else t + self._period[k]
        muted = self._muted
        if muted:                       # fault injection: the stream is silent
            due = [k for k in due if k not in muted]
        for k in due:
            self._stream_rate[k].tick()
        stamp = self._stamp(t)
        msgs = self._msgs
        if 'clock' in due and self._clock_pub is not None:
            self._clock_pub.publish(Clock(clock=time_msg(t)))
        if 'joint_states' in due:
            self._pub['arm'].publish(msgs.joint_state(msgs.arm, stamp, s.arm_q, s.arm_dq,
                                                      s.arm_effort))
            self._pub['hand'].publish(msgs.joint_state(msgs.hand, stamp, s.hand_q, s.hand_dq,
                                                       s.hand_effort))
        if 'ee_pose' in due:
            self._pub['ee_pose'].publish(msgs.pose(msgs.ee_pose, stamp, s.world_M_ee))
        if 'wrench' in due:
            w = msgs.wrench
            w.header.stamp = stamp
            f, m = w.wrench.force, w.wrench.torque
            f.x, f.y, f.z, m.x, m.y, m.z = (float(v) for v in s.wrench)
            self._pub['wrench'].publish(w)
        if 'tactile' in due:
            for finger, pub in self._tactile_pub.items():
                pub.publish(msgs.image(finger, stamp, s.tactile[finger]))
        if 'object_joints' in due:
            names = msgs.objects.name
            self._pub['object_joints'].publish(msgs.joint_state(
                msgs.objects, stamp, [s.object_joints[n] for n in names],
                [s.object_velocities[n] for n in names]))
            for name, pub in self._object_pose_pub.items():
                msg = msgs.object_poses.setdefault(name, PoseStamped())
                msg.header.frame_id = 'world'
                pub.publish(msgs.pose(msg, stamp, self.emulator.body_pose(
                    f'{name}/{self._roots[name]}')))
        if 'status' in due:
            self._publish_status(s)

    def _publish_status(self, s) -> None:
        st = self._stats
        wall = time.perf_counter() - st['wall0']
        rtf = (s.t - st['sim0']) / wall if wall > 0 else 0.0
        steps = max(st['steps'], 1)
        emu = self.emulator
        status = {'t': round(s.t, 6), 'stopped': s.stopped, 'reason': s.stop_reason,
                  'peak_arm_contact_N': round(emu.peak_arm_contact, 3),
                  'muted': sorted(self._muted),
                  'active_channels': list(s.active_channels), 'real_time_factor': round(rtf, 4),
                  'target_real_time_factor': self._rtf,
                  'step_ms': round(1e3 * st['step_s'] / steps, 4),
                  'publish_ms': round(1e3 * st['publish_s'] / steps, 4),
                  'lag_s': round(st['lag'], 4), 'dropped_commands': st['dropped'],
                  'objects': self._object_names}
        self._pub['status'].publish(String(data=json.dumps(status)))

    # --- diagnostics (executor thread) ---------------------------------------------------------
    def diagnostics(self) -> list[diag.Status]:
        """The emulator's statuses now (module docstring); rates since the previous call."""
        emu, p = self.emulator, self._p
        wall = time.perf_counter()
        self._step_rate.count = self._stats['steps']
        target = self._rtf / emu.control_period if self._rtf > 0 else 0.0
        streams = {f'{k}_hz': self._stream_rate[k].rate(wall) for k in STREAMS
                   if k != 'clock' or self._sim_time}
        rates = diag.rate_status(f'{NODE_NAME}: rates', 'control rate',
                                 self._step_rate.rate(wall), target, active=target > 0,
                                 real_time_factor=self._rtf, **streams)
        now = emu.t
        with self._lock:
            last = dict(self._last_twist)
            received = dict(self._twists_received)
        statuses = [rates]
        statuses += [diag.watchdog_status(f'{NODE_NAME}: watchdog {c}', c, last[c], now,
                                          p[f'watchdog_{c}'], received[c]) for c in CHANNELS]
        statuses.append(diag.safety_status(f'{NODE_NAME}: safety', emu.stopped,
                                           emu.stop_reason))
        statuses.append(diag.drops_status(f'{NODE_NAME}: dropped messages', self._drops))
        return statuses

    def _publish_diagnostics(self) -> None:
        self._diagnostics_pub.publish(diagnostic_array_msg(
            self.diagnostics(), self.get_clock().now().to_msg()))

    def destroy_node(self):
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=2.0)
        super().destroy_node()


def _muted(value) -> frozenset:
    return frozenset(v for v in value if v)


def _mute_rule(value) -> str | None:
    unknown = sorted(set(_muted(value)) - set(STREAMS))
    if unknown:
        return f'unknown streams {unknown} (streams: {", ".join(STREAMS)})'
    return None


def main(args=None):
    return run_node(MujocoEmulatorNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
