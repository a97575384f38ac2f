"""Sensor-to-command latency and control rates through DDS, in the interacting phase of a
real run.

    python bench/loop_bench.py [--triggers timer,wrench] [--rate-hz 500] [--rtf 1]
        [--scenario door_handle_turn] [--set NODE:PARAM:=VALUE] [--plot latency.png]

1. bare: the rclpy round trip to an echo process (WrenchStamped in, TwistStamped out with
   the same stamp, EventsExecutor, no computation): the floor for anything through DDS;
2. per control trigger (the controllers' `control_trigger`: `timer` steps at rate_hz,
   `wrench` on each wrench sample), one `physint-run --wall-clock` of the scenario, all
   five nodes (the emulator stamps each wrench sample with the wall clock when it
   publishes it), with this process listening on the same domain: the first grasp/twist
   and task/twist that carry each sample's stamp (the controllers stamp a twist with the
   sample it used), and task/status for the wall windows of the `interacting` phase.
   Only samples stamped in those windows count: the estimator, the grasp law on contact
   and the task law all run. Latency of a sample = its first twist's arrival here minus
   its stamp (sensor publication to command arrival, both DDS hops included). Rates:
   twists received per wall second in the windows, and per simulated second (over the
   emulator's achieved real-time factor); physics rate = that factor over the physics
   timestep.

Prints the figures (median, p99, max per path; the rates), optionally a latency histogram
(--plot), and last one JSON line: the first trigger's figures (`measured_phase`,
`control_rates_hz` per simulated s, latencies, `bare_rtt_p99_ms`, `physics_rate_hz`,
p99 ratios to the bare round trip) and `by_trigger` with every trigger's.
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

    # --- 2. the interacting phase of a real run -----------------------------------------------
    def interacting(self, cmd: list[str], env: dict, log: Path, timeout: float) -> dict:
        """Run `cmd` (physint-run on this domain, on wall-clock stamps) and listen to it:
        the first grasp/twist and task/twist carrying each wrench stamp (the controllers
        stamp a twist with the sample it used; the emulator stamps a sample when it
        publishes it), the raw wrench stream, and task/status for the wall-time windows of
        the interacting phase. A sample's latency is its first twist's arrival here
        minus its stamp."""
        from geometry_msgs.msg import TwistStamped, WrenchStamped
        from std_msgs.msg import String
        from physint_ros.nodes.common import QOS_COMMAND, QOS_SENSOR, QOS_STATUS, stamp_s, topic
        node = self.node
        wrench_stamps: list[float] = []
        twist_at: dict[str, dict[int, float]] = {'grasp': {}, 'task': {}}
        twists: dict[str, list[float]] = {'grasp': [], 'task': []}   # every arrival
        windows: list[list[float]] = []          # [start, end] wall s while interacting

        def on_wrench(msg):
            wrench_stamps.append(stamp_s(msg))

        def on_twist(channel, msg):
            t = time.time()
            twists[channel].append(t)
            twist_at[channel].setdefault(_stamp_key(msg.header), t)

        def on_status(msg):
            try:
                phase = json.loads(msg.data).get('phase')
            except (ValueError, AttributeError):
                return
            t = time.time()
            inside = bool(windows) and windows[-1][1] is None
            if phase == 'interacting' and not inside:
                windows.append([t, None])
            elif phase != 'interacting' and inside:
                windows[-1][1] = t

        subs = [node.create_subscription(WrenchStamped, topic('ft/wrench'), on_wrench,
                                         QOS_SENSOR),
                node.create_subscription(String, topic('task/status'), on_status, QOS_STATUS)]
        for channel in ('grasp', 'task'):
            subs.append(node.create_subscription(
                TwistStamped, topic(f'{channel}/twist'),
                lambda m, c=channel: on_twist(c, m), QOS_COMMAND))
        with open(log, 'w') as log_file:
            proc = subprocess.Popen(cmd, stdout=log_file, stderr=subprocess.STDOUT, env=env,
                                    text=True)
            end = time.monotonic() + timeout
            while proc.poll() is None and time.monotonic() < end:
                self.executor.spin_once(timeout_sec=0.01)
            if proc.poll() is None:
                proc.kill()
            proc.wait()
        for sub in subs:
            node.destroy_subscription(sub)
        lines = [ln for ln in log.read_text().splitlines() if ln.startswith('{')]
        run = json.loads(lines[-1]) if lines else {'success': False,
                                                   'reason': f'no summary (see {log})'}
        if windows and windows[-1][1] is None:
            windows[-1][1] = time.time()

        def inside(t):
            return any(a <= t <= b for a, b in windows)

        wall = sum(b - a for a, b in windows)
        rtf = (run.get('emulator') or {}).get('real_time_factor')   # achieved, whole run
        out = {'interacting_wall_s': round(wall, 3), 'run': run, 'rtf_achieved': rtf,
               'wrench_samples': sum(1 for t in wrench_stamps if inside(t))}
        for channel in ('grasp', 'task'):
            lat = [t - k * 1e-9 for k, t in twist_at[channel].items() if inside(k * 1e-9)]
            out[channel] = _percentiles(lat)
            out[channel]['latencies_ms'] = [round(v * 1e3, 4) for v in lat]
            n = sum(1 for t in twists[channel] if inside(t))
            out[channel]['rate_wall_hz'] = round(n / wall, 1) if wall else None
            out[channel]['rate_sim_hz'] = round(n / wall / rtf, 1) if wall and rtf else None
        out['wrench_rate_wall_hz'] = round(out['wrench_samples'] / wall, 1) if wall else None
        return out


def _physics_timestep() -> float:
    """The emulator's physics timestep (s) from its params file."""
    from physint_ros.sim.emulator_params import load_emulator_params
    return float(load_emulator_params()['timestep'])


