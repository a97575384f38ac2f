"""The ROS layer across processes, through DDS on a private domain (deadlines, no sleeps):
object_model_server, interaction_planner (latched plan, malformed requests), the two
controller nodes on stale inputs, parameter validation, physint-topic list/echo/hz."""
from __future__ import annotations

import json
import math
import subprocess
import sys
import time

from geometry_msgs.msg import PoseStamped, TwistStamped
import numpy as np
import pinocchio as pin
import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from std_msgs.msg import String

from physint_msgs_py.convert import pose_stamped_msg, se3_from_pose_msg
from physint_msgs_py.records import (ObjectModels, PhysicalInteractionTask, TaskRequest,
                                     TaskStatus)
from physint_ros.core.kinematics import PANDA_READY
from physint_ros.core.planner import plan as make_plan
from physint_ros.core.episode import Episode
from physint_ros.core.scenario import load_scenario, perturb_pose
from physint_ros.nodes.common import (QOS_COMMAND, QOS_LATCHED, QOS_REQUEST, QOS_SENSOR,
                                      QOS_STATE, QOS_STATUS)
from ros_helpers import cli_env, file_domain, Graph, Nodes

DOMAIN = file_domain(1, 40)           # 1-40: servers and physint-topic
CONTROL_DOMAIN = DOMAIN + 40          # 41-80: the controllers (no latched plan from the planner)
START_S = 30.0          # a node process is up (imports, discovery) within this


@pytest.fixture(scope='module')
def graph():
    g = Graph(DOMAIN)
    yield g
    g.close()


@pytest.fixture(scope='module')
def servers(tmp_path_factory):
    """object_model_server (5 deg / 2 cm error, seed 3) and interaction_planner."""
    nodes = Nodes(DOMAIN, tmp_path_factory.mktemp('servers'))
    nodes.start('object_model_server', 'scenario:=door_handle_turn',
                'rotation_error_deg:=5.0', 'translation_error_m:=0.02', 'seed:=3')
    # the scenario's arm base (0.7 m): the planner's whole-task check approves the plan
    nodes.start('interaction_planner', 'robot_base:=[0.0, 0.0, 0.7, 0.0, 0.0, 0.0]',
                'diagnostics_rate_hz:=4.0')
    yield nodes
    how = nodes.stop()
    assert all(v == 'exit 0' for v in how.values()), how


class Inbox:
    """Messages of one topic, decoded, in arrival order."""

    def __init__(self, graph, msg_type, name, qos, decode=None):
        self.items = []
        self.decode = decode
        self.sub = graph.node.create_subscription(msg_type, name, self._on, qos)

    def _on(self, msg):
        self.items.append(self.decode(msg) if self.decode else msg)


def _request(graph, pub, request: TaskRequest):
    assert graph.wait_for(lambda: pub.get_subscription_count() >= 1, START_S)
    pub.publish(String(data=request.to_json()))


def test_models_and_believed_pose_arrive(graph, servers):
    models = Inbox(graph, String, '/physint/objects/models', QOS_LATCHED,
                   lambda m: ObjectModels.from_json(m.data))
    poses = Inbox(graph, PoseStamped, '/physint/objects/office_door/pose', QOS_STATE)
    assert graph.wait_for(lambda: models.items and len(poses.items) >= 5, START_S), \
        f'models {len(models.items)}, poses {len(poses.items)}'
    record = models.items[-1]
    assert [m['name'] for m in record.models] == ['office_door']
    assert 'office_door.yaml' in record.source_files[0]
    msg = poses.items[-1]
    assert msg.header.frame_id == 'world'
    believed = se3_from_pose_msg(msg.pose)
    scenario = load_scenario('door_handle_turn')
    true = scenario.object('office_door').model.world_M_object()
    # the episode's draw for seed 3: what the lockstep loop believes with the same seed
    expected = Episode(scenario, seed=3, rotation_deg=5.0,
                       translation_m=0.02).believed_poses()['office_door']
    assert believed.isApprox(expected, 1e-6)
    assert expected.isApprox(perturb_pose(true, 5.0, 0.02, np.random.default_rng(3)), 1e-12)
    error = true.actInv(believed)
    assert 0 < np.degrees(np.linalg.norm(pin.log3(error.rotation))) <= 5.0 + 1e-6
    assert np.linalg.norm(believed.translation - true.translation) <= 0.02 + 1e-9
    # the models record carries the believed pose too (nothing downstream sees the truth)
    stamps = [p.header.stamp.sec + p.header.stamp.nanosec * 1e-9 for p in poses.items[-5:]]
    assert 0.05 < np.mean(np.diff(stamps)) < 0.2          # 10 Hz


