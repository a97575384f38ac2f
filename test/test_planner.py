"""The physical-interaction planner (001 §5.3–5.4, Table 2; 000 §IV-B, §VI; DESIGN.md).

The models below are built for one row of Table 2 each, in an object frame O whose axes are
the world's (O's -y faces the robot, +z is up). Expected grasp frames are worked out by
hand from the rules in planner.py's docstring and written out as numbers.
"""
import math
import statistics
import time

import numpy as np
import pinocchio as pin
import pytest

from physint_msgs_py.records import PhysicalInteractionTask, RecordError, TaskRequest
from physint_ros.core import geometry as geo
from physint_ros.core.classify import classify
from physint_ros.core.hands import load_hand
from physint_ros.core.object_model import load_object_model, object_model_from_dict
from physint_ros.core.planner import (ACTIONS, plan, plan_alternatives, PlannerParams,
                                      PlanningError)
from physint_ros.core.preshapes import IDEAL_PRESHAPES

X, Y, Z = np.eye(3)


# --- models ---------------------------------------------------------------------------------
def door_with_handle(gap=True, handle_range=(-0.8, 0.0), handle_y=None):
    """A hinged door (O = its centre) with a lever handle on its -y face: 0.04 m clearance
    (gap) or 0.005 m (no gap), or the handle's centre at `handle_y`."""
    y = handle_y if handle_y is not None else -0.07 if gap else -0.035
    return object_model_from_dict({'name': 'door', 'pose': {'xyz': [0.8, 0, 1.0]}, 'parts': [
        {'name': 'door', 'size': [0.9, 0.04, 2.0],
         'joint': {'type': 'revolute', 'axis': [0, 0, 1], 'origin': [-0.45, 0, 0],
                   'range': [0, 1.6]}},
        {'name': 'handle', 'parent': 'door', 'size': [0.12, 0.02, 0.02],
         'pose': {'xyz': [0.32, y, 0.05]},
         'joint': {'type': 'revolute', 'axis': [0, 1, 0], 'origin': [0.05, 0, 0],
                   'range': list(handle_range)}}]})


def drawer_with_pull(gap=True, drawer_range=(0.0, 0.3)):
    """A carcass (O) with a drawer front on its -y face sliding out along -y, and a bar pull
    with 0.035 m (gap) or 0.01 m (no gap) clearance."""
    y = -0.0525 if gap else -0.0275
    return object_model_from_dict({'name': 'chest', 'pose': {'xyz': [0.8, 0, 0.8]}, 'parts': [
        {'name': 'carcass', 'size': [0.6, 0.45, 0.9]},
        {'name': 'drawer', 'parent': 'carcass', 'size': [0.5, 0.02, 0.2],
         'pose': {'xyz': [0, -0.235, 0]},
         'joint': {'type': 'prismatic', 'axis': [0, -1, 0], 'range': list(drawer_range)}},
        {'name': 'pull', 'parent': 'drawer', 'size': [0.14, 0.015, 0.015],
         'pose': {'xyz': [0, y, 0]}}]})


def sliding_door(door_range=(0.0, 0.36)):
    """A cabinet body (O) with a sliding door along +x and a flush vertical handle strip."""
    return object_model_from_dict({'name': 'cabinet', 'pose': {'xyz': [0.8, 0, 0.9]}, 'parts': [
        {'name': 'body', 'size': [0.8, 0.35, 0.6]},
        {'name': 'door', 'parent': 'body', 'size': [0.42, 0.018, 0.56],
         'pose': {'xyz': [-0.19, -0.186, 0]},
         'joint': {'type': 'prismatic', 'axis': [1, 0, 0], 'range': list(door_range)}},
        {'name': 'strip', 'parent': 'door', 'size': [0.02, 0.012, 0.12],
         'pose': {'xyz': [-0.17, -0.015, 0]}}]})


def panel(slider_range=(0.0, 0.1)):
    """A wall panel (O) with a flush button, a mushroom button, a knob and a slider."""
    return object_model_from_dict({'name': 'panel', 'pose': {'xyz': [0.7, 0, 1.0]}, 'parts': [
        {'name': 'panel', 'size': [0.4, 0.05, 0.3]},
        {'name': 'flush', 'parent': 'panel', 'size': [0.03, 0.008, 0.03],
         'pose': {'xyz': [-0.12, -0.027, 0.06]},
         'joint': {'type': 'prismatic', 'axis': [0, 1, 0], 'range': [0, 0.005]}},
        {'name': 'mushroom', 'parent': 'panel', 'size': [0.04, 0.02, 0.04],
         'pose': {'xyz': [-0.02, -0.065, 0.06]},
         'joint': {'type': 'prismatic', 'axis': [0, 1, 0], 'range': [0, 0.008]}},
        {'name': 'knob', 'parent': 'panel', 'size': [0.04, 0.025, 0.04],
         'pose': {'xyz': [0.10, -0.0375, 0.06]},
         'joint': {'type': 'revolute', 'axis': [0, -1, 0], 'range': [0, 4.71]}},
        {'name': 'slider', 'parent': 'panel', 'size': [0.015, 0.02, 0.025],
         'pose': {'xyz': [-0.08, -0.035, -0.08]},
         'joint': {'type': 'prismatic', 'axis': [1, 0, 0], 'range': list(slider_range)}}]})


def box(size):
    return object_model_from_dict({'name': 'box', 'pose': {'xyz': [0.55, 0, 0.8]},
                                   'parts': [{'name': 'box', 'size': list(size)}]})


def _plan(model, part, action, **kw):
    planner = kw.pop('planner', 'full')
    kw.setdefault('hand', 'ideal')
    return plan(model, TaskRequest(object=model.name, part=part, action=action, **kw),
                planner=planner)


def _R(frame):
    return np.array(frame.R)


def assert_frame(frame, origin, x, y, z):
    np.testing.assert_allclose(frame.xyz, origin, atol=1e-9)
    R = _R(frame)
    np.testing.assert_allclose(R[:, 0], x, atol=1e-9)
    np.testing.assert_allclose(R[:, 1], y, atol=1e-9)
    np.testing.assert_allclose(R[:, 2], z, atol=1e-9)


