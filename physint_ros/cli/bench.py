"""physint-bench: randomized trials of scenarios, with success rates that carry their
uncertainty.

A trial is (scenario, sensor set, index, error bounds, seed). The seed of trial i of a
scenario is SeedSequence((--seed, crc32(name), i)): adding a scenario or a trial leaves
every other trial as it was, and all sensor sets run the same seeds (a paired comparison).
The runner draws the believed-pose error from that seed within the bounds (a rotation
uniform in +-max-rotation-deg about a random axis, a translation uniform in
[0, max-translation-m] in a random direction) and runs the scenario in process
(`inproc`: MuJoCo + the real controller classes, faster than real time) or through
`physint-run` (`ros`: five processes, one ROS_DOMAIN_ID per concurrent trial). Trials run
serially, in `--jobs` local processes or as Ray tasks (`--cluster ray`); the results are
put back into trial order, so one seed gives one table however the trials ran.

    physint-bench door_handle_turn --trials 20 --sensor-sets ft,ft_tactile
    physint-bench --all --trials 100 --jobs 2 --plots out/ --json out/bench.json
    physint-bench button_push --transport ros --trials 3 --jobs 2
    physint-bench --all --trials 100 --cluster ray --ray-address auto --jobs 16

The table gives, by scenario x sensor set, successes/trials with the 95 % Wilson score
interval, the median simulated duration (all trials) and the median / max peak force along
the task direction (free axis) and across it (constrained axes); a second table pairs the
sensor sets trial by trial (exact McNemar test on the discordant pairs). The last line is
one JSON object of the figures. Exit status 0; 1 when a cell's success rate is below
--min-success; 2 on bad arguments or an unknown scenario.
"""
from __future__ import annotations

import argparse
from collections import Counter
import concurrent.futures as cf
from dataclasses import asdict, dataclass
import json
import math
import multiprocessing
import os
from pathlib import Path
import re
import statistics
import subprocess
import sys
import time
from typing import Any, Callable, Iterable, Iterator, Sequence
import zlib

import numpy as np

SENSOR_SETS = ('ft', 'ft_tactile')
TRANSPORTS = ('inproc', 'ros', 'synthetic')
DOMAIN_ID_MAX = 232          # the highest ROS_DOMAIN_ID Fast DDS maps to valid ports
ROS_TRIAL_TIMEOUT_S = 300.0
# (new result key, the lockstep key it replaces): read the new one, fall back to the old
# the episode's signals (core.episode), the same keys in-process and through ROS
FREE_FORCE_KEYS = ('peak_force_free_N',)
CONSTRAINED_FORCE_KEYS = ('peak_force_constrained_N',)
FREE_SERIES_KEYS = ('force_free',)
CONSTRAINED_SERIES_KEYS = ('force_constrained',)
TABLE_COLUMNS = ('scenario', 'sensors', 'success', 'rate', '95% CI', 'median t [s]',
                 'free F med [N]', 'free F max [N]', 'constr. F med [N]',
                 'constr. F max [N]')


@dataclass(frozen=True)
class Trial:
    """One randomized run; the runner draws the pose error from `seed` within the bounds."""

    scenario: str
    sensor_set: str
    index: int
    max_rotation_deg: float
    max_translation_m: float
    seed: int


@dataclass
class TrialResult:
    """A trial's figures for the table, and the runner's own result dict (`result`; its
    time series only for trial 0 of each scenario x sensor set, the one the plots use)."""

    trial: Trial
    action: str
    success: bool
    failure_reason: str
    duration_s: float | None
    peak_force_free_N: float | None
    peak_force_constrained_N: float | None
    wall_s: float
    result: dict


