"""What the two controller nodes (grasp_controller, task_controller) have in common.

Both step a core controller once a plan is latched on `physint/plan`: by a timer at
`rate_hz` (`control_trigger: timer`, the default), or on each wrench sample's arrival
(`control_trigger: wrench`: the twist is computed from the sample that just came, not
from one the timer picks up to a period later; the timer then steps only when no sample
has come for 1.5 periods, so a late or stale stream still holds the arm and fails the
task). The lockstep loop steps the controllers every control period with the newest
sample held (core.pipeline), which is the timer mode; the wrench mode runs the same
steps only when the emulator's `rate_wrench` equals the control rate (250 vs 500 Hz by
default: it would step at half the rate). Both keep the newest ee pose and wrench with
their receipt times; publish a twist (frame `ee`, stamped with the wrench sample the step
used, `now` when stale), the approved posture on `arm/posture_reference` and a TaskStatus
JSON (phase changes at once, otherwise at `status_rate_hz`); and build
core.pipeline.PipelineParams from their declared parameters.

ControllerNode holds that part. A node built on it:

1. calls `super().__init__(...)` (declares rate_hz, control_trigger, wrench_timeout_s,
   pose_timeout_s, status_rate_hz, hand, hands_dir, robot_base), declares its own
   parameters with `self.declare(..., rule=...)` and its core groups with
   `self.declare_core_group(...)`, then calls `self._check_parameters()` (start-up
   values, then every change);
2. sets up its own state, then calls `self._start_control()` (the common topics and the
   timer);
3. implements `_load_plan` (build the core objects, raise ValueError on a bad plan),
   `_adopt_plan` (switch to them) and `_step` (one control step: messages to the core's
   inputs, its outputs to messages), and `_phase` and `_node_diagnostics` for
   `/diagnostics`; optionally `_held_step` (what it keeps sending while held).

Requests (core/requests.py, docs/design.md Requests): both nodes also listen to
`task_request`, `task_spec` and `task_cancel` (QOS_REQUEST_QUEUE) and execute a plan only
if it answers the current request: the newest request id heard; until a request is heard,
or when the current request's plan already runs or finished, a plan with an id never
heard counts as its own request (hand-written plans on `plan`); a plan for a request
still waiting for its own is kept back until its request arrives. A plan identical to the
running one, another plan for the running request, a stale or a cancelled one are ignored
(logged, counted in the phase diagnostics), so a re-sent request never restarts a task.
A new request id while a task runs, or a cancel of the current id, *holds* the node: the
core is no longer stepped, the twist is zero at every period, the grasp controller keeps
sending the finger targets it last sent (the hand opens nothing), and the status of the
stopped plan is `failed` with the reason "preempted by <new id>" or "cancelled" (at once,
then at `status_rate_hz`), until the next plan is adopted.

Diagnostics (physint_ros.viz.diagnostics) on `/diagnostics` (diagnostic_msgs/
DiagnosticArray) at `diagnostics_rate_hz`: `<node>: control` (achieved control rate
against rate_hz while a plan runs), `<node>: inputs` (age of the newest ee pose and wrench;
stale while a plan runs: WARN), `<node>: dropped messages` (malformed or rejected
messages by topic, counted where they are logged; new ones: WARN), `<node>: phase` (failed,
e.g. a safety stop: ERROR) and what the node adds (the grasp-link quality).
"""
from __future__ import annotations

import math
from typing import Any

from geometry_msgs.msg import PoseStamped, TwistStamped
import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from physint_msgs_py.convert import twist_stamped_msg
from physint_msgs_py.records import (PhysicalInteractionTask, TaskCancel, TaskRequest,
                                     TaskStatus)
from physint_msgs_py.strict import RecordError
from physint_ros.core import pipeline
from physint_ros.core import requests
from physint_ros.nodes.common import (check_startup_parameters, checked_pose, declare,
                                      Latest, log_drop, now_s, one_of, positive, posture_msg,
                                      record_from_msg, QOS_COMMAND, QOS_LATCHED, QOS_SENSOR,
                                      QOS_STATE, QOS_STATUS, robot_pose, stamp_s, string_msg,
                                      subscribe_requests, topic, validate_parameters,
                                      Validator)