def test_planner_answers_and_the_plan_is_latched_for_a_late_subscriber(graph, servers):
    status = Inbox(graph, String, '/physint/planner/status', QOS_STATUS,
                   lambda m: TaskStatus.from_json(m.data))
    pub = graph.node.create_publisher(String, '/physint/task_request', QOS_REQUEST)
    _request(graph, pub, TaskRequest(object='office_door', part='handle', action='turn',
                                     sense='-', request_id='latched-1'))
    assert graph.wait_for(lambda: any(s.request_id == 'latched-1' for s in status.items),
                          START_S)
    answer = next(s for s in status.items if s.request_id == 'latched-1')
    assert answer.phase == 'done', answer.reason
    assert 'hook_power' in answer.reason and ' ms' in answer.reason
    late = Inbox(graph, String, '/physint/plan', QOS_LATCHED,
                 lambda m: PhysicalInteractionTask.from_json(m.data))
    assert graph.wait_for(lambda: late.items, 10.0), 'the latched plan did not arrive'
    plan = late.items[-1]
    assert plan.request_id == 'latched-1'
    assert (plan.object, plan.part, plan.preshape) == ('office_door', 'handle', 'hook_power')
    assert plan.limits['force_cap_N'] == pytest.approx(15.0)
    # approved on the believed pose: a reach path from the ready posture, every pose ok
    assert plan.feasibility['feasible'] and len(plan.reach_path) >= 2
    assert np.allclose(plan.reach_path[0], PANDA_READY)
    assert all(p['ok'] for p in plan.feasibility['poses'])


def test_malformed_request_is_answered_and_the_planner_keeps_serving(graph, servers):
    status = Inbox(graph, String, '/physint/planner/status', QOS_STATUS,
                   lambda m: TaskStatus.from_json(m.data))
    plans = Inbox(graph, String, '/physint/plan', QOS_LATCHED,
                  lambda m: PhysicalInteractionTask.from_json(m.data))
    pub = graph.node.create_publisher(String, '/physint/task_request', QOS_REQUEST)
    assert graph.wait_for(lambda: pub.get_subscription_count() >= 1, START_S)

    def ask(data: str) -> None:
        # one at a time: the request publisher keeps only the newest sample (QOS_REQUEST)
        n = len(status.items)
        pub.publish(String(data=data))
        assert graph.wait_for(lambda: len(status.items) > n, START_S), data

    ask('{"version": 1, "object": "office_door"')                            # broken JSON
    future = json.loads(TaskRequest(object='office_door', part='handle', action='turn',
                                    request_id='v99').to_json())
    future['version'] = 99                                                   # wrong schema
    ask(json.dumps(future))
    for request_id, obj, part, action in (('bad-part', 'office_door', 'hinge', 'turn'),
                                          ('bad-object', 'garage_door', 'handle', 'turn'),
                                          ('bad-action', 'office_door', 'handle', 'lick')):
        ask(TaskRequest(object=obj, part=part, action=action,
                        request_id=request_id).to_json())
    ask(TaskRequest(object='office_door', part='handle', action='turn', sense='-',
                    request_id='good-2').to_json())
    by_id = {s.request_id: s for s in status.items}
    malformed = [s for s in status.items if s.request_id == '']
    assert len(malformed) == 2 and all(s.phase == 'failed' for s in malformed)
    assert all('malformed task_request' in s.reason for s in malformed)
    assert any('version: expected 1, got 99' in s.reason for s in malformed), malformed
    assert by_id['bad-part'].phase == 'failed' and "no part 'hinge'" in by_id['bad-part'].reason
    assert by_id['bad-object'].phase == 'failed' and \
        "unknown object 'garage_door'" in by_id['bad-object'].reason
    assert by_id['bad-action'].phase == 'failed' and 'lick' in by_id['bad-action'].reason
    assert by_id['good-2'].phase == 'done'
    assert graph.wait_for(lambda: any(p.request_id == 'good-2' for p in plans.items), 10.0)
    planner = next(c for c in servers.children if c.name == 'interaction_planner')
    assert planner.alive()
    assert 'malformed task_request' in planner.log_path.read_text()


