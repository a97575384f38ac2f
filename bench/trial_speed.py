"""In-process (lockstep) trial speed: real-time factor and where the wall time goes.

    python bench/trial_speed.py [scenario ...] [--no-breakdown] [--floor-steps N]

Per scenario (default door_handle_turn drawer_pull button_push pick_place), two runs of
`physint_ros.sim.lockstep.run_named_scenario(name)` in this process:

1. clean (only Lockstep.step wrapped, for the loop clock): simulated s, wall s (whole
   call: planning, feasibility check,
   scene build, loop, scoring) and loop wall s (the control periods only), and the
   real-time factors sim / wall, and the same in process CPU time (steadier than wall
   time when other processes share the cores);
2. instrumented (unless --no-breakdown): the methods of each component wrapped with
   `time.perf_counter`, giving µs of wall time per control period for
   emulator physics (mj_step), emulator IK (the twist sum's FK, DifferentialIK.step, the
   limit check), sensors (Emulator._read incl. tactile, the safety checks), emulator
   other (command merge, finger profile, servo references), F/T conditioner,
   grasp-link estimator (incl. its pad-frame callback), grasp controller, task controller,
   recording/judging (core.episode.Episode fed by the loop) and lockstep glue (the rest of Lockstep.step:
   input records, commands, the lift judge). The wrappers add ~0.3 µs per call, so the
   instrumented total is slightly above the clean loop.

Baselines in the same process: the floor, `mj_step` alone on the same compiled model,
2 per control period, from the scene's initial state (arm holding its servo references,
no contact), the least a control period can cost; and the physics of the run itself
(mj_step in the instrumented run: contacts cost more than the floor). Ratios: loop µs
per period over each.

The last line is one JSON object: per scenario the figures above.
"""
from __future__ import annotations

import argparse
from collections import defaultdict
import contextlib
import json
from pathlib import Path
import sys
import time

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

import mujoco  # noqa: E402

from physint_ros.core.control.ft import FTConditioner  # noqa: E402
from physint_ros.core.episode import Episode  # noqa: E402
from physint_ros.core.control.grasp_controller import GraspController  # noqa: E402
from physint_ros.core.control.task_controller import TaskController  # noqa: E402
from physint_ros.core.control.transport import TransportController  # noqa: E402
from physint_ros.core.estimation.grasp_link import GraspLinkEstimator  # noqa: E402
from physint_ros.core.kinematics import DifferentialIK  # noqa: E402
from physint_ros.sim import lockstep as lockstep_mod  # noqa: E402
from physint_ros.sim.emulator import Emulator  # noqa: E402

DEFAULT = ('door_handle_turn', 'drawer_pull', 'button_push', 'pick_place')
# (component, [(owner, attribute)]): the wrapped callables whose time is the component's
COMPONENTS = (
    ('emu_physics', [(mujoco, 'mj_step')]),
    ('emu_ik', [(Emulator, '_twist_base'), (DifferentialIK, 'step'),
                (DifferentialIK, 'step_with_jacobian'), (Emulator, '_limit_blocking')]),
    ('emu_sensors', [(Emulator, '_read'), (Emulator, '_check_safety')]),
    ('ft', [(FTConditioner, 'step')]),
    ('estimator', [(GraspLinkEstimator, 'step')]),
    ('grasp', [(GraspController, 'step')]),
    ('task', [(TaskController, 'step'), (TransportController, 'step')]),
    ('score', [(Episode, 'wrench'), (Episode, 'joints'), (Episode, 'body'),
               (Episode, 'phase')]),
)
ORDER = ('emu_physics', 'emu_ik', 'emu_sensors', 'emu_other', 'ft', 'estimator', 'grasp',
         'task', 'score', 'glue')


class _Probe:
    """Wraps the component callables and Lockstep.step / Emulator.step; exclusive time
    of the emulator's remainder and of the glue by subtraction."""

    def __init__(self):
        self.acc: dict[str, float] = defaultdict(float)
        self.depth: dict[str, int] = defaultdict(int)
        self.periods = 0
        self.instances: list = []

    def _wrap(self, owner, attr: str, key: str):
        orig = getattr(owner, attr)
        acc, clock, depth = self.acc, time.perf_counter, self.depth

        def timed(*args, **kw):
            if depth[key]:          # nested in a call of the same component: counted there
                return orig(*args, **kw)
            depth[key] += 1
            t0 = clock()
            try:
                return orig(*args, **kw)
            finally:
                acc[key] += clock() - t0
                depth[key] -= 1
        return orig, timed

    @contextlib.contextmanager
    def installed(self):
        saved = []
        try:
            for key, targets in COMPONENTS:
                for owner, attr in targets:
                    if not hasattr(owner, attr):      # (an older tree without it)
                        continue
                    orig, timed = self._wrap(owner, attr, key)
                    saved.append((owner, attr, orig))
                    setattr(owner, attr, timed)
            for owner, attr, key in ((Emulator, 'step', '_emu_total'),
                                     (lockstep_mod.Lockstep, 'step', '_loop_total')):
                orig, timed = self._wrap(owner, attr, key)
                saved.append((owner, attr, orig))
                setattr(owner, attr, timed)
            yield self
        finally:
            for owner, attr, orig in reversed(saved):
                setattr(owner, attr, orig)

    def breakdown(self, periods: int) -> dict[str, float]:
        a = self.acc
        emu_parts = a['emu_physics'] + a['emu_ik'] + a['emu_sensors']
        out = {k: a[k] for k, _ in COMPONENTS}
        out['emu_other'] = a['_emu_total'] - emu_parts
        parts = ('ft', 'estimator', 'grasp', 'task', 'score')
        inner = a['_emu_total'] + sum(a[k] for k in parts)
        out['glue'] = a['_loop_total'] - inner
        out['total'] = a['_loop_total']
        return {k: 1e6 * v / max(periods, 1) for k, v in out.items()}