# --- statistics -------------------------------------------------------------------------------
def wilson_interval(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a success rate k/n: unlike the normal approximation it stays
    in [0, 1] and is not zero-width at 0/n or n/n, which is where small benches live."""
    if n <= 0:
        return 0.0, 1.0
    if not 0 <= k <= n:
        raise ValueError(f'wilson_interval: need 0 <= k <= n, got k={k}, n={n}')
    p = k / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    # at k = 0 / k = n the bound is 0 / 1 exactly (rounding left 100/100 at 1 - 1e-16,
    # below the rate, and the success plot's error bar negative: a 75 min bench lost)
    return (0.0 if k == 0 else max(0.0, centre - half)), \
        (1.0 if k == n else min(1.0, centre + half))


# --- trials -----------------------------------------------------------------------------------
def scenario_name(scenario: str) -> str:
    """The name a scenario's seeds and table row go by: a path's stem, else the name."""
    name = Path(scenario).name
    return name[:-5] if name.endswith('.yaml') else name


def trial_seed(seed: int, scenario: str, index: int) -> int:
    """Seed of trial `index` of `scenario`: a function of (seed, name, index) alone, so a
    trial's draw does not depend on which other scenarios or trials are in the bench.
    31 bits: the emulator node's `seed` parameter is a signed 32-bit integer."""
    entropy = [seed, zlib.crc32(scenario_name(scenario).encode()), index]
    return int(np.random.SeedSequence(entropy).generate_state(1, np.uint32)[0]) >> 1


def make_trials(scenarios: Sequence[str], sensor_sets: Sequence[str], trials: int,
                max_rotation_deg: float, max_translation_m: float, seed: int) -> list[Trial]:
    """The trial list, scenario-major; every sensor set gets each trial seed."""
    if trials < 1:
        raise ValueError(f'trials must be >= 1, got {trials}')
    if seed < 0:
        raise ValueError(f'seed must be >= 0, got {seed}')
    if max_rotation_deg < 0 or max_translation_m < 0:
        raise ValueError(f'error bounds must be >= 0, got {max_rotation_deg} deg, '
                         f'{max_translation_m} m')
    unknown = sorted(set(sensor_sets) - set(SENSOR_SETS))
    if unknown or not sensor_sets:
        raise ValueError(f'unknown sensor set(s) {unknown}; expected a subset of '
                         f'{list(SENSOR_SETS)}')
    return [Trial(scenario, s, i, float(max_rotation_deg), float(max_translation_m),
                  trial_seed(seed, scenario, i))
            for scenario in scenarios for i in range(trials) for s in sensor_sets]


def all_scenarios() -> list[str]:
    from physint_ros.resources import config_dir
    return sorted(p.stem for p in (config_dir() / 'scenarios').glob('*.yaml'))


def scenario_action(scenario: str) -> str:
    """`<class> <action>` label of a scenario's request (e.g. `door_handle turn`); loading
    it is also the early check that the scenario exists and is valid."""
    from physint_ros.core.classify import classify
    from physint_ros.core.scenario import load_scenario

    sc = load_scenario(scenario)
    labels = []
    for step in sc.steps():            # an object task: its steps, in order
        if hasattr(step, 'part_class'):  # a hand-written PhysicalInteractionTask
            labels.append(f'{step.part_class} {step.action}')
        else:
            labels.append(f'{classify(sc.object(step.object).model, step.part)} {step.action}')
    return ', then '.join(labels)


# --- runners: (trial, ROS domain id) -> result dict -------------------------------------------
def run_inproc(trial: Trial, domain_id: int) -> dict:
    """Lockstep in this process (no ROS: the domain is unused)."""
    from physint_ros.sim.lockstep import run_named_scenario
    return run_named_scenario(trial.scenario, rotation_deg=trial.max_rotation_deg,
                              translation_m=trial.max_translation_m, seed=trial.seed,
                              exact_error=False, sensor_set=trial.sensor_set)


def run_ros(trial: Trial, domain_id: int, timeout_s: float = ROS_TRIAL_TIMEOUT_S) -> dict:
    """One `physint-run` on its own ROS domain; its last stdout line is the summary."""
    cmd = [sys.executable, '-m', 'physint_ros.cli.run', trial.scenario,
           '--rotation-deg', repr(trial.max_rotation_deg),
           '--translation-m', repr(trial.max_translation_m),
           '--seed', str(trial.seed), '--sensor-set', trial.sensor_set,
           '--domain-id', str(domain_id)]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return {'success': False, 'reason': f'physint-run exceeded {timeout_s:.0f} s'}
    lines = [ln for ln in proc.stdout.strip().splitlines() if ln.startswith('{')]
    if not lines:
        tail = (proc.stderr.strip().splitlines() or ['no output'])[-1]
        return {'success': False, 'reason': f'physint-run printed no summary: {tail}'}
    return json.loads(lines[-1])


def run_synthetic(trial: Trial, domain_id: int) -> dict:
    """No simulation: the pose error drawn from the seed and bounds as the runners draw it,
    and an outcome that is a fixed function of it (success while the normalised error is
    within a sensor-set tolerance). It exercises the bench itself (seeds, scheduling,
    ordering, tables, plots) in microseconds; its numbers say nothing about the robot."""
    rng = np.random.default_rng(trial.seed)
    rotation = abs(rng.uniform(-1.0, 1.0))
    translation = rng.uniform(0.0, 1.0)
    error = max(rotation, translation)
    ok = error <= (0.8 if trial.sensor_set == 'ft_tactile' else 0.6)
    duration = 4.0 + 6.0 * error
    t = np.linspace(0.0, duration, 40)
    free = 10.0 * np.sin(np.pi * t / duration) ** 2
    constrained = 3.0 * error * np.sin(2 * np.pi * t / duration) ** 2
    return {'success': bool(ok), 'final_phase': 'done' if ok else 'failed',
            'reason': 'within tolerance' if ok else
            f'error beyond tolerance ({error:.2f})',
            'duration_s': duration, 'peak_force_free_N': float(free.max()),
            'peak_force_constrained_N': float(constrained.max()),
            'series': {'t': t.tolist(), 'force_free': free.tolist(),
                       'force_constrained': constrained.tolist()}}


RUNNERS: dict[str, Callable[[Trial, int], dict]] = {
    'inproc': run_inproc, 'ros': run_ros, 'synthetic': run_synthetic}


def execute_trial(trial: Trial, transport: str, domain_id: int) -> tuple[dict, float]:
    """Worker entry point (serial, process pool and Ray alike): a crashed trial is a failed
    trial, the bench goes on. Returns (result, wall s)."""
    t0 = time.perf_counter()
    try:
        out = dict(RUNNERS[transport](trial, domain_id))
    except Exception as err:
        out = {'success': False, 'reason': f'{type(err).__name__}: {err}'}
    if trial.index != 0:
        out.pop('series', None)   # only trial 0's series is plotted; the rest is bulk
    return out, time.perf_counter() - t0


# --- scheduling -------------------------------------------------------------------------------
def run_windowed(trials: Sequence[Trial], jobs: int, submit: Callable[[Trial, int], Any],
                 wait_any: Callable[[list], Iterable[tuple[Any, Any]]]
                 ) -> Iterator[tuple[int, Any]]:
    """At most `jobs` trials in flight, each holding a slot 0..jobs-1 no other in-flight
    trial holds: the slot picks the ROS domain, so concurrent trials never share one.
    `submit(trial, slot)` returns a handle, `wait_any(handles)` (handle, value) pairs of
    finished ones. Yields (trial index, value) in completion order."""
    free = list(range(jobs - 1, -1, -1))
    pending: dict[Any, tuple[int, int]] = {}
    queue = iter(enumerate(trials))
    while True:
        while free and (item := next(queue, None)) is not None:
            slot = free.pop()
            pending[submit(item[1], slot)] = (item[0], slot)
        if not pending:
            return
        for handle, value in wait_any(list(pending)):
            index, slot = pending.pop(handle)
            free.append(slot)
            yield index, value


def _serial(trials, transport, domain_base):
    for i, trial in enumerate(trials):
        yield i, execute_trial(trial, transport, domain_base)


def _processes(trials, transport, jobs, domain_base):
    """Local worker processes; 'spawn' so no MuJoCo / DDS state is forked into them."""
    ctx = multiprocessing.get_context('spawn')
    with cf.ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
        def submit(trial, slot):
            return pool.submit(execute_trial, trial, transport, domain_base + slot)

        def wait_any(futures):
            done, _ = cf.wait(futures, return_when=cf.FIRST_COMPLETED)
            return [(f, f.result()) for f in done]

        yield from run_windowed(trials, jobs, submit, wait_any)


def _export_package_path() -> None:
    """Put the directory this physint_ros was imported from first on PYTHONPATH, so local
    Ray workers run this checkout's code and not another install."""
    root = str(Path(__file__).resolve().parents[2])
    paths = [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p]
    if not paths or paths[0] != root:
        os.environ['PYTHONPATH'] = os.pathsep.join([root] + [p for p in paths if p != root])


def _ray(trials, transport, jobs, domain_base, address):
    """Ray remote tasks; an already initialised Ray is used as is and left running."""
    import ray
    started = not ray.is_initialized()
    if started and address:
        ray.init(address=address, log_to_driver=False)
    elif started:
        _export_package_path()
        ray.init(num_cpus=jobs, include_dashboard=False, log_to_driver=False)
    try:
        remote = ray.remote(num_cpus=1)(execute_trial)

        def submit(trial, slot):
            return remote.remote(trial, transport, domain_base + slot)

        def wait_any(refs):
            done, _ = ray.wait(refs, num_returns=1)
            return [(ref, ray.get(ref)) for ref in done]

        yield from run_windowed(trials, jobs, submit, wait_any)
    finally:
        if started:
            ray.shutdown()


def _figure(out: dict, keys: Sequence[str]) -> float | None:
    for key in keys:
        if out.get(key) is not None:
            return float(out[key])
    return None


def failure_reason(out: dict) -> str:
    """Why a trial failed, as a label that groups: the scenario's failed success checks
    when the run ended normally (e.g. `checks failed: joint_travel`), else the run's reason
    without its numbers (`grasp controller failed`)."""
    if out.get('success'):
        return ''
    failed = sorted(k for k, ok in (out.get('checks') or {}).items() if not ok)
    if failed and out.get('final_phase', 'done') == 'done':
        return 'checks failed: ' + ', '.join(failed)
    reason = re.sub(r'\s*\([^)]*\d[^)]*\)', '', str(out.get('reason', '')))
    return reason.split(':')[0].strip() or 'unknown'


def to_result(trial: Trial, action: str, out: dict, wall_s: float) -> TrialResult:
    return TrialResult(trial, action, bool(out.get('success')), failure_reason(out),
                       _figure(out, ('duration_s',)), _figure(out, FREE_FORCE_KEYS),
                       _figure(out, CONSTRAINED_FORCE_KEYS), wall_s, out)


def run_trials(trials: Sequence[Trial], transport: str = 'inproc', *, jobs: int = 1,
               cluster: str | None = None, ray_address: str | None = None,
               domain_base: int = 120, progress: bool = False) -> list[TrialResult]:
    """Run every trial (serially, in `jobs` processes, or on Ray) and return the results in
    trial order, whatever order they finished in."""
    trials = list(trials)
    actions = {s: scenario_action(s) for s in dict.fromkeys(t.scenario for t in trials)}
    if cluster == 'ray':
        stream = _ray(trials, transport, jobs, domain_base, ray_address)
    elif jobs > 1:
        stream = _processes(trials, transport, jobs, domain_base)
    else:
        stream = _serial(trials, transport, domain_base)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(trials), unit='trial', file=sys.stderr, dynamic_ncols=True)
    slots: list[TrialResult | None] = [None] * len(trials)
    ok = 0
    for i, (out, wall) in stream:
        slots[i] = to_result(trials[i], actions[trials[i].scenario], out, wall)
        ok += slots[i].success
        if bar is not None:
            bar.update()
            bar.set_postfix_str(f'{ok} ok')
    if bar is not None:
        bar.close()
    return slots  # type: ignore[return-value]  (every slot is filled)


