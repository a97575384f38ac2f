"""URDF / MJCF import as box-tree models (physint_ros.importers, physint-import; issue 13).

The judge is a round trip: a small cabinet (a carcass, a hinged door with a fixed bar
handle, a drawer with a fixed pull) written by hand as YAML, and the same cabinet written
as URDF and as MJCF (degrees and radians) with the body frames where those formats put
them (at the hinge, turned, geometry offset inside the body, the pull as a cylinder or a
`fromto` capsule). The imported models must have the YAML's parts, sizes, world poses at
zero and at non-zero joint values (the model's own kinematics), joints and dynamics, and
the planner must give the same grasp on them.
"""
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from physint_msgs_py.records import TaskRequest
from physint_ros.cli.import_model import main as import_main
from physint_ros.core.classify import classify_all
from physint_ros.core.object_model import (load_object_model, object_model_from_dict,
                                           ObjectModelError)
from physint_ros.core.planner import plan, PlanningError
from physint_ros.core.scenario import load_object_models, load_scenario
from physint_ros.core.se3 import se3_from_xyz_rpy
from physint_ros.importers import import_model, import_model_dict, ModelImportError
from physint_ros.importers.shapes import canonical_box, points_obb, primitive_obb

YAW = 0.2                                   # the carcass is turned in the world (rad)
CARCASS = se3_from_xyz_rpy([0.0, 0.0, 0.45], [0.0, 0.0, YAW])     # world_M_carcass box
HINGE = np.array([-0.29, -0.235, 0.2])      # door hinge line point, carcass box frame
DRAWER = np.array([0.0, -0.235, -0.25])     # drawer centre, carcass box frame

CABINET = {
    'name': 'cabinet',
    'pose': {'xyz': [0, 0, 0], 'rpy': [0, 0, 0]},
    'parts': [
        {'name': 'carcass', 'size': [0.6, 0.45, 0.9],
         'pose': {'xyz': [0, 0, 0.45], 'rpy': [0, 0, YAW]}},
        {'name': 'door', 'parent': 'carcass', 'size': [0.28, 0.02, 0.4],
         'pose': {'xyz': [-0.15, -0.235, 0.2]},
         'joint': {'type': 'revolute', 'axis': [0, 0, -1], 'origin': [-0.14, 0, 0],
                   'range': [0, 1.5]},
         'dynamics': {'damping': 1.5, 'friction': 0.3, 'spring': 0.8, 'rest': 0.1}},
        {'name': 'handle', 'parent': 'door', 'size': [0.02, 0.02, 0.14],
         'pose': {'xyz': [0.10, -0.05, 0.0]}},
        {'name': 'drawer', 'parent': 'carcass', 'size': [0.56, 0.02, 0.2],
         'pose': {'xyz': DRAWER.tolist()},
         'joint': {'type': 'prismatic', 'axis': [0, -1, 0], 'range': [0, 0.35]},
         'dynamics': {'damping': 4.0, 'friction': 1.5}},
        {'name': 'pull', 'parent': 'drawer', 'size': [0.14, 0.015, 0.015],
         'pose': {'xyz': [0, -0.0525, 0]}},
    ]}


def _v(values) -> str:
    return ' '.join(repr(float(v)) for v in values)


