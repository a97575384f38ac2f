"""In-process and ROS agree on the same trials: the same scenario, the same seeds and the
same ±5° / ±2 cm bound give the same believed pose (core.episode's draw in both) and the
same judged outcome, on the same signals. A short run: two seeds of button_push through
the lockstep loop and through the five ROS processes (`physint-run`); the longer
agreement figure (physint-bench --transport inproc|ros) is in the README (the "One
episode" bullet)."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from physint_ros.sim.lockstep import run_named_scenario, summary
from ros_helpers import cli_env

DOMAIN = 98                     # apart from the other files' ranges (99: test_run_scenarios)
SCENARIO = 'button_push'
SEEDS = (0, 1)                  # fixed before the run
BOUND = dict(rotation_deg=5.0, translation_m=0.02)


def _ros(seed: int, tmp_path) -> dict:
    cmd = [sys.executable, '-m', 'physint_ros.cli.run', SCENARIO, '--rtf', '0.5',
           '--rotation-deg', '5.0', '--translation-m', '0.02', '--seed', str(seed),
           '--domain-id', str(DOMAIN), '--log-dir', str(tmp_path / f'logs{seed}')]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=240, env=cli_env(DOMAIN))
    lines = [ln for ln in out.stdout.strip().splitlines() if ln.startswith('{')]
    assert lines, out.stderr[-3000:]
    return json.loads(lines[-1])


@pytest.mark.parametrize('seed', SEEDS)
def test_same_seed_same_outcome_in_process_and_through_ros(seed, tmp_path):
    inproc = run_named_scenario(SCENARIO, seed=seed, record_every=50, **BOUND)
    ros = _ros(seed, tmp_path)
    assert ros['perception_error'] == inproc['perception_error']
    brief = (summary(inproc), {k: ros[k] for k in ('success', 'reason', 'checks',
                                                   'duration_s', 'peak_force_free_N')})
    assert ros['success'] == inproc['success'], brief
    assert ros['checks'] == inproc['checks'], brief
    # the same episode on the same clock (simulated s): the controllers' timing differs
    # only by the transport's latency
    assert abs(ros['duration_s'] - inproc['duration_s']) < 1.5, brief
    assert abs(ros['peak_force_free_N'] - inproc['peak_force_free_N']) < 1.0, brief
