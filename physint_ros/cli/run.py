"""physint-run: the launch-free orchestrator (DESIGN.md, Running it).

    physint-run SCENARIO [--plot out.png] [--record out.mcap] [--domain-id N]
                [--timeout S] [--startup-timeout S] [--log-dir DIR] [--set NODE:PARAM:=VALUE]

1. loads the scenario (a name in config/scenarios/ or a path) and checks it;
2. starts the five nodes as separate processes (`python -m physint_ros.nodes.<name>
   --ros-args --params-file config/params/<name>.yaml -p ...`), each in its own process
   group, with the localhost DDS settings and a private ROS_DOMAIN_ID, output in
   <log-dir>/<node>.log;
3. waits, with a deadline, for the graph: the five nodes present, the latched object
   models received, the emulator and the grasp controller publishing, the planner
   subscribed to the request topic and both controllers to the plan;
4. sends the scenario's request(s) (or publishes its hand-written plan), follows
   `task/status` and `grasp/status`, measures on ground truth and on the wrench stream;
   By default the graph runs on the emulator's clock: the emulator publishes /clock at
   500 Hz and stamps with simulation time, the two controllers run with use_sim_time, so
   their timers tick once per control period and staleness is judged in simulation
   time (on 2 cores the emulator does not always keep up with the wall clock, and a
   wall-clock staleness check then stops the arm in mid-motion); --wall-clock turns
   this off;
5. stops every child (SIGINT, SIGTERM, SIGKILL with deadlines), also on Ctrl-C, and
   prints one JSON summary as the last line of stdout (progress goes to stderr).

Summary keys: success, reason, checks (each criterion of the scenario's success block),
final_phase, duration_s (request to the end, wall s), duration_sim_s (simulated s),
phase_durations_s (wall s of planning, reaching, grasping, interacting as reported), force_cap_N; over the interaction, from
`ft/wrench_compensated` moved to the task frame through the published grasp link (the
same frames as the task controller): peak_force_N (|f|), peak_force_free_N (the force the
hand exerts along the task direction, the free DOF of the mechanism and what the cap
limits), peak_force_constrained_N (|f| across the task direction: the DOFs the mechanism
constrains), peak_torque_hand_Nm; object_joint, object_travel (largest |q - q0| of the
success joint, ground truth from `sim/object_joints`, rad or m), object_travel_final;
with a pose goal, placement_error_m / placement_error_deg (the object frame O's final
error to the goal, ground truth from `sim/objects/<name>/pose`); control_rate_hz (the lower of the two controllers' twist rates received here while the
task ran, per second of the graph's clock: simulated seconds by default) and
control_rates_hz, control_rates_wall_hz (per wall second); emulator (real-time factor, step time, safety stop);
domain_id, log_dir, plot, record, shutdown (how each child ended).

Exit status: 0 on success, 1 on failure, 2 on a bad scenario or arguments, 130 on Ctrl-C.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import json
import math
import os
from pathlib import Path
import signal
import sys
import tempfile
import time
from typing import Any

from physint_ros.core.kinematics import PANDA_READY
from physint_ros.cli.plot import plot_profile
from physint_ros.core.episode import Episode
from physint_ros.core.scenario import load_scenario, Scenario, ScenarioError
from physint_ros.dds import localhost_env
from physint_ros import procs
from physint_ros.resources import config_dir

NODES = ('mujoco_emulator', 'object_model_server', 'interaction_planner', 'grasp_controller',
         'task_controller')
REPLAN_AFTER_S = 3.0    # re-send a request that got no plan nor error
SIM_CLOCK_HZ = 500.0    # /clock rate on simulation time: one tick per control period
# Nodes on simulation time. The object server and the planner keep the wall clock: they
# run no control loop, and a /clock subscription at 500 Hz costs each ~13 % of a core.
SIM_CLOCK_NODES = ('mujoco_emulator', 'grasp_controller', 'task_controller')


def log(text: str) -> None:
    print(f'[physint-run] {text}', file=sys.stderr, flush=True)


def default_domain_id() -> int:
    """A private domain per run: 150 + pid % 80 (the tests use 100-199 via conftest and
    pass their own)."""
    return 150 + os.getpid() % 80


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='physint-run', description=__doc__.split('\n')[0])
    p.add_argument('scenario', help='scenario name (config/scenarios/) or path')
    p.add_argument('--plot', type=Path, help='force/torque profile PNG')
    p.add_argument('--record', type=Path, help='MCAP file of every topic')
    p.add_argument('--domain-id', type=int, default=None, help='ROS_DOMAIN_ID (default: '
                   'private, 150 + pid %% 80)')
    p.add_argument('--timeout', type=float, default=None,
                   help='seconds from the request to give up (default: the scenario\'s)')
    p.add_argument('--startup-timeout', type=float, default=60.0,
                   help='seconds to wait for the graph (default 60)')
    p.add_argument('--log-dir', type=Path, default=None,
                   help='node logs (default: a new folder under the temp dir)')
    p.add_argument('--rotation-deg', type=float, default=None,
                   help='believed-pose rotation error bound (overrides the scenario)')
    p.add_argument('--translation-m', type=float, default=None,
                   help='believed-pose translation error bound (overrides the scenario)')
    p.add_argument('--seed', type=int, default=None, help='seed of the pose error and noise')
    p.add_argument('--exact', action='store_true',
                   help='apply the error bounds as exact magnitudes (random axis, direction)')
    p.add_argument('--sensor-set', choices=('ft', 'ft_tactile'), default=None)
    p.add_argument('--rtf', type=float, default=None,
                   help='emulator real-time factor (sim s per wall s; default: its params '
                   'file, 1.0); below 1 leaves the controllers more CPU per simulated second')
    p.add_argument('--wall-clock', action='store_true',
                   help='run the nodes on wall time instead of the emulator\'s /clock')
    p.add_argument('--set', action='append', default=[], metavar='NODE:PARAM:=VALUE',
                   help='extra node parameter, e.g. grasp_controller:rate_hz:=1000')
    return p


def node_argv(name: str, scenario: Scenario, args, extra: dict[str, list[str]]) -> list[str]:
    """The command line of one node process."""
    argv = [sys.executable, '-m', f'physint_ros.nodes.{name}', '--ros-args']
    params_file = config_dir() / 'params' / f'{name}.yaml'
    if params_file.is_file():
        argv += ['--params-file', str(params_file)]
    params: list[str] = []
    if not args.wall_clock and name in SIM_CLOCK_NODES:   # the emulator's clock (docstring)
        params += ['sim_time:=true', f'rate_clock:={SIM_CLOCK_HZ}'] \
            if name == 'mujoco_emulator' else ['use_sim_time:=true']
    if name in ('mujoco_emulator', 'object_model_server'):
        params.append(f'scenario:={scenario.source}')
    episode = getattr(args, 'episode', None)
    if name == 'mujoco_emulator' and episode is not None:
        params.append(f'seed:={episode.seed}')         # the sensor noise, as in lockstep
    if name == 'mujoco_emulator' and getattr(args, 'rtf', None) is not None:
        params.append(f'real_time_factor:={float(args.rtf)}')
    if name == 'object_model_server' and episode is not None:
        # the episode's draw, made there with the same function (core.episode)
        params += [f'rotation_error_deg:={episode.rotation_deg!r}',
                   f'translation_error_m:={episode.translation_m!r}',
                   f'seed:={episode.seed}', f'exact_error:={str(episode.exact).lower()}']
    if name == 'grasp_controller':
        params.append(f'sensor_set:={args.sensor_set or scenario.sensor_set}')
    if name in ('interaction_planner', 'task_controller', 'grasp_controller'):
        # the arm paths: pick_place's transport, every plan's approved reach
        base = [*scenario.robot.base_xyz, *scenario.robot.base_rpy]
        params.append(f'robot_base:=[{", ".join(repr(float(v)) for v in base)}]')
    if name == 'interaction_planner':
        q0 = scenario.robot.joints if scenario.robot.joints is not None else PANDA_READY
        params.append(f'robot_joints:=[{", ".join(repr(float(v)) for v in q0)}]')
    params += extra.get(name, [])
    for param in params:
        argv += ['-p', param]
    return argv


def parse_sets(sets: list[str]) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for item in sets:
        node, sep, rest = item.partition(':')
        if not sep or node not in NODES or ':=' not in rest:
            raise ValueError(f'--set: expected NODE:PARAM:=VALUE with NODE one of '
                             f'{", ".join(NODES)}, got {item!r}')
        out.setdefault(node, []).append(rest)
    return out


# --- measurements (no ROS) --------------------------------------------------------------------
def rate_hz(times: list[float]) -> float:
    """Average rate of arrival times (s): (n - 1) / span; 0 with fewer than two."""
    if len(times) < 2 or times[-1] <= times[0]:
        return 0.0
    return (len(times) - 1) / (times[-1] - times[0])


# --- the run -------------------------------------------------------------------------------
class Run:
    """One orchestrated run; `execute()` returns the summary dict."""

    def __init__(self, scenario: Scenario, args, domain_id: int):
        self.scenario = scenario
        self.args = args
        self.domain_id = domain_id
        self.timeout = float(args.timeout if args.timeout is not None else scenario.timeout_s)
        self.log_dir = args.log_dir or Path(tempfile.mkdtemp(prefix=f'physint-run-'
                                                                   f'{scenario.name}-'))
        self.children: list[procs.Child] = []
        self.interrupted = False
        self.t0 = time.monotonic()
        # state fed by the callbacks
        self.models_received = False
        self.plan = None
        self.plan_received_t: float | None = None
        self.planner_error: str | None = None
        self.task_status = None
        self.grasp_status = None
        self.emulator_status: dict | None = None
        self.object_joints: dict[str, float] = {}
        self.joints_received = False
        self.roots: dict[str, Any] = {}         # ground-truth frame O of every object
        self.wrench_received = False
        self.hMg = None
        self.twist_times = {'grasp': [], 'task': []}
        self.measuring = False
        self.phase_marks: list[tuple[float, str]] = []
        self.request_t: float | None = None
        self.request_sim_t: float | None = None
        self.sim_t: float | None = None         # the newest emulator stamp (graph clock)
        self.begun: dict | None = None          # ground truth at the request
        self.force_cap: float | None = None
        self.request_id = ''
        self.sim_span: tuple[float, float] | None = None   # emulator stamps while measuring
        # the trial: the draw the object-model server makes, the judge, the settle time
        self.episode: Episode = args.episode

    def now(self) -> float:
        return time.monotonic() - self.t0

    # --- signals --------------------------------------------------------------------------
    def _on_signal(self, signum, _frame) -> None:
        if not self.interrupted:
            log(f'{signal.Signals(signum).name}: stopping')
        self.interrupted = True

    # --- ROS side -------------------------------------------------------------------------
    def _make_node(self):
        import rclpy
        from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
        from rclpy.experimental import EventsExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rclpy.signals import SignalHandlerOptions
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String

        from physint_ros.nodes.common import (QOS_LATCHED, QOS_SENSOR, QOS_STATUS, topic)

        rclpy.init(args=[], domain_id=self.domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        node = rclpy.create_node('physint_run', start_parameter_services=False)
        self.node = node
        self.request_pub = node.create_publisher(String, topic('task_request'), QOS_STATUS)
        self.spec_pub = node.create_publisher(String, topic('task_spec'), QOS_STATUS)
        node.create_subscription(String, topic('objects/models'), self._on_models, QOS_LATCHED)
        node.create_subscription(String, topic('plan'), self._on_plan, QOS_LATCHED)
        node.create_subscription(String, topic('planner/status'), self._on_planner_status,
                                 QOS_STATUS)
        node.create_subscription(String, topic('task/status'), self._on_task_status,
                                 QOS_STATUS)
        node.create_subscription(String, topic('grasp/status'), self._on_grasp_status,
                                 QOS_STATUS)
        node.create_subscription(String, topic('emulator/status'), self._on_emulator_status,
                                 QOS_STATUS)
        node.create_subscription(JointState, topic('sim/object_joints'), self._on_joints,
                                 QOS_SENSOR)
        node.create_subscription(WrenchStamped, topic('ft/wrench_compensated'),
                                 self._on_wrench, QOS_SENSOR)
        node.create_subscription(PoseStamped, topic('grasp_link'), self._on_grasp_link,
                                 QOS_SENSOR)
        counting = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
        for channel in ('grasp', 'task'):
            node.create_subscription(TwistStamped, topic(f'{channel}/twist'),
                                     lambda _raw, c=channel: self._on_twist(c), counting,
                                     raw=True)
        for obj in self.scenario.objects:       # ground truth: pose goal, disturbance, lift
            node.create_subscription(PoseStamped, topic(f'sim/objects/{obj.name}/pose'),
                                     lambda m, n=obj.name: self._on_object_pose(n, m),
                                     QOS_SENSOR)
        if self.scenario.success.lift is not None:   # the lift's slip: the true hand frame
            node.create_subscription(PoseStamped, topic('ee_pose'), self._on_ee_pose,
                                     QOS_SENSOR)
        self.executor = EventsExecutor()
        self.executor.add_node(node)
        self.recorder = None
        if self.args.record:
            from physint_ros.record import Recorder
            self.recorder = Recorder(node, self.args.record)

    def spin(self, seconds: float) -> None:
        """Process callbacks for `seconds` (recorder discovery every 0.5 s)."""
        end = time.monotonic() + seconds
        while True:
            self.executor.spin_once(timeout_sec=min(0.02, max(0.0, end - time.monotonic())))
            if self.recorder is not None and time.monotonic() - getattr(self, '_disc', 0) > 0.5:
                self._disc = time.monotonic()
                self.recorder.discover()
            if time.monotonic() >= end:
                return

    # callbacks: convert and keep; the peaks go through the core's frames
    def _on_models(self, _msg) -> None:
        self.models_received = True

    def _on_plan(self, msg) -> None:
        from physint_msgs_py.records import PhysicalInteractionTask
        from physint_msgs_py.strict import RecordError
        try:
            plan = PhysicalInteractionTask.from_json(msg.data)
        except RecordError as err:
            log(f'malformed plan ignored: {err}')
            return
        if plan.request_id != self.request_id:
            return
        if self.plan is None or plan.to_json() != self.plan.to_json():
            self._set_plan(plan)

    def _set_plan(self, plan) -> None:
        from physint_ros.core.control.task_controller import TaskController
        from physint_ros.core.hands import load_hand
        self.plan = plan
        self.plan_received_t = self.now()
        hand = load_hand(plan.hand if plan.hand != 'ideal' else 'barrett')
        self.force_cap = None if plan.joint_path else TaskController(plan).force_cap
        self.hMg = plan.HMG_star.to_se3()
        b = self.begun or {}
        first = self.episode.t0 is None
        self.episode.begin(plan, hand.ft_sensor, b.get('t', self.sim_t or 0.0),
                           b.get('joints', self.object_joints), b.get('roots', self.roots))
        if first:
            self.episode.phase(b.get('t', self.sim_t or 0.0), 'planning')

    def _decode_status(self, msg):
        from physint_msgs_py.records import TaskStatus
        from physint_msgs_py.strict import RecordError
        try:
            return TaskStatus.from_json(msg.data)
        except RecordError as err:
            log(f'malformed status ignored: {err}')
            return None

    def _on_planner_status(self, msg) -> None:
        status = self._decode_status(msg)
        if status is not None and status.request_id == self.request_id and \
                status.phase == 'failed':
            self.planner_error = status.reason

    def _on_task_status(self, msg) -> None:
        status = self._decode_status(msg)
        if status is None or status.request_id != self.request_id:
            return
        if self.task_status is None or status.phase != self.task_status.phase:
            self.phase_marks.append((self._t_rel(), status.phase))
            if status.phase in ('done', 'failed') and self.episode.t0 is not None:
                self.episode.phase(self.sim_t, status.phase)
            log(f'task: {status.phase}' + (f' ({status.reason})' if status.reason else ''))
        self.task_status = status

    def _on_grasp_status(self, msg) -> None:
        status = self._decode_status(msg)
        if status is not None and status.request_id == self.request_id:
            if self.grasp_status is None or status.phase != self.grasp_status.phase:
                if self.episode.t0 is not None and self.sim_t is not None:
                    self.episode.phase(self.sim_t, status.phase)
                log(f'grasp: {status.phase}' + (f' ({status.reason})' if status.reason else ''))
            self.grasp_status = status

    def _on_emulator_status(self, msg) -> None:
        try:
            self.emulator_status = json.loads(msg.data)
        except json.JSONDecodeError:
            pass

    def _t_rel(self) -> float:
        """Time since the request on the graph's clock (the episode's clock)."""
        if self.sim_t is None or self.request_sim_t is None:
            return 0.0
        return self.sim_t - self.request_sim_t

    def _stamp(self, msg) -> float:
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        self.sim_t = stamp if self.sim_t is None else max(self.sim_t, stamp)
        return stamp

    def _judging(self) -> bool:
        return self.measuring and self.episode.t0 is not None

    def _on_joints(self, msg) -> None:
        from physint_ros.nodes.common import joint_positions
        try:
            joints = joint_positions(msg)
        except ValueError:
            return
        self.object_joints.update(joints)
        self.joints_received = True        # also a scene without moving joints (pick_place)
        stamp = self._stamp(msg)
        if self.measuring:
            self.sim_span = (self.sim_span[0] if self.sim_span else stamp, stamp)
        if self._judging():
            self.episode.joints(stamp, self.object_joints)

    def _on_ee_pose(self, msg) -> None:
        from physint_msgs_py.convert import se3_from_pose_msg
        try:
            world_M_ee = se3_from_pose_msg(msg.pose)
        except ValueError:
            return
        self.episode.hand(self._stamp(msg), world_M_ee)

    def _on_object_pose(self, name: str, msg) -> None:
        from physint_msgs_py.convert import se3_from_pose_msg
        try:
            self.roots[name] = se3_from_pose_msg(msg.pose)
        except ValueError:
            return
        stamp = self._stamp(msg)
        if self._judging():
            self.episode.body(stamp, name, self.roots[name])

    def _on_grasp_link(self, msg) -> None:
        from physint_msgs_py.convert import se3_from_pose_msg
        try:
            self.hMg = se3_from_pose_msg(msg.pose)
        except ValueError:
            pass

    def _on_twist(self, channel: str) -> None:
        if self.measuring:
            self.twist_times[channel].append(time.monotonic())

    def _on_wrench(self, msg) -> None:
        from physint_msgs_py.convert import wrench_from_msg
        self.wrench_received = True
        try:
            wrench = wrench_from_msg(msg.wrench)
        except ValueError:
            return
        stamp = self._stamp(msg)
        if self._judging() and self.hMg is not None:
            self.episode.wrench(stamp, wrench, self.hMg)

    # --- phases of the run ------------------------------------------------------------------
    def _start_children(self) -> None:
        env = localhost_env(dict(os.environ), self.domain_id)
        env['PYTHONUNBUFFERED'] = '1'
        extra = parse_sets(self.args.set)
        for name in NODES:
            argv = node_argv(name, self.scenario, self.args, extra)
            self.children.append(procs.start(name, argv, env, self.log_dir))
        log(f'started {", ".join(f"{c.name} ({c.pid})" for c in self.children)}; domain '
            f'{self.domain_id}; logs in {self.log_dir}')

    def _dead_child(self) -> procs.Child | None:
        return next((c for c in self.children if not c.alive()), None)

    def _graph_missing(self) -> list[str]:
        from physint_ros.nodes.common import topic  # noqa: F401  (names below are absolute)
        node = self.node
        missing = []
        names = set(node.get_node_names())
        missing += [f'node {n}' for n in NODES if n not in names]
        if not self.models_received:
            missing.append('latched objects/models')
        if not self.joints_received or self.emulator_status is None:
            missing.append('emulator streams (sim/object_joints, emulator/status)')
        if not self.wrench_received:
            missing.append('ft/wrench_compensated')
        if self.request_pub.get_subscription_count() < 1:
            missing.append('planner on task_request')
        if self.spec_pub.get_subscription_count() < 1:
            missing.append('planner on task_spec')
        plan_subs = {i.node_name for i in node.get_subscriptions_info_by_topic('/physint/plan')}
        missing += [f'{n} on plan' for n in ('grasp_controller', 'task_controller')
                    if n not in plan_subs]
        return missing

    def _wait_graph(self) -> str | None:
        """None when ready, else the reason it is not."""
        deadline = time.monotonic() + self.args.startup_timeout
        while True:
            self.spin(0.1)
            if self.interrupted:
                return 'interrupted while waiting for the graph'
            dead = self._dead_child()
            if dead is not None:
                return f'{dead.name} exited with status {dead.returncode} during start-up'
            missing = self._graph_missing()
            if not missing:
                log(f'graph ready after {self.now():.1f} s')
                return None
            if time.monotonic() > deadline:
                return (f'graph not ready after {self.args.startup_timeout:g} s: missing '
                        f'{"; ".join(missing)}')

    def _send(self, step, index: int) -> None:
        from physint_msgs_py.records import PhysicalInteractionTask
        from std_msgs.msg import String
        self.request_id = f'{self.scenario.name}-{os.getpid()}-{index}'
        step.request_id = self.request_id
        self.plan, self.task_status, self.grasp_status = None, None, None
        self.planner_error = None
        if isinstance(step, PhysicalInteractionTask):
            # through the planner: the same whole-task check as every planned task
            self.spec_pub.publish(String(data=step.to_json()))
            log(f'sent hand-written task {self.request_id}: {step.object}/{step.part}')
        else:
            self.request_pub.publish(String(data=step.to_json()))
            log(f'sent request {self.request_id}: {step.object}/{step.part} {step.action}')

    def _follow(self, step, index: int, deadline: float) -> tuple[str, str]:
        """(phase, reason) of one step: done, failed, or failed on a timeout."""
        self._send(step, index)
        sent = time.monotonic()
        while True:
            self.spin(0.05)
            if self.interrupted:
                return 'failed', 'interrupted'
            dead = self._dead_child()
            if dead is not None:
                return 'failed', f'{dead.name} exited with status {dead.returncode}'
            if self.planner_error is not None:
                return 'failed', f'planning failed: {self.planner_error}'
            if self.plan is None and time.monotonic() - sent > REPLAN_AFTER_S:
                log('no plan yet: sending the request again')
                self._send(step, index)
                sent = time.monotonic()
            emu = self.emulator_status or {}
            if emu.get('stopped'):
                return 'failed', f'emulator safety stop: {emu.get("reason", "")}'
            if self.grasp_status is not None and self.grasp_status.phase == 'failed':
                return 'failed', f'grasp failed: {self.grasp_status.reason}'
            if self.task_status is not None and self.task_status.phase in ('done', 'failed'):
                return self.task_status.phase, self.task_status.reason
            sim_elapsed = self.sim_span[1] - self.sim_span[0] if self.sim_span else 0.0
            if (not self.args.wall_clock and sim_elapsed > self.timeout) or \
                    time.monotonic() > deadline:
                phase = self.task_status.phase if self.task_status else 'planning'
                clock = 'wall' if self.args.wall_clock or sim_elapsed <= self.timeout \
                    else 'simulated'
                return 'failed', f'timeout after {self.timeout:g} s {clock} (phase {phase})'

    def execute(self) -> dict:
        old = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        reason, phase = '', 'failed'
        shutdown: dict[str, str] = {}
        record_counts = None
        try:
            self._start_children()
            self._make_node()
            reason = self._wait_graph()
            if reason is None:
                # the trial starts here: the ground truth it is judged from
                self.begun = {'t': self.sim_t, 'joints': dict(self.object_joints),
                              'roots': dict(self.roots)}
                self.request_t = self.now()
                self.request_sim_t = self.sim_t
                self.measuring = True
                # the scenario's timeout counts on the graph's clock (simulated seconds by
                # default); the wall deadline only guards against a stalled emulator
                rtf = self.args.rtf if self.args.rtf else 1.0
                deadline = time.monotonic() + (self.timeout if self.args.wall_clock else
                                               2.0 * self.timeout / rtf + 10.0)
                for i, step in enumerate(self.scenario.steps()):
                    phase, reason = self._follow(step, i, deadline)
                    if phase != 'done':
                        break
                self.end_t = self.now()
                self.episode.end(self.sim_t if self.sim_t is not None else 0.0, phase, reason)
                if not self.interrupted:
                    self._settle()
                self.measuring = False
        except Exception as err:  # noqa: BLE001 - report, then still stop the children
            reason = f'orchestrator error: {type(err).__name__}: {err}'
            log(reason)
        finally:
            if getattr(self, 'recorder', None) is not None:
                record_counts = self.recorder.close()
            shutdown = procs.stop_all(self.children)
            for s, handler in old.items():
                signal.signal(s, handler)
            if getattr(self, 'node', None) is not None:
                import rclpy
                self.executor.shutdown()
                self.node.destroy_node()
                rclpy.try_shutdown()
        if phase != 'done' or self.interrupted:
            for child in self.children:
                if child.returncode not in (0, None) or reason and child.name in reason:
                    log(f'--- {child.name} log tail ---\n{child.log_tail()}')
        return self._summary(phase, reason or '', shutdown, record_counts)

    def _settle(self) -> None:
        """Keep measuring until the episode has settled on the graph's clock (an overshoot
        after the stop counts; a lift's hold), with a wall guard for a stalled emulator."""
        rtf = self.args.rtf if self.args.rtf else 1.0
        guard = time.monotonic() + self.episode.settle_s / rtf + 5.0
        while not self.episode.finished(self.sim_t or 0.0) and time.monotonic() < guard \
                and not self.interrupted:
            self.spin(0.05)

    # --- summary ----------------------------------------------------------------------------
    def _summary(self, phase: str, reason: str, shutdown: dict, record_counts) -> dict:
        sc = self.scenario
        episode = self.episode
        episode.end(self.sim_t or 0.0, phase, reason)
        judged = episode.result(self.force_cap)
        if self.interrupted:
            judged['success'] = False
        marks = sorted(self.phase_marks)
        durations: dict[str, float] = {}
        if self.plan_received_t is not None and self.request_t is not None:
            durations['planning_wall'] = round(self.plan_received_t - self.request_t, 4)
        durations.update(judged['phase_durations_s'])
        rates_wall = {c: round(rate_hz(t), 1) for c, t in self.twist_times.items()}
        rates = dict(rates_wall)
        if not self.args.wall_clock and self.sim_span and \
                self.sim_span[1] - self.sim_span[0] > 0.5:
            span = self.sim_span[1] - self.sim_span[0]   # per second of simulated time
            rates = {c: round(len(t) / span, 1) for c, t in self.twist_times.items()}
        emu = self.emulator_status or {}
        end_wall = getattr(self, 'end_t', self.now()) - (self.request_t or 0.0)
        summary = {
            **judged,
            'scenario': sc.name,
            'phase_durations_s': durations,
            'duration_wall_s': round(end_wall, 3) if self.request_t is not None else None,
            'control_rate_hz': min(rates.values()) if all(rates.values()) else 0.0,
            'control_rates_hz': rates,
            'control_rates_wall_hz': rates_wall,
            'clock': 'wall' if self.args.wall_clock else 'sim',
            'emulator': {k: emu.get(k) for k in ('real_time_factor', 'step_ms', 'stopped',
                                                  'reason', 'lag_s')},
            'domain_id': self.domain_id,
            'log_dir': str(self.log_dir),
            'plot': None,
            'record': None,
            'shutdown': shutdown,
            'children': {c.name: c.pid for c in self.children},
        }
        series = summary.pop('series')
        if self.args.plot:
            try:
                fc = sc.success.force_cap
                plot_profile(series, self.args.plot,
                             f'{sc.name}: {"success" if summary["success"] else "failure"}',
                             self.force_cap, fc.max_overshoot if fc else 0.2, marks)
                summary['plot'] = str(self.args.plot)
            except Exception as err:  # noqa: BLE001 - the summary still goes out
                log(f'plot failed: {err}')
        if record_counts is not None:
            summary['record'] = {'path': str(self.args.record),
                                 'messages': sum(record_counts.values()),
                                 'topics': len(record_counts)}
        return summary


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        scenario = load_scenario(args.scenario)
        parse_sets(args.set)
    except (ScenarioError, ValueError) as err:
        print(f'error: {err}', file=sys.stderr)
        return 2
    if args.timeout is not None and not (math.isfinite(args.timeout) and args.timeout > 0):
        print(f'error: --timeout must be > 0, got {args.timeout}', file=sys.stderr)
        return 2
    if args.rtf is not None and not (math.isfinite(args.rtf) and args.rtf > 0):
        print(f'error: --rtf must be > 0, got {args.rtf}', file=sys.stderr)
        return 2
    if args.rtf is not None and args.rtf != 1.0 and args.wall_clock:
        print('error: --rtf other than 1 needs simulation time (drop --wall-clock)',
              file=sys.stderr)
        return 2
    try:
        args.episode = Episode(scenario, seed=args.seed, rotation_deg=args.rotation_deg,
                               translation_m=args.translation_m, exact=args.exact,
                               sensor_set=args.sensor_set, timeout_s=args.timeout)
    except ValueError as err:
        print(f'error: {err}', file=sys.stderr)
        return 2
    domain_id = args.domain_id if args.domain_id is not None else default_domain_id()
    localhost_env(os.environ, domain_id)     # this process too, before rclpy is loaded
    run = Run(scenario, args, domain_id)
    summary = run.execute()
    print(json.dumps(summary), flush=True)
    if run.interrupted:
        return 130
    return 0 if summary['success'] else 1


if __name__ == '__main__':
    raise SystemExit(main())
