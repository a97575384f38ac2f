"""physint-bench: many randomized trials of scenarios, with a success table.

Each trial draws a believed-pose error (a rotation of up to `--max-rotation-deg` about a
random axis and a translation of up to `--max-translation-m` in a random direction, the
DESIGN.md default ±5° / ±2 cm) from a seeded numpy Generator, runs the scenario in
process (lockstep: MuJoCo + the real controller classes, faster than real time) or
through ROS (`physint-run`, five processes), and scores it on ground truth. The table
gives the success rate by action and by sensor set (F/T only, F/T + tactile).

    physint-bench door_handle_turn --trials 20 --sensor-sets ft,ft_tactile
    physint-bench door_handle_turn --mode ros --trials 3

The last line printed is one JSON object of the figures.
"""
from __future__ import annotations

import argparse
from collections import Counter, defaultdict
from dataclasses import asdict, dataclass
import json
import re
import subprocess
import sys
import time
from typing import Callable, Iterable, Sequence

import numpy as np

SENSOR_SETS = ('ft', 'ft_tactile')


@dataclass(frozen=True)
class Trial:
    """One randomized run: which scenario, with which sensors and which pose error."""

    scenario: str
    sensor_set: str
    index: int
    rotation_deg: float
    translation_m: float
    seed: int


@dataclass
class TrialResult:
    trial: Trial
    action: str
    success: bool
    reason: str
    peak_force_N: float
    object_travel: float
    wall_s: float


def draw_trials(scenarios: Sequence[str], sensor_sets: Sequence[str], trials: int,
                max_rotation_deg: float, max_translation_m: float,
                rng: np.random.Generator) -> list[Trial]:
    """The trial list: for each scenario and trial index one error draw, shared by every
    sensor set so the sensor sets are compared on the same perturbations."""
    if trials < 1:
        raise ValueError(f'trials must be >= 1, got {trials}')
    unknown = sorted(set(sensor_sets) - set(SENSOR_SETS))
    if unknown:
        raise ValueError(f'unknown sensor set(s) {unknown}; expected {list(SENSOR_SETS)}')
    out = []
    for scenario in scenarios:
        for i in range(trials):
            rot = float(rng.uniform(0.0, max_rotation_deg))
            trans = float(rng.uniform(0.0, max_translation_m))
            seed = int(rng.integers(0, 2**31 - 1))
            out.extend(Trial(scenario, s, i, rot, trans, seed) for s in sensor_sets)
    return out


def scenario_action(scenario: str) -> str:
    """`<class> <action>` label of a scenario's request (e.g. `door_handle turn`)."""
    from physint_ros.core.classify import classify
    from physint_ros.core.scenario import load_scenario

    sc = load_scenario(scenario)
    steps = sc.steps()
    step = steps[0]
    if hasattr(step, 'part_class'):  # a hand-written PhysicalInteractionTask
        return f'{step.part_class} {step.action}'
    model = sc.object(step.object).model
    return f'{classify(model, step.part)} {step.action}'


def run_lockstep_trial(trial: Trial) -> dict:
    from physint_ros.sim.lockstep import run_named_scenario
    return run_named_scenario(trial.scenario, rotation_deg=trial.rotation_deg,
                              translation_m=trial.translation_m, seed=trial.seed,
                              sensor_set=trial.sensor_set)


def run_ros_trial(trial: Trial, timeout_s: float = 240.0) -> dict:
    """One `physint-run` with the trial's error bound, seed and sensor set; its last line."""
    cmd = [sys.executable, '-m', 'physint_ros.cli.run', trial.scenario,
           '--rotation-deg', repr(trial.rotation_deg),
           '--translation-m', repr(trial.translation_m),
           '--seed', str(trial.seed), '--sensor-set', trial.sensor_set]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return {'success': False, 'reason': f'physint-run exceeded {timeout_s:.0f} s'}
    lines = [ln for ln in proc.stdout.strip().splitlines() if ln.startswith('{')]
    if not lines:
        tail = (proc.stderr.strip().splitlines() or ['no output'])[-1]
        return {'success': False, 'reason': f'physint-run printed no summary: {tail}'}
    return json.loads(lines[-1])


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


