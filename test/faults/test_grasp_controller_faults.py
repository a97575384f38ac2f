"""Faults at the grasp controller, alone on a private domain (test/faults, domains 50-58):
this process plays the emulator (ee pose, raw wrench, hand joints, tactile pads), the
object-model server (believed object pose) and the task controller (task/status).

- every input topic gets garbage (NaN / inf / out-of-range wrenches, wrong frame ids,
  non-unit quaternions, tactile images of the wrong size, encoding or frame, joint states
  with mismatched sizes, NaN or repeated names, malformed JSON): each is dropped, counted
  by topic on /diagnostics (`grasp_controller: dropped messages`), logged once per topic,
  and the reach goes on from the valid streams with finite twists;
- each required stream silenced in turn (the F/T stream, the believed object pose: the
  object-model server gone, the ee pose: the emulator gone): the twist is zero within the
  stream's timeout plus one period and the plan fails with a reason naming the stream
  after input_loss_timeout_s; a new plan is served afterwards;
- parameters flipped out of range are rejected with the reason.
"""
from __future__ import annotations

import math
import time

from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
import numpy as np
import pinocchio as pin
import pytest
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import String

from fault_helpers import (bad_joint_states, bad_pose, bad_tactile, bad_wrench, Diagnostics,
                           DOMAIN, ee_pose_msg, Feeder, FINGERS, first_zero_after,
                           garbage_strings, HAND_JOINTS, Inbox, joint_state, raw_wrench_msg,
                           set_parameter, SLACK_S, START_S, tactile_msg, twist_values)
from physint_msgs_py.convert import pose_stamped_msg
from physint_msgs_py.records import TaskStatus
from physint_ros.core.planner import plan as make_plan
from physint_ros.core.scenario import load_scenario
from physint_ros.nodes.common import QOS_COMMAND, QOS_LATCHED, QOS_SENSOR, QOS_STATE, QOS_STATUS
from ros_helpers import Graph, Nodes

RATE_HZ = 200.0
WRENCH_TIMEOUT_S, POSE_TIMEOUT_S, OBJECT_TIMEOUT_S = 0.05, 0.05, 0.3
LOSS_S = 0.5
WORLD_M_EE = pin.SE3(pin.rpy.rpyToMatrix(np.pi, 0, 0), np.array([0.4, 0.0, 1.0]))
OBJECT_POSE = '/physint/objects/office_door/pose'


def door_plan(request_id: str):
    scenario = load_scenario('door_handle_turn')
    request = scenario.steps()[0]
    request.request_id = request_id
    return make_plan(scenario.object('office_door').model, request)


@pytest.fixture(scope='module')
def grasp(tmp_path_factory):
    nodes = Nodes(DOMAIN, tmp_path_factory.mktemp('grasp_controller'))
    nodes.start('grasp_controller', f'rate_hz:={RATE_HZ}', 'diagnostics_rate_hz:=4.0',
                f'wrench_timeout_s:={WRENCH_TIMEOUT_S}', f'pose_timeout_s:={POSE_TIMEOUT_S}',
                f'object_pose_timeout_s:={OBJECT_TIMEOUT_S}', f'input_loss_timeout_s:={LOSS_S}',
                'tare_samples:=5')
    g = Graph(DOMAIN, 'grasp_fault_probe')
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
    yield g
    feed.cancel()
    g.close()
    how = nodes.stop()
    assert all(v == 'exit 0' for v in how.values()), how


def statuses(g, request_id: str) -> list[TaskStatus]:
    out = []
    for msg in g.status.items:
        try:
            s = TaskStatus.from_json(msg.data)
        except ValueError:
            continue
        if s.request_id == request_id:
            out.append(s)
    return out


def start_plan(g, request_id: str) -> None:
    """Every stream on, a new plan, and wait until it reaches with a non-zero twist."""
    g.feed.on = set(g.feed.streams)
    g.request_id = request_id
    assert g.wait_for(lambda: g.plan_pub.get_subscription_count() >= 1, START_S)
    g.plan_pub.publish(String(data=door_plan(request_id).to_json()))
    t0 = time.monotonic()
    assert g.wait_for(lambda: any(s.phase == 'reaching' for s in statuses(g, request_id))
                      and any(any(twist_values(m)) for m in g.twists.since(t0)), START_S), \
        [(s.phase, s.reason) for s in statuses(g, request_id)[-3:]]


