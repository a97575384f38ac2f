"""Object model loading, validation and kinematics (DESIGN.md, Object model)."""
import numpy as np
import pinocchio as pin
import pytest

from physint_ros.core.object_model import (load_object_model, object_model_from_dict,
                                           ObjectModelError)


def _door(**handle_overrides):
    handle = {'name': 'handle', 'parent': 'door', 'size': [0.12, 0.02, 0.02],
              'pose': {'xyz': [0.32, -0.07, 0.05]},
              'joint': {'type': 'revolute', 'axis': [0, 1, 0], 'origin': [0.05, 0, 0],
                        'range': [-0.8, 0]}}
    handle.update(handle_overrides)
    return {'name': 'office_door', 'pose': {'xyz': [0.75, 0, 0], 'rpy': [0, 0, 3.14159]},
            'parts': [{'name': 'door', 'size': [0.9, 0.04, 2.0],
                       'joint': {'type': 'revolute', 'axis': [0, 0, 1],
                                 'origin': [-0.45, 0, 0], 'range': [0, 1.6]}},
                      handle]}


def test_office_door_loads_with_chain_poses(config_dir):
    model = load_object_model(config_dir / 'objects' / 'office_door.yaml')
    assert model.root == 'door'
    assert model.part_names == ['door', 'handle']
    np.testing.assert_allclose(model.object_M_part('handle').translation, [0.32, -0.07, 0.05])
    assert model.jointed_ancestor('handle').name == 'handle'


def test_revolute_joint_rotates_about_its_axis_through_origin():
    model = object_model_from_dict(_door())
    q = -0.5
    oMh = model.object_M_part_at('handle', {'handle': q})
    # the pivot point (origin in the handle frame) does not move
    pivot_zero = model.object_M_part('handle').act(np.array([0.05, 0, 0]))
    np.testing.assert_allclose(oMh.act(np.array([0.05, 0, 0])), pivot_zero, atol=1e-12)
    # and the rotation is q about the handle's y axis
    np.testing.assert_allclose(pin.log3(oMh.rotation), [0, q, 0], atol=1e-12)


def test_round_trip_through_dict():
    model = object_model_from_dict(_door())
    again = object_model_from_dict(model.to_dict())
    for name in model.part_names:
        assert again.object_M_part(name).isApprox(model.object_M_part(name))
        assert again.part(name).joint.range == model.part(name).joint.range


@pytest.mark.parametrize('override, message', [
    ({'parent': 'frame'}, "part 'handle'.parent: unknown parent 'frame'"),
    ({'size': [0.12, 0.0, 0.02]}, "part 'handle'.size: every extent must be > 0"),
    ({'joint': {'type': 'revolute', 'axis': [0, 0, 0]}}, "part 'handle'.joint.axis: must be"),
    ({'class': 'lever'}, "part 'handle'.class: unknown class 'lever'"),
    ({'joint': {'type': 'hinge', 'axis': [0, 1, 0]}}, "part 'handle'.joint.type"),
    ({'colour': 'red'}, "part 'handle': unknown field(s) colour"),
    ({'joint': {'type': 'prismatic', 'axis': [1, 0, 0], 'range': [0.2, 0.1]}},
     "part 'handle'.joint.range"),
])
def test_invalid_models_name_source_part_and_field(override, message):
    with pytest.raises(ObjectModelError) as err:
        object_model_from_dict(_door(**override), source='door.yaml')
    assert str(err.value).startswith('door.yaml: ')
    assert message in str(err.value)


def test_cycle_is_rejected():
    data = _door()
    data['parts'] += [{'name': 'a', 'parent': 'b', 'size': [1, 1, 1]},
                      {'name': 'b', 'parent': 'a', 'size': [1, 1, 1]}]
    with pytest.raises(ObjectModelError, match='cycle'):
        object_model_from_dict(data, source='x.yaml')


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(ObjectModelError, match='nothing.yaml: cannot read object model'):
        load_object_model(tmp_path / 'nothing.yaml')


def test_unknown_part_lists_known_parts():
    model = object_model_from_dict(_door())
    with pytest.raises(ObjectModelError, match='no part .knob. .parts: door, handle.'):
        model.part('knob')
