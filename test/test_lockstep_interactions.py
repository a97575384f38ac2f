"""In-process lockstep: drawer pull, mushroom button push and knob turn with the Barrett
adaptor's postures (config/hands/barrett.yaml), at zero perception error.

Each scenario is planned by the planner and run against the MuJoCo emulator with the real
controllers; success is judged on the emulator's ground truth (the object's joint travel,
`object_travel`, and the result's `checks`), with the scenario's own thresholds:

- drawer_pull: the pull hook (distal links behind the bar) pulls the top drawer to its
  stop, where the 15 N force cap ends the task (>= 0.15 m required);
- button_push: the f3 tip presses the 40 mm mushroom cap, too wide for the 33 mm
  opening, through its travel at the 5 N reference (>= 7 of its 8 mm);
- knob_turn: the f3 tip presses the 40 mm knob's face (6 N) and turns it by friction
  (>= 90 degrees; one grasp's quarter turn planned).

Run `python test/test_lockstep_interactions.py` to print the result summaries.
"""
from __future__ import annotations

import json
import sys

import pytest

from physint_ros.sim.lockstep import run_named_scenario, summary

# scenario -> (Barrett posture, ground-truth travel required (the scenario's success), reason)
SCENARIOS = {
    'drawer_pull': ('pull_hook', 0.15, 'force cap reached'),
    'button_push': ('one_finger_frontal', 0.007, 'force reference held'),
    'knob_turn': ('one_finger_frontal', 1.5708, 'travel done'),
}


@pytest.fixture(scope='module', params=sorted(SCENARIOS))
def result(request):
    return request.param, run_named_scenario(request.param, rotation_deg=0.0,
                                             translation_m=0.0, record_every=50)


def test_scenario_succeeds_on_ground_truth(result):
    name, res = result
    _, at_least, reason = SCENARIOS[name]
    brief = summary(res)
    assert res['checks'].get('joint_travel') is True, brief
    assert res['checks'].get('task_done') is True, brief
    assert all(res['checks'].values()), brief
    assert res['object_travel'] >= at_least, brief
    assert res['final_phase'] == 'done', brief
    assert reason in res['reason'], brief
    assert res['success'], brief


@pytest.mark.parametrize('name', sorted(SCENARIOS))
def test_the_planned_posture_is_the_one_the_hand_can_do(name):
    from physint_ros.core.planner import plan
    from physint_ros.core.scenario import load_scenario
    sc = load_scenario(name)
    step = sc.steps()[0]
    assert plan(sc.object(step.object).model, step).hand_posture == SCENARIOS[name][0]


def test_forces_stay_within_the_plan(result):
    """No collision on the way in (the old palm push met the drawer at 73 N) and no
    force beyond the safety margin of the 15 N cap."""
    name, res = result
    assert res['peak_force_N'] <= 1.2 * res['force_cap_N'], summary(res)
    assert 'unexpected contact' not in res['grasp_reason'], summary(res)


def main() -> int:
    ok = True
    for name in sorted(SCENARIOS):
        res = run_named_scenario(name, record_every=50)
        brief = {k: res[k] for k in ('success', 'reason', 'checks', 'object_travel',
                                     'peak_force_N', 'peak_force_along_task_N',
                                     'peak_torque_Nm', 'duration_s')}
        print(name, json.dumps(brief))
        ok &= res['success']
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
