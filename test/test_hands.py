"""Hand configs, adaptors (001 §5.1, Fig. 10) and the ideal preshapes."""
import copy
import math
import os

import numpy as np
import pinocchio as pin
import pytest
import yaml

from physint_msgs_py.records import PRESHAPES
from physint_ros.core.hands import (GraspFit, GraspInfeasible, hand_from_dict,
                                    HandConfigError, ideal_hand, load_hand, SizeThresholds)
from physint_ros.core.preshapes import ideal_preshape, IDEAL_PRESHAPES

BARRETT_JOINTS = {'spread', 'f1_prox', 'f1_dist', 'f2_prox', 'f2_dist', 'f3_prox', 'f3_dist'}


@pytest.fixture
def barrett_yaml(config_dir):
    return yaml.safe_load((config_dir / 'hands' / 'barrett.yaml').read_text())


def _emh(entry):
    return pin.SE3(pin.rpy.rpyToMatrix(*entry.get('rpy', [0, 0, 0])),
                   np.array(entry.get('xyz', [0, 0, 0]), dtype=float))


def test_eight_ideal_preshapes_with_their_rules():
    assert tuple(IDEAL_PRESHAPES) == PRESHAPES
    prehensile = {n for n, p in IDEAL_PRESHAPES.items() if p.prehensile}
    assert prehensile == {'cylindrical_power', 'cylindrical_precision', 'pinch', 'lateral'}
    kinds = {n: p.kind for n, p in IDEAL_PRESHAPES.items()}
    assert {n for n, k in kinds.items() if k == 'power'} == {'hook_power', 'cylindrical_power'}
    assert {n for n, k in kinds.items() if k == 'one_finger'} == {'one_finger_frontal',
                                                                  'one_finger_precision'}
    # 001 §5.4.1: power frees wy, precision wx, one-finger wz (index 4, 3, 5 of [v; w])
    for name, p in IDEAL_PRESHAPES.items():
        free = {'power': 4, 'precision': 3, 'one_finger': 5}[p.kind]
        assert p.Sc == tuple(0 if i == free else 1 for i in range(6)), name
        assert p.free_rotation == ('wx', 'wy', 'wz')[free - 3]
        assert p.description
        assert p.ideal_eMh.translation[2] > 0.05   # H beyond the flange, along its Z
    with pytest.raises(ValueError, match="unknown ideal preshape 'grip'"):
        ideal_preshape('grip')


def test_barrett_adaptor_follows_fig10(barrett_yaml):
    hand = load_hand('barrett')
    assert hand.name == 'barrett'
    for preshape in PRESHAPES:
        expected = 'cylindrical_precision' if preshape in ('pinch', 'lateral') else preshape
        assert hand.posture_name(preshape) == expected
        entry = barrett_yaml['postures'][expected]
        assert hand.joint_targets(preshape) == {k: float(v) for k, v in entry['joints'].items()}
        assert hand.close_targets(preshape) == {k: float(v)
                                                for k, v in (entry.get('close') or {}).items()}
        assert set(hand.joint_targets(preshape)) <= BARRETT_JOINTS
        assert isinstance(hand.eMh(preshape), pin.SE3)
        assert hand.eMh(preshape).isApprox(_emh(entry['hand_frame']), 1e-12)
    # what the planner and the F/T compensation read
    assert hand.finger_thickness == barrett_yaml['finger_thickness']
    assert hand.thresholds == SizeThresholds(**barrett_yaml['size_thresholds'])
    assert hand.mass == barrett_yaml['mass']
    np.testing.assert_allclose(hand.center_of_mass, barrett_yaml['center_of_mass'])
    assert hand.ft_sensor.isApprox(_emh(barrett_yaml['ft_sensor']))


def test_parallel_jaw_maps_everything_to_its_one_posture():
    hand = load_hand('parallel_jaw')
    assert {hand.posture_name(p) for p in PRESHAPES} == {'precision'}
    assert hand.joint_targets('hook_power') == hand.joint_targets('lateral')
    assert hand.finger_thickness == 0.015


def test_ideal_hand_is_the_identity_mapping():
    hand = load_hand('ideal')
    assert hand is load_hand('ideal') and hand.name == 'ideal'
    for preshape, p in IDEAL_PRESHAPES.items():
        assert hand.posture_name(preshape) == preshape
        assert hand.eMh(preshape).isApprox(p.ideal_eMh)
        assert hand.joint_targets(preshape) == {}
    assert hand.finger_thickness == 0.025
    assert hand.thresholds == SizeThresholds()
    assert ideal_hand().mapping == hand.mapping


