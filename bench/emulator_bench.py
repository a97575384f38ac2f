"""Emulator benchmark: physics step time and real-time factor.

1. the bare stepping class (physint_ros.sim.emulator.Emulator) on the door scene: time of
   one MuJoCo step, of one control period (IK + substeps + sensors), real-time factor;
2. the mujoco_emulator node with every topic published, flat out (real_time_factor 0)
   and at real time, read from its status JSON;
3. how the cost grows with the number of objects (copies of the office door) and with the
   number of taxels (pad resolution, a fingertip pressed on a plate).

    .venv/bin/python bench/emulator_bench.py [--quick] [--no-node]

The last line is one JSON object with the headline figures.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time

import mujoco
import numpy as np
import pinocchio as pin

from physint_ros.core.kinematics import ArmKinematics, PANDA_READY
from physint_ros.core.object_model import load_object_model, object_model_from_dict
from physint_ros.dds import localhost_env
from physint_ros.resources import resolve_named
from physint_ros.sim.emulator import Commands, Emulator, EmulatorConfig, TwistCommand
from physint_ros.sim.scene import (build_scene, DEFAULT_BASE, HandConfig, load_hand_config,
                                   PadSpec)


def _time(fn, n: int) -> float:
    """Best of 5 runs of n calls (timeit style: the least disturbed), seconds per call."""
    runs = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        runs.append((time.perf_counter() - t0) / n)
    return float(np.min(runs))


def bare(n: int) -> dict:
    emu = Emulator.from_objects(['office_door'])
    v = np.array([0.01, 0.0, 0.005, 0.0, 0.0, 0.05])
    m, d = emu.model, emu.data

    def control():
        emu.step(Commands(twists={'task': TwistCommand(v, 'ee', emu.t)}))

    control_s = _time(control, n)
    step_s = _time(lambda: mujoco.mj_step(m, d), 4 * n)
    idle_s = _time(emu.step, n)
    return {'mj_step_us': step_s * 1e6, 'control_step_us': control_s * 1e6,
            'idle_control_step_us': idle_s * 1e6, 'control_period_s': emu.control_period,
            'bare_rtf': emu.control_period / control_s}


def _door_copies(k: int) -> list:
    base = load_object_model(resolve_named('objects', 'office_door'))
    out = []
    for i in range(k):
        data = base.to_dict()
        data['name'] = f'door{i}'
        data['pose'] = {'xyz': [0.75 + 1.2 * (i // 4), 0.3 - 1.1 * (i % 4), 0.0],
                        'rpy': [0.0, 0.0, -1.5708]}
        out.append(object_model_from_dict(data, f'door copy {i}'))
    return out


def _interleaved(fns: list, n: int, rounds: int = 9) -> list[float]:
    """Best time per call of each fn, measured round-robin so that a load change on a
    shared machine hits every configuration alike (seconds per call)."""
    best = [float('inf')] * len(fns)
    for _ in range(rounds):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            for _ in range(n):
                fn()
            best[i] = min(best[i], (time.perf_counter() - t0) / n)
    return best


def objects_scaling(n: int, counts=(0, 1, 2, 4, 8)) -> list[dict]:
    emus = [Emulator.from_objects(_door_copies(k)) for k in counts]
    steps = _interleaved([lambda e=e: mujoco.mj_step(e.model, e.data) for e in emus], 2 * n)
    controls = _interleaved([e.step for e in emus], max(n // 2, 20))
    return [{'objects': k, 'bodies': int(e.model.nbody), 'dofs': int(e.model.nv),
             'mj_step_us': st * 1e6, 'control_step_us': ct * 1e6}
            for k, e, st, ct in zip(counts, emus, steps, controls)]


def _pressed_pad_emulator(hand: HandConfig) -> Emulator:
    world_M_pad = DEFAULT_BASE * ArmKinematics().fk(PANDA_READY, 'f3_pad')
    world_M_plate = world_M_pad * pin.SE3(np.eye(3), np.array([0.003, 0.0, 0.0065]))
    plate = object_model_from_dict({
        'name': 'plate', 'pose': {'xyz': world_M_plate.translation.tolist(),
                                  'rpy': pin.rpy.matrixToRpy(world_M_plate.rotation).tolist()},
        'parts': [{'name': 'plate', 'size': [0.05, 0.04, 0.01], 'class': 'fixed'}]})
    emu = Emulator(build_scene([plate], hand=hand),
                   EmulatorConfig(ft_force_noise=0.0, ft_torque_noise=0.0))
    z = emu.site_pose('f3_pad').rotation[:, 2]
    for _ in range(400):
        if np.linalg.norm(emu.sensors.wrench_external[:3]) > 8.0:
            break
        emu.step(Commands(twists={'task': TwistCommand(np.r_[0.01 * z, 0, 0, 0], 'base',
                                                       emu.t)}))
    return emu


def taxel_scaling(n: int, grids=((2, 2), (8, 5), (16, 10), (32, 20))) -> list[dict]:
    hand = load_hand_config('barrett')
    size_x, size_y = hand.pad.rows * hand.pad.pitch, hand.pad.cols * hand.pad.pitch
    emus, rows = [], []
    for r, c in grids:
        pitch = min(size_x / r, size_y / c)
        cfg = HandConfig(hand.name, hand.mass, hand.center_of_mass, hand.ee_M_ft,
                         PadSpec(r, c, pitch, hand.pad.stiffness_kpa_per_mm), hand.postures,
                         hand.source)
        emus.append(_pressed_pad_emulator(cfg))
        rows.append({'taxels_per_pad': r * c, 'taxels_total': 3 * r * c,
                     'lit': int((emus[-1].sensors.tactile['f3'] > 0).sum())})
    steps = _interleaved([lambda e=e: mujoco.mj_step(e.model, e.data) for e in emus], n)
    for row, st in zip(rows, steps):
        row['mj_step_us'] = st * 1e6
    return rows


def node(seconds: float, rtf: float) -> dict:
    """Run the node with every topic published; return its last status."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    domain = 200 + os.getpid() % 30
    env = localhost_env(dict(os.environ), domain_id=domain)
    proc = subprocess.Popen([sys.executable, '-m', 'physint_ros.nodes.mujoco_emulator',
                             '--ros-args', '-p', f'real_time_factor:={rtf}', '-p',
                             'sim_time:=true', '-p', 'rate_status:=1.0'],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    sub_node = rclpy.create_node('emulator_bench', context=ctx)
    last = {}
    sub_node.create_subscription(String, '/physint/emulator/status',
                                 lambda msg: last.update(json.loads(msg.data)),
                                 QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(sub_node)
    try:
        deadline = time.perf_counter() + 30.0
        while not last and time.perf_counter() < deadline:
            executor.spin_once(timeout_sec=0.05)
        first = dict(last)
        end = time.perf_counter() + seconds
        while time.perf_counter() < end:
            executor.spin_once(timeout_sec=0.05)
        out = dict(last)
        if first and out:
            out['window_rtf'] = (out['t'] - first['t']) / seconds
        return out
    finally:
        executor.shutdown()
        sub_node.destroy_node()
        rclpy.shutdown(context=ctx)
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()


def _slope(xs, ys) -> float:
    return float(np.polyfit(np.asarray(xs, float), np.asarray(ys, float), 1)[0])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--quick', action='store_true', help='fewer repetitions')
    parser.add_argument('--no-node', action='store_true', help='skip the ROS node runs')
    args = parser.parse_args(argv)
    n = 100 if args.quick else 400

    b = bare(n)
    print(f'bare stepping class, door scene: mj_step {b["mj_step_us"]:.1f} us, control '
          f'period ({b["control_period_s"] * 1e3:g} ms) {b["control_step_us"]:.0f} us with a '
          f'twist, {b["idle_control_step_us"]:.0f} us idle -> real-time factor '
          f'{b["bare_rtf"]:.1f}')
    objs = objects_scaling(n)
    print('objects  bodies  dofs  mj_step_us  control_step_us')
    for r in objs:
        print(f'{r["objects"]:7d} {r["bodies"]:7d} {r["dofs"]:5d} {r["mj_step_us"]:11.1f} '
              f'{r["control_step_us"]:16.1f}')
    tax = taxel_scaling(n)
    print('taxels/pad  total  lit  mj_step_us   (fingertip pressed on a plate)')
    for r in tax:
        print(f'{r["taxels_per_pad"]:10d} {r["taxels_total"]:6d} {r["lit"]:4d} '
              f'{r["mj_step_us"]:11.1f}')
    headline = {
        'mj_step_us': round(b['mj_step_us'], 2),
        'control_step_us': round(b['control_step_us'], 1),
        'bare_real_time_factor': round(b['bare_rtf'], 2),
        'mj_step_us_per_door': round(_slope([r['objects'] for r in objs],
                                            [r['mj_step_us'] for r in objs]), 2),
        'mj_step_us_per_100_taxels': round(100 * _slope([r['taxels_total'] for r in tax],
                                                        [r['mj_step_us'] for r in tax]), 2),
    }
    if not args.no_node:
        seconds = 4.0 if args.quick else 8.0
        fast = node(seconds, 0.0)
        real = node(seconds, 1.0)
        for label, st in (('flat out', fast), ('real time', real)):
            print(f'node ({label}): real-time factor {st.get("window_rtf", float("nan")):.2f}, '
                  f'step {st.get("step_ms", float("nan")):.3f} ms + publish '
                  f'{st.get("publish_ms", float("nan")):.3f} ms per control period')
        headline.update({
            'node_max_real_time_factor': round(fast.get('window_rtf', float('nan')), 2),
            'node_real_time_factor_at_1': round(real.get('window_rtf', float('nan')), 3),
            'node_step_ms': fast.get('step_ms'), 'node_publish_ms': fast.get('publish_ms')})
    print(json.dumps(headline))
    return 0


if __name__ == '__main__':
    sys.exit(main())
