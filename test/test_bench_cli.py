"""physint-bench: Wilson intervals, per-trial seeds, the runners' wiring, scheduling (serial,
--jobs, Ray give the same trials), the table, the plots and the exit codes. The cheap
`synthetic` runner covers the plumbing; one real button_push trial per sensor set checks
serial against --jobs 2 end to end."""
import json
import subprocess

from physint_ros.cli import bench
import pytest

WALL_CLOCK_KEYS = {'wall_time_s', 'elapsed_ms', 'wall_s'}


def outcome(value):
    """A result without its wall-clock figures (the only part that may differ between
    runs of one seed)."""
    if isinstance(value, dict):
        return {k: outcome(v) for k, v in value.items() if k not in WALL_CLOCK_KEYS}
    if isinstance(value, list):
        return [outcome(v) for v in value]
    return value


def outcomes(results):
    return [outcome({**vars(r), 'trial': vars(r.trial)}) for r in results]


# --- statistics -------------------------------------------------------------------------------
@pytest.mark.parametrize('k, n, lo, hi', [
    (0, 10, 0.0, 0.27754),       # upper = z^2 / (n + z^2) = 3.8416 / 13.8416
    (5, 10, 0.23659, 0.76341),   # 0.5 -+ 1.96 sqrt(2.5 + 0.9604) / 13.8416
    (10, 10, 0.72246, 1.0),
    (1, 10, 0.01788, 0.40416),   # (2.9208 -+ 1.96 sqrt(0.9 + 0.9604)) / 13.8416
    (0, 1, 0.0, 0.79346),        # 3.8416 / 4.8416
])
def test_wilson_interval_matches_hand_computed_values(k, n, lo, hi):
    assert bench.wilson_interval(k, n) == pytest.approx((lo, hi), abs=5e-5)


def test_wilson_interval_edge_cases():
    assert bench.wilson_interval(0, 0) == (0.0, 1.0)
    # a wider z widens the interval around the same centre
    lo90, hi90 = bench.wilson_interval(5, 10, z=1.645)
    assert 0.2366 < lo90 < 0.5 < hi90 < 0.7634
    with pytest.raises(ValueError, match='0 <= k <= n'):
        bench.wilson_interval(11, 10)


def test_mcnemar_exact_matches_hand_computed_values():
    assert bench.mcnemar_exact(0, 0) == 1.0
    assert bench.mcnemar_exact(0, 5) == pytest.approx(2 / 32)               # 2 * 0.5^5
    assert bench.mcnemar_exact(9, 1) == pytest.approx(2 * (1 + 10) / 1024)  # 2 P(X <= 1)
    assert bench.mcnemar_exact(3, 3) == 1.0


def test_paired_counts_by_trial_seed():
    outs = {(0, 'ft'): True, (0, 'ft_tactile'): True, (1, 'ft'): False,
            (1, 'ft_tactile'): True, (2, 'ft'): False, (2, 'ft_tactile'): False,
            (3, 'ft'): False, (3, 'ft_tactile'): True}
    results = [_result('door_open', s, i, ok, {}) for (i, s), ok in outs.items()]
    results.append(_result('button_push', 'ft', 0, True, {}))      # no partner: no row
    assert bench.paired(results) == [{
        'scenario': 'door_open', 'pairs': 4, 'both': 1, 'neither': 1, 'only_ft': 0,
        'only_ft_tactile': 2, 'mcnemar_p': 0.5}]