def run_trials(trials: Iterable[Trial], runner: Callable[[Trial], dict],
               progress: bool = True) -> list[TrialResult]:
    trials = list(trials)
    actions: dict[str, str] = {}
    results = []
    iterator = trials
    if progress:
        from tqdm import tqdm
        iterator = tqdm(trials, unit='trial', file=sys.stderr, dynamic_ncols=True)
    for trial in iterator:
        if trial.scenario not in actions:
            actions[trial.scenario] = scenario_action(trial.scenario)
        t0 = time.perf_counter()
        try:
            out = runner(trial)
        except Exception as err:  # a crashed trial is a failed trial, the bench goes on
            out = {'success': False, 'reason': f'{type(err).__name__}: {err}'}
        results.append(TrialResult(
            trial, actions[trial.scenario], bool(out.get('success')), failure_reason(out),
            float(out.get('peak_force_N', 0.0) or 0.0), float(out.get('object_travel', 0.0) or 0.0),
            time.perf_counter() - t0))
        if progress:
            ok = sum(r.success for r in results)
            iterator.set_postfix_str(f'{ok}/{len(results)} ok')
    return results


def tabulate(results: Sequence[TrialResult]) -> dict:
    """Success counts by action x sensor set, and the failure reasons."""
    table: dict[str, dict[str, list[int]]] = defaultdict(lambda: defaultdict(lambda: [0, 0]))
    reasons: Counter = Counter()
    for r in results:
        cell = table[r.action][r.trial.sensor_set]
        cell[0] += int(r.success)
        cell[1] += 1
        if not r.success:
            reasons[r.reason] += 1
    return {'by_action': {a: {s: {'success': c[0], 'trials': c[1], 'rate': c[0] / c[1]}
                              for s, c in sets.items()} for a, sets in table.items()},
            'failures': dict(reasons.most_common())}


def format_table(summary: dict, sensor_sets: Sequence[str]) -> str:
    header = f'{"action":<28}' + ''.join(f'{s:>16}' for s in sensor_sets)
    lines = [header, '-' * len(header)]
    for action, sets in summary['by_action'].items():
        row = f'{action:<28}'
        for s in sensor_sets:
            cell = sets.get(s)
            row += f'{"-":>16}' if cell is None else \
                f'{cell["success"]:>5}/{cell["trials"]:<3} {100 * cell["rate"]:5.1f}%'
        lines.append(row)
    if summary['failures']:
        lines.append('failures: ' + ', '.join(f'{k} x{v}' for k, v in summary['failures'].items()))
    return '\n'.join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog='physint-bench', description=__doc__.split('\n\n')[0])
    p.add_argument('scenarios', nargs='*', default=['door_handle_turn'],
                   help='scenario names (config/scenarios/) or paths')
    p.add_argument('--trials', type=int, default=10, help='trials per scenario')
    p.add_argument('--mode', choices=('lockstep', 'ros'), default='lockstep')
    p.add_argument('--sensor-sets', default='ft,ft_tactile',
                   help='comma-separated subset of ft,ft_tactile')
    p.add_argument('--max-rotation-deg', type=float, default=5.0)
    p.add_argument('--max-translation-m', type=float, default=0.02)
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--json', dest='json_path', help='write every trial result to this file')
    p.add_argument('--no-progress', action='store_true')
    args = p.parse_args(argv)
    sensor_sets = [s.strip() for s in args.sensor_sets.split(',') if s.strip()]
    try:
        trials = draw_trials(args.scenarios, sensor_sets, args.trials, args.max_rotation_deg,
                             args.max_translation_m, np.random.default_rng(args.seed))
        for scenario in args.scenarios:
            scenario_action(scenario)  # fail early on a bad scenario
    except (ValueError, FileNotFoundError) as err:
        print(f'physint-bench: error: {err}', file=sys.stderr)
        return 2
    runner = run_lockstep_trial if args.mode == 'lockstep' else run_ros_trial
    t0 = time.perf_counter()
    results = run_trials(trials, runner, progress=not args.no_progress)
    wall = time.perf_counter() - t0
    summary = tabulate(results)
    print(format_table(summary, sensor_sets))
    if args.json_path:
        with open(args.json_path, 'w') as f:
            json.dump([{**asdict(r), 'trial': asdict(r.trial)} for r in results], f, indent=1)
    ok = sum(r.success for r in results)
    print(json.dumps({'mode': args.mode, 'trials': len(results), 'success': ok,
                      'success_rate': ok / len(results), 'wall_s': round(wall, 2),
                      'wall_per_trial_s': round(wall / len(results), 3),
                      'max_rotation_deg': args.max_rotation_deg,
                      'max_translation_m': args.max_translation_m, **summary}))
    return 0


if __name__ == '__main__':
    sys.exit(main())