def test_returned_targets_are_copies():
    hand = load_hand('barrett')
    targets = hand.joint_targets('hook_power')
    targets['spread'] = 99.0
    assert hand.joint_targets('hook_power')['spread'] != 99.0


def _write(tmp_path, data, name='hand.yaml'):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize('edit, field', [
    (lambda d: d.pop('finger_thickness'), 'finger_thickness: required'),
    (lambda d: d.update(finger_thickness=-0.01), 'finger_thickness: must be > 0'),
    (lambda d: d.update(finger_thickness='thick'), 'finger_thickness: expected a finite number'),
    (lambda d: d.update(mass=-1), 'mass: must be >= 0'),
    (lambda d: d.update(center_of_mass=[0, 0]), 'center_of_mass: expected a list of 3'),
    (lambda d: d['adaptor'].pop('lateral'), 'adaptor: no posture for ideal preshape(s) lateral'),
    (lambda d: d['adaptor'].update(pinch='pinch'), "adaptor.pinch: unknown posture 'pinch'"),
    (lambda d: d['adaptor'].update(grip='hook_power'), 'adaptor: unknown ideal preshape(s) grip'),
    (lambda d: d['postures']['hook_power'].pop('hand_frame'),
     'postures.hook_power.hand_frame: required'),
    (lambda d: d['postures']['hook_power'].update(hand_frame={'xyz': [0, 0]}),
     'postures.hook_power.hand_frame.xyz: expected a list of 3'),
    (lambda d: d['postures']['hook_power'].update(hand_frame={'xzy': [0, 0, 0]}),
     'postures.hook_power.hand_frame: unknown field(s) xzy'),
    (lambda d: d['postures']['hook_power']['joints'].update(spread='wide'),
     'postures.hook_power.joints.spread: expected a finite number'),
    (lambda d: d['postures']['hook_power'].pop('joints'), 'postures.hook_power.joints: required'),
    (lambda d: d['size_thresholds'].update(compact=0.1), 'size_thresholds: unknown field(s)'),
    (lambda d: d['postures']['hook_power'].update(contact='grip'),
     'postures.hook_power.contact: expected one of enclose, hook, face, point'),
    (lambda d: d['postures']['pull_hook'].update(opening=-0.01),
     'postures.pull_hook.opening: must be > 0'),
    (lambda d: d['postures']['pull_hook'].update(center_of_mass=[0, 0]),
     'postures.pull_hook.center_of_mass: expected a list of 3'),
    (lambda d: d['adaptor'].update(lateral=[]), 'adaptor.lateral: expected a posture name or '
                                                'a non-empty list'),
    (lambda d: d['adaptor'].update(lateral=['cylindrical_precision', 'thumb']),
     "adaptor.lateral: unknown posture 'thumb'"),
    (lambda d: d.update(max_turn_rad=0), 'max_turn_rad: must be > 0'),
    (lambda d: d['geometry'].update(finger_width=0), 'geometry.finger_width: must be > 0'),
    (lambda d: d['geometry'].update(distal_length='long'),
     'geometry.distal_length: expected a finite number'),
    (lambda d: d['size_thresholds'].update(small_max=0.5), 'size_thresholds.small_max'),
    (lambda d: d.update(splay={'f1_prox': 'wide'}), 'splay.f1_prox: expected a finite number'),
    (lambda d: d.update(splay=[-0.6]), 'splay: expected a mapping'),
])
def test_invalid_hand_configs_name_file_and_field(tmp_path, barrett_yaml, edit, field):
    data = copy.deepcopy(barrett_yaml)
    edit(data)
    path = _write(tmp_path, data)
    with pytest.raises(HandConfigError) as err:
        load_hand(path)
    assert str(err.value).startswith(f'{path}: ')
    assert field in str(err.value)


def test_the_splay_is_read_for_the_regrasp(barrett_yaml):
    """The regrasp opens the fingers past the preshape to the hand's `splay` (proximals
    turned outward to their -0.6 rad limit); a hand without one has none."""
    hand = hand_from_dict(barrett_yaml, 'barrett.yaml')
    assert dict(hand.splay) == {'f1_prox': -0.6, 'f2_prox': -0.6, 'f3_prox': -0.6}
    bare = copy.deepcopy(barrett_yaml)
    del bare['splay']
    assert dict(hand_from_dict(bare).splay) == {}