# --- trials and seeds -------------------------------------------------------------------------
def test_trial_seeds_are_per_trial_not_sequential_and_shared_by_sensor_sets():
    one = bench.make_trials(['door_open'], ['ft', 'ft_tactile'], 3, 5.0, 0.02, seed=7)
    two = bench.make_trials(['button_push', 'door_open'], ['ft', 'ft_tactile'], 5, 5.0, 0.02,
                            seed=7)
    assert [t for t in two if t.scenario == 'door_open'][:6] == one  # adding changes nothing
    for ft, tactile in zip(one[::2], one[1::2]):
        assert (ft.sensor_set, tactile.sensor_set) == ('ft', 'ft_tactile')
        assert ft.seed == tactile.seed and ft.index == tactile.index
    assert one[0].seed == bench.trial_seed(7, 'door_open', 0)
    assert bench.trial_seed(7, 'config/scenarios/door_open.yaml', 0) == one[0].seed
    seeds = {bench.trial_seed(s, n, i) for s in (0, 1) for n in ('a', 'b') for i in range(50)}
    assert len(seeds) == 200
    assert all(0 <= s < 2 ** 31 for s in seeds)   # the emulator node's int32 parameter
    assert all((t.max_rotation_deg, t.max_translation_m) == (5.0, 0.02) for t in two)


def test_bad_sensor_set_trial_count_and_seed_are_rejected():
    with pytest.raises(ValueError, match='unknown sensor set'):
        bench.make_trials(['x'], ['vision'], 1, 5, 0.02, 0)
    with pytest.raises(ValueError, match='trials must be >= 1'):
        bench.make_trials(['x'], ['ft'], 0, 5, 0.02, 0)
    with pytest.raises(ValueError, match='seed must be >= 0'):
        bench.make_trials(['x'], ['ft'], 1, 5, 0.02, -1)


def test_inproc_runner_passes_bounds_and_seed_for_the_runner_to_draw(monkeypatch):
    from physint_ros.sim import lockstep
    calls = []

    def fake(name, **kw):
        calls.append((name, kw))
        return {'success': True}

    monkeypatch.setattr(lockstep, 'run_named_scenario', fake)  # **kw: forwards to Lockstep
    trial = bench.Trial('button_push', 'ft', 0, 5.0, 0.02, 1234)
    assert bench.run_inproc(trial, 120) == {'success': True}
    assert calls == [('button_push', {'rotation_deg': 5.0, 'translation_m': 0.02,
                                      'seed': 1234, 'sensor_set': 'ft',
                                      'exact_error': False})]


def test_ros_runner_command_and_summary(monkeypatch):
    seen = []

    def fake_run(cmd, **kw):
        seen.append(cmd)
        return subprocess.CompletedProcess(cmd, 0, 'log line\n{"success": true, "x": 1}\n', '')

    monkeypatch.setattr(bench.subprocess, 'run', fake_run)
    trial = bench.Trial('door_open', 'ft_tactile', 3, 10.0, 0.04, 99)
    assert bench.run_ros(trial, 121) == {'success': True, 'x': 1}
    assert seen[0][-11:] == ['door_open', '--rotation-deg', '10.0', '--translation-m', '0.04',
                             '--seed', '99', '--sensor-set', 'ft_tactile', '--domain-id',
                             '121']


# --- scheduling -------------------------------------------------------------------------------
def test_windowed_scheduler_never_gives_two_in_flight_trials_one_slot():
    """Trials finish out of order (the newest in-flight first); every trial is yielded
    once, at most `jobs` run at once and no slot is held twice."""
    in_flight = {}
    log = []

    def submit(trial, slot):
        assert slot not in in_flight.values() and 0 <= slot < 3
        in_flight[trial.index] = slot
        log.append(len(in_flight))
        return trial.index

    def wait_any(handles):
        h = max(handles)
        del in_flight[h]
        return [(h, f'done {h}')]

    trials = [bench.Trial('s', 'ft', i, 5, 0.02, i) for i in range(10)]
    got = list(bench.run_windowed(trials, 3, submit, wait_any))
    assert sorted(got) == [(i, f'done {i}') for i in range(10)]
    assert max(log) == 3


