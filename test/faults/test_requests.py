"""Requests are idempotent and addressable (issue 11), across processes through DDS on a
private domain (41-49), with deadlines: object_model_server, interaction_planner and the
two controllers run as node processes on the door_handle_turn scenario; this process
plays the emulator's ee pose and raw wrench, sends requests and cancels, and listens to
the plans, the statuses, the twists, the hand command and /diagnostics.

The tests run in file order on one graph (each a new request id): a request sent before
the planner exists is planned when it starts; a re-sent request (same id) and a re-sent
identical plan change nothing; a new id preempts the running task; an older id re-sent is
stale; a cancel stops the arm at once and keeps the fingers.
"""
from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
import numpy as np
import pytest
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from physint_msgs_py.convert import pose_stamped_msg, wrench_stamped_msg
from physint_msgs_py.records import (PhysicalInteractionTask, TaskCancel, TaskRequest,
                                     TaskStatus)
from physint_ros.core.kinematics import ARM_JOINTS, PANDA_READY
from physint_ros.core.se3 import se3_from_xyz_rpy
from physint_ros.nodes.common import QOS_LATCHED, QOS_REQUEST, QOS_SENSOR, QOS_STATUS
from physint_ros.nodes.viz import QOS_DIAGNOSTICS
from ros_helpers import file_domain, Graph, Nodes

DOMAIN = file_domain(41, 9)            # 41-49: nobody else
START_S = 60.0                         # node start-up and a plan, on 2 busy cores
WAIT_S = 30.0                          # a status or a plan once the graph runs
ROBOT_BASE = 'robot_base:=[0.0, 0.0, 0.7, 0.0, 0.0, 0.0]'    # the scenario's arm base
WORLD_M_EE = se3_from_xyz_rpy([0.35, 0.0, 1.25], [np.pi, 0.0, 0.0])
COUNTING = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=200,
                      reliability=ReliabilityPolicy.RELIABLE)
CONTROLLER = ('rate_hz:=50.0', 'diagnostics_rate_hz:=4.0', ROBOT_BASE,
              'pose_timeout_s:=0.5', 'wrench_timeout_s:=0.5')


class Inbox:
    """Messages of one topic in arrival order, each as (monotonic time, value)."""

    def __init__(self, graph, msg_type, name, qos, decode=None):
        self.items: list[tuple[float, object]] = []
        self.decode = decode
        self.sub = graph.node.create_subscription(msg_type, name, self._on, qos)

    def _on(self, msg):
        self.items.append((time.monotonic(), self.decode(msg) if self.decode else msg))

    def values(self, since: float = 0.0) -> list:
        return [v for t, v in self.items if t >= since]


def _status(m):
    return TaskStatus.from_json(m.data)


def _twist6(msg: TwistStamped) -> list[float]:
    v = msg.twist
    return [v.linear.x, v.linear.y, v.linear.z, v.angular.x, v.angular.y, v.angular.z]


@pytest.fixture(scope='module')
def world(tmp_path_factory):
    """The server and both controllers (the planner starts in the first test), the probe
    node with its feeds (ee pose, zero raw wrench at 100 Hz) and inboxes."""
    nodes = Nodes(DOMAIN, tmp_path_factory.mktemp('requests'))
    nodes.start('object_model_server', 'scenario:=door_handle_turn')
    nodes.start('grasp_controller', *CONTROLLER, 'tare_samples:=10',
                'grasp.reach_timeout_s:=300.0')
    nodes.start('task_controller', *CONTROLLER)
    g = Graph(DOMAIN, 'requests_probe')
    g.nodes = nodes
    g.request_pub = g.node.create_publisher(String, '/physint/task_request', QOS_REQUEST)
    g.cancel_pub = g.node.create_publisher(String, '/physint/task_cancel', QOS_REQUEST)
    g.plans = Inbox(g, String, '/physint/plan', QOS_LATCHED,
                    lambda m: (PhysicalInteractionTask.from_json(m.data), m.data))
    g.planner_status = Inbox(g, String, '/physint/planner/status', QOS_STATUS, _status)
    g.grasp_status = Inbox(g, String, '/physint/grasp/status', QOS_STATUS, _status)
    g.task_status = Inbox(g, String, '/physint/task/status', QOS_STATUS, _status)
    g.grasp_twist = Inbox(g, TwistStamped, '/physint/grasp/twist', COUNTING, _twist6)
    g.task_twist = Inbox(g, TwistStamped, '/physint/task/twist', COUNTING, _twist6)
    g.hand = Inbox(g, JointState, '/physint/hand/command', COUNTING,
                   lambda m: dict(zip(m.name, m.position)))
    g.diagnostics = Inbox(g, DiagnosticArray, '/diagnostics', QOS_DIAGNOSTICS)
    ee_pub = g.node.create_publisher(PoseStamped, '/physint/ee_pose', QOS_SENSOR)
    wrench_pub = g.node.create_publisher(WrenchStamped, '/physint/ft/wrench', QOS_SENSOR)
    arm_pub = g.node.create_publisher(JointState, '/physint/arm/joint_states', QOS_SENSOR)
    g.arm_q = None                       # arm joints to play (None: silent)

    def feed():
        t = time.time()
        ee_pub.publish(pose_stamped_msg(WORLD_M_EE, 'world', t))
        wrench_pub.publish(wrench_stamped_msg(np.zeros(6), 'ft_sensor', t))
        if g.arm_q is not None:
            arm_pub.publish(JointState(name=list(ARM_JOINTS), position=list(g.arm_q)))
    g.node.create_timer(0.01, feed)
    yield g
    g.close()
    how = nodes.stop()
    assert all(v == 'exit 0' for v in how.values()), how


