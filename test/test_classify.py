"""Automatic classification of object parts (001 §5.2.2, Fig. 12; DESIGN.md size classes)."""
import glob
from pathlib import Path

import pytest

from physint_ros.core.classify import (auto_classify, ClassificationError, classify,
                                       classify_all)
from physint_ros.core.hands import load_hand, SizeThresholds
from physint_ros.core.object_model import (load_object_model, object_model_from_dict,
                                           PART_CLASSES)


def _model(part, parent_size=(0.40, 0.05, 0.30)):
    """A wall panel (root, fixed) with one child `part` standing on its -y face."""
    part = {'parent': 'panel', **part}
    return object_model_from_dict({'name': 'thing', 'parts': [
        {'name': 'panel', 'size': list(parent_size)}, {'name': 'p', **part}]})


def _root(part):
    return object_model_from_dict({'name': 'thing', 'parts': [{'name': 'p', **part}]})


REVOLUTE_Y = {'type': 'revolute', 'axis': [0, 1, 0], 'origin': [0.05, 0, 0]}
CASES = [
    # door handle: elongated box on a revolute joint
    ('door_handle', _model({'size': [0.12, 0.02, 0.02], 'pose': {'xyz': [0, -0.07, 0]},
                            'joint': REVOLUTE_Y})),
    # fixed handle: hand-size box rigidly attached (no joint, or a fixed joint)
    ('fixed_handle', _model({'size': [0.02, 0.015, 0.15], 'pose': {'xyz': [0, -0.06, 0]}})),
    ('fixed_handle', _model({'size': [0.03, 0.03, 0.03], 'pose': {'xyz': [0, -0.05, 0]},
                             'joint': {'type': 'fixed'}})),
    # button: compact, prismatic, axis perpendicular to the parent face
    ('button', _model({'size': [0.03, 0.008, 0.03], 'pose': {'xyz': [0, -0.029, 0]},
                       'joint': {'type': 'prismatic', 'axis': [0, 1, 0]}})),
    ('button', _model({'size': [0.03, 0.008, 0.03], 'pose': {'xyz': [0, -0.029, 0]},
                       'joint': {'type': 'prismatic', 'axis': [0.3, 1, 0]}})),  # 17° off
    # knob: compact, revolute
    ('knob', _model({'size': [0.04, 0.025, 0.04], 'pose': {'xyz': [0, -0.0375, 0]},
                     'joint': {'type': 'revolute', 'axis': [0, -1, 0]}})),
    # slider: compact, prismatic, axis parallel to the parent face
    ('slider', _model({'size': [0.015, 0.02, 0.025], 'pose': {'xyz': [0, -0.035, 0]},
                       'joint': {'type': 'prismatic', 'axis': [1, 0, 0]}})),
    ('slider', _model({'size': [0.015, 0.02, 0.025], 'pose': {'xyz': [0, -0.035, 0]},
                       'joint': {'type': 'prismatic', 'axis': [0, 0, 1]}})),
    # door: a panel on a revolute or prismatic joint along one of its large dimensions
    ('door', _root({'size': [0.9, 0.04, 2.0],
                    'joint': {'type': 'revolute', 'axis': [0, 0, 1], 'origin': [-0.45, 0, 0]}})),
    ('door', _model({'size': [0.42, 0.018, 0.56], 'pose': {'xyz': [0, -0.04, 0]},
                     'joint': {'type': 'prismatic', 'axis': [1, 0, 0]}},
                    parent_size=(0.8, 0.35, 0.6))),
    # ... and the parts with no action of their own: a drawer front along its thin axis, a
    # bulky drawer box, a book tipping about an edge
    ('door', _model({'size': [0.56, 0.02, 0.26], 'pose': {'xyz': [0, -0.035, 0]},
                     'joint': {'type': 'prismatic', 'axis': [0, -1, 0]}},
                    parent_size=(0.6, 0.05, 0.9))),
    ('door', _model({'size': [0.4, 0.4, 0.2], 'pose': {'xyz': [0, -0.225, 0]},
                     'joint': {'type': 'prismatic', 'axis': [0, -1, 0]}})),
    ('door', _model({'size': [0.035, 0.20, 0.24], 'pose': {'xyz': [0, -0.125, 0]},
                     'joint': {'type': 'revolute', 'axis': [1, 0, 0],
                               'origin': [0, -0.1, -0.12]}})),
    # liftable: no parent, no joint, longest extent <= 0.30
    ('liftable', _root({'size': [0.05, 0.05, 0.05]})),
    ('liftable', _root({'size': [0.30, 0.08, 0.12]})),
    # fixed: large, attached or not
    ('fixed', _root({'size': [0.31, 0.08, 0.12]})),
    ('fixed', _root({'size': [0.8, 0.35, 0.6], 'joint': {'type': 'fixed'}})),
    ('fixed', _model({'size': [0.76, 0.28, 0.02], 'pose': {'xyz': [0, -0.165, 0]}})),
    ('fixed', _model({'size': [0.02, 0.30, 1.30], 'pose': {'xyz': [0, -0.175, 0]}})),
]