def test_serial_jobs_and_ray_give_identical_trials():
    import ray   # a declared dependency: a missing ray fails this test
    trials = bench.make_trials(['button_push', 'door_open'], ['ft', 'ft_tactile'], 6, 5.0,
                               0.02, seed=11)
    serial = bench.run_trials(trials, 'synthetic')
    jobs = bench.run_trials(trials, 'synthetic', jobs=2)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        on_ray = bench.run_trials(trials, 'synthetic', jobs=2, cluster='ray')
    finally:
        ray.shutdown()
    assert [r.trial for r in serial] == trials
    assert outcomes(serial) == outcomes(jobs) == outcomes(on_ray)
    assert 0 < sum(r.success for r in serial) < len(serial)   # the seeds do matter


def test_real_trial_serial_equals_two_jobs(tmp_path, capsys):
    """One button_push trial per sensor set in process, serially and in 2 worker processes:
    the same results (but wall time), and the bounds reached the runner as bounds."""
    args = ['button_push', '--trials', '1', '--no-progress', '--seed', '3']
    assert bench.main([*args, '--json', str(tmp_path / 'a.json')]) in (0, 1)
    assert bench.main([*args, '--jobs', '2', '--json', str(tmp_path / 'b.json')]) in (0, 1)
    a, b = (json.loads((tmp_path / f).read_text()) for f in ('a.json', 'b.json'))
    assert outcome(a['trial_results']) == outcome(b['trial_results'])
    assert a['table'] == b['table']
    seed = bench.trial_seed(3, 'button_push', 0)
    for r in a['trial_results']:
        assert r['trial']['seed'] == seed
        assert r['result']['perception_error'] == {'rotation_deg': 5.0, 'translation_m': 0.02,
                                                   'seed': seed, 'exact': False}
        assert r['result']['series']['t']                    # trial 0 keeps its series
    assert [r['trial']['sensor_set'] for r in a['trial_results']] == ['ft', 'ft_tactile']


# --- table, plots, exit codes -----------------------------------------------------------------
def _result(scenario, sensors, index, ok, out):
    trial = bench.Trial(scenario, sensors, index, 5.0, 0.02, 3)
    return bench.to_result(trial, 'button push', {'success': ok, **out}, 1.0)


def test_table_rows_and_columns():
    results = [
        _result('button_push', 'ft', 0, True, {'duration_s': 8.0, 'peak_force_free_N': 5.0,
                                               'peak_force_constrained_N': 1.0}),
        _result('button_push', 'ft', 1, False, {'duration_s': 10.0,
                                                'peak_force_free_N': 7.0,
                                                'peak_force_constrained_N': 3.0,
                                                'reason': 'timeout (40 s)'}),
        _result('button_push', 'ft', 2, True, {'duration_s': 9.0, 'peak_force_free_N': 6.0,
                                               'peak_force_constrained_N': 2.0}),
        _result('button_push', 'ft_tactile', 0, True, {'duration_s': None})]
    rows = bench.tabulate(results)
    assert [(r['scenario'], r['sensor_set']) for r in rows] == \
        [('button_push', 'ft'), ('button_push', 'ft_tactile')]
    ft = rows[0]
    assert (ft['successes'], ft['trials'], ft['rate']) == (2, 3, pytest.approx(2 / 3))
    assert ft['ci95'] == pytest.approx(bench.wilson_interval(2, 3))
    assert (ft['median_duration_s'], ft['median_peak_force_free_N'],
            ft['max_peak_force_free_N'], ft['median_peak_force_constrained_N'],
            ft['max_peak_force_constrained_N']) == (9.0, 6.0, 7.0, 2.0, 3.0)
    assert ft['failures'] == {'timeout': 1}
    assert rows[1]['median_duration_s'] is None and rows[1]['rate'] == 1.0
    text = bench.format_table(rows).splitlines()
    assert text[0].split('  ')[0].strip() == 'scenario'
    assert [c.strip() for c in text[0].split('  ') if c.strip()] == list(bench.TABLE_COLUMNS)
    assert bench.table_cells(ft) == ['button_push', 'ft', '2/3', '67%', '21-94%', '9.0',
                                     '6.0', '7.0', '2.0', '3.0']
    md = bench.format_table(rows, markdown=True).splitlines()
    assert md[0] == '| ' + ' | '.join(bench.TABLE_COLUMNS) + ' |' and len(md) == 4
    assert md[3].startswith('| button_push | ft_tactile | 1/1 | 100% | 21-100% | - |')


