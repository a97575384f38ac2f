"""Markers and the controllers' diagnostics across processes (issue 13), through DDS on a
private domain (deadlines, no sleeps): object_model_server, interaction_planner and
the two controllers run as node processes; this process requests a plan, plays the emulator's
ee_pose and listens on physint/markers and /diagnostics."""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
import numpy as np
import pinocchio as pin
import pytest
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray

from physint_msgs_py.convert import pose_stamped_msg
from physint_msgs_py.records import ObjectModels, PhysicalInteractionTask, TaskRequest
from physint_ros.core.object_model import object_model_from_dict
from physint_ros.core.se3 import se3_from_xyz_rpy
from physint_ros.nodes.common import QOS_COMMAND, QOS_LATCHED, QOS_REQUEST, QOS_SENSOR
from physint_ros.nodes.viz import QOS_DIAGNOSTICS, QOS_MARKERS
from physint_ros.viz import markers
from ros_helpers import file_domain, Graph, Nodes

# 220-232 (the top of the DDS range; test_diagnostics_ros.py uses the same formula and runs
# after this file in a session, never at the same time)
DOMAIN = file_domain(220, 13)
START_S = 40.0
WORLD_M_EE = se3_from_xyz_rpy([0.45, -0.1, 1.1], [3.1, 0.1, -0.2])


@pytest.fixture(scope='module')
def graph(tmp_path_factory):
    nodes = Nodes(DOMAIN, tmp_path_factory.mktemp('viz'))
    nodes.start('object_model_server', 'scenario:=door_handle_turn',
                'rotation_error_deg:=5.0', 'translation_error_m:=0.02', 'seed:=3')
    nodes.start('interaction_planner', 'robot_base:=[0.0, 0.0, 0.7, 0.0, 0.0, 0.0]')
    nodes.start('task_controller', 'rate_hz:=50.0', 'diagnostics_rate_hz:=4.0')
    nodes.start('grasp_controller', 'rate_hz:=50.0', 'diagnostics_rate_hz:=4.0')
    g = Graph(DOMAIN, 'viz_probe')
    g.markers = {}                # (ns, id) -> the newest Marker
    g.models, g.plans, g.diagnostics = [], [], []

    def on_markers(msg: MarkerArray):
        for m in msg.markers:
            g.markers[(m.ns, m.id)] = m
    g.node.create_subscription(MarkerArray, '/physint/markers', on_markers, QOS_MARKERS)
    g.node.create_subscription(String, '/physint/objects/models',
                               lambda m: g.models.append(ObjectModels.from_json(m.data)),
                               QOS_LATCHED)
    g.node.create_subscription(String, '/physint/plan',
                               lambda m: g.plans.append(PhysicalInteractionTask.from_json(
                                   m.data)), QOS_LATCHED)
    g.node.create_subscription(DiagnosticArray, '/diagnostics', g.diagnostics.append,
                               QOS_DIAGNOSTICS)
    # play the emulator's ee pose at 50 Hz (the task controller's pose timeout is 0.05 s)
    ee_pub = g.node.create_publisher(PoseStamped, '/physint/ee_pose', QOS_SENSOR)
    g.node.create_timer(0.02, lambda: ee_pub.publish(pose_stamped_msg(WORLD_M_EE, 'world', 0.0)))
    yield g
    g.close()
    how = nodes.stop()
    assert all(v == 'exit 0' for v in how.values()), how


def _ns(graph, prefix):
    return sorted(k for k, m in graph.markers.items() if k[0].startswith(prefix)
                  and m.action == Marker.ADD)


def test_planner_markers_show_the_believed_boxes_and_the_plan_frames(graph):
    pub = graph.node.create_publisher(String, '/physint/task_request', QOS_REQUEST)
    assert graph.wait_for(lambda: pub.get_subscription_count() >= 1 and graph.models, START_S)
    pub.publish(String(data=TaskRequest(object='office_door', part='handle', action='turn',
                                        sense='-', request_id='viz-1').to_json()))
    assert graph.wait_for(lambda: graph.plans and ('plan/grasp', 0) in graph.markers
                          and graph.markers[('objects/office_door', 1)].color.r == 1.0,
                          START_S), sorted(graph.markers)
    model = object_model_from_dict(graph.models[-1].models[0])      # at the believed pose
    plan = graph.plans[-1]
    assert plan.request_id == 'viz-1'
    boxes = [graph.markers[k] for k in _ns(graph, 'objects/')]
    assert len(boxes) == len(model) == 2
    for box, part in zip(boxes, model):
        world_M_part = model.world_M_object() * model.object_M_part(part.name)
        assert box.type == Marker.CUBE and box.header.frame_id == 'world'
        p, q = box.pose.position, box.pose.orientation
        assert np.allclose([p.x, p.y, p.z], world_M_part.translation, atol=1e-9)
        assert np.allclose(pin.Quaternion(q.w, q.x, q.y, q.z).toRotationMatrix(),
                           world_M_part.rotation, atol=1e-9)
        assert np.allclose([box.scale.x, box.scale.y, box.scale.z], part.size)
    frames = _ns(graph, 'plan/')
    assert frames == sorted([(f'plan/{f}', i) for f in markers.PLAN_FRAMES for i in range(3)]
                            + [('plan/task_direction', 0)])
    assert {graph.markers[k].header.frame_id for k in frames} == {'world'}
    world_M_g = model.world_M_object() * plan.grasp_frame.to_se3()
    z = graph.markers[('plan/grasp', 2)]
    start, end = ([v.x, v.y, v.z] for v in z.points)
    assert np.allclose(start, world_M_g.translation, atol=1e-9)
    assert np.allclose(np.subtract(end, start) / np.linalg.norm(np.subtract(end, start)),
                       world_M_g.rotation[:, 2], atol=1e-9)


