"""Every scenario, in process (lockstep) and through the five ROS processes (physint-run),
at zero believed-pose error and at one seeded draw of the papers' error bound.

    .venv/bin/python bench/scenario_table.py [--ros] [--seed 1] [--rotation-deg 5]
                                             [--translation-m 0.02] [SCENARIO ...]

Success is the scenarios' own ground-truth judge in both transports. The draw: in process
the believed pose is off by exactly the bound (a rotation of `--rotation-deg` about an axis
and a translation of `--translation-m` in a direction drawn from the seed); through ROS the
object-model server draws within the bound from the same seed with its own sampler, so the
two columns are not the same draw (one sampler for both is issue "One pipeline, one judge").
Prints a table, then one JSON line with every result.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

from physint_ros.resources import config_dir
from physint_ros.sim.lockstep import run_named_scenario

KEYS = ('success', 'reason', 'object_travel', 'duration_s')


def scenarios() -> list[str]:
    return sorted(p.stem for p in (config_dir() / 'scenarios').glob('*.yaml'))


def inproc(name: str, rot: float, trans: float, seed: int) -> dict:
    t0 = time.perf_counter()
    try:
        r = run_named_scenario(name, rotation_deg=rot, translation_m=trans, seed=seed,
                               record_every=100)
    except ValueError as err:                  # a scenario lockstep cannot run
        return {'success': False, 'reason': f'not run: {err}', 'object_travel': None,
                'duration_s': None, 'wall_s': time.perf_counter() - t0}
    out = {k: r.get(k) for k in KEYS}
    out['wall_s'] = round(time.perf_counter() - t0, 1)
    return out


def ros(name: str, rot: float, trans: float, seed: int, domain: int) -> dict:
    t0 = time.perf_counter()
    cmd = [sys.executable, '-m', 'physint_ros.cli.run', name, '--rtf', '0.5',
           '--domain-id', str(domain), '--seed', str(seed),
           '--rotation-deg', str(rot), '--translation-m', str(trans)]
    env = dict(os.environ)
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env)
    lines = [ln for ln in proc.stdout.splitlines() if ln.strip()]
    try:
        summary = json.loads(lines[-1])
    except (IndexError, json.JSONDecodeError):
        return {'success': False, 'reason': f'no summary: {proc.stderr[-300:]}',
                'object_travel': None, 'duration_s': None,
                'wall_s': round(time.perf_counter() - t0, 1)}
    return {'success': summary.get('success'), 'reason': summary.get('reason'),
            'object_travel': summary.get('object_travel'),
            'duration_s': summary.get('duration_s'),
            'wall_s': round(time.perf_counter() - t0, 1)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('names', nargs='*')
    parser.add_argument('--ros', action='store_true', help='also run each through ROS')
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--rotation-deg', type=float, default=5.0)
    parser.add_argument('--translation-m', type=float, default=0.02)
    parser.add_argument('--domain-id', type=int, default=99)
    args = parser.parse_args()
    names = args.names or scenarios()
    rows = []
    for name in names:
        row = {'scenario': name}
        for label, rot, trans in (('zero', 0.0, 0.0),
                                  ('draw', args.rotation_deg, args.translation_m)):
            row[f'inproc_{label}'] = inproc(name, rot, trans, args.seed)
            if args.ros:
                row[f'ros_{label}'] = ros(name, rot, trans, args.seed, args.domain_id)
            print(name, label, json.dumps({k: v for k, v in row.items() if label in k}),
                  file=sys.stderr, flush=True)
        rows.append(row)
    cols = [c for c in ('inproc_zero', 'inproc_draw', 'ros_zero', 'ros_draw') if c in rows[0]]
    print(f'{"scenario":28s} ' + ' '.join(f'{c:>12s}' for c in cols))
    for row in rows:
        cells = []
        for c in cols:
            r = row[c]
            travel = r['object_travel']
            cells.append(f'{"ok" if r["success"] else "FAIL":>4s} '
                         f'{"" if travel is None else f"{travel:.3f}":>7s}')
        print(f'{row["scenario"]:28s} ' + ' '.join(f'{c:>12s}' for c in cells))
    print(json.dumps(rows))
    return 0


if __name__ == '__main__':
    sys.exit(main())
