"""grasp_controller: F/T conditioning, grasp-link estimation and the grasp law (001 eq. 4).

Owns three core objects (docs/control_api.md):

- FTConditioner: every raw `physint/ft/wrench` sample (hand on sensor) becomes
  `physint/ft/wrench_compensated` (environment on hand, sensor origin and axes, same
  stamp); tared at start and again when a new plan arrives (the hand is free then);
- GraspLinkEstimator: `physint/grasp_link` (PoseStamped HMG, frame `hand`) and
  `physint/grasp_link/estimate` (GraspLinkEstimate JSON);
- GraspController: `physint/grasp/twist` (TwistStamped, frame `ee`), `physint/hand/command`
  (JointState targets) and `physint/grasp/status` (TaskStatus JSON),

stepped by a timer at `rate_hz` (the estimate goes out at `estimate_rate_hz`: encoding the
JSON record costs about as much as a control step) once a plan is latched on
`physint/plan`. Inputs:
`ee_pose`, `hand/joint_states`, `tactile/<finger>`, the believed `objects/<name>/pose`
and the task controller's `task/status`. Once the grasp is interacting, finger targets
from the task controller on `task/hand_targets` (a pick_place transport releasing the
part) replace the grasp controller's on `hand/command` until the next plan. A stale ee
pose or object pose gives a zero twist; a stale wrench reaches the core as None (it holds
still); so does a stale task/status while interacting (the task controller is gone: the
grasp does not move on alone, and keeps holding the part for as long as it is gone, so
that a restarted task controller resumes the task: core/control/task_controller.py). A
required input stale for `input_loss_timeout_s` (ee pose, object pose, raw wrench; among
those received for the plan) fails the plan with a reason naming the stream. Malformed
messages (NaN, a wrench beyond the sensor's range, a non-unit quaternion, a wrong
frame_id, mismatched joint arrays, malformed JSON) are dropped, logged once a second per
topic and counted on /diagnostics.

Requests (controller_base, core/requests.py): only a plan that answers the current request
is executed; a preempt or a cancel holds the node (zero twist, the last finger targets
sent again at `hand_command_rate_hz`: the hand opens nothing). A new plan that follows a
grasp in contact (a preempt while grasping or interacting) does not tare the F/T sensor
(the hand is not free).

The twist's header stamp is the stamp of the newest wrench sample the step used (the
sensor time it answers; `now` when the wrench is stale), so the sensor-to-command latency
can be measured downstream (bench/loop_bench.py).
"""
from __future__ import annotations

from geometry_msgs.msg import PoseStamped, WrenchStamped
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import String

import math

from physint_msgs_py.convert import pose_stamped_msg, wrench_stamped_msg
from physint_msgs_py.records import PhysicalInteractionTask, SENSOR_SETS, TaskStatus
from physint_ros.core import pipeline
from physint_ros.core.control.grasp_controller import GraspController, GraspInputs
from physint_ros.core.estimation.grasp_link import GraspLinkEstimator, GraspLinkInputs
from physint_ros.core.hands import load_hand
from physint_ros.core.kinematics import ArmKinematics
from physint_ros.core.pad_frames import FINGERS, PadFrames
from physint_ros.nodes.common import (checked_wrench, check_frame, joint_positions,
                                      joint_state_msg, Latest, now_s, one_of, positive,
                                      QOS_COMMAND, QOS_SENSOR, QOS_STATUS, robot_base_se3,
                                      run_node, stamp_s, string_msg, tactile_from_image,
                                      topic)
from physint_ros.nodes.controller_base import ControllerNode, Throttle
from physint_ros.viz import diagnostics as diag

NODE_NAME = 'grasp_controller'


