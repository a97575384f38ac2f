"""Box geometry of the planner (physint_ros.core.geometry; 000 §IV-B, DESIGN.md)."""
import math

import numpy as np
import pinocchio as pin
import pytest

from physint_ros.core import geometry as geo
from physint_ros.core.hands import SizeThresholds
from physint_ros.core.object_model import load_object_model, object_model_from_dict

T = SizeThresholds()


def _door(handle_xyz=(0.32, -0.07, 0.05), handle_rpy=(0, 0, 0), handle_size=(0.12, 0.02, 0.02),
          world_rpy=(0, 0, 0)):
    return object_model_from_dict({
        'name': 'door', 'pose': {'xyz': [0.75, 0, 0], 'rpy': list(world_rpy)},
        'parts': [
            {'name': 'door', 'size': [0.9, 0.04, 2.0], 'pose': {'xyz': [0, 0, 1.0]},
             'joint': {'type': 'revolute', 'axis': [0, 0, 1], 'origin': [-0.45, 0, 0],
                       'range': [0, 1.6]}},
            {'name': 'handle', 'parent': 'door', 'size': list(handle_size),
             'pose': {'xyz': list(handle_xyz), 'rpy': list(handle_rpy)},
             'joint': {'type': 'revolute', 'axis': [0, 1, 0], 'origin': [0.05, 0, 0],
                       'range': [-0.8, 0]}}]})


def test_box_faces_local_centres_normals_areas():
    faces = geo.box_faces_local([0.12, 0.02, 0.04])
    assert [k for k, *_ in faces] == list(range(6))
    for k, centre, normal, area in faces:
        axis, sign = k // 2, (1 if k % 2 == 0 else -1)
        expected_normal = np.zeros(3)
        expected_normal[axis] = sign
        np.testing.assert_allclose(normal, expected_normal)
        np.testing.assert_allclose(centre, expected_normal * np.array([0.06, 0.01, 0.02]))
    areas = [a for *_, a in faces]
    np.testing.assert_allclose(areas, [0.0008, 0.0008, 0.0048, 0.0048, 0.0024, 0.0024])


def test_faces_in_O_are_the_local_faces_moved_by_oMp():
    model = _door(handle_rpy=(0.3, -0.2, 0.7))
    g = geo.part_geometry(model, 'handle')
    oMp = model.object_M_part('handle')
    assert len(g.faces) == 6
    for face in g.faces:
        np.testing.assert_allclose(face.center, oMp.act(face.center_part), atol=1e-12)
        np.testing.assert_allclose(face.normal, oMp.rotation @ face.normal_part, atol=1e-12)
        assert math.isclose(np.linalg.norm(face.normal), 1.0)
        # the centre lies on the box surface: half-extent along the normal in the part frame
        assert math.isclose(float(face.center_part @ face.normal_part),
                            g.half[face.axis], rel_tol=1e-12)
    # opposite faces are antiparallel and the sum of areas is the surface area
    for k in (0, 2, 4):
        np.testing.assert_allclose(g.faces[k].normal, -g.faces[k + 1].normal)
    s = g.size
    assert math.isclose(sum(f.area for f in g.faces),
                        2 * (s[0] * s[1] + s[1] * s[2] + s[0] * s[2]))


def test_handle_stands_on_the_door_front_with_a_gap(config_dir):
    model = load_object_model(config_dir / 'objects' / 'office_door.yaml')
    face = geo.support_face(model, 'handle')
    assert face.part == 'door' and face.label == '-y'
    np.testing.assert_allclose(face.normal, [0, -1, 0])
    np.testing.assert_allclose(face.center, [0, -0.02, 0])
    # handle box y in [-0.08, -0.06], door face at y = -0.02: 0.04 m clearance
    assert math.isclose(geo.clearance(model, 'handle'), 0.04, abs_tol=1e-12)
    assert geo.has_gap(model, 'handle', finger_thickness=0.025)
    assert not geo.has_gap(model, 'handle', finger_thickness=0.05)
    assert geo.support_face(model, 'door') is None
    assert geo.clearance(model, 'door') == math.inf


def test_clearance_of_a_rotated_child_uses_its_rotated_box():
    # the handle rolled 45° about its own long axis: its 0.02 x 0.02 section reaches
    # 0.01·√2 toward the door
    model = _door(handle_rpy=(math.pi / 4, 0, 0), handle_xyz=(0.32, -0.07, 0.05))
    expected = 0.07 - 0.02 - 0.5 * (0.02 * math.cos(math.pi / 4) + 0.02 * math.sin(math.pi / 4))
    assert math.isclose(geo.clearance(model, 'handle'), expected, abs_tol=1e-12)
    assert geo.support_face(model, 'handle').label == '-y'


def test_sunk_part_has_negative_clearance_and_still_finds_its_face():
    model = _door(handle_xyz=(0.32, -0.025, 0.05))        # box y in [-0.035, -0.015]
    assert geo.support_face(model, 'handle').label == '-y'
    assert math.isclose(geo.clearance(model, 'handle'), -0.005, abs_tol=1e-12)
    assert not geo.has_gap(model, 'handle', 0.0)