# --- table ------------------------------------------------------------------------------------
def _median(values: Iterable[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return statistics.median(vals) if vals else None


def _max(values: Iterable[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return max(vals) if vals else None


def tabulate(results: Sequence[TrialResult]) -> list[dict]:
    """One row per scenario x sensor set (in trial order): counts, rate, Wilson 95 %
    interval, median duration, median / max peak forces, grouped failure reasons."""
    cells: dict[tuple[str, str], list[TrialResult]] = {}
    for r in results:
        cells.setdefault((scenario_name(r.trial.scenario), r.trial.sensor_set), []).append(r)
    rows = []
    for (scenario, sensors), rs in cells.items():
        k, n = sum(r.success for r in rs), len(rs)
        lo, hi = wilson_interval(k, n)
        rows.append({
            'scenario': scenario, 'action': rs[0].action, 'sensor_set': sensors,
            'max_rotation_deg': rs[0].trial.max_rotation_deg,
            'max_translation_m': rs[0].trial.max_translation_m,
            'successes': k, 'trials': n, 'rate': k / n, 'ci95': [lo, hi],
            'median_duration_s': _median(r.duration_s for r in rs),
            'median_peak_force_free_N': _median(r.peak_force_free_N for r in rs),
            'max_peak_force_free_N': _max(r.peak_force_free_N for r in rs),
            'median_peak_force_constrained_N': _median(r.peak_force_constrained_N for r in rs),
            'max_peak_force_constrained_N': _max(r.peak_force_constrained_N for r in rs),
            'failures': dict(Counter(r.failure_reason for r in rs
                                     if not r.success).most_common())})
    return rows


def failures(results: Sequence[TrialResult]) -> dict[str, int]:
    return dict(Counter(r.failure_reason for r in results if not r.success).most_common())


def mcnemar_exact(b: int, c: int) -> float:
    """Two-sided exact McNemar p-value of b vs c discordant pairs (a binomial test at 1/2):
    the paired test for two sensor sets run on the same seeds; concordant pairs carry no
    information about the difference."""
    n = b + c
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, i) for i in range(min(b, c) + 1)) / 2 ** n
    return min(1.0, 2 * tail)


def paired(results: Sequence[TrialResult]) -> list[dict]:
    """Per scenario, the trials run with both sensor sets on one seed: how many succeeded
    with both, with neither, with only one; and the exact McNemar p of the difference."""
    a, b = SENSOR_SETS
    outcome: dict[str, dict[int, dict[str, bool]]] = {}
    for r in results:
        by_index = outcome.setdefault(scenario_name(r.trial.scenario), {})
        by_index.setdefault(r.trial.index, {})[r.trial.sensor_set] = r.success
    rows = []
    for scenario, by_index in outcome.items():
        pairs = [(o[a], o[b]) for o in by_index.values() if a in o and b in o]
        if not pairs:
            continue
        only_a = sum(x and not y for x, y in pairs)
        only_b = sum(y and not x for x, y in pairs)
        rows.append({'scenario': scenario, 'pairs': len(pairs),
                     'both': sum(x and y for x, y in pairs),
                     'neither': sum(not x and not y for x, y in pairs),
                     'only_ft': only_a, 'only_ft_tactile': only_b,
                     'mcnemar_p': mcnemar_exact(only_a, only_b)})
    return rows


def format_paired(rows: Sequence[dict], markdown: bool = False) -> str:
    """The paired comparison ft vs ft_tactile, as text or a markdown table."""
    head = ('scenario', 'pairs', 'both ok', 'neither', 'only ft', 'only ft_tactile',
            'McNemar p')
    body = [[r['scenario'], str(r['pairs']), str(r['both']), str(r['neither']),
             str(r['only_ft']), str(r['only_ft_tactile']), f'{r["mcnemar_p"]:.3g}']
            for r in rows]
    if markdown:
        return '\n'.join(['| ' + ' | '.join(head) + ' |', '|---|' + '---:|' * (len(head) - 1)]
                         + ['| ' + ' | '.join(c) + ' |' for c in body])
    widths = [max(len(x) for x in col) for col in zip(head, *body)]
    fmt = '  '.join(f'{{:<{w}}}' if i == 0 else f'{{:>{w}}}' for i, w in enumerate(widths))
    return '\n'.join([fmt.format(*head)] + [fmt.format(*c) for c in body])


def _num(v: float | None, fmt: str = '.1f') -> str:
    return '-' if v is None else format(v, fmt)


def table_cells(row: dict) -> list[str]:
    """A row's cells, in TABLE_COLUMNS order."""
    lo, hi = row['ci95']
    return [row['scenario'], row['sensor_set'], f'{row["successes"]}/{row["trials"]}',
            f'{100 * row["rate"]:.0f}%', f'{100 * lo:.0f}-{100 * hi:.0f}%',
            _num(row['median_duration_s']),
            _num(row['median_peak_force_free_N']), _num(row['max_peak_force_free_N']),
            _num(row['median_peak_force_constrained_N']),
            _num(row['max_peak_force_constrained_N'])]


def format_table(rows: Sequence[dict], markdown: bool = False) -> str:
    """The table as aligned text, or as a GitHub markdown table."""
    body = [table_cells(r) for r in rows]
    if markdown:
        lines = ['| ' + ' | '.join(TABLE_COLUMNS) + ' |',
                 '|' + '|'.join(['---'] * 2 + ['---:'] * (len(TABLE_COLUMNS) - 2)) + '|']
        return '\n'.join(lines + ['| ' + ' | '.join(c) + ' |' for c in body])
    widths = [max(len(x) for x in col) for col in zip(TABLE_COLUMNS, *body)]
    fmt = '  '.join(f'{{:<{w}}}' if i < 2 else f'{{:>{w}}}' for i, w in enumerate(widths))
    lines = [fmt.format(*TABLE_COLUMNS), '-' * (sum(widths) + 2 * (len(widths) - 1))]
    return '\n'.join(lines + [fmt.format(*c) for c in body])


def below_threshold(rows: Sequence[dict], min_success: float) -> list[dict]:
    return [r for r in rows if r['rate'] < min_success]


# --- plots ------------------------------------------------------------------------------------
def plot_success_rates(rows: Sequence[dict], path: Path) -> Path:
    """Grouped bars: success rate by scenario, one bar per sensor set, Wilson 95 % bars."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    scenarios = list(dict.fromkeys(r['scenario'] for r in rows))
    sets = list(dict.fromkeys(r['sensor_set'] for r in rows))
    width = 0.8 / len(sets)
    fig, ax = plt.subplots(figsize=(max(6.0, 0.9 * len(scenarios) + 2), 4.2))
    for j, s in enumerate(sets):
        cells = {r['scenario']: r for r in rows if r['sensor_set'] == s}
        xs = [i + (j - (len(sets) - 1) / 2) * width for i, sc in enumerate(scenarios)
              if sc in cells]
        cs = [cells[sc] for sc in scenarios if sc in cells]
        rates = [c['rate'] for c in cs]
        err = [[max(0.0, c['rate'] - c['ci95'][0]) for c in cs],
               [max(0.0, c['ci95'][1] - c['rate']) for c in cs]]
        ax.bar(xs, rates, width, yerr=err, capsize=3, label=s)
        for x, c in zip(xs, cs):
            ax.text(x, 0.02, f'{c["successes"]}/{c["trials"]}', ha='center', va='bottom',
                    fontsize=7, rotation=90)
    r0 = rows[0]
    ax.set_title(f'success rate, ±{r0["max_rotation_deg"]:g} deg / '
                 f'±{100 * r0["max_translation_m"]:g} cm (bars: Wilson 95 %)')
    ax.set_xticks(range(len(scenarios)), scenarios, rotation=30, ha='right')
    ax.set_ylim(0, 1.05)
    ax.set_ylabel('success rate')
    ax.legend(title='sensors', fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _series(series: dict, keys: Sequence[str]) -> list[float] | None:
    return next((series[k] for k in keys if series.get(k)), None)


def plot_force_profile(scenario: str, results: Sequence[TrialResult], path: Path) -> Path | None:
    """Force along the task direction (free) and across it (constrained) vs time of the
    scenario's trial 0, one line style per sensor set; None without a time series (ROS)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    firsts = [r for r in results if scenario_name(r.trial.scenario) == scenario
              and r.trial.index == 0 and (r.result.get('series') or {}).get('t')]
    if not firsts:
        return None
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for r, style in zip(firsts, ('-', '--', ':')):
        s = r.result['series']
        for keys, colour, label in ((FREE_SERIES_KEYS, 'C0', 'free (along task)'),
                                    (CONSTRAINED_SERIES_KEYS, 'C3', 'constrained (across)')):
            ys = _series(s, keys)
            if ys is not None:
                ax.plot(s['t'], ys, style, color=colour, lw=1,
                        label=f'{label}, {r.trial.sensor_set}')
    cap = firsts[0].result.get('force_cap_N')
    if cap:
        ax.axhline(cap, color='0.5', lw=0.8, ls='-.', label=f'force cap {cap:g} N')
    t0 = firsts[0].trial
    ax.set_title(f'{scenario}: trial 0 (seed {t0.seed}, bounds ±{t0.max_rotation_deg:g} deg'
                 f' / ±{100 * t0.max_translation_m:g} cm)', fontsize=9)
    ax.set_xlabel('t [s] (simulated)')
    ax.set_ylabel('force [N]')
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_plots(results: Sequence[TrialResult], rows: Sequence[dict], out_dir: Path
                ) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [plot_success_rates(rows, out_dir / 'success_rates.png')]
    for scenario in dict.fromkeys(r['scenario'] for r in rows):
        p = plot_force_profile(scenario, results, out_dir / f'force_{scenario}.png')
        if p is not None:
            paths.append(p)
    return paths


# --- command line -----------------------------------------------------------------------------
def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='physint-bench', description=__doc__.split('\n\n')[0])
    p.add_argument('scenarios', nargs='*', help='scenario names (config/scenarios/) or paths '
                   '(default: door_handle_turn)')
    p.add_argument('--all', action='store_true', help='every scenario in config/scenarios')
    p.add_argument('--trials', type=int, default=10, help='trials per scenario x sensor set')
    p.add_argument('--transport', choices=TRANSPORTS, default=None,
                   help='inproc (lockstep, default), ros (physint-run), synthetic (no '
                   'simulation: an outcome drawn from the seed, to test the bench itself)')
    p.add_argument('--mode', choices=('lockstep', 'ros'), help=argparse.SUPPRESS)
    p.add_argument('--sensor-sets', default='ft,ft_tactile',
                   help='comma-separated subset of ft,ft_tactile')
    p.add_argument('--max-rotation-deg', type=float, default=5.0,
                   help='bound of the believed-pose rotation error (deg)')
    p.add_argument('--max-translation-m', type=float, default=0.02,
                   help='bound of the believed-pose translation error (m)')
    p.add_argument('--seed', type=int, default=0, help='bench seed (>= 0)')
    p.add_argument('--jobs', type=int, default=1,
                   help='trials run at once (worker processes, or Ray tasks in flight)')
    p.add_argument('--cluster', choices=('ray',), default=None,
                   help='run trials as Ray tasks (local Ray with --jobs CPUs unless '
                   '--ray-address)')
    p.add_argument('--ray-address', default=None, help='Ray cluster address (e.g. auto)')
    p.add_argument('--domain-base', type=int, default=120,
                   help='ROS_DOMAIN_ID of job slot 0 (slot k: base + k)')
    p.add_argument('--min-success', type=float, default=None, metavar='R',
                   help='exit 1 if any scenario x sensor set success rate is below R')
    p.add_argument('--plots', type=Path, default=None, metavar='DIR', help='write PNGs here')
    p.add_argument('--json', dest='json_path', type=Path, default=None,
                   help='every trial result and the table')
    p.add_argument('--no-progress', action='store_true')
    return p


