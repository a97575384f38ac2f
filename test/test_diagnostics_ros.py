"""The emulator's /diagnostics across processes (issue 13): the emulator node alone on a
private domain; this process streams task/twist, stops, and watches the channel's
watchdog status go from active to stale (deadlines, no sleeps)."""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TwistStamped
import pytest

from physint_ros.nodes.common import QOS_COMMAND
from physint_ros.nodes.viz import QOS_DIAGNOSTICS
from ros_helpers import file_domain, Graph, Nodes

# the same formula as test_viz_ros.py (220-232): the two files run one after the other
DOMAIN = file_domain(220, 13)
START_S = 40.0


@pytest.fixture(scope='module')
def emulator(tmp_path_factory):
    nodes = Nodes(DOMAIN, tmp_path_factory.mktemp('emulator'))
    # the emulator's ROS parameters are plain -p here (Nodes passes no params file)
    nodes.start('mujoco_emulator', 'sim_time:=true', 'diagnostics_rate_hz:=4.0',
                'watchdog_task:=0.1')
    g = Graph(DOMAIN, 'diagnostics_probe')
    g.arrays = []
    g.node.create_subscription(DiagnosticArray, '/diagnostics', g.arrays.append,
                               QOS_DIAGNOSTICS)
    yield g
    g.close()
    how = nodes.stop()
    assert all(v == 'exit 0' for v in how.values()), how


def _latest(graph, name):
    for array in reversed(graph.arrays):
        for status in array.status:
            if status.name == name:
                return status, {kv.key: kv.value for kv in status.values}
    return None, {}


def _state(graph, channel):
    return _latest(graph, f'mujoco_emulator: watchdog {channel}')[1].get('state')


def test_watchdog_turns_stale_when_the_twist_stream_stops(emulator):
    g = emulator
    assert g.wait_for(lambda: _state(g, 'task') == 'idle', START_S), \
        [s.name for a in g.arrays for s in a.status]
    status, _ = _latest(g, 'mujoco_emulator: watchdog task')
    assert status.level == DiagnosticStatus.OK
    safety, values = _latest(g, 'mujoco_emulator: safety')
    assert safety.level == DiagnosticStatus.OK and values['stopped'] == 'false'

    pub = g.node.create_publisher(TwistStamped, '/physint/task/twist', QOS_COMMAND)
    assert g.wait_for(lambda: pub.get_subscription_count() >= 1, START_S)
    hold = TwistStamped()                  # a zero twist in `ee`: the arm holds still
    hold.header.frame_id = 'ee'
    timer = g.node.create_timer(0.02, lambda: pub.publish(hold))     # 50 Hz
    g.arrays.clear()
    assert g.wait_for(lambda: _state(g, 'task') == 'active', 10.0), _state(g, 'task')
    status, values = _latest(g, 'mujoco_emulator: watchdog task')
    assert status.level == DiagnosticStatus.OK and int(values['received']) > 0
    assert _state(g, 'grasp') == 'idle'              # the other channel never commanded

    g.node.destroy_timer(timer)                      # the stream stops
    g.arrays.clear()
    assert g.wait_for(lambda: _state(g, 'task') == 'stale', 10.0), _state(g, 'task')
    status, values = _latest(g, 'mujoco_emulator: watchdog task')
    assert status.level == DiagnosticStatus.WARN and 'stale' in status.message
    assert float(values['silent_s']) > float(values['timeout_s']) == 0.1


def test_rejected_twists_are_counted_and_rates_reported(emulator):
    g = emulator
    pub = g.node.create_publisher(TwistStamped, '/physint/grasp/twist', QOS_COMMAND)
    assert g.wait_for(lambda: pub.get_subscription_count() >= 1, START_S)
    bad = TwistStamped()
    bad.header.frame_id = 'camera'                   # not ee or base: rejected
    g.arrays.clear()
    pub.publish(bad)

    def counted():
        status, values = _latest(g, 'mujoco_emulator: dropped messages')
        return status is not None and values.get('dropped grasp/twist') == '1'
    assert g.wait_for(counted, 10.0)
    status, _ = _latest(g, 'mujoco_emulator: dropped messages')
    assert status.level == DiagnosticStatus.WARN
    assert _state(g, 'grasp') == 'idle'              # a rejected twist does not feed it
    rates, values = _latest(g, 'mujoco_emulator: rates')
    assert float(values['target_hz']) == pytest.approx(500.0)
    assert float(values['achieved_hz']) > 0 and float(values['wrench_hz']) > 0
