"""Planner timing (000 §VI: "less than 10 milliseconds" for the two-box door; our target is
well under 0.1 ms in-process).

    .venv/bin/python bench/plan_bench.py [--repeat N]

Prints a table, then one JSON object on the last line. `warm` = the model's geometry caches
are filled (the planner node re-planning on a latched model); `first` = the first plan on a
freshly built model (geometry of the grasped part's chain, the classification and the
collision arrays computed on the way). Trees: a wall with (n-1)/2 drawers, each with a pull,
planning a push on the last pull (its pre-grasp is checked against every box).
`+ feasibility` = the plan and the whole-task check the planner node runs before a plan
goes out (core.feasibility: IK at the pre-grasp, the grasp and 4 task samples, margins,
arm clearance, the variants about Z_G, the reach path), on the door_handle_turn scene.
"""
from __future__ import annotations

import argparse
import json
import statistics
import time

from physint_msgs_py.records import TaskRequest
from physint_ros.core.object_model import load_object_model, object_model_from_dict
from physint_ros.core.feasibility import FeasibilityChecker
from physint_ros.core.planner import plan
from physint_ros.core.scenario import load_scenario
from physint_ros.resources import resolve_named


def _tree(n: int) -> dict:
    """A wall with drawers on a grid and a pull on each: n parts in all."""
    parts = [{'name': 'wall', 'size': [20.0, 0.4, 20.0]}]
    i = 0
    while len(parts) < n:
        row, col = divmod(i, 40)
        x, z = -9.5 + 0.48 * col, -9.5 + 0.3 * row
        parts.append({'name': f'drawer{i}', 'parent': 'wall', 'size': [0.44, 0.02, 0.26],
                      'pose': {'xyz': [x, -0.21, z]},
                      'joint': {'type': 'prismatic', 'axis': [0, -1, 0], 'range': [0, 0.3]}})
        if len(parts) < n:
            parts.append({'name': f'pull{i}', 'parent': f'drawer{i}',
                          'size': [0.14, 0.015, 0.015], 'pose': {'xyz': [0, -0.0525, 0]}})
        i += 1
    return {'name': f'tree{n}', 'pose': {'xyz': [1.0, 0, 0]}, 'parts': parts}


def _last_pull(model) -> str:
    return [p for p in model.part_names if p.startswith('pull')][-1]


def _time(fn, repeat: int) -> list[float]:
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter_ns()
        fn()
        out.append((time.perf_counter_ns() - t0) * 1e-3)   # µs
    return out


def _p95(values: list[float]) -> float:
    return sorted(values)[int(0.95 * (len(values) - 1))]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeat', type=int, default=3000)
    args = parser.parse_args()

    path = resolve_named('objects', 'office_door')
    door = load_object_model(path)
    request = TaskRequest(object='office_door', part='handle', action='turn', sense='-',
                          hand='barrett')
    first_door = _time(lambda: plan(load_object_model(path), request), 1)  # includes YAML
    fresh = [load_object_model(path) for _ in range(200)]
    first = [_time(lambda m=m: plan(m, request), 1)[0] for m in fresh]
    _time(lambda: plan(door, request), 200)                                # warm-up
    warm = _time(lambda: plan(door, request), args.repeat)

    rows = [('door handle turn (warm)', statistics.median(warm), _p95(warm), len(warm)),
            ('door handle turn (first plan)', statistics.median(first), _p95(first),
             len(first))]
    summary = {'door_plan_median_us': round(statistics.median(warm), 1),
               'door_plan_p95_us': round(_p95(warm), 1),
               'door_first_plan_median_us': round(statistics.median(first), 1),
               'door_load_and_plan_ms': round(first_door[0] * 1e-3, 3)}
    sc = load_scenario('door_handle_turn')
    scene_door = sc.object('office_door').model
    checker = FeasibilityChecker()

    def plan_and_check():
        task = plan(scene_door, request)
        return checker.check(task, scene_door, scene_door.world_M_object(),
                             sc.robot.world_M_base, sc.robot.joints, others=sc.models)

    if not plan_and_check().feasible:
        raise SystemExit('plan_bench: the door_handle_turn plan failed its whole-task check')
    checked = _time(plan_and_check, max(20, args.repeat // 100))
    rows.append(('door handle turn + feasibility', statistics.median(checked),
                 _p95(checked), len(checked)))
    summary['door_plan_feasibility_median_ms'] = round(statistics.median(checked) * 1e-3, 2)
    summary['door_plan_feasibility_p95_ms'] = round(_p95(checked) * 1e-3, 2)
    for n in (10, 100, 1000):
        data = _tree(n)
        models = [object_model_from_dict(data) for _ in range(5 if n < 1000 else 3)]
        part = _last_pull(models[0])
        req = TaskRequest(object=data['name'], part=part, action='push', hand='barrett')
        cold = [_time(lambda m=m: plan(m, req), 1)[0] for m in models]
        model = models[0]
        reps = max(50, args.repeat // (n // 10))
        hot = _time(lambda: plan(model, req), reps)
        rows.append((f'{n}-part tree, push {part} (warm)', statistics.median(hot), _p95(hot),
                     reps))
        rows.append((f'{n}-part tree (first plan)', statistics.median(cold), max(cold),
                     len(cold)))
        summary[f'parts_{n}_plan_ms'] = round(statistics.median(hot) * 1e-3, 4)
        summary[f'parts_{n}_first_plan_ms'] = round(statistics.median(cold) * 1e-3, 3)

    print(f'{"case":42s} {"median µs":>12s} {"p95/max µs":>12s} {"n":>6s}')
    for name, med, p95, n in rows:
        print(f'{name:42s} {med:12.1f} {p95:12.1f} {n:6d}')
    print(json.dumps(summary))


if __name__ == '__main__':
    main()