def _plot(path: Path, results: dict, bare: dict) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    for ax, channel in zip(axes, ('grasp', 'task')):
        for trigger, r in results.items():
            lat = r[channel]['latencies_ms']
            if lat:
                ax.hist(lat, bins=np.linspace(0, max(6.0, np.percentile(lat, 99.5)), 80),
                        histtype='step', label=f'{trigger} (p99 {r[channel]["p99_ms"]} ms)')
        if bare.get('p99_ms'):
            ax.axvline(bare['p99_ms'], color='k', ls='--', lw=0.8,
                       label=f'bare round trip p99 {bare["p99_ms"]} ms')
        ax.set_title(f'raw wrench -> {channel}/twist, interacting phase')
        ax.set_xlabel('latency (ms)')
        ax.legend(fontsize=8)
    axes[0].set_ylabel('samples')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    if argv is None and len(sys.argv) > 1 and sys.argv[1] == '--echo':
        return _echo_main()
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--rate-hz', type=float, default=500.0, help='controller rate')
    parser.add_argument('--triggers', default='timer,wrench',
                        help='control_trigger values to run, comma-separated (one door run '
                        'each; the first gives the headline figures)')
    parser.add_argument('--scenario', default='door_handle_turn')
    parser.add_argument('--pings', type=int, default=2000)
    parser.add_argument('--domain-id', type=int, default=230 - os.getpid() % 20)
    parser.add_argument('--rtf', type=float, default=1.0, help='emulator real-time factor')
    parser.add_argument('--set', action='append', default=[], metavar='NODE:PARAM:=VALUE',
                        help='extra node parameter for the runs (physint-run --set)')
    parser.add_argument('--timeout', type=float, default=400.0, help='wall s per run')
    parser.add_argument('--plot', type=Path, default=None,
                        help='latency histogram PNG (both paths, every trigger)')
    args = parser.parse_args(argv)
    triggers = [t for t in args.triggers.split(',') if t]
    bad = [t for t in triggers if t not in ('timer', 'wrench')]
    if bad or not triggers:
        parser.error(f'--triggers: expected timer and/or wrench, got {args.triggers!r}')

    env = localhost_env(dict(os.environ), args.domain_id)
    env['PYTHONUNBUFFERED'] = '1'
    log_dir = Path(tempfile.mkdtemp(prefix='loop-bench-'))
    echo = procs.start('echo', [sys.executable, str(Path(__file__).resolve()), '--echo'],
                       env, log_dir)
    bench = Bench(args.domain_id)
    results = {}
    try:
        bare = bench.bare(args.pings, 0.002)
        print(f'bare rclpy round trip (echo process): median {bare["median_ms"]} ms, '
              f'p99 {bare["p99_ms"]} ms over {bare["n"]}', flush=True)
        procs.stop_all([echo])
        for trigger in triggers:
            cmd = [sys.executable, '-m', 'physint_ros.cli.run', args.scenario, '--domain-id',
                   str(args.domain_id), '--rtf', str(args.rtf), '--wall-clock']
            for node in ('grasp_controller', 'task_controller'):
                cmd += ['--set', f'{node}:rate_hz:={args.rate_hz}',
                        '--set', f'{node}:control_trigger:={trigger}']
            for extra in args.set:
                cmd += ['--set', extra]
            r = results[trigger] = bench.interacting(cmd, env, log_dir / f'run_{trigger}.log',
                                                     args.timeout)
            run = r['run']
            print(f'{args.scenario}, control_trigger {trigger}: interacting '
                  f'{r["interacting_wall_s"]} wall s, emulator at {r["rtf_achieved"]} x real '
                  f'time, success {run.get("success")} ({run.get("reason")})', flush=True)
            for channel in ('grasp', 'task'):
                c = r[channel]
                print(f'  raw wrench -> {channel}/twist: median {c["median_ms"]} ms, p99 '
                      f'{c["p99_ms"]} ms, max {c.get("max_ms")} ms over {c["n"]} samples; '
                      f'{c["rate_sim_hz"]} twists per sim s, {c["rate_wall_hz"]} per wall s',
                      flush=True)
    finally:
        bench.close()
        procs.stop_all([echo])
    if args.plot:
        _plot(args.plot, results, bare)
        print(f'plot: {args.plot}')
    dt = _physics_timestep()

    def ratio(c):
        return round(c['p99_ms'] / bare['p99_ms'], 2) \
            if c['p99_ms'] and bare['p99_ms'] else None

    def headline(r: dict) -> dict:
        return {'measured_phase': 'interacting',
                'control_rates_hz': {c: r[c]['rate_sim_hz'] for c in ('grasp', 'task')},
                'control_rates_wall_hz': {c: r[c]['rate_wall_hz'] for c in ('grasp', 'task')},
                'grasp_latency_median_ms': r['grasp']['median_ms'],
                'grasp_latency_p99_ms': r['grasp']['p99_ms'],
                'grasp_latency_max_ms': r['grasp'].get('max_ms'),
                'task_latency_median_ms': r['task']['median_ms'],
                'task_latency_p99_ms': r['task']['p99_ms'],
                'task_latency_max_ms': r['task'].get('max_ms'),
                'grasp_p99_vs_bare': ratio(r['grasp']), 'task_p99_vs_bare': ratio(r['task']),
                'physics_rate_hz': round(r['rtf_achieved'] / dt, 1)
                if r['rtf_achieved'] else None,
                'wrench_rate_wall_hz': r['wrench_rate_wall_hz'],
                'run_success': r['run'].get('success')}

    first = headline(results[triggers[0]])
    print(json.dumps({**first, 'control_trigger': triggers[0],
                      'bare_rtt_median_ms': bare['median_ms'],
                      'bare_rtt_p99_ms': bare['p99_ms'], 'controller_rate_hz': args.rate_hz,
                      'rtf': args.rtf, 'scenario': args.scenario,
                      'by_trigger': {t: headline(r) for t, r in results.items()}}))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
