"""Sensor-to-command latency through DDS, and the control rates with the whole graph.

    python bench/loop_bench.py [--rate-hz 500] [--seconds 10] [--skip-run] [--domain-id N]

1. bare: the rclpy round trip to an echo process (WrenchStamped in, TwistStamped out with
   the same stamp, EventsExecutor, no computation): the floor for anything through DDS;
2. controllers: this process plays the emulator (ft/wrench at 500 Hz stamped with the
   wall clock at publication, ee_pose, hand joints, tactile, the believed object pose,
   a latched door-handle plan) for the real grasp_controller and task_controller
   processes. Their twists carry the stamp of the wrench sample they used, so the
   latency of a sample is the arrival of the first twist with its stamp minus the stamp:
   raw wrench -> grasp/twist (F/T conditioning, grasp-link estimation, grasp law, one
   timer tick of waiting) and raw wrench -> task/twist (through ft/wrench_compensated
   from the grasp controller, then the task controller's tick);
3. rates: `physint-run door_handle_turn` with all five nodes, and the twist rates (per
   simulated second) it reports.

Prints each figure, then one JSON line of headline figures (medians and p99 in ms, the
ratio of each controller's median to the bare round trip, the sustained rates).
"""
from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from physint_ros import procs  # noqa: E402
from physint_ros.dds import localhost_env  # noqa: E402


def _echo_main() -> int:
    """The bare echo: /bench/ping WrenchStamped -> /bench/pong TwistStamped (same stamp)."""
    from geometry_msgs.msg import TwistStamped, WrenchStamped
    from rclpy.node import Node
    from physint_ros.nodes.common import QOS_COMMAND, QOS_SENSOR, run_node

    class Echo(Node):
        def __init__(self):
            super().__init__('bench_echo')
            self.pub = self.create_publisher(TwistStamped, '/bench/pong', QOS_COMMAND)
            self.create_subscription(WrenchStamped, '/bench/ping', self.on_ping, QOS_SENSOR)

        def on_ping(self, msg):
            out = TwistStamped()
            out.header = msg.header
            self.pub.publish(out)

    return run_node(Echo, [])


