"""Pick and place, planning: the optional record fields, the SelectionResult ->
PhysicalInteractionTask translation (core.pick_place), and the interaction planner node
answering a pick_place request across processes (latched plan with grasp and path; no
goal and no feasible candidate are failed statuses, the node stays up)."""
from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest
from std_msgs.msg import String

from physint_msgs_py.records import Frame, PhysicalInteractionTask, TaskRequest, TaskStatus
from physint_msgs_py.strict import RecordError
from physint_ros.core.grasp_selection import GraspSelector
from physint_ros.core.pick_place import is_pick_place, plan_pick_place, PickPlaceError, \
    PickPlaceSelectionError
from physint_ros.core.scenario import load_scenario
from physint_ros.core.se3 import se3_from_xyz_rpy
from physint_ros.nodes.common import QOS_LATCHED, QOS_REQUEST, QOS_STATUS
from ros_helpers import Graph, Nodes

DOMAIN = 98                       # apart from the other files' ranges (1-97, 100-230)
START_S = 30.0
PLAN_S = 60.0                     # the selection takes ~2-4 s on a free core


@pytest.fixture(scope='module')
def scenario():
    return load_scenario('pick_place')


@pytest.fixture(scope='module')
def selector():
    return GraspSelector()


@pytest.fixture(scope='module')
def planned(scenario, selector):
    return plan_pick_place(scenario.models, scenario.request, selector,
                           rng=np.random.default_rng(0),
                           world_M_base=scenario.robot.world_M_base)


def _request(**changes) -> TaskRequest:
    base = {'version': TaskRequest.VERSION, 'object': 'pp_block', 'part': 'block',
            'action': 'pick_place', 'goal': {'xyz': [0.5, 0.25, 0.56],
                                             'R': [[0, -1, 0], [1, 0, 0], [0, 0, 1]]}}
    base.update(changes)
    return TaskRequest.from_dict({k: v for k, v in base.items() if v is not None})


# --- records ---------------------------------------------------------------------------------
def test_old_json_still_decodes_and_new_fields_round_trip(planned):
    old = {'version': 1, 'object': 'office_door', 'part': 'handle', 'action': 'turn'}
    assert TaskRequest.from_dict(old).goal is None
    task, _ = planned
    data = json.loads(task.to_json())
    for key in ('joint_path', 'goal_frame', 'selection'):   # a plan written before them
        data.pop(key)
    legacy = PhysicalInteractionTask.from_dict(data)
    assert legacy.joint_path == [] and legacy.goal_frame is None and legacy.selection == {}
    again = PhysicalInteractionTask.from_json(task.to_json())
    assert again == task
    bad = json.loads(task.to_json())
    bad['joint_path'][3] = bad['joint_path'][3][:6]
    with pytest.raises(RecordError, match=r'joint_path\[3\]: expected 7'):
        PhysicalInteractionTask.from_dict(bad)
    bad = json.loads(task.to_json())
    bad['goal_frame'] = {'xyz': [0, 0], 'R': np.eye(3).tolist()}
    with pytest.raises(RecordError, match='goal_frame.xyz'):
        PhysicalInteractionTask.from_dict(bad)


# --- core translation -------------------------------------------------------------------------
def test_plan_carries_the_selected_grasp_path_and_goal(planned, scenario, selector):
    task, result = planned
    grasp = result.grasp
    assert task.action == 'pick_place' and task.object == 'pp_block'
    assert task.hand_posture == grasp.posture and task.part == grasp.part
    assert set(task.hand_joint_targets) == set(result.hand_joint_targets)
    assert all(v == 0.0 for v in task.hand_joint_targets.values())   # open preshape
    assert task.Sc == [1] * 6 and task.Sf == [0] * 6
    assert np.allclose(task.HMG_star.to_se3().homogeneous, np.eye(4))
    assert np.allclose(task.grasp_frame.to_se3().homogeneous, grasp.oMh.homogeneous)
    assert np.allclose(task.hand_frame.to_se3().homogeneous,
                       selector.hand.posture_eMh(grasp.posture).homogeneous)
    # the pre-grasp is G moved back along its approach axis Z
    gMp = task.grasp_frame.to_se3().actInv(task.pregrasp_frame.to_se3())
    assert np.allclose(gMp.translation, [0, 0, -task.pregrasp_offset_m])
    np.testing.assert_allclose(np.array(task.joint_path), result.path)
    # the path's ends hold the grasp at the pick and put O at the goal (forward kinematics)
    world_M_base = scenario.robot.world_M_base
    oMe = grasp.oMe(selector.hand.posture_eMh(grasp.posture))
    for q, world_M_o in ((task.joint_path[0], scenario.object('pp_block').model
                          .world_M_object()), (task.joint_path[-1], task.goal_frame.to_se3())):
        err = pin.log6((world_M_base * selector.ik.pose(np.array(q)) * oMe.inverse())
                       .actInv(world_M_o)).vector
        assert np.linalg.norm(err) < 2e-3, err
    assert task.selection['breakdown']['ok'] >= 1
    assert len(task.selection['candidates']) == len(result.candidates)
    assert 'path' not in task.selection


