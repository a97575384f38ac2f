"""Glue shared by the physint nodes: named QoS profiles, topic names, the Jazzy main
idiom, parameter declaration with descriptors, on-set validation, JSON-in-String helpers
and freshness tracking of the latest message of a stream.

Nothing here computes anything physical; the nodes convert and call the core.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
import os
import sys
import threading
from typing import Any, Callable, Generic, Iterable, Sequence, TypeVar

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
import rclpy
from rclpy.exceptions import InvalidParameterValueException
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
#: commands (twists, hand targets): reliable, the newest matters.
QOS_COMMAND = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
#: status and estimates (JSON records): reliable, a short queue so no phase is lost.
QOS_STATUS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=20,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
#: requests out (task_request, task_spec, task_cancel): reliable and transient-local, so a
#: request sent before the planner or a controller matched is still delivered; depth 1:
#: a late subscriber gets only each sender's newest request (the ids make the replay
#: safe: core/requests.py).
QOS_REQUEST = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: requests in: the same, compatible with QOS_REQUEST (and only with transient-local
#: publishers), with a short queue so a burst is not lost while a plan is computed.
QOS_REQUEST_QUEUE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                               reliability=ReliabilityPolicy.RELIABLE,
                               durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: a periodically republished state (believed object poses): reliable, newest only.
QOS_STATE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)


# --- JSON records in std_msgs/String ---------------------------------------------------------
R = TypeVar('R', bound=Record)


def string_msg(record: Record) -> String:
    return String(data=record.to_json())


def record_from_msg(cls: type[R], msg: String) -> R:
    """Decode a record from a String message; RecordError (a ValueError) when malformed."""
    return cls.from_json(msg.data)


def subscribe_requests(node: Node, on_request: Callable[[String], None],
                       on_spec: Callable[[String], None],
                       on_cancel: Callable[[String], None]) -> None:
    """The request topics, `task_request` (TaskRequest), `task_spec` (hand-written
    PhysicalInteractionTask) and `task_cancel` (TaskCancel), with QOS_REQUEST_QUEUE (a
    publisher with another durability than transient-local is incompatible: rclpy logs it
    on the subscriber's side)."""
    node.create_subscription(String, topic('task_request'), on_request, QOS_REQUEST_QUEUE)
    node.create_subscription(String, topic('task_spec'), on_spec, QOS_REQUEST_QUEUE)
    node.create_subscription(String, topic('task_cancel'), on_cancel, QOS_REQUEST_QUEUE)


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


def robot_pose(value: Any) -> str | None:
    """A `robot_base` parameter: x y z roll pitch yaw (m, rad)."""
    if len(value) != 6:
        return f'expected 6 numbers (x y z roll pitch yaw), got {list(value)!r}'
    return None


def arm_joints(value: Any) -> str | None:
    """A `robot_joints` parameter: the 7 arm joint angles (rad)."""
    if len(value) != 7:
        return f'expected 7 joint angles (rad), got {list(value)!r}'
    return None


def robot_base_se3(node):
    """world_M_base (a pinocchio SE3) from the node's `robot_base` parameter."""
    from physint_ros.core.se3 import se3_from_xyz_rpy
    base = [float(v) for v in node.get_parameter('robot_base').value]
    return se3_from_xyz_rpy(base[:3], base[3:])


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


def spin(node: Node, executor, stop: Callable[[], bool] = lambda: False) -> None:
    """rclpy.spin(node, executor) that also ends on an external shutdown or when `stop()`.

    rclpy 7.1's EventsExecutor.spin() does not notice that the signal handler shut the
    context down (measured here: it keeps running, at 100 % CPU with a timer), so spin
    in slices and check between them.
    """
    executor.add_node(node)
    try:
        while rclpy.ok(context=node.context) and not stop():
            executor.spin_once(timeout_sec=0.1)
    finally:
        executor.remove_node(node)
        # let go of every entity before destroy_node: the one recorded teardown hang sat
        # in destroy_node (the type-description service's destroy) with the executor alive
        executor.shutdown(timeout_sec=1.0)


#: seconds a node's teardown (destroy_node, rclpy shutdown) may take before it dumps its
#: threads' stacks to its log, and before it gives up on the teardown and exits (status 0,
#: the work is done; a log line says so) rather than wait for the orchestrator's SIGKILL
TEARDOWN_WATCHDOG_S = 3.0
TEARDOWN_EXIT_S = 4.5


def _teardown_hung() -> None:
    """The teardown has not ended in TEARDOWN_EXIT_S (its stacks are in the log since
    TEARDOWN_WATCHDOG_S): say so and end the process without it."""
    print(f'teardown hung for {TEARDOWN_EXIT_S:g} s (stacks above): exiting without it',
          file=sys.stderr, flush=True)
    os._exit(0)


def run_node(node_class: Callable[[], Node], args: list[str] | None = None,
             executor: str = 'events') -> int:
    """The Jazzy main idiom for one node: localhost DDS defaults, init, spin until
    Ctrl-C / SIGTERM / external shutdown, destroy, try_shutdown.

    SIGINT and SIGTERM only set a flag that ends the spin loop between callbacks, so the
    node is destroyed before the context goes down (rclpy's own handler shuts the context
    while a timer callback may be publishing). A configuration error in the constructor
    is printed on one line and gives exit status 2.
    """
    import signal
    from rclpy.signals import SignalHandlerOptions

    import faulthandler

    # a hang reports itself: SIGUSR1 (the orchestrator sends it to a child that did not
    # stop on SIGINT) dumps every thread's Python stack to stderr, the node's log; a
    # teardown longer than TEARDOWN_WATCHDOG_S dumps them without being asked
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    apply_localhost_defaults()
    rclpy.init(args=sys.argv if args is None else args,
               signal_handler_options=SignalHandlerOptions.NO)
    stopping = []

    def on_signal(signum, _frame):
        stopping.append(signum)

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    node = None
    try:
        try:
            node = node_class()
        except (ValueError, InvalidParameterValueException) as err:
            # a configuration error (also a start-up value outside a declared range, which
            # rclpy raises as its own exception): one line, exit status 2
            print(f'error: {err}', file=sys.stderr)
            return 2
        spin(node, make_executor(executor), stop=lambda: bool(stopping))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        faulthandler.dump_traceback_later(TEARDOWN_WATCHDOG_S, exit=False)
        give_up = threading.Timer(TEARDOWN_EXIT_S, _teardown_hung)
        give_up.daemon = True
        give_up.start()
        try:
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown()
        finally:
            give_up.cancel()
            faulthandler.cancel_dump_traceback_later()
    return 0


def decode_or_log(node: Node, cls: type[R], msg: String, what: str) -> R | None:
    """Decode a record; a malformed one is logged (throttled) and None returned."""
    try:
        return record_from_msg(cls, msg)
    except RecordError as err:
        node.get_logger().error(f'ignoring malformed {what}: {err}',
                                throttle_duration_sec=1.0)
        return None


# --- message conversions not in physint_msgs_py.convert ------------------------------------
def stamp_s(msg) -> float:
    """Header stamp of a stamped message in seconds."""
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def joint_positions(msg, known: Iterable[str] | None = None) -> dict[str, float]:
    """name -> position of a sensor_msgs/JointState; ValueError when the lengths differ, a
    value is not finite, a name repeats or (with `known`) a name is not known."""
    if len(msg.position) != len(msg.name):
        raise ValueError(f'JointState: {len(msg.name)} names but {len(msg.position)} '
                         f'positions')
    out = {str(n): float(p) for n, p in zip(msg.name, msg.position)}
    if len(out) != len(msg.name):
        raise ValueError(f'JointState: repeated names in {list(msg.name)}')
    if known is not None:
        unknown = sorted(set(out) - set(known))
        if unknown:
            raise ValueError(f'JointState: unknown joints {unknown}')
    bad = [n for n, p in out.items() if not math.isfinite(p)]
    if bad:
        raise ValueError(f'JointState: non-finite position of {", ".join(bad)}')
    return out


#: a pose whose quaternion norm is further than this from 1 is rejected (not normalised:
#: a sender that does not produce unit quaternions is broken, and its pose is a guess)
UNIT_QUATERNION_TOL = 1e-3
#: the wrist F/T sensor's range per axis (N, N m): an ATI Mini45 (SI-580-20) reads up to
#: 580 N and 20 N m; a reading beyond it is a saturated or corrupt sample, not a force
FT_FORCE_RANGE_N = 580.0
FT_TORQUE_RANGE_NM = 20.0


def check_frame(msg, expected: str | Sequence[str], what: str) -> None:
    """ValueError unless the stamped message's header.frame_id is `expected` (or one of
    them)."""
    frame = msg.header.frame_id
    allowed = (expected,) if isinstance(expected, str) else tuple(expected)
    if frame not in allowed:
        raise ValueError(f'{what}: frame_id {frame!r}, expected '
                         f'{" or ".join(repr(a) for a in allowed)}')


def log_drop(node: Node, drops, what: str, err: Exception) -> None:
    """Count a malformed or rejected message on `what` in `drops` (viz.diagnostics
    DropCounter, published on /diagnostics) and log it, at most once a second per topic."""
    drops.drop(what)
    if drops.log_due(what, now_s(node)):
        node.get_logger().error(f'ignoring {what}: {err} ({drops.counts[what]} dropped in all)')


def checked_pose(msg, expected_frame: str, what: str):
    """world_M_frame (pin.SE3) of a PoseStamped: ValueError on a wrong frame_id, a
    non-finite value or a quaternion whose norm is not 1 (within UNIT_QUATERNION_TOL)."""
    from physint_msgs_py.convert import se3_from_pose_msg
    check_frame(msg, expected_frame, what)
    q = msg.pose.orientation
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if not math.isfinite(norm) or abs(norm - 1.0) > UNIT_QUATERNION_TOL:
        raise ValueError(f'{what}: quaternion norm {norm:.6g}, expected 1 '
                         f'(+/- {UNIT_QUATERNION_TOL:g})')
    return se3_from_pose_msg(msg.pose)


def checked_wrench(msg, expected_frame: str, what: str,
                   force_range: float = FT_FORCE_RANGE_N,
                   torque_range: float = FT_TORQUE_RANGE_NM):
    """[f; m] of a WrenchStamped: ValueError on a wrong frame_id, NaN/inf, or a component
    beyond the sensor's range (N, N m)."""
    from physint_msgs_py.convert import wrench_from_msg
    check_frame(msg, expected_frame, what)
    w = wrench_from_msg(msg.wrench)
    f, m = max(abs(float(v)) for v in w[:3]), max(abs(float(v)) for v in w[3:])
    if f > force_range or m > torque_range:
        raise ValueError(f'{what}: outside the sensor range ({f:.1f} N > {force_range:g} N '
                         f'or {m:.2f} N m > {torque_range:g} N m per axis)')
    return w


def joint_state_msg(positions: dict[str, float], t: float, frame_id: str = ''):
    from sensor_msgs.msg import JointState
    from physint_msgs_py.convert import header
    return JointState(header=header(frame_id, t), name=list(positions),
                      position=[float(v) for v in positions.values()])


def posture_msg(q, t: float):
    """`arm/posture_reference`: the arm joints (rad) the emulator's IK null space pulls
    toward (the approved configurations of the whole-task check)."""
    from physint_ros.core.kinematics import ARM_JOINTS
    return joint_state_msg(dict(zip(ARM_JOINTS, (float(v) for v in q))), t)


def tactile_from_image(msg, rows: int = 8, cols: int = 5):
    """(rows, cols) pressure array (kPa) of a `tactile/<finger>` sensor_msgs/Image
    (32FC1, docs/conventions.md); ValueError on another encoding, size or NaN."""
    import numpy as np
    if msg.encoding != '32FC1':
        raise ValueError(f'tactile image: expected encoding 32FC1, got {msg.encoding!r}')
    if (msg.height, msg.width) != (rows, cols):
        raise ValueError(f'tactile image: expected {rows}x{cols}, got '
                         f'{msg.height}x{msg.width}')
    if msg.step and msg.step != 4 * cols:
        raise ValueError(f'tactile image: expected step {4 * cols}, got {msg.step}')
    data = np.frombuffer(bytes(msg.data), dtype='>f4' if msg.is_bigendian else '<f4')
    if data.size != rows * cols:
        raise ValueError(f'tactile image: expected {rows * cols} floats, got {data.size}')
    pressure = data.reshape(rows, cols).astype(float)
    if not np.all(np.isfinite(pressure)):
        raise ValueError('tactile image: non-finite pressure')
    return pressure