def _urdf_cabinet(extra_links: str = '') -> str:
    """The cabinet as URDF: link frames at the joints (the door's at its hinge), boxes
    placed by <origin> inside the links, the pull a cylinder along x."""
    hinge = CARCASS * se3_from_xyz_rpy(HINGE, [0, 0, 0])
    drawer = CARCASS * se3_from_xyz_rpy(DRAWER, [0, 0, 0])
    return f"""<?xml version="1.0"?>
<robot name="cabinet">
  <material name="oak"><texture filename="textures/missing_oak.png"/></material>
  <link name="carcass">
    <visual><origin xyz="0 0 0.45" rpy="0 0 {YAW!r}"/>
      <geometry><box size="0.6 0.45 0.9"/></geometry><material name="oak"/></visual>
    <collision><origin xyz="0 0 0.45" rpy="0 0 {YAW!r}"/>
      <geometry><box size="0.6 0.45 0.9"/></geometry></collision>
  </link>
  <link name="door">
    <collision><origin xyz="0.14 0 0"/>
      <geometry><box size="0.28 0.02 0.4"/></geometry></collision>
  </link>
  <link name="handle">
    <visual><geometry><box size="0.02 0.02 0.14"/></geometry></visual>
  </link>
  <link name="drawer">
    <collision><geometry><box size="0.56 0.02 0.2"/></geometry></collision>
  </link>
  <link name="pull">
    <collision><origin rpy="0 {math.pi / 2!r} 0"/>
      <geometry><cylinder radius="0.0075" length="0.14"/></geometry></collision>
  </link>
  <joint name="hinge" type="revolute"><parent link="carcass"/><child link="door"/>
    <origin xyz="{_v(hinge.translation)}" rpy="0 0 {YAW!r}"/><axis xyz="0 0 -1"/>
    <limit lower="0" upper="1.5" effort="10" velocity="1"/>
    <dynamics damping="1.5" friction="0.3"/></joint>
  <joint name="handle_fixed" type="fixed"><parent link="door"/><child link="handle"/>
    <origin xyz="0.24 -0.05 0"/></joint>
  <joint name="slide" type="prismatic"><parent link="carcass"/><child link="drawer"/>
    <origin xyz="{_v(drawer.translation)}" rpy="0 0 {YAW!r}"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.35" effort="10" velocity="1"/>
    <dynamics damping="4" friction="1.5"/></joint>
  <joint name="pull_fixed" type="fixed"><parent link="drawer"/><child link="pull"/>
    <origin xyz="0 -0.0525 0"/></joint>
  {extra_links}
</robot>
"""


