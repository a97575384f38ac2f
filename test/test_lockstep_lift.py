"""Lifts in process (DESIGN.md, Scenarios and success: lift_small, lift_large): the planner's
lift (small -> cylindrical_precision, large -> cylindrical_power, adopted by the Barrett lift
postures) raises each box off the side table by at least 0.10 m and holds it 2 s after the
task ends, the box moving less than 5 mm in the hand: all judged on the emulator's ground
truth (the box's body pose, the true hand frame), strict, at zero perception error."""
import pytest

from physint_ros.sim.lockstep import run_named_scenario


@pytest.mark.parametrize('scenario, posture', [('lift_small', 'lift_precision'),
                                               ('lift_large', 'lift_power')])
def test_lift_raised_held_without_slip(scenario, posture):
    r = run_named_scenario(scenario)
    assert r['success'], (r['reason'], r['checks'])
    assert r['checks'] == {'task_done': True, 'lift_height': True, 'lift_held': True,
                           'lift_no_slip': True}
    assert r['lift_rise_m'] >= 0.10            # the lowest rise over the whole hold
    assert r['lift_slip_m'] < 0.005            # box motion in the hand frame over the hold
    assert r['lift_held_s'] >= 2.0 - 1e-6
    assert r['plan_rejected'] == ''
    assert set(r['finger_states'].values()) == {'contact'}   # every pad felt the box
    assert r['feasibility']['feasible']
