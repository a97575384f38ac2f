"""Furniture anywhere: each object at several placements (positions, yaws, heights) across
and beyond the reachable workspace, in process with the whole-task check. Every placement
either succeeds on ground truth, or its plan is rejected before anything moves, within 1 s,
with a reason that names what is out of reach. Never a reach timeout."""
from __future__ import annotations


import numpy as np
import pinocchio as pin
import pytest

from physint_ros.core.scenario import load_scenario
from physint_ros.core.se3 import se3_from_xyz_rpy
from physint_ros.sim.lockstep import run_named_scenario

# (dx, dy, dz, dyaw) from the scenario's placement (m, rad)
PLACEMENTS = [(0.0, 0.0, 0.0, 0.0), (-0.10, 0.0, 0.0, 0.0), (0.10, 0.0, 0.0, 0.0),
              (0.0, -0.30, 0.0, 0.0), (0.0, 0.20, 0.0, 0.3), (0.0, 0.0, -0.20, 0.0),
              (0.0, 0.0, 0.15, -0.3), (0.60, 0.0, 0.0, 0.0)]
SWEEP = [('door_handle_turn', 'office_door'), ('button_push', 'control_panel'),
         ('drawer_pull', 'chest_of_drawers')]


def _placed(scenario: str, obj: str, dx, dy, dz, dyaw) -> pin.SE3:
    model = load_scenario(scenario).object(obj).model
    M = model.world_M_base
    yaw = float(pin.rpy.matrixToRpy(M.rotation)[2])
    return se3_from_xyz_rpy(M.translation + np.array([dx, dy, dz]), [0.0, 0.0, yaw + dyaw])


@pytest.mark.parametrize('scenario, obj', SWEEP)
def test_every_placement_succeeds_or_is_rejected_at_once(scenario, obj):
    outcomes = []
    for placement in PLACEMENTS:
        r = run_named_scenario(scenario, object_poses={obj: _placed(scenario, obj, *placement)})
        assert 'reach timeout' not in r['reason'], (placement, r['reason'])
        if r['plan_rejected']:
            assert r['reason'].startswith('plan rejected: ') and 'out of reach' in r['reason']
            assert r['duration_s'] == 0.0 and r['wall_time_s'] < 1.0, placement
            assert r['object_travel'] == pytest.approx(0.0, abs=1e-6)   # nothing moved
            outcomes.append('rejected')
        else:
            assert r['success'], (placement, r['reason'], r['checks'])
            outcomes.append('success')
    # the sweep spans the workspace: both outcomes occur, the nominal placement works
    assert outcomes[0] == 'success' and 'rejected' in outcomes and outcomes.count('success') >= 3