def _planner(world):
    """The planner process, started on first use."""
    child = next((c for c in world.nodes.children if c.name == 'interaction_planner'), None)
    return child or world.nodes.start('interaction_planner', ROBOT_BASE)


def _log(world, name: str) -> str:
    child = next(c for c in world.nodes.children if c.name == name)
    return child.log_path.read_text()


def _send(world, request_id: str) -> float:
    world.request_pub.publish(String(data=TaskRequest(
        object='office_door', part='handle', action='turn', sense='-',
        request_id=request_id).to_json()))
    return time.monotonic()


def _has(inbox, request_id, phase=None, text=None, since=0.0) -> bool:
    return any(s.request_id == request_id and (phase is None or s.phase == phase) and
               (text is None or text in s.reason) for s in inbox.values(since))


def _plans(world, request_id) -> list[str]:
    return [data for plan, data in world.plans.values() if plan.request_id == request_id]


def _phase_diag(world, node: str) -> dict | None:
    """The newest `<node>: phase` diagnostic's values."""
    for array in reversed(world.diagnostics.values()):
        for status in array.status:
            if status.name == f'{node}: phase':
                return {kv.key: kv.value for kv in status.values}
    return None


def _reaching(world, request_id: str, since: float = 0.0) -> None:
    """Both controllers run `request_id`: its plan arrived, the grasp controller reaches
    and the task controller reports the plan."""
    assert world.wait_for(lambda: _plans(world, request_id), START_S), \
        [s.reason for s in world.planner_status.values()][-3:]
    assert world.wait_for(lambda: _has(world.grasp_status, request_id, 'reaching',
                                       since=since)
                          and _has(world.task_status, request_id, since=since), WAIT_S), \
        [(s.request_id, s.phase, s.reason) for s in world.grasp_status.values()][-5:]


def test_a_request_sent_before_the_planner_starts_is_planned(world):
    """QoS: task_request is reliable and transient-local, so the request published while no
    planner exists is delivered when the planner starts."""
    assert 'interaction_planner' not in world.node.get_node_names()
    assert world.wait_for(lambda: world.request_pub.get_subscription_count() >= 2, START_S), \
        'the controllers did not subscribe to task_request'
    _send(world, 'early-1')
    world.spin_for(0.5)
    assert not _plans(world, 'early-1')
    _planner(world)
    assert world.wait_for(lambda: _has(world.planner_status, 'early-1', 'done'), START_S), \
        [(s.request_id, s.phase, s.reason) for s in world.planner_status.values()]
    _reaching(world, 'early-1')
    assert len(_plans(world, 'early-1')) == 1


def test_a_resent_request_and_an_identical_plan_do_not_restart_the_task(world):
    _planner(world)
    sent = _send(world, 'dup-1')
    _reaching(world, 'dup-1', sent)
    def running(node):        # the diagnostics after the adoption (the plan's request id)
        diag = _phase_diag(world, node) or {}
        return diag.get('current_request') == diag.get('request_id') == 'dup-1'
    assert world.wait_for(lambda: running('grasp_controller') and
                          running('task_controller'), WAIT_S)
    adopted = {n: int(_phase_diag(world, n)['plans_adopted'])
               for n in ('grasp_controller', 'task_controller')}
    ignored = {n: int(_phase_diag(world, n)['ignored'])
               for n in ('grasp_controller', 'task_controller')}
    resent = _send(world, 'dup-1')
    _send(world, 'dup-1')
    assert world.wait_for(lambda: _log(world, 'interaction_planner').count(
        "request 'dup-1' is already the current request") >= 2, WAIT_S)
    # the byte-identical plan again (another publisher of `plan`): recognised as running
    plan_pub = world.node.create_publisher(String, '/physint/plan', QOS_LATCHED)
    planner_plan = _plans(world, 'dup-1')[0]
    world.spin_for(1.0)                  # the window in which a restart would show
    assert _plans(world, 'dup-1') == [planner_plan], 'the planner published again'
    plan_pub.publish(String(data=planner_plan))

    def counted():
        diags = {n: _phase_diag(world, n) for n in adopted}
        return all(int(d['ignored']) >= ignored[n] + 3 for n, d in diags.items())
    assert world.wait_for(counted, WAIT_S), {n: _phase_diag(world, n) for n in adopted}
    for node in adopted:
        assert int(_phase_diag(world, node)['plans_adopted']) == adopted[node]
        assert _log(world, node).count("plan 'dup-1':") == 1       # core objects built once
    phases = [s.phase for s in world.grasp_status.values(resent) if s.request_id == 'dup-1']
    assert phases and set(phases) == {'reaching'}, phases
    world.node.destroy_publisher(plan_pub)