def test_the_planner_drops_and_counts_bad_sensor_input(graph, servers):
    """NaN arm joints and a non-unit believed pose are dropped and counted on
    /diagnostics with the malformed requests of the test before; the planner still plans
    (the next test's request)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState
    from physint_ros.core.kinematics import ARM_JOINTS
    from physint_ros.nodes.viz import QOS_DIAGNOSTICS
    arrays = Inbox(graph, DiagnosticArray, '/diagnostics', QOS_DIAGNOSTICS)
    arm = graph.node.create_publisher(JointState, '/physint/arm/joint_states', QOS_SENSOR)
    pose = graph.node.create_publisher(PoseStamped, '/physint/objects/office_door/pose',
                                       QOS_STATE)
    bad_pose = PoseStamped()
    bad_pose.header.frame_id = 'world'
    bad_pose.pose.orientation.w = 2.0                       # not a unit quaternion
    assert graph.wait_for(lambda: arm.get_subscription_count() >= 1 and
                          pose.get_subscription_count() >= 1, START_S)
    for _ in range(3):
        arm.publish(JointState(name=list(ARM_JOINTS), position=[math.nan] * 7))
        pose.publish(bad_pose)
        graph.spin_for(0.1)

    def dropped() -> dict[str, int]:
        for array in reversed(arrays.items):
            for st in array.status:
                if st.name == 'interaction_planner: dropped messages':
                    return {kv.key: int(kv.value) for kv in st.values
                            if kv.key.startswith('dropped ')}
        return {}
    assert graph.wait_for(lambda: dropped().get('dropped arm/joint_states', 0) >= 1 and
                          dropped().get('dropped objects/office_door/pose', 0) >= 1, 10.0), \
        dropped()
    assert dropped().get('dropped task_request', 0) >= 2, dropped()   # the previous test's


def test_planner_parameter_changes_out_of_range_are_rejected_with_a_reason(graph, servers):
    client = graph.node.create_client(SetParameters, '/interaction_planner/set_parameters')
    assert client.wait_for_service(timeout_sec=START_S)
    for name, value in (('force_cap_N', -1.0), ('linear_speed', 0.0),
                        ('pregrasp_offset_m', -0.1)):
        future = client.call_async(SetParameters.Request(parameters=[Parameter(
            name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                            double_value=value))]))
        assert graph.wait_for(future.done, 10.0)
        result = future.result().results[0]
        assert not result.successful and name in result.reason, (name, result.reason)


def test_waiting_for_a_topic_nobody_publishes_times_out(graph, servers):
    nothing = Inbox(graph, String, '/physint/nobody_publishes_this', QOS_STATUS)
    start = time.monotonic()
    assert not graph.wait_for(lambda: nothing.items, 1.0)
    assert 1.0 <= time.monotonic() - start < 3.0


# --- physint-topic against the live server ------------------------------------------------
def _topic_cli(*args, timeout=60):
    return subprocess.run([sys.executable, '-m', 'physint_ros.cli.topic', *args],
                          capture_output=True, text=True, timeout=timeout,
                          env=cli_env(DOMAIN))


def test_physint_topic_list_echo_hz(graph, servers):
    assert graph.wait_for(lambda: '/physint/objects/office_door/pose' in
                          dict(graph.node.get_topic_names_and_types()), START_S)
    listed = _topic_cli('list', '-t', '--wait', '2')
    assert listed.returncode == 0, listed.stderr
    assert '/physint/objects/models [std_msgs/msg/String]' in listed.stdout
    assert '/physint/objects/office_door/pose [geometry_msgs/msg/PoseStamped]' in listed.stdout

    echo = _topic_cli('echo', 'objects/office_door/pose', '-n', '2', '--timeout', '20')
    assert echo.returncode == 0, echo.stderr
    docs = [d for d in echo.stdout.split('---\n') if d.strip()]
    assert len(docs) == 2
    import yaml
    first = yaml.safe_load(docs[0])
    assert first['header']['frame_id'] == 'world'
    assert set(first['pose']) == {'position', 'orientation'}

    latched = _topic_cli('echo', '/physint/objects/models', '--once', '--timeout', '20')
    assert latched.returncode == 0, latched.stderr
    assert ObjectModels.from_json(yaml.safe_load(latched.stdout.split('---')[0])['data'])

    hz = _topic_cli('hz', 'objects/office_door/pose', '--duration', '3', '--json',
                    '--timeout', '20')
    assert hz.returncode == 0, hz.stderr
    assert 'average rate:' in hz.stdout
    stats = json.loads(hz.stdout.strip().splitlines()[-1])
    assert stats['rate_hz'] == pytest.approx(10.0, rel=0.25)
    assert stats['min_s'] <= stats['max_s'] and stats['std_s'] >= 0


def test_physint_topic_times_out_on_a_missing_topic(graph):
    start = time.monotonic()
    result = _topic_cli('echo', '/physint/does_not_exist', '--timeout', '1.5')
    assert result.returncode == 1
    assert 'not published within 1.5 s' in result.stderr
    assert time.monotonic() - start < 30


# --- controllers on stale inputs --------------------------------------------------------------
@pytest.fixture(scope='module')
def controllers(tmp_path_factory):
    """Both controllers and a probe node on their own domain."""
    nodes = Nodes(CONTROL_DOMAIN, tmp_path_factory.mktemp('controllers'))
    nodes.start('grasp_controller', 'rate_hz:=200.0')
    nodes.start('task_controller', 'rate_hz:=200.0')
    probe = Graph(CONTROL_DOMAIN, 'control_probe')
    yield probe
    probe.close()
    how = nodes.stop()
    assert all(v == 'exit 0' for v in how.values()), how


def _door_plan(request_id: str) -> PhysicalInteractionTask:
    scenario = load_scenario('door_handle_turn')
    request = scenario.steps()[0]
    request.request_id = request_id
    return make_plan(scenario.object('office_door').model, request)


def test_controllers_command_zero_twist_when_the_inputs_go_stale(controllers):
    graph = controllers
    scenario = load_scenario('door_handle_turn')
    world_M_object = scenario.object('office_door').model.world_M_object()
    world_M_ee = pin.SE3(pin.rpy.rpyToMatrix(np.pi, 0, 0), np.array([0.4, 0.0, 1.0]))
    grasp = Inbox(graph, TwistStamped, '/physint/grasp/twist', QOS_COMMAND)
    task = Inbox(graph, TwistStamped, '/physint/task/twist', QOS_COMMAND)
    grasp_status = Inbox(graph, String, '/physint/grasp/status', QOS_STATUS,
                         lambda m: TaskStatus.from_json(m.data))
    plan_pub = graph.node.create_publisher(String, '/physint/plan', QOS_LATCHED)
    ee_pub = graph.node.create_publisher(PoseStamped, '/physint/ee_pose', QOS_SENSOR)
    obj_pub = graph.node.create_publisher(PoseStamped, '/physint/objects/office_door/pose',
                                          QOS_STATE)
    plan_pub.publish(String(data=_door_plan('stale-1').to_json()))

    def feed():  # ee pose and believed object pose, but never a wrench
        t = time.time()
        ee_pub.publish(pose_stamped_msg(world_M_ee, 'world', t))
        obj_pub.publish(pose_stamped_msg(world_M_object, 'world', t))

    timer = graph.node.create_timer(0.01, feed)
    assert graph.wait_for(lambda: len(grasp.items) >= 50 and len(task.items) >= 50, START_S)
    assert graph.wait_for(lambda: any(s.request_id == 'stale-1' and s.phase == 'reaching'
                                      for s in grasp_status.items), 10.0), \
        [(s.request_id, s.phase, s.reason) for s in grasp_status.items[-5:]]
    assert grasp.items[-1].header.frame_id == 'ee' and task.items[-1].header.frame_id == 'ee'
    timer.cancel()
    graph.node.destroy_timer(timer)
    graph.spin_for(0.3)                                   # > pose_timeout_s (0.05 s)
    n_grasp, n_task = len(grasp.items), len(task.items)
    assert graph.wait_for(lambda: len(grasp.items) >= n_grasp + 20 and
                          len(task.items) >= n_task + 20, 10.0), 'controllers went silent'
    for msg in grasp.items[n_grasp:] + task.items[n_task:]:
        v = msg.twist
        assert [v.linear.x, v.linear.y, v.linear.z, v.angular.x, v.angular.y,
                v.angular.z] == [0.0] * 6
    assert any('ee_pose stale' in s.reason for s in grasp_status.items[-5:])


def test_parameter_changes_are_validated(controllers):
    graph = controllers
    client = graph.node.create_client(SetParameters, '/grasp_controller/set_parameters')
    assert client.wait_for_service(timeout_sec=START_S)

    def set_rate(value: float):
        request = SetParameters.Request(parameters=[Parameter(
            name='rate_hz', value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                 double_value=value))])
        future = client.call_async(request)
        assert graph.wait_for(future.done, 10.0)
        return future.result().results[0]

    rejected = set_rate(-5.0)
    assert not rejected.successful
    assert 'rate_hz' in rejected.reason
    accepted = set_rate(250.0)
    assert accepted.successful, accepted.reason


@pytest.mark.parametrize('node, param, message', [
    ('object_model_server', 'scenario:=no_such_scenario', "no scenarios file 'no_such_scenario'"),
    # rclpy raises its own exception for a value beyond a declared range: still one line
    ('task_controller', 'rate_hz:=0.5', 'rate_hz'),
    # a control period that is no whole multiple of the physics timestep
    ('mujoco_emulator', 'control_period:=0.0025', 'whole multiple of the physics timestep'),
])
def test_a_bad_configuration_exits_with_status_2(tmp_path, node, param, message):
    """A configuration error is a one-line message naming it and exit status 2, not a
    traceback."""
    nodes = Nodes(DOMAIN, tmp_path)
    child = nodes.start(node, param)
    try:
        child.popen.wait(timeout=START_S)
    finally:
        nodes.stop()
    log = child.log_path.read_text()
    assert child.returncode == 2, log
    assert message in log and 'Traceback' not in log


SPEC_DOMAIN = DOMAIN + 80      # 81-120: files run one after another (test_run_door's range)


def test_a_hand_written_task_before_the_models_waits_for_them(tmp_path):
    """A hand-written task_spec the planner receives before the object models (the book
    grasp via physint-run, once, under load: "task_spec for unknown object 'bookshelf'
    (known: none yet)") waits for them, as a TaskRequest does, and is checked and latched
    when the server's models come."""
    nodes = Nodes(SPEC_DOMAIN, tmp_path)
    graph = Graph(SPEC_DOMAIN, 'spec_probe')
    try:
        nodes.start('interaction_planner', 'robot_base:=[0.0, 0.0, 0.5, 0.0, 0.0, 0.0]')
        status = Inbox(graph, String, '/physint/planner/status', QOS_STATUS,
                       lambda m: TaskStatus.from_json(m.data))
        plans = Inbox(graph, String, '/physint/plan', QOS_LATCHED,
                      lambda m: PhysicalInteractionTask.from_json(m.data))
        pub = graph.node.create_publisher(String, '/physint/task_spec', QOS_REQUEST)
        task = load_scenario('book_grasp').steps()[0]
        task.request_id = 'spec-early-1'
        assert graph.wait_for(lambda: pub.get_subscription_count() >= 1, START_S)
        pub.publish(String(data=task.to_json()))
        graph.spin_for(1.0)
        assert not [s for s in status.items if s.request_id == 'spec-early-1'], \
            [(s.phase, s.reason) for s in status.items]
        nodes.start('object_model_server', 'scenario:=book_grasp')
        assert graph.wait_for(lambda: any(p.request_id == 'spec-early-1'
                                          for p in plans.items) and
                              any(s.request_id == 'spec-early-1' for s in status.items),
                              START_S), \
            [(s.request_id, s.phase, s.reason) for s in status.items]
        answer = next(s for s in status.items if s.request_id == 'spec-early-1')
        assert answer.phase == 'done' and 'hand-written bookshelf/book_red' in answer.reason, \
            answer.reason
        plan = next(p for p in plans.items if p.request_id == 'spec-early-1')
        assert plan.limits['free_edge_x_m'] == pytest.approx(-0.1175)
        assert plan.feasibility['feasible']
    finally:
        graph.close()
        how = nodes.stop()
    assert all(v == 'exit 0' for v in how.values()), how
