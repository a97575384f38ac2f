"""interaction_planner: object action -> PhysicalInteractionTask (DESIGN.md, Planner
contract; 001 §5.4).

Subscribes `physint/objects/models` (ObjectModels JSON, latched) and
`physint/task_request` (TaskRequest JSON); publishes `physint/plan`
(PhysicalInteractionTask JSON, latched) and `physint/planner/status` (TaskStatus JSON:
`done` with the planning time, or `failed` with the reason). A malformed or impossible
request is logged and answered with a failed status; the node stays up. A request that
arrives before the models is kept and planned when they come (only the newest: a newer
request supersedes it).

Requests are idempotent (core/requests.py; `task_request`, `task_spec` and `task_cancel`
are reliable and transient-local, QOS_REQUEST_QUEUE, so a request sent before this node
matched is delivered when it starts): a request id is planned once. The same id again
publishes nothing (the latched plan stands; a request that failed gets its failed status
again); an id heard before that is no longer current is stale: ignored, answered with
`failed` "stale request ..." under that id; a new id preempts (it is planned from where
the arm is: `arm/joint_states`, see `_q_start`). `task_cancel` (TaskCancel JSON) of the
current id drops it if it still waits for the models and is answered `failed` "cancelled";
the controllers stop the task themselves.

Pick and place (action `pick_place`, or `lift` with a `goal`): the task-oriented grasp
selection of 004 (core.pick_place) with the other object models as obstacles and the
believed pose of the object from `physint/objects/<name>/pose` (the model's pose until
one arrives); the plan carries the chosen grasp, the arm joint path, the goal and the
per-candidate breakdown. No feasible candidate: a failed status with the breakdown. The
whole-task check then plans only the reach onto the path's IK branch (core.feasibility,
step 7), as the lockstep loop does.

A hand-written task (`physint/task_spec`, a PhysicalInteractionTask JSON: the book grasp)
is not planned but goes through the same check before it is published as the plan.

Every other plan passes the full whole-task check (core.feasibility) on the believed pose
for the arm at `robot_base` starting from `robot_joints`: the plan that goes out carries
the approved reach path; an infeasible one is a failed status whose reason names what is out
of reach (parameter `check_feasibility` false skips the check).

Markers (physint_ros.viz.markers) on `physint/markers` (visualization_msgs/MarkerArray,
latched, frame `world`): the part boxes of every model at its believed pose (the models
of `objects/models` are placed there; the plan's part in orange) and the triads of the
last plan's grasp, task, hand and pre-grasp frames with its task direction; sent when the
models or the plan change and again at `markers_rate_hz` (0: only on change).

Bad input on every topic (malformed JSON or a wrong schema version on the request topics
and `objects/models`, NaN or mismatched arrays on `arm/joint_states`, a NaN, non-unit or
wrong-frame `objects/<name>/pose`) is dropped, logged once a second per topic and counted
on /diagnostics at `diagnostics_rate_hz`: `interaction_planner: dropped messages`.
"""
from __future__ import annotations

import math
import time

from geometry_msgs.msg import PoseStamped
import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from physint_msgs_py.records import (ObjectModels, PhysicalInteractionTask, TaskCancel,
                                     TaskRequest, TaskStatus)
from physint_msgs_py.strict import RecordError
from physint_ros.core.object_model import object_model_from_dict, ObjectModelError
from physint_ros.core.feasibility import FeasibilityChecker
from physint_ros.core.grasp_selection import GraspSelector
from physint_ros.core.kinematics import ARM_JOINTS, PANDA_READY
from physint_ros.core.pick_place import is_pick_place, plan_pick_place, PickPlaceParams
from physint_ros.core.planner import PLANNERS, plan_alternatives, PlannerParams, PlanningError
from physint_ros.core import requests
from physint_ros.nodes.common import (arm_joints, check_startup_parameters, checked_pose,
                                      declare, log_drop, non_negative, now_s, one_of,
                                      positive, QOS_LATCHED, joint_positions, QOS_SENSOR,
                                      QOS_STATE, QOS_STATUS, robot_base_se3, robot_pose,
                                      run_node, string_msg, subscribe_requests, topic,
                                      validate_parameters)