# --- Table 2, row by row ---------------------------------------------------------------------
TABLE2 = [
    # (row, model, part, action, request, preshape, G origin, X_G, Y_G, Z_G)
    ('door handle turn, gap, unknown', lambda: door_with_handle(True, (-0.8, 0.8)),
     'handle', 'turn', {}, 'cylindrical_power', (0.32, -0.07, 0.05), Z, X, Y),
    ('door handle turn, gap, known', lambda: door_with_handle(True), 'handle', 'turn', {},
     'hook_power', (0.32, -0.07, 0.06), Y, X, -Z),
    ('door handle turn, no gap, unknown', lambda: door_with_handle(False, (-0.8, 0.8)),
     'handle', 'turn', {}, 'cylindrical_precision', (0.32, -0.035, 0.05), Z, X, Y),
    ('door handle turn, no gap, known', lambda: door_with_handle(False), 'handle', 'turn', {},
     'hook_precision', (0.32, -0.035, 0.06), Y, X, -Z),
    ('fixed handle push, gap, unknown', lambda: drawer_with_pull(True, (-0.1, 0.3)), 'pull',
     'push', {}, 'cylindrical_power', (0, -0.2875, 0), Z, X, Y),
    ('fixed handle push, gap, known', lambda: drawer_with_pull(True), 'pull', 'push', {},
     'hook_power', (0, -0.28, 0), Z, -X, -Y),
    ('fixed handle push, no gap, unknown', lambda: drawer_with_pull(False), 'pull', 'push',
     {'sense_unknown': True}, 'cylindrical_precision', (0, -0.2625, 0), Z, X, Y),
    ('fixed handle push, no gap, known perpendicular', lambda: drawer_with_pull(False), 'pull',
     'push', {}, 'cylindrical_precision', (0, -0.2625, 0), Z, X, Y),
    ('fixed handle push, no gap, known parallel', sliding_door, 'strip', 'push', {},
     'hook_precision', (-0.37, -0.201, 0), Y, Z, X),
    ('button push, flush (no gap)', panel, 'flush', 'push', {}, 'one_finger_frontal',
     (-0.12, -0.031, 0.06), Z, X, Y),
    ('button push, protruding compact with a gap', panel, 'mushroom', 'push', {}, 'lateral',
     (-0.02, -0.065, 0.06), Z, X, Y),
    ('knob turn', panel, 'knob', 'turn', {}, 'lateral', (0.10, -0.0375, 0.06), Z, X, Y),
    ('slider move, unknown', lambda: panel((-0.05, 0.05)), 'slider', 'move', {}, 'lateral',
     (-0.08, -0.035, -0.08), -X, Z, Y),
    ('slider move, known', panel, 'slider', 'move', {}, 'one_finger_precision',
     (-0.0875, -0.035, -0.08), Y, Z, X),
    ('liftable lift, large', lambda: box((0.20, 0.08, 0.12)), 'box', 'lift', {},
     'cylindrical_power', (0, 0, 0), Y, X, -Z),
    ('liftable lift, small', lambda: box((0.05, 0.05, 0.05)), 'box', 'lift', {},
     'cylindrical_precision', (0, 0, 0), Y, X, -Z),
]


@pytest.mark.parametrize('row, make, part, action, request_kw, preshape, origin, x, y, z',
                         TABLE2, ids=[r[0] for r in TABLE2])
def test_table2_row(row, make, part, action, request_kw, preshape, origin, x, y, z):
    task = _plan(make(), part, action, **request_kw)
    assert task.preshape == preshape
    assert_frame(task.grasp_frame, origin, x, y, z)
    assert task.Sc == list(IDEAL_PRESHAPES[preshape].Sc)
    assert_frame(task.HMG_star, (0, 0, 0), X, Y, Z)
    # non-prehensile grasps approach along the task direction (001 §5.4.1)
    if not IDEAL_PRESHAPES[preshape].prehensile:
        np.testing.assert_allclose(_R(task.grasp_frame)[:, 2], task.direction, atol=1e-9)
    PhysicalInteractionTask.from_json(task.to_json())   # a valid record


def test_every_table2_preshape_is_reached():
    assert {r[5] for r in TABLE2} == set(IDEAL_PRESHAPES) - {'pinch'}   # pinch: no Table 2 row


def test_table2_flags_in_the_record():
    hook = _plan(door_with_handle(True), 'handle', 'turn')
    assert (hook.gap, hook.sense_known, hook.size_class) == (True, True, 'elongated')
    cyl = _plan(door_with_handle(False, (-0.8, 0.8)), 'handle', 'turn')
    assert (cyl.gap, cyl.sense_known) == (False, False)
    assert _plan(box((0.05, 0.05, 0.05)), 'box', 'lift').size_class == 'small'
    assert _plan(panel(), 'flush', 'push').size_class == 'compact'


