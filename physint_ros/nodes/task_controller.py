"""task_controller: compliant task execution (001 eq. 5-7; 000 §V-B, §VI).

Steps the core TaskController by a timer at `rate_hz` once a plan is latched on
`physint/plan`. Inputs: `ft/wrench_compensated` (from the grasp controller),
`grasp_link` (PoseStamped HMG, frame `hand`: the estimate the task runs on; its quality and
cues stay on the grasp controller's `grasp_link/estimate` record and diagnostics),
`grasp/status` (the grasp controller's phase, TaskStatus JSON) and `ee_pose`. Outputs:
`physint/task/twist` (TwistStamped, frame `ee`) and `physint/task/status` (TaskStatus
JSON: phase, reason, travel; phase changes at once, otherwise at `status_rate_hz`).

A pick_place plan (one with a `joint_path`) is executed by the core TransportController
instead (path following, lower, release, retreat; its default parameters, the arm base
from `robot_base`); while it releases and after, its finger targets go out on
`physint/task/hand_targets` (JointState), which the grasp controller then sends to the
hand instead of its own.

Markers on `physint/markers` (visualization_msgs/MarkerArray, frame `world`, at
`markers_rate_hz` while a plan is latched): the hand frame now (`live/hand`: world_M_ee ·
EMH) and, for a plan with a translational task direction, the force the hand exerts along
it at the task frame's origin (`live/force` 0: length force · `force_marker_scale`,
coloured against the cap; 1: the force cap on the same scale). The task frame is the live
world_M_ee · EMH · HMG · GMT, through the grasp-link estimate while the grasp controller
is interacting (HMG* otherwise), as the control step uses it. Diagnostics:
controller_base, plus the grasp link the task runs on.

Resume: a task controller (re)started while the grasp controller interacts (it holds the
part while task/status is gone) subscribes to the plan's believed `objects/<name>/pose`,
waits for it, and the core counts the travel already done from O·OMT.

Requests (controller_base, core/requests.py): only a plan that answers the current request
is executed; a preempt or a cancel holds the node (zero twist, no finger targets of its
own) with the stopped plan's status `failed` "preempted by <id>" or "cancelled".

A stale ee pose or grasp status gives a zero twist without stepping the core; a stale
wrench or grasp link reaches the core as None (it holds still). A required input stale for
`input_loss_timeout_s` (ee pose, grasp/status; while interacting the compensated wrench
and the grasp link; among those received for the plan) fails the plan with a
reason naming the stream (`input lost: <stream> stale for ... s`). Malformed messages (NaN,
a wrench beyond the sensor's range, a non-unit quaternion, a wrong frame_id, malformed
JSON) are dropped, logged once a second per topic
and counted on /diagnostics. The twist's header stamp is the stamp of the wrench sample the step
used (`now` when stale), for latency measurement.
"""
from __future__ import annotations

import math

from geometry_msgs.msg import PoseStamped, WrenchStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from physint_msgs_py.records import PhysicalInteractionTask, TaskStatus
from physint_ros.core.control.task_controller import TaskController, TaskInputs
from physint_ros.core.control.transport import TransportController
from physint_ros.core import pipeline
from physint_ros.core.hands import load_hand
from physint_ros.nodes.common import (checked_pose, checked_wrench, joint_state_msg, Latest,
                                      now_s, positive, QOS_COMMAND, QOS_SENSOR, QOS_STATUS,
                                      robot_base_se3, run_node, stamp_s, string_msg, topic)
from physint_ros.nodes.controller_base import ControllerNode, Throttle
from physint_ros.nodes.viz import marker_array_msg, marker_publisher
from physint_ros.viz import diagnostics as diag
from physint_ros.viz import markers

NODE_NAME = 'task_controller'