def test_task_controller_markers_show_the_live_hand_and_the_force(graph):
    assert graph.wait_for(lambda: graph.plans and ('live/force', 1) in graph.markers
                          and ('live/hand', 2) in graph.markers, START_S), sorted(graph.markers)
    plan = graph.plans[-1]
    world_M_hand = WORLD_M_EE * plan.hand_frame.to_se3()
    for axis in range(3):
        m = graph.markers[('live/hand', axis)]
        assert m.header.frame_id == 'world' and m.type == Marker.ARROW
        start, end = (np.array([v.x, v.y, v.z]) for v in m.points)
        assert np.allclose(start, world_M_hand.translation, atol=1e-9)
        assert np.allclose((end - start) / np.linalg.norm(end - start),
                           world_M_hand.rotation[:, axis], atol=1e-9)
    # no grasp yet: no force (the shortest arrow), the 15 N cap at 0.01 m/N, both at T's
    # origin through HMG* (no grasp-link estimate)
    measured, cap = graph.markers[('live/force', 0)], graph.markers[('live/force', 1)]
    world_M_t = world_M_hand * plan.HMG_star.to_se3() * \
        plan.grasp_frame.to_se3().actInv(plan.task_frame.to_se3())

    def length(m):
        return float(np.linalg.norm([m.points[1].x - m.points[0].x,
                                     m.points[1].y - m.points[0].y,
                                     m.points[1].z - m.points[0].z]))
    assert length(measured) == pytest.approx(markers.MIN_ARROW)
    assert length(cap) == pytest.approx(15.0 * markers.FORCE_SCALE)
    assert np.allclose([cap.points[0].x, cap.points[0].y, cap.points[0].z],
                       world_M_t.translation, atol=1e-9)


def _latest(graph, name):
    for array in reversed(graph.diagnostics):
        for status in array.status:
            if status.name == name:
                return status
    return None


def test_task_controller_diagnostics_count_a_malformed_grasp_link(graph):
    names = ['task_controller: control', 'task_controller: inputs',
             'task_controller: dropped messages', 'task_controller: phase',
             'task_controller: grasp link']
    assert graph.wait_for(lambda: all(_latest(graph, n) for n in names), START_S), \
        [s.name for a in graph.diagnostics for s in a.status]
    assert _latest(graph, 'task_controller: phase').level == DiagnosticStatus.OK
    pub = graph.node.create_publisher(PoseStamped, '/physint/grasp_link', QOS_COMMAND)
    assert graph.wait_for(lambda: pub.get_subscription_count() >= 1, START_S)
    graph.diagnostics.clear()
    pub.publish(pose_stamped_msg(pin.SE3.Identity(), 'world', 0.0))   # HMG is in `hand`

    def warned():
        s = _latest(graph, 'task_controller: dropped messages')
        return s is not None and s.level == DiagnosticStatus.WARN
    assert graph.wait_for(warned, 10.0)
    values = {kv.key: kv.value for kv in _latest(graph, 'task_controller: dropped messages')
              .values}
    assert values['dropped grasp_link'] == '1'
    # the next report has nothing new: back to OK, the count kept
    graph.diagnostics.clear()
    assert graph.wait_for(lambda: (s := _latest(graph, 'task_controller: dropped messages'))
                          is not None and s.level == DiagnosticStatus.OK, 10.0)
    control = {kv.key: kv.value for kv in _latest(graph, 'task_controller: control').values}
    assert float(control['target_hz']) == 50.0 and float(control['achieved_hz']) > 0.0


def test_grasp_controller_diagnostics_report_the_grasp_link_and_its_phase(graph):
    """The grasp controller steps the latched plan on the played ee pose and the believed
    object pose: its estimator's quality is reported (not engaged: no grasp yet, OK)."""
    def reported():
        s = _latest(graph, 'grasp_controller: grasp link')
        return s is not None and any(kv.key == 'quality' for kv in s.values)
    assert graph.wait_for(reported, START_S), \
        [s.name for a in graph.diagnostics for s in a.status]
    link = _latest(graph, 'grasp_controller: grasp link')
    values = {kv.key: kv.value for kv in link.values}
    assert link.level == DiagnosticStatus.OK and values['engaged'] == 'false'
    assert 0.0 <= float(values['quality']) <= 1.0
    phase = {kv.key: kv.value for kv in _latest(graph, 'grasp_controller: phase').values}
    assert phase['request_id'] == 'viz-1' and phase['phase'] != 'idle'