from physint_ros.nodes.viz import diagnostic_array_msg, diagnostics_publisher
from physint_ros.viz import diagnostics as diag

ZERO6 = np.zeros(6)
TRIGGERS = one_of('wrench', 'timer')


class Throttle:
    """Republishing at a rate: a new key goes out at once, the same key at most every
    1 / rate_hz s (on the node clock)."""

    def __init__(self, key: Any = None):
        self.key, self.t = key, -1e9

    def due(self, key: Any, t: float, rate_hz: float) -> bool:
        return key != self.key or t - self.t >= 1.0 / rate_hz

    def sent(self, key: Any, t: float) -> None:
        self.key, self.t = key, t


class InputLoss:
    """Since when each required input stream has been stale (s, node clock): the stream
    that has been stale the longest, once that is `timeout` s, fails the task."""

    def __init__(self):
        self.since: dict[str, float] = {}

    def update(self, t: float, stale) -> tuple[str, float] | None:
        """The stale streams now; returns (stream, stale for s) of the longest stale one."""
        stale = set(stale)
        self.since = {k: v for k, v in self.since.items() if k in stale}
        for k in stale:
            self.since.setdefault(k, t)
        if not self.since:
            return None
        name = min(self.since, key=self.since.get)
        return name, t - self.since[name]

    def reset(self) -> None:
        self.since = {}