# --- the door handle of 000 §VI / 001 §6.1 -------------------------------------------------------
@pytest.mark.parametrize('planner', ['full', 'barrett4'])
@pytest.mark.parametrize('hand', ['ideal', 'barrett', 'parallel_jaw'])
def test_office_door_handle_turn_is_hook_power_on_the_upper_face(config_dir, planner, hand):
    model = load_object_model(config_dir / 'objects' / 'office_door.yaml')
    task = plan(model, TaskRequest(object='office_door', part='handle', action='turn',
                                   sense='-', hand=hand), planner=planner)
    assert task.preshape == 'hook_power' and task.planner == planner
    # the middle of the handle's upper face, in O: centre (0.32, -0.07, 0.05) + 0.01 z;
    # the Barrett palm (contact_patch 9 x 9 cm, H on its centre) would reach from y = -0.115
    # to -0.025, 5 mm from the door face at y = -0.02: G slides 25 mm out (-y), the palm
    # edge 30 mm off the face (PATCH_CLEARANCE_M), the handle still wholly under the palm;
    # and 15 mm along the lever (-x, away from the pivot at x = 0.37), the palm's outer
    # edge at the handle's free end (x = 0.26): a translating palm pushes a turning lever
    # with its edge nearest the pivot
    handle = model.part('handle')
    oMh = model.object_M_part('handle')
    upper_middle = oMh.act(np.array([0, 0, handle.half[2]]))
    out, along = (0.025, 0.015) if hand == 'barrett' else (0.0, 0.0)
    np.testing.assert_allclose(task.grasp_frame.xyz, upper_middle - [along, out, 0],
                               atol=1e-12)
    np.testing.assert_allclose(task.grasp_frame.xyz, [0.32 - along, -0.07 - out, 0.06],
                               atol=1e-12)
    # Z pointing down, in O and in the world; Y along the handle, X toward the door
    oMg = task.grasp_frame.to_se3()
    np.testing.assert_allclose(oMg.rotation[:, 2], [0, 0, -1], atol=1e-12)
    wMg = model.world_M_object() * oMg
    np.testing.assert_allclose(wMg.rotation[:, 2], [0, 0, -1], atol=1e-5)
    np.testing.assert_allclose(oMg.rotation[:, 1], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(oMg.rotation[:, 0], [0, 1, 0], atol=1e-12)
    # pushing down along Z_G at the grasp frame; 15 N cap (000 §VI)
    np.testing.assert_allclose(task.direction, [0, 0, -1], atol=1e-12)
    assert task.v_ref[:3] == pytest.approx([0, 0, 0.03]) and task.v_ref[3:] == [0, 0, 0]
    assert task.limits['force_cap_N'] == 15.0
    assert task.Sc == [1, 1, 1, 1, 0, 1]
    # the pre-grasp is 0.10 m over the handle (000 §VI: "a point over the handle")
    assert task.approach == '-Z_G' and task.pregrasp_offset_m == 0.10
    np.testing.assert_allclose(task.pregrasp_frame.xyz, [0.32 - along, -0.07 - out, 0.16],
                               atol=1e-12)
    np.testing.assert_allclose(task.pregrasp_frame.R, task.grasp_frame.R)
    # the adapted posture and its EMH
    adaptor = load_hand(hand)
    assert task.hand_posture == adaptor.posture_name('hook_power')
    assert task.hand_joint_targets == adaptor.joint_targets('hook_power')
    assert task.hand_frame.to_se3().isApprox(adaptor.eMh('hook_power'), 1e-12)


def test_the_sense_of_the_door_handle_comes_from_its_range(config_dir):
    model = load_object_model(config_dir / 'objects' / 'office_door.yaml')
    derived = _plan(model, 'handle', 'turn')           # no sense given: range [-0.8, 0]
    given = _plan(model, 'handle', 'turn', sense='-')
    assert derived.to_dict() | {'notes': []} == given.to_dict() | {'notes': []}
    assert derived.sense_known and any('upper limit' in n for n in derived.notes)


# --- barrett4: 000 §IV-B's three cases -----------------------------------------------------------
def test_barrett4_case1_drawer_hook_power_on_the_top_face():
    task = _plan(drawer_with_pull(True), 'pull', 'push', planner='barrett4')
    assert task.preshape == 'hook_power'
    # the face perpendicular to t most upward: the top face, approached downward; X_G
    # toward the drawer (the hook fingers wrap behind the bar)
    assert_frame(task.grasp_frame, (0, -0.2875, 0.0075), Y, X, -Z)
    # pulling out (-y in O) is along -X_G: v in G is [-v, 0, 0]
    np.testing.assert_allclose(task.v_ref[:3], [-0.03, 0, 0], atol=1e-12)
    assert any('case 1' in n for n in task.notes)


def test_barrett4_case1_without_gap_is_precision_at_the_centre():
    task = _plan(drawer_with_pull(False), 'pull', 'push', planner='barrett4')
    assert task.preshape == 'cylindrical_precision'
    assert_frame(task.grasp_frame, (0, -0.2625, 0), Z, X, Y)


def test_barrett4_case2_and_case3_sliding_door():
    known = _plan(sliding_door(), 'strip', 'push', planner='barrett4')
    assert known.preshape == 'hook_precision'
    assert_frame(known.grasp_frame, (-0.37, -0.201, 0), Y, Z, X)
    unknown = _plan(sliding_door(), 'strip', 'push', sense_unknown=True, planner='barrett4')
    assert unknown.preshape == 'cylindrical_precision'
    np.testing.assert_allclose(unknown.grasp_frame.xyz, [-0.36, -0.201, 0], atol=1e-12)
    assert any('case 3' in n for n in unknown.notes)
    gap_known = _plan(door_with_handle(True), 'handle', 'turn', planner='barrett4')
    assert gap_known.preshape == 'hook_power' and any('case 2' in n for n in gap_known.notes)
    gap_unknown = _plan(door_with_handle(True), 'handle', 'turn', sense_unknown=True,
                        planner='barrett4')
    assert gap_unknown.preshape == 'cylindrical_power'


def test_barrett4_refuses_what_000_does_not_plan():
    with pytest.raises(PlanningError, match='barrett4.*knob turn'):
        _plan(panel(), 'knob', 'turn', planner='barrett4')
    with pytest.raises(PlanningError, match='barrett4.*liftable lift'):
        _plan(box((0.05, 0.05, 0.05)), 'box', 'lift', planner='barrett4')


# --- task frames ---------------------------------------------------------------------------------
def test_grasp_frame_placement_puts_T_on_G_and_v_along_the_task_direction():
    for model, part, action in [(door_with_handle(), 'handle', 'turn'),
                                (drawer_with_pull(), 'pull', 'push'),
                                (drawer_with_pull(False), 'pull', 'push'),
                                (sliding_door(), 'strip', 'push'),
                                (box((0.2, 0.08, 0.12)), 'box', 'lift')]:
        task = _plan(model, part, action)
        assert task.task_frame == task.grasp_frame and task.task_frame_placement == 'grasp_frame'
        v_O = _R(task.task_frame) @ np.array(task.v_ref[:3])
        speed = 0.05 if action == 'lift' else 0.03
        np.testing.assert_allclose(v_O, speed * np.array(task.direction), atol=1e-12)
        assert task.v_ref[3:] == [0, 0, 0] and task.f_ref == [0] * 6 and task.Sf == [0] * 6


def test_drawer_pull_with_cylindrical_precision_is_negative_z_velocity():
    # 001 §6.2.1-6.2.2: "the task velocity is set to a negative value along Z"
    task = _plan(drawer_with_pull(False), 'pull', 'push')
    assert task.v_ref == pytest.approx([0, 0, -0.03, 0, 0, 0])


def _in_T(task, point_O):
    return task.task_frame.to_se3().actInv(np.asarray(point_O, dtype=float))


def test_joint_axis_placement_for_a_revolute_joint(config_dir):
    model = load_object_model(config_dir / 'objects' / 'office_door.yaml')
    task = _plan(model, 'handle', 'turn', task_frame='joint_axis')
    point, axis = geo.joint_axis(model, 'handle')
    R = _R(task.task_frame)
    # origin on the axis, Z_T = the axis in the task sense (-: turning down), X_T toward G
    origin = np.array(task.task_frame.xyz)
    assert np.linalg.norm(np.cross(origin - point, axis)) < 1e-12
    np.testing.assert_allclose(R[:, 2], -axis, atol=1e-12)
    g_in_T = _in_T(task, task.grasp_frame.xyz)
    np.testing.assert_allclose(g_in_T[1:], [0, 0], atol=1e-12)
    assert g_in_T[0] > 0
    assert np.allclose(R.T @ R, np.eye(3)) and np.linalg.det(R) > 0
    # the task DOF is +wz; turning by +wz about Z_T moves G down, as the grasp plan says
    assert task.v_ref == pytest.approx([0, 0, 0, 0, 0, 0.3])
    g_moved = pin.exp6(pin.Motion(np.array(task.v_ref))).act(g_in_T)
    g_moved_O = task.task_frame.to_se3().act(g_moved)
    assert g_moved_O[2] < task.grasp_frame.xyz[2]
    assert task.limits['travel'] == 0.8 and task.limits['travel_joint'] == 0.8
    # the grasp itself is unchanged by the placement
    assert task.grasp_frame == _plan(model, 'handle', 'turn').grasp_frame


def test_joint_axis_placement_for_a_prismatic_joint_and_a_door_hinge(config_dir):
    task = _plan(drawer_with_pull(), 'pull', 'push', task_frame='joint_axis')
    R = _R(task.task_frame)
    np.testing.assert_allclose(R[:, 2], [0, -1, 0], atol=1e-12)        # out of the carcass
    assert task.v_ref == pytest.approx([0, 0, 0.03, 0, 0, 0])
    g_in_T = _in_T(task, task.grasp_frame.xyz)
    np.testing.assert_allclose(g_in_T[:2], [0, 0], atol=1e-12)          # G on the axis line
    door = load_object_model(config_dir / 'objects' / 'office_door.yaml')
    push = _plan(door, 'handle', 'push', task_frame='joint_axis')
    np.testing.assert_allclose(push.task_frame.xyz, [-0.45, 0, 0.05], atol=1e-12)
    np.testing.assert_allclose(_R(push.task_frame)[:, 2], [0, 0, 1], atol=1e-12)
    assert push.v_ref == pytest.approx([0, 0, 0, 0, 0, 0.3])


def test_joint_axis_placement_needs_a_joint():
    with pytest.raises(PlanningError, match="joint_axis needs a joint.*'box'"):
        _plan(box((0.05, 0.05, 0.05)), 'box', 'lift', task_frame='joint_axis')


def test_knob_turn_is_a_rotation_about_its_axis():
    task = _plan(panel(), 'knob', 'turn')
    w_O = _R(task.task_frame) @ np.array(task.v_ref[3:])
    np.testing.assert_allclose(w_O, [0, -0.3, 0], atol=1e-12)            # + about -y
    assert task.v_ref[:3] == [0, 0, 0]
    assert task.limits['travel'] == pytest.approx(4.71)
    np.testing.assert_allclose(task.direction, [0, -1, 0])


# --- force reference --------------------------------------------------------------------------
@pytest.mark.parametrize('part', ['flush', 'mushroom'])
@pytest.mark.parametrize('placement', ['grasp_frame', 'joint_axis'])
def test_button_push_gets_a_force_reference_along_z(part, placement):
    task = _plan(panel(), part, 'push', task_frame=placement)
    assert task.Sf == [0, 0, 1, 0, 0, 0]
    assert task.f_ref[2] > 0 and task.f_ref[:2] == [0, 0] and task.f_ref[3:] == [0, 0, 0]
    assert task.v_ref == [0.0] * 6
    # +Z_T points into the panel, the way the button is pressed
    np.testing.assert_allclose(_R(task.task_frame)[:, 2], [0, 1, 0], atol=1e-12)
    assert task.limits['travel_joint'] == pytest.approx(0.005 if part == 'flush' else 0.008)


def test_planner_params_set_references_and_limits():
    params = PlannerParams(button_force_N=8.0, force_cap_N=20.0, pregrasp_offset_m=0.05,
                           linear_speed=0.01)
    model = panel()
    task = plan(model, TaskRequest(object='panel', part='flush', action='push'), params=params)
    assert task.f_ref[2] == 8.0 and task.limits['force_cap_N'] == 20.0
    assert task.pregrasp_offset_m == 0.05
    np.testing.assert_allclose(np.subtract(task.grasp_frame.xyz, task.pregrasp_frame.xyz),
                               [0, 0.05, 0], atol=1e-12)
    slide = plan(model, TaskRequest(object='panel', part='slider', action='move'),
                 params=params)
    assert slide.v_ref[2] == 0.01


# --- task direction precedence -----------------------------------------------------------------
def test_direction_beats_sense_beats_the_joint():
    model = sliding_door()
    by_joint = _plan(model, 'strip', 'push')                        # range [0, 0.36]: +x
    np.testing.assert_allclose(by_joint.direction, [1, 0, 0])
    with pytest.raises(PlanningError, match=r"cannot move in the - sense \(range \[0, 0.36\]\)"):
        _plan(model, 'strip', 'push', sense='-')
    # closing a closed door: the request overrides the model, with a note
    against = _plan(model, 'strip', 'push', direction=[-1, 0, 0])
    np.testing.assert_allclose(against.direction, [-1, 0, 0])
    assert any('out of its range [0, 0.36]' in n for n in against.notes)
    # a request direction wins over the joint: the face opposed to -x is the +x face
    half_open = sliding_door((-0.2, 0.36))
    assert not _plan(half_open, 'strip', 'push').sense_known
    closing = _plan(half_open, 'strip', 'push', direction=[-2, 0, 0])
    np.testing.assert_allclose(closing.direction, [-1, 0, 0])
    assert closing.sense_known and closing.preshape == 'hook_precision'
    np.testing.assert_allclose(closing.grasp_frame.xyz, [-0.35, -0.201, 0], atol=1e-12)
    assert closing.limits['travel_joint'] == pytest.approx(0.2)
    free = drawer_with_pull(True, (-0.1, 0.3))                      # zero inside the range
    assert not _plan(free, 'pull', 'push').sense_known
    pushed = _plan(free, 'pull', 'push', sense='-')                  # in: +y in O
    np.testing.assert_allclose(pushed.direction, [0, 1, 0])
    assert pushed.sense_known and pushed.preshape == 'hook_power'
    assert pushed.limits['travel_joint'] == pytest.approx(0.1)
    # the hook now sits on the pull's front face, pushing into the drawer
    np.testing.assert_allclose(pushed.grasp_frame.xyz, [0, -0.295, 0], atol=1e-12)


def test_sense_unknown_keeps_only_the_axis():
    task = _plan(drawer_with_pull(True), 'pull', 'push', sense_unknown=True)
    assert not task.sense_known and task.preshape == 'cylindrical_power'
    np.testing.assert_allclose(np.abs(task.direction), [0, 1, 0])
    assert task.limits['travel_joint'] == pytest.approx(0.3)
    with pytest.raises(PlanningError, match='contradict'):
        _plan(drawer_with_pull(True), 'pull', 'push', sense='+', sense_unknown=True)


def test_sense_needs_a_joint_and_a_fixed_handle_needs_a_direction():
    model = object_model_from_dict({'name': 'rail', 'parts': [
        {'name': 'wall', 'size': [1, 0.1, 1]},
        {'name': 'bar', 'parent': 'wall', 'size': [0.3, 0.02, 0.02],
         'pose': {'xyz': [0, -0.1, 0]}}]})
    with pytest.raises(PlanningError, match='no jointed ancestor.*give a direction'):
        _plan(model, 'bar', 'push')
    with pytest.raises(PlanningError, match='needs a joint to refer to'):
        _plan(model, 'bar', 'push', sense='+')
    task = _plan(model, 'bar', 'push', direction=[0, 0, 1])          # push it up
    assert task.preshape == 'hook_power' and task.sense_known
    np.testing.assert_allclose(task.grasp_frame.xyz, [0, -0.1, -0.01], atol=1e-12)
    assert task.limits['travel'] == pytest.approx(0.30)


def test_door_handle_push_without_a_door_model_uses_the_face_normal():
    # 001 §5.4.2: only the handle recognised, nothing known of the door's kinematics
    model = object_model_from_dict({'name': 'h', 'parts': [
        {'name': 'door', 'size': [0.9, 0.04, 2.0]},
        {'name': 'handle', 'parent': 'door', 'size': [0.12, 0.02, 0.02],
         'pose': {'xyz': [0.32, -0.07, 0.05]},
         'joint': {'type': 'revolute', 'axis': [0, 1, 0], 'origin': [0.05, 0, 0],
                   'range': [-0.8, 0]}}]})
    task = _plan(model, 'handle', 'push')
    assert not task.sense_known and task.preshape == 'cylindrical_power'
    np.testing.assert_allclose(task.direction, [0, 1, 0])
    pull = _plan(model, 'handle', 'push', direction=[0, -1, 0])
    assert pull.preshape == 'hook_power'
    np.testing.assert_allclose(pull.grasp_frame.xyz, [0.32, -0.06, 0.05], atol=1e-12)


def test_a_perpendicular_direction_leaves_the_joint_sense_open(config_dir):
    model = load_object_model(config_dir / 'objects' / 'office_door.yaml')
    task = _plan(model, 'handle', 'turn', direction=[-1, 0, 0])
    assert task.sense_known and task.limits['travel_joint'] == 0.8
    assert any('perpendicular to the motion' in n for n in task.notes)


# --- pre-grasp -----------------------------------------------------------------------------------
def _assert_pregrasp_free(model, task):
    start, end = np.array(task.grasp_frame.xyz), np.array(task.pregrasp_frame.xyz)
    assert math.isclose(np.linalg.norm(end - start), task.pregrasp_offset_m)
    assert geo.segment_hits(model, start, end, exclude=(task.part,)) == []


def test_hook_behind_a_pull_handle_approaches_from_a_free_side_above():
    model = drawer_with_pull(True)
    task = _plan(model, 'pull', 'push')
    assert task.preshape == 'hook_power'
    # -Z_G (= +y) runs into the drawer: the pre-grasp goes 0.10 m up (+X_G is world up)
    assert task.approach == '+X_G'
    np.testing.assert_allclose(task.pregrasp_frame.xyz, [0, -0.28, 0.10], atol=1e-12)
    np.testing.assert_allclose(task.pregrasp_frame.R, task.grasp_frame.R)
    assert any('+X_G' in n and 'drawer' in n for n in task.notes)
    _assert_pregrasp_free(model, task)


def test_approach_sides_skip_blocked_and_shadowed_sides():
    # a vertical 0.24 m bar pull: up/down along the bar stay in its shadow, and a wall
    # above the bar blocks nothing sideways: the pre-grasp goes sideways, to +X_G or -X_G
    model = object_model_from_dict({'name': 'tall', 'parts': [
        {'name': 'carcass', 'size': [0.6, 0.45, 0.9]},
        {'name': 'door', 'parent': 'carcass', 'size': [0.5, 0.02, 0.8],
         'pose': {'xyz': [0, -0.235, 0]},
         'joint': {'type': 'prismatic', 'axis': [0, -1, 0], 'range': [0, 0.3]}},
        {'name': 'bar', 'parent': 'door', 'size': [0.015, 0.015, 0.24],
         'pose': {'xyz': [0.1, -0.0525, 0]}},
        {'name': 'stop', 'parent': 'door', 'size': [0.03, 0.04, 0.03],
         'pose': {'xyz': [0.06, -0.03, 0]}}]})
    task = _plan(model, 'bar', 'push')
    R = _R(task.grasp_frame)
    side = {'+X_G': R[:, 0], '-X_G': -R[:, 0], '+Y_G': R[:, 1], '-Y_G': -R[:, 1]}
    assert task.approach in side
    u = side[task.approach]
    assert abs(u[2]) < 1e-9                      # not along the bar
    assert u[0] > 0                              # away from the stop at x = 0.06
    _assert_pregrasp_free(model, task)


def test_no_free_pre_grasp_side_is_an_error():
    walls = [{'name': f'wall{i}', 'parent': 'drawer', 'size': list(s),
              'pose': {'xyz': list(p)}} for i, (s, p) in enumerate([
                  ((0.3, 0.06, 0.01), (0, -0.04, 0.05)), ((0.3, 0.06, 0.01), (0, -0.04, -0.05)),
                  ((0.01, 0.06, 0.1), (0.085, -0.04, 0)),
                  ((0.01, 0.06, 0.1), (-0.085, -0.04, 0))])]
    data = drawer_with_pull(True).to_dict()
    data['parts'] += walls
    model = object_model_from_dict(data)
    with pytest.raises(PlanningError, match='no free pre-grasp side.*drawer'):
        _plan(model, 'pull', 'push')


def test_furniture_plans_have_free_pre_grasps(config_dir):
    for name in ('office_door', 'sliding_cabinet', 'chest_of_drawers', 'control_panel',
                 'small_box', 'large_box'):
        model = load_object_model(config_dir / 'objects' / f'{name}.yaml')
        for part in model.part_names:
            for action in ACTIONS[_plan_class(model, part)]:
                if (name, part) in BARRETT_CANNOT:
                    continue
                task = _plan(model, part, action, hand='barrett')
                _assert_pregrasp_free(model, task)
                R = _R(task.grasp_frame)
                assert np.allclose(R.T @ R, np.eye(3), atol=1e-12) and np.linalg.det(R) > 0


def _plan_class(model, part):
    return classify(model, part)


# (object, part) -> (action, ideal preshape, direction, Barrett posture). The posture is the
# first of config/hands/barrett.yaml's adaptor alternatives that fits (changed with the
# pull hook and the lateral stand-ins: the drawer bars are pulled by the pull hook, the
# 40 mm mushroom cap and knob are pushed by the f3 tip instead of enclosed; the low pull
# with no gap is pinched by the straight fingertips, a precision grasp with a positive
# opening, before the crossed-tip cylindrical precision posture).
FURNITURE = {
    ('sliding_cabinet', 'handle_left'): ('push', 'hook_precision', [1, 0, 0], 'hook_precision'),
    ('sliding_cabinet', 'handle_right'): ('push', 'hook_precision', [-1, 0, 0],
                                          'hook_precision'),
    ('chest_of_drawers', 'handle_top'): ('push', 'hook_power', [0, -1, 0], 'pull_hook'),
    ('chest_of_drawers', 'handle_middle'): ('push', 'hook_power', [0, -1, 0], 'pull_hook'),
    ('chest_of_drawers', 'handle_bottom'): ('push', 'cylindrical_precision', [0, -1, 0],
                                            'tip_pinch'),
    ('control_panel', 'flush_button'): ('push', 'one_finger_frontal', [0, 1, 0],
                                        'one_finger_frontal'),
    ('control_panel', 'mushroom_button'): ('push', 'lateral', [0, 1, 0], 'one_finger_frontal'),
    ('control_panel', 'knob'): ('turn', 'lateral', [0, -1, 0], 'one_finger_frontal'),
    ('control_panel', 'slider'): ('move', 'one_finger_precision', [1, 0, 0],
                                  'one_finger_precision'),
    ('office_door', 'handle'): ('turn', 'hook_power', [0, 0, -1], 'hook_power'),
    ('small_box', 'box'): ('lift', 'cylindrical_precision', [0, 0, 1], 'lift_precision'),
    ('large_box', 'box'): ('lift', 'cylindrical_power', [0, 0, 1], 'lift_power'),
}
# Grasps the emulated Barrett hand cannot make (the planner rejects them).
# (The 5 cm and 8 cm liftable boxes were here until the proximal joints could open outward:
# lifts now have their own postures, barrett.yaml action_adaptor.) A 15 cm box is wider
# than even the lift postures open.
BARRETT_CANNOT = {('wide_box', 'box'): ('lift', r'cylindrical_power grasp: posture '
                                                r"'lift_power': the part is 150 mm wide "
                                                r'along X_G, wider than its 100 mm opening')}
WIDE_BOX = {'name': 'wide_box', 'pose': {'xyz': [0.55, 0.0, 0.0]},
            'parts': [{'name': 'box', 'size': [0.15, 0.15, 0.12],
                       'pose': {'xyz': [0, 0, 0.835]}, 'dynamics': {'mass': 0.5}}]}


@pytest.mark.parametrize('name, part', sorted(FURNITURE))
def test_furniture_plans_as_intended(config_dir, name, part):
    action, preshape, direction, posture = FURNITURE[(name, part)]
    model = load_object_model(config_dir / 'objects' / f'{name}.yaml')
    task = _plan(model, part, action, hand='barrett')
    assert task.preshape == preshape
    np.testing.assert_allclose(task.direction, direction, atol=1e-12)
    assert task.sense_known
    assert task.hand_posture == posture


@pytest.mark.parametrize('name, part', sorted(BARRETT_CANNOT))
def test_grasps_the_hand_cannot_make_are_rejected_with_the_reason(config_dir, name, part):
    action, reason = BARRETT_CANNOT[(name, part)]
    model = object_model_from_dict(WIDE_BOX, '<wide box>')
    with pytest.raises(PlanningError, match=reason):
        _plan(model, part, action, hand='barrett')
    _plan(model, part, action, hand='ideal')          # the ideal hand has no such limit


def test_drawer_pull_uses_the_pull_hook_behind_the_bar(config_dir):
    """The bar's far face faces the drawer: the palm push cannot reach it, the pull hook
    can (35 mm gap >= its 25 mm); G on the far face, Z_G the pull, pre-grasp above."""
    model = load_object_model(config_dir / 'objects' / 'chest_of_drawers.yaml')
    task = _plan(model, 'handle_top', 'push', sense='+', hand='barrett')
    assert task.hand_posture == 'pull_hook'
    assert any("'hook_power' passed over" in n and 'cannot reach behind' in n
               for n in task.notes)
    np.testing.assert_allclose(task.grasp_frame.xyz, [0.0, -0.28, 0.29], atol=1e-9)
    np.testing.assert_allclose(_R(task.grasp_frame)[:, 2], [0, -1, 0], atol=1e-9)
    assert task.approach == '+X_G'


def test_knob_turn_is_a_press_and_twist_with_the_barrett(config_dir):
    """The 40 mm knob does not fit the 33 mm opening; a tip press turns it by friction:
    G on the front face, f* along Z_G with Sf on it, v* about Z_G, one grasp's turn."""
    model = load_object_model(config_dir / 'objects' / 'control_panel.yaml')
    task = _plan(model, 'knob', 'turn', sense='+', hand='barrett')
    assert task.hand_posture == 'one_finger_frontal'
    np.testing.assert_allclose(task.grasp_frame.xyz, [0.10, -0.05, 0.06], atol=1e-9)
    assert task.Sf == [0, 0, 1, 0, 0, 0] and task.f_ref[2] > 0
    assert task.v_ref[5] != 0 and task.limits['travel'] == pytest.approx(1.5708)
    ideal = _plan(model, 'knob', 'turn', sense='+', hand='ideal')
    assert ideal.Sf == [0] * 6 and ideal.limits['travel'] == pytest.approx(4.71)


# --- errors --------------------------------------------------------------------------------------
def test_unknown_part_names_object_part_action_and_the_parts(config_dir):
    model = load_object_model(config_dir / 'objects' / 'office_door.yaml')
    with pytest.raises(PlanningError) as err:
        _plan(model, 'knob', 'turn')
    assert str(err.value) == ("office_door: no part 'knob' for action 'turn' "
                              "(parts: door, handle)")


def test_action_the_class_does_not_allow(config_dir):
    model = load_object_model(config_dir / 'objects' / 'office_door.yaml')
    with pytest.raises(PlanningError) as err:
        _plan(model, 'door', 'turn')
    message = str(err.value)
    assert message.startswith("office_door/door: action 'turn': class 'door' has no actions")
    assert "allow 'turn': handle (door_handle)" in message
    panel_model = panel()
    with pytest.raises(PlanningError, match=r"panel/knob: action 'push': class 'knob' allows "
                                            r"only turn.*flush \(button\), mushroom \(button\)"):
        _plan(panel_model, 'knob', 'push')
    with pytest.raises(PlanningError, match=r"unknown action \(known actions: turn, push, move, "
                                            r"lift, open, close; part 'knob' is a knob, "
                                            r"which allows: turn"):
        _plan(panel_model, 'knob', 'twist')


def test_other_bad_requests():
    model = door_with_handle()
    with pytest.raises(PlanningError, match="for object 'chest' but the model is 'door'"):
        plan(model, TaskRequest(object='chest', part='handle', action='turn'))
    with pytest.raises(PlanningError, match="unknown planner 'fast'"):
        _plan(model, 'handle', 'turn', planner='fast')
    with pytest.raises(RecordError, match='direction: must be non-zero'):
        _plan(model, 'handle', 'turn', direction=[0, 0, 0])
    with pytest.raises(RecordError, match='hand'):
        _plan(model, 'handle', 'turn', hand='robotiq')
    with pytest.raises(PlanningError, match='needs a revolute joint'):
        _plan(object_model_from_dict({'name': 'd', 'parts': [
            {'name': 'door', 'size': [0.9, 0.04, 2.0]},
            {'name': 'handle', 'parent': 'door', 'size': [0.12, 0.02, 0.02],
             'class': 'door_handle', 'pose': {'xyz': [0.3, -0.07, 0]},
             'joint': {'type': 'prismatic', 'axis': [0, 1, 0]}}]}), 'handle', 'turn')
    with pytest.raises(PlanningError, match='a liftable has none'):
        _plan(box((0.05, 0.05, 0.05)), 'box', 'lift', sense='+')
    assert isinstance(PlanningError('x'), ValueError)


# --- properties ---------------------------------------------------------------------------------
def test_plans_are_deterministic_and_round_trip(config_dir):
    model = load_object_model(config_dir / 'objects' / 'chest_of_drawers.yaml')
    request = TaskRequest(object='chest_of_drawers', part='handle_top', action='push',
                          request_id='r1')
    first, second = plan(model, request), plan(model, request)
    assert first.to_json() == second.to_json()
    again = PhysicalInteractionTask.from_json(first.to_json())
    assert again == first and again.request_id == 'r1'
    fresh = load_object_model(config_dir / 'objects' / 'chest_of_drawers.yaml')
    assert plan(fresh, request).to_json() == first.to_json()     # cache-independent


def test_planning_the_door_is_fast(config_dir):
    model = load_object_model(config_dir / 'objects' / 'office_door.yaml')
    request = TaskRequest(object='office_door', part='handle', action='turn', sense='-')
    plan(model, request)
    times = []
    for _ in range(200):
        t0 = time.perf_counter()
        plan(model, request)
        times.append(time.perf_counter() - t0)
    # target well under 0.1 ms (bench/plan_bench.py); loose here for a shared machine
    assert statistics.median(times) < 1e-3


@pytest.mark.parametrize('handle_y, shift', [
    (-0.07, 0.025),    # 4 cm gap: the palm edge 5 mm off the door -> 30 mm, G 25 mm out
    (-0.09, 0.005),    # 6 cm gap: the edge 25 mm off -> 30 mm, G 5 mm out
    (-0.055, 0.035),   # 2.5 cm gap: 30 mm is out of reach, G goes as far as the handle
])                     # stays under the palm (45 - 10 mm), the edge 25 mm off the door
def test_a_palm_push_keeps_the_palm_off_the_parent_face(handle_y, shift):
    """contact_patch (barrett hook_power: the 9 x 9 cm palm, H on its centre): G slides
    out along the support normal, within the palm, until the palm's edge is
    PATCH_CLEARANCE_M (30 mm) off the door face at y = -0.02."""
    task = _plan(door_with_handle(handle_y=handle_y), 'handle', 'turn', sense='-',
                 hand='barrett')
    assert task.hand_posture == 'hook_power'
    # (and 15 mm along the lever: test_a_palm_push_on_a_lever_pushes_near_its_free_end)
    np.testing.assert_allclose(task.grasp_frame.xyz, [0.305, handle_y - shift, 0.06],
                               atol=1e-12)
    assert any('pushing face' in n for n in task.notes) == (shift > 0)
    palm_edge = handle_y - shift + 0.045
    assert -0.02 - palm_edge == pytest.approx(min(0.03, 0.035 + (-0.02 - handle_y) - 0.045))


@pytest.mark.parametrize('length, along', [
    (0.12, 0.015),     # pivot 5 cm from the centre: the palm's outer edge at the free end
    (0.08, 0.0),       # a lever shorter than the palm's half width past G: G stays
])
def test_a_palm_push_on_a_lever_pushes_near_its_free_end(length, along):
    """A translating palm meets a turning lever with its edge nearest the pivot: G slides
    along the lever, away from the pivot, until the palm's outer edge (45 mm from H) is
    at the lever's free end, on the pushed face (z unchanged), and the arc to travel is
    measured at the new G."""
    model = door_with_handle()
    handle = model.part('handle')
    model = object_model_from_dict({**model.to_dict(), 'parts': [
        p if p['name'] != 'handle' else {**p, 'size': [length, 0.02, 0.02]}
        for p in model.to_dict()['parts']]}) if length != handle.size[0] else model
    task = _plan(model, 'handle', 'turn', sense='-', hand='barrett')
    assert task.hand_posture == 'hook_power'
    np.testing.assert_allclose(task.grasp_frame.xyz, [0.32 - along, -0.095, 0.06],
                               atol=1e-12)
    assert any('along the lever' in n for n in task.notes) == (along > 0)
    r = np.hypot(0.05 + along, 0.01)                 # pivot (0.37, *, 0.05) in O
    assert task.limits['travel'] == pytest.approx(0.8 * r)
    # the palm holds nothing on the lever: no lateral compliance (TaskController)
    assert task.limits['lateral_compliance'] == 0.0


def test_only_a_palm_on_a_lever_drops_the_lateral_compliance(config_dir):
    """The door pushed open by its handle (door_open's second step, the handle fixed to
    the door for that motion) and a hook on a drawer keep it."""
    door = load_object_model(config_dir / 'objects' / 'office_door.yaml')
    turn = _plan(door, 'handle', 'turn', sense='-', hand='barrett')
    assert turn.limits.get('lateral_compliance') == 0.0
    push = _plan(door, 'door', 'open', hand='barrett', travel=0.4)
    assert push.part == 'handle' and push.hand_posture == 'hook_power'
    assert 'lateral_compliance' not in push.limits
    chest = load_object_model(config_dir / 'objects' / 'chest_of_drawers.yaml')
    pull = _plan(chest, 'handle_top', 'push', sense='+', hand='barrett', travel=0.25)
    assert 'lateral_compliance' not in pull.limits


def test_a_pinch_at_the_parent_face_asks_for_the_guarded_overtravel(config_dir):
    """The tip pinch of the sliding door's 12 mm strip (no gap) ends with the fingertips
    3 mm off the door face: the plan says so (limits.tips_at_parent_face), so the grasp
    controller goes on until they touch the door. A grasp of a free-standing box has no
    parent face: no such limit."""
    cabinet = load_object_model(config_dir / 'objects' / 'sliding_cabinet.yaml')
    pinch = _plan(cabinet, 'handle_left', 'push', sense_unknown=True, hand='barrett')
    assert pinch.hand_posture == 'tip_pinch'
    assert pinch.limits.get('tips_at_parent_face') == 1.0
    lift = _plan(box((0.05, 0.05, 0.05)), 'box', 'lift', hand='barrett')
    assert 'tips_at_parent_face' not in lift.limits


def test_a_lift_is_straight_and_holds_the_hanging_part_stiffly(config_dir):
    """A lift: its travel is a displacement (straight_travel), and neither the torque nor
    the lateral force of the part hanging in the grasp is yielded to; a sliding door's
    pinch (prismatic) is straight too, and keeps its lateral compliance."""
    lift = _plan(box((0.05, 0.05, 0.05)), 'box', 'lift', hand='barrett')
    assert lift.limits['straight_travel'] == 1.0
    assert lift.limits['rotational_compliance'] == 0.0
    assert lift.limits['lateral_compliance'] == 0.0
    assert lift.limits['yield_while_closing'] == 1.0      # not pressed into its support
    door = load_object_model(config_dir / 'objects' / 'sliding_cabinet.yaml')
    push = _plan(door, 'handle_left', 'push', sense_unknown=True, hand='barrett')
    assert push.limits['straight_travel'] == 1.0          # a prismatic door
    assert 'lateral_compliance' not in push.limits
    assert 'yield_while_closing' not in push.limits       # its tips must reach the face
    assert 'parent_face_probe_m' not in push.limits       # (a pinch: its overtravel finds it)


def test_a_side_push_beside_a_parent_face_feels_for_it_and_nothing_else_does(config_dir):
    """The sliding door's side push: its fingertip is planned 3 mm off the door face, whose
    depth a 5 degree yaw moves 31 mm at the strip; the plan tells the grasp controller to
    feel for it (GraspController._start_probe) and the clearance to keep."""
    door = load_object_model(config_dir / 'objects' / 'sliding_cabinet.yaml')
    request = TaskRequest(object=door.name, part='handle_left', action='push', sense='+',
                          hand='barrett')
    plans = {p.hand_posture: p for p in plan_alternatives(door, request)}
    side = plans['side_push']
    assert side.limits['parent_face_probe_m'] == pytest.approx(0.06)
    assert side.limits['tip_clearance_m'] == pytest.approx(0.003)
    assert all('parent_face_probe_m' not in p.limits for name, p in plans.items()
               if name not in ('side_push', 'side_push_low'))


# --- object actions: open / close (DESIGN.md, Object tasks) ---------------------------------
def test_open_a_door_pushes_its_handle_away_from_the_closed_stop():
    for part in ('door', 'handle'):        # on the door, or on its handle: the same plan
        task = _plan(door_with_handle(), part, 'open')
        assert (task.part, task.action, task.part_class) == ('handle', 'push', 'door_handle')
        assert task.sense_known
        # + of the hinge: the handle side moves along +y of O (the door's -y face pushed)
        np.testing.assert_allclose(task.direction, [0, 1, 0], atol=1e-9)
        assert 'away from the closed stop at 0' in task.notes[-1]
    with pytest.raises(PlanningError, match=r"joint of 'door' cannot move in the - sense"):
        _plan(door_with_handle(), 'door', 'close')     # it is closed: at its stop


def test_open_a_drawer_pulls_it_out_of_its_face_wherever_it_rests_in_its_range():
    for drawer_range in ((0.0, 0.3), (-0.1, 0.2)):     # closed at 0, or 0 mid-range
        task = _plan(drawer_with_pull(drawer_range=drawer_range), 'drawer', 'open')
        assert (task.part, task.action) == ('pull', 'push')
        np.testing.assert_allclose(task.direction, [0, -1, 0], atol=1e-9)   # out, to -y
        assert 'out of its parent' in task.notes[-1]
    closing = _plan(drawer_with_pull(drawer_range=(-0.1, 0.2)), 'pull', 'close')
    np.testing.assert_allclose(closing.direction, [0, 1, 0], atol=1e-9)


def test_open_a_sliding_door_follows_its_range_or_leaves_the_sense_unknown():
    task = _plan(sliding_door(), 'door', 'open')
    assert task.part == 'strip' and task.sense_known
    np.testing.assert_allclose(task.direction, [1, 0, 0], atol=1e-9)
    free = _plan(sliding_door(door_range=(-0.2, 0.2)), 'door', 'open')   # 0 mid-range
    assert not free.sense_known and 'sense unknown' in free.notes[-1]


def test_open_without_a_moving_part_or_a_handle_is_refused_with_the_reason():
    with pytest.raises(PlanningError, match=r"'carcass' nor any part above it has a moving"):
        _plan(drawer_with_pull(), 'carcass', 'open')
    with pytest.raises(PlanningError, match=r"'knob' has no handle to grasp"):
        _plan(panel(), 'knob', 'open')