def _stamp_key(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def _percentiles(latencies_s: list[float]) -> dict:
    if not latencies_s:
        return {'n': 0, 'median_ms': None, 'p99_ms': None}
    a = np.asarray(latencies_s) * 1e3
    return {'n': int(a.size), 'median_ms': round(float(np.median(a)), 4),
            'p99_ms': round(float(np.percentile(a, 99)), 4),
            'mean_ms': round(float(a.mean()), 4), 'max_ms': round(float(a.max()), 4)}


class Bench:
    def __init__(self, domain: int):
        import rclpy
        from rclpy.experimental import EventsExecutor
        localhost_env(os.environ, domain)
        rclpy.init(args=[], domain_id=domain)
        self.rclpy = rclpy
        self.node = rclpy.create_node('loop_bench', start_parameter_services=False)
        self.executor = EventsExecutor()
        self.executor.add_node(self.node)

    def spin(self, seconds: float, until=None) -> bool:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)
            if until is not None and until():
                return True
        return until is None

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown()

    # --- 1. bare round trip ------------------------------------------------------------------
    def bare(self, n: int, period: float) -> dict:
        from geometry_msgs.msg import TwistStamped, WrenchStamped
        from physint_msgs_py.convert import time_msg
        from physint_ros.nodes.common import QOS_COMMAND, QOS_SENSOR
        sent: dict[int, float] = {}
        latencies: list[float] = []

        def on_pong(msg):
            t = time.time()
            key = _stamp_key(msg.header)
            if key in sent:
                latencies.append(t - sent.pop(key))

        pub = self.node.create_publisher(WrenchStamped, '/bench/ping', QOS_SENSOR)
        self.node.create_subscription(TwistStamped, '/bench/pong', on_pong, QOS_COMMAND)
        if not self.spin(30.0, lambda: pub.get_subscription_count() > 0):
            raise RuntimeError('the echo process did not subscribe within 30 s')
        self.spin(0.5)

        def ping():
            msg = WrenchStamped()
            t = time.time()
            msg.header.stamp = time_msg(t)
            sent[_stamp_key(msg.header)] = t
            pub.publish(msg)

        timer = self.node.create_timer(period, ping)
        self.spin(n * period, lambda: len(latencies) >= n)
        timer.cancel()
        self.spin(0.2)
        return _percentiles(latencies)

    # --- 2. controllers ------------------------------------------------------------------------
    def controllers(self, seconds: float) -> dict:
        import pinocchio as pin
        from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
        from sensor_msgs.msg import Image, JointState
        from std_msgs.msg import String
        from physint_msgs_py.convert import pose_stamped_msg, time_msg
        from physint_ros.core.planner import plan as make_plan
        from physint_ros.core.scenario import load_scenario
        from physint_ros.nodes.common import (joint_state_msg, QOS_COMMAND, QOS_LATCHED,
                                              QOS_SENSOR, QOS_STATE, topic)
        scenario = load_scenario('door_handle_turn')
        request = scenario.steps()[0]
        request.request_id = f'bench-{os.getpid()}'
        plan = make_plan(scenario.object('office_door').model, request)
        world_M_object = scenario.object('office_door').model.world_M_object()
        world_M_ee = pin.SE3(pin.rpy.rpyToMatrix(np.pi, 0, 0), np.array([0.4, 0.0, 1.1]))
        node = self.node
        pubs = {
            'plan': node.create_publisher(String, topic('plan'), QOS_LATCHED),
            'ee': node.create_publisher(PoseStamped, topic('ee_pose'), QOS_SENSOR),
            'obj': node.create_publisher(PoseStamped, topic('objects/office_door/pose'),
                                         QOS_STATE),
            'wrench': node.create_publisher(WrenchStamped, topic('ft/wrench'), QOS_SENSOR),
            'hand': node.create_publisher(JointState, topic('hand/joint_states'), QOS_SENSOR),
            'tactile': [node.create_publisher(Image, topic(f'tactile/{f}'), QOS_SENSOR)
                        for f in ('f1', 'f2', 'f3')],
        }
        sent: dict[int, float] = {}
        arrivals = {'grasp': {}, 'task': {}}
        measuring = [False]
        counts = {'grasp': 0, 'task': 0}

        def on_twist(channel, msg):
            counts[channel] += 1
            if measuring[0]:
                key = _stamp_key(msg.header)
                arrivals[channel].setdefault(key, time.time())

        for channel in ('grasp', 'task'):
            node.create_subscription(TwistStamped, topic(f'{channel}/twist'),
                                     lambda m, c=channel: on_twist(c, m), QOS_COMMAND)
        pubs['plan'].publish(String(data=plan.to_json()))
        empty = np.zeros((8, 5), dtype='<f4').tobytes()
        weight = np.array([0.0, 0.0, 1.2 * 9.81])        # a hand hanging still, ee Z down
        k = [0]

        def tick():      # 500 Hz: wrench every tick, the slower streams every n ticks
            t = time.time()
            stamp = time_msg(t)
            w = WrenchStamped()
            w.header.stamp, w.header.frame_id = stamp, 'ft_sensor'
            w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = (float(v) for v in weight)
            if measuring[0]:
                sent[_stamp_key(w.header)] = t
            pubs['wrench'].publish(w)
            if k[0] % 5 == 0:
                ee = pose_stamped_msg(world_M_ee, 'world', 0.0)
                ee.header.stamp = stamp
                pubs['ee'].publish(ee)
                hand = joint_state_msg({j: 0.0 for j in ('spread', 'f1_prox', 'f1_dist',
                                                         'f2_prox', 'f2_dist', 'f3_prox',
                                                         'f3_dist')}, 0.0)
                hand.header.stamp = stamp
                pubs['hand'].publish(hand)
            if k[0] % 10 == 0:
                for finger, pub in zip(('f1', 'f2', 'f3'), pubs['tactile']):
                    img = Image(height=8, width=5, encoding='32FC1', step=20, data=empty)
                    img.header.stamp = stamp
                    img.header.frame_id = f'{finger}_pad'      # checked by the controller
                    pub.publish(img)
            if k[0] % 50 == 0:
                obj = pose_stamped_msg(world_M_object, 'world', 0.0)
                obj.header.stamp = stamp
                pubs['obj'].publish(obj)
            k[0] += 1

        timer = node.create_timer(0.002, tick)
        if not self.spin(60.0, lambda: min(counts.values()) > 50):
            raise RuntimeError(f'the controllers sent too few twists within 60 s: {counts}')
        measuring[0] = True
        start = time.monotonic()
        self.spin(seconds)
        measuring[0] = False
        timer.cancel()
        span = time.monotonic() - start
        self.spin(0.3)
        out = {'wrench_samples': len(sent)}
        for channel, seen in arrivals.items():
            lat = [seen[key] - sent[key] for key in seen if key in sent]
            out[channel] = _percentiles(lat)
            out[channel]['twists_per_s_distinct_stamps'] = round(len(seen) / span, 1)
        return out