from physint_ros.nodes.viz import (diagnostic_array_msg, diagnostics_publisher,
                                   marker_array_msg, marker_publisher)
from physint_ros.viz import diagnostics as diag
from physint_ros.viz import markers

NODE_NAME = 'interaction_planner'
MAX_ANSWERS = 100         # failed answers kept for duplicate requests
ARM_FRESH_S = 0.5          # arm/joint_states younger than this is where the arm is


class InteractionPlanner(Node):

    def __init__(self):
        super().__init__(NODE_NAME)
        defaults = PlannerParams()
        declare(self, 'planner', 'full', 'full (001 §5.4) or barrett4 (000 §IV-B)',
                choices=PLANNERS)
        declare(self, 'hands_dir', '', 'folder of hand configs (empty: config/hands)')
        declare(self, 'force_cap_N', defaults.force_cap_N,
                'force cap along the task direction (N)', minimum=0.0)
        declare(self, 'linear_speed', defaults.linear_speed,
                'v* along a translational task DOF (m/s)', minimum=0.0)
        declare(self, 'angular_speed', defaults.angular_speed,
                'v* about a rotational task DOF (rad/s)', minimum=0.0)
        declare(self, 'pregrasp_offset_m', defaults.pregrasp_offset_m,
                'pre-grasp distance back along the approach (m)', minimum=0.0)
        declare(self, 'robot_base', [0.0, 0.0, 0.5, 0.0, 0.0, 0.0],
                'world pose of the arm base for pick_place: x y z roll pitch yaw (m, rad)')
        declare(self, 'robot_joints', [float(v) for v in PANDA_READY],
                'arm joints (rad) where the reach starts when arm/joint_states is silent: '
                'the whole-task check plans the reach path from where the arm is')
        declare(self, 'check_feasibility', True,
                'check IK, joint margins and arm clearance over the whole task before a '
                'plan goes out')
        declare(self, 'selection_seed', 0, 'seed of the grasp selection (IK seeds, RRT)')
        declare(self, 'markers_rate_hz', 1.0, 'republish rate of physint/markers (Hz); 0: '
                'only when the models or the plan change', minimum=0.0, read_only=True)
        declare(self, 'diagnostics_rate_hz', 1.0, '/diagnostics publish rate (Hz)',
                minimum=0.01, maximum=100.0, read_only=True)
        self._rules = {'planner': one_of(*PLANNERS), 'force_cap_N': positive,
                       'markers_rate_hz': non_negative, 'diagnostics_rate_hz': positive,
                       'linear_speed': positive, 'angular_speed': positive,
                       'pregrasp_offset_m': non_negative, 'robot_base': robot_pose,
                       'robot_joints': arm_joints}
        check_startup_parameters(self, self._rules)
        self.add_on_set_parameters_callback(
            lambda params: validate_parameters(self._rules, params))

        self._models: dict = {}
        self._poses: dict = {}            # believed world_M_object from objects/<name>/pose
        self._pose_subs: dict = {}
        self._selector = None             # GraspSelector, built on the first pick_place
        self._checker = None              # FeasibilityChecker, built on the first plan
        self._pending: TaskRequest | None = None   # the current request, before the models
        self._requests = requests.RequestTracker()
        self._failed: dict[str, TaskStatus] = {}   # request id -> its failed answer
        self._plan: PhysicalInteractionTask | None = None     # the last published plan
        self._plan_pub = self.create_publisher(String, topic('plan'), QOS_LATCHED)
        self._markers_pub = marker_publisher(self)
        rate = self.get_parameter('markers_rate_hz').value
        if rate > 0:
            self.create_timer(1.0 / rate, self._publish_markers)
        self._status_pub = self.create_publisher(String, topic('planner/status'), QOS_STATUS)
        self.create_subscription(String, topic('objects/models'), self._on_models,
                                 QOS_LATCHED)
        subscribe_requests(self, self._on_request, self._on_task_spec, self._on_cancel)
        self._arm_q: list[float] | None = None     # last arm/joint_states, and when
        self._arm_t = -math.inf
        self.create_subscription(JointState, topic('arm/joint_states'), self._on_arm,
                                 QOS_SENSOR)
        self._drops = diag.DropCounter()
        self._diagnostics_pub = diagnostics_publisher(self)
        self.create_timer(1.0 / self.get_parameter('diagnostics_rate_hz').value,
                          self._publish_diagnostics)
        self.get_logger().info('waiting for object models and task requests')

    def _params(self) -> PlannerParams:
        return PlannerParams(
            linear_speed=self.get_parameter('linear_speed').value,
            angular_speed=self.get_parameter('angular_speed').value,
            force_cap_N=self.get_parameter('force_cap_N').value,
            pregrasp_offset_m=self.get_parameter('pregrasp_offset_m').value)

    # --- bad input and /diagnostics ---------------------------------------------------------
    def _drop(self, what: str, err: Exception) -> None:
        log_drop(self, self._drops, what, err)

    def _publish_diagnostics(self) -> None:
        requests_status = diag.Status(f'{NODE_NAME}: requests', diag.OK, 'serving',
                                      values=diag.values(
                                          current_request=self._requests.current or '',
                                          last_plan=self._plan.request_id if self._plan
                                          else '', models=len(self._models)))
        self._diagnostics_pub.publish(diagnostic_array_msg(
            [diag.drops_status(f'{NODE_NAME}: dropped messages', self._drops),
             requests_status], self.get_clock().now().to_msg()))

    # --- callbacks ---------------------------------------------------------------------------
    def _on_arm(self, msg: JointState) -> None:
        try:
            q = joint_positions(msg)
        except ValueError as err:
            self._drop('arm/joint_states', err)
            return
        if set(ARM_JOINTS) <= set(q):
            self._arm_q = [q[n] for n in ARM_JOINTS]
            self._arm_t = time.monotonic()

    def _q_start(self) -> list[float]:
        """Where the reach starts: the arm as arm/joint_states last gave it (the next step
        of an object task starts where the last one ended), else `robot_joints`."""
        if self._arm_q is not None and time.monotonic() - self._arm_t <= ARM_FRESH_S:
            return list(self._arm_q)
        return list(self.get_parameter('robot_joints').value)

    def _on_models(self, msg: String) -> None:
        try:
            record = ObjectModels.from_json(msg.data)
            sources = record.source_files + [''] * len(record.models)
            models = {}
            for data, source in zip(record.models, sources):
                model = object_model_from_dict(data, source or 'objects/models')
                models[model.name] = model
        except (RecordError, ObjectModelError) as err:
            self._drop('objects/models', err)
            return
        self._models = models
        for name in models:
            if name not in self._pose_subs:
                self._pose_subs[name] = self.create_subscription(
                    PoseStamped, topic(f'objects/{name}/pose'),
                    lambda msg, name=name: self._on_pose(name, msg), QOS_STATE)
        self.get_logger().info(f'object models: {", ".join(models)}')
        self._publish_markers()
        pending, self._pending = self._pending, None
        if isinstance(pending, PhysicalInteractionTask):
            self._serve_task_spec(pending)
        elif pending is not None:
            self._serve(pending)

    def _on_pose(self, name: str, msg: PoseStamped) -> None:
        what = f'objects/{name}/pose'
        try:
            self._poses[name] = checked_pose(msg, 'world', what)
        except ValueError as err:
            self._drop(what, err)

    def _on_request(self, msg: String) -> None:
        try:
            request = TaskRequest.from_json(msg.data)
        except RecordError as err:
            self._drops.drop('task_request')
            self._fail('', f'malformed task_request: {err}')
            return
        if not self._accept(request.request_id):
            return
        if not self._models:
            self._wait_for_models(request)
            return
        self._serve(request)

    def _wait_for_models(self, request: TaskRequest | PhysicalInteractionTask) -> None:
        """A request or a hand-written task_spec that came before the object models (the
        server's latched models are on their way): served when they come; a later one
        supersedes it."""
        if self._pending is not None:
            self.get_logger().info(f'request {self._pending.request_id!r} superseded '
                                   f'before the models came')
        self._pending = request
        self.get_logger().warn(f'request {request.request_id!r} waits for the object models')

    def _accept(self, request_id: str) -> bool:
        """The tracker's decision on a request: True to plan it; otherwise it is logged and,
        when stale or cancelled, answered (a duplicate of a failed request gets its failed
        answer again; a duplicate of a planned one nothing: the latched plan stands)."""
        decision = self._requests.on_request(request_id)
        if decision.acts:
            if decision.verdict == requests.PREEMPT:
                self.get_logger().info(decision.reason)
            return True
        if decision.verdict == requests.DUPLICATE:
            answer = self._failed.get(request_id)
            if answer is not None:
                self._status_pub.publish(string_msg(answer))
            self.get_logger().info(decision.reason + (': failed again' if answer else
                                                      ': the latched plan stands'))
            return False
        # stale or cancelled: answered `failed` under its id (the sender hears it is ignored)
        reason = decision.reason if decision.verdict != requests.CANCELLED else 'cancelled'
        self.get_logger().warning(f'{request_id}: {reason}')
        self._status_pub.publish(string_msg(TaskStatus(
            phase='failed', reason=reason, request_id=request_id, stamp=now_s(self))))
        return False

    def _on_cancel(self, msg: String) -> None:
        try:
            cancel = TaskCancel.from_json(msg.data)
        except RecordError as err:
            self._drop('task_cancel', ValueError(f'malformed record: {err}'))
            return
        decision = self._requests.on_cancel(cancel.request_id)
        if decision.verdict != requests.CANCEL:
            self.get_logger().info(decision.reason)
            return
        if self._pending is not None and self._pending.request_id == cancel.request_id:
            self._pending = None
        self._fail(cancel.request_id, 'cancelled' + (f': {cancel.reason}' if cancel.reason
                                                     else ''))

    def _on_task_spec(self, msg: String) -> None:
        try:
            task = PhysicalInteractionTask.from_json(msg.data)
        except RecordError as err:
            self._drops.drop('task_spec')
            self._fail('', f'malformed task_spec: {err}')
            return
        if not self._accept(task.request_id):
            return
        if not self._models:
            self._wait_for_models(task)
            return
        self._serve_task_spec(task)

    def _serve_task_spec(self, task: PhysicalInteractionTask) -> None:
        model = self._models.get(task.object)
        if model is None:
            self._fail(task.request_id, f'task_spec for unknown object {task.object!r} '
                                        f'(known: {", ".join(self._models) or "none yet"})')
            return
        start = time.perf_counter()
        try:
            if self.get_parameter('check_feasibility').value:
                task = self._check([task], model)
        except ValueError as err:
            self._fail(task.request_id, str(err))
            return
        self._publish(task, f'hand-written {task.object}/{task.part} {task.action}: '
                            f'{task.preshape} ({task.hand_posture})', start)

    def _publish(self, task: PhysicalInteractionTask, what: str, start: float) -> None:
        elapsed_ms = (time.perf_counter() - start) * 1e3
        self._plan_pub.publish(string_msg(task))
        self._plan = task
        self._publish_markers()
        reason = f'{what} in {elapsed_ms:.2f} ms'
        self._status_pub.publish(string_msg(TaskStatus(
            phase='done', reason=reason, request_id=task.request_id, stamp=now_s(self))))
        self.get_logger().info(f'{task.request_id or "request"}: {reason}')

    def _serve(self, request: TaskRequest) -> None:
        model = self._models.get(request.object)
        if model is None:
            self._fail(request.request_id, f'unknown object {request.object!r} (known: '
                                           f'{", ".join(self._models)})')
            return
        hands_dir = self.get_parameter('hands_dir').value or None
        start = time.perf_counter()
        if is_pick_place(request):
            self._serve_pick_place(request, start)
            return
        try:
            plans = plan_alternatives(model, request, hands_dir,
                                      planner=self.get_parameter('planner').value,
                                      params=self._params())
            task = self._check(plans, model) if self.get_parameter('check_feasibility').value \
                else plans[0]
        except ValueError as err:   # PlanningError, HandConfigError, RecordError
            self._fail(request.request_id, str(err))
            return
        self._publish(task, f'planned {task.object}/{task.part} {task.action}: '
                            f'{task.preshape} ({task.hand_posture})', start)

    def _check(self, plans, model):
        """The whole-task check on the believed pose: the first of the posture
        alternatives `plans` the arm can carry out; PlanningError when none can."""
        if self._checker is None:
            self._checker = FeasibilityChecker()
        result = self._checker.choose(
            plans, model, self._poses.get(model.name, model.world_M_object()),
            robot_base_se3(self), self._q_start(),
            others=[m for m in self._models.values() if m.name != model.name])
        if not result.feasible:
            raise PlanningError(result.reason)
        return result.plan

    def _serve_pick_place(self, request: TaskRequest, start: float) -> None:
        try:
            if self._selector is None:
                self._selector = GraspSelector()
            task, result = plan_pick_place(
                self._models, request, self._selector,
                rng=np.random.default_rng(self.get_parameter('selection_seed').value),
                world_M_object=self._poses.get(request.object),
                world_M_base=robot_base_se3(self),
                params=PickPlaceParams(contact_force_N=self.get_parameter('force_cap_N').value))
            if self.get_parameter('check_feasibility').value:     # the reach onto the path
                task = self._check([task], self._models[request.object])
        except ValueError as err:   # PickPlaceError (with the breakdown), RecordError
            self._fail(request.request_id, str(err))
            return
        elapsed_ms = (time.perf_counter() - start) * 1e3
        self._plan_pub.publish(string_msg(task))
        self._plan = task
        self._publish_markers()
        counts = ', '.join(f'{k} {v}' for k, v in result.breakdown().items() if v)
        reason = (f'planned {task.object} pick_place: grasp {result.grasp.label} '
                  f'({task.hand_posture}), {len(task.joint_path)} waypoints, candidates '
                  f'{counts}, in {elapsed_ms:.0f} ms')
        self._status_pub.publish(string_msg(TaskStatus(
            phase='done', reason=reason, request_id=request.request_id, stamp=now_s(self))))
        self.get_logger().info(f'{request.request_id or "request"}: {reason}')

    def _publish_markers(self) -> None:
        """The boxes of every model and the last plan's frames (module docstring)."""
        if not self._models:
            return
        plan = self._plan
        specs = markers.box_markers(self._models.values(),
                                    (plan.object, plan.part) if plan is not None else None)
        model = self._models.get(plan.object) if plan is not None else None
        specs += markers.plan_markers(plan, model.world_M_object()) if model is not None \
            else markers.clear_plan_markers()
        self._markers_pub.publish(marker_array_msg(specs, self.get_clock().now().to_msg()))

    def _fail(self, request_id: str, reason: str) -> None:
        self.get_logger().error(f'{request_id or "request"} failed: {reason}')
        status = TaskStatus(phase='failed', reason=reason, request_id=request_id,
                            stamp=now_s(self))
        self._status_pub.publish(string_msg(status))
        if request_id and request_id == self._requests.current:
            self._failed[request_id] = status
            while len(self._failed) > MAX_ANSWERS:
                self._failed.pop(next(iter(self._failed)))


def main(args=None):
    # Latency does not matter here: the standard executor (see object_model_server).
    return run_node(InteractionPlanner, args, executor='single')


if __name__ == '__main__':
    raise SystemExit(main())
