"""The papers' own protocol, beside their numbers: 001 §6.2.3's door opening under set
rotation errors, with force only and with force + touch.

    python bench/paper_protocol.py [scenario ...] [--angle-deg 5] [--sensor-sets ft,ft_tactile]

001 §6.2.3 (the UJI service robot's sliding door): "manually set rotational errors of up
to 5 deg. in all of the axes of the initial estimation of the object pose. For each error
(positive and negative), on each axis, the task was executed" with force alone, vision-
force and vision-force-tactile: 6 trials each; success = the door opened over 25 cm.
Force alone 3/6, vision-force 5/6, vision-force-tactile 6/6. We have no vision modality:
F/T (`ft`) against F/T + tactile (`ft_tactile`).

Here: per scenario (default sliding_door, the papers' door, and book_grasp, 001 §6.3 /
002, for which the papers give no count), per sensor set, 6 in-process trials: the
believed pose of the scenario's first object is the true one rotated by +-angle about the
X, Y and Z axes of its frame O, nothing else wrong (no translation, the other objects
exact: `run_named_scenario(pose_errors=...)`). Success on ground truth as everywhere
(core.episode). Prints one row per trial, the table beside the papers', and last one
JSON line.
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
import sys

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from physint_ros.core.scenario import load_scenario  # noqa: E402
from physint_ros.sim.lockstep import run_named_scenario  # noqa: E402

# 001 §6.2.3, door opening at +-5 deg about each axis: successes of 6
PAPER = {'sliding_door': {'F (001)': 3, 'VF (001)': 5, 'VFT (001)': 6}}
AXES = {'X': (1.0, 0.0, 0.0), 'Y': (0.0, 1.0, 0.0), 'Z': (0.0, 0.0, 1.0)}


def errors(angle_deg: float) -> list[tuple[str, pin.SE3]]:
    """(label, O_M_O') for +-angle about each axis of O."""
    out = []
    for name, axis in AXES.items():
        for sign in (1.0, -1.0):
            R = pin.exp3(np.asarray(axis) * math.radians(sign * angle_deg))
            out.append((f'{"+" if sign > 0 else "-"}{angle_deg:g} deg about {name}_O',
                        pin.SE3(R, np.zeros(3))))
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('scenarios', nargs='*', default=['sliding_door', 'book_grasp'])
    p.add_argument('--angle-deg', type=float, default=5.0)
    p.add_argument('--sensor-sets', default='ft,ft_tactile')
    args = p.parse_args(argv)
    sets = [s for s in args.sensor_sets.split(',') if s]
    report = {'angle_deg': args.angle_deg, 'scenarios': {}}
    for name in args.scenarios:
        obj = load_scenario(name).models[0].name
        rows = {}
        for sensor_set in sets:
            wins = 0
            for label, err in errors(args.angle_deg):
                r = run_named_scenario(name, pose_errors={obj: err}, sensor_set=sensor_set,
                                       record_every=50)
                wins += bool(r['success'])
                travel = r.get('object_travel')
                print(f'{name:14s} {sensor_set:10s} {label:22s} '
                      f'{"ok  " if r["success"] else "FAIL"} travel '
                      f'{"-" if travel is None else f"{travel:.3f}"}  {r["reason"][:90]}',
                      flush=True)
            rows[sensor_set] = wins
        report['scenarios'][name] = {'ours': rows, 'trials': 2 * len(AXES),
                                     'paper': PAPER.get(name, {})}
    print()
    print(f'errors: +-{args.angle_deg:g} deg about each axis of O, 6 trials per cell '
          '(001 §6.2.3)')
    for name, cell in report['scenarios'].items():
        ours = ', '.join(f'{k} {v}/{cell["trials"]}' for k, v in cell['ours'].items())
        paper = ', '.join(f'{k} {v}/6' for k, v in cell['paper'].items()) or \
            'no count in the papers'
        print(f'{name:14s} ours: {ours}   papers: {paper}')
    print(json.dumps(report))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