class GraspControllerNode(ControllerNode):

    PIPELINE_FIELDS = ('sensor_set', 'ft_cutoff_hz', 'tare_samples', 'estimate_rate_hz')

    def __init__(self):
        super().__init__(
            NODE_NAME, twist_topic='grasp/twist', status_topic='grasp/status',
            hand_description='hand config (config/hands) used for the F/T compensation '
            'before a plan names one',
            robot_base_description='world pose of the arm base: the reach follows the '
            'plan\'s approved joint path (reach_path) from it: x y z roll pitch yaw (m, rad)')
        self.declare('sensor_set', 'ft_tactile', 'ft (F/T only) or ft_tactile',
                     rule=one_of(*SENSOR_SETS), choices=SENSOR_SETS)
        self.declare('ft_cutoff_hz', 30.0, 'low-pass cutoff of the compensated wrench (Hz)',
                     minimum=0.0)
        self.declare('tare_samples', 50, 'raw samples averaged by a tare', minimum=1,
                     maximum=100000)
        self.declare('tare_on_plan', True, 'tare again when a new plan arrives')
        self.declare('tactile_timeout_s', 0.1, 'a tactile image older than this is stale (s)',
                     rule=positive, minimum=0.0)
        self.declare('object_pose_timeout_s', 1.0, 'a believed object pose older than this '
                     'is stale (s)', rule=positive, minimum=0.0)
        self.declare('status_timeout_s', 1.0, 'a task/status older than this while the '
                     'grasp interacts is stale: hold still (s)', rule=positive, minimum=0.0)
        self.declare('hand_command_rate_hz', 10.0, 'hand/command republish rate (Hz); '
                     'changed targets are sent at once', rule=positive, minimum=0.1)
        self.declare('estimate_rate_hz', 100.0, 'grasp_link and grasp_link/estimate rate '
                     '(Hz, at most rate_hz); the lock of the grasp is sent at once',
                     rule=positive, minimum=0.1)
        self.declare_core_group('grasp')        # less use_tactile: from sensor_set
        self.declare_core_group('estimator')    # less the hand's pad properties
        self._check_parameters()

        self._kin: ArmKinematics | None = None   # loaded on the first plan with a reach path
        try:
            hand = load_hand(self.get_parameter('hand').value, self._hands_dir)
        except (ValueError, FileNotFoundError) as err:
            raise ValueError(f'{NODE_NAME}: parameter hand: {err}') from None
        self._hand = hand
        self._ft = pipeline.conditioner(hand, self.pipeline_params())
        self._ee_M_sensor = hand.ft_sensor

        # state of the node's own streams (the ee pose and wrench are ControllerNode's)
        self._joints: dict[str, float] = {}
        self._tactile = {f: Latest() for f in FINGERS}
        self._task_status: TaskStatus | None = None
        self._task_status_t = -math.inf           # when it arrived (s, node clock)
        self._raw_wrench_t = -math.inf            # the last raw ft/wrench accepted (s)
        # core objects of the current plan
        self._grasp: GraspController | None = None
        self._estimator: GraspLinkEstimator | None = None
        self._grasp_phase = 'idle'
        self._targets_rate = Throttle({})
        self._estimate_rate = Throttle(False)    # keyed by the estimate's `engaged`
        self._task_fingers: dict[str, float] | None = None   # the transport's release
        self._link_state = None                  # the estimator's last GraspLinkState

        self._start_control()   # grasp/twist, arm/posture_reference, grasp/status, plan,
        #                         ee_pose, the timer
        self._hand_pub = self.create_publisher(JointState, topic('hand/command'), QOS_COMMAND)
        self._link_pub = self.create_publisher(PoseStamped, topic('grasp_link'), QOS_COMMAND)
        self._estimate_pub = self.create_publisher(String, topic('grasp_link/estimate'),
                                                   QOS_COMMAND)
        self._wrench_pub = self.create_publisher(WrenchStamped, topic('ft/wrench_compensated'),
                                                 QOS_SENSOR)
        self.create_subscription(WrenchStamped, topic('ft/wrench'), self._on_wrench,
                                 QOS_SENSOR)
        self.create_subscription(JointState, topic('hand/joint_states'), self._on_hand_joints,
                                 QOS_SENSOR)
        for finger in FINGERS:
            self.create_subscription(Image, topic(f'tactile/{finger}'),
                                     lambda msg, f=finger: self._on_tactile(f, msg),
                                     QOS_SENSOR)
        self.create_subscription(String, topic('task/status'), self._on_task_status,
                                 QOS_STATUS)
        self.create_subscription(JointState, topic('task/hand_targets'),
                                 self._on_task_fingers, QOS_COMMAND)
        self.get_logger().info(f'waiting for a plan (rate {self._p["rate_hz"]:g} Hz, '
                               f'sensor set {self.get_parameter("sensor_set").value})')

    # --- configuration ---------------------------------------------------------------------
    def _kinematics(self, plan: PhysicalInteractionTask):
        """The arm kinematics (loaded once, on the first plan with a reach path)."""
        if plan.reach_path and self._kin is None:
            self._kin = ArmKinematics()
        return self._kin

    def _after_set(self, params) -> None:
        super()._after_set(params)
        for param in params:
            if param.name == 'ft_cutoff_hz':
                self._ft.cutoff_hz = float(param.value)

    # --- plans -------------------------------------------------------------------------------
    def _load_plan(self, plan: PhysicalInteractionTask):
        hand = load_hand(plan.hand, self._hands_dir) if plan.hand != self._hand.name \
            else self._hand
        params = self.pipeline_params()
        pads = PadFrames(plan.hand_frame.to_se3())
        grasp = pipeline.grasp_controller(plan, hand, params, robot_base_se3(self),
                                          kin=self._kinematics(plan), pad_frames=pads)
        estimator = pipeline.estimator(plan, hand, params, pad_frames=pads)
        return hand, params, grasp, estimator

    def _adopt_plan(self, plan: PhysicalInteractionTask, core) -> None:
        hand, params, grasp, estimator = core
        in_contact = self._plan is not None and self._grasp_phase in ('grasping',
                                                                      'interacting')
        if hand is not self._hand:
            self._hand = hand
            self._ee_M_sensor = hand.ft_sensor
            self._ft = pipeline.conditioner(hand, params, plan)
        else:
            if self.get_parameter('tare_on_plan').value and not in_contact:
                self._ft.tare(self.get_parameter('tare_samples').value)
            elif in_contact:
                self.get_logger().info('no tare for the new plan: the hand was in contact')
            self._ft.com_sensor = pipeline.hand_center_of_mass(hand, plan)
        self._plan, self._grasp, self._estimator = plan, grasp, estimator
        self._grasp_phase = 'idle'
        self._task_status = None
        self._task_fingers = None
        self._follow_object(plan)
        self.get_logger().info(f'plan {plan.request_id!r}: {plan.object}/{plan.part} '
                               f'{plan.action} with {plan.preshape} ({plan.hand_posture})')

    # --- subscriptions: convert and keep ----------------------------------------------------
    def _on_wrench(self, msg: WrenchStamped) -> None:
        self._wrench_rate.tick()
        world_M_ee = self._ee.value
        if world_M_ee is None:
            return
        try:
            raw = checked_wrench(msg, 'ft_sensor', 'ft/wrench')
        except ValueError as err:
            self._drop('ft/wrench', err)
            return
        self._raw_wrench_t = now_s(self)
        stamp = stamp_s(msg)
        world_R_sensor = (world_M_ee * self._ee_M_sensor).rotation
        compensated = self._ft.step(raw, world_R_sensor, stamp)
        if self._ft.taring:
            return
        self._wrench.set(compensated, now_s(self), stamp)
        out = wrench_stamped_msg(compensated, 'ft_sensor', stamp)
        out.header.stamp = msg.header.stamp
        self._wrench_pub.publish(out)        # first: the task controller steps on it
        self._wrench_arrived()

    def _on_hand_joints(self, msg: JointState) -> None:
        try:
            self._joints.update(joint_positions(msg))
        except ValueError as err:
            self._drop('hand/joint_states', err)

    def _on_tactile(self, finger: str, msg: Image) -> None:
        try:
            check_frame(msg, f'{finger}_pad', f'tactile/{finger}')
            self._tactile[finger].set(tactile_from_image(msg), now_s(self), stamp_s(msg))
        except ValueError as err:
            self._drop(f'tactile/{finger}', err)

    def _on_task_status(self, msg: String) -> None:
        status = self._status_of_plan(msg, 'task/status')
        if status is not None:
            self._task_status = status
            self._task_status_t = now_s(self)

    def _on_task_fingers(self, msg: JointState) -> None:
        if self._plan is None or self._held is not None or \
                self._grasp_phase not in ('interacting', 'done'):
            return                  # only a transport holding this plan's grasp releases it
        try:
            self._task_fingers = joint_positions(msg)
        except ValueError as err:
            self._drop('task/hand_targets', err)

    # --- the control step --------------------------------------------------------------------
    def _step(self, t: float) -> None:
        p = self._p
        world_M_ee = self._ee.fresh(t, p['pose_timeout_s'])
        world_M_object = self._object.fresh(t, p['object_pose_timeout_s'])
        if self._grasp_phase not in ('done', 'failed'):
            stale = self._stale_inputs(t, world_M_ee, world_M_object)
            lost = self._input_lost(t, [s for s in stale if s != 'task/status'])
            if lost is not None:
                self._grasp.abort(lost, t)
                self._grasp_phase = 'failed'
                self.get_logger().error(f'plan {self._plan.request_id!r}: {lost}')
                self._hold_still(t)
                self._publish_status(TaskStatus(phase='failed', reason=lost,
                                                request_id=self._plan.request_id, stamp=t), t)
                return
            if 'task/status' in stale:      # the task controller is gone: do not move alone
                self._hold_still(t)
                self._publish_status(TaskStatus(
                    phase=self._grasp_phase, reason='task/status stale: holding still',
                    request_id=self._plan.request_id, stamp=t), t)
                return
        if world_M_ee is None or world_M_object is None:
            what = 'ee_pose' if world_M_ee is None else f'objects/{self._plan.object}/pose'
            self._hold_still(t)
            self._publish_status(TaskStatus(
                phase=self._grasp_phase, reason=f'{what} stale: holding still',
                request_id=self._plan.request_id, stamp=t), t)
            return
        wrench = self._wrench.fresh(t, p['wrench_timeout_s'])
        tactile = None
        if self.get_parameter('sensor_set').value == 'ft_tactile':
            pads = {f: s.fresh(t, p['tactile_timeout_s']) for f, s in self._tactile.items()}
            tactile = pads if all(v is not None for v in pads.values()) else None
        joints = dict(self._joints)
        task_phase = self._task_status.phase if self._task_status is not None else 'idle'
        state = self._estimator.step(GraspLinkInputs(
            world_M_ee, wrench, tactile, joints,
            hMg_model=self._grasp.model_hMg(world_M_ee, world_M_object),
            grasp_phase=self._grasp_phase), t)
        self._link_state = state
        out = self._grasp.step(GraspInputs(world_M_ee, world_M_object, joints, tactile, wrench,
                                           state if state.engaged else None, task_phase), t)
        self._grasp_phase = out.phase
        self._publish_motion(out, wrench, t)
        if self._estimate_rate.due(state.engaged, t, p['estimate_rate_hz']):
            self._link_pub.publish(pose_stamped_msg(state.hMg, 'hand', t))
            self._estimate_pub.publish(string_msg(state.to_record(t)))
            self._estimate_rate.sent(state.engaged, t)
        self._publish_targets(self._task_fingers or out.finger_targets, t)
        self._publish_status(TaskStatus(phase=out.phase, reason=out.reason,
                                        request_id=self._plan.request_id, stamp=t), t)

    def _held_step(self, t: float) -> None:
        """Held: the finger targets last sent, again (the hand opens nothing)."""
        self._publish_targets(self._targets_rate.key, t)

    def _stale_inputs(self, t: float, world_M_ee, world_M_object) -> list[str]:
        """The required streams that are stale now, among those received before (module
        docstring): ee_pose, the believed object pose and the raw wrench (as compensated)
        in every active phase; the task controller's status once the grasp interacts."""
        p = self._p
        stale = []
        if world_M_ee is None and self._ee.received > -math.inf:
            stale.append('ee_pose')
        if world_M_object is None and self._object.received > -math.inf:
            stale.append(f'objects/{self._plan.object}/pose')
        raw_stale = t - self._raw_wrench_t > p['wrench_timeout_s']
        if self._raw_wrench_t > -math.inf and (raw_stale or (
                not self._ft.taring and self._wrench.fresh(t, p['wrench_timeout_s']) is None
                and self._wrench.received > -math.inf)):
            stale.append('ft/wrench')      # a tare cannot end without raw samples either
        if self._grasp_phase == 'interacting' and self._task_status is not None and \
                t - self._task_status_t > p['status_timeout_s']:
            stale.append('task/status')
        return stale

    # --- diagnostics -------------------------------------------------------------------------
    def _phase(self) -> tuple[str, str]:
        if self._plan is None:
            return 'idle', ''
        return self._grasp_phase, self._grasp.reason if self._grasp is not None else ''

    def _node_diagnostics(self, t: float):
        state = self._link_state
        return [diag.grasp_link_status(
            f'{NODE_NAME}: grasp link', state.quality if state is not None else None,
            bool(state is not None and state.engaged),
            list(state.sources) if state is not None else None,
            state.contact if state is not None else '')]

    def _publish_targets(self, targets: dict[str, float], t: float) -> None:
        if not targets:
            return
        if self._targets_rate.due(targets, t, self._p['hand_command_rate_hz']):
            self._hand_pub.publish(joint_state_msg(targets, t))
            self._targets_rate.sent(dict(targets), t)


def main(args=None):
    return run_node(GraspControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