def test_a_new_request_preempts_the_running_task(world):
    """The controllers hold and report the first request preempted; the planner plans the
    second from where the arm is (arm/joint_states); the controllers run the new plan."""
    _planner(world)
    first = _send(world, 'pre-1')
    _reaching(world, 'pre-1', first)
    q_now = np.array(PANDA_READY, dtype=float) + [0.05, -0.03, 0.0, 0.04, 0.0, -0.02, 0.0]
    world.arm_q = q_now                  # the arm has moved on the way
    world.spin_for(0.3)
    second = _send(world, 'pre-2')
    assert world.wait_for(lambda: _plans(world, 'pre-2'), WAIT_S), \
        [(s.request_id, s.phase, s.reason) for s in world.planner_status.values(second)]
    plan = PhysicalInteractionTask.from_json(_plans(world, 'pre-2')[0])
    assert np.allclose(plan.reach_path[0], q_now)
    assert np.allclose(PhysicalInteractionTask.from_json(_plans(world, 'pre-1')[0])
                       .reach_path[0], PANDA_READY)
    for inbox in (world.grasp_status, world.task_status):
        assert world.wait_for(lambda: _has(inbox, 'pre-1', 'failed', "preempted by 'pre-2'",
                                           since=second), WAIT_S), \
            [(s.request_id, s.phase, s.reason) for s in inbox.values(second)][-5:]
    _reaching(world, 'pre-2', second)
    # the controllers follow the new plan: the grasp twist moves the arm again
    assert world.wait_for(lambda: sum(any(v) for v in world.grasp_twist.values(
        time.monotonic() - 1.0)) >= 5, WAIT_S)
    assert _has(world.planner_status, 'pre-2', 'done', since=second)


def test_an_older_request_sent_again_is_stale_and_ignored(world):
    _planner(world)
    assert world.wait_for(lambda: _has(world.grasp_status, 'pre-2', 'reaching'), WAIT_S)
    stale = _send(world, 'pre-1')
    assert world.wait_for(lambda: _has(world.planner_status, 'pre-1', 'failed',
                                       "stale request 'pre-1' ignored: superseded by "
                                       "'pre-2'", since=stale), WAIT_S), \
        [(s.request_id, s.phase, s.reason) for s in world.planner_status.values(stale)]
    for node in ('grasp_controller', 'task_controller'):
        assert world.wait_for(lambda: "stale request 'pre-1' ignored" in _log(world, node),
                              WAIT_S), node
    world.spin_for(1.0)
    assert len(_plans(world, 'pre-1')) == 1
    for inbox in (world.grasp_status, world.task_status):
        later = [s for s in inbox.values(stale) if s.request_id in ('pre-1', 'pre-2')]
        assert later and all(s.request_id == 'pre-2' and s.phase != 'failed'
                             for s in later), [(s.request_id, s.phase) for s in later]


def test_cancel_while_reaching_stops_the_arm_and_keeps_the_fingers(world):
    _planner(world)
    sent = _send(world, 'can-1')
    _reaching(world, 'can-1', sent)
    assert world.wait_for(lambda: sum(any(v) for v in world.grasp_twist.values(
        time.monotonic() - 0.5)) >= 5 and world.hand.values(sent), WAIT_S)
    fingers = world.hand.values()[-1]
    world.cancel_pub.publish(String(data=TaskCancel(request_id='can-1',
                                                    reason='test').to_json()))
    cancelled = time.monotonic()
    for inbox in (world.grasp_status, world.task_status):
        assert world.wait_for(lambda: _has(inbox, 'can-1', 'failed', 'cancelled: test',
                                           since=cancelled), WAIT_S)
    world.spin_for(1.0)
    twists = [(t, v) for t, v in world.grasp_twist.items if t >= cancelled]
    first_zero = next(i for i, (_, v) in enumerate(twists) if not any(v))
    # a period or two (50 Hz) of twists already in flight, then zero and only zero
    assert first_zero <= 5 and twists[first_zero][0] - cancelled < 0.5, twists[:8]
    assert len(twists) - first_zero >= 20
    assert all(not any(v) for _, v in twists[first_zero:])
    assert all(not any(v) for _, v in world.task_twist.items[-20:])
    # the hand opens nothing: the same targets, sent again while held
    after = world.hand.values(cancelled + 0.2)
    assert after and all(targets == fingers for targets in after)
    assert world.wait_for(lambda: _has(world.planner_status, 'can-1', 'failed', 'cancelled',
                                       since=cancelled), WAIT_S)
