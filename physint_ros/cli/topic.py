"""physint-topic: `ros2 topic` list / echo / hz on rclpy's graph API (no ROS install).

    physint-topic list [-t]
    physint-topic echo TOPIC [--once] [-n N] [--timeout S]
    physint-topic hz TOPIC [--window N] [--duration S] [--timeout S]

A topic given without a leading `/` is looked up as written and as `/physint/<name>`.
Runs with the localhost DDS defaults (physint_ros.dds); `--domain-id` picks the domain.
Exit status: 0, 1 when the topic does not appear (or sends nothing) within --timeout,
2 on bad arguments.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

from physint_ros.dds import localhost_env


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='physint-topic', description=__doc__.split('\n')[0])
    parser.add_argument('--domain-id', type=int, default=None,
                        help='ROS_DOMAIN_ID (default: the environment\'s)')
    sub = parser.add_subparsers(dest='verb', required=True)
    p = sub.add_parser('list', help='list the topics of the graph')
    p.add_argument('-t', '--show-types', action='store_true')
    p.add_argument('--wait', type=float, default=1.0,
                   help='discovery time before listing (s, default 1)')
    p = sub.add_parser('echo', help='print messages as YAML')
    p.add_argument('topic')
    p.add_argument('--once', action='store_true', help='print one message and exit')
    p.add_argument('-n', type=int, default=0, help='exit after N messages')
    p.add_argument('--timeout', type=float, default=10.0,
                   help='give up when the topic or its messages do not come (s)')
    p = sub.add_parser('hz', help='print the receive rate')
    p.add_argument('topic')
    p.add_argument('--window', type=int, default=10000, help='intervals in the statistics')
    p.add_argument('--duration', type=float, default=0.0,
                   help='stop after S seconds of measuring (default: until Ctrl-C)')
    p.add_argument('--timeout', type=float, default=10.0,
                   help='give up when the topic does not appear (s)')
    p.add_argument('--json', action='store_true', help='end with one JSON line of stats')
    return parser


def _resolve_topic(node, executor, name: str, timeout: float):
    """(topic, type) once `name` (or /physint/<name>) is in the graph, else None."""
    from physint_ros.introspection import topic_type
    candidates = [name] if name.startswith('/') else [f'/{name}', f'/physint/{name}']
    deadline = time.monotonic() + timeout
    while True:
        for candidate in candidates:
            type_name = topic_type(node, candidate)
            if type_name is not None and node.get_publishers_info_by_topic(candidate):
                return candidate, type_name
        if time.monotonic() >= deadline:
            return None
        executor.spin_once(timeout_sec=0.05)


def _list(node, executor, args) -> int:
    deadline = time.monotonic() + args.wait
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    for name, types in sorted(node.get_topic_names_and_types()):
        print(f'{name} [{", ".join(types)}]' if args.show_types else name)
    return 0


def _require_topic(node, executor, args) -> tuple[str, str] | None:
    """(topic, type) of `args.topic` once the graph shows a publisher, else None after
    saying so on stderr."""
    found = _resolve_topic(node, executor, args.topic, args.timeout)
    if found is None:
        print(f'error: topic {args.topic!r} not published within {args.timeout:g} s',
              file=sys.stderr)
    return found


def _echo(node, executor, args) -> int:
    from physint_ros.introspection import adapted_qos, get_message, message_to_yaml
    found = _require_topic(node, executor, args)
    if found is None:
        return 1
    topic, type_name = found
    limit = 1 if args.once else args.n
    received = [0]

    def on_msg(msg):
        sys.stdout.write(message_to_yaml(msg) + '---\n')
        sys.stdout.flush()
        received[0] += 1

    node.create_subscription(get_message(type_name), topic, on_msg,
                             adapted_qos(node, topic))
    deadline = time.monotonic() + args.timeout
    while not limit or received[0] < limit:
        if received[0] == 0 and time.monotonic() > deadline:
            print(f'error: no message on {topic} within {args.timeout:g} s', file=sys.stderr)
            return 1
        executor.spin_once(timeout_sec=0.05)
    return 0


def _hz(node, executor, args) -> int:
    from physint_ros.introspection import adapted_qos, get_message, RateStats
    found = _require_topic(node, executor, args)
    if found is None:
        return 1
    topic, type_name = found
    stats = RateStats(args.window)
    node.create_subscription(get_message(type_name), topic,
                             lambda _raw: stats.add(time.monotonic()),
                             adapted_qos(node, topic), raw=True)
    start = time.monotonic()
    next_print = start + 1.0
    while not args.duration or time.monotonic() - start < args.duration:
        executor.spin_once(timeout_sec=0.01)
        if time.monotonic() >= next_print:
            next_print += 1.0
            _print_rate(stats.stats())
    result = stats.stats()
    _print_rate(result)
    if args.json:
        print(json.dumps({'topic': topic, 'type': type_name, 'count': stats.count,
                          **(result or {'rate_hz': 0.0})}))
    return 0 if result is not None else 1


def _print_rate(result) -> None:
    if result is None:
        print('no new messages')
    else:
        print(f'average rate: {result["rate_hz"]:.3f}\n\tmin: {result["min_s"]:.6f}s '
              f'max: {result["max_s"]:.6f}s std dev: {result["std_s"]:.6f}s '
              f'window: {result["window"]}')
    sys.stdout.flush()


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    localhost_env(os.environ, domain_id=args.domain_id)
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    rclpy.init(args=[])
    node = rclpy.create_node(f'physint_topic_{os.getpid()}', start_parameter_services=False)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        return {'list': _list, 'echo': _echo, 'hz': _hz}[args.verb](node, executor, args)
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    raise SystemExit(main())
