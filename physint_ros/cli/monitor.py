"""physint-run's monitor: the orchestrator's own rclpy node on the run's domain.

It publishes the requests (`task_request`, or `task_spec` for a hand-written plan; both
reliable and transient-local, QOS_REQUEST, so a request sent before the planner matched is
not lost; a re-send keeps the request id, which the planner and the controllers recognise:
nothing is planned or restarted) and, on an interrupt or a timeout, `task_cancel` for the
current request (the controllers hold still before the graph is torn down),
subscribes to what the nodes publish and keeps it: the latched object models, the plan,
the planner / task / grasp status of the current request, the emulator's status, and the
ground truth (`sim/object_joints`, `sim/objects/<name>/pose`, `ee_pose` with a lift goal),
the compensated wrench with the published grasp link. While the trial runs, the ground
truth and the wrench feed the Episode (physint_ros.core.episode, the judge) on the graph's
clock (the newest emulator stamp), and the two controllers' twists are counted for the
control rates. With --record, a Recorder (physint_ros.record) writes every topic.

rclpy and the message packages are imported when the node is opened, not at import.
"""
from __future__ import annotations

import json
from pathlib import Path
import time
from typing import Any

from physint_ros.cli.supervisor import log
from physint_ros.core.episode import Episode
from physint_ros.core.scenario import Scenario


def rate_hz(times: list[float]) -> float:
    """Average rate of arrival times (s): (n - 1) / span; 0 with fewer than two."""
    if len(times) < 2 or times[-1] <= times[0]:
        return 0.0
    return (len(times) - 1) / (times[-1] - times[0])