class ControllerNode(Node):
    """A controller node: common parameters, plan latch, ee pose and wrench holders,
    twist / posture / status publishing and the control timer (module docstring)."""

    #: PipelineParams fields outside the core groups that this node holds as parameters
    #: of the same name
    PIPELINE_FIELDS: tuple[str, ...] = ()

    def __init__(self, name: str, *, twist_topic: str, status_topic: str,
                 hand_description: str, robot_base_description: str):
        super().__init__(name)
        self._twist_topic, self._status_topic = twist_topic, status_topic
        self._rules: dict[str, Validator] = {}
        self._core_groups: dict[str, tuple[str, ...]] = {}
        self.declare('rate_hz', 500.0, 'control rate (Hz)', rule=positive,
                     minimum=1.0, maximum=5000.0)
        self.declare('control_trigger', 'timer', 'timer: a step every 1 / rate_hz s (the '
                     'lockstep loop\'s schedule); wrench: one step per wrench sample, in its '
                     'callback (the timer steps only when no sample came for 1.5 periods)',
                     rule=TRIGGERS, read_only=True)
        self.declare('wrench_timeout_s', 0.05, 'a wrench older than this is stale (s)',
                     rule=positive, minimum=0.0)
        self.declare('pose_timeout_s', 0.05, 'an ee pose older than this is stale (s)',
                     rule=positive, minimum=0.0)
        self.declare('input_loss_timeout_s', 1.0, 'a required input stale for this long '
                     'while the plan runs fails it with a reason naming the stream (s); the '
                     'arm holds still from the moment the input is stale', rule=positive,
                     minimum=0.0)
        self.declare('status_rate_hz', 10.0, f'{status_topic} republish rate (Hz); phase '
                     'changes are sent at once', rule=positive, minimum=0.1)
        self.declare('hand', 'barrett', hand_description, read_only=True)
        self.declare('hands_dir', '', 'folder of hand configs (empty: config/hands); the '
                     'same as the planner\'s', read_only=True)
        self.declare('robot_base', [0.0, 0.0, 0.5, 0.0, 0.0, 0.0], robot_base_description,
                     rule=robot_pose)
        self.declare('diagnostics_rate_hz', 1.0, '/diagnostics publish rate (Hz)',
                     rule=positive, minimum=0.01, maximum=100.0, read_only=True)
        self._hands_dir = self.get_parameter('hands_dir').value or None   # read-only

        # state of the common streams (converted values, receipt times on the node clock)
        self._ee = Latest()
        self._wrench = Latest()
        self._object = Latest()                   # the plan's believed object pose
        self._object_sub = None
        self._plan: PhysicalInteractionTask | None = None
        self._status_rate = Throttle('')
        # requests: which plan answers the current request (core/requests.py)
        self._requests = requests.RequestTracker()
        self._held: TaskStatus | None = None      # the stopped plan's status while held
        self._waiting: PhysicalInteractionTask | None = None   # a plan kept back
        self._finished_id: str | None = None      # the plan whose end the tracker knows
        self._adopted = 0                          # plans adopted, requests/plans ignored
        self._ignored = 0
        self._loss = InputLoss()
        self._loss_plan = None
        self._last_step_t = -math.inf             # node time of the last control step
        # diagnostics: control steps, input arrivals, dropped (malformed) messages
        t0 = now_s(self)
        self._steps = diag.RateMeter(t0)
        self._ee_rate = diag.RateMeter(t0)
        self._wrench_rate = diag.RateMeter(t0)
        self._drops = diag.DropCounter()

    # --- parameters ------------------------------------------------------------------------
    def declare(self, name: str, default: Any, description: str, *,
                rule: Validator | None = None, **descriptor: Any) -> Any:
        """common.declare, and `rule` checked at start-up and on every change."""
        if rule is not None:
            self._rules[name] = rule
        return declare(self, name, default, description, **descriptor)

    def declare_core_group(self, group: str) -> dict:
        """Declare `<group>.<key>` for the core class of a core.pipeline.CORE_GROUPS entry
        (its declarable DEFAULTS, less what the node or the hand sets)."""
        defaults, exclude = pipeline.CORE_GROUPS[group]
        values = {key: declare(self, f'{group}.{key}', value,
                               f'{group} parameter {key} (core default {defaults[key]!r}); '
                               f'applies from the next plan')
                  for key, value in pipeline.declarable(defaults, exclude).items()}
        self._core_groups[group] = tuple(values)
        return values

    def _check_parameters(self) -> None:
        """After the declarations: check the start-up values (a params file bypasses the
        on-set callback; ValueError naming the parameter), validate every later change and
        keep the checked values in `self._p` (read by the control step)."""
        check_startup_parameters(self, self._rules)
        self.add_on_set_parameters_callback(
            lambda params: validate_parameters(self._rules, params))
        self.add_post_set_parameters_callback(self._after_set)
        self._p = {name: self.get_parameter(name).value for name in self._rules}

    def _after_set(self, params) -> None:
        for param in params:
            if param.name in self._p:
                self._p[param.name] = param.value
            if param.name == 'rate_hz':
                self._timer.timer_period_ns = int(1e9 / param.value)
                self._timer.reset()

    def pipeline_params(self) -> pipeline.PipelineParams:
        """The pipeline's parameters as this node runs them (core.pipeline: the lockstep
        loop builds the same objects from the same files): PIPELINE_FIELDS and the
        declared core groups; the other fields keep PipelineParams' defaults."""
        return pipeline.PipelineParams(
            **{name: self.get_parameter(name).value for name in self.PIPELINE_FIELDS},
            **{group: {k: self.get_parameter(f'{group}.{k}').value for k in keys}
               for group, keys in self._core_groups.items()})

    # --- topics and timer ------------------------------------------------------------------
    def _start_control(self) -> None:
        """The common publishers (twist, posture reference, status), the plan and ee pose
        subscriptions and the control timer at `rate_hz`."""
        self._twist_pub = self.create_publisher(TwistStamped, topic(self._twist_topic),
                                                QOS_COMMAND)
        self._posture_pub = self.create_publisher(JointState, topic('arm/posture_reference'),
                                                  QOS_COMMAND)
        self._status_pub = self.create_publisher(String, topic(self._status_topic),
                                                 QOS_STATUS)
        self.create_subscription(String, topic('plan'), self._on_plan, QOS_LATCHED)
        subscribe_requests(self, self._on_request, self._on_task_spec, self._on_cancel)
        self.create_subscription(PoseStamped, topic('ee_pose'), self._on_ee_pose, QOS_SENSOR)
        self._timer = self.create_timer(1.0 / self._p['rate_hz'], self._on_timer)
        self._diagnostics_pub = diagnostics_publisher(self)
        self.create_timer(1.0 / self.get_parameter('diagnostics_rate_hz').value,
                          self._publish_diagnostics)

    # --- subscriptions -----------------------------------------------------------------------
    def _on_plan(self, msg: String) -> None:
        """A plan: adopted when it answers the current request (module docstring), kept
        back or ignored otherwise."""
        plan = self._decode(PhysicalInteractionTask, msg, 'plan')
        if plan is not None:
            self._offer(plan)

    def _offer(self, plan: PhysicalInteractionTask) -> None:
        """The tracker's decision on `plan`; adopted: the node's core objects for it, or a
        `failed` status when it cannot be executed."""
        decision = self._requests.on_plan(plan.request_id, plan.to_json())
        if decision.verdict == requests.WAIT:
            self._waiting = plan
            self.get_logger().info(decision.reason)
            return
        if not decision.acts:
            self._ignore(decision)
            return
        if self._waiting is not None and self._waiting.request_id == plan.request_id:
            self._waiting = None
        t = now_s(self)
        if self._running():     # a plan for an id never heard replaces a running task
            self._hold(f'preempted by {plan.request_id!r}', t)
        try:
            core = self._load_plan(plan)
        except (ValueError, FileNotFoundError) as err:
            self._requests.finish(plan.request_id)
            self.get_logger().error(f'cannot execute plan {plan.request_id!r}: {err}')
            self._publish_bad_plan(TaskStatus(phase='failed', reason=f'bad plan: {err}',
                                              request_id=plan.request_id, stamp=t))
            return
        self._adopt_plan(plan, core)
        self._held, self._finished_id = None, None
        self._status_rate.key = ''              # the plan's first phase goes out at once
        self._adopted += 1

    def _ignore(self, decision: requests.Decision) -> None:
        self._ignored += 1
        if decision.verdict == requests.DUPLICATE:     # (rclpy: one severity per call site)
            self.get_logger().info(decision.reason)
        else:
            self.get_logger().warning(decision.reason)

    def _running(self) -> bool:
        """A plan is latched, not held and its task has not ended."""
        return self._plan is not None and self._held is None and \
            self._phase()[0] not in ('done', 'failed')

    def _hold(self, reason: str, t: float) -> None:
        """Stop the running plan (module docstring): zero twist now and at every period,
        its status `failed` with `reason` at once."""
        self._requests.finish(self._plan.request_id)
        self._held = TaskStatus(phase='failed', reason=reason,
                                request_id=self._plan.request_id, stamp=t)
        self._hold_still(t)
        self._status_pub.publish(string_msg(self._held))
        self._status_rate.sent('failed', t)
        self.get_logger().warning(f'plan {self._plan.request_id!r} stopped: {reason}')

    def _on_request(self, msg: String) -> None:
        request = self._decode(TaskRequest, msg, 'task_request')
        if request is not None:
            self._on_request_id(request.request_id)

    def _on_task_spec(self, msg: String) -> None:
        spec = self._decode(PhysicalInteractionTask, msg, 'task_spec')
        if spec is not None:
            self._on_request_id(spec.request_id)

    def _on_request_id(self, request_id: str) -> None:
        """A request (task_request or task_spec): a new id holds a running task (preempt)
        and adopts its plan if it came first."""
        decision = self._requests.on_request(request_id)
        if not decision.acts:
            self._ignore(decision)
            return
        self.get_logger().info(decision.reason)
        if decision.verdict == requests.PREEMPT and self._running():
            self._hold(f'preempted by {request_id!r}', now_s(self))
        waiting = self._waiting
        if waiting is not None and waiting.request_id == request_id:
            self._offer(waiting)

    def _on_cancel(self, msg: String) -> None:
        cancel = self._decode(TaskCancel, msg, 'task_cancel')
        if cancel is None:
            return
        decision = self._requests.on_cancel(cancel.request_id)
        if decision.verdict != requests.CANCEL:
            self._ignore(decision)
            return
        reason = 'cancelled' + (f': {cancel.reason}' if cancel.reason else '')
        t = now_s(self)
        if self._waiting is not None and self._waiting.request_id == cancel.request_id:
            self._waiting = None
        if self._plan is not None and self._plan.request_id == cancel.request_id and \
                self._held is None:
            self._hold(reason, t)
        else:       # no plan of it here yet (a preempted task is held already)
            self._status_pub.publish(string_msg(TaskStatus(
                phase='failed', reason=reason, request_id=cancel.request_id, stamp=t)))
            self.get_logger().warning(f'request {cancel.request_id!r} {reason}')

    def _load_plan(self, plan: PhysicalInteractionTask) -> Any:
        """The core objects for `plan`; ValueError / FileNotFoundError when it is bad."""
        raise NotImplementedError

    def _adopt_plan(self, plan: PhysicalInteractionTask, core: Any) -> None:
        """Switch to `plan` and the core objects `_load_plan` built for it."""
        raise NotImplementedError

    def _publish_bad_plan(self, status: TaskStatus) -> None:
        self._publish_status(status, status.stamp)

    def _on_ee_pose(self, msg: PoseStamped) -> None:
        self._ee_rate.tick()
        try:
            self._ee.set(checked_pose(msg, 'world', 'ee_pose'), now_s(self), stamp_s(msg))
        except ValueError as err:
            self._drop('ee_pose', err)

    def _follow_object(self, plan: PhysicalInteractionTask) -> None:
        """Subscribe to the believed pose of `plan`'s object (`objects/<name>/pose`),
        instead of the last plan's."""
        if self._object_sub is not None:
            self.destroy_subscription(self._object_sub)
        self._object = Latest()
        self._object_sub = self.create_subscription(
            PoseStamped, topic(f'objects/{plan.object}/pose'), self._on_object_pose, QOS_STATE)

    def _on_object_pose(self, msg: PoseStamped) -> None:
        what = f'objects/{self._plan.object}/pose'
        try:
            self._object.set(checked_pose(msg, 'world', what), now_s(self), stamp_s(msg))
        except ValueError as err:
            self._drop(what, err)

    def _drop(self, what: str, err: Exception) -> None:
        """Log a malformed or rejected message (throttled) and count it for diagnostics."""
        log_drop(self, self._drops, what, err)

    def _decode(self, cls, msg: String, what: str):
        """The record, or None when malformed (logged and counted as dropped)."""
        try:
            return record_from_msg(cls, msg)
        except RecordError as err:
            self._drop(what, ValueError(f'malformed record: {err}'))
            return None

    def _status_of_plan(self, msg: String, what: str) -> TaskStatus | None:
        """The other controller's TaskStatus when it is about the current plan."""
        status = self._decode(TaskStatus, msg, what)
        if status is not None and self._plan is not None and \
                status.request_id == self._plan.request_id:
            return status
        return None

    # --- the control step --------------------------------------------------------------------
    def _on_timer(self) -> None:
        if self._p['control_trigger'] == 'wrench' and \
                now_s(self) - self._last_step_t < 1.5 / self._p['rate_hz']:
            return              # the wrench callbacks step (module docstring)
        self._control_step()

    def _wrench_arrived(self) -> None:
        """A wrench sample was kept: with `control_trigger: wrench`, step on it now."""
        if self._p['control_trigger'] == 'wrench':
            self._control_step()

    def _control_step(self) -> None:
        if self._plan is None:
            return
        self._steps.tick()
        t = now_s(self)
        self._last_step_t = t
        if self._held is not None:
            self._hold_still(t)
            self._held_step(t)
            self._held.stamp = t
            self._publish_status(self._held, t)
            return
        self._step(t)
        if self._finished_id != self._plan.request_id and \
                self._phase()[0] in ('done', 'failed'):
            self._finished_id = self._plan.request_id
            self._requests.finish(self._plan.request_id)

    def _held_step(self, t: float) -> None:
        """What the node keeps sending while held, besides the zero twist and the status."""

    # --- diagnostics -------------------------------------------------------------------------
    def _phase(self) -> tuple[str, str]:
        """The node's phase and its reason ('idle', '' without a plan)."""
        raise NotImplementedError

    def _node_diagnostics(self, t: float) -> list[diag.Status]:
        """The statuses the node adds to the common ones."""
        return []

    def diagnostics(self, t: float) -> list[diag.Status]:
        """The node's statuses now (node time `t`, s); rates since the previous call."""
        name = self.get_name()
        phase, reason = (self._held.phase, self._held.reason) if self._held is not None \
            else self._phase()
        running = self._plan is not None and phase not in ('idle', 'done', 'failed')
        p = self._p
        phase_status = diag.phase_status(f'{name}: phase', phase, reason,
                                         self._plan.request_id if self._plan is not None
                                         else '')
        phase_status.values.update(diag.values(
            current_request=self._requests.current or '', plans_adopted=self._adopted,
            ignored=self._ignored))
        statuses = [
            diag.rate_status(f'{name}: control', 'control rate', self._steps.rate(t),
                             p['rate_hz'], active=self._plan is not None,
                             ee_pose_hz=self._ee_rate.rate(t),
                             wrench_hz=self._wrench_rate.rate(t)),
            diag.inputs_status(f'{name}: inputs',
                               {'ee_pose': t - self._ee.received,
                                'wrench': t - self._wrench.received},
                               {'ee_pose': p['pose_timeout_s'],
                                'wrench': p['wrench_timeout_s']}, active=running),
            diag.drops_status(f'{name}: dropped messages', self._drops),
            phase_status,
        ]
        return statuses + self._node_diagnostics(t)

    def _publish_diagnostics(self) -> None:
        self._diagnostics_pub.publish(diagnostic_array_msg(
            self.diagnostics(now_s(self)), self.get_clock().now().to_msg()))

    def _step(self, t: float) -> None:
        """One control step at node time `t` (a plan is latched)."""
        raise NotImplementedError

    def _input_lost(self, t: float, stale) -> str | None:
        """The failure reason when one of the `stale` streams (names) has been stale for
        `input_loss_timeout_s`, else None (the streams' timeouts decide `stale`)."""
        if self._loss_plan is not self._plan:       # a new plan starts with fresh counts
            self._loss.reset()
            self._loss_plan = self._plan
        lost = self._loss.update(t, stale)
        if lost is None or lost[1] < self._p['input_loss_timeout_s']:
            return None
        name, age = lost
        return (f'input lost: {name} stale for {age:.2f} s (> input_loss_timeout_s '
                f'{self._p["input_loss_timeout_s"]:g} s)')

    def _hold_still(self, t: float) -> None:
        """A zero twist (a stale input the core cannot run without)."""
        self._twist_pub.publish(twist_stamped_msg(ZERO6, 'ee', t))

    def _publish_motion(self, out, wrench, t: float) -> None:
        """The core output's twist, stamped with the wrench sample the step used (`t` when
        the wrench was stale, i.e. `wrench` is None), and its posture reference if any."""
        stamp = self._wrench.stamp if wrench is not None else t
        self._twist_pub.publish(twist_stamped_msg(out.twist_ee, 'ee', stamp))
        if out.posture is not None:     # the approved configuration (null space only)
            self._posture_pub.publish(posture_msg(out.posture, t))

    def _publish_status(self, status: TaskStatus, t: float) -> None:
        """A new phase at once, the same phase (new reasons) at `status_rate_hz`."""
        if self._status_rate.due(status.phase, t, self._p['status_rate_hz']):
            self._status_pub.publish(string_msg(status))
            self._status_rate.sent(status.phase, t)
