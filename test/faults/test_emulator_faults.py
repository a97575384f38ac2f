"""Faults at the emulator, alone on a private domain (test/faults, domains 50-58): this
process plays both controllers.

- the watchdog: a task twist stream that stops contributes zero within its watchdog
  timeout plus one control period (seen on emulator/status, sent at 100 Hz here), and
  the arm comes to rest;
- garbage on every command topic (NaN twists, a wrong frame id, a twist beyond the arm's
  Cartesian limits, hand targets with mismatched sizes, NaN, unknown or repeated joints, a
  posture reference with the wrong joints) is dropped, counted by topic on /diagnostics
  and moves nothing; the emulator keeps stepping and is not safety-stopped;
- the fault-injection parameter `fault_mute` silences the F/T stream (and only it) and
  restores it; an unknown stream name and a read-only parameter are refused with a reason.
"""
from __future__ import annotations

import json
import time

from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
import numpy as np
import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from fault_helpers import (bad_joint_states, bad_twist, Diagnostics, DOMAIN, HAND_JOINTS,
                           Inbox, joint_state, set_parameter, SLACK_S, START_S)
from physint_ros.core.kinematics import ARM_JOINTS
from physint_ros.nodes.common import QOS_COMMAND, QOS_SENSOR, QOS_STATUS
from ros_helpers import Graph, Nodes

WATCHDOG_S = 0.05
PERIOD_S = 0.002


@pytest.fixture(scope='module')
def emulator(tmp_path_factory):
    nodes = Nodes(DOMAIN, tmp_path_factory.mktemp('emulator'))
    nodes.start('mujoco_emulator', 'scenario:=door_handle_turn', 'rate_status:=100.0',
                'diagnostics_rate_hz:=4.0', f'watchdog_task:={WATCHDOG_S}',
                f'watchdog_grasp:={WATCHDOG_S}')
    g = Graph(DOMAIN, 'emulator_fault_probe')
    g.nodes = nodes
    g.status = Inbox(g, String, '/physint/emulator/status', QOS_STATUS)
    g.joints = Inbox(g, JointState, '/physint/arm/joint_states', QOS_SENSOR)
    g.ee = Inbox(g, PoseStamped, '/physint/ee_pose', QOS_SENSOR)
    g.wrench = Inbox(g, WrenchStamped, '/physint/ft/wrench', QOS_SENSOR)
    g.diag = Diagnostics(g)
    g.pubs = {
        'task/twist': g.node.create_publisher(TwistStamped, '/physint/task/twist', QOS_COMMAND),
        'grasp/twist': g.node.create_publisher(TwistStamped, '/physint/grasp/twist',
                                               QOS_COMMAND),
        'hand/command': g.node.create_publisher(JointState, '/physint/hand/command',
                                                QOS_COMMAND),
        'arm/posture_reference': g.node.create_publisher(
            JointState, '/physint/arm/posture_reference', QOS_COMMAND),
    }
    assert g.wait_for(lambda: len(g.status.items) > 5 and len(g.ee.items) > 5 and
                      all(p.get_subscription_count() >= 1 for p in g.pubs.values()), START_S)
    yield g
    g.close()
    how = nodes.stop()
    assert all(v == 'exit 0' for v in how.values()), how


def emulator_status(g, since: float = 0.0) -> list[tuple[float, dict]]:
    return [(r, json.loads(m.data)) for m, r in zip(g.status.items, g.status.times)
            if r >= since]


def ee_xyz(msg: PoseStamped) -> np.ndarray:
    p = msg.pose.position
    return np.array([p.x, p.y, p.z])


def speed(msg: JointState) -> float:
    return float(np.linalg.norm(msg.velocity))