def _check_args(args: argparse.Namespace) -> None:
    """Raise ValueError on an argument combination the parser cannot reject by itself."""
    if args.jobs < 1:
        raise ValueError(f'--jobs must be >= 1, got {args.jobs}')
    if args.ray_address and args.cluster != 'ray':
        raise ValueError('--ray-address needs --cluster ray')
    if args.min_success is not None and not 0.0 <= args.min_success <= 1.0:
        raise ValueError(f'--min-success must be in [0, 1], got {args.min_success}')
    if args.all and args.scenarios:
        raise ValueError('give scenario names or --all, not both')
    if args.transport and args.mode:
        raise ValueError('--mode is the old name of --transport; give one')
    last = args.domain_base + args.jobs - 1
    if args.domain_base < 0 or last > DOMAIN_ID_MAX:
        raise ValueError(f'ROS domains {args.domain_base}..{last} are outside '
                         f'0..{DOMAIN_ID_MAX}')


def _setup(argv: Sequence[str] | None) -> tuple[argparse.Namespace, list[Trial]]:
    args = _parser().parse_args(argv)
    _check_args(args)
    args.transport = args.transport or {'lockstep': 'inproc', 'ros': 'ros'}.get(
        args.mode, 'inproc')
    scenarios = all_scenarios() if args.all else (args.scenarios or ['door_handle_turn'])
    sensor_sets = [s.strip() for s in args.sensor_sets.split(',') if s.strip()]
    trials = make_trials(scenarios, sensor_sets, args.trials, args.max_rotation_deg,
                         args.max_translation_m, args.seed)
    for scenario in scenarios:
        scenario_action(scenario)  # fail before any trial runs
    return args, trials


