"""Glue shared by the physint nodes: named QoS profiles, topic names, the Jazzy main
idiom, parameter declaration with descriptors, on-set validation, JSON-in-String helpers
and freshness tracking of the latest message of a stream.

Nothing here computes anything physical; the nodes convert and call the core.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
import sys
from typing import Any, Callable, Generic, Iterable, Sequence, TypeVar

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, qos_profile_sensor_data, QoSProfile,
                       ReliabilityPolicy)
from std_msgs.msg import String

from physint_msgs_py.strict import Record, RecordError
from physint_ros.dds import apply_localhost_defaults

# All topics are relative names under `physint/` so that a node namespace (`-r __ns:=/r2`)
# moves the whole set; in the root namespace they resolve to /physint/<name>.
PREFIX = 'physint'


def topic(name: str) -> str:
    """Relative topic name `physint/<name>` (resolves to /physint/<name> in the root
    namespace)."""
    return f'{PREFIX}/{name}'


# --- QoS, one named profile per kind of stream (STYLE.md) ------------------------------------
#: latched state (object models, plan): a late subscriber gets the last message.
QOS_LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: sensor streams (wrench, tactile, joint states, poses from the emulator): best effort.
QOS_SENSOR = qos_profile_sensor_data
#: commands (twists, hand targets, task requests): reliable, the newest matters.
QOS_COMMAND = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
#: status and estimates (JSON records): reliable, a short queue so no phase is lost.
QOS_STATUS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=20,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
#: a periodically republished state (believed object poses): reliable, newest only.
QOS_STATE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)

QOS = {'latched': QOS_LATCHED, 'sensor': QOS_SENSOR, 'command': QOS_COMMAND,
       'status': QOS_STATUS, 'state': QOS_STATE}


def qos(name: str) -> QoSProfile:
    """The named QoS profile (latched, sensor, command, status, state)."""
    try:
        return QOS[name]
    except KeyError:
        raise ValueError(f'unknown QoS profile {name!r} (known: {", ".join(QOS)})') from None


# --- JSON records in std_msgs/String ---------------------------------------------------------
R = TypeVar('R', bound=Record)


def string_msg(record: Record) -> String:
    return String(data=record.to_json())


def record_from_msg(cls: type[R], msg: String) -> R:
    """Decode a record from a String message; RecordError (a ValueError) when malformed."""
    return cls.from_json(msg.data)


# --- parameters ----------------------------------------------------------------------------
def declare(node: Node, name: str, default: Any, description: str, *,
            read_only: bool = False, minimum: float | None = None,
            maximum: float | None = None, choices: Sequence[str] | None = None) -> Any:
    """Declare a parameter with a descriptor (range for numbers, choices in the
    constraint text) and return its value."""
    descriptor = ParameterDescriptor(description=description, read_only=read_only)
    if choices:
        descriptor.additional_constraints = f'one of: {", ".join(choices)}'
    if isinstance(default, bool):
        pass
    elif isinstance(default, int) and (minimum is not None or maximum is not None):
        descriptor.integer_range = [IntegerRange(
            from_value=int(minimum if minimum is not None else -2**31),
            to_value=int(maximum if maximum is not None else 2**31 - 1), step=0)]
    elif isinstance(default, float) and (minimum is not None or maximum is not None):
        descriptor.floating_point_range = [FloatingPointRange(
            from_value=float(minimum if minimum is not None else -1e300),
            to_value=float(maximum if maximum is not None else 1e300), step=0.0)]
    return node.declare_parameter(name, default, descriptor).value


Validator = Callable[[Any], str | None]   # returns an error text, None when valid


def positive(value: Any) -> str | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value) or value <= 0:
        return f'must be a finite number > 0, got {value!r}'
    return None


def non_negative(value: Any) -> str | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value) or value < 0:
        return f'must be a finite number >= 0, got {value!r}'
    return None


def one_of(*choices: str) -> Validator:
    def check(value: Any) -> str | None:
        return None if value in choices else \
            f'must be one of {", ".join(choices)}, got {value!r}'
    return check


def validate_parameters(rules: dict[str, Validator], params: Iterable) -> SetParametersResult:
    """The on-set callback body: the first failing rule rejects the whole change."""
    for param in params:
        rule = rules.get(param.name)
        if rule is None:
            continue
        error = rule(param.value)
        if error:
            return SetParametersResult(successful=False, reason=f'{param.name}: {error}')
    return SetParametersResult(successful=True)


def check_startup_parameters(node: Node, rules: dict[str, Validator]) -> None:
    """Check the declared values once at start-up (a params file bypasses the on-set
    callback); raise ValueError naming the parameter."""
    for name, rule in rules.items():
        error = rule(node.get_parameter(name).value)
        if error:
            raise ValueError(f'{node.get_name()}: parameter {name}: {error}')


# --- freshness -----------------------------------------------------------------------------
T = TypeVar('T')


@dataclass
class Latest(Generic[T]):
    """The newest converted value of a stream and when it arrived (s, node clock)."""

    value: T | None = None
    received: float = -math.inf
    stamp: float = 0.0     # the message's header stamp (s), when it has one

    def set(self, value: T, now: float, stamp: float = 0.0) -> None:
        self.value, self.received, self.stamp = value, now, stamp

    def fresh(self, now: float, timeout: float) -> T | None:
        """The value when it arrived within `timeout` s, else None (stale or never)."""
        return self.value if now - self.received <= timeout else None


def now_s(node: Node) -> float:
    """The node clock (sim time when use_sim_time) in seconds."""
    return node.get_clock().now().nanoseconds * 1e-9


# --- main idiom ------------------------------------------------------------------------------
def make_executor(kind: str = 'events'):
    """`events` (rclpy.experimental.EventsExecutor: lower latency) or `single`."""
    if kind == 'events':
        try:
            from rclpy.experimental import EventsExecutor
            return EventsExecutor()
        except ImportError:  # pragma: no cover - older rclpy
            pass
    return SingleThreadedExecutor()


def spin(node: Node, executor) -> None:
    """rclpy.spin(node, executor) that also ends on an external shutdown (SIGINT/SIGTERM).

    rclpy 7.1's EventsExecutor.spin() does not notice that the signal handler shut the
    context down (measured here: it keeps running, at 100 % CPU with a timer), so spin
    in slices and check rclpy.ok() between them.
    """
    executor.add_node(node)
    try:
        while rclpy.ok(context=node.context):
            executor.spin_once(timeout_sec=0.1)
    finally:
        executor.remove_node(node)


def run_node(node_class: Callable[[], Node], args: list[str] | None = None,
             executor: str = 'events') -> int:
    """The Jazzy main idiom for one node: localhost DDS defaults, init, spin until
    Ctrl-C / SIGTERM / external shutdown, destroy, try_shutdown. A configuration error in
    the constructor is printed on one line and gives exit status 2."""
    apply_localhost_defaults()
    rclpy.init(args=sys.argv if args is None else args)
    node = None
    try:
        try:
            node = node_class()
        except ValueError as err:   # configuration error: one line, exit status 2
            print(f'error: {err}', file=sys.stderr)
            return 2
        spin(node, make_executor(executor))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def decode_or_log(node: Node, cls: type[R], msg: String, what: str) -> R | None:
    """Decode a record; a malformed one is logged (throttled) and None returned."""
    try:
        return record_from_msg(cls, msg)
    except RecordError as err:
        node.get_logger().error(f'ignoring malformed {what}: {err}',
                                throttle_duration_sec=1.0)
        return None
