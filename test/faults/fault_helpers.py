"""Fault injection helpers shared by test/faults/ and bench/fault_bench.py: a probe node
that plays the missing nodes of a partial graph (the emulator, a controller), garbage
messages for every input topic, /diagnostics and parameter access, all through DDS with
deadlines (ros_helpers.Graph).

Nothing here sleeps without a deadline; every wait is `Graph.wait_for`.
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
import numpy as np
import pinocchio as pin
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import String

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))   # test/: ros_helpers

from physint_msgs_py.convert import pose_stamped_msg, wrench_stamped_msg  # noqa: E402
from physint_msgs_py.records import TaskStatus  # noqa: E402
from physint_ros.core.planner import plan as make_plan  # noqa: E402
from physint_ros.core.scenario import load_scenario  # noqa: E402
from physint_ros.nodes.common import (QOS_COMMAND, QOS_LATCHED, QOS_SENSOR,  # noqa: E402
                                      QOS_STATE, QOS_STATUS)
from physint_ros.nodes.viz import QOS_DIAGNOSTICS  # noqa: E402
from ros_helpers import cli_env, file_domain, Graph, node_processes, Nodes  # noqa: E402, F401

#: every test file of test/faults runs on one of these (the brief's range 50-58); the files
#: of one pytest process run one after the other, so they share it
DOMAIN = file_domain(50, 9)
START_S = 40.0          # a node process is up (imports, discovery) within this
SLACK_S = 0.3           # DDS delivery and the probe's own scheduling on 2 shared cores
HAND_JOINTS = ('spread', 'f1_prox', 'f1_dist', 'f2_prox', 'f2_dist', 'f3_prox', 'f3_dist')
FINGERS = ('f1', 'f2', 'f3')


class Inbox:
    """Messages of one topic in arrival order, with the probe's monotonic receipt time;
    with `source_times`, `times` are the publishers' wall clock instead (the DDS source
    timestamp, s since the epoch): a busy probe that lags behind the graph then still
    measures when things happened."""

    def __init__(self, graph: Graph, msg_type, name: str, qos, source_times: bool = False):
        self.items: list = []
        self.times: list[float] = []
        self.sub = graph.node.create_subscription(
            msg_type, name, self._on_info if source_times else self._on, qos)

    def _on(self, msg) -> None:
        self.items.append(msg)
        self.times.append(time.monotonic())

    def _on_info(self, msg, info) -> None:
        self.items.append(msg)
        self.times.append(info['source_timestamp'] * 1e-9)

    def since(self, t: float) -> list:
        return [m for m, r in zip(self.items, self.times) if r >= t]


def twist_values(msg: TwistStamped) -> list[float]:
    v = msg.twist
    return [v.linear.x, v.linear.y, v.linear.z, v.angular.x, v.angular.y, v.angular.z]


def is_zero(msg: TwistStamped) -> bool:
    return all(x == 0.0 for x in twist_values(msg))


def first_zero_after(inbox: Inbox, t_cut: float) -> float | None:
    """Seconds from `t_cut` (monotonic) to the start of the run of zero twists that every
    twist received since belongs to (the arm stopped and stayed stopped); None when the
    last twist received is not zero or none came after `t_cut`."""
    items = [(r, m) for m, r in zip(inbox.items, inbox.times) if r >= t_cut]
    if not items or not is_zero(items[-1][1]):
        return None
    k = len(items) - 1
    while k > 0 and is_zero(items[k - 1][1]):
        k -= 1
    return items[k][0] - t_cut


# --- /diagnostics -----------------------------------------------------------------------------
class Diagnostics:
    def __init__(self, graph: Graph):
        self.arrays: list[DiagnosticArray] = []
        graph.node.create_subscription(DiagnosticArray, '/diagnostics', self.arrays.append,
                                       QOS_DIAGNOSTICS)

    def latest(self, name: str) -> tuple[object, dict[str, str]]:
        for array in reversed(self.arrays):
            for status in array.status:
                if status.name == name:
                    return status, {kv.key: kv.value for kv in status.values}
        return None, {}

    def dropped(self, node: str) -> dict[str, int]:
        """{topic: dropped count} of `<node>: dropped messages`."""
        _, values = self.latest(f'{node}: dropped messages')
        return {k[len('dropped '):]: int(v) for k, v in values.items()
                if k.startswith('dropped ')}


# --- parameters -------------------------------------------------------------------------------
def parameter_value(value) -> ParameterValue:
    if isinstance(value, bool):
        return ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=value)
    if isinstance(value, int):
        return ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=value)
    if isinstance(value, float):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
    if isinstance(value, str):
        return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
    if isinstance(value, list) and all(isinstance(v, str) for v in value):
        return ParameterValue(type=ParameterType.PARAMETER_STRING_ARRAY,
                              string_array_value=value)
    raise TypeError(f'parameter value {value!r}')


def set_parameter(graph: Graph, node: str, name: str, value, timeout: float = 15.0):
    """SetParameters on `/<node>/set_parameters`: the SetParametersResult."""
    clients = graph.__dict__.setdefault('param_clients', {})
    client = clients.get(node)
    if client is None:
        client = clients[node] = graph.node.create_client(SetParameters,
                                                          f'/{node}/set_parameters')
    if not client.wait_for_service(timeout_sec=START_S):
        raise TimeoutError(f'/{node}/set_parameters not available')
    future = client.call_async(SetParameters.Request(
        parameters=[Parameter(name=name, value=parameter_value(value))]))
    if not graph.wait_for(future.done, timeout):
        raise TimeoutError(f'/{node}/set_parameters {name} did not answer')
    return future.result().results[0]


# --- what the missing nodes publish -----------------------------------------------------------
def ee_pose_msg(world_M_ee: pin.SE3, t: float, frame: str = 'world') -> PoseStamped:
    return pose_stamped_msg(world_M_ee, frame, t)


def raw_wrench_msg(wrench, t: float, frame: str = 'ft_sensor') -> WrenchStamped:
    return wrench_stamped_msg(np.asarray(wrench, dtype=float), frame, t)


def tactile_msg(finger: str, pressure: np.ndarray | None = None,
                frame: str | None = None) -> Image:
    img = np.zeros((8, 5), dtype='<f4') if pressure is None else \
        np.asarray(pressure, dtype='<f4')
    msg = Image(height=img.shape[0], width=img.shape[1], encoding='32FC1', is_bigendian=0,
                step=img.shape[1] * 4, data=img.tobytes())
    msg.header.frame_id = f'{finger}_pad' if frame is None else frame
    return msg


def joint_state(names, positions) -> JointState:
    msg = JointState()
    msg.name = list(names)
    msg.position = [float(v) for v in positions]
    return msg


def bad_pose(kind: str, frame: str = 'world') -> PoseStamped:
    """A PoseStamped that every consumer must drop: `nan`, `quat` (norm 2), `zero_quat` or
    `frame` (frame_id 'camera')."""
    msg = PoseStamped()
    msg.header.frame_id = 'camera' if kind == 'frame' else frame
    msg.pose.position.x = math.nan if kind == 'nan' else 0.4
    q = msg.pose.orientation
    q.x, q.y, q.z, q.w = {'quat': (0.0, 0.0, 0.0, 2.0), 'zero_quat': (0.0, 0.0, 0.0, 0.0)
                          }.get(kind, (0.0, 0.0, 0.0, 1.0))
    return msg


def bad_wrench(kind: str, frame: str = 'ft_sensor') -> WrenchStamped:
    """A WrenchStamped to drop: `nan`, `inf`, `range` (1000 N: beyond the F/T's range) or
    `frame` (frame_id 'world')."""
    values = {'nan': [math.nan, 0, 0, 0, 0, 0], 'inf': [0, 0, 0, 0, math.inf, 0],
              'range': [0, 0, 1000.0, 0, 0, 0]}.get(kind, [0.0] * 6)
    msg = WrenchStamped()
    msg.header.frame_id = 'world' if kind == 'frame' else frame
    f, m = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z, m.x, m.y, m.z = (float(v) for v in values)
    return msg


def bad_tactile(kind: str, finger: str = 'f1') -> Image:
    """An Image to drop: `size` (4x4), `encoding` (mono8), `nan`, `frame` ('f2_pad' on f1)."""
    if kind == 'size':
        return tactile_msg(finger, np.zeros((4, 4)))
    if kind == 'nan':
        return tactile_msg(finger, np.full((8, 5), np.nan))
    if kind == 'frame':
        return tactile_msg(finger, frame='camera')
    msg = tactile_msg(finger)
    msg.encoding = 'mono8'
    return msg


def bad_twist(kind: str) -> TwistStamped:
    """A TwistStamped to drop: `nan`, `frame` ('camera'), `fast` (5 m/s)."""
    msg = TwistStamped()
    msg.header.frame_id = 'camera' if kind == 'frame' else 'ee'
    msg.twist.linear.x = math.nan if kind == 'nan' else 5.0 if kind == 'fast' else 0.0
    return msg


def bad_joint_states(kind: str, names=HAND_JOINTS) -> JointState:
    """A JointState to drop: `sizes` (7 names, 3 positions), `nan`, `repeat` (a name
    twice)."""
    msg = JointState()
    if kind == 'sizes':
        msg.name, msg.position = list(names), [0.0, 0.0, 0.0]
    elif kind == 'nan':
        msg.name, msg.position = list(names), [math.nan] * len(names)
    else:
        msg.name, msg.position = [names[0], names[0]], [0.0, 0.1]
    return msg


GARBAGE_JSON = ('{"version": 1, "phase": ', 'null', '[1, 2, 3]', '{"version": 999}',
                'not json at all')


def garbage_strings() -> list[String]:
    return [String(data=text) for text in GARBAGE_JSON]


# --- processes --------------------------------------------------------------------------------
def kill_node(domain: int, node: str, sig: int = signal.SIGKILL) -> int:
    """Send `sig` to the node process `physint_ros.nodes.<node>` on `domain`; its pid."""
    for pid, cmdline in node_processes(domain):
        if f'physint_ros.nodes.{node} ' in cmdline + ' ':
            os.kill(pid, sig)
            return pid
    raise LookupError(f'no {node} process on domain {domain}')


class Feeder:
    """Streams played by the probe at their rates (Hz) from one timer: `streams[name] =
    (publisher, rate_hz, make)` with `make(t)` the message at wall time t; `on` names the
    streams being sent (take one out to silence it)."""

    def __init__(self, graph: Graph, period_s: float = 0.005):
        self.graph = graph
        self.streams: dict[str, tuple] = {}
        self.on: set[str] = set()
        self.last: dict[str, float] = {}       # wall time of each stream's last message
        self.last_mono: dict[str, float] = {}  # ... on the monotonic clock
        self.timer = graph.node.create_timer(period_s, self._tick)

    def add(self, name: str, publisher, rate_hz: float, make) -> None:
        self.streams[name] = (publisher, rate_hz, make)
        self.on.add(name)

    def _tick(self) -> None:
        t = time.time()
        for name in list(self.on):
            pub, rate, make = self.streams[name]
            if t - self.last.get(name, -1e9) >= 1.0 / rate - 1e-4:
                self.last[name] = t
                self.last_mono[name] = time.monotonic()
                pub.publish(make(t))

    def cancel(self) -> None:
        self.timer.cancel()
        self.graph.node.destroy_timer(self.timer)


# --- the controllers alone: probes playing the rest of the graph ------------------------------
RATE_HZ = 200.0
WRENCH_TIMEOUT_S, LINK_TIMEOUT_S, STATUS_TIMEOUT_S, POSE_TIMEOUT_S = 0.05, 0.1, 0.3, 0.05
OBJECT_TIMEOUT_S = 0.3
LOSS_S = 0.5
WORLD_M_EE = pin.SE3(pin.rpy.rpyToMatrix(np.pi, 0, 0), np.array([0.4, 0.0, 1.0]))
OBJECT_POSE = '/physint/objects/office_door/pose'


def door_plan(request_id: str):
    scenario = load_scenario('door_handle_turn')
    request = scenario.steps()[0]
    request.request_id = request_id
    return make_plan(scenario.object('office_door').model, request)


def statuses_of(g, request_id: str) -> list[TaskStatus]:
    """The node's TaskStatus records about `request_id`, in arrival order."""
    out = []
    for msg in g.status.items:
        try:
            s = TaskStatus.from_json(msg.data)
        except ValueError:
            continue
        if s.request_id == request_id:
            out.append(s)
    return out


def start_door_plan(g, request_id: str, phase: str) -> None:
    """Every stream on, a new door plan, and wait until the node is in `phase` with a
    non-zero twist."""
    g.feed.on = set(g.feed.streams)
    g.wrench = np.zeros(6)
    g.request_id = request_id
    assert g.wait_for(lambda: g.plan_pub.get_subscription_count() >= 1, START_S)
    if hasattr(g, 'grasp_phase'):       # the task probe plays the grasp controller:
        g.grasp_phase = 'grasping'      # grasping first (a task controller that first
    #                                     sees `interacting` resumes a task mid-way)
    g.plan_pub.publish(String(data=door_plan(request_id).to_json()))
    if hasattr(g, 'grasp_phase'):
        assert g.wait_for(lambda: any(s.phase == 'grasping'
                                      for s in statuses_of(g, request_id)), START_S)
        g.grasp_phase = 'interacting'
    t0 = time.monotonic()
    assert g.wait_for(lambda: any(s.phase == phase for s in statuses_of(g, request_id))
                      and any(any(twist_values(m)) for m in g.twists.since(t0)), START_S), \
        [(s.phase, s.reason) for s in statuses_of(g, request_id)[-3:]]


def close_probe(g) -> dict[str, str]:
    """Stop the probe's feed and node, then the node processes: how each ended."""
    g.feed.cancel()
    g.close()
    return g.nodes.stop()


def task_probe(log_dir: Path, domain: int = DOMAIN, rate_hz: float = RATE_HZ,
               params: tuple[str, ...] = ()) -> Graph:
    """The task controller and a probe playing the emulator and the grasp controller:
    ee pose, compensated wrench (`g.wrench`), grasp/status (`g.grasp_phase`:
    `start_door_plan` plays grasping, then interacting), grasp link HMG = I (all on).
    `params`: more node parameters (`name:=value`)."""
    nodes = Nodes(domain, log_dir)
    nodes.start('task_controller', f'rate_hz:={rate_hz}', *params, 'diagnostics_rate_hz:=4.0',
                f'wrench_timeout_s:={WRENCH_TIMEOUT_S}', f'pose_timeout_s:={POSE_TIMEOUT_S}',
                f'grasp_link_timeout_s:={LINK_TIMEOUT_S}',
                f'grasp_status_timeout_s:={STATUS_TIMEOUT_S}',
                f'input_loss_timeout_s:={LOSS_S}')
    g = Graph(domain, 'task_fault_probe')
    g.nodes = nodes
    g.twists = Inbox(g, TwistStamped, '/physint/task/twist', QOS_COMMAND)
    g.status = Inbox(g, String, '/physint/task/status', QOS_STATUS)
    g.diag = Diagnostics(g)
    g.plan_pub = g.node.create_publisher(String, '/physint/plan', QOS_LATCHED)
    g.request_id = ''
    pubs = {
        'ee_pose': g.node.create_publisher(PoseStamped, '/physint/ee_pose', QOS_SENSOR),
        'ft/wrench_compensated': g.node.create_publisher(
            WrenchStamped, '/physint/ft/wrench_compensated', QOS_SENSOR),
        'grasp/status': g.node.create_publisher(String, '/physint/grasp/status', QOS_STATUS),
        'grasp_link': g.node.create_publisher(PoseStamped, '/physint/grasp_link',
                                              QOS_COMMAND),
        'plan': g.plan_pub,
    }
    g.pubs = pubs
    feed = Feeder(g)
    feed.add('ee_pose', pubs['ee_pose'], 100.0, lambda t: ee_pose_msg(WORLD_M_EE, t))
    g.wrench = np.zeros(6)
    feed.add('ft/wrench_compensated', pubs['ft/wrench_compensated'], 200.0,
             lambda t: raw_wrench_msg(g.wrench, t))
    g.grasp_phase = 'interacting'
    feed.add('grasp/status', pubs['grasp/status'], 20.0, lambda t: String(data=TaskStatus(
        phase=g.grasp_phase, request_id=g.request_id, stamp=t).to_json()))
    feed.add('grasp_link', pubs['grasp_link'], 100.0,
             lambda t: pose_stamped_msg(pin.SE3.Identity(), 'hand', t))
    g.feed = feed
    return g




def grasp_probe(log_dir: Path, domain: int = DOMAIN) -> Graph:
    """The grasp controller and a probe playing the emulator (ee pose, raw wrench, hand
    joints, tactile pads), the object-model server and the task controller (all on)."""
    nodes = Nodes(domain, log_dir)
    nodes.start('grasp_controller', f'rate_hz:={RATE_HZ}', 'diagnostics_rate_hz:=4.0',
                f'wrench_timeout_s:={WRENCH_TIMEOUT_S}', f'pose_timeout_s:={POSE_TIMEOUT_S}',
                f'object_pose_timeout_s:={OBJECT_TIMEOUT_S}', f'input_loss_timeout_s:={LOSS_S}',
                'tare_samples:=5')
    g = Graph(domain, 'grasp_fault_probe')
    g.nodes = nodes
    g.twists = Inbox(g, TwistStamped, '/physint/grasp/twist', QOS_COMMAND)
    g.status = Inbox(g, String, '/physint/grasp/status', QOS_STATUS)
    g.diag = Diagnostics(g)
    g.plan_pub = g.node.create_publisher(String, '/physint/plan', QOS_LATCHED)
    g.request_id = ''
    world_M_object = load_scenario('door_handle_turn').object('office_door').model \
        .world_M_object()
    node = g.node
    pubs = {
        'ee_pose': node.create_publisher(PoseStamped, '/physint/ee_pose', QOS_SENSOR),
        'ft/wrench': node.create_publisher(WrenchStamped, '/physint/ft/wrench', QOS_SENSOR),
        'hand/joint_states': node.create_publisher(JointState, '/physint/hand/joint_states',
                                                   QOS_SENSOR),
        'objects/office_door/pose': node.create_publisher(PoseStamped, OBJECT_POSE,
                                                          QOS_STATE),
        'task/status': node.create_publisher(String, '/physint/task/status', QOS_STATUS),
        'task/hand_targets': node.create_publisher(JointState, '/physint/task/hand_targets',
                                                   QOS_COMMAND),
        'plan': g.plan_pub,
        **{f'tactile/{f}': node.create_publisher(Image, f'/physint/tactile/{f}', QOS_SENSOR)
           for f in FINGERS},
    }
    g.pubs = pubs
    feed = Feeder(g)
    feed.add('ee_pose', pubs['ee_pose'], 100.0, lambda t: ee_pose_msg(WORLD_M_EE, t))
    feed.add('ft/wrench', pubs['ft/wrench'], 250.0, lambda t: raw_wrench_msg(np.zeros(6), t))
    feed.add('hand/joint_states', pubs['hand/joint_states'], 100.0,
             lambda t: joint_state(HAND_JOINTS, [0.0] * len(HAND_JOINTS)))
    feed.add('objects/office_door/pose', pubs['objects/office_door/pose'], 20.0,
             lambda t: pose_stamped_msg(world_M_object, 'world', t))
    feed.add('task/status', pubs['task/status'], 10.0, lambda t: String(data=TaskStatus(
        phase='reaching', request_id=g.request_id, stamp=t).to_json()))
    for f in FINGERS:
        feed.add(f'tactile/{f}', pubs[f'tactile/{f}'], 50.0, lambda t, f=f: tactile_msg(f))
    g.feed = feed
    return g


# --- the whole graph: physint-run with a fault ------------------------------------------------
RTF = 0.5
RESUME_KILL_AT_M = 0.022    # a task controller killed to be respawned: at 22 mm of the door
#                             handle turn's 53 mm (task/status travel), loaded machine or not
WATCHDOG_S = 0.05           # sim s (config/params/mujoco_emulator.yaml)
SAFETY_CAP_N = 80.0
INTERACT_DEADLINE_S = 150.0
END_DEADLINE_S = 90.0


def run_with_fault(fault: str, tmp: Path, domain: int = DOMAIN, run_args=(),
                   delay_s: float = 0.3, phase: str = 'interacting',
                   at_travel: float | None = None) -> dict:
    """physint-run (with `run_args`) with `fault` injected `delay_s` (wall) into the
    grasp controller's `phase` (interacting: the hand on the part; reaching: the plan is
    out and the arm moves), or, with `at_travel` (m or rad), once `task/status` reports
    that much travel: a point of the task that a loaded machine does not shift as it
    shifts wall time. What the probe saw (publication times, wall clock) and the run's
    summary; `t_fault` is the wall time of the injection."""
    out, err = open(tmp / 'stdout', 'w'), open(tmp / 'stderr', 'w')
    cmd = [sys.executable, '-m', 'physint_ros.cli.run', 'door_handle_turn', '--rtf', str(RTF),
           '--domain-id', str(domain), '--log-dir', str(tmp / 'logs'),
           '--set', 'mujoco_emulator:rate_status:=100.0', *run_args]
    proc = subprocess.Popen(cmd, stdout=out, stderr=err, env=cli_env(domain))
    g = Graph(domain, 'graph_fault_probe')
    # publication times (the probe lags behind five busy processes on 2 cores)
    seen = {'grasp/status': Inbox(g, String, '/physint/grasp/status', QOS_STATUS),
            'emulator/status': Inbox(g, String, '/physint/emulator/status', QOS_STATUS,
                                     source_times=True),
            'grasp/twist': Inbox(g, TwistStamped, '/physint/grasp/twist', QOS_COMMAND,
                                 source_times=True),
            'task/twist': Inbox(g, TwistStamped, '/physint/task/twist', QOS_COMMAND,
                                source_times=True),
            'ft/wrench': Inbox(g, WrenchStamped, '/physint/ft/wrench', QOS_SENSOR,
                               source_times=True),
            'task/status': Inbox(g, String, '/physint/task/status', QOS_STATUS)}

    def recent(name: str, test) -> bool:
        """Does one of the last 5 TaskStatus messages on `name` pass `test`?"""
        for msg in seen[name].items[-5:]:
            try:
                if test(TaskStatus.from_json(msg.data)):
                    return True
            except ValueError:
                pass
        return False

    def wait_status(name: str, test, what: str) -> None:
        assert g.wait_for(lambda: recent(name, test) or proc.poll() is not None,
                          INTERACT_DEADLINE_S), what
        assert proc.poll() is None, (tmp / 'stderr').read_text()[-3000:]
    try:
        wait_status('grasp/status', lambda s: s.phase == phase, 'the hand never interacted')
        # the checks read the emulator's status and the wrench: the probe must have matched
        # them before the fault (a kill in `reaching` ended a loaded run before it had)
        assert g.wait_for(lambda: bool(seen['emulator/status'].items and
                                       seen['ft/wrench'].items) or proc.poll() is not None,
                          INTERACT_DEADLINE_S), 'the probe never heard the emulator'
        if at_travel is None:
            g.spin_for(delay_s)
        else:
            wait_status('task/status', lambda s: s.travel >= at_travel,
                        f'the task never travelled {at_travel}')
        t_fault = time.time()               # wall: the clock of the source timestamps
        if fault.startswith('kill '):
            kill_node(domain, fault.split()[1])
        elif fault == 'mute wrench':
            result = set_parameter(g, 'mujoco_emulator', 'fault_mute', ['wrench'])
            assert result.successful, result.reason
        t_end = time.monotonic() + END_DEADLINE_S
        while proc.poll() is None and time.monotonic() < t_end:
            g.spin_for(0.1)
        if proc.poll() is None:
            proc.kill()
            raise TimeoutError(f'physint-run did not end within {END_DEADLINE_S} s after '
                               f'{fault}')
    finally:
        out.close()
        err.close()
        g.close()
    lines = [ln for ln in (tmp / 'stdout').read_text().splitlines() if ln.strip()]
    return {'summary': json.loads(lines[-1]), 'returncode': proc.returncode, 'seen': seen,
            't_fault': t_fault, 'stderr': (tmp / 'stderr').read_text()}


def channel_off_after(seen, channel: str, t: float) -> float | None:
    """s from `t` to the first emulator status without `channel` among the active (on the
    clock of the inbox: monotonic receipt, or wall publication with source_times)."""
    for msg, r in zip(seen['emulator/status'].items, seen['emulator/status'].times):
        if r >= t and channel not in json.loads(msg.data)['active_channels']:
            return r - t
    return None


def sim_time_at(seen, t: float) -> float | None:
    """The emulator's clock (simulated s) at wall time `t`: the `t` of the newest
    emulator/status published before it (the inbox keeps source times)."""
    before = [json.loads(m.data)['t'] for m, r in
              zip(seen['emulator/status'].items, seen['emulator/status'].times) if r < t]
    return before[-1] if before else None


def channel_off_sim_after(seen, channel: str, t: float) -> float | None:
    """Simulated s from the emulator's clock at wall time `t` to the first status without
    `channel` among the active: the watchdog's delay on the graph's clock, which a CPU
    stall of the emulator on 2 shared cores does not stretch as it stretches wall time."""
    t0 = sim_time_at(seen, t)
    if t0 is None:
        return None
    for msg, r in zip(seen['emulator/status'].items, seen['emulator/status'].times):
        status = json.loads(msg.data)
        if r >= t and channel not in status['active_channels']:
            return status['t'] - t0
    return None


def channel_off_after_last_command(seen, channel: str, key: str) -> float | None:
    """Simulated s from the header stamp of the last command on `seen[key]` (a killed
    controller's last step, on the graph's clock) to the first emulator status stamped
    after it without `channel` among the active: the watchdog's delay from the silence
    itself. `channel_off_sim_after` starts from the probe's view of the kill, the newest
    status it had before it, which a loaded probe can date 0.1-0.2 s early (0.31 s read
    once in a full clean-clone suite, 0.20 allowed; the same run alone passes)."""
    inbox = seen[key]
    if not inbox.items:
        return None
    stamp = inbox.items[-1].header.stamp
    t_last = stamp.sec + 1e-9 * stamp.nanosec
    for msg in seen['emulator/status'].items:
        status = json.loads(msg.data)
        if status['t'] >= t_last and channel not in status['active_channels']:
            return status['t'] - t_last
    return None


def first_zero_sim_after(seen, key: str, t: float) -> float | None:
    """`first_zero_after` on the graph's clock: simulated s from the emulator's clock at
    wall time `t` to the header stamp of the first twist of the final run of zero twists
    in `seen[key]` (a controller stamps a held step with its sim-time `now`)."""
    inbox, t0 = seen[key], sim_time_at(seen, t)
    items = [m for m, r in zip(inbox.items, inbox.times) if r >= t]
    if t0 is None or not items or not is_zero(items[-1]):
        return None
    k = len(items) - 1
    while k > 0 and is_zero(items[k - 1]):
        k -= 1
    stamp = items[k].header.stamp
    return stamp.sec + 1e-9 * stamp.nanosec - t0