def _mjcf_cabinet(degrees: bool = True, door_extra: str = '', assets: str = '') -> str:
    """The cabinet as MJCF: the door body at the hinge and turned 90 deg about z, its panel
    and the handle as two geoms of that body (the handle a rigid child part), the pull a
    `fromto` capsule geom of the drawer body; angles in degrees (MJCF's default) or
    radians (<compiler angle="radian">)."""
    a = math.degrees if degrees else float
    compiler = '' if degrees else '<compiler angle="radian"/>'
    return f"""<mujoco model="cabinet">
  {compiler}
  <asset><texture name="oak" type="2d" file="textures/missing_oak.png"/>
    <material name="oak" texture="oak"/>{assets}</asset>
  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.1"/>
    <body name="carcass" pos="0 0 0.45" euler="0 0 {a(YAW)!r}">
      <geom type="box" size="0.3 0.225 0.45" material="oak"/>
      <body name="door" pos="{_v(HINGE)}" euler="0 0 {a(math.pi / 2)!r}">
        <joint name="hinge" type="hinge" axis="0 0 -1" range="0 {a(1.5)!r}" damping="1.5"
               frictionloss="0.3" stiffness="0.8" springref="{a(0.1)!r}"/>
        <geom name="panel" type="box" size="0.14 0.01 0.2" pos="0 -0.14 0"
              euler="0 0 {a(-math.pi / 2)!r}"/>
        <geom name="handle" type="box" size="0.01 0.01 0.07" pos="-0.05 -0.24 0"
              euler="0 0 {a(-math.pi / 2)!r}"/>
        {door_extra}
      </body>
      <body name="drawer" pos="{_v(DRAWER)}">
        <joint name="slide" type="slide" axis="0 -1 0" range="0 0.35" damping="4"
               frictionloss="1.5"/>
        <geom type="box" size="0.28 0.01 0.1"/>
        <geom name="pull" type="capsule" size="0.0075"
              fromto="-0.0625 -0.0525 0 0.0625 -0.0525 0"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.fixture
def yaml_cabinet():
    return object_model_from_dict(CABINET, 'cabinet.yaml')


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _without_spring(data: dict) -> dict:
    """The cabinet as URDF can say it: URDF has no joint stiffness or spring rest."""
    out = yaml.safe_load(yaml.safe_dump(data))
    for part in out['parts']:
        for key in ('spring', 'rest'):
            part.get('dynamics', {}).pop(key, None)
    return out


def assert_same_model(imported, reference, q=None):
    """Same part names, parents, sizes, world poses (at zero and at q), joints, dynamics."""
    assert sorted(imported.part_names) == sorted(reference.part_names)
    assert imported.root == reference.root
    q = q or {}
    for ref in reference:
        got = imported.part(ref.name)
        assert got.parent == ref.parent, ref.name
        np.testing.assert_allclose(got.size, ref.size, atol=1e-9, err_msg=ref.name)
        for values in ({}, q):
            w_got = imported.world_M_object() * imported.object_M_part_at(ref.name, values)
            w_ref = reference.world_M_object() * reference.object_M_part_at(ref.name, values)
            np.testing.assert_allclose(w_got.homogeneous, w_ref.homogeneous, atol=1e-9,
                                       err_msg=f'{ref.name} at {values}')
        np.testing.assert_allclose(
            (imported.world_M_object() * imported.object_M_part(ref.name)).homogeneous,
            (reference.world_M_object() * reference.object_M_part(ref.name)).homogeneous,
            atol=1e-9)
        if ref.joint is None:
            assert got.joint is None or not got.joint.moves, ref.name
            continue
        assert got.joint.type == ref.joint.type, ref.name
        np.testing.assert_allclose(got.joint.axis, ref.joint.axis, atol=1e-9)
        if ref.joint.type == 'revolute':
            np.testing.assert_allclose(got.joint.origin, ref.joint.origin, atol=1e-9)
        np.testing.assert_allclose(got.joint.range, ref.joint.range, atol=1e-9)
        for key in ('damping', 'friction', 'spring', 'rest', 'mass'):
            assert getattr(got.dynamics, key) == pytest.approx(getattr(ref.dynamics, key),
                                                               abs=1e-9), (ref.name, key)


# --- round trip -----------------------------------------------------------------------------
def test_urdf_cabinet_imports_as_the_hand_written_model(tmp_path):
    reference = object_model_from_dict(_without_spring(CABINET))
    model = import_model(_write(tmp_path, 'cabinet.urdf', _urdf_cabinet()))
    assert model.name == 'cabinet'
    assert_same_model(model, reference, {'door': 0.7, 'drawer': 0.2})
    assert classify_all(model) == classify_all(reference)


@pytest.mark.parametrize('degrees', [True, False], ids=['degrees', 'radians'])
def test_mjcf_cabinet_imports_as_the_hand_written_model(tmp_path, yaml_cabinet, degrees):
    model = import_model(_write(tmp_path, 'cabinet.xml', _mjcf_cabinet(degrees)))
    assert model.name == 'cabinet'
    assert_same_model(model, yaml_cabinet, {'door': 0.7, 'drawer': 0.2})
    assert classify_all(model) == classify_all(yaml_cabinet)


def test_mjcf_degrees_and_radians_give_the_same_numbers(tmp_path):
    deg = import_model_dict(_write(tmp_path, 'deg.xml', _mjcf_cabinet(True)))
    rad = import_model_dict(_write(tmp_path, 'rad.xml', _mjcf_cabinet(False)))
    door = {p['name']: p for p in deg['parts']}['door']
    assert door['joint']['range'] == pytest.approx([0.0, 1.5], abs=1e-9)   # 85.9 deg -> rad
    assert door['dynamics']['rest'] == pytest.approx(0.1, abs=1e-9)       # springref too
    for a, b in zip(deg['parts'], rad['parts']):
        assert a['name'] == b['name']
        np.testing.assert_allclose(a['pose']['rpy'], b['pose']['rpy'], atol=1e-9)
        if 'joint' in a:
            np.testing.assert_allclose(a['joint']['range'], b['joint']['range'], atol=1e-9)


@pytest.mark.parametrize('request_kw', [
    {'part': 'pull', 'action': 'push'},                       # opens the drawer
    {'part': 'handle', 'action': 'push'},                     # opens the door
    {'part': 'handle', 'action': 'push', 'hand': 'barrett'},
    {'part': 'pull', 'action': 'push', 'sense_unknown': True, 'task_frame': 'joint_axis'},
], ids=['pull', 'handle', 'handle-barrett', 'pull-unknown-joint-axis'])
@pytest.mark.parametrize('fmt', ['urdf', 'mjcf'])
def test_imported_cabinet_plans_like_the_hand_written_one(tmp_path, yaml_cabinet, fmt,
                                                          request_kw):
    text = _urdf_cabinet() if fmt == 'urdf' else _mjcf_cabinet()
    model = import_model(_write(tmp_path, f'cabinet.{"urdf" if fmt == "urdf" else "xml"}',
                                text))
    got = plan(model, TaskRequest(object=model.name, **request_kw))
    want = plan(yaml_cabinet, TaskRequest(object=yaml_cabinet.name, **request_kw))
    assert (got.part_class, got.preshape, got.hand_posture, got.approach) == \
        (want.part_class, want.preshape, want.hand_posture, want.approach)
    assert got.Sc == want.Sc and got.Sf == want.Sf and got.sense_known == want.sense_known
    for frame in ('grasp_frame', 'task_frame', 'pregrasp_frame'):
        np.testing.assert_allclose(getattr(got, frame).xyz, getattr(want, frame).xyz,
                                   atol=1e-9, err_msg=frame)
        np.testing.assert_allclose(getattr(got, frame).R, getattr(want, frame).R,
                                   atol=1e-9, err_msg=frame)
    np.testing.assert_allclose(got.v_ref, want.v_ref, atol=1e-9)
    assert got.limits['travel'] == pytest.approx(want.limits['travel'], abs=1e-9)


@pytest.mark.parametrize('fmt', ['urdf', 'mjcf'])
def test_open_on_an_imported_moving_part_grasps_its_rigid_handle(tmp_path, yaml_cabinet, fmt):
    """001 §5.3's object task on the imported model: `{part: drawer_link, action: open}`
    grasps the drawer's rigidly attached pull and moves the drawer out of the carcass;
    the door (and a request on its fixed handle) opens away from its stop at 0."""
    text = _urdf_cabinet() if fmt == 'urdf' else _mjcf_cabinet()
    model = import_model(_write(tmp_path, f'cabinet.{"urdf" if fmt == "urdf" else "xml"}',
                                text))
    for part, grasped in (('drawer', 'pull'), ('door', 'handle'), ('handle', 'handle')):
        got = plan(model, TaskRequest(object=model.name, part=part, action='open'))
        want = plan(yaml_cabinet, TaskRequest(object=yaml_cabinet.name, part=part,
                                              action='open'))
        assert (got.part, got.action, got.sense_known) == (grasped, 'push', True)
        np.testing.assert_allclose(got.direction, want.direction, atol=1e-9)
    drawer = plan(model, TaskRequest(object=model.name, part='drawer', action='open'))
    # O is the carcass box (the root part): out of its front face, -y
    np.testing.assert_allclose(drawer.direction, [0.0, -1.0, 0.0], atol=1e-9)


def test_request_for_an_unknown_part_of_an_imported_model_is_an_error(tmp_path):
    model = import_model(_write(tmp_path, 'cabinet.urdf', _urdf_cabinet()))
    with pytest.raises(PlanningError, match=r"no part 'knob'.*parts: carcass"):
        plan(model, TaskRequest(object='cabinet', part='knob', action='turn'))


# --- geometry -------------------------------------------------------------------------------
def test_primitives_become_their_bounding_boxes():
    np.testing.assert_allclose(primitive_obb('cylinder', [0.02, 0.05, 0]).size,
                               [0.04, 0.04, 0.10])
    np.testing.assert_allclose(primitive_obb('capsule', [0.01, 0.05, 0]).size,
                               [0.02, 0.02, 0.12])
    np.testing.assert_allclose(primitive_obb('sphere', [0.03, 0, 0]).size, [0.06] * 3)
    with pytest.raises(ValueError, match="'plane'"):
        primitive_obb('plane', [1, 1, 0.1])


def test_cylinder_geom_obb_size_and_orientation(tmp_path):
    """A cylinder lying along y (zaxis) in MJCF becomes a box long along y in its part."""
    path = _write(tmp_path, 'roller.xml', """<mujoco model="roller"><worldbody>
      <body name="roller" pos="0 0 0.3">
        <geom type="cylinder" size="0.02 0.05" zaxis="0 1 0"/>
      </body></worldbody></mujoco>""")
    part = import_model(path).part('roller')
    np.testing.assert_allclose(part.size, [0.04, 0.10, 0.04], atol=1e-12)
    np.testing.assert_allclose(part.parent_M_part.rotation, np.eye(3), atol=1e-12)


def test_canonical_box_relabels_axes_toward_the_frame():
    turned = pin.SE3(pin.exp3(np.array([0.0, math.pi / 2, 0.0])), np.zeros(3))
    size, M = canonical_box(np.array([0.015, 0.015, 0.14]), turned)
    np.testing.assert_allclose(size, [0.14, 0.015, 0.015])
    np.testing.assert_allclose(M.rotation, np.eye(3), atol=1e-12)


def test_points_obb_of_a_turned_box_is_tight():
    corners = np.array([[x, y, z] for x in (-0.05, 0.05) for y in (-0.01, 0.01)
                        for z in (-0.02, 0.02)])
    R = pin.exp3(np.array([0.0, 0.0, 0.4]))
    obb = points_obb(corners @ R.T + [0.1, 0.2, 0.3])
    np.testing.assert_allclose(sorted(obb.size), [0.02, 0.04, 0.10], atol=1e-9)
    np.testing.assert_allclose(obb.geom_M_box.translation, [0.1, 0.2, 0.3], atol=1e-9)


def _stl_box(path: Path, extents, yaw: float = 0.0) -> None:
    trimesh = pytest.importorskip('trimesh')
    mesh = trimesh.creation.box(extents)
    mesh.apply_transform(trimesh.transformations.rotation_matrix(yaw, [0, 0, 1]))
    path.parent.mkdir(parents=True, exist_ok=True)
    mesh.export(str(path))


def test_mesh_becomes_its_oriented_bounding_box(tmp_path):
    """An STL knob (scaled mm -> m, turned in the file) on the door: its box through
    trimesh; a missing texture file is no error."""
    _stl_box(tmp_path / 'meshes' / 'knob.stl', [40.0, 20.0, 30.0], yaw=0.3)
    path = _write(tmp_path, 'cabinet.xml', _mjcf_cabinet(
        door_extra='<geom name="knob" type="mesh" mesh="knob" pos="0 -0.3 0.1"/>',
        assets='<mesh name="knob" file="meshes/knob.stl" scale="0.001 0.001 0.001"/>'))
    model = import_model(path)
    knob = model.part('knob')
    assert knob.parent == 'door' and knob.joint is None
    np.testing.assert_allclose(sorted(knob.size), [0.02, 0.03, 0.04], atol=1e-9)
    world_knob = model.world_M_object() * model.object_M_part('knob')
    door_body = CARCASS * se3_from_xyz_rpy(HINGE, [0, 0, math.pi / 2])
    np.testing.assert_allclose(world_knob.translation, door_body.act(np.array([0, -0.3, 0.1])),
                               atol=1e-9)


def test_urdf_mesh_with_a_relative_path(tmp_path):
    _stl_box(tmp_path / 'meshes' / 'bar.stl', [0.14, 0.015, 0.015])
    extra = """<link name="bar"><visual><geometry><mesh filename="meshes/bar.stl"/></geometry>
      </visual></link><joint name="bar_fixed" type="fixed"><parent link="door"/>
      <child link="bar"/><origin xyz="0.14 -0.06 0.15"/></joint>"""
    model = import_model(_write(tmp_path, 'cabinet.urdf', _urdf_cabinet(extra)))
    np.testing.assert_allclose(model.part('bar').size, [0.14, 0.015, 0.015], atol=1e-9)
    assert model.part('bar').parent == 'door'


@pytest.mark.parametrize('fmt', ['urdf', 'mjcf'])
def test_missing_mesh_file_is_an_error_naming_it(tmp_path, fmt):
    if fmt == 'urdf':
        extra = """<link name="bar"><visual><geometry><mesh filename="meshes/gone_bar.stl"/>
          </geometry></visual></link><joint name="bar_fixed" type="fixed">
          <parent link="door"/><child link="bar"/></joint>"""
        path = _write(tmp_path, 'cabinet.urdf', _urdf_cabinet(extra))
    else:
        path = _write(tmp_path, 'cabinet.xml', _mjcf_cabinet(
            door_extra='<geom type="mesh" mesh="bar"/>',
            assets='<mesh name="bar" file="meshes/gone_bar.stl"/>'))
    with pytest.raises(ModelImportError, match=r'cabinet\.(urdf|xml).*gone_bar\.stl.*not found'):
        import_model(path)


# --- joints ---------------------------------------------------------------------------------
@pytest.mark.parametrize('joint', ['<joint name="swivel" type="ball"/>',
                                   '<freejoint name="swivel"/>'])
def test_unsupported_mjcf_joint_is_an_error_naming_it(tmp_path, joint):
    path = _write(tmp_path, 'lamp.xml', f"""<mujoco model="lamp"><worldbody>
      <body name="base"><geom type="box" size="0.1 0.1 0.02"/>
        <body name="head" pos="0 0 0.3">{joint}<geom type="sphere" size="0.05"/></body>
      </body></worldbody></mujoco>""")
    with pytest.raises(ModelImportError, match=r"lamp\.xml.*joint 'swivel'.*not supported"):
        import_model(path)


@pytest.mark.parametrize('jtype', ['floating', 'planar'])
def test_unsupported_urdf_joint_is_an_error_naming_it(tmp_path, jtype):
    extra = f"""<link name="puck"><collision><geometry><box size="0.05 0.05 0.02"/></geometry>
      </collision></link><joint name="puck_joint" type="{jtype}"><parent link="carcass"/>
      <child link="puck"/></joint>"""
    with pytest.raises(ModelImportError, match=r"cabinet\.urdf.*joint 'puck_joint'"):
        import_model(_write(tmp_path, 'cabinet.urdf', _urdf_cabinet(extra)))


def test_continuous_joint_gets_a_full_turn_either_way(tmp_path):
    extra = """<link name="knob"><collision><geometry><cylinder radius="0.02" length="0.03"/>
      </geometry></collision></link><joint name="knob_joint" type="continuous">
      <parent link="carcass"/><child link="knob"/><origin xyz="0.2 -0.24 0.85" rpy="1.5708 0 0"/>
      <axis xyz="0 0 1"/><dynamics damping="0.02"/></joint>"""
    model = import_model(_write(tmp_path, 'cabinet.urdf', _urdf_cabinet(extra)))
    knob = model.part('knob')
    assert knob.joint.type == 'revolute'
    assert knob.joint.range == pytest.approx((-math.pi, math.pi))
    assert knob.dynamics.damping == pytest.approx(0.02)


def test_mjcf_ref_shifts_range_and_rest_to_the_modelled_pose(tmp_path):
    path = _write(tmp_path, 'flap.xml', """<mujoco model="flap"><compiler angle="radian"/>
      <worldbody><body name="frame"><geom type="box" size="0.2 0.2 0.01"/>
        <body name="flap" pos="0 0 0.05"><joint name="j" axis="1 0 0" ref="0.2"
          range="-0.3 1.0" springref="0.5" stiffness="1"/>
          <geom type="box" size="0.1 0.1 0.01"/></body></body></worldbody></mujoco>""")
    flap = import_model(path).part('flap')
    assert flap.joint.range == pytest.approx((-0.5, 0.8))
    assert flap.dynamics.rest == pytest.approx(0.3) and flap.dynamics.spring == 1.0


def test_body_without_geometry_is_an_error_naming_it(tmp_path):
    path = _write(tmp_path, 'empty.xml', """<mujoco><worldbody><body name="frame">
      <geom type="box" size="0.2 0.2 0.01"/><body name="ghost"><joint axis="1 0 0"/>
      </body></body></worldbody></mujoco>""")
    with pytest.raises(ModelImportError, match=r"empty\.xml.*body 'ghost' has no geometry"):
        import_model(path)


def test_name_from_the_file_or_the_override(tmp_path):
    path = _write(tmp_path, 'my_box.xml', """<mujoco><worldbody><body name="box">
      <geom type="box" size="0.05 0.05 0.05"/></body></worldbody></mujoco>""")
    assert import_model(path).name == 'my_box'                  # no model attribute
    assert import_model(path, name='crate').name == 'crate'
    urdf = _write(tmp_path, 'cabinet.urdf', _urdf_cabinet())
    assert import_model(urdf, name='kitchen_cabinet').name == 'kitchen_cabinet'


def test_worldbody_geoms_make_the_root_part(tmp_path):
    """An MJCF carcass authored in the worldbody: the root part is its largest geom."""
    path = _write(tmp_path, 'shelf.xml', """<mujoco model="shelf"><worldbody>
      <geom name="frame" type="box" size="0.3 0.2 0.4" pos="0 0 0.4"/>
      <body name="flap" pos="0 -0.21 0.4"><joint type="hinge" axis="1 0 0" range="0 1.2"
        damping="0.5"/><geom type="box" size="0.28 0.01 0.1" pos="0 0 0.1"/></body>
      </worldbody></mujoco>""")
    model = import_model(path)
    assert model.root == 'frame' and model.part('flap').parent == 'frame'
    np.testing.assert_allclose(model.object_M_part('flap').translation, [0, -0.21, 0.1])
    np.testing.assert_allclose(model.part('flap').joint.origin, [0, 0, -0.1])


# --- actions through rigid parts (core planner) ---------------------------------------------
def _door(lever_rigid: bool) -> dict:
    """office_door's lever: on its own revolute joint, or rigidly attached (no joint) to a
    latch body (a plate behind it, set in the door flush with its face, so the lever keeps
    its 0.04 m clearance) that carries the same joint on the same axis line."""
    door = {'name': 'door', 'size': [0.9, 0.04, 2.0],
            'joint': {'type': 'revolute', 'axis': [0, 0, 1], 'origin': [-0.45, 0, 0],
                      'range': [0, 1.6]}}
    joint = {'type': 'revolute', 'axis': [0, 1, 0], 'origin': [0.05, 0, 0],
             'range': [-0.8, 0]}
    if not lever_rigid:
        lever = {'name': 'lever', 'parent': 'door', 'size': [0.12, 0.02, 0.02],
                 'pose': {'xyz': [0.32, -0.07, 0.05]}, 'joint': joint}
        return {'name': 'office_door', 'parts': [door, lever]}
    latch = {'name': 'latch', 'parent': 'door', 'size': [0.12, 0.01, 0.03],
             'pose': {'xyz': [0.32, -0.015, 0.05]}, 'joint': joint}
    lever = {'name': 'lever', 'parent': 'latch', 'size': [0.12, 0.02, 0.02],
             'pose': {'xyz': [0.0, -0.055, 0.0]}}
    return {'name': 'office_door', 'parts': [door, latch, lever]}


@pytest.mark.parametrize('kw', [{'sense': '-'}, {}, {'hand': 'barrett'},
                                {'task_frame': 'joint_axis'}])
def test_turn_on_a_lever_fixed_to_its_latch_turns_the_latch_joint(kw):
    own = object_model_from_dict(_door(lever_rigid=False))
    rigid = object_model_from_dict(_door(lever_rigid=True))
    assert classify_all(rigid)['lever'] == 'fixed_handle'
    want = plan(own, TaskRequest(object='office_door', part='lever', action='turn', **kw))
    got = plan(rigid, TaskRequest(object='office_door', part='lever', action='turn', **kw))
    assert got.part_class == 'door_handle' and got.preshape == want.preshape
    np.testing.assert_allclose(got.grasp_frame.xyz, want.grasp_frame.xyz, atol=1e-12)
    np.testing.assert_allclose(got.grasp_frame.R, want.grasp_frame.R, atol=1e-12)
    np.testing.assert_allclose(got.task_frame.xyz, want.task_frame.xyz, atol=1e-12)
    np.testing.assert_allclose(got.direction, want.direction, atol=1e-12)
    assert got.limits['travel'] == pytest.approx(want.limits['travel'])
    assert any("moves the joint of 'latch'" in note for note in got.notes)


def test_turn_on_a_fixed_handle_without_a_revolute_joint_above_stays_an_error():
    chest = object_model_from_dict(CABINET)
    with pytest.raises(PlanningError, match="class 'fixed_handle' allows only push"):
        plan(chest, TaskRequest(object='cabinet', part='pull', action='turn'))


def test_turn_on_an_imported_urdf_lever_link(tmp_path):
    """A URDF door handle as latch link (revolute) + fixed lever link: turnable."""
    extra = """<link name="latch"><collision><origin xyz="-0.05 0 0"/>
      <geometry><box size="0.12 0.01 0.03"/></geometry></collision></link>
      <link name="lever"><collision><geometry><box size="0.12 0.02 0.02"/></geometry>
      </collision></link>
      <joint name="latch_joint" type="revolute"><parent link="door"/><child link="latch"/>
        <origin xyz="0.29 -0.015 0.1"/><axis xyz="0 1 0"/>
        <limit lower="-0.8" upper="0" effort="1" velocity="1"/></joint>
      <joint name="lever_fixed" type="fixed"><parent link="latch"/><child link="lever"/>
        <origin xyz="-0.05 -0.045 0"/></joint>"""
    model = import_model(_write(tmp_path, 'cabinet.urdf', _urdf_cabinet(extra)))
    task = plan(model, TaskRequest(object='cabinet', part='lever', action='turn'))
    assert model.part('lever').joint is None and model.part('lever').parent == 'latch'
    assert task.part_class == 'door_handle' and task.preshape == 'hook_power'
    assert any("moves the joint of 'latch'" in note for note in task.notes)


# --- loading paths: registry, scenarios, server, CLI ----------------------------------------
def test_load_object_model_and_the_server_loader_read_urdf_and_mjcf(tmp_path, yaml_cabinet):
    urdf = _write(tmp_path, 'cabinet.urdf', _urdf_cabinet())
    xml = _write(tmp_path, 'cabinet.xml', _mjcf_cabinet())
    assert load_object_model(urdf).part_names == import_model(urdf).part_names
    (m_urdf,), (m_xml,) = load_object_models([str(urdf)]), load_object_models([str(xml)])
    assert m_urdf.name == m_xml.name == 'cabinet'
    moved = load_object_models([str(xml)], [1.0, 0.0, 0.0, 0.0, 0.0, 0.5])[0]
    np.testing.assert_allclose(moved.world_M_base.translation, [1.0, 0.0, 0.0])
    assert_same_model(m_xml, yaml_cabinet)


def test_scenario_with_a_urdf_model_loads(tmp_path):
    _write(tmp_path, 'cabinet.urdf', _urdf_cabinet())
    sub = tmp_path / 'scenarios'
    sub.mkdir()
    scenario = _write(sub, 'open_drawer.yaml', """name: open_drawer