class _LoopClock:
    """Counts and times Lockstep.step calls (clean run: one wrapper, ~0.3 µs a period),
    and keeps the Lockstep instance for the floor."""

    def __init__(self):
        self.wall = 0.0
        self.cpu = 0.0
        self.periods = 0
        self.instance = None

    @contextlib.contextmanager
    def installed(self):
        orig_step = lockstep_mod.Lockstep.step
        clock, cpu = time.perf_counter, time.process_time
        me = self

        def step(ls):
            me.instance = ls
            t0, c0 = clock(), cpu()
            orig_step(ls)
            me.wall += clock() - t0
            me.cpu += cpu() - c0
            me.periods += 1
        lockstep_mod.Lockstep.step = step
        try:
            yield self
        finally:
            lockstep_mod.Lockstep.step = orig_step


def floor_us(scene, n_steps: int) -> float:
    """Best-of-5 µs per mj_step on a fresh MjData of `scene` (initial state)."""
    best = float('inf')
    for _ in range(5):
        data = scene.new_data()
        m = scene.model
        t0 = time.perf_counter()
        for _ in range(n_steps):
            mujoco.mj_step(m, data)
        best = min(best, (time.perf_counter() - t0) / n_steps)
    return 1e6 * best


def run(name: str, breakdown: bool, floor_steps: int) -> dict:
    lc = _LoopClock()
    with lc.installed():
        t0, c0 = time.perf_counter(), time.process_time()
        res = lockstep_mod.run_named_scenario(name)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    ls = lc.instance
    sim = float(ls.sensors.t)
    n_sub = ls.emu.n_substeps
    row = {'scenario': name, 'success': res['success'], 'duration_s': res['duration_s'],
           'sim_s': sim, 'wall_s': wall, 'cpu_s': cpu, 'loop_wall_s': lc.wall,
           'loop_cpu_s': lc.cpu, 'periods': lc.periods,
           'rtf': sim / wall, 'loop_rtf': sim / lc.wall, 'cpu_rtf': sim / cpu,
           'loop_us_per_period': 1e6 * lc.wall / max(lc.periods, 1),
           'loop_cpu_us_per_period': 1e6 * lc.cpu / max(lc.periods, 1)}
    row['floor_mj_step_us'] = floor_us(ls.emu.scene, floor_steps)
    row['floor_us_per_period'] = n_sub * row['floor_mj_step_us']
    row['loop_over_floor'] = row['loop_us_per_period'] / row['floor_us_per_period']
    if breakdown:
        probe = _Probe()
        lc2 = _LoopClock()
        with probe.installed(), lc2.installed():
            lockstep_mod.run_named_scenario(name)
        row['breakdown_us'] = probe.breakdown(lc2.periods)
        row['mj_step_in_run_us'] = row['breakdown_us']['emu_physics'] / n_sub
        row['loop_over_run_physics'] = (row['loop_us_per_period']
                                        / row['breakdown_us']['emu_physics'])
    return row


def _print(row: dict) -> None:
    print(f"{row['scenario']}: success {row['success']}, sim {row['sim_s']:.2f} s, "
          f"wall {row['wall_s']:.2f} s (RTF {row['rtf']:.2f}), loop {row['loop_wall_s']:.2f} s "
          f"(RTF {row['loop_rtf']:.2f}), {row['loop_us_per_period']:.0f} µs/period over "
          f"{row['periods']} periods", flush=True)
    print(f"  cpu: {row['cpu_s']:.2f} s (RTF {row['cpu_rtf']:.2f}), loop "
          f"{row['loop_cpu_us_per_period']:.0f} µs/period (process CPU time: the figure "
          f"to compare on a loaded machine)", flush=True)
    print(f"  floor: mj_step alone {row['floor_mj_step_us']:.1f} µs -> "
          f"{row['floor_us_per_period']:.0f} µs/period; loop = {row['loop_over_floor']:.2f} "
          f"x floor", flush=True)
    bd = row.get('breakdown_us')
    if bd:
        total = bd['total']
        in_run = row['mj_step_in_run_us']
        print(f"  breakdown (instrumented, µs/period; total {total:.0f}; mj_step in the run "
              f"{in_run:.1f} µs = {in_run / row['floor_mj_step_us']:.2f} x the floor step; "
              f"loop = {row['loop_over_run_physics']:.2f} x the run's physics):", flush=True)
        for k in ORDER:
            print(f"    {k:12s} {bd[k]:7.1f}  {100 * bd[k] / total:5.1f} %", flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('scenarios', nargs='*', default=list(DEFAULT))
    ap.add_argument('--no-breakdown', action='store_true')
    ap.add_argument('--floor-steps', type=int, default=2000)
    args = ap.parse_args(argv)
    rows = []
    for name in args.scenarios:
        row = run(name, not args.no_breakdown, args.floor_steps)
        _print(row)
        rows.append(row)
    print(json.dumps({'trial_speed': rows}))
    return 0


if __name__ == '__main__':
    sys.exit(main())
