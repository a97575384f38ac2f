"""In-process lockstep: the door_handle_turn scenario in MuJoCo with the real controllers.

The scenario file (config/scenarios/door_handle_turn.yaml) carries the departures from
the defaults that the lockstep runs showed necessary (robot base at 0.7 m, the door
latched, handle spring 0.6 N m/rad), and the Barrett hook_power posture is the palm push
with the fingers curled away (config/hands/barrett.yaml); the plan comes from the planner.

Run `python test/test_lockstep_door.py` to print both result summaries.
"""
from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from physint_ros.core.episode import PHASES
from physint_ros.sim.lockstep import run_named_scenario, summary

SCENARIO = 'door_handle_turn'


def run_door(rotation_deg=0.0, translation_m=0.0, seed=0, sensor_set=None, record_every=5):
    return run_named_scenario(SCENARIO, rotation_deg=rotation_deg, translation_m=translation_m,
                              seed=seed, exact_error=True, sensor_set=sensor_set,
                              timeout_s=30.0, record_every=record_every)


def check_door_result(result):
    cap = result['force_cap_N']
    assert cap == pytest.approx(15.0), summary(result)
    assert result['final_phase'] == 'done', summary(result)
    assert 'force cap' in result['reason'], summary(result)
    assert result['object_travel'] >= 0.7, summary(result)
    assert result['peak_force_free_N'] >= 0.9 * cap, summary(result)
    assert result['peak_force_free_N'] <= 1.2 * cap, summary(result)
    assert result['success'], summary(result)


@pytest.fixture(scope='module')
def nominal():
    return run_door()


def test_door_handle_turn_succeeds(nominal):
    check_door_result(nominal)
    phases = nominal['phase_durations_s']
    assert phases['reaching'] > 0 and phases['grasping'] > 0 and phases['interacting'] > 0


def test_door_handle_turn_force_profile(nominal):
    """000 Fig. 6: the force rises to the handle's resistance, stays below the cap while
    the handle turns, then reaches the cap at the stop, where the task ends; the hand
    follows the handle round (its trajectory corrected by the contact forces)."""
    s = nominal['series']
    t, phase = np.array(s['t']), np.array(s['phase'])
    force, joint = np.array(s['force_free']), np.array(s['joint'])
    turning = (phase == PHASES.index('interacting')) & (joint < -0.1) & (joint > -0.6)
    assert turning.any()
    assert np.median(force[turning]) < 0.9 * nominal['force_cap_N']
    end = t[phase == PHASES.index('done')][0]
    assert joint[t <= end][-1] < -0.7


def test_same_seed_same_result():
    a = run_door(rotation_deg=3.0, translation_m=0.01, seed=2, record_every=50)
    b = run_door(rotation_deg=3.0, translation_m=0.01, seed=2, record_every=50)
    assert a['peak_force_free_N'] == b['peak_force_free_N']
    assert a['duration_s'] == b['duration_s']
    assert a['series'] == b['series']


def main() -> int:
    for err, seed in (((0.0, 0.0), 0), ((3.0, 0.01), 1)):
        result = run_door(*err, seed=seed)
        print(json.dumps(summary(result), indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
