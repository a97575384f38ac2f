"""Every scenario in-process at one seeded draw of believed-pose error (issue "every
interaction", Tests): ±5° / ±2 cm, the draw of trial 0 of the benchmark at --seed 0
(physint-bench's rule, `trial_seed(0, name, 0)`: fixed by the rule, not picked), F/T +
tactile, strict: success on the emulator's ground truth, every check of the scenario, and
no force beyond 1.2 x the plan's cap on the task axis.

The draws that fail are marked xfail(strict=True) with the measured reason, so a fix that
makes them pass shows up as XPASS (and fails the run until the mark is removed). The rates
over many draws are in docs/benchmarks.md. (This replaces test_lockstep_door's 3° / 1 cm
example at seed 2, which the door's palm offset changed from a success to "force cap not
reached"; the door's draw here succeeds.)
"""
from __future__ import annotations

import pytest

from physint_ros.cli.bench import trial_seed
from physint_ros.core.scenario import load_scenario
from physint_ros.sim.lockstep import run_named_scenario, summary

SCENARIOS = ('book_grasp', 'button_push', 'door_handle_turn', 'door_open', 'drawer_pull',
             'knob_turn', 'lift_large', 'lift_small', 'pick_place', 'slider_move',
             'sliding_door', 'sliding_door_unknown_sense')
# measured at this draw (2026-12-16; pick_place succeeds since 2026-12-21: a fingertip
# landed on the block's top moves G toward it, GraspController._landed_side; knob_turn
# since 2026-12-22: a turn's rotation centre follows the lateral compliance,
# TaskController._adapt_centre; sliding_door_unknown_sense since 2026-12-22: a fingertip
# landed on the 12 mm strip 4.8 mm short of the grasp is seen, landed_short_m 4 mm)
KNOWN: dict[str, str] = {}


@pytest.mark.parametrize('name', [pytest.param(n, marks=pytest.mark.xfail(
    strict=True, reason=KNOWN[n])) if n in KNOWN else n for n in SCENARIOS])
def test_scenario_succeeds_at_the_seeded_draw(name):
    res = run_named_scenario(name, rotation_deg=5.0, translation_m=0.02,
                             seed=trial_seed(0, name, 0), sensor_set='ft_tactile',
                             record_every=50)
    brief = summary(res)
    assert res['perception_error']['rotation_deg'] == 5.0, brief
    assert res['checks'] and all(res['checks'].values()), brief
    assert res['success'], brief
    assert res['peak_force_free_N'] <= 1.2 * res['force_cap_N'] + 1e-9, brief
    success = load_scenario(name).success
    if success.joint is not None:
        assert res['object_travel'] >= success.at_least, brief