def test_handle_overhanging_the_door_edge_still_stands_on_the_front():
    # centre x = 0.44 of a 0.45 half-width door: the box reaches 0.05 past the edge face,
    # 0.06 off the front; the front wins because the projected centre lies on it
    model = _door(handle_xyz=(0.44, -0.07, 0.05))
    assert geo.support_face(model, 'handle').label == '-y'
    model = _door(handle_xyz=(0.44, -0.07, 0.05), handle_size=(0.30, 0.02, 0.02))
    assert geo.support_face(model, 'handle').label == '-y'


def test_support_face_on_top_of_a_shelf(config_dir):
    model = load_object_model(config_dir / 'objects' / 'bookshelf.yaml')
    face = geo.support_face(model, 'book_red')
    assert face.part == 'shelf_upper' and face.label == '+z'
    assert abs(geo.clearance(model, 'book_red')) < 1e-12


@pytest.mark.parametrize('size, expected', [
    ((0.12, 0.02, 0.02), 'elongated'),
    ((0.06, 0.02, 0.015), 'elongated'),   # exactly 3x the second: elongated
    ((0.02, 0.15, 0.03), 'elongated'),    # axis order does not matter
    ((0.03, 0.03, 0.01), 'compact'),
    ((0.08, 0.04, 0.03), 'compact'),      # longest exactly compact_max
    ((0.081, 0.04, 0.03), 'other'),
    ((0.5, 0.4, 0.3), 'other'),
])
def test_size_classes_of_attached_parts(size, expected):
    assert geo.size_class(size, T) == expected


@pytest.mark.parametrize('size, expected', [
    ((0.05, 0.05, 0.05), 'small'), ((0.06, 0.01, 0.01), 'small'),
    ((0.061, 0.03, 0.03), 'large'), ((0.20, 0.08, 0.12), 'large')])
def test_size_classes_of_liftables(size, expected):
    assert geo.size_class(size, T, liftable=True) == expected


def test_size_thresholds_come_from_the_hand():
    tight = SizeThresholds(elongated_ratio=5.0, compact_max=0.02, small_max=0.04)
    assert geo.size_class((0.12, 0.03, 0.02), T) == 'elongated'
    assert geo.size_class((0.12, 0.03, 0.02), tight) == 'other'
    assert geo.size_class((0.03, 0.03, 0.01), tight) == 'other'
    assert geo.size_class((0.05, 0.05, 0.05), tight, liftable=True) == 'large'
    assert geo.is_panel((0.9, 0.04, 2.0), T) and not geo.is_panel((0.12, 0.02, 0.02), T)


def test_direction_relation_drawer_perpendicular_sliding_door_parallel(config_dir):
    chest = load_object_model(config_dir / 'objects' / 'chest_of_drawers.yaml')
    face = geo.support_face(chest, 'handle_top')
    _, drawer_axis = geo.joint_axis(chest, 'drawer_top')
    assert geo.direction_relation(drawer_axis, face) == 'perpendicular'
    cabinet = load_object_model(config_dir / 'objects' / 'sliding_cabinet.yaml')
    face = geo.support_face(cabinet, 'handle_left')
    _, door_axis = geo.joint_axis(cabinet, 'door_left')
    assert geo.direction_relation(door_axis, face) == 'parallel'
    # the 45° boundary, and no face for a root
    assert geo.direction_relation([0, -1, 1.0 - 1e-9], face) == 'perpendicular'
    assert geo.direction_relation([0, -1, 1.0 + 1e-6], face) == 'parallel'
    assert geo.direction_relation([0, 0, 1], None) is None


def _centre_velocity(model, dof, part, h=1e-6):
    """Slow reference: finite difference of the part's centre under the joint of `dof`."""
    plus = model.object_M_part_at(part, {dof: h}).translation
    minus = model.object_M_part_at(part, {dof: -h}).translation
    return (plus - minus) / (2 * h)


def test_rotational_task_direction_of_the_door_handle(config_dir):
    model = load_object_model(config_dir / 'objects' / 'office_door.yaml')
    t_plus, face, speed = geo.rotational_task_direction(model, 'handle', 'handle')
    # the largest faces perpendicular to the handle's Y axis are ±z (0.12 x 0.02); turning
    # up (q > 0) moves the centre up: the handle is 0.05 m from its pivot
    assert face.part == 'handle' and face.label in ('+z', '-z')
    np.testing.assert_allclose(t_plus, [0, 0, 1], atol=1e-12)
    velocity = _centre_velocity(model, 'handle', 'handle')
    assert float(velocity @ t_plus) > 0
    assert math.isclose(speed, float(velocity @ t_plus), rel_tol=1e-6)