objects:
  - {model: ../cabinet.urdf, name: kitchen, pose: {xyz: [0.85, 0, 0], rpy: [0, 0, -1.5708]},
     dynamics: {drawer: {damping: 6.0}}}
request: {object: kitchen, part: pull, action: push}
success: {joint: kitchen/drawer, at_least: 0.15}
""")
    loaded = load_scenario(scenario)
    model = loaded.object('kitchen').model
    assert loaded.objects[0].path.name == 'cabinet.urdf'
    assert model.part('drawer').dynamics.damping == 6.0
    assert model.part('drawer').dynamics.friction == pytest.approx(1.5)
    np.testing.assert_allclose(model.world_M_base.translation, [0.85, 0, 0])
    task = plan(model, loaded.steps()[0])
    assert task.part == 'pull' and task.object == 'kitchen'


def test_scenario_names_a_bad_urdf(tmp_path):
    extra = """<link name="puck"><collision><geometry><box size="0.05 0.05 0.02"/></geometry>
      </collision></link><joint name="puck_joint" type="floating"><parent link="carcass"/>
      <child link="puck"/></joint>"""
    _write(tmp_path, 'cabinet.urdf', _urdf_cabinet(extra))
    scenario = _write(tmp_path, 's.yaml', """name: s
objects: [{model: cabinet.urdf}]
request: {object: cabinet, part: pull, action: push}
success: {joint: cabinet/drawer, at_least: 0.15}
""")
    with pytest.raises(ValueError, match=r"objects\[0\]\.model.*puck_joint"):
        load_scenario(scenario)


def test_cli_writes_a_yaml_that_loads_back(tmp_path, capsys, yaml_cabinet):
    xml = _write(tmp_path, 'cabinet.xml', _mjcf_cabinet())
    out = tmp_path / 'cabinet_imported.yaml'
    assert import_main([str(xml), '-o', str(out), '--name', 'my_cabinet']) == 0
    model = load_object_model(out)
    assert model.name == 'my_cabinet'
    assert_same_model(model, yaml_cabinet, {'door': 0.4, 'drawer': 0.1})
    assert import_main([str(xml)]) == 0                      # printed instead
    printed = yaml.safe_load(capsys.readouterr().out)
    assert printed['name'] == 'cabinet' and len(printed['parts']) == 5


def test_cli_error_is_one_line_naming_the_file(tmp_path, capsys):
    assert import_main([str(tmp_path / 'nothing.urdf')]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith('physint-import: error:') and 'nothing.urdf' in err
    assert '\n' not in err


def test_model_import_error_is_an_object_model_error():
    assert issubclass(ModelImportError, ObjectModelError)
