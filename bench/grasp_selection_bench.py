#!/usr/bin/env python3
"""Task-oriented grasp selection bench (004 §IV-A Table I and §IV-B Table II).

Scene 1, pick-and-place in a constrained environment: the T-shaped object
(config/objects/gs_tee_object.yaml) on the table at 5 positions x 8 yaw steps of 45 deg =
40 trials, two obstacles between the pick area and the goal (gs_pillar_a, gs_pillar_b),
and a walled goal box (gs_goal_box: a low cubby the T slides into, cross bar first).
Each trial: the built-in task-agnostic synthesiser proposes 10 candidates (a sampled,
ranked set, as GPD-like methods return); *ours* selects among them (end-state comfort +
confidence, select_grasp), *naive* executes the top-scoring one with the same IK and
planner (first collision-free IK solution, no comfort search). A trial succeeds when a
plan is returned and passes an independent check (object at the pick and at the goal,
every edge collision-free with the safety radii at 0.005 rad).

Scene 2, tool use / handover: the screwdriver (gs_screwdriver) lying on the table at 10
seeded poses; *use*: put its shaft into the recessed screw hole (gs_work_socket), which
needs a hand on the handle; *handover*: hold it out to a person (gs_person, an obstacle
whose hand zone surrounds the handle: the carried tool may enter it, the robot may not),
which needs the handle free. Success: a verified plan and the task condition (use: the
grasp is on the handle; handover: every hand box >= 2 cm from the handle at the handover).

Prints tables, then as the last line one JSON object with the headline figures.

    .venv/bin/python bench/grasp_selection_bench.py [--seed 0] [--quick]
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
import sys
import time

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from physint_ros.core.grasp_selection.candidates import BoxGraspGenerator  # noqa: E402
from physint_ros.core.grasp_selection.collision import box_distance  # noqa: E402
from physint_ros.core.grasp_selection.select import GraspSelector, Retreat, \
    STATUSES  # noqa: E402
from physint_ros.core.object_model import load_object_model  # noqa: E402
from physint_ros.core.se3 import se3_from_xyz_rpy  # noqa: E402

OBJECTS = REPO / 'config' / 'objects'
PICK_POSITIONS = ((0.45, -0.25), (0.60, -0.25), (0.50, -0.42), (0.38, -0.38), (0.55, -0.12))
# cross bar 1.5 cm off the back
WORLD_M_TEE_GOAL = se3_from_xyz_rpy([0.527, 0.36, 0.524], [0, 0, 0])
TEE_PLACE = Retreat((-1.0, 0.0, 0.0), 0.17)                     # slides in along +x
TEE_Z = 0.514
# shaft down
WORLD_M_TOOL_USE_GOAL = se3_from_xyz_rpy([0.55, 0.30, 0.722], [0.0, math.pi / 2, math.pi])
TOOL_USE_PLACE = Retreat((0.0, 0.0, 1.0), 0.12)                 # shaft out of the 9 cm hole
# handle to +y
WORLD_M_HANDOVER_GOAL = se3_from_xyz_rpy([0.55, 0.40, 0.85], [0.0, 0.0, -math.pi / 2])
HANDLE_FREE_M = 0.02


def load(name: str):
    return load_object_model(OBJECTS / f'{name}.yaml')


def run_trial(selector, generator, obj, goal, obstacles, rng_seed, place_retreat,
              object_may_touch=()):
    """One trial: the candidate set, ours and naive. Returns a dict of outcomes."""
    cand_rng = np.random.default_rng([*rng_seed, 0])
    candidates = generator.candidates(obj, 10, cand_rng, obj.world_M_object())
    out = {'n_candidates': len(candidates)}
    for name, naive, stream in (('ours', False, 1), ('naive', True, 2)):
        rng = np.random.default_rng([*rng_seed, stream])
        res = selector.select(obj, obj.name, goal, obstacles, candidates, rng=rng, naive=naive,
                              place_retreat=place_retreat, object_may_touch=object_may_touch)
        ok, why = (selector.verify(res, obj, obj.name, goal, obstacles, object_may_touch)
                   if res.success else (False, 'no plan'))
        out[name] = {'result': res, 'verified': ok, 'why': why}
    return out


def hand_clear_of(selector, res, obj, goal, part: str) -> float:
    """Least distance (m) from the hand boxes to `part` of the object at the goal pose."""
    cand = res.grasp
    eMh = selector.hand.posture_eMh(cand.posture)
    oMe = cand.oMe(eMh)
    wMp = goal * obj.object_M_part(part)
    size = obj.part(part).size
    return min(box_distance(b.size, goal * oMe * b.eM_box, size, wMp)
               for b in selector.hand.boxes(cand.posture, float(cand.width)))


def summarise_times(results):
    cands = [c for r in results for c in r.candidates]
    per_cand = [c.time_s for c in cands]
    searches = [t for c in cands for t in c.search_time_s.values()]
    return {'per_candidate_s': float(np.mean(per_cand)) if per_cand else None,
            'per_selection_s': float(np.mean([r.time_s for r in results])) if results else None,
            'per_pick_or_place_config_s': float(np.mean(searches)) if searches else None,
            'max_selection_s': float(np.max([r.time_s for r in results])) if results else None}


def comfort_effect(results):
    """What the null-space search (eq. 8-9) did at the pick and place configurations:
    searches whose first IK solution q_0 was unsafe (infinite cost) but which found a safe
    q*, and the median cost reduction C(q*) / C(q_0) where both were finite."""
    rescued, searches, ratios = 0, 0, []
    for r in results:
        for c in r.candidates:
            for which, c0 in c.cost_ik.items():
                cbest = getattr(c, f'cost_{which}')
                searches += 1
                if not np.isfinite(c0) and np.isfinite(cbest):
                    rescued += 1
                elif np.isfinite(c0) and np.isfinite(cbest) and c0 > 0:
                    ratios.append(cbest / c0)
    return {'searches': searches, 'rescued_from_unsafe_ik': rescued,
            'median_cost_ratio': float(np.median(ratios)) if ratios else None}


def pick_place_scene(selector, generator, seed: int, yaws: int, positions, retries: int):
    obj0 = load('gs_tee_object')
    obstacles = [load('gs_table'), load('gs_pillar_a'), load('gs_pillar_b'), load('gs_goal_box')]
    rows = []
    print('\n== Scene 1: pick-and-place in a constrained environment (004 Table I) ==')
    print(f'{"trial":>5} {"x":>5} {"y":>6} {"yaw":>4}  {"ours":>5} {"naive":>5}  '
          f'{"ours chose":34s} {"naive top (fail reason)":40s} {"t_sel":>6}')
    for ip, (x, y) in enumerate(positions):
        for iy in range(yaws):
            yaw = 2 * math.pi * iy / yaws
            obj = obj0.with_world_pose(se3_from_xyz_rpy([x, y, TEE_Z], [0, 0, yaw]))
            trial = len(rows)
            attempts = []
            for attempt in range(1 + retries):
                t = run_trial(selector, generator, obj, WORLD_M_TEE_GOAL, obstacles,
                              (seed, trial, attempt), TEE_PLACE)
                attempts.append(t)
                if t['ours']['verified'] or t['naive']['verified']:
                    break
            first = attempts[0]
            o, n = first['ours'], first['naive']
            naive_c = n['result'].candidates[0] if n['result'].candidates else None
            why = '' if n['verified'] else (naive_c.status if naive_c else 'no candidates')
            rows.append({'x': x, 'y': y, 'yaw_deg': round(math.degrees(yaw)),
                         'ours': o['verified'], 'naive': n['verified'],
                         'ours_paper_protocol': any(a['ours']['verified'] for a in attempts),
                         'naive_paper_protocol': any(a['naive']['verified'] for a in attempts),
                         'attempts': len(attempts), 'ours_result': o['result'],
                         'naive_result': n['result'], 'ours_why': o['why']})
            chose = o['result'].grasp.label if o['result'].success else f'- ({o["why"]})'
            top = naive_c.candidate.label if naive_c else '-'
            print(f'{trial:5d} {x:5.2f} {y:6.2f} {round(math.degrees(yaw)):4d}  '
                  f'{"yes" if o["verified"] else "NO":>5} {"yes" if n["verified"] else "no":>5}  '
                  f'{chose[:34]:34s} {(top + (" (" + why + ")" if why else ""))[:40]:40s} '
                  f'{o["result"].time_s:6.2f}', flush=True)
    ours = [r['ours_result'] for r in rows]
    naive = [r['naive_result'] for r in rows]
    breakdown = {s: 0 for s in STATUSES}
    for r in ours:
        for s, k in r.breakdown().items():
            breakdown[s] += k
    naive_fail = {s: 0 for s in STATUSES if s != 'ok'}
    for r in naive:
        c = r.candidates[0] if r.candidates else None
        if c is not None and c.status != 'ok':
            naive_fail[c.status] += 1
    no_feasible = sum(1 for r in rows if not r['ours'] and r['ours_result'].best is None)
    n = len(rows)
    summary = {
        'trials': n,
        'success_ours': sum(r['ours'] for r in rows) / n,
        'success_naive': sum(r['naive'] for r in rows) / n,
        'success_ours_paper_protocol': sum(r['ours_paper_protocol'] for r in rows) / n,
        'success_naive_paper_protocol': sum(r['naive_paper_protocol'] for r in rows) / n,
        'candidate_breakdown_ours': breakdown,
        'naive_failures': naive_fail,
        'ours_failed_no_feasible_candidate': no_feasible,
        'times_ours': summarise_times(ours),
        'times_naive': summarise_times(naive),
        'comfort': comfort_effect(ours),
    }
    print(f'\nsuccess: ours {summary["success_ours"]:.1%}, naive {summary["success_naive"]:.1%} '
          f'(paper protocol, a run repeated up to {retries} times when both fail: ours '
          f'{summary["success_ours_paper_protocol"]:.1%}, naive '
          f'{summary["success_naive_paper_protocol"]:.1%})')
    total = sum(breakdown.values())
    print(f'candidates evaluated by ours: {total}: ' +
          ', '.join(f'{k} {v} ({v / max(total, 1):.0%})' for k, v in breakdown.items()))
    print('naive top-candidate failures: ' + ', '.join(f'{k} {v}' for k, v in naive_fail.items()))
    cf = summary['comfort']
    print(f'null-space search: {cf["searches"]} IK searches, {cf["rescued_from_unsafe_ik"]} '
          f'turned an unsafe first IK solution into a safe configuration; median '
          f'C(q*)/C(q0) = {cf["median_cost_ratio"]}')
    tm = summary['times_ours']
    print(f'time (ours): {tm["per_candidate_s"]:.3f} s per candidate, '
          f'{tm["per_selection_s"]:.3f} s per selection (max {tm["max_selection_s"]:.3f}), '
          f'{tm["per_pick_or_place_config_s"]:.4f} s per pick or place configuration '
          f'(IK + null-space search; 004: 0.75 s)')
    return summary


def tool_scene(selector, generator, seed: int, trials: int):
    tool0 = load('gs_screwdriver')
    table, socket, person = load('gs_table'), load('gs_work_socket'), load('gs_person')
    tasks = {
        'use': dict(goal=WORLD_M_TOOL_USE_GOAL, obstacles=[table, socket], place=TOOL_USE_PLACE,
                    touch=()),
        'handover': dict(goal=WORLD_M_HANDOVER_GOAL, obstacles=[table, person], place=Retreat(),
                         touch=('gs_person/hand_zone',)),
    }
    rng_pose = np.random.default_rng([seed, 999])
    print('\n== Scene 2: tool use / handover with a screwdriver (004 Table II) ==')
    print(f'{"trial":>5} {"task":>9}  {"ours":>5} {"naive":>5}  {"ours chose":36s} '
          f'{"naive top":36s}')
    counts = {t: {'ours': 0, 'naive': 0} for t in tasks}
    differ, both = 0, 0
    results = []
    for trial in range(trials):
        x, y = rng_pose.uniform(0.42, 0.62), rng_pose.uniform(-0.45, -0.22)
        yaw = rng_pose.uniform(-math.pi, math.pi)
        tool = tool0.with_world_pose(se3_from_xyz_rpy([x, y, 0.514], [0, 0, yaw]))
        chosen = {}
        for task, spec in tasks.items():
            t = run_trial(selector, generator, tool, spec['goal'], spec['obstacles'],
                          (seed, 1000 + trial), spec['place'], spec['touch'])
            row = {}
            for who in ('ours', 'naive'):
                res = t[who]['result']
                ok = t[who]['verified']
                if ok and task == 'use':
                    ok = res.grasp.part == 'handle'
                if ok and task == 'handover':
                    ok = hand_clear_of(selector, res, tool, spec['goal'], 'handle') \
                        >= HANDLE_FREE_M
                row[who] = ok
                counts[task][who] += ok
                results.append(res) if who == 'ours' else None
            ours_res, naive_res = t['ours']['result'], t['naive']['result']
            chosen[task] = ours_res.grasp.label if row['ours'] else None
            top = naive_res.candidates[0].candidate.label if naive_res.candidates else '-'
            print(f'{trial:5d} {task:>9}  {"yes" if row["ours"] else "NO":>5} '
                  f'{"yes" if row["naive"] else "no":>5}  '
                  f'{(ours_res.grasp.label if ours_res.success else "-")[:36]:36s} {top[:36]:36s}',
                  flush=True)
        if chosen['use'] and chosen['handover']:
            both += 1
            differ += chosen['use'].split(':')[0] != chosen['handover'].split(':')[0]
    summary = {'trials': trials,
               'success': {t: {w: counts[t][w] / trials for w in ('ours', 'naive')}
                           for t in tasks},
               'both_tasks_solved': both, 'grasp_part_differs': differ,
               'times_ours': summarise_times(results)}
    for t in tasks:
        print(f'{t:>9}: ours {summary["success"][t]["ours"]:.0%}, '
              f'naive {summary["success"][t]["naive"]:.0%}')
    print(f'trials with both tasks solved by ours: {both}; the grasped part differs in {differ}')
    return summary


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--quick', action='store_true', help='2 positions x 4 yaws, 3 tool trials')
    ap.add_argument('--retries', type=int, default=10,
                    help="004's protocol: repeat a run when both methods fail (default 10)")
    ap.add_argument('--tool-trials', type=int, default=10)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    selector = GraspSelector()
    generator = BoxGraspGenerator(selector.hand)
    positions = PICK_POSITIONS[:2] if args.quick else PICK_POSITIONS
    yaws = 4 if args.quick else 8
    pp = pick_place_scene(selector, generator, args.seed, yaws, positions, args.retries)
    tools = tool_scene(selector, generator, args.seed, 3 if args.quick else args.tool_trials)
    headline = {
        'bench': 'grasp_selection', 'seed': args.seed, 'quick': args.quick,
        'pick_place_trials': pp['trials'],
        'pick_place_success_ours': round(pp['success_ours'], 4),
        'pick_place_success_naive': round(pp['success_naive'], 4),
        'pick_place_success_ours_paper_protocol': round(pp['success_ours_paper_protocol'], 4),
        'pick_place_success_naive_paper_protocol': round(pp['success_naive_paper_protocol'], 4),
        'candidate_breakdown_ours': pp['candidate_breakdown_ours'],
        'naive_failures': pp['naive_failures'],
        'time_per_candidate_s': round(pp['times_ours']['per_candidate_s'], 4),
        'time_per_selection_s': round(pp['times_ours']['per_selection_s'], 4),
        'time_per_pick_or_place_config_s':
            round(pp['times_ours']['per_pick_or_place_config_s'], 4),
        'comfort_rescued_unsafe_ik': pp['comfort']['rescued_from_unsafe_ik'],
        'comfort_searches': pp['comfort']['searches'],
        'tool_trials': tools['trials'],
        'tool_use_success_ours': tools['success']['use']['ours'],
        'tool_use_success_naive': tools['success']['use']['naive'],
        'handover_success_ours': tools['success']['handover']['ours'],
        'handover_success_naive': tools['success']['handover']['naive'],
        'tool_grasp_differs': f'{tools["grasp_part_differs"]}/{tools["both_tasks_solved"]}',
        'wall_time_s': round(time.perf_counter() - t0, 1),
    }
    print(json.dumps(headline))
    return 0


if __name__ == '__main__':
    sys.exit(main())