def test_plots_one_bar_chart_and_a_force_profile_per_scenario_with_series(tmp_path):
    trials = bench.make_trials(['button_push', 'door_open'], ['ft', 'ft_tactile'], 2, 5.0,
                               0.02, seed=0)
    results = bench.run_trials(trials, 'synthetic')
    for r in results:                 # door_open as a ROS run would return it: no series
        if r.trial.scenario == 'door_open':
            r.result.pop('series', None)
    paths = bench.write_plots(results, bench.tabulate(results), tmp_path)
    assert [p.name for p in paths] == ['success_rates.png', 'force_button_push.png']
    assert all(p.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' for p in paths)


def test_an_all_success_cell_plots_and_its_interval_ends_at_one():
    """100/100: the Wilson bound is 1 exactly (rounding had left it 1e-16 below the rate,
    the error bar negative and matplotlib refusing it after a 2400-trial run)."""
    for n in (1, 7, 100, 1000):
        assert bench.wilson_interval(n, n)[1] == 1.0
        assert bench.wilson_interval(0, n)[0] == 0.0
        lo, hi = bench.wilson_interval(n, n)
        assert lo < 1.0


def test_a_failing_plot_does_not_lose_the_json(tmp_path, monkeypatch):
    def broken(*a, **k):
        raise ValueError('plot failed')
    monkeypatch.setattr(bench, 'write_plots', broken)
    out = tmp_path / 'trials.json'
    with pytest.raises(ValueError, match='plot failed'):
        bench.main(['button_push', '--trials', '2', '--sensor-sets', 'ft', '--transport',
                    'synthetic', '--json', str(out), '--plots', str(tmp_path), '--no-progress'])
    report = json.loads(out.read_text())
    assert len(report['trial_results']) == 2 and report['trials'] == 2


def test_min_success_exit_codes_and_json(tmp_path, capsys):
    args = ['button_push', 'door_open', '--transport', 'synthetic', '--trials', '20',
            '--no-progress', '--json', str(tmp_path / 'b.json')]
    assert bench.main(args) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    saved = json.loads((tmp_path / 'b.json').read_text())
    assert saved['table'] == report['table'] and len(saved['trial_results']) == 80
    worst = min(r['rate'] for r in report['table'])
    assert 0 < worst < 1
    assert bench.main([*args, '--min-success', str(worst)]) == 0            # at the threshold
    assert bench.main([*args, '--min-success', str(worst + 0.01)]) == 1      # a cell below it
    err = capsys.readouterr().err
    assert '< --min-success' in err
    assert bench.main(['no_such_scenario', '--min-success', '0', '--no-progress']) == 2
    assert bench.main([*args, '--min-success', '1.5']) == 2
    assert bench.main([*args, '--jobs', '0']) == 2
    assert bench.main([*args, '--transport', 'vision']) == 2                 # argparse


def test_unknown_scenario_is_a_one_line_error(capsys):
    assert bench.main(['no_such_scenario', '--trials', '1', '--no-progress']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('physint-bench: error:')


def test_all_and_mode_alias():
    args, trials = bench._setup(['--all', '--trials', '1', '--sensor-sets', 'ft',
                                 '--mode', 'lockstep'])
    assert args.transport == 'inproc'
    assert [t.scenario for t in trials] == bench.all_scenarios()
    assert 'button_push' in bench.all_scenarios()
    assert bench._setup(['button_push', '--mode', 'ros'])[0].transport == 'ros'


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
