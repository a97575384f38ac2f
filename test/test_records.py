"""physint_msgs_py: strict JSON records and the ROS message converters."""
import json

import numpy as np
import pinocchio as pin
import pytest

from physint_msgs_py import convert, quaternion
from physint_msgs_py import (Frame, GraspLinkEstimate, ObjectModels, PhysicalInteractionTask,
                             RecordError, TaskRequest, TaskStatus)
from physint_ros.core import se3


def _plan() -> PhysicalInteractionTask:
    eye = Frame.from_se3(pin.SE3.Identity())
    oMg = Frame.from_se3(pin.SE3(pin.rpy.rpyToMatrix(np.pi, 0, 0), np.array([0.32, -0.07, 0.06])))
    return PhysicalInteractionTask(
        object='office_door', part='handle', part_class='door_handle', action='turn',
        preshape='hook_power', hand='barrett', hand_posture='hook_power',
        hand_joint_targets={'f1_prox': 0.6}, hand_frame=eye, grasp_frame=oMg, HMG_star=eye,
        Sc=[1, 1, 1, 1, 0, 1], task_frame=oMg, v_ref=[0, 0, 0.03, 0, 0, 0], f_ref=[0] * 6,
        Sf=[0] * 6, stiffness=[2000, 2000, 2000, 20, 20, 20],
        limits={'force_cap_N': 15.0, 'travel': 0.8}, pregrasp_offset_m=0.1,
        pregrasp_frame=oMg, approach='-Z_G', direction=[0, 0, -1], sense_known=True, gap=True,
        size_class='elongated')


RECORDS = [
    TaskRequest('office_door', 'handle', 'turn', sense='-'),
    TaskRequest('cabinet', 'left_handle', 'push', direction=[1.0, 0.0, 0.0], hand='ideal'),
    _plan(),
    GraspLinkEstimate(Frame.from_se3(pin.SE3.Random()), 0.8, ['tactile', 'ft_torque'],
                      contact='aligned', stamp=12.5),
    TaskStatus('interacting', 'force 9.8 N of 15 N', stamp=3.0, travel=0.2),
    ObjectModels([{'name': 'box', 'parts': [{'name': 'b', 'size': [1, 1, 1]}]}], ['box.yaml']),
]


@pytest.mark.parametrize('record', RECORDS, ids=lambda r: type(r).__name__)
def test_json_round_trip_is_exact(record):
    again = type(record).from_json(record.to_json())
    assert again == record
    assert json.loads(again.to_json()) == json.loads(record.to_json())


def test_plan_json_uses_the_design_key_names():
    data = _plan().to_dict()
    assert data['class'] == 'door_handle' and 'part_class' not in data
    assert set(data['grasp_frame']) == {'xyz', 'R'}
    assert data['version'] == PhysicalInteractionTask.VERSION


@pytest.mark.parametrize('mutate, message', [
    (lambda d: d.update(colour='red'), 'PhysicalInteractionTask: unknown field(s) colour'),
    (lambda d: d.pop('preshape'), 'PhysicalInteractionTask: missing field(s) preshape'),
    (lambda d: d.update(version=99), 'PhysicalInteractionTask.version: expected 1, got 99'),
    (lambda d: d.update(Sc=[1, 1, 1]), 'PhysicalInteractionTask.Sc: expected 6 entries'),
    (lambda d: d.update(Sf=[0, 0, 2, 0, 0, 0]), 'PhysicalInteractionTask.Sf: entries must be 0'),
    (lambda d: d.update(preshape='fist'), 'PhysicalInteractionTask.preshape: expected one of'),
    (lambda d: d['grasp_frame'].update(R=[[2, 0, 0], [0, 1, 0], [0, 0, 1]]),
     'PhysicalInteractionTask.grasp_frame.R: expected a 3x3 rotation'),
    (lambda d: d['limits'].update(force_cap_N='high'),
     'PhysicalInteractionTask.limits.force_cap_N: expected a number'),
    (lambda d: d.update(v_ref=[0, 0, float('nan'), 0, 0, 0]),
     'PhysicalInteractionTask.v_ref[2]: expected a finite number'),
])
def test_decoding_rejects_bad_fields_naming_them(mutate, message):
    data = _plan().to_dict()
    mutate(data)
    with pytest.raises(RecordError) as err:
        PhysicalInteractionTask.from_dict(data)
    assert message in str(err.value)


def test_task_request_validation():
    with pytest.raises(RecordError, match=r'TaskRequest.sense: expected one of \+, -'):
        TaskRequest.from_dict({'version': 1, 'object': 'o', 'part': 'p', 'action': 'a',
                               'sense': 'up'})
    with pytest.raises(RecordError, match='TaskRequest.direction: must be non-zero'):
        TaskRequest.from_dict({'version': 1, 'object': 'o', 'part': 'p', 'action': 'a',
                               'direction': [0, 0, 0]})
    with pytest.raises(RecordError, match='not valid JSON'):
        TaskRequest.from_json('{"version": 1,')


def test_quaternion_is_ros_ordered():
    M = se3.se3_from_xyz_rpy([0, 0, 0], [0, 0, np.pi / 2])
    np.testing.assert_allclose(quaternion.quat_xyzw(M.rotation),
                               [0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)], atol=1e-12)
    back = quaternion.se3_from_xyz_quat([0, 0, 0], quaternion.quat_xyzw(M.rotation))
    assert back.isApprox(M, 1e-12)
    assert se3.quat_xyzw is quaternion.quat_xyzw     # the core re-exports, one implementation


def test_pose_message_round_trip_matches_pinocchio():
    rng = np.random.default_rng(3)
    for _ in range(20):
        M = pin.exp6(pin.Motion(rng.normal(size=6)))
        again = convert.se3_from_pose_msg(convert.pose_msg(M))
        assert again.isApprox(M, 1e-12)
    stamped = convert.pose_stamped_msg(M, 'world', 12.25)
    assert stamped.header.frame_id == 'world'
    assert convert.time_from_msg(stamped.header.stamp) == pytest.approx(12.25)


def test_twist_and_wrench_messages_keep_component_order():
    twist = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    msg = convert.twist_stamped_msg(twist, 'ee', 1.0)
    assert (msg.twist.linear.x, msg.twist.angular.z) == (0.1, 0.6)
    np.testing.assert_array_equal(convert.twist_from_msg(msg.twist), twist)
    wrench = np.array([1.0, -2.0, 3.0, -0.1, 0.2, -0.3])
    msg = convert.wrench_stamped_msg(wrench, 'ft_sensor', 2.0)
    assert (msg.wrench.force.y, msg.wrench.torque.x) == (-2.0, -0.1)
    np.testing.assert_array_equal(convert.wrench_from_msg(msg.wrench), wrench)


def test_converters_reject_non_finite_and_wrong_shapes():
    msg = convert.twist_msg(np.zeros(6))
    msg.linear.y = float('nan')
    with pytest.raises(ValueError, match='Twist: non-finite'):
        convert.twist_from_msg(msg)
    with pytest.raises(ValueError, match='expected 6 values'):
        convert.wrench_msg(np.zeros(5))
    pose = convert.pose_msg(pin.SE3.Identity())
    pose.orientation.w = 0.0
    with pytest.raises(ValueError, match='zero quaternion'):
        convert.se3_from_pose_msg(pose)
