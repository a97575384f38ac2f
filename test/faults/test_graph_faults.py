"""Faults in the whole graph: `physint-run door_handle_turn` (five node processes through
DDS, test/faults' domain) with a fault injected once the hand interacts with the handle,
watched by a probe on the same domain:

- the grasp controller killed (SIGKILL): the emulator's grasp channel goes silent and
  contributes zero within its watchdog, the task controller holds (its compensated wrench
  and grasp link came from the dead node), physint-run reports which process died and how
  and stops the other four cleanly;
- the task controller killed: the same for the task channel;
- the F/T stream silenced (the emulator's `fault_mute` parameter, set through its
  parameter service: a sensor cable pulled out, the emulator keeps stepping): both
  controllers hold at once and the run fails with a reason naming the wrench stream.

In every case: no emulator safety stop, the raw wrist wrench stays below the safety cap,
every process ends. One run per fault (about 40 s each at real-time factor 0.5).
"""
from __future__ import annotations

import json
from pathlib import Path
import subprocess
import sys
import time

from geometry_msgs.msg import TwistStamped, WrenchStamped
import numpy as np
import pytest
from std_msgs.msg import String

from fault_helpers import (DOMAIN, first_zero_after, Inbox, kill_node, node_processes,
                           set_parameter, SLACK_S)
from physint_msgs_py.records import TaskStatus
from physint_ros.nodes.common import QOS_COMMAND, QOS_SENSOR, QOS_STATUS
from ros_helpers import cli_env, Graph

RTF = 0.5
WATCHDOG_S = 0.05           # sim s (config/params/mujoco_emulator.yaml)
SAFETY_CAP_N = 80.0
INTERACT_DEADLINE_S = 150.0
END_DEADLINE_S = 90.0


def run_with_fault(fault: str, tmp: Path) -> dict:
    """physint-run with `fault` injected 0.3 s (wall) into the interaction; what the probe
    saw and the run's summary."""
    out, err = open(tmp / 'stdout', 'w'), open(tmp / 'stderr', 'w')
    cmd = [sys.executable, '-m', 'physint_ros.cli.run', 'door_handle_turn', '--rtf', str(RTF),
           '--domain-id', str(DOMAIN), '--log-dir', str(tmp / 'logs'),
           '--set', 'mujoco_emulator:rate_status:=100.0']
    proc = subprocess.Popen(cmd, stdout=out, stderr=err, env=cli_env(DOMAIN))
    g = Graph(DOMAIN, 'graph_fault_probe')
    seen = {'grasp/status': Inbox(g, String, '/physint/grasp/status', QOS_STATUS),
            'emulator/status': Inbox(g, String, '/physint/emulator/status', QOS_STATUS),
            'grasp/twist': Inbox(g, TwistStamped, '/physint/grasp/twist', QOS_COMMAND),
            'task/twist': Inbox(g, TwistStamped, '/physint/task/twist', QOS_COMMAND),
            'ft/wrench': Inbox(g, WrenchStamped, '/physint/ft/wrench', QOS_SENSOR)}

    def interacting():
        for msg in seen['grasp/status'].items[-5:]:
            try:
                if TaskStatus.from_json(msg.data).phase == 'interacting':
                    return True
            except ValueError:
                pass
        return False
    try:
        assert g.wait_for(lambda: interacting() or proc.poll() is not None,
                          INTERACT_DEADLINE_S), 'the hand never interacted'
        assert proc.poll() is None, (tmp / 'stderr').read_text()[-3000:]
        g.spin_for(0.3)
        t_fault = time.monotonic()
        if fault.startswith('kill '):
            kill_node(DOMAIN, fault.split()[1])
        elif fault == 'mute wrench':
            result = set_parameter(g, 'mujoco_emulator', 'fault_mute', ['wrench'])
            assert result.successful, result.reason
        t_end = time.monotonic() + END_DEADLINE_S
        while proc.poll() is None and time.monotonic() < t_end:
            g.spin_for(0.1)
        if proc.poll() is None:
            proc.kill()
            pytest.fail(f'physint-run did not end within {END_DEADLINE_S} s after {fault}')
    finally:
        out.close()
        err.close()
        g.close()
    lines = [ln for ln in (tmp / 'stdout').read_text().splitlines() if ln.strip()]
    return {'summary': json.loads(lines[-1]), 'returncode': proc.returncode, 'seen': seen,
            't_fault': t_fault, 'stderr': (tmp / 'stderr').read_text()}


def channel_off_after(seen, channel: str, t: float) -> float | None:
    """Wall s from `t` to the first emulator status without `channel` among the active."""
    for msg, r in zip(seen['emulator/status'].items, seen['emulator/status'].times):
        if r >= t and channel not in json.loads(msg.data)['active_channels']:
            return r - t
    return None


def common_checks(run: dict) -> None:
    summary, seen = run['summary'], run['seen']
    assert run['returncode'] == 1 and not summary['success']
    statuses = [json.loads(m.data) for m in seen['emulator/status'].items]
    assert statuses and not any(s['stopped'] for s in statuses)
    forces = [np.linalg.norm([w.wrench.force.x, w.wrench.force.y, w.wrench.force.z])
              for w in seen['ft/wrench'].items]
    assert forces and max(forces) < SAFETY_CAP_N, max(forces)
    assert node_processes(DOMAIN) == []


@pytest.mark.parametrize('node, channel, other', [
    ('grasp_controller', 'grasp', 'task'), ('task_controller', 'task', 'grasp')])
def test_a_controller_killed_mid_task_is_reported_and_its_channel_stops(tmp_path, node,
                                                                        channel, other):
    run = run_with_fault(f'kill {node}', tmp_path)
    summary, seen, t = run['summary'], run['seen'], run['t_fault']
    common_checks(run)
    assert summary['reason'] == \
        f'{node} died (killed by SIGKILL, exit status -9) during the task', summary['reason']
    assert summary['shutdown'][node] == 'killed by SIGKILL'
    assert all(how == 'exit 0' for name, how in summary['shutdown'].items()
               if name != node), summary['shutdown']
    off = channel_off_after(seen, channel, t)
    assert off is not None and off <= (WATCHDOG_S + 0.002) / RTF + SLACK_S, off
    if node == 'grasp_controller':
        # the task controller's wrench and grasp link came from the dead node: it holds
        stop = first_zero_after(seen['task/twist'], t)
        assert stop is not None and stop <= 0.1 / RTF + SLACK_S, stop


def test_a_silenced_wrench_stream_stops_both_controllers_and_fails_naming_it(tmp_path):
    run = run_with_fault('mute wrench', tmp_path)
    summary, seen, t = run['summary'], run['seen'], run['t_fault']
    common_checks(run)
    assert 'input lost' in summary['reason'] and 'wrench' in summary['reason'], \
        summary['reason']
    for channel in ('grasp/twist', 'task/twist'):
        stop = first_zero_after(seen[channel], t)
        assert stop is not None and stop <= (0.05 + 0.002) / RTF + 2 * SLACK_S, (channel, stop)
    assert all(how == 'exit 0' for how in summary['shutdown'].values()), summary['shutdown']