def test_garbage_on_every_input_is_dropped_and_counted(grasp):
    g = grasp
    start_plan(g, 'garbage-1')
    t0 = time.monotonic()
    for _ in range(3):
        for text in garbage_strings():
            g.pubs['task/status'].publish(text)
            g.pubs['plan'].publish(text)
        for kind in ('nan', 'inf', 'range', 'frame'):
            g.pubs['ft/wrench'].publish(bad_wrench(kind))
        for kind in ('nan', 'quat', 'zero_quat', 'frame'):
            g.pubs['ee_pose'].publish(bad_pose(kind))
            g.pubs['objects/office_door/pose'].publish(bad_pose(kind))
        for kind in ('size', 'encoding', 'nan', 'frame'):
            g.pubs['tactile/f1'].publish(bad_tactile(kind, 'f1'))
        for kind in ('sizes', 'nan', 'repeat'):
            g.pubs['hand/joint_states'].publish(bad_joint_states(kind))
        g.spin_for(0.05)
    # best effort sensor streams and depth-1 topics: part of each burst arrives
    least = {'ft/wrench': 6, 'ee_pose': 6, 'objects/office_door/pose': 1, 'tactile/f1': 6,
             'hand/joint_states': 4, 'task/status': 6, 'plan': 1}

    def counted():
        dropped = g.diag.dropped('grasp_controller')
        return all(dropped.get(k, 0) >= n for k, n in least.items())
    assert g.wait_for(counted, 10.0), g.diag.dropped('grasp_controller')
    later = g.twists.since(t0)
    assert later and all(all(math.isfinite(v) for v in twist_values(m)) for m in later)
    assert statuses(g, 'garbage-1')[-1].phase == 'reaching'
    child = g.nodes.children[0]
    assert child.alive()
    log = child.log_path.read_text()
    for name in least:
        assert f'ignoring {name}: ' in log, (name, log[-2000:])


@pytest.mark.parametrize('stream, timeout_s', [
    ('ft/wrench', WRENCH_TIMEOUT_S), ('objects/office_door/pose', OBJECT_TIMEOUT_S),
    ('ee_pose', POSE_TIMEOUT_S)])
def test_a_silenced_stream_stops_the_arm_and_fails_the_plan_naming_it(grasp, stream,
                                                                       timeout_s):
    g = grasp
    request_id = f'silence-{stream.replace("/", "-")}'
    start_plan(g, request_id)
    g.feed.on.discard(stream)
    t_cut = g.feed.last_mono[stream]
    period = 1.0 / RATE_HZ
    assert g.wait_for(lambda: first_zero_after(g.twists, t_cut) is not None and
                      len(g.twists.since(t_cut)) > 10, 5.0), \
        [(s.phase, s.reason) for s in statuses(g, request_id)[-3:]]
    stop_s = first_zero_after(g.twists, t_cut)
    assert stop_s <= timeout_s + period + SLACK_S, (stream, stop_s)
    assert g.wait_for(lambda: any(s.phase == 'failed' for s in statuses(g, request_id)),
                      timeout_s + LOSS_S + 5.0), \
        [(s.phase, s.reason) for s in statuses(g, request_id)[-3:]]
    final = next(s for s in statuses(g, request_id) if s.phase == 'failed')
    assert f'input lost: {stream} stale' in final.reason, final.reason
    assert all(not any(twist_values(m)) for m in g.twists.since(t_cut + stop_s))


def test_the_node_still_serves_a_new_plan_after_the_faults(grasp):
    start_plan(grasp, 'after-faults')


@pytest.mark.parametrize('name, value', [
    ('rate_hz', 0.0), ('input_loss_timeout_s', -1.0), ('object_pose_timeout_s', math.inf),
    ('sensor_set', 'lidar'), ('status_timeout_s', 0.0)])
def test_parameters_out_of_range_are_rejected_with_a_reason(grasp, name, value):
    result = set_parameter(grasp, 'grasp_controller', name, value)
    assert not result.successful
    assert name in result.reason, result.reason
