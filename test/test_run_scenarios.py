"""Every scenario end to end through the five ROS processes (`physint-run NAME`), judged on
the emulator's ground truth, plus a plan the planner rejects through DDS before anything
moves. One domain, used by one run at a time (each run must leave no process behind)."""
from __future__ import annotations

import json
import subprocess
import sys
import time

import pytest
import yaml

from physint_ros.resources import config_dir
from ros_helpers import cli_env, node_processes

DOMAIN = 99                    # apart from the other files' ranges (1-98, 100-231)
RUN_DEADLINE_S = 240.0
# The scenarios that succeed in process (test_lockstep_*.py) and through ROS; the door
# handle and pick and place have their own files (test_run_door.py, test_run_pick_place.py).
# sliding_door_unknown_sense (the tip pinch, travel 0.28 m) joined on 2026-12-22: 3 of 3
# runs through ROS succeeded (0.271-0.274 m) with a 2-job benchmark loading both cores; it
# had stopped at panda_joint5's limit at 0.274 m in 1 of 2 runs on 2026-12-16.
# `make test` runs one scenario per task kind the door and pick-and-place runs leave out: an
# object task of two steps with a release between them (door_open), an angular task
# (knob_turn), a one-finger force press (button_push) and a lift (lift_small); the rest
# (40-85 s each at rtf 0.5) are marked slow and run in `make test-all`, which keeps
# `make test` inside its budget on a 2-core CI machine (their in-process runs stay in
# test_lockstep_*.py).
SLOW = pytest.mark.slow
SCENARIOS = [pytest.param('book_grasp', marks=SLOW), 'button_push', 'door_open',
             pytest.param('drawer_pull', marks=SLOW), 'knob_turn',
             pytest.param('lift_large', marks=SLOW), 'lift_small',
             pytest.param('slider_move', marks=SLOW), pytest.param('sliding_door', marks=SLOW),
             pytest.param('sliding_door_unknown_sense', marks=SLOW)]


def _run(scenario: str, tmp_path) -> tuple[dict, subprocess.CompletedProcess, float]:
    start = time.monotonic()
    # rtf 0.5: on 2 shared cores the controllers then get twice the CPU per simulated s
    cmd = [sys.executable, '-m', 'physint_ros.cli.run', scenario, '--rtf', '0.5',
           '--domain-id', str(DOMAIN), '--log-dir', str(tmp_path / 'logs')]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=RUN_DEADLINE_S,
                            env=cli_env(DOMAIN))
    lines = [ln for ln in result.stdout.strip().splitlines() if ln.strip()]
    assert lines, ('physint-run printed nothing on stdout', result.stderr[-3000:])
    return json.loads(lines[-1]), result, time.monotonic() - start


@pytest.mark.parametrize('scenario', SCENARIOS)
def test_scenario_succeeds_through_ros(scenario, tmp_path):
    summary, result, elapsed = _run(scenario, tmp_path)
    assert summary['success'], (summary, result.stderr[-3000:])
    assert result.returncode == 0
    assert all(summary['checks'].values()), summary['checks']
    success = yaml.safe_load((config_dir() / 'scenarios' / f'{scenario}.yaml').read_text()
                             )['success']
    if 'at_least' in success:                               # ground truth, sim/object_joints
        assert summary['object_travel'] >= success['at_least']
    assert summary['emulator']['stopped'] is False, summary['emulator']
    assert elapsed < RUN_DEADLINE_S and node_processes(DOMAIN) == []
    assert all(how == 'exit 0' for how in summary['shutdown'].values()), summary['shutdown']


def test_an_unreachable_plan_is_rejected_through_ros_before_anything_moves(tmp_path):
    """The door-handle scenario on the default 0.5 m pedestal: the pre-grasp above the
    handle is out of the arm's reach (the scenario raises the base for that reason)."""
    data = yaml.safe_load((config_dir() / 'scenarios' / 'door_handle_turn.yaml').read_text())
    data['robot'] = {'base': {'xyz': [0.0, 0.0, 0.5], 'rpy': [0, 0, 0]}}
    data['objects'][0]['model'] = str(config_dir() / 'objects' / 'office_door.yaml')
    path = tmp_path / 'door_low_base.yaml'
    path.write_text(yaml.safe_dump(data))
    summary, result, elapsed = _run(str(path), tmp_path)
    assert not summary['success'] and result.returncode != 0
    assert summary['reason'].startswith('planning failed: office_door/handle turn: out of '
                                        'reach'), summary['reason']
    assert 'no IK solution' in summary['reason'] or 'limit' in summary['reason']
    # nothing moved but the spring-loaded handle settling on its stop (0.6 mrad measured)
    assert summary['object_travel'] == pytest.approx(0.0, abs=2e-3)
    assert node_processes(DOMAIN) == []
