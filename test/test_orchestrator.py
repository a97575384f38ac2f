"""The orchestrator's parts without the full graph: process-group shutdown with escalation,
the MCAP recorder and its schemas, the success judge, message introspection."""
from __future__ import annotations

import os
import sys
import time

from geometry_msgs.msg import WrenchStamped
import pytest
from std_msgs.msg import String

from physint_ros import procs
from physint_ros.cli.monitor import rate_hz
from physint_ros.cli.supervisor import node_argv, parse_sets, RESPAWN_LIMIT, Supervisor
from physint_ros.core.episode import Episode
from physint_ros.core.scenario import (ForceCapCriterion, load_scenario, success_checks,
                                       SuccessCriterion)
from physint_ros.dds import localhost_env
from physint_ros.introspection import (field_types, full_msgdef, get_message,
                                       message_to_yaml, RateStats)
from physint_ros.nodes.common import QOS_LATCHED, QOS_SENSOR
from ros_helpers import file_domain, Graph

DOMAIN = file_domain(101, 30) - 100 + 200     # 201..230: apart from the other files

IGNORE_INT = 'import signal, time; signal.signal(signal.SIGINT, signal.SIG_IGN); ' \
             'print("up", flush=True); time.sleep(60)'
IGNORE_INT_TERM = 'import signal, time; [signal.signal(s, signal.SIG_IGN) for s in ' \
                  '(signal.SIGINT, signal.SIGTERM)]; print("up", flush=True); time.sleep(60)'
# SIGINT handled as rclpy nodes handle it: a Python started from a non-interactive shell's
# background job inherits SIGINT ignored and would never see the polite signal
POLITE = 'import signal, time; signal.signal(signal.SIGINT, signal.default_int_handler); ' \
         'print("up", flush=True); time.sleep(60)'
WITH_GRANDCHILD = 'import subprocess, sys, time; subprocess.Popen([sys.executable, "-c", ' \
                  '"import time; time.sleep(60)"]); print("up", flush=True); time.sleep(60)'


def _wait_up(child, timeout=20.0):
    deadline = time.monotonic() + timeout
    while 'up' not in child.log_path.read_text():
        assert time.monotonic() < deadline, child.log_tail()
        time.sleep(0.02)


def test_stop_all_escalates_and_reaps_the_whole_group(tmp_path):
    env = dict(os.environ)
    polite = procs.start('polite', [sys.executable, '-c', POLITE], env, tmp_path)
    deaf = procs.start('deaf', [sys.executable, '-c', IGNORE_INT], env, tmp_path)
    stubborn = procs.start('stubborn', [sys.executable, '-c', IGNORE_INT_TERM], env, tmp_path)
    parent = procs.start('parent', [sys.executable, '-c', WITH_GRANDCHILD], env, tmp_path)
    children = [polite, deaf, stubborn, parent]
    for child in children:
        _wait_up(child)
    assert len(procs.group_members(parent.pgid)) == 2          # with its grandchild
    start = time.monotonic()
    how = procs.stop_all(children, int_timeout=1.0, term_timeout=1.0, kill_timeout=2.0)
    assert time.monotonic() - start < 8.0
    assert how['polite'] == 'killed by SIGINT'
    assert how['deaf'] == 'killed by SIGTERM (after SIGTERM)'
    assert how['stubborn'] == 'killed by SIGKILL (after SIGKILL)'
    for child in children:
        assert not child.alive()
        assert procs.group_members(child.pgid) == []


def test_respawn_restarts_only_the_named_node_and_at_most_its_limit(tmp_path):
    """--respawn NODE: a dead child named there is started again with its command line
    (a log of its own per restart), RESPAWN_LIMIT times at most; another node is not."""
    from types import SimpleNamespace
    sup = Supervisor(load_scenario('door_handle_turn'),
                     SimpleNamespace(respawn=['task_controller'], set=[]), DOMAIN, tmp_path)
    sup._env = dict(os.environ)
    argv = [sys.executable, '-c', 'print("up", flush=True)']
    sup.children = [procs.start('task_controller', argv, sup._env, tmp_path),
                    procs.start('grasp_controller', argv, sup._env, tmp_path)]
    for k in range(1, RESPAWN_LIMIT + 2):
        dead = sup.children[0]
        dead.popen.wait(timeout=20)
        restarted = sup.respawn(dead, f'death {k}')
        assert restarted == (k <= RESPAWN_LIMIT)
        if restarted:
            assert sup.children[0] is not dead and sup.children[0].argv == argv
            assert sup.children[0].log_path.name == f'task_controller.restart{k}.log'
    assert sup.restarts['task_controller'] == [f'death {k}' for k in
                                               range(1, RESPAWN_LIMIT + 1)]
    other = sup.children[1]
    other.popen.wait(timeout=20)
    assert not sup.respawn(other, 'death') and sup.children[1] is other
    _wait_up(sup.children[0])


