"""Scenario loader (DESIGN.md, Scenario files): names and paths, overrides, clear errors."""
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from physint_msgs_py.records import Frame, PhysicalInteractionTask, TaskRequest
from physint_ros.core.scenario import (load_scenario, perturb_pose, scenario_from_dict,
                                       ScenarioError)


def _door_scenario(**overrides):
    data = {'name': 'mine',
            'objects': [{'model': 'office_door',
                         'pose': {'xyz': [0.85, 0.0, 0.0], 'rpy': [0, 0, 3.14159]}}],
            'request': {'object': 'office_door', 'part': 'handle', 'action': 'turn',
                        'sense': '-'},
            'success': {'joint': 'office_door/handle', 'at_least': 0.7},
            'timeout_s': 40}
    data.update(overrides)
    return data


def test_door_handle_turn_by_name(config_dir):
    scenario = load_scenario('door_handle_turn')
    assert scenario.source == config_dir / 'scenarios' / 'door_handle_turn.yaml'
    assert scenario.name == 'door_handle_turn'
    door = scenario.object('office_door').model
    np.testing.assert_allclose(door.world_M_base.translation, [0.75, 0.30, 0.0])
    np.testing.assert_allclose(pin.rpy.matrixToRpy(door.world_M_base.rotation),
                               [0, 0, -1.5708], atol=1e-9)
    np.testing.assert_allclose(scenario.robot.world_M_base.translation, [0, 0, 0.7])
    assert scenario.robot.joints is None
    assert door.part('door').dynamics.friction == pytest.approx(30.0)     # latched
    assert door.part('handle').dynamics.spring == pytest.approx(0.6)
    assert door.part('handle').dynamics.damping == pytest.approx(0.05)    # kept
    (step,) = scenario.steps()
    assert isinstance(step, TaskRequest)
    assert (step.object, step.part, step.action, step.sense) == \
        ('office_door', 'handle', 'turn', '-')
    assert scenario.success.joint == 'office_door/handle'
    assert scenario.success.at_least == pytest.approx(0.7)
    assert scenario.success.force_cap.max_overshoot == pytest.approx(0.2)
    assert scenario.timeout_s == 40


def test_scenario_by_path_and_name_with_suffix(config_dir):
    path = config_dir / 'scenarios' / 'door_handle_turn.yaml'
    assert load_scenario(str(path)).name == 'door_handle_turn'
    assert load_scenario('door_handle_turn.yaml').name == 'door_handle_turn'


def test_pose_override_replaces_the_model_pose():
    scenario = scenario_from_dict(_door_scenario())
    obj = scenario.object('office_door')
    assert obj.pose_overridden
    np.testing.assert_allclose(obj.model.world_M_base.translation, [0.85, 0, 0])
    no_override = _door_scenario(objects=['office_door'])
    obj = scenario_from_dict(no_override).object('office_door')
    assert not obj.pose_overridden
    np.testing.assert_allclose(obj.model.world_M_base.translation, [0.75, 0.30, 0.0])


def test_object_path_relative_to_the_scenario_file(tmp_path, config_dir):
    (tmp_path / 'furniture').mkdir()
    model = yaml.safe_load((config_dir / 'objects' / 'office_door.yaml').read_text())
    model['name'] = 'my_door'
    (tmp_path / 'furniture' / 'my_door.yaml').write_text(yaml.safe_dump(model))
    data = _door_scenario(objects=[{'model': 'furniture/my_door.yaml'}],
                          request={'object': 'my_door', 'part': 'handle', 'action': 'turn'},
                          success={'joint': 'my_door/handle', 'at_least': 0.5})
    path = tmp_path / 'elsewhere.yaml'
    path.write_text(yaml.safe_dump(data))
    scenario = load_scenario(path)
    assert scenario.object('my_door').path == tmp_path / 'furniture' / 'my_door.yaml'


def test_hand_written_task_and_object_task():
    eye = Frame.from_se3(pin.SE3.Identity()).to_dict()
    task = {'object': 'office_door', 'part': 'handle', 'class': 'door_handle',
            'action': 'turn', 'preshape': 'hook_power', 'hand': 'barrett',
            'hand_posture': 'hook_power', 'hand_joint_targets': {}, 'hand_frame': eye,
            'grasp_frame': eye, 'HMG_star': eye, 'Sc': [1, 1, 1, 1, 0, 1], 'task_frame': eye,
            'v_ref': [0, 0, 0.02, 0, 0, 0], 'f_ref': [0] * 6, 'Sf': [0] * 6,
            'stiffness': [1000] * 6, 'limits': {'force_cap_N': 15.0},
            'pregrasp_offset_m': 0.1, 'pregrasp_frame': eye, 'approach': '-Z_G',
            'direction': [0, 0, 1], 'sense_known': True, 'gap': True,
            'size_class': 'elongated'}
    data = _door_scenario(task=task)
    del data['request']
    (step,) = scenario_from_dict(data).steps()
    assert isinstance(step, PhysicalInteractionTask)
    data = _door_scenario(object_task='turn_handle')
    del data['request']
    (step,) = scenario_from_dict(data, 'x.yaml').steps()
    assert (step.object, step.part, step.action) == ('office_door', 'handle', 'turn')