def test_finger_size_is_read_from_the_geometry(barrett_yaml):
    """The grasp controller's edge search needs the finger footprint (geometry)."""
    hand = hand_from_dict(barrett_yaml, 'barrett.yaml')
    assert (hand.distal_length, hand.finger_width) == (0.056, 0.022)
    bare = copy.deepcopy(barrett_yaml)
    del bare['geometry']
    assert hand_from_dict(bare).finger_width == 0.0


def test_missing_and_unparsable_hand_files(tmp_path):
    with pytest.raises(HandConfigError, match='no hand config .robotiq.'):
        load_hand('robotiq')
    with pytest.raises(HandConfigError, match=r'no hand config .barrett.*looked at'):
        load_hand('barrett', hands_dir=tmp_path / 'nowhere')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('postures: [unclosed')
    with pytest.raises(HandConfigError, match='bad.yaml: not valid YAML'):
        load_hand(bad)
    with pytest.raises(HandConfigError, match='hand config: expected a mapping'):
        hand_from_dict([1, 2], 'list.yaml')


def test_hands_dir_and_reload_on_change(tmp_path, barrett_yaml):
    data = copy.deepcopy(barrett_yaml)
    data['name'] = 'mine'
    data['finger_thickness'] = 0.03
    path = _write(tmp_path, data, 'mine.yaml')
    hand = load_hand('mine', hands_dir=tmp_path)
    assert (hand.name, hand.finger_thickness) == ('mine', 0.03)
    assert load_hand('mine', hands_dir=tmp_path) is hand          # parsed once
    data['finger_thickness'] = 0.04
    path.write_text(yaml.safe_dump(data))
    stat = path.stat()
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 1_000_000))
    assert math.isclose(load_hand('mine', hands_dir=tmp_path).finger_thickness, 0.04)


def test_unread_keys_are_left_to_the_emulator(tmp_path, barrett_yaml):
    data = copy.deepcopy(barrett_yaml)
    data['emulator_tuning'] = {'anything': 1}
    data['postures']['hook_power']['speed'] = 2.0
    assert load_hand(_write(tmp_path, data)).posture_name('hook_power') == 'hook_power'


def test_barrett_postures_are_chosen_by_what_the_part_needs():
    """The adaptor alternatives (config/hands/barrett.yaml): the palm push unless the hand
    must reach behind the part (then the pull hook, if the gap takes its distal links);
    the lateral stand-ins by width (33 mm opening) and by the task (a turn needs a face)."""
    hand = load_hand('barrett')
    assert hand.posture_names('hook_power') == ('hook_power', 'pull_hook')
    front = GraspFit(width=0.02, depth=0.02)
    assert hand.select('hook_power', front)[0].name == 'hook_power'
    behind = GraspFit(width=0.015, depth=0.015, behind=True, gap=0.035)
    posture, notes = hand.select('hook_power', behind)
    assert posture.name == 'pull_hook' and 'cannot reach behind' in notes[0]
    with pytest.raises(GraspInfeasible, match=r"'pull_hook': the 10 mm gap .* 25 mm"):
        hand.select('hook_power', GraspFit(0.015, 0.015, behind=True, gap=0.01))
    assert hand.select('lateral', GraspFit(0.02, 0.02))[0].name == 'cylindrical_precision'
    wide = GraspFit(0.04, 0.02)
    assert hand.select('lateral', wide)[0].name == 'one_finger_frontal'
    assert hand.select('lateral', GraspFit(0.04, 0.025, twist=True))[0].name == \
        'one_finger_frontal'                          # the tip's end face carries the twist
    with pytest.raises(GraspInfeasible, match=r"cylindrical_power grasp: posture "
                                              r"'cylindrical_power': the part is 80 mm wide"):
        hand.select('cylindrical_power', GraspFit(0.08, 0.08))
    for preshape in PRESHAPES:                        # the ideal hand has no limits
        assert ideal_hand().select(preshape, GraspFit(1.0, 1.0, True, 0.0, True))[1] == []


def test_posture_centre_of_mass_for_the_gravity_compensation(barrett_yaml):
    hand = load_hand('barrett')
    np.testing.assert_allclose(hand.posture_center_of_mass('pull_hook'),
                               barrett_yaml['postures']['pull_hook']['center_of_mass'])
    np.testing.assert_allclose(hand.posture_center_of_mass('nonexistent'),
                               barrett_yaml['center_of_mass'])
    assert hand.max_turn_rad == pytest.approx(1.5708)