def test_requests_without_goal_or_without_feasible_grasp_are_errors(scenario, selector):
    assert is_pick_place(_request()) and is_pick_place(_request(action='lift'))
    assert not is_pick_place(_request(action='lift', goal=None))
    with pytest.raises(PickPlaceError, match='needs a goal'):
        plan_pick_place(scenario.models, _request(goal=None), selector,
                        rng=np.random.default_rng(0))
    far = Frame.from_se3(se3_from_xyz_rpy([2.0, 0.0, 0.56], [0, 0, 0]))
    with pytest.raises(PickPlaceSelectionError, match='no feasible candidate') as info:
        plan_pick_place(scenario.models, _request(goal=far.to_dict()), selector,
                        rng=np.random.default_rng(0))
    assert info.value.result.breakdown()['ok'] == 0
    assert 'ik_failed_place' in str(info.value)


# --- through ROS --------------------------------------------------------------------------------
@pytest.fixture(scope='module')
def graph():
    g = Graph(DOMAIN)
    yield g
    g.close()


@pytest.fixture(scope='module')
def servers(tmp_path_factory):
    nodes = Nodes(DOMAIN, tmp_path_factory.mktemp('pick_place_servers'))
    nodes.start('object_model_server', 'scenario:=pick_place')
    nodes.start('interaction_planner')
    yield nodes
    how = nodes.stop()
    assert all(v == 'exit 0' for v in how.values()), how


def test_planner_node_answers_pick_place_with_a_latched_plan(graph, servers):
    statuses = []
    graph.node.create_subscription(
        String, '/physint/planner/status',
        lambda m: statuses.append(TaskStatus.from_json(m.data)), QOS_STATUS)
    pub = graph.node.create_publisher(String, '/physint/task_request', QOS_REQUEST)
    assert graph.wait_for(lambda: pub.get_subscription_count() >= 1, START_S)

    def answer(request_id, timeout=PLAN_S):
        assert graph.wait_for(lambda: any(s.request_id == request_id for s in statuses),
                              timeout), f'no planner status for {request_id}'
        return next(s for s in statuses if s.request_id == request_id)

    # a request without a goal, and one no candidate can reach: failed, the node stays up
    pub.publish(String(data=_request(goal=None, request_id='no-goal').to_json()))
    assert answer('no-goal').phase == 'failed'
    assert 'needs a goal' in answer('no-goal').reason
    far = Frame.from_se3(se3_from_xyz_rpy([2.0, 0.0, 0.56], [0, 0, 0])).to_dict()
    pub.publish(String(data=_request(goal=far, request_id='far').to_json()))
    status = answer('far')
    assert status.phase == 'failed' and 'no feasible candidate' in status.reason
    assert 'ik_failed_place' in status.reason

    pub.publish(String(data=_request(request_id='pp-1').to_json()))
    status = answer('pp-1')
    assert status.phase == 'done', status.reason
    # a subscriber that joins afterwards gets the plan (latched)
    plans = []
    graph.node.create_subscription(
        String, '/physint/plan',
        lambda m: plans.append(PhysicalInteractionTask.from_json(m.data)), QOS_LATCHED)
    assert graph.wait_for(lambda: plans, START_S), 'no latched plan'
    task = plans[-1]
    assert task.request_id == 'pp-1' and task.action == 'pick_place'
    assert len(task.joint_path) > 2 and all(len(q) == 7 for q in task.joint_path)
    assert task.goal_frame is not None
    np.testing.assert_allclose(task.goal_frame.xyz, [0.5, 0.25, 0.56])
    assert task.Sc == [1] * 6 and task.selection['breakdown']['ok'] >= 1
    assert task.hand_posture in ('cylindrical_power', 'cylindrical_precision')


def test_a_believed_block_floating_over_its_believed_table_still_gets_a_grasp(scenario,
                                                                              selector):
    """The believed block 4 mm above the table top (its own pose error, tilted 1 deg): too
    far to count as standing on it (support_tol 3 mm), too near for the object's 5 mm
    safety radius, so on the believed poses as they are every candidate is rejected at the
    pick. On the consistent scene (support.py) the block stands on the table and a grasp
    is selected; the plan's grasp frame, in the believed O, puts the hand where the
    selection planned it: over the standing block, approach within 1 deg of vertical."""
    from physint_ros.core.episode import believed_models
    from physint_ros.core.pick_place import PickPlaceParams
    believed = {m.name: m.world_M_object() for m in scenario.models}
    true_block = believed['pp_block']
    believed['pp_block'] = pin.SE3(pin.exp3(np.array([0.0, np.radians(1.0), 0.0])),
                                   true_block.translation + [0.003, 0.004, 0.004])
    models = believed_models(scenario.models, believed)
    with pytest.raises(PickPlaceSelectionError, match='safety radius') as info:
        plan_pick_place(models, scenario.request, selector, rng=np.random.default_rng(0),
                        world_M_base=scenario.robot.world_M_base,
                        params=PickPlaceParams(support=None, candidate_rounds=1))
    assert info.value.result.breakdown()['ik_failed_pick'] == 10
    task, result = plan_pick_place(models, scenario.request, selector,
                                   rng=np.random.default_rng(0),
                                   world_M_base=scenario.robot.world_M_base)
    assert result.success
    assert any('gs_table/top' in n for n in task.notes)
    world_M_g = believed['pp_block'] * task.grasp_frame.to_se3()
    assert world_M_g.rotation[2, 2] < -np.cos(np.radians(1.0))      # Z_G down
    # from above, on the block's believed axis (the table is level: the fused up is the
    # block's half-turned back, 0.5 deg; the 14 cm block's top moves 0.3 mm)
    np.testing.assert_allclose(world_M_g.translation[:2],
                               believed['pp_block'].translation[:2], atol=0.002)
