"""physint_ros.viz.markers and .diagnostics as plain data (issue 13), and their message
conversion (physint_ros.nodes.viz), without a graph."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from physint_ros.core.planner import plan as make_plan
from physint_ros.core.scenario import load_scenario
from physint_ros.core.se3 import se3_from_xyz_rpy
from physint_ros.viz import diagnostics as diag
from physint_ros.viz import markers


@pytest.fixture(scope='module')
def door():
    scenario = load_scenario('door_handle_turn')
    model = scenario.object('office_door').model
    return model, make_plan(model, scenario.steps()[0])


def _by_key(specs):
    return {(s.ns, s.id): s for s in specs}


def test_boxes_sit_at_the_believed_part_poses_with_the_part_sizes(door):
    model, _ = door
    believed = model.with_world_pose(se3_from_xyz_rpy([0.8, 0.05, 0.01], [0.0, 0.0, 3.0]))
    specs = markers.box_markers([believed], highlight=('office_door', 'handle'))
    assert [(s.ns, s.id, s.kind) for s in specs] == \
        [('objects/office_door', i, 'cube') for i in range(len(model))]
    for spec, part in zip(specs, believed):
        world_M_part = believed.world_M_object() * believed.object_M_part(part.name)
        assert np.allclose(spec.position, world_M_part.translation)
        q = pin.Quaternion(spec.orientation[3], *spec.orientation[:3])
        assert np.allclose(q.toRotationMatrix(), world_M_part.rotation)
        assert np.allclose(spec.scale, part.size)
        assert spec.frame_id == 'world'
    colors = {s.id: s.color for s in specs}
    handle = believed.part_names.index('handle')
    assert colors[handle] == markers.TARGET_PART_RGBA
    assert all(c == markers.BOX_RGBA for i, c in colors.items() if i != handle)


def test_plan_frames_are_triads_at_the_plan_frames_in_world(door):
    model, plan = door
    world_M_object = model.world_M_object()
    specs = markers.plan_markers(plan, world_M_object)
    assert len(specs) == 4 * 3 + 1
    by = _by_key(specs)
    world_M_g = world_M_object * plan.grasp_frame.to_se3()
    world_M_t = world_M_object * plan.task_frame.to_se3()
    world_M_p = world_M_object * plan.pregrasp_frame.to_se3()
    for ns, M in (('plan/grasp', world_M_g), ('plan/task', world_M_t),
                  ('plan/pregrasp', world_M_p), ('plan/hand', world_M_g)):   # HMG* = I
        length = markers.TRIAD_SIZES[ns.split('/')[1]][0]
        for axis in range(3):
            s = by[(ns, axis)]
            assert s.kind == 'arrow' and s.frame_id == 'world'
            assert np.allclose(s.points[0], M.translation)
            # each arrow along its axis of the frame, `length` long
            assert np.allclose(np.subtract(s.points[1], s.points[0]),
                               length * M.rotation[:, axis])
            assert s.color[:3] == markers.AXIS_COLORS[axis]
    # the pre-grasp is 0.10 m back along -Z of G
    assert np.allclose(world_M_p.translation,
                       world_M_g.translation - plan.pregrasp_offset_m * world_M_g.rotation[:, 2])
    d = by[('plan/task_direction', 0)]
    direction = world_M_object.rotation @ np.asarray(plan.direction)
    assert np.allclose(np.subtract(d.points[1], d.points[0]),
                       markers.TASK_DIRECTION_LENGTH * direction)
    assert np.allclose(d.points[0], world_M_t.translation)


def test_ids_are_stable_and_clearing_deletes_the_same_keys(door):
    model, plan = door
    first = [(s.ns, s.id) for s in markers.plan_markers(plan, model.world_M_object())]
    moved = model.world_M_object() * se3_from_xyz_rpy([0.01, 0.0, 0.0], [0.0, 0.0, 0.05])
    assert [(s.ns, s.id) for s in markers.plan_markers(plan, moved)] == first
    cleared = markers.clear_plan_markers()
    assert {(s.ns, s.id) for s in cleared} == set(first)
    assert all(s.kind == 'delete' for s in cleared)


def test_force_arrow_length_scales_with_the_measured_force():
    world_M_t = se3_from_xyz_rpy([0.5, 0.1, 0.9], [0.2, -0.1, 0.7])
    d_t = np.array([0.0, 0.0, 1.0])
    lengths = []
    for force in (2.0, 7.5, 15.0):
        measured, cap = markers.force_markers(world_M_t, d_t, force, 15.0, 0.01)
        assert (measured.ns, measured.id, cap.id) == ('live/force', 0, 1)
        lengths.append(measured.length)
        assert cap.length == pytest.approx(0.15)
        # along the task direction in world, from T's origin
        direction = np.subtract(measured.points[1], measured.points[0]) / measured.length
        assert np.allclose(direction, world_M_t.rotation @ d_t)
        assert np.allclose(measured.points[0], world_M_t.translation)
    assert lengths == pytest.approx([0.02, 0.075, 0.15])
    assert markers.force_markers(world_M_t, d_t, 15.0, 15.0)[0].color[:3] == (1.0, 0.0, 0.0)
    assert markers.force_markers(world_M_t, d_t, 2.0, 15.0)[0].color[:3] == (0.1, 0.8, 0.1)
    # pulling against the direction: the arrow points back; no cap: the cap deleted
    back, no_cap = markers.force_markers(world_M_t, d_t, -3.0, None, 0.01)
    assert np.allclose(np.subtract(back.points[1], back.points[0]),
                       -0.03 * (world_M_t.rotation @ d_t))
    assert no_cap.kind == 'delete'
    # no translational task direction: both deleted (same keys)
    assert [(s.kind, s.id) for s in markers.force_markers(world_M_t, None, 5.0, 15.0)] == \
        [('delete', 0), ('delete', 1)]


def test_marker_messages_carry_the_specs(door):
    from builtin_interfaces.msg import Time
    from visualization_msgs.msg import Marker
    from physint_ros.nodes.viz import marker_array_msg
    model, plan = door
    specs = markers.box_markers([model]) + markers.plan_markers(plan, model.world_M_object()) \
        + [markers.delete('live/force', 1)]
    msg = marker_array_msg(specs, Time(sec=3))
    assert len(msg.markers) == len(specs)
    cube, arrow, gone = msg.markers[0], msg.markers[len(model)], msg.markers[-1]
    assert (cube.type, cube.action, cube.header.frame_id) == (Marker.CUBE, Marker.ADD, 'world')
    assert cube.scale.x == pytest.approx(specs[0].scale[0])
    assert arrow.type == Marker.ARROW and len(arrow.points) == 2
    assert (gone.action, gone.ns, gone.id) == (Marker.DELETE, 'live/force', 1)


# --- diagnostics ------------------------------------------------------------------------------
def test_watchdog_states_and_levels():
    idle = diag.watchdog_status('emu: watchdog task', 'task', None, 3.0, 0.05, 0)
    active = diag.watchdog_status('emu: watchdog task', 'task', 2.98, 3.0, 0.05, 10)
    stale = diag.watchdog_status('emu: watchdog task', 'task', 2.0, 3.0, 0.05, 10)
    assert [(s.values['state'], s.level) for s in (idle, active, stale)] == \
        [('idle', diag.OK), ('active', diag.OK), ('stale', diag.WARN)]
    assert 'stale' in stale.message and stale.values['silent_s'] == '1'


def test_levels_of_safety_drops_rates_and_link():
    assert diag.safety_status('s', True, 'force 90 N').level == diag.ERROR
    assert diag.safety_status('s', False, '').level == diag.OK
    drops = diag.DropCounter()
    assert diag.drops_status('d', drops).level == diag.OK
    drops.drop('task/twist')
    drops.drop('task/twist')
    first = diag.drops_status('d', drops)
    assert first.level == diag.WARN and first.values['dropped task/twist'] == '2'
    again = diag.drops_status('d', drops)       # nothing new since: OK, the count stays
    assert again.level == diag.OK and again.values['total'] == '2'
    assert diag.rate_status('r', 'control rate', 300.0, 500.0).level == diag.WARN
    assert diag.rate_status('r', 'control rate', 490.0, 500.0).level == diag.OK
    assert diag.rate_status('r', 'control rate', 0.0, 500.0, active=False).level == diag.OK
    assert diag.grasp_link_status('g', 0.1, engaged=True).level == diag.WARN
    assert diag.grasp_link_status('g', 0.1, engaged=False).level == diag.OK
    assert diag.phase_status('p', 'failed', 'safety stop: |f| = 80 N', 'r').level == diag.ERROR
    meter = diag.RateMeter(0.0)
    meter.tick(50)
    assert meter.rate(0.5) == pytest.approx(100.0)


def test_grasp_link_pose_status_reports_the_link_offset_and_age():
    hMg = pin.SE3(pin.exp3(np.array([0.0, 0.0, np.radians(4.0)])), np.array([0.003, 0.004, 0.0]))
    status = diag.grasp_link_pose_status('t', hMg, True, 0.012, 7.5)
    assert status.level == diag.OK and status.message == 'grasp link 0.012 s old'
    assert float(status.values['offset_mm']) == pytest.approx(5.0, abs=1e-3)
    assert float(status.values['rotation_deg']) == pytest.approx(4.0, abs=1e-3)
    assert status.values['engaged'] == 'true'
    none = diag.grasp_link_pose_status('t', None, False, float('inf'), 0.0)
    assert none.message == 'no grasp link yet' and 'age_s' not in none.values


def test_diagnostic_messages_carry_level_and_values():
    from builtin_interfaces.msg import Time
    from diagnostic_msgs.msg import DiagnosticStatus
    from physint_ros.nodes.viz import diagnostic_array_msg
    msg = diagnostic_array_msg([diag.safety_status('emu: safety', True, 'x')], Time(sec=1))
    (status,) = msg.status
    assert status.level == DiagnosticStatus.ERROR and status.name == 'emu: safety'
    assert {kv.key: kv.value for kv in status.values} == {'stopped': 'true', 'reason': 'x'}