def test_node_command_lines_carry_the_scenario_and_the_params_files():
    scenario = load_scenario('door_handle_turn')

    class Args:
        seed = 4
        rotation_deg = 5.0
        translation_m = None
        sensor_set = 'ft'
        wall_clock = False
        episode = Episode(scenario, seed=4, rotation_deg=5.0)

    extra = parse_sets(['grasp_controller:rate_hz:=1000.0'])
    argv = node_argv('grasp_controller', scenario, Args, extra)
    assert argv[:4] == [sys.executable, '-m', 'physint_ros.nodes.grasp_controller',
                        '--ros-args']
    assert argv[argv.index('--params-file') + 1].endswith('params/grasp_controller.yaml')
    assert 'sensor_set:=ft' in argv and 'rate_hz:=1000.0' in argv
    assert 'use_sim_time:=true' in argv
    emulator = node_argv('mujoco_emulator', scenario, Args, {})
    assert 'sim_time:=true' in emulator and 'rate_clock:=500.0' in emulator
    oms = node_argv('object_model_server', scenario, Args, {})
    # the episode's draw, explicitly: the scenario's translation bound (0), exact off
    assert f'scenario:={scenario.source}' in oms and 'rotation_error_deg:=5.0' in oms
    assert 'seed:=4' in oms and 'translation_error_m:=0.0' in oms
    assert 'exact_error:=false' in oms and 'seed:=4' in emulator
    with pytest.raises(ValueError, match='NODE:PARAM:=VALUE'):
        parse_sets(['planner:rate:=3'])


def test_success_checks():
    crit = SuccessCriterion('office_door/handle', 0.7, ForceCapCriterion(0.9, 0.2))
    ok = success_checks(crit, task_done=True, joint_travel=0.75, peak_force_along_task=15.5,
                        force_cap=15.0)
    assert all(ok.values()) and set(ok) == {'task_done', 'joint_travel', 'force_cap_reached',
                                            'force_cap_not_exceeded'}
    over = success_checks(crit, task_done=True, joint_travel=0.75,
                          peak_force_along_task=18.5, force_cap=15.0)
    assert over['force_cap_not_exceeded'] is False
    short = success_checks(crit, task_done=True, joint_travel=0.3, peak_force_along_task=12.0,
                           force_cap=15.0)
    assert not short['joint_travel'] and not short['force_cap_reached']


def test_rates():
    assert rate_hz([0.0, 0.002, 0.004, 0.006]) == pytest.approx(500.0)
    assert rate_hz([1.0]) == 0.0
    stats = RateStats(window=3)
    for t in (0.0, 0.1, 0.2, 0.3, 0.5):
        stats.add(t)
    s = stats.stats()
    assert s['window'] == 3 and s['max_s'] == pytest.approx(0.2)
    assert s['rate_hz'] == pytest.approx(1 / (0.4 / 3))


def test_message_definitions_and_yaml():
    text = full_msgdef('sensor_msgs/msg/Image')
    assert text.startswith('# This message contains an uncompressed image')
    assert '\n' + '=' * 80 + '\nMSG: std_msgs/msg/Header\n' in text
    assert '\nMSG: builtin_interfaces/msg/Time\n' in text
    assert field_types('Header header\nfoo/Bar[] bars\nint32[<=3] x\nBaz b  # c', 'pkg') == \
        ['std_msgs/msg/Header', 'foo/msg/Bar', 'pkg/msg/Baz']
    assert get_message('geometry_msgs/msg/WrenchStamped') is WrenchStamped
    with pytest.raises(ValueError, match='not installed'):
        get_message('nope_msgs/msg/Nothing')
    yaml_text = message_to_yaml(WrenchStamped())
    assert yaml_text.startswith('header:\n  stamp:\n    sec: 0')


def test_recorder_writes_what_mcap_ros2_reads_back(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from physint_ros.record import Recorder
    localhost_env(os.environ)
    pub_graph = Graph(DOMAIN, 'test_pub')
    rec_graph = Graph(DOMAIN, 'test_rec')
    try:
        latched = pub_graph.node.create_publisher(String, '/physint/test/latched', QOS_LATCHED)
        latched.publish(String(data='first'))
        wrench = pub_graph.node.create_publisher(WrenchStamped, '/physint/test/wrench',
                                                 QOS_SENSOR)
        recorder = Recorder(rec_graph.node, tmp_path / 'out.mcap')
        assert rec_graph.wait_for(lambda: (recorder.discover() or True) and
                                  {'/physint/test/latched', '/physint/test/wrench'} <=
                                  set(recorder.counts), 20.0)
        sent = 0
        while recorder.counts['/physint/test/wrench'] < 20:
            msg = WrenchStamped()
            msg.header.frame_id = 'ft_sensor'
            msg.wrench.force.z = float(sent)
            wrench.publish(msg)
            sent += 1
            pub_graph.spin_for(0.005)
            rec_graph.spin_for(0.01)
            assert sent < 2000
        assert rec_graph.wait_for(lambda: recorder.counts['/physint/test/latched'] == 1, 10.0)
        counts = recorder.close()
    finally:
        rec_graph.close()
        pub_graph.close()
    read = {}
    with open(tmp_path / 'out.mcap', 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, ros_msg in reader.iter_decoded_messages():
            read.setdefault(channel.topic, []).append(ros_msg)
    assert [m.data for m in read['/physint/test/latched']] == ['first']
    assert len(read['/physint/test/wrench']) == counts['/physint/test/wrench']
    assert read['/physint/test/wrench'][0].header.frame_id == 'ft_sensor'
    forces = [m.wrench.force.z for m in read['/physint/test/wrench']]
    assert forces == sorted(forces)