class TaskControllerNode(ControllerNode):

    def __init__(self):
        super().__init__(
            NODE_NAME, twist_topic='task/twist', status_topic='task/status',
            hand_description='hand config (config/hands) giving the F/T sensor pose when the '
            'plan does not name a hand',
            robot_base_description='world pose of the arm base for pick_place (the '
            'transport follows the plan\'s joint path from it): x y z roll pitch yaw (m, rad)')
        self.declare('grasp_link_timeout_s', 0.1, 'a grasp-link estimate older than this is '
                     'stale (s)', rule=positive, minimum=0.0)
        self.declare('grasp_status_timeout_s', 1.0, 'a grasp/status older than this is '
                     'stale: hold still (s)', rule=positive, minimum=0.0)
        self.declare('markers_rate_hz', 10.0, 'physint/markers rate of the live hand frame '
                     'and force arrows (Hz)', rule=positive, minimum=0.1, maximum=100.0,
                     read_only=True)
        self.declare('force_marker_scale', markers.FORCE_SCALE, 'force arrow length per '
                     'newton (m/N)', rule=positive, minimum=0.0)
        self.declare_core_group('task')
        self.declare_core_group('transport')
        self._check_parameters()

        # state of the node's own streams (the ee pose and wrench are ControllerNode's)
        self._link = Latest()
        self._grasp_status = Latest()
        self._task: TaskController | TransportController | None = None
        self._fingers_rate = Throttle(None)
        self._force_along_task = 0.0       # N, the last step's (markers)

        self._start_control()   # task/twist, arm/posture_reference, task/status, plan,
        #                         ee_pose, the timer
        self._fingers_pub = self.create_publisher(JointState, topic('task/hand_targets'),
                                                  QOS_COMMAND)
        self.create_subscription(WrenchStamped, topic('ft/wrench_compensated'),
                                 self._on_wrench, QOS_SENSOR)
        self.create_subscription(PoseStamped, topic('grasp_link'), self._on_grasp_link,
                                 QOS_COMMAND)
        self.create_subscription(String, topic('grasp/status'), self._on_grasp_status,
                                 QOS_STATUS)
        self._markers_pub = marker_publisher(self)
        self.create_timer(1.0 / self.get_parameter('markers_rate_hz').value,
                          self._publish_markers)
        self.get_logger().info(f'waiting for a plan (rate {self._p["rate_hz"]:g} Hz)')

    # --- plans -------------------------------------------------------------------------------
    def _load_plan(self, plan: PhysicalInteractionTask):
        hand_name = plan.hand if plan.hand != 'ideal' else self.get_parameter('hand').value
        hand = load_hand(hand_name, self._hands_dir)
        return pipeline.task_controller(plan, hand, self.pipeline_params(),
                                        robot_base_se3(self))

    def _adopt_plan(self, plan: PhysicalInteractionTask, task) -> None:
        self._plan, self._task = plan, task
        self._grasp_status = Latest()
        self._link = Latest()
        self._status_rate.key = ''          # the plan's first phase goes out at once
        self._fingers_rate = Throttle(None)
        self._force_along_task = 0.0
        self._follow_object(plan)           # a resume counts the travel done from O·OMT
        what = f'transport along {len(task.waypoints)} waypoints' \
            if isinstance(task, TransportController) else f'travel {task.travel_goal}'
        self.get_logger().info(f'plan {plan.request_id!r}: {plan.object}/{plan.part} '
                               f'{plan.action}, force cap {task.force_cap} N, {what}')

    def _publish_bad_plan(self, status: TaskStatus) -> None:
        self._status_pub.publish(string_msg(status))    # at once, not rate-limited

    # --- subscriptions -----------------------------------------------------------------------
    def _on_wrench(self, msg: WrenchStamped) -> None:
        self._wrench_rate.tick()
        try:
            self._wrench.set(checked_wrench(msg, 'ft_sensor', 'ft/wrench_compensated'),
                             now_s(self), stamp_s(msg))
        except ValueError as err:
            self._drop('ft/wrench_compensated', err)
            return
        self._wrench_arrived()

    def _on_grasp_link(self, msg: PoseStamped) -> None:
        """HMG, used while the grasp controller is interacting (it is locked then)."""
        try:
            self._link.set(checked_pose(msg, 'hand', 'grasp_link'), now_s(self), stamp_s(msg))
        except ValueError as err:
            self._drop('grasp_link', err)

    def _on_grasp_status(self, msg: String) -> None:
        status = self._status_of_plan(msg, 'grasp/status')
        if status is not None:
            self._grasp_status.set(status, now_s(self), status.stamp)

    # --- the control step --------------------------------------------------------------------
    def _step(self, t: float) -> None:
        p = self._p
        world_M_ee = self._ee.fresh(t, p['pose_timeout_s'])
        grasp_status = self._grasp_status.fresh(t, p['grasp_status_timeout_s'])
        wrench = self._wrench.fresh(t, p['wrench_timeout_s'])
        link = self._link.fresh(t, p['grasp_link_timeout_s']) \
            if grasp_status is not None and grasp_status.phase == 'interacting' else None
        if self._task.phase not in ('done', 'failed'):
            lost = self._input_lost(t, self._stale_inputs(world_M_ee, grasp_status, wrench,
                                                          link))
            if lost is not None:
                self._task.abort(lost, t)
                self.get_logger().error(f'plan {self._plan.request_id!r}: {lost}')
                self._hold_still(t)
                self._publish_status(self._final_status(t), t)
                return
        if world_M_ee is None or grasp_status is None:
            self._hold_still(t)
            if self._task.phase not in ('done', 'failed'):
                what = 'ee_pose' if world_M_ee is None else 'grasp/status'
                self._publish_status(TaskStatus(
                    phase=self._task.phase, reason=f'{what} stale: holding still',
                    request_id=self._plan.request_id, stamp=t, travel=self._task.travel), t)
            else:
                self._publish_status(self._final_status(t), t)
            return
        if self._task.phase == 'idle' and grasp_status.phase == 'interacting' and \
                self._object.value is None:          # a resume counts from O·OMT: wait
            self._hold_still(t)
            self._publish_status(TaskStatus(
                phase='idle', reason='resuming: waiting for the believed object pose',
                request_id=self._plan.request_id, stamp=t), t)
            return
        resumed = getattr(self._task, 'resumed_from', None)
        out = self._task.step(TaskInputs(wrench, link, grasp_status.phase, world_M_ee,
                                         self._object.value), t)
        if resumed is None and getattr(self._task, 'resumed_from', None) is not None:
            self.get_logger().info(
                f'plan {self._plan.request_id!r}: resumed mid-task, travel already done '
                f'{self._task.resumed_from:.3f} of {self._task.travel_goal}')
        self._force_along_task = float(out.force_along_task)
        self._publish_motion(out, wrench, t)
        self._publish_fingers(getattr(out, 'finger_targets', None), t)
        status = out.status
        status.request_id = self._plan.request_id
        status.stamp = t
        status.travel = float(out.travel)
        if status.phase == 'failed' and grasp_status.phase == 'failed' and \
                grasp_status.reason and grasp_status.reason not in status.reason:
            status.reason = f'{status.reason}: {grasp_status.reason}'
            self._task.reason = status.reason
        self._publish_status(status, t)

    def _stale_inputs(self, world_M_ee, grasp_status, wrench, link) -> list[str]:
        """The required streams that are stale now, among those received before (a stream
        never received holds the arm but does not fail the plan: its node may still be
        starting): ee_pose and grasp/status always; while the task interacts, the
        compensated wrench and the grasp-link estimate."""
        stale = []
        if world_M_ee is None and self._ee.received > -math.inf:
            stale.append('ee_pose')
        if grasp_status is None and self._grasp_status.received > -math.inf:
            stale.append('grasp/status')
        if self._task.phase == 'interacting':
            if wrench is None and self._wrench.received > -math.inf:
                stale.append('ft/wrench_compensated')
            if link is None and self._link.received > -math.inf and \
                    grasp_status is not None and isinstance(self._task, TaskController):
                stale.append('grasp_link')
        return stale

    def _publish_fingers(self, targets: dict[str, float] | None, t: float) -> None:
        """The transport's release targets: at once when they change, else at the status
        rate (the grasp controller keeps the last ones it got for the plan)."""
        if not targets:
            return
        if self._fingers_rate.due(targets, t, self._p['status_rate_hz']):
            self._fingers_pub.publish(joint_state_msg(targets, t))
            self._fingers_rate.sent(dict(targets), t)

    # --- markers and diagnostics --------------------------------------------------------------
    def _publish_markers(self) -> None:
        """The live hand frame and the force along the task direction (module docstring)."""
        if self._plan is None:
            return
        t = now_s(self)
        world_M_ee = self._ee.fresh(t, self._p['pose_timeout_s'])
        if world_M_ee is None:
            return
        plan, task = self._plan, self._task
        world_M_hand = world_M_ee * plan.hand_frame.to_se3()
        specs = markers.live_hand_markers(world_M_hand)
        if isinstance(task, TaskController) and task.kind in ('linear', 'force'):
            grasp = self._grasp_status.value
            link = self._link.fresh(t, self._p['grasp_link_timeout_s']) \
                if grasp is not None and grasp.phase == 'interacting' else None
            hMg = link if link is not None else task.hMg_star     # as the step does
            specs += markers.force_markers(world_M_ee * task.ee_M_task(hMg), task.dir_t,
                                           self._force_along_task, task.force_cap,
                                           self.get_parameter('force_marker_scale').value)
        else:
            specs += markers.force_markers(world_M_hand, None, 0.0, None)
        self._markers_pub.publish(marker_array_msg(specs, self.get_clock().now().to_msg()))

    def _phase(self) -> tuple[str, str]:
        if self._task is None:
            return 'idle', ''
        return self._task.phase, self._task.reason

    def _node_diagnostics(self, t: float):
        grasp = self._grasp_status.value
        interacting = grasp is not None and grasp.phase == 'interacting'
        return [diag.grasp_link_pose_status(
            f'{NODE_NAME}: grasp link', self._link.value, interacting,
            t - self._link.received, self._force_along_task)]

    def _final_status(self, t: float) -> TaskStatus:
        return TaskStatus(phase=self._task.phase, reason=self._task.reason,
                          request_id=self._plan.request_id, stamp=t,
                          travel=float(self._task.travel))


def main(args=None):
    return run_node(TaskControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
