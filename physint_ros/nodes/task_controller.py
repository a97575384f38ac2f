"""task_controller: compliant task execution (001 eq. 5-7; 000 §V-B, §VI).

Steps the core TaskController by a timer at `rate_hz` once a plan is latched on
`physint/plan`. Inputs: `ft/wrench_compensated` (from the grasp controller),
`grasp_link/estimate` (GraspLinkEstimate JSON), `grasp/status` (the grasp controller's
phase, TaskStatus JSON) and `ee_pose`. Outputs: `physint/task/twist` (TwistStamped, frame
`ee`) and `physint/task/status` (TaskStatus JSON: phase, reason, travel; phase changes at
once, otherwise at `status_rate_hz`).

A pick_place plan (one with a `joint_path`) is executed by the core TransportController
instead (path following, lower, release, retreat; its default parameters, the arm base
from `robot_base`); while it releases and after, its finger targets go out on
`physint/task/hand_targets` (JointState), which the grasp controller then sends to the
hand instead of its own.

A stale ee pose or grasp status gives a zero twist without stepping the core; a stale
wrench or grasp link reaches the core as None (it holds still, and its own timeouts
decide a failure). The twist's header stamp is the stamp of the wrench sample the step
used (`now` when stale), for latency measurement.
"""
from __future__ import annotations

from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from physint_msgs_py.convert import se3_from_pose_msg, twist_stamped_msg, wrench_from_msg
from physint_msgs_py.records import GraspLinkEstimate, PhysicalInteractionTask, TaskStatus
from physint_ros.core.control.task_controller import TaskController, TaskInputs
from physint_ros.core.control.transport import TransportController
from physint_ros.core.estimation.grasp_link import GraspLinkState
from physint_ros.core import pipeline
from physint_ros.core.hands import load_hand
from physint_ros.nodes.common import (check_startup_parameters, declare, declare_core_params,
                                      decode_or_log, joint_state_msg, Latest, now_s, positive,
                                      posture_msg, QOS_COMMAND, QOS_LATCHED, QOS_SENSOR,
                                      QOS_STATUS, robot_base_se3, robot_pose, run_node, stamp_s,
                                      string_msg, topic, validate_parameters)

NODE_NAME = 'task_controller'
ZERO6 = np.zeros(6)


def grasp_link_state(record: GraspLinkEstimate) -> GraspLinkState:
    """The core's GraspLinkState from its published record (engaged: the estimate is only
    used while the grasp controller is interacting, i.e. after the grasp is locked)."""
    return GraspLinkState(hMg=record.HMG.to_se3(), quality=record.quality,
                          sources=list(record.sources), contact=record.contact, engaged=True)


