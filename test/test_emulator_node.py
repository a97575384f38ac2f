"""The emulator node through ROS, two processes: rates, motion on a twist, rejections.

The node runs in a child process (python -m physint_ros.nodes.mujoco_emulator) on a
private ROS_DOMAIN_ID with the localhost DDS settings; this process subscribes with rclpy.
Deadlines, not sleeps; the child is always terminated.
"""
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import String

from physint_ros.dds import localhost_env

REPO = Path(__file__).resolve().parent.parent
PARAMS = REPO / 'config' / 'params' / 'mujoco_emulator.yaml'
DOMAIN = 160 + os.getpid() % 60
RATES = {'joint_states': 100.0, 'ee_pose': 100.0, 'wrench': 250.0, 'tactile': 50.0,
         'object_joints': 50.0, 'clock': 100.0, 'status': 2.0}
TOPICS = {  # topic -> (type, stream)
    '/physint/arm/joint_states': (JointState, 'joint_states'),
    '/physint/hand/joint_states': (JointState, 'joint_states'),
    '/physint/ee_pose': (PoseStamped, 'ee_pose'),
    '/physint/ft/wrench': (WrenchStamped, 'wrench'),
    '/physint/tactile/f1': (Image, 'tactile'),
    '/physint/tactile/f2': (Image, 'tactile'),
    '/physint/tactile/f3': (Image, 'tactile'),
    '/physint/sim/object_joints': (JointState, 'object_joints'),
    '/physint/sim/objects/office_door/pose': (PoseStamped, 'object_joints'),
    '/clock': (Clock, 'clock'),
}


def _start(*params, domain=DOMAIN):
    cmd = [sys.executable, '-m', 'physint_ros.nodes.mujoco_emulator', '--ros-args',
           '--params-file', str(PARAMS)]
    for p in params:
        cmd += ['-p', p]
    env = localhost_env(dict(os.environ), domain_id=domain)
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)


def _stop(proc):
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)
    return proc.stdout.read() if proc.stdout else ''


def _stamp(msg):
    if isinstance(msg, Clock):
        return msg.clock.sec + msg.clock.nanosec * 1e-9
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


