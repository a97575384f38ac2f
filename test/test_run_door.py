"""End to end: `physint-run door_handle_turn` as a subprocess (five node processes through
DDS on a private domain) succeeds on ground truth within a deadline and leaves no process
behind; Ctrl-C and a graph that never comes up also end with every child stopped."""
from __future__ import annotations

import json
from pathlib import Path
import signal
import subprocess
import sys
import time

import pytest

from ros_helpers import cli_env, file_domain, node_processes

DOMAIN = file_domain(81, 17)           # 81-97, and +1, +2 for the Ctrl-C and start-up runs
RUN_DEADLINE_S = 240.0
SUMMARY_KEYS = {'success', 'reason', 'duration_s', 'phase_durations_s', 'peak_force_N',
                'peak_force_constrained_N', 'peak_force_free_N', 'object_travel',
                'control_rate_hz'}


def _run(*args, domain=DOMAIN, timeout=RUN_DEADLINE_S):
    cmd = [sys.executable, '-m', 'physint_ros.cli.run', *args, '--domain-id', str(domain)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                          env=cli_env(domain))


def _summary(stdout: str) -> dict:
    lines = [ln for ln in stdout.strip().splitlines() if ln.strip()]
    assert lines, 'physint-run printed nothing on stdout'
    return json.loads(lines[-1])


@pytest.fixture(scope='module')
def door_run(tmp_path_factory):
    out = tmp_path_factory.mktemp('door')
    start = time.monotonic()
    # rtf 0.5: on 2 shared cores the controllers then get twice the CPU per simulated s
    result = _run('door_handle_turn', '--rtf', '0.5', '--plot', str(out / 'door.png'),
                  '--record', str(out / 'door.mcap'), '--log-dir', str(out / 'logs'))
    return result, time.monotonic() - start, out


def test_door_handle_turn_succeeds_end_to_end(door_run):
    result, elapsed, _ = door_run
    summary = _summary(result.stdout)
    assert SUMMARY_KEYS <= set(summary)
    assert summary['success'], (summary, result.stderr[-3000:])
    assert result.returncode == 0
    checks = summary['checks']
    assert checks == {'task_done': True, 'joint_travel': True, 'force_cap_reached': True,
                      'force_cap_not_exceeded': True}
    assert summary['object_travel'] >= 0.7                     # handle at its stop
    assert 0.9 * 15.0 <= summary['peak_force_free_N'] <= 1.2 * 15.0
    assert summary['control_rate_hz'] > 100.0
    assert summary['duration_s'] < 40.0 and elapsed < RUN_DEADLINE_S
    assert {'planning', 'reaching', 'grasping', 'interacting'} <= \
        set(summary['phase_durations_s'])


def test_the_run_leaves_no_process_behind(door_run):
    result, _, _ = door_run
    summary = _summary(result.stdout)
    assert set(summary['children']) == {'mujoco_emulator', 'object_model_server',
                                        'interaction_planner', 'grasp_controller',
                                        'task_controller'}
    for name, pid in summary['children'].items():
        assert not Path(f'/proc/{pid}').exists() or \
            b'physint_ros.nodes' not in Path(f'/proc/{pid}/cmdline').read_bytes(), name
    assert node_processes(DOMAIN) == []
    assert all(how == 'exit 0' for how in summary['shutdown'].values()), summary['shutdown']


def test_the_run_writes_a_readable_mcap_and_a_plot(door_run):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    result, _, out = door_run
    summary = _summary(result.stdout)
    assert summary['record']['messages'] > 1000
    seen: dict[str, int] = {}
    with open(out / 'door.mcap', 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, ros_msg in reader.iter_decoded_messages(
                topics=['/physint/ft/wrench', '/physint/task/status', '/physint/plan',
                        '/physint/tactile/f1']):
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
            if channel.topic == '/physint/tactile/f1':
                assert (ros_msg.height, ros_msg.width) == (8, 5)
    assert seen.get('/physint/ft/wrench', 0) > 100
    assert seen.get('/physint/plan', 0) >= 1 and seen.get('/physint/task/status', 0) >= 1
    png = (out / 'door.png').read_bytes()
    assert png[:8] == b'\x89PNG\r\n\x1a\n' and len(png) > 10_000


def test_ctrl_c_stops_every_child(tmp_path):
    domain = DOMAIN + 1
    cmd = [sys.executable, '-m', 'physint_ros.cli.run', 'door_handle_turn', '--domain-id',
           str(domain), '--log-dir', str(tmp_path)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=cli_env(domain))
    deadline = time.monotonic() + 90
    while len(node_processes(domain)) < 5:                     # all five are up
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr[-2000:]
    summary = _summary(stdout)
    assert not summary['success']
    assert node_processes(domain) == []


def test_a_graph_that_does_not_come_up_fails_within_the_startup_deadline(tmp_path):
    domain = DOMAIN + 2
    start = time.monotonic()
    result = _run('door_handle_turn', '--startup-timeout', '0.5', '--log-dir', str(tmp_path),
                  domain=domain, timeout=120)
    assert result.returncode == 1
    summary = _summary(result.stdout)
    assert 'graph not ready after 0.5 s' in summary['reason']
    assert time.monotonic() - start < 60
    assert node_processes(domain) == []


def test_a_bad_scenario_is_refused_before_starting_anything(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('name: bad\nobjects: [office_door]\nsuccess: {joint: office_door/handle}\n'
                   'request: {object: office_door, part: handle, action: turn}\n')
    result = _run(str(bad), timeout=60)
    assert result.returncode == 2
    assert 'success.at_least: required' in result.stderr