class TaskControllerNode(Node):

    def __init__(self):
        super().__init__(NODE_NAME)
        declare(self, 'rate_hz', 500.0, 'control rate (Hz)', minimum=1.0, maximum=5000.0)
        declare(self, 'wrench_timeout_s', 0.05, 'a wrench older than this is stale (s)',
                minimum=0.0)
        declare(self, 'pose_timeout_s', 0.05, 'an ee pose older than this is stale (s)',
                minimum=0.0)
        declare(self, 'grasp_link_timeout_s', 0.1, 'a grasp-link estimate older than this is '
                'stale (s)', minimum=0.0)
        declare(self, 'grasp_status_timeout_s', 1.0, 'a grasp/status older than this is '
                'stale: hold still (s)', minimum=0.0)
        declare(self, 'status_rate_hz', 10.0, 'task/status republish rate (Hz); phase '
                'changes are sent at once', minimum=0.1)
        declare(self, 'hand', 'barrett', 'hand config (config/hands) giving the F/T sensor '
                'pose when the plan does not name a hand', read_only=True)
        declare(self, 'hands_dir', '', 'folder of hand configs (empty: config/hands); the '
                'same as the planner\'s', read_only=True)
        declare(self, 'robot_base', [0.0, 0.0, 0.5, 0.0, 0.0, 0.0],
                'world pose of the arm base for pick_place (the transport follows the '
                'plan\'s joint path from it): x y z roll pitch yaw (m, rad)')
        self._task_params = declare_core_params(self, 'task', TaskController.DEFAULTS)
        self._transport_params = declare_core_params(self, 'transport',
                                                     TransportController.DEFAULTS)
        self._rules = {name: positive for name in ('rate_hz', 'wrench_timeout_s',
                                                   'pose_timeout_s', 'grasp_link_timeout_s',
                                                   'grasp_status_timeout_s', 'status_rate_hz')}
        self._rules['robot_base'] = robot_pose
        check_startup_parameters(self, self._rules)
        self.add_on_set_parameters_callback(
            lambda params: validate_parameters(self._rules, params))
        self.add_post_set_parameters_callback(self._after_set)
        self._p = {name: self.get_parameter(name).value for name in self._rules}
        self._last_fingers: dict[str, float] | None = None
        self._last_fingers_t = -1e9

        self._ee = Latest()
        self._wrench = Latest()
        self._link = Latest()
        self._grasp_status = Latest()
        self._plan: PhysicalInteractionTask | None = None
        self._task: TaskController | None = None
        self._last_phase = ''
        self._last_status_t = -1e9

        self._twist_pub = self.create_publisher(TwistStamped, topic('task/twist'), QOS_COMMAND)
        self._posture_pub = self.create_publisher(JointState, topic('arm/posture_reference'),
                                                  QOS_COMMAND)
        self._status_pub = self.create_publisher(String, topic('task/status'), QOS_STATUS)
        self._fingers_pub = self.create_publisher(JointState, topic('task/hand_targets'),
                                                  QOS_COMMAND)
        self.create_subscription(String, topic('plan'), self._on_plan, QOS_LATCHED)
        self.create_subscription(WrenchStamped, topic('ft/wrench_compensated'),
                                 self._on_wrench, QOS_SENSOR)
        self.create_subscription(String, topic('grasp_link/estimate'), self._on_estimate,
                                 QOS_COMMAND)
        self.create_subscription(String, topic('grasp/status'), self._on_grasp_status,
                                 QOS_STATUS)
        self.create_subscription(PoseStamped, topic('ee_pose'), self._on_ee_pose, QOS_SENSOR)
        self._timer = self.create_timer(1.0 / self._p['rate_hz'], self._on_timer)
        self.get_logger().info(f'waiting for a plan (rate {self._p["rate_hz"]:g} Hz)')

    def pipeline_params(self) -> pipeline.PipelineParams:
        """The task-phase parameters as this node runs them (core.pipeline: the lockstep
        loop builds the same controllers from the same file)."""
        return pipeline.PipelineParams(
            task={k: self.get_parameter(f'task.{k}').value for k in self._task_params},
            transport={k: self.get_parameter(f'transport.{k}').value
                       for k in self._transport_params})

    def _after_set(self, params) -> None:
        for param in params:
            if param.name in self._p:
                self._p[param.name] = param.value
            if param.name == 'rate_hz':
                self._timer.timer_period_ns = int(1e9 / param.value)
                self._timer.reset()

    # --- subscriptions -----------------------------------------------------------------------
    def _on_plan(self, msg: String) -> None:
        plan = decode_or_log(self, PhysicalInteractionTask, msg, 'plan')
        if plan is None or (self._plan is not None and plan.to_json() == self._plan.to_json()):
            return
        try:
            hand_name = plan.hand if plan.hand != 'ideal' else self.get_parameter('hand').value
            hand = load_hand(hand_name, self.get_parameter('hands_dir').value or None)
            task = pipeline.task_controller(plan, hand, self.pipeline_params(),
                                            robot_base_se3(self))
        except (ValueError, FileNotFoundError) as err:
            self.get_logger().error(f'cannot execute plan {plan.request_id!r}: {err}')
            self._status_pub.publish(string_msg(TaskStatus(
                phase='failed', reason=f'bad plan: {err}', request_id=plan.request_id,
                stamp=now_s(self))))
            return
        self._plan, self._task = plan, task
        self._grasp_status = Latest()
        self._link = Latest()
        self._last_phase = ''
        self._last_fingers, self._last_fingers_t = None, -1e9
        what = f'transport along {len(task.waypoints)} waypoints' \
            if isinstance(task, TransportController) else f'travel {task.travel_goal}'
        self.get_logger().info(f'plan {plan.request_id!r}: {plan.object}/{plan.part} '
                               f'{plan.action}, force cap {task.force_cap} N, {what}')

    def _on_wrench(self, msg: WrenchStamped) -> None:
        try:
            self._wrench.set(wrench_from_msg(msg.wrench), now_s(self), stamp_s(msg))
        except ValueError as err:
            self.get_logger().error(f'ignoring ft/wrench_compensated: {err}',
                                    throttle_duration_sec=1.0)

    def _on_estimate(self, msg: String) -> None:
        record = decode_or_log(self, GraspLinkEstimate, msg, 'grasp_link/estimate')
        if record is not None:
            self._link.set(grasp_link_state(record), now_s(self), record.stamp)

    def _on_grasp_status(self, msg: String) -> None:
        status = decode_or_log(self, TaskStatus, msg, 'grasp/status')
        if status is not None and self._plan is not None and \
                status.request_id == self._plan.request_id:
            self._grasp_status.set(status, now_s(self), status.stamp)

    def _on_ee_pose(self, msg: PoseStamped) -> None:
        try:
            self._ee.set(se3_from_pose_msg(msg.pose), now_s(self), stamp_s(msg))
        except ValueError as err:
            self.get_logger().error(f'ignoring ee_pose: {err}', throttle_duration_sec=1.0)

    # --- the control step --------------------------------------------------------------------
    def _on_timer(self) -> None:
        if self._plan is None:
            return
        t = now_s(self)
        p = self._p
        world_M_ee = self._ee.fresh(t, p['pose_timeout_s'])
        grasp_status = self._grasp_status.fresh(t, p['grasp_status_timeout_s'])
        if world_M_ee is None or grasp_status is None:
            self._twist_pub.publish(twist_stamped_msg(ZERO6, 'ee', t))
            if self._task.phase not in ('done', 'failed'):
                what = 'ee_pose' if world_M_ee is None else 'grasp/status'
                self._publish_status(TaskStatus(
                    phase=self._task.phase, reason=f'{what} stale: holding still',
                    request_id=self._plan.request_id, stamp=t, travel=self._task.travel), t)
            else:
                self._publish_status(self._final_status(t), t)
            return
        wrench = self._wrench.fresh(t, p['wrench_timeout_s'])
        link = self._link.fresh(t, p['grasp_link_timeout_s']) \
            if grasp_status.phase == 'interacting' else None
        out = self._task.step(TaskInputs(wrench, link, grasp_status.phase, world_M_ee), t)
        stamp = self._wrench.stamp if wrench is not None else t
        self._twist_pub.publish(twist_stamped_msg(out.twist_ee, 'ee', stamp))
        if out.posture is not None:     # the approved configuration (null space only)
            self._posture_pub.publish(posture_msg(out.posture, t))
        self._publish_fingers(getattr(out, 'finger_targets', None), t)
        status = out.status
        status.request_id = self._plan.request_id
        status.stamp = t
        status.travel = float(out.travel)
        self._publish_status(status, t)

    def _publish_fingers(self, targets: dict[str, float] | None, t: float) -> None:
        """The transport's release targets: at once when they change, else at the status
        rate (the grasp controller keeps the last ones it got for the plan)."""
        if not targets:
            return
        if targets != self._last_fingers or \
                t - self._last_fingers_t >= 1.0 / self._p['status_rate_hz']:
            self._fingers_pub.publish(joint_state_msg(targets, t))
            self._last_fingers, self._last_fingers_t = dict(targets), t

    def _final_status(self, t: float) -> TaskStatus:
        return TaskStatus(phase=self._task.phase, reason=self._task.reason,
                          request_id=self._plan.request_id, stamp=t,
                          travel=float(self._task.travel))

    def _publish_status(self, status: TaskStatus, t: float) -> None:
        if status.phase != self._last_phase or \
                t - self._last_status_t >= 1.0 / self._p['status_rate_hz']:
            self._status_pub.publish(string_msg(status))
            self._last_phase, self._last_status_t = status.phase, t



def main(args=None):
    return run_node(TaskControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
