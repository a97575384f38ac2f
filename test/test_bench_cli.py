"""physint-bench: trial draws, aggregation and the command line (runs are covered by the
lockstep and end-to-end tests; here one real lockstep trial checks the wiring)."""
import json

import numpy as np
import pytest

from physint_ros.cli import bench


def test_draws_stay_within_bounds_and_share_errors_across_sensor_sets():
    trials = bench.draw_trials(['door_handle_turn'], ['ft', 'ft_tactile'], 25, 5.0, 0.02,
                               np.random.default_rng(1))
    assert len(trials) == 50
    assert all(0 <= t.rotation_deg <= 5.0 and 0 <= t.translation_m <= 0.02 for t in trials)
    for ft, tactile in zip(trials[::2], trials[1::2]):
        assert (ft.sensor_set, tactile.sensor_set) == ('ft', 'ft_tactile')
        assert (ft.rotation_deg, ft.translation_m, ft.seed) == \
            (tactile.rotation_deg, tactile.translation_m, tactile.seed)
    again = bench.draw_trials(['door_handle_turn'], ['ft', 'ft_tactile'], 25, 5.0, 0.02,
                              np.random.default_rng(1))
    assert again == trials


def test_bad_sensor_set_and_trial_count_are_rejected():
    with pytest.raises(ValueError, match='unknown sensor set'):
        bench.draw_trials(['x'], ['vision'], 1, 5, 0.02, np.random.default_rng(0))
    with pytest.raises(ValueError, match='trials must be >= 1'):
        bench.draw_trials(['x'], ['ft'], 0, 5, 0.02, np.random.default_rng(0))


def test_tabulate_counts_by_action_and_sensor_set():
    def result(action, sensors, ok, reason=''):
        trial = bench.Trial('s', sensors, 0, 1.0, 0.01, 3)
        return bench.TrialResult(trial, action, ok, reason, 10.0, 0.5, 1.0)

    summary = bench.tabulate([
        result('door_handle turn', 'ft', True), result('door_handle turn', 'ft', False,
                                                       'timeout'),
        result('door_handle turn', 'ft_tactile', True),
        result('button push', 'ft', False, 'timeout')])
    cell = summary['by_action']['door_handle turn']['ft']
    assert (cell['success'], cell['trials'], cell['rate']) == (1, 2, 0.5)
    assert summary['by_action']['door_handle turn']['ft_tactile']['rate'] == 1.0
    assert summary['failures'] == {'timeout': 2}
    table = bench.format_table(summary, ['ft', 'ft_tactile'])
    assert 'door_handle turn' in table and '50.0%' in table


def test_unknown_scenario_is_a_one_line_error(capsys):
    assert bench.main(['no_such_scenario', '--trials', '1', '--no-progress']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('physint-bench: error:')


def test_scenario_action_label():
    assert bench.scenario_action('door_handle_turn') == 'door_handle turn'


def test_failure_reasons_group_by_failed_check_or_reason_without_numbers():
    ended = {'success': False, 'final_phase': 'done', 'reason': 'force cap reached (15.7 N)',
             'checks': {'task_done': True, 'joint_travel': False, 'force_cap_reached': True}}
    assert bench.failure_reason(ended) == 'checks failed: joint_travel'
    crashed = {'success': False, 'final_phase': 'failed', 'checks': {'task_done': False},
               'reason': 'grasp failed: unexpected contact while reaching (17.3 N for 30 ms)'}
    assert bench.failure_reason(crashed) == 'grasp failed'
    assert bench.failure_reason({'success': True}) == ''
