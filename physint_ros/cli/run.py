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
from physint_ros.core.scenario import load_scenario, Scenario, ScenarioError, success_checks
from physint_ros.dds import localhost_env
from physint_ros import procs
from physint_ros.resources import config_dir

NODES = ('mujoco_emulator', 'object_model_server', 'interaction_planner', 'grasp_controller',
         'task_controller')
SETTLE_S = 0.5          # keep measuring after the end: an overshoot after the stop counts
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
    if name == 'mujoco_emulator' and args.seed is not None:
        params.append(f'seed:={args.seed}')
    if name == 'mujoco_emulator' and getattr(args, 'rtf', None) is not None:
        params.append(f'real_time_factor:={float(args.rtf)}')
    if name == 'object_model_server':
        if args.rotation_deg is not None:
            params.append(f'rotation_error_deg:={float(args.rotation_deg)}')
        if args.translation_m is not None:
            params.append(f'translation_error_m:={float(args.translation_m)}')
        if args.seed is not None:
            params.append(f'seed:={args.seed}')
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
@dataclass
class Series:
    """Time series of the interaction for the plot and the peaks (wall s since start)."""

    t: list[float] = field(default_factory=list)
    f_task: list[float] = field(default_factory=list)
    f_lateral: list[float] = field(default_factory=list)
    m_hand: list[tuple[float, float, float]] = field(default_factory=list)
    joint_t: list[float] = field(default_factory=list)
    joint_q: list[float] = field(default_factory=list)


def rate_hz(times: list[float]) -> float:
    """Average rate of arrival times (s): (n - 1) / span; 0 with fewer than two."""
    if len(times) < 2 or times[-1] <= times[0]:
        return 0.0
    return (len(times) - 1) / (times[-1] - times[0])