class Monitor:
    """The in-process node and the state its callbacks keep; `open()` creates the node,
    `spin()` runs the callbacks, `close()` destroys it."""

    def __init__(self, scenario: Scenario, episode: Episode, domain_id: int,
                 record: Path | None = None):
        self.scenario = scenario
        self.episode = episode            # the judge: fed while `judging()`
        self.domain_id = domain_id
        self.record_path = record
        self.t0 = time.monotonic()
        self.node = None
        self.executor = None
        self.recorder = None
        self._disc = 0.0                  # last recorder discovery (monotonic s)
        # state fed by the callbacks
        self.models_received = False
        self.plan = None
        self.plan_received_t: float | None = None
        self.planner_error: str | None = None
        self.task_status = None
        self.grasp_status = None
        self.emulator_status: dict | None = None
        self.object_joints: dict[str, float] = {}
        self.joints_received = False
        self.world_M_roots: dict[str, Any] = {}   # ground-truth frame O of every object
        self.wrench_received = False
        self.h_M_g = None                 # the published grasp link (hand to grasp frame)
        self.twist_times: dict[str, list[float]] = {'grasp': [], 'task': []}
        self.measuring = False
        self.phase_marks: list[tuple[float, str]] = []
        self.request_t: float | None = None
        self.request_sim_t: float | None = None
        self.sim_t: float | None = None         # the newest emulator stamp (graph clock)
        self.force_cap: float | None = None
        self.request_id = ''
        self.sim_span: tuple[float, float] | None = None   # emulator stamps while measuring

    def now(self) -> float:
        """Wall s since the monitor was made (the run's start)."""
        return time.monotonic() - self.t0

    # --- the node ------------------------------------------------------------------------
    def open(self) -> None:
        import rclpy
        from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
        from rclpy.experimental import EventsExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rclpy.signals import SignalHandlerOptions
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String

        from physint_ros.nodes.common import (QOS_LATCHED, QOS_REQUEST, QOS_SENSOR,
                                              QOS_STATUS, topic)

        rclpy.init(args=[], domain_id=self.domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        node = rclpy.create_node('physint_run', start_parameter_services=False)
        self.node = node
        self.request_pub = node.create_publisher(String, topic('task_request'), QOS_REQUEST)
        self.spec_pub = node.create_publisher(String, topic('task_spec'), QOS_REQUEST)
        self.cancel_pub = node.create_publisher(String, topic('task_cancel'), QOS_REQUEST)
        node.create_subscription(String, topic('objects/models'), self._on_models, QOS_LATCHED)
        node.create_subscription(String, topic('plan'), self._on_plan, QOS_LATCHED)
        node.create_subscription(String, topic('planner/status'), self._on_planner_status,
                                 QOS_STATUS)
        node.create_subscription(String, topic('task/status'), self._on_task_status,
                                 QOS_STATUS)
        node.create_subscription(String, topic('grasp/status'), self._on_grasp_status,
                                 QOS_STATUS)
        node.create_subscription(String, topic('emulator/status'), self._on_emulator_status,
                                 QOS_STATUS)
        node.create_subscription(JointState, topic('sim/object_joints'), self._on_joints,
                                 QOS_SENSOR)
        node.create_subscription(WrenchStamped, topic('ft/wrench_compensated'),
                                 self._on_wrench, QOS_SENSOR)
        node.create_subscription(PoseStamped, topic('grasp_link'), self._on_grasp_link,
                                 QOS_SENSOR)
        counting = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
        for channel in ('grasp', 'task'):
            node.create_subscription(TwistStamped, topic(f'{channel}/twist'),
                                     lambda _raw, c=channel: self._on_twist(c), counting,
                                     raw=True)
        for obj in self.scenario.objects:       # ground truth: pose goal, disturbance, lift
            node.create_subscription(PoseStamped, topic(f'sim/objects/{obj.name}/pose'),
                                     lambda m, n=obj.name: self._on_object_pose(n, m),
                                     QOS_SENSOR)
        if self.scenario.success.lift is not None:   # the lift's slip: the true hand frame
            node.create_subscription(PoseStamped, topic('ee_pose'), self._on_ee_pose,
                                     QOS_SENSOR)
        self.executor = EventsExecutor()
        self.executor.add_node(node)
        if self.record_path:
            from physint_ros.record import Recorder
            self.recorder = Recorder(node, self.record_path)

    def spin(self, seconds: float) -> None:
        """Process callbacks for `seconds` (recorder discovery every 0.5 s)."""
        end = time.monotonic() + seconds
        while True:
            self.executor.spin_once(timeout_sec=min(0.02, max(0.0, end - time.monotonic())))
            if self.recorder is not None and time.monotonic() - self._disc > 0.5:
                self._disc = time.monotonic()
                self.recorder.discover()
            if time.monotonic() >= end:
                return

    def close_recorder(self) -> dict[str, int] | None:
        """Close the MCAP file: {topic: messages}, None without --record."""
        return self.recorder.close() if self.recorder is not None else None

    def close(self) -> None:
        if self.node is not None:
            import rclpy
            if self.executor is not None:
                self.executor.shutdown()
            self.node.destroy_node()
            rclpy.try_shutdown()

    def streams_missing(self) -> list[str]:
        """The streams the graph check waits for that have not arrived yet."""
        missing = []
        if not self.models_received:
            missing.append('latched objects/models')
        if not self.joints_received or self.emulator_status is None:
            missing.append('emulator streams (sim/object_joints, emulator/status)')
        if not self.wrench_received:
            missing.append('ft/wrench_compensated')
        return missing

    # --- the trial -------------------------------------------------------------------------
    def begin_trial(self) -> None:
        """The trial starts here: keep the ground truth it is judged from, start measuring."""
        self.episode.begin(self.sim_t or 0.0, self.object_joints, self.world_M_roots)
        self.episode.phase(self.sim_t or 0.0, 'planning')
        self.request_t = self.now()
        self.request_sim_t = self.sim_t
        self.measuring = True

    def send(self, step, request_id: str) -> None:
        """Publish one step of the scenario (a request, or a hand-written task through the
        planner) and forget the previous request's plan and status."""
        from physint_msgs_py.records import PhysicalInteractionTask
        from std_msgs.msg import String
        self.request_id = request_id
        step.request_id = request_id
        self.plan, self.task_status, self.grasp_status = None, None, None
        self.planner_error = None
        if isinstance(step, PhysicalInteractionTask):
            # through the planner: the same whole-task check as every planned task
            self.spec_pub.publish(String(data=step.to_json()))
            log(f'sent hand-written task {request_id}: {step.object}/{step.part}')
        else:
            self.request_pub.publish(String(data=step.to_json()))
            log(f'sent request {request_id}: {step.object}/{step.part} {step.action}')

    def resend(self, step) -> None:
        """Publish the current step again, same request id (idempotent: a request the
        planner has already planned, or that a controller runs, is not planned nor
        restarted again)."""
        from physint_msgs_py.records import PhysicalInteractionTask
        from std_msgs.msg import String
        pub = self.spec_pub if isinstance(step, PhysicalInteractionTask) else self.request_pub
        pub.publish(String(data=step.to_json()))
        log(f'sent {self.request_id} again (same id)')

    def cancel(self, reason: str) -> None:
        """`task_cancel` of the current request: the controllers hold still, keep the finger
        targets and report it failed, "cancelled: <reason>"."""
        from physint_msgs_py.records import TaskCancel
        from std_msgs.msg import String
        if not self.request_id or self.node is None:
            return
        self.cancel_pub.publish(String(data=TaskCancel(request_id=self.request_id,
                                                       reason=reason).to_json()))
        log(f'cancelled {self.request_id}: {reason}')

    def sim_elapsed(self) -> float:
        """Simulated s the emulator stamped while measuring."""
        return self.sim_span[1] - self.sim_span[0] if self.sim_span else 0.0

    def control_rates(self, wall_clock: bool) -> tuple[dict[str, float], dict[str, float]]:
        """(rates, rates per wall s) of the two controllers' twists received while
        measuring; `rates` per second of simulated time unless `wall_clock` (or less than
        0.5 simulated s), then the wall rates."""
        rates_wall = {c: round(rate_hz(t), 1) for c, t in self.twist_times.items()}
        rates = dict(rates_wall)
        if not wall_clock and self.sim_span and self.sim_span[1] - self.sim_span[0] > 0.5:
            span = self.sim_span[1] - self.sim_span[0]   # per second of simulated time
            rates = {c: round(len(t) / span, 1) for c, t in self.twist_times.items()}
        return rates, rates_wall

    # --- callbacks: convert and keep; the peaks go through the core's frames ---------------
    def _on_models(self, _msg) -> None:
        self.models_received = True

    def _on_plan(self, msg) -> None:
        from physint_msgs_py.records import PhysicalInteractionTask
        from physint_msgs_py.strict import RecordError
        try:
            plan = PhysicalInteractionTask.from_json(msg.data)
        except RecordError as err:
            log(f'malformed plan ignored: {err}')
            return
        if plan.request_id != self.request_id:
            return
        if self.plan is None or plan.to_json() != self.plan.to_json():
            self._set_plan(plan)

    def _set_plan(self, plan) -> None:
        from physint_ros.core.control.task_controller import TaskController
        from physint_ros.core.hands import load_hand
        self.plan = plan
        self.plan_received_t = self.now()
        hand = load_hand(plan.hand if plan.hand != 'ideal' else 'barrett')
        self.force_cap = None if plan.joint_path else TaskController(plan).force_cap
        self.h_M_g = plan.HMG_star.to_se3()
        self.episode.use_plan(plan, hand.ft_sensor)

    def _decode_status(self, msg):
        from physint_msgs_py.records import TaskStatus
        from physint_msgs_py.strict import RecordError
        try:
            return TaskStatus.from_json(msg.data)
        except RecordError as err:
            log(f'malformed status ignored: {err}')
            return None

    def _on_planner_status(self, msg) -> None:
        status = self._decode_status(msg)
        if status is not None and status.request_id == self.request_id and \
                status.phase == 'failed':
            if self.plan is not None:   # a re-plan (a restarted planner, the request
                #                         re-sent): the controllers run the first plan on
                log(f'planner: {status.reason} (the plan received runs on)')
                return
            self.planner_error = status.reason

    def _on_task_status(self, msg) -> None:
        status = self._decode_status(msg)
        if status is None or status.request_id != self.request_id:
            return
        if self.task_status is None or status.phase != self.task_status.phase:
            self.phase_marks.append((self._t_rel(), status.phase))
            if status.phase in ('done', 'failed') and self.episode.t0 is not None:
                self.episode.phase(self.sim_t, status.phase)
            log(f'task: {status.phase}' + (f' ({status.reason})' if status.reason else ''))
        self.task_status = status

    def _on_grasp_status(self, msg) -> None:
        status = self._decode_status(msg)
        if status is not None and status.request_id == self.request_id:
            if self.grasp_status is None or status.phase != self.grasp_status.phase:
                if self.episode.t0 is not None and self.sim_t is not None:
                    self.episode.phase(self.sim_t, status.phase)
                log(f'grasp: {status.phase}' + (f' ({status.reason})' if status.reason else ''))
            self.grasp_status = status

    def _on_emulator_status(self, msg) -> None:
        try:
            self.emulator_status = json.loads(msg.data)
        except json.JSONDecodeError:
            pass

    def _t_rel(self) -> float:
        """Time since the request on the graph's clock (the episode's clock)."""
        if self.sim_t is None or self.request_sim_t is None:
            return 0.0
        return self.sim_t - self.request_sim_t

    def _stamp(self, msg) -> float:
        from physint_msgs_py.convert import time_from_msg
        stamp = time_from_msg(msg.header.stamp)
        self.sim_t = stamp if self.sim_t is None else max(self.sim_t, stamp)
        return stamp

    def judging(self) -> bool:
        return self.measuring and self.episode.t0 is not None

    def _on_joints(self, msg) -> None:
        from physint_ros.nodes.common import joint_positions
        try:
            joints = joint_positions(msg)
        except ValueError:
            return
        self.object_joints.update(joints)
        self.joints_received = True        # also a scene without moving joints (pick_place)
        stamp = self._stamp(msg)
        if self.measuring:
            self.sim_span = (self.sim_span[0] if self.sim_span else stamp, stamp)
        if self.judging():
            self.episode.joints(stamp, self.object_joints)

    def _on_ee_pose(self, msg) -> None:
        from physint_msgs_py.convert import se3_from_pose_msg
        try:
            world_M_ee = se3_from_pose_msg(msg.pose)
        except ValueError:
            return
        self.episode.hand(self._stamp(msg), world_M_ee)

    def _on_object_pose(self, name: str, msg) -> None:
        from physint_msgs_py.convert import se3_from_pose_msg
        try:
            self.world_M_roots[name] = se3_from_pose_msg(msg.pose)
        except ValueError:
            return
        stamp = self._stamp(msg)
        if self.judging():
            self.episode.body(stamp, name, self.world_M_roots[name])

    def _on_grasp_link(self, msg) -> None:
        from physint_msgs_py.convert import se3_from_pose_msg
        try:
            self.h_M_g = se3_from_pose_msg(msg.pose)
        except ValueError:
            pass

    def _on_twist(self, channel: str) -> None:
        if self.measuring:
            self.twist_times[channel].append(time.monotonic())

    def _on_wrench(self, msg) -> None:
        from physint_msgs_py.convert import wrench_from_msg
        self.wrench_received = True
        try:
            wrench = wrench_from_msg(msg.wrench)
        except ValueError:
            return
        stamp = self._stamp(msg)
        if self.judging() and self.h_M_g is not None:
            self.episode.wrench(stamp, wrench, self.h_M_g)