def test_the_watchdog_zeroes_a_silent_channel_within_its_timeout(emulator):
    g = emulator
    up = TwistStamped()
    up.header.frame_id = 'base'
    up.twist.linear.z = -0.03                      # 3 cm/s down, away from the door
    sent = []

    def send():
        g.pubs['task/twist'].publish(up)
        sent.append(time.monotonic())
    timer = g.node.create_timer(0.01, send)
    assert g.wait_for(lambda: any('task' in s['active_channels']
                                  for _, s in emulator_status(g)[-5:]), 10.0)
    z0 = ee_xyz(g.ee.items[-1])[2]
    g.spin_for(0.3)
    timer.cancel()
    g.node.destroy_timer(timer)
    t_last = sent[-1]
    assert ee_xyz(g.ee.items[-1])[2] < z0 - 0.003          # it moved
    assert g.wait_for(lambda: any('task' not in s['active_channels']
                                  for _, s in emulator_status(g, t_last)), 5.0)
    t_off = next(r for r, s in emulator_status(g, t_last) if 'task' not in s['active_channels'])
    assert t_off - t_last <= WATCHDOG_S + PERIOD_S + SLACK_S, t_off - t_last
    # and the arm comes to rest (the servo settles within a few periods)
    assert g.wait_for(lambda: any(speed(m) < 1e-3 for m in g.joints.since(t_off)), 2.0)
    assert not emulator_status(g)[-1][1]['stopped']


def test_garbage_on_every_command_topic_is_dropped_counted_and_moves_nothing(emulator):
    g = emulator
    assert g.wait_for(lambda: len(g.ee.items) > 0, 5.0)
    xyz0 = ee_xyz(g.ee.items[-1])
    for _ in range(5):
        for kind in ('fast', 'nan', 'frame'):     # the first of each topic is logged
            g.pubs['task/twist'].publish(bad_twist(kind))
            g.pubs['grasp/twist'].publish(bad_twist(kind))
            g.spin_for(0.01)
        for kind in ('sizes', 'nan', 'repeat'):
            g.pubs['hand/command'].publish(bad_joint_states(kind))
            g.spin_for(0.01)
        g.pubs['hand/command'].publish(joint_state(['wrist_cam'], [0.3]))
        g.pubs['arm/posture_reference'].publish(joint_state(HAND_JOINTS, [0.0] * 7))
        g.pubs['arm/posture_reference'].publish(joint_state(ARM_JOINTS[:3], [0.0] * 3))
        g.spin_for(0.02)
    least = {'task/twist': 5, 'grasp/twist': 5, 'hand/command': 5, 'arm/posture_reference': 3}

    def counted():
        dropped = g.diag.dropped('mujoco_emulator')
        return all(dropped.get(k, 0) >= n for k, n in least.items())
    assert g.wait_for(counted, 10.0), g.diag.dropped('mujoco_emulator')
    n = len(g.joints.items)
    assert g.wait_for(lambda: len(g.joints.items) > n + 20, 5.0)    # it still steps
    assert np.linalg.norm(ee_xyz(g.ee.items[-1]) - xyz0) < 1e-3      # nothing moved
    assert not emulator_status(g)[-1][1]['stopped']
    log = g.nodes.children[0].log_path.read_text()
    for name in least:
        assert f'{name} dropped: ' in log, (name, log[-2000:])
    assert "beyond the arm's limits" in log


def test_fault_mute_silences_the_wrench_stream_and_restores_it(emulator):
    g = emulator
    assert set_parameter(g, 'mujoco_emulator', 'fault_mute', ['wrench']).successful
    t_set = time.monotonic()
    g.spin_for(0.2)
    n_wrench, n_joints = len(g.wrench.items), len(g.joints.items)
    g.spin_for(0.5)
    assert len(g.wrench.items) == n_wrench                        # silent ...
    assert len(g.joints.items) > n_joints + 20                    # ... and only it
    assert g.wait_for(lambda: emulator_status(g, t_set) and
                      emulator_status(g)[-1][1]['muted'] == ['wrench'], 5.0)
    assert set_parameter(g, 'mujoco_emulator', 'fault_mute', ['']).successful
    assert g.wait_for(lambda: len(g.wrench.items) > n_wrench + 20, 5.0)


@pytest.mark.parametrize('name, value, reason', [
    ('fault_mute', ['wrench', 'lidar'], "unknown streams ['lidar']"),
    ('safety_force_cap', 1000.0, 'read-only'),
    ('arm_contact_cap_N', 1e6, 'read-only'),
])
def test_bad_parameter_changes_are_refused_with_a_reason(emulator, name, value, reason):
    result = set_parameter(emulator, 'mujoco_emulator', name, value)
    assert not result.successful
    assert reason in result.reason, result.reason