def _report(args, argv, results: list[TrialResult], rows: list[dict], wall: float) -> dict:
    ok = sum(r.success for r in results)
    return {'command': ['physint-bench', *argv], 'transport': args.transport,
            'cluster': args.cluster, 'jobs': args.jobs, 'seed': args.seed,
            'trials_per_cell': args.trials, 'trials': len(results), 'success': ok,
            'success_rate': ok / len(results), 'wall_s': round(wall, 2),
            'max_rotation_deg': args.max_rotation_deg,
            'max_translation_m': args.max_translation_m,
            'table': rows, 'paired': paired(results), 'failures': failures(results)}


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args, trials = _setup(argv)
    except SystemExit as exit_:        # argparse: usage errors are 2, --help is 0
        return int(exit_.code or 0)
    except (ValueError, FileNotFoundError) as err:
        print(f'physint-bench: error: {err}', file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    results = run_trials(trials, args.transport, jobs=args.jobs, cluster=args.cluster,
                         ray_address=args.ray_address, domain_base=args.domain_base,
                         progress=not args.no_progress)
    rows = tabulate(results)
    report = _report(args, argv, results, rows, time.perf_counter() - t0)
    print(format_table(rows))
    if report['paired']:
        print(format_paired(report['paired']))
    if report['failures']:
        print('failures: ' + ', '.join(f'{k} x{v}' for k, v in report['failures'].items()))
    trial_dicts = [{**asdict(r), 'trial': asdict(r.trial)} for r in results]

    def write_json() -> None:
        if args.json_path:
            args.json_path.parent.mkdir(parents=True, exist_ok=True)
            args.json_path.write_text(json.dumps({**report, 'trial_results': trial_dicts}))
    write_json()          # before the plots: a plot that fails does not lose the trials
    if args.plots:
        report['plots'] = [str(p) for p in write_plots(results, rows, args.plots)]
        write_json()
    print(json.dumps(report))
    low = below_threshold(rows, args.min_success) if args.min_success is not None else []
    for r in low:
        print(f'physint-bench: {r["scenario"]} / {r["sensor_set"]}: success rate '
              f'{r["rate"]:.3f} < --min-success {args.min_success}', file=sys.stderr)
    return 1 if low else 0


if __name__ == '__main__':
    sys.exit(main())