def plot_profile(series: Series, path: Path, title: str, force_cap: float | None,
                 overshoot: float, phase_marks: list[tuple[float, str]]) -> None:
    """Force along the task axis and torques about the hand axes against time (000 Fig. 6
    style), with the joint travel below; written with matplotlib's Agg backend."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np

    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True,
                             gridspec_kw={'height_ratios': [3, 2, 1.4]})
    ax_f, ax_m, ax_q = axes
    t = np.asarray(series.t)
    if t.size:
        ax_f.plot(t, series.f_task, label='force along the task axis (hand on object)',
                  color='tab:blue')
        ax_f.plot(t, series.f_lateral, label='|force| across the task axis', color='tab:gray',
                  lw=0.8)
        m = np.asarray(series.m_hand)
        for k, (axis, color) in enumerate(zip('xyz', ('tab:red', 'tab:green', 'tab:purple'))):
            ax_m.plot(t, m[:, k], label=f'torque about hand {axis}', color=color, lw=0.9)
    if force_cap:
        ax_f.axhline(force_cap, color='tab:orange', ls='--', lw=1, label=f'cap {force_cap:g} N')
        ax_f.axhline(force_cap * (1 + overshoot), color='tab:red', ls=':', lw=1,
                     label=f'cap + {overshoot:.0%}')
    if series.joint_t:
        ax_q.plot(series.joint_t, series.joint_q, color='k', lw=1)
    for ax in axes:
        for t_mark, name in phase_marks:
            ax.axvline(t_mark, color='0.75', lw=0.8)
    for t_mark, name in phase_marks:
        ax_f.annotate(name, (t_mark, 1.0), xycoords=('data', 'axes fraction'), fontsize=7,
                      rotation=90, va='top', ha='right', color='0.4')
    ax_f.set_ylabel('force (N)')
    ax_m.set_ylabel('torque (N·m)')
    ax_q.set_ylabel('joint travel\n(rad or m)')
    ax_q.set_xlabel('wall time since the request (s)')
    for ax in (ax_f, ax_m):
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc='upper left', fontsize=8)
    ax_f.set_title(title)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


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
        self.object_poses: dict[str, Any] = {}
        self.world_M_ee = None                  # ee_pose (emulator), for the lift judge
        self.lift_judge = None                  # core.scenario.LiftJudge, from the first pose
        self.wrench_received = False
        self.hMg = None
        self.twist_times = {'grasp': [], 'task': []}
        self.measuring = False
        self.interacting_since: float | None = None
        self.phase_marks: list[tuple[float, str]] = []
        self.series = Series()
        self.peaks = {'force': 0.0, 'free': 0.0, 'constrained': 0.0, 'torque': 0.0}
        self.request_t: float | None = None
        self.q0: float | None = None
        self.travel_max = 0.0
        self.task_core = None
        self.h_M_s = None
        self.request_id = ''
        self.sim_span: tuple[float, float] | None = None   # emulator stamps while measuring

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
        goal = self.scenario.success.pose_goal
        if goal is not None:
            node.create_subscription(PoseStamped, topic(f'sim/objects/{goal.object}/pose'),
                                     lambda m: self._on_object_pose(goal.object, m),
                                     QOS_SENSOR)
        lift = self.scenario.success.lift
        if lift is not None:       # ground truth of the lifted body and the emulator's flange
            node.create_subscription(PoseStamped, topic(f'sim/objects/{lift.object}/pose'),
                                     self._on_lift_pose, QOS_SENSOR)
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
        self.task_core = TaskController(plan, hand.ft_sensor)   # for its frames only
        self.h_M_s = plan.hand_frame.to_se3().actInv(hand.ft_sensor)
        self.hMg = plan.HMG_star.to_se3()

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
            self.phase_marks.append((self.now() - (self.request_t or 0.0), status.phase))
            if status.phase == 'interacting' and self.interacting_since is None:
                self.interacting_since = self.now()
            log(f'task: {status.phase}' + (f' ({status.reason})' if status.reason else ''))
        self.task_status = status

    def _on_grasp_status(self, msg) -> None:
        status = self._decode_status(msg)
        if status is not None and status.request_id == self.request_id:
            if self.grasp_status is None or status.phase != self.grasp_status.phase:
                log(f'grasp: {status.phase}' + (f' ({status.reason})' if status.reason else ''))
            self.grasp_status = status

    def _on_emulator_status(self, msg) -> None:
        try:
            self.emulator_status = json.loads(msg.data)
        except json.JSONDecodeError:
            pass

    def _on_joints(self, msg) -> None:
        from physint_ros.nodes.common import joint_positions
        try:
            self.object_joints.update(joint_positions(msg))
        except ValueError:
            return
        self.joints_received = True        # also a scene without moving joints (pick_place)
        if self.measuring:
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            self.sim_span = (self.sim_span[0] if self.sim_span else stamp, stamp)
        joint = self.scenario.success.joint
        if joint and joint in self.object_joints and self.measuring and self.q0 is not None:
            q = self.object_joints[joint]
            self.travel_max = max(self.travel_max, abs(q - self.q0))
            self.series.joint_t.append(self.now() - self.request_t)
            self.series.joint_q.append(q - self.q0)

    def _on_ee_pose(self, msg) -> None:
        from physint_msgs_py.convert import se3_from_pose_msg
        try:
            self.world_M_ee = se3_from_pose_msg(msg.pose)
        except ValueError:
            pass

    def _on_lift_pose(self, msg) -> None:
        """Feed the lift judge (core.scenario.LiftJudge, the lockstep's judge): started
        from the first ground-truth pose after the request, then every sample with the
        hand frame (ee_pose · EMH of the plan) and whether the task reported done."""
        from physint_msgs_py.convert import se3_from_pose_msg
        from physint_ros.core.scenario import LiftJudge
        try:
            world_M_o = se3_from_pose_msg(msg.pose)
        except ValueError:
            return
        if not self.measuring:
            return
        if self.lift_judge is None:
            self.lift_judge = LiftJudge(self.scenario.success.lift, world_M_o)
        if self.world_M_ee is None or self.plan is None:
            return
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        done = self.task_status is not None and self.task_status.phase == 'done'
        self.lift_judge.observe(stamp, world_M_o, self.world_M_ee * self.plan.hand_frame.to_se3(),
                                done)

    def _on_object_pose(self, name: str, msg) -> None:
        from physint_msgs_py.convert import se3_from_pose_msg
        try:
            self.object_poses[name] = se3_from_pose_msg(msg.pose)
        except ValueError:
            pass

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
        import numpy as np
        from physint_msgs_py.convert import wrench_from_msg
        self.wrench_received = True
        if not self.measuring or self.interacting_since is None or self.task_core is None:
            return
        try:
            wrench = wrench_from_msg(msg.wrench)
        except ValueError:
            return
        task = self.task_core
        f_t = task.hand_on_object_in_task(wrench, self.hMg)
        f_free = float(f_t[:3] @ task.dir_t) if task.kind != 'angular' else 0.0
        f_lat = float(np.linalg.norm(f_t[:3] - f_free * task.dir_t))
        w_hand = -(self.h_M_s.dualAction @ wrench)          # hand on object, at H, H axes
        p = self.peaks
        p['force'] = max(p['force'], float(np.linalg.norm(f_t[:3])))
        p['free'] = max(p['free'], f_free)
        p['constrained'] = max(p['constrained'], f_lat)
        p['torque'] = max(p['torque'], float(np.linalg.norm(w_hand[3:])))
        s = self.series
        s.t.append(self.now() - self.request_t)
        s.f_task.append(f_free)
        s.f_lateral.append(f_lat)
        s.m_hand.append(tuple(float(v) for v in w_hand[3:]))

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
                joint = self.scenario.success.joint
                self.q0 = self.object_joints.get(joint) if joint else None
                self.request_t = self.now()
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
                if not self.interrupted:
                    self.spin(self._settle_s())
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

    def _settle_s(self) -> float:
        """Measuring time after the end: SETTLE_S, or a lift's hold (simulated seconds at
        the run's real-time factor, plus a margin for the last messages)."""
        lift = self.scenario.success.lift
        if lift is None:
            return SETTLE_S
        rtf = self.args.rtf if self.args.rtf else 1.0
        return max(SETTLE_S, lift.hold_s / rtf + 1.0)

    # --- summary ----------------------------------------------------------------------------
    def _summary(self, phase: str, reason: str, shutdown: dict, record_counts) -> dict:
        sc = self.scenario
        joint = sc.success.joint
        q_end = self.object_joints.get(joint) if joint else None
        travel_final = abs(q_end - self.q0) if joint and q_end is not None and \
            self.q0 is not None else None
        cap = self.task_core.force_cap if self.task_core is not None else None
        checks = success_checks(sc.success, task_done=phase == 'done',
                                joint_travel=self.travel_max if self.q0 is not None else None,
                                peak_force_along_task=self.peaks['free'], force_cap=cap,
                                world_M_object_final=self.object_poses.get(
                                    sc.success.pose_goal.object) if sc.success.pose_goal
                                else None)
        lift_figures = {}
        if sc.success.lift is not None:
            judge = self.lift_judge
            if judge is None:
                checks.update({'lift_height': False, 'lift_held': False,
                               'lift_no_slip': False})
            else:
                checks.update(judge.checks())
                lift_figures = judge.summary()
        success = phase == 'done' and all(checks.values()) and not self.interrupted
        if phase == 'done' and not success and not self.interrupted:
            failed = [k for k, v in checks.items() if not v]
            reason = f'{reason}; but not met: {", ".join(failed)}'
        marks = sorted(self.phase_marks)
        durations: dict[str, float] = {}
        if self.plan_received_t is not None and self.request_t is not None:
            durations['planning'] = round(self.plan_received_t - self.request_t, 4)
        end_rel = (getattr(self, 'end_t', self.now()) - (self.request_t or 0.0))
        for k, (t_mark, name) in enumerate(marks):
            if name in ('done', 'failed', 'idle'):
                continue
            t_next = marks[k + 1][0] if k + 1 < len(marks) else end_rel
            durations[name] = round(durations.get(name, 0.0) + t_next - t_mark, 4)
        rates_wall = {c: round(rate_hz(t), 1) for c, t in self.twist_times.items()}
        rates = dict(rates_wall)
        if not self.args.wall_clock and self.sim_span and \
                self.sim_span[1] - self.sim_span[0] > 0.5:
            span = self.sim_span[1] - self.sim_span[0]   # per second of simulated time
            rates = {c: round(len(t) / span, 1) for c, t in self.twist_times.items()}
        emu = self.emulator_status or {}
        summary = {
            'success': bool(success),
            'reason': reason,
            'scenario': sc.name,
            'checks': checks,
            'final_phase': phase,
            'duration_s': round(end_rel, 3) if self.request_t is not None else None,
            'duration_sim_s': round(self.sim_span[1] - self.sim_span[0], 3)
            if self.sim_span and not self.args.wall_clock else None,
            'phase_durations_s': durations,
            **lift_figures,
            'force_cap_N': cap,
            'peak_force_N': round(self.peaks['force'], 3),
            'peak_force_free_N': round(self.peaks['free'], 3),
            'peak_force_constrained_N': round(self.peaks['constrained'], 3),
            'peak_torque_hand_Nm': round(self.peaks['torque'], 4),
            'object_joint': joint,
            'object_travel': round(self.travel_max, 4) if self.q0 is not None else None,
            'object_travel_final': round(travel_final, 4) if travel_final is not None
            else None,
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
        goal = sc.success.pose_goal
        if goal is not None:
            import numpy as np
            import pinocchio as pin
            final = self.object_poses.get(goal.object)
            error = goal.world_M_goal.actInv(final) if final is not None else None
            summary['placement_error_m'] = None if error is None else \
                round(float(np.linalg.norm(error.translation)), 5)
            summary['placement_error_deg'] = None if error is None else \
                round(math.degrees(float(np.linalg.norm(pin.log3(error.rotation)))), 3)
        if self.args.plot:
            try:
                fc = sc.success.force_cap
                plot_profile(self.series, self.args.plot,
                             f'{sc.name}: {"success" if success else "failure"}', cap,
                             fc.max_overshoot if fc else 0.2, marks)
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