def _run_door(domain: int, rate_hz: float, rtf: float) -> dict:
    cmd = [sys.executable, '-m', 'physint_ros.cli.run', 'door_handle_turn', '--domain-id',
           str(domain), '--rtf', str(rtf), '--set', f'grasp_controller:rate_hz:={rate_hz}',
           '--set', f'task_controller:rate_hz:={rate_hz}']
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=400,
                            env=localhost_env(dict(os.environ), domain))
    lines = [ln for ln in result.stdout.splitlines() if ln.strip()]
    return json.loads(lines[-1]) if lines else {'success': False, 'reason': result.stderr[-500:]}


def main(argv=None) -> int:
    if argv is None and len(sys.argv) > 1 and sys.argv[1] == '--echo':
        return _echo_main()
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--rate-hz', type=float, default=500.0, help='controller rate')
    parser.add_argument('--seconds', type=float, default=10.0, help='latency window (s)')
    parser.add_argument('--pings', type=int, default=2000)
    parser.add_argument('--domain-id', type=int, default=230 - os.getpid() % 20)
    parser.add_argument('--skip-run', action='store_true', help='skip the five-node run')
    parser.add_argument('--rtf', type=float, default=1.0, help='emulator real-time factor')
    args = parser.parse_args(argv)

    env = localhost_env(dict(os.environ), args.domain_id)
    env['PYTHONUNBUFFERED'] = '1'
    log_dir = Path(tempfile.mkdtemp(prefix='loop-bench-'))
    children = [procs.start('echo', [sys.executable, str(Path(__file__).resolve()), '--echo'],
                            env, log_dir)]
    for name in ('grasp_controller', 'task_controller'):
        children.append(procs.start(name, [sys.executable, '-m', f'physint_ros.nodes.{name}',
                                           '--ros-args', '-p', f'rate_hz:={args.rate_hz}'],
                                    env, log_dir))
    bench = Bench(args.domain_id)
    try:
        bare = bench.bare(args.pings, 0.002)
        print(f'bare rclpy round trip (echo process): median {bare["median_ms"]} ms, '
              f'p99 {bare["p99_ms"]} ms over {bare["n"]}', flush=True)
        ctl = bench.controllers(args.seconds)
        for channel in ('grasp', 'task'):
            c = ctl[channel]
            print(f'raw wrench -> {channel}/twist at {args.rate_hz:g} Hz: median '
                  f'{c["median_ms"]} ms, p99 {c["p99_ms"]} ms over {c["n"]} samples '
                  f'({c["twists_per_s_distinct_stamps"]} distinct stamps/s)', flush=True)
    finally:
        bench.close()
        procs.stop_all(children)
    run = None
    if not args.skip_run:
        run = _run_door(args.domain_id, args.rate_hz, args.rtf)
        print(f'physint-run door_handle_turn (five nodes, rtf {args.rtf:g}): rates '
              f'{run.get("control_rates_hz")} per simulated s, '
              f'{run.get("control_rates_wall_hz")} per wall s, emulator '
              f'{run.get("emulator")}, success {run.get("success")} '
              f'({run.get("reason")})', flush=True)

    def ratio(c):
        return round(c['median_ms'] / bare['median_ms'], 2) \
            if c['median_ms'] and bare['median_ms'] else None

    headline = {
        'controller_rate_hz': args.rate_hz,
        'bare_rtt_median_ms': bare['median_ms'], 'bare_rtt_p99_ms': bare['p99_ms'],
        'grasp_latency_median_ms': ctl['grasp']['median_ms'],
        'grasp_latency_p99_ms': ctl['grasp']['p99_ms'],
        'task_latency_median_ms': ctl['task']['median_ms'],
        'task_latency_p99_ms': ctl['task']['p99_ms'],
        'grasp_vs_bare': ratio(ctl['grasp']), 'task_vs_bare': ratio(ctl['task']),
        'run_control_rates_hz': run.get('control_rates_hz') if run else None,
        'run_control_rates_wall_hz': run.get('control_rates_wall_hz') if run else None,
        'run_emulator_rtf': (run.get('emulator') or {}).get('real_time_factor')
        if run else None,
        'run_success': run.get('success') if run else None,
    }
    print(json.dumps(headline))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