@pytest.mark.parametrize('expected, model', CASES,
                         ids=[f'{c}-{i}' for i, (c, _) in enumerate(CASES)])
def test_every_class_from_geometry_and_joint_alone(expected, model):
    part = 'p'
    assert model.part(part).declared_class is None
    assert auto_classify(model, part) == expected
    assert classify(model, part) == expected


def test_the_classes_cover_fig12():
    assert {c for c, _ in CASES} == {'door_handle', 'fixed_handle', 'button', 'knob', 'slider',
                                     'door', 'liftable', 'fixed'}


def test_declared_class_wins():
    model = object_model_from_dict({'name': 'thing', 'parts': [
        {'name': 'panel', 'size': [0.4, 0.05, 0.3]},
        {'name': 'p', 'parent': 'panel', 'size': [0.12, 0.02, 0.02], 'class': 'fixed',
         'pose': {'xyz': [0, -0.07, 0]}, 'joint': REVOLUTE_Y}]})
    assert auto_classify(model, 'p') == 'door_handle'
    assert classify(model, 'p') == 'fixed'


def test_thresholds_change_the_class():
    model = CASES[0][1]                       # a 0.12 x 0.02 x 0.02 door handle
    assert classify(model, 'p', SizeThresholds(elongated_ratio=8.0)) == 'door'
    assert classify(model, 'p', SizeThresholds(handle_max=0.10)) == 'door'
    box = _root({'size': [0.25, 0.1, 0.1]})
    assert classify(box, 'p', SizeThresholds(liftable_max=0.2)) == 'fixed'
    assert classify(box, 'p') == 'liftable'


def test_compact_prismatic_root_needs_a_declared_class():
    model = _root({'size': [0.03, 0.03, 0.01], 'joint': {'type': 'prismatic', 'axis': [0, 0, 1]}})
    with pytest.raises(ClassificationError, match="part 'p'.*declare its class"):
        classify(model, 'p')


EXPECTED = {
    'office_door': {'door': 'door', 'handle': 'door_handle'},
    'sliding_cabinet': {'body': 'fixed', 'door_left': 'door', 'handle_left': 'fixed_handle',
                        'door_right': 'door', 'handle_right': 'fixed_handle'},
    'chest_of_drawers': {'carcass': 'fixed', 'drawer_top': 'door',
                         'handle_top': 'fixed_handle', 'drawer_middle': 'door',
                         'handle_middle': 'fixed_handle', 'drawer_bottom': 'door',
                         'handle_bottom': 'fixed_handle'},
    'control_panel': {'panel': 'fixed', 'flush_button': 'button', 'mushroom_button': 'button',
                      'knob': 'knob', 'slider': 'slider'},
    'bookshelf': {'bottom': 'fixed', 'side_left': 'fixed', 'side_right': 'fixed',
                  'top': 'fixed', 'back': 'fixed', 'shelf_lower': 'fixed',
                  'shelf_upper': 'fixed', 'book_red': 'door', 'book_green': 'door',
                  'book_blue': 'door'},
    'small_box': {'box': 'liftable'},
    'large_box': {'box': 'liftable'},
}


def test_the_furniture_set_is_shipped(config_dir):
    names = {Path(p).stem for p in glob.glob(str(config_dir / 'objects' / '*.yaml'))}
    assert set(EXPECTED) <= names


def test_every_config_object_loads_and_every_part_has_a_class(config_dir):
    """Also the objects other modules ship (e.g. the grasp-selection bench's)."""
    paths = sorted(glob.glob(str(config_dir / 'objects' / '*.yaml')))
    assert paths
    for path in paths:
        model = load_object_model(path)
        classes = classify_all(model)
        assert list(classes) == model.part_names
        assert set(classes.values()) <= set(PART_CLASSES), path


@pytest.mark.parametrize('name', sorted(EXPECTED))
@pytest.mark.parametrize('hand', ['barrett', 'parallel_jaw', 'ideal'])
def test_config_objects_load_and_classify_as_intended(config_dir, name, hand):
    model = load_object_model(config_dir / 'objects' / f'{name}.yaml')
    assert model.name == name
    thresholds = load_hand(hand).thresholds
    assert classify_all(model, thresholds) == EXPECTED[name]
    # the geometry alone says the same (declared classes only document it)
    assert {p: auto_classify(model, p, thresholds) for p in model.part_names} == EXPECTED[name]