@pytest.mark.parametrize('overrides, message', [
    ({'objects': [{'model': 'no_such_thing'}]}, "objects[0].model: no objects file"),
    ({'objects': []}, 'objects: expected a non-empty list'),
    ({'objects': [{'model': 'office_door', 'pose': {'xyz': [0, 0]}}]},
     'objects[0].pose.xyz: expected a list of 3 numbers'),
    ({'objects': [{'model': 'office_door', 'colour': 'red'}]},
     'objects[0]: unknown field(s) colour'),
    ({'request': {'object': 'office_door', 'part': 'knob', 'action': 'turn'}},
     "request.part: object 'office_door' has no part 'knob'"),
    ({'request': {'object': 'fridge', 'part': 'handle', 'action': 'turn'}},
     "request.object: 'fridge' is not an object"),
    ({'request': {'object': 'office_door', 'part': 'handle', 'action': 'turn',
                  'sense': 'down'}}, 'request.sense: expected one of +, -'),
    ({'object_task': 'open_sesame'}, 'expected exactly one of request, task, object_task'),
    ({'success': {'joint': 'office_door/handle'}}, 'success.at_least: required'),
    ({'success': {'joint': 'office_door/handle', 'at_least': 'far'}},
     'success.at_least: expected a finite number'),
    ({'success': {'joint': 'office_door/latch', 'at_least': 1}},
     "success.joint: object 'office_door' has no part 'latch'"),
    ({'timeout_s': -1}, 'timeout_s: must be > 0'),
    ({'perception_error': {'rotation_deg': -5}}, 'perception_error.rotation_deg: must be >= 0'),
    ({'robot': {'joints': [0, 0, 0]}}, 'robot.joints: expected a list of 7 numbers'),
    ({'speed': 3}, 'scenario: unknown field(s) speed'),
    ({'objects': [{'model': 'office_door', 'dynamics': {'hinge': {'friction': 1}}}]},
     'objects[0].dynamics: unknown field(s) hinge'),
    ({'objects': [{'model': 'office_door', 'dynamics': {'door': {'stiction': 1}}}]},
     'objects[0].dynamics.door: unknown field(s) stiction'),
    ({'objects': [{'model': 'office_door', 'dynamics': {'door': {'friction': -1}}}]},
     'must be >= 0'),
])
def test_errors_name_the_file_and_field(tmp_path, overrides, message):
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump(_door_scenario(**overrides)))
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    assert str(err.value).startswith(str(path) + ': ')
    assert message in str(err.value)


def test_missing_request_and_unknown_object_task(tmp_path):
    data = _door_scenario()
    del data['request']
    with pytest.raises(ScenarioError, match='got none'):
        scenario_from_dict(data, 'x.yaml')
    data['object_task'] = 'open_sesame'
    with pytest.raises(ScenarioError, match="unknown object task 'open_sesame'"):
        scenario_from_dict(data, 'x.yaml')


def test_unknown_scenario_name_and_bad_yaml(tmp_path):
    with pytest.raises(ScenarioError, match="no scenarios file 'nope'"):
        load_scenario('nope')
    bad = tmp_path / 'broken.yaml'
    bad.write_text('name: [unclosed\n')
    with pytest.raises(ScenarioError, match='not valid YAML'):
        load_scenario(bad)


def test_every_shipped_scenario_loads(config_dir):
    paths = sorted((config_dir / 'scenarios').glob('*.yaml'))
    assert paths
    for path in paths:
        assert load_scenario(path).name == Path(path).stem


def test_perturb_pose_respects_its_bounds_and_seed():
    world_M_object = pin.SE3(pin.rpy.rpyToMatrix(0.1, -0.2, 0.3), np.array([0.7, 0.2, 1.0]))
    for seed in range(50):
        world_M_believed = perturb_pose(world_M_object, 5.0, 0.02, np.random.default_rng(seed))
        object_M_believed = world_M_object.inverse() * world_M_believed
        assert np.degrees(np.linalg.norm(pin.log3(object_M_believed.rotation))) <= 5.0 + 1e-9
        assert np.linalg.norm(world_M_believed.translation - world_M_object.translation) \
            <= 0.02 + 1e-12
    world_M_a = perturb_pose(world_M_object, 5.0, 0.02, np.random.default_rng(7))
    world_M_b = perturb_pose(world_M_object, 5.0, 0.02, np.random.default_rng(7))
    assert world_M_a.isApprox(world_M_b)
    world_M_exact = perturb_pose(world_M_object, 0.0, 0.0, np.random.default_rng(1))
    assert world_M_exact.isApprox(world_M_object)


