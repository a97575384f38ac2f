"""Faults in the whole graph: `physint-run door_handle_turn` (five node processes through
DDS, test/faults' domain) with a fault injected once the hand interacts with the handle,
watched by a probe on the same domain:

- the grasp controller killed (SIGKILL): the emulator's grasp channel goes silent and
  contributes zero within its watchdog, the task controller holds (its compensated wrench
  and grasp link came from the dead node), physint-run reports which process died and how
  and stops the other four cleanly (the watchdog's delay measured on the emulator's
  clock);
- the planner or the object-model server killed while the arm reaches (the plan is out):
  physint-run reports it and stops the rest; nothing moves beyond the cap meanwhile;
- the F/T stream silenced (the emulator's `fault_mute` parameter, set through its
  parameter service: a sensor cable pulled out, the emulator keeps stepping): both
  controllers hold at once and the run fails with a reason naming the wrench stream;
- the task controller killed and respawned (`physint-run --respawn task_controller`): the
  grasp controller holds the handle while it is gone, the new task controller counts the
  turn already done and finishes it, and the run succeeds on the handle's joint (its
  channel stopped within the watchdog meanwhile, as the grasp controller's).

In every case: no emulator safety stop, the raw wrist wrench stays below the safety cap,
every process ends. One run per fault (25-40 s each at real-time factor 0.5).
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from fault_helpers import (channel_off_after_last_command, channel_off_sim_after, DOMAIN,
                           first_zero_sim_after, node_processes, RESUME_KILL_AT_M, RTF,
                           run_with_fault, SAFETY_CAP_N, SLACK_S, WATCHDOG_S)


def common_checks(run: dict, returncode: int = 1) -> None:
    summary, seen = run['summary'], run['seen']
    assert run['returncode'] == returncode and summary['success'] == (returncode == 0), \
        summary['reason']
    statuses = [json.loads(m.data) for m in seen['emulator/status'].items]
    assert statuses and not any(s['stopped'] for s in statuses)
    forces = [np.linalg.norm([w.wrench.force.x, w.wrench.force.y, w.wrench.force.z])
              for w in seen['ft/wrench'].items]
    assert forces and max(forces) < SAFETY_CAP_N, max(forces)
    assert node_processes(DOMAIN) == []


def death_checks(run: dict, node: str) -> None:
    """`node` died by SIGKILL: the run failed naming it, the other four ended with exit 0."""
    summary = run['summary']
    common_checks(run)
    assert summary['reason'] == \
        f'{node} died (killed by SIGKILL, exit status -9) during the task', summary['reason']
    assert summary['shutdown'][node] == 'killed by SIGKILL'
    assert all(how == 'exit 0' for name, how in summary['shutdown'].items()
               if name != node), summary['shutdown']


def test_a_controller_killed_mid_task_is_reported_and_its_channel_stops(tmp_path):
    # the task controller's kill runs with --respawn (the last test): its channel stops
    # there too, and the report and stop of the rest are physint-run's same path
    run = run_with_fault('kill grasp_controller', tmp_path)
    death_checks(run, 'grasp_controller')
    seen, t = run['seen'], run['t_fault']
    # on the emulator's clock, from the dead controller's last twist: the watchdog, a
    # control period, and the probe's slack
    off = channel_off_after_last_command(seen, 'grasp', 'grasp/twist')
    assert off is not None and off <= WATCHDOG_S + 0.002 + SLACK_S * RTF, \
        (off, channel_off_sim_after(seen, 'grasp', t))
    # the task controller's wrench and grasp link came from the dead node: it holds
    # (simulated s, the graph's clock, as every delay here)
    stop = first_zero_sim_after(seen, 'task/twist', t)
    assert stop is not None and stop <= 0.1 + SLACK_S * RTF, stop


@pytest.mark.parametrize('node', ['interaction_planner', 'object_model_server'])
def test_a_server_killed_while_the_arm_reaches_is_reported_and_the_rest_stop(tmp_path,
                                                                             node):
    death_checks(run_with_fault(f'kill {node}', tmp_path, phase='reaching'), node)


def test_a_silenced_wrench_stream_stops_both_controllers_and_fails_naming_it(tmp_path):
    run = run_with_fault('mute wrench', tmp_path)
    summary, seen, t = run['summary'], run['seen'], run['t_fault']
    common_checks(run)
    assert 'input lost' in summary['reason'] and 'wrench' in summary['reason'], \
        summary['reason']
    for channel in ('grasp/twist', 'task/twist'):
        stop = first_zero_sim_after(seen, channel, t)
        assert stop is not None and stop <= 0.05 + 0.002 + 2 * SLACK_S * RTF, (channel, stop)
    assert all(how == 'exit 0' for how in summary['shutdown'].values()), summary['shutdown']


def test_a_respawned_task_controller_resumes_the_turn_from_where_it_was(tmp_path):
    """Killed mid-turn, restarted by physint-run with the request re-sent: the hand never
    lets go (no new reach, no release before the end), the restarted controller finds
    the turn partly done and the handle ends turned (the scenario's ground-truth judge)."""
    run = run_with_fault('kill task_controller', tmp_path,
                         run_args=('--respawn', 'task_controller'), at_travel=RESUME_KILL_AT_M)
    summary, seen, t = run['summary'], run['seen'], run['t_fault']
    common_checks(run, returncode=0)
    assert summary['restarts'] == {'task_controller': [
        'task_controller died (killed by SIGKILL, exit status -9) during the task']}
    assert all(how == 'exit 0' for how in summary['shutdown'].values()), summary['shutdown']
    # the dead task controller's channel stops within its watchdog (emulator's clock)
    off = channel_off_sim_after(seen, 'task', t)
    assert off is not None and off <= WATCHDOG_S + 0.002 + SLACK_S * RTF, off
    phases = [json.loads(m.data)['phase'] for m in seen['grasp/status'].since(0.0)]
    first = phases.index('interacting')
    assert set(phases[first:]) <= {'interacting', 'done'}, phases[first:]
    log = (tmp_path / 'logs' / 'task_controller.restart1.log').read_text()
    resumed = [ln for ln in log.splitlines() if 'resumed mid-task' in ln]
    assert resumed, log[-2000:]
    # the lever's grasp frame travels an arc of about 53 mm (a translational task); killed
    # at 22 mm of it (the dead controller's estimate), the new one measures about that
    done, goal = map(float, resumed[0].split('travel already done ')[1].split(' of '))
    assert 0.25 * goal < done < goal, resumed[0]