class Listener:
    """Subscriptions in this process, with arrival times."""

    def __init__(self, domain=DOMAIN):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node('emulator_test_listener', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.arrivals = {name: [] for name in TOPICS}
        self.stamps = {name: [] for name in TOPICS}
        self.last = {}
        for name, (kind, _) in TOPICS.items():
            self.node.create_subscription(kind, name, lambda msg, n=name: self._got(n, msg),
                                          qos_profile_sensor_data)
        self.status = []
        self.node.create_subscription(String, '/physint/emulator/status',
                                      lambda m: self.status.append(json.loads(m.data)),
                                      QoSProfile(depth=20, reliability=ReliabilityPolicy.RELIABLE))
        reliable = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
        self.twist_pub = self.node.create_publisher(TwistStamped, '/physint/task/twist', reliable)
        self.hand_pub = self.node.create_publisher(JointState, '/physint/hand/command', reliable)

    def _got(self, name, msg):
        self.arrivals[name].append(time.perf_counter())
        self.stamps[name].append(_stamp(msg))
        self.last[name] = msg

    def clear(self):
        for name in TOPICS:
            self.arrivals[name].clear()
            self.stamps[name].clear()

    def spin_until(self, condition, timeout):
        deadline = time.perf_counter() + timeout
        while time.perf_counter() < deadline:
            self.executor.spin_once(timeout_sec=0.01)
            if condition():
                return True
        return False

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


@pytest.fixture(scope='module')
def running():
    proc = _start('sim_time:=true', 'seed:=3')
    listener = Listener()
    try:
        ok = listener.spin_until(lambda: all(listener.arrivals[n] for n in TOPICS), 40.0)
        if not ok:
            missing = [n for n in TOPICS if not listener.arrivals[n]]
            out = _stop(proc)
            pytest.fail(f'no message on {missing} within 40 s; node output:\n{out}')
        yield proc, listener
    finally:
        listener.close()
        _stop(proc)


def test_every_topic_at_its_configured_rate(running):
    """Measured over a 4 s window: per second of wall time, and per second of the node's
    (simulation) clock. With the node keeping real time the two agree; on a loaded machine
    the wall rates scale with the real-time factor the node achieved (read from /clock
    over the same window), which must stay within 10 % of 1 for the wall check."""
    _, listener = running
    listener.clear()
    stamps = listener.stamps
    window = 4.0
    listener.spin_until(lambda: False, window)
    clock = stamps['/clock']
    clock_wall = listener.arrivals['/clock']
    rtf = (clock[-1] - clock[0]) / (clock_wall[-1] - clock_wall[0])
    for name, (_, stream) in TOPICS.items():
        times, sim = listener.arrivals[name], stamps[name]
        assert len(times) > 5, name
        sim_rate = (len(sim) - 1) / (sim[-1] - sim[0])
        assert sim_rate == pytest.approx(RATES[stream], rel=0.10), f'{name}: {sim_rate:.1f} Hz'
        wall_rate = (len(times) - 1) / (times[-1] - times[0])
        assert wall_rate == pytest.approx(RATES[stream] * rtf, rel=0.10), \
            f'{name}: {wall_rate:.1f} Hz at real-time factor {rtf:.2f}'
    if os.environ.get('PHYSINT_STRICT_REAL_TIME', '1') == '1' and os.cpu_count() >= 2:
        load = os.getloadavg()[0] / os.cpu_count()
        if load < 1.0:     # the machine is not oversubscribed: the node keeps real time
            assert rtf == pytest.approx(1.0, rel=0.10)


def test_messages_follow_the_conventions(running):
    _, listener = running
    last = listener.last
    assert last['/physint/ee_pose'].header.frame_id == 'world'
    assert last['/physint/ft/wrench'].header.frame_id == 'ft_sensor'
    assert abs(last['/physint/ft/wrench'].wrench.force.z) > 5.0       # the hand's weight
    img = last['/physint/tactile/f1']
    assert (img.height, img.width, img.encoding, img.header.frame_id) == \
        (8, 5, '32FC1', 'f1_pad')
    assert len(img.data) == 8 * 5 * 4
    assert list(last['/physint/arm/joint_states'].name) == \
        [f'panda_joint{i}' for i in range(1, 8)]
    assert list(last['/physint/hand/joint_states'].name) == \
        ['spread', 'f1_prox', 'f1_dist', 'f2_prox', 'f2_dist', 'f3_prox', 'f3_dist']
    assert list(last['/physint/sim/object_joints'].name) == \
        ['office_door/door', 'office_door/handle']
    # sim time: the stamps follow /clock
    clock = last['/clock'].clock
    stamp = last['/physint/ee_pose'].header.stamp
    assert abs((clock.sec + clock.nanosec * 1e-9) - (stamp.sec + stamp.nanosec * 1e-9)) < 0.1
    assert listener.spin_until(lambda: listener.status, 5.0)
    status = listener.status[-1]
    assert status['stopped'] is False and status['objects'] == ['office_door']
    assert status['target_real_time_factor'] == 1.0 and status['real_time_factor'] > 0.5


def _ee_x(listener):
    return listener.last['/physint/ee_pose'].pose.position.x


def _send_twist(listener, vx, frame, seconds, vy=0.0):
    msg = TwistStamped()
    msg.header.frame_id = frame
    msg.twist.linear.x = vx
    msg.twist.linear.y = vy
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        listener.twist_pub.publish(msg)
        listener.executor.spin_once(timeout_sec=0.01)


def test_a_twist_in_an_unknown_frame_is_rejected(running):
    _, listener = running
    x0 = _ee_x(listener)
    _send_twist(listener, 0.05, 'world', 0.5)
    # negative test: the hand must not move, so waiting for motion times out
    moved = listener.spin_until(lambda: abs(_ee_x(listener) - x0) > 0.003, 1.0)
    assert not moved


def test_a_twist_with_nan_is_dropped(running):
    _, listener = running
    x0 = _ee_x(listener)
    _send_twist(listener, 0.05, 'base', 0.5, vy=float('nan'))
    assert not listener.spin_until(lambda: abs(_ee_x(listener) - x0) > 0.003, 1.0)


def test_hand_command_moves_the_fingers(running):
    _, listener = running
    msg = JointState(name=['f1_prox', 'f3_dist'], position=[0.8, 0.5])
    bad = JointState(name=['f1_prox', 'f2_prox'], position=[0.3])      # wrong length
    listener.hand_pub.publish(bad)
    listener.hand_pub.publish(msg)

    def reached():
        js = listener.last['/physint/hand/joint_states']
        q = dict(zip(js.name, js.position))
        return abs(q['f1_prox'] - 0.8) < 0.02 and abs(q['f3_dist'] - 0.5) < 0.02
    assert listener.spin_until(reached, 5.0)
    js = listener.last['/physint/hand/joint_states']
    assert abs(dict(zip(js.name, js.position))['f2_prox']) < 0.02     # the bad one was dropped


def test_the_arm_moves_when_a_twist_arrives_from_another_process(running):
    _, listener = running
    x0 = _ee_x(listener)
    _send_twist(listener, 0.05, 'base', 1.0)          # 5 cm/s for 1 s along base x
    assert listener.spin_until(lambda: _ee_x(listener) - x0 > 0.03, 3.0), _ee_x(listener) - x0
    # the watchdog stops it once the twists stop
    listener.spin_until(lambda: False, 0.3)
    x1 = _ee_x(listener)
    listener.spin_until(lambda: False, 0.5)
    assert abs(_ee_x(listener) - x1) < 0.002


def test_refuses_to_start_when_the_control_period_is_not_a_multiple_of_the_timestep():
    proc = _start('control_period:=0.0025', domain=DOMAIN + 1)
    try:
        rc = proc.wait(timeout=30)
    finally:
        out = _stop(proc)
    assert rc == 2
    assert 'whole multiple' in out