# --- success.lift ----------------------------------------------------------------------------
def _lift_scenario(lift) -> dict:
    return {'name': 'lift', 'objects': [{'model': 'lift_table'}, {'model': 'small_box'}],
            'request': {'object': 'small_box', 'part': 'box', 'action': 'lift'},
            'success': {'lift': lift}}


def test_lift_criterion_parses_with_defaults():
    from physint_ros.core.scenario import LiftGoal, scenario_from_dict
    sc = scenario_from_dict(_lift_scenario({'object': 'small_box'}), 'lift.yaml')
    assert sc.success.lift == LiftGoal('small_box', 0.10, 2.0, 0.005)
    sc = scenario_from_dict(_lift_scenario({'object': 'small_box', 'height_m': 0.08,
                                            'hold_s': 1, 'slip_m': 0.003}), 'lift.yaml')
    assert sc.success.lift == LiftGoal('small_box', 0.08, 1.0, 0.003)
    for name in ('lift_small', 'lift_large'):
        assert load_scenario(name).success.lift.height_m == pytest.approx(0.10)


@pytest.mark.parametrize('lift, message', [
    ({'height_m': 0.1}, 'lift.yaml: success.lift.object: expected a non-empty string'),
    ({'object': 'teapot'}, "success.lift.object: 'teapot' is not an object of the scenario"),
    ({'object': 'small_box', 'height_m': -0.1}, 'success.lift.height_m: must be > 0'),
    ({'object': 'small_box', 'hold_s': 'long'}, 'success.lift.hold_s: expected a finite'),
    ({'object': 'small_box', 'hold_s': -1}, 'success.lift.hold_s: must be >= 0.0'),
    ({'object': 'small_box', 'slip_m': 0}, 'success.lift.slip_m: must be > 0'),
    ({'object': 'small_box', 'slip': 0.1}, 'success.lift: unknown field(s) slip'),
    ([0.1], 'success.lift: expected a mapping'),
])
def test_lift_criterion_errors_name_the_file_and_field(lift, message):
    from physint_ros.core.scenario import scenario_from_dict
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(_lift_scenario(lift), 'lift.yaml')
    assert message in str(err.value)


def test_lift_criterion_rejects_an_object_tied_to_the_world():
    from physint_ros.core.scenario import scenario_from_dict
    data = _lift_scenario({'object': 'office_door'})
    data['objects'].append({'model': 'office_door'})
    with pytest.raises(ScenarioError, match="success.lift.object: 'office_door' is tied to "
                                            "the world"):
        scenario_from_dict(data, 'lift.yaml')


def test_lift_judge_on_samples():
    """Hold starts at the first done sample and lasts hold_s; slip is the motion in the hand
    frame over it; the rise is the lowest over the hold; nothing after the hold counts."""
    from physint_ros.core.scenario import LiftGoal, LiftJudge
    at = lambda z, x=0.0: pin.SE3(np.eye(3), np.array([x, 0.0, z]))   # noqa: E731
    judge = LiftJudge(LiftGoal('box', 0.10, 2.0, 0.005), at(0.80))
    for k in range(11):                          # lift with the hand, not yet done
        judge.observe(0.1 * k, at(0.80 + 0.012 * k), at(0.90 + 0.012 * k), False)
    assert judge.checks() == {'lift_height': False, 'lift_held': False, 'lift_no_slip': False}
    for k in range(21):                          # hold 2 s: the box sinks 3 mm in the hand
        judge.observe(1.0 + 0.1 * k, at(0.92 - 0.00015 * k), at(1.02), True)
    judge.observe(3.5, at(0.50), at(1.02), True)   # dropped after the hold: not judged
    assert judge.checks() == {'lift_height': True, 'lift_held': True, 'lift_no_slip': True}
    s = judge.summary()
    assert s['lift_slip_m'] == pytest.approx(0.003)
    assert s['lift_rise_m'] == pytest.approx(0.117)
    assert s['lift_held_s'] == pytest.approx(2.0)
    slipping = LiftJudge(LiftGoal('box', 0.10, 2.0, 0.005), at(0.80))
    slipping.observe(0.0, at(0.92), at(1.02), True)
    slipping.observe(1.0, at(0.91), at(1.02), True)     # 1 cm down the fingers
    slipping.observe(2.0, at(0.91), at(1.02), True)
    assert slipping.checks() == {'lift_height': True, 'lift_held': True, 'lift_no_slip': False}


def test_an_object_task_releases_between_its_steps_and_gives_the_last_its_travel():
    sc = load_scenario('door_open')
    turn, open_ = sc.steps()
    assert (turn.part, turn.action, turn.sense, turn.release) == ('handle', 'turn', '-', True)
    assert (open_.part, open_.action, open_.release, open_.travel) == \
        ('door', 'open', False, 0.4)
    assert [s.request_id for s in sc.steps()] == ['door_open/0', 'door_open/1']