def test_rotational_task_direction_of_the_door_from_the_handle(config_dir):
    model = load_object_model(config_dir / 'objects' / 'office_door.yaml')
    t_plus, face, _ = geo.rotational_task_direction(model, 'door', 'handle')
    assert face.part == 'door' and face.label in ('+y', '-y')   # 0.9 x 2.0 faces
    np.testing.assert_allclose(t_plus, [0, 1, 0], atol=1e-12)   # opening pushes the handle
    assert float(_centre_velocity(model, 'door', 'handle') @ t_plus) > 0


def test_rotational_task_direction_rejects_a_centre_on_the_axis(config_dir):
    model = load_object_model(config_dir / 'objects' / 'control_panel.yaml')
    with pytest.raises(ValueError, match='knob'):
        geo.rotational_task_direction(model, 'knob', 'knob')


def test_joint_axis_in_O(config_dir):
    model = load_object_model(config_dir / 'objects' / 'office_door.yaml')
    point, axis = geo.joint_axis(model, 'handle')
    np.testing.assert_allclose(point, [0.37, -0.07, 0.05])
    np.testing.assert_allclose(axis, [0, 1, 0])
    with pytest.raises(ValueError, match='no moving joint'):
        geo.joint_axis(load_object_model(config_dir / 'objects' / 'small_box.yaml'), 'box')


def test_world_up_in_O():
    np.testing.assert_allclose(geo.world_up(_door(world_rpy=(0, 0, 2.0))), [0, 0, 1],
                               atol=1e-12)
    # rolled 90° about world x: world +Z is O's -Y
    np.testing.assert_allclose(geo.world_up(_door(world_rpy=(math.pi / 2, 0, 0))),
                               [0, 1, 0], atol=1e-12)


def _random_tree(rng, n):
    parts = [{'name': 'p0', 'size': [0.5, 0.4, 0.3]}]
    for i in range(1, n):
        parts.append({'name': f'p{i}', 'parent': f'p{rng.integers(0, i)}',
                      'size': rng.uniform(0.02, 0.3, 3).tolist(),
                      'pose': {'xyz': rng.uniform(-0.4, 0.4, 3).tolist(),
                               'rpy': rng.uniform(-3, 3, 3).tolist()}})
    return object_model_from_dict({'name': 'tree', 'parts': parts})


def _hits_by_sampling(model, start, end, exclude=()):
    """Slow reference: sample the segment densely and test each point in each box."""
    s = np.linspace(0.0, 1.0, 4001)[:, None]
    points = start + s * (end - start)
    out = []
    for name in model.part_names:
        if name in exclude:
            continue
        g = geo.part_geometry(model, name)
        local = (points - g.center) @ g.R
        if np.any(np.all(np.abs(local) < g.half - 1e-4, axis=1)):
            out.append(name)
    return out


@pytest.mark.parametrize('n', [6, 40])   # the plain-Python and the vectorised path
def test_segment_hits_agree_with_dense_sampling(n):
    rng = np.random.default_rng(7)
    model = _random_tree(rng, n)
    disagreements = 0
    for _ in range(60):
        start, end = rng.uniform(-0.8, 0.8, 3), rng.uniform(-0.8, 0.8, 3)
        exact = set(geo.segment_hits(model, start, end))
        sampled = set(_hits_by_sampling(model, start, end))
        # sampling can only miss grazing hits, never invent one
        assert sampled <= exact
        disagreements += len(exact - sampled)
    assert disagreements <= 2


def test_segment_hits_touching_or_sliding_along_a_face_is_not_entering(config_dir):
    model = load_object_model(config_dir / 'objects' / 'office_door.yaml')
    # along the door front face plane (y = -0.02): touching, not entering
    assert geo.segment_hits(model, [-0.3, -0.02, 0.0], [0.3, -0.02, 0.0]) == []
    assert geo.segment_hits(model, [-0.3, -0.019, 0.0], [0.3, -0.019, 0.0]) == ['door']
    # exclusion and a segment through both boxes
    assert geo.segment_hits(model, [0.32, -0.2, 0.05], [0.32, 0.2, 0.05]) == ['door', 'handle']
    assert geo.segment_hits(model, [0.32, -0.2, 0.05], [0.32, 0.2, 0.05],
                            exclude=('handle',)) == ['door']


def test_geometry_is_cached_per_model():
    model = _door()
    first = geo.part_geometry(model, 'handle')
    assert geo.part_geometry(model, 'handle') is first
    other = _door(handle_xyz=(0.30, -0.07, 0.05))
    assert geo.part_geometry(other, 'handle') is not first
    np.testing.assert_allclose(geo.part_geometry(other, 'handle').center, [0.30, -0.07, 0.05])
    moved = model.with_world_pose(pin.SE3(pin.rpy.rpyToMatrix(math.pi / 2, 0, 0),
                                          np.zeros(3)))
    np.testing.assert_allclose(geo.world_up(moved), [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(geo.world_up(model), [0, 0, 1], atol=1e-12)
