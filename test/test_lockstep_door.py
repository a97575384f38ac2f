"""In-process lockstep: the door-handle turn in MuJoCo with the real controller classes.

The scene is the door_handle_turn scenario's door, robot and plan, with four documented
departures from the shared files (each reported to their owners), because as committed
the scenario cannot succeed whatever the controllers do:

1. Robot base at z = 0.7 m instead of the 0.5 m pedestal: with the palm down, the
   pre-grasp 0.1 m above the handle (flange at ~1.27 m) is out of the Panda's reach from
   0.5 m (panda_joint4 at its limit; measured with the core's kinematics).
2. The door latched (Coulomb friction 30 N m instead of 0.5): a closed door does not
   swing while its handle is turned; with 0.5 N m the 1 N side loads of the grasp open it
   and carry the handle away from the hand.
3. Handle spring 0.6 N m/rad instead of 1.5: the planner grasps the middle of the handle,
   5.1 cm from its pivot, so 1.5 N m/rad needs 24 N at the stop (the cap of 15 N is met
   at 0.5 rad, short of the 0.7 rad criterion); 0.6 gives the "~10 N at the grip" that the
   object file's comment describes.
4. The hook-power preshape with f1/f2 spread to 90 deg and curled (they close toward each
   other beside the handle) and f3 straight: the configured preshape (f3 folded at
   1.6/0.8 rad) puts f3's tip 6 cm out along X_G, into the door face, before the
   pre-grasp is reached; straight f1/f2 reach 12.6 cm, below the handle at the 10 cm
   pre-grasp.

Run `python test/test_lockstep_door.py` to print both result summaries.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from physint_msgs_py.records import TaskRequest
from physint_ros.core.object_model import object_model_from_dict
from physint_ros.core.planner import plan as make_plan
from physint_ros.sim.lockstep import run_scenario_lockstep, SuccessSpec, summary

CONFIG = Path(__file__).resolve().parent.parent / 'config'
BASE = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.7]))
DOOR_POSE = {'xyz': [0.75, 0.30, 0.0], 'rpy': [0.0, 0.0, -1.5708]}
HOOK_PRESHAPE = {'spread': 0.0, 'f1_prox': 2.3, 'f1_dist': 0.8, 'f2_prox': 2.3,
                 'f2_dist': 0.8, 'f3_prox': 2.3, 'f3_dist': 0.8}
HOOK_CLOSE: dict = {}
SUCCESS = SuccessSpec(joint='office_door/handle', at_least=0.7, force_cap=True,
                      reach_fraction=0.9, max_overshoot=0.2)


def door_setup():
    """(plan, [door model]) of the door-handle turn, with the departures listed above."""
    data = yaml.safe_load((CONFIG / 'objects' / 'office_door.yaml').read_text())
    data['pose'] = DOOR_POSE
    parts = {p['name']: p for p in data['parts']}
    parts['door']['dynamics']['friction'] = 30.0
    parts['handle']['dynamics']['spring'] = 0.6
    door = object_model_from_dict(data, 'office_door (latched, spring 0.6)')
    request = TaskRequest(object='office_door', part='handle', action='turn', sense='-')
    plan = make_plan(door, request)
    plan.hand_joint_targets = dict(HOOK_PRESHAPE)
    return plan, [door]


def run_door(rotation_deg=0.0, translation_m=0.0, seed=0, sensor_set='ft_tactile'):
    plan, objects = door_setup()
    return run_scenario_lockstep(
        plan, objects, world_M_base=BASE, seed=seed, timeout_s=30.0, success=SUCCESS,
        perception_error={'rotation_deg': rotation_deg, 'translation_m': translation_m},
        sensor_set=sensor_set, record_every=10,
        grasp_params={'close_targets': HOOK_CLOSE})


def check_door_result(result):
    cap = result['force_cap_N']
    assert result['final_phase'] == 'done', summary(result)
    assert 'force cap' in result['reason'], summary(result)
    assert result['object_travel'] >= 0.7, summary(result)
    assert result['peak_force_along_task_N'] >= 0.9 * cap, summary(result)
    assert result['peak_force_along_task_N'] <= 1.2 * cap, summary(result)
    assert result['success'], summary(result)


@pytest.fixture(scope='module')
def nominal():
    return run_door()


def test_door_handle_turn_succeeds(nominal):
    check_door_result(nominal)
    phases = nominal['phase_durations_s']
    assert phases['reaching'] > 0 and phases['grasping'] > 0 and phases['interacting'] > 0


def test_door_handle_turn_force_profile(nominal):
    """000 Fig. 6: the force rises to the handle's resistance, then to the cap at the
    stop, where the task ends; the hand follows the handle round (lateral correction)."""
    s = nominal['series']
    t, phase = np.array(s['t']), np.array(s['phase'])
    force, joint = np.array(s['force_task_filtered']), np.array(s['joint'])
    turning = (phase == 3) & (joint < -0.1) & (joint > -0.6)
    assert turning.any()
    assert np.median(force[turning]) < 0.9 * nominal['force_cap_N']
    end = t[phase == 4][0]
    assert joint[t <= end][-1] < -0.7


def test_door_handle_turn_with_perception_error():
    result = run_door(rotation_deg=3.0, translation_m=0.01, seed=1)
    check_door_result(result)


def test_same_seed_same_result():
    a = run_door(rotation_deg=3.0, translation_m=0.01, seed=2)
    b = run_door(rotation_deg=3.0, translation_m=0.01, seed=2)
    assert a['peak_force_along_task_N'] == b['peak_force_along_task_N']
    assert a['duration_s'] == b['duration_s']


def main() -> int:
    for err in ((0.0, 0.0), (3.0, 0.01)):
        result = run_door(*err, seed=1 if err[0] else 0)
        print(json.dumps(summary(result), indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
