"""Scene builder (sim.scene): objects from config/objects/, pads, hand mass, handle spring."""
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from physint_ros.core.kinematics import ArmKinematics, PANDA_READY
from physint_ros.core.object_model import load_object_model, object_model_from_dict
from physint_ros.core.se3 import se3_from_xyz_rpy
from physint_ros.sim.emulator import Emulator
from physint_ros.sim.scene import (build_scene, FINGERS, HAND_JOINTS, load_hand_config,
                                   SceneError)

CONFIG = Path(__file__).resolve().parent.parent / 'config'
OBJECT_FILES = sorted((CONFIG / 'objects').glob('*.yaml'))


def _body_world(model, data, name):
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    return pin.SE3(data.xmat[bid].reshape(3, 3).copy(), data.xpos[bid].copy())


@pytest.mark.parametrize('path', OBJECT_FILES, ids=[p.stem for p in OBJECT_FILES])
def test_every_config_object_builds_with_its_joints(path):
    obj = load_object_model(path)
    scene = build_scene([obj])
    model = scene.model
    data = scene.new_data()
    world_M_O = obj.world_M_object()
    moving = []
    for part in obj:
        name = f'{obj.name}/{part.name}'
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        assert bid > 0, name
        gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
        np.testing.assert_allclose(model.geom_size[gid], part.size / 2)
        # pose at the modelled configuration
        M = _body_world(model, data, name)
        expected = world_M_O * obj.object_M_part(part.name)
        np.testing.assert_allclose(M.translation, expected.translation, atol=1e-6)
        np.testing.assert_allclose(M.rotation, expected.rotation, atol=1e-6)
        if part.dynamics.mass is not None:
            assert model.body_mass[bid] == pytest.approx(part.dynamics.mass)
        joint = part.joint
        if joint is None or not joint.moves:
            assert model.body_jntnum[bid] in (0, 1)
            if model.body_jntnum[bid] == 1:      # a free (liftable) root
                assert model.jnt_type[model.body_jntadr[bid]] == mujoco.mjtJoint.mjJNT_FREE
            continue
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        assert jid >= 0, name
        moving.append(name)
        kind = mujoco.mjtJoint.mjJNT_HINGE if joint.type == 'revolute' \
            else mujoco.mjtJoint.mjJNT_SLIDE
        assert model.jnt_type[jid] == kind
        np.testing.assert_allclose(model.jnt_axis[jid], joint.axis, atol=1e-9)
        np.testing.assert_allclose(model.jnt_pos[jid], joint.origin, atol=1e-9)
        if joint.range is not None:
            assert model.jnt_limited[jid]
            np.testing.assert_allclose(model.jnt_range[jid], joint.range)
        dof = model.jnt_dofadr[jid]
        dyn = part.dynamics
        assert model.dof_damping[dof] == pytest.approx(dyn.damping)
        assert model.dof_frictionloss[dof] == pytest.approx(dyn.friction)
        assert model.jnt_stiffness[jid] == pytest.approx(dyn.spring)
        assert model.qpos_spring[model.jnt_qposadr[jid]] == pytest.approx(dyn.rest)
    assert [j.name for j in scene.object_joints] == moving


@pytest.mark.parametrize('path', OBJECT_FILES, ids=[p.stem for p in OBJECT_FILES])
def test_joint_motion_follows_the_object_model_convention(path):
    obj = load_object_model(path)
    scene = build_scene([obj])
    model, data = scene.model, scene.new_data()
    rng = np.random.default_rng(3)
    q = {}
    for part in obj:
        if part.joint is not None and part.joint.moves:
            lo, hi = part.joint.range if part.joint.range is not None else (-0.3, 0.3)
            q[part.name] = float(rng.uniform(lo, hi))
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f'{obj.name}/{part.name}')
            data.qpos[model.jnt_qposadr[jid]] = q[part.name]
    mujoco.mj_kinematics(model, data)
    for part in obj:
        M = _body_world(model, data, f'{obj.name}/{part.name}')
        expected = obj.world_M_object() * obj.object_M_part_at(part.name, q)
        np.testing.assert_allclose(M.translation, expected.translation, atol=1e-6)
        np.testing.assert_allclose(M.rotation, expected.rotation, atol=1e-6)


def _obj(name, parts, xyz=(1.0, 0.0, 0.0), rpy=(0, 0, 0)):
    return object_model_from_dict({'name': name, 'pose': {'xyz': list(xyz), 'rpy': list(rpy)},
                                   'parts': parts})


def test_joint_kinds_liftables_and_fixed_roots():
    chest = _obj('chest', [
        {'name': 'body', 'size': [0.6, 0.4, 0.8], 'pose': {'xyz': [0, 0, 0.4]}},
        {'name': 'drawer', 'parent': 'body', 'size': [0.5, 0.35, 0.15],
         'pose': {'xyz': [0.0, -0.03, 0.2]},
         'joint': {'type': 'prismatic', 'axis': [0, -1, 0], 'range': [0, 0.3]},
         'dynamics': {'damping': 5.0, 'friction': 2.0, 'mass': 3.0}},
        {'name': 'pull', 'parent': 'drawer', 'size': [0.1, 0.02, 0.02],
         'pose': {'xyz': [0, -0.2, 0]}}])
    box = _obj('box', [{'name': 'box', 'size': [0.1, 0.08, 0.06], 'pose': {'xyz': [0, 0, 0.03]}}],
               xyz=(0.6, -0.5, 0.0))
    scene = build_scene([chest, box])
    model = scene.model
    jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, 'chest/drawer')
    assert model.jnt_type[jid] == mujoco.mjtJoint.mjJNT_SLIDE
    assert model.body_mass[scene.body_id('chest/drawer')] == pytest.approx(3.0)
    assert model.body_dofnum[scene.body_id('chest/body')] == 0          # fixed root: welded
    assert set(scene.free_bodies) == {'box/box'}                         # liftable: free
    # the drawer inside its chest is excluded from colliding with it, the box is not
    assert ('chest/body', 'chest/drawer') in scene.excluded_pairs
    assert not any('box/box' in pair for pair in scene.excluded_pairs)
    # the free box rests on the floor and stays there
    emu = Emulator(scene)
    for _ in range(200):
        emu.step()
    assert emu.body_pose('box/box').translation[2] == pytest.approx(0.03, abs=2e-3)


def test_duplicate_objects_and_bad_inputs_are_refused():
    with pytest.raises(SceneError, match='more than once'):
        build_scene(['office_door', 'office_door'])
    with pytest.raises(SceneError, match='7 finite'):
        build_scene([], q_arm0=[0.0] * 6)
    with pytest.raises(SceneError, match='unknown hand joints'):
        build_scene([], hand0={'thumb': 0.3})
    with pytest.raises(FileNotFoundError):
        build_scene(['no_such_object'])


def test_robot_base_pose_places_link0():
    world_M_base = se3_from_xyz_rpy([0.2, -0.1, 0.7], [0, 0, 0.5])
    scene = build_scene([], world_M_base=world_M_base)
    data = scene.new_data()
    M = _body_world(scene.model, data, 'link0')
    np.testing.assert_allclose(M.homogeneous, world_M_base.homogeneous, atol=1e-9)
    ee = scene.ee_site
    expected = world_M_base * ArmKinematics().fk(PANDA_READY)
    np.testing.assert_allclose(data.site_xpos[ee], expected.translation, atol=1e-9)


def test_hand_mass_and_centre_of_mass_match_the_hand_config():
    scene = build_scene([])
    hand = load_hand_config('barrett')
    model, data = scene.model, scene.new_data()
    palm = scene.body_id('palm')
    assert model.body_subtreemass[palm] == pytest.approx(hand.mass, rel=1e-6)
    R = data.site_xmat[scene.ft_site].reshape(3, 3)
    com_ft = R.T @ (data.subtree_com[palm] - data.site_xpos[scene.ft_site])
    np.testing.assert_allclose(com_ft, hand.center_of_mass, atol=5e-4)
    # the sensor sits where the hand file says, axes parallel to ee
    ee_M_ft = pin.SE3(data.site_xmat[scene.ee_site].reshape(3, 3),
                      data.site_xpos[scene.ee_site]).actInv(
        pin.SE3(R, data.site_xpos[scene.ft_site]))
    np.testing.assert_allclose(ee_M_ft.homogeneous, hand.ee_M_ft.homogeneous, atol=1e-9)


def test_every_posture_is_reachable_by_the_fingers():
    scene = build_scene([])
    model = scene.model
    hand = scene.hand
    for posture in hand.postures:
        for which in ('joints', 'close'):
            for name, value in hand.posture_targets(posture, which).items():
                assert name in HAND_JOINTS
                joint = 'f1_spread' if name == 'spread' else name
                jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
                lo, hi = model.jnt_range[jid]
                assert lo - 1e-9 <= value <= hi + 1e-9, (posture, which, name, value)


def test_taxels_lie_on_the_pad_in_the_documented_layout():
    """The compiled plate sits one mesh-scale off its geom; the builder compensates, so
    geom_xpos + geom_xmat . vertex is on the pad surface at x = (3.5 - i) pitch,
    y = (2 - j) pitch (docs/conventions.md)."""
    scene = build_scene([], hand0={'f1_prox': 0.4, 'f3_dist': 0.7, 'spread': 0.3})
    model, data = scene.model, scene.new_data()
    pitch = scene.hand.pad.pitch
    for finger in FINGERS:
        pad = scene.pads[finger]
        mesh = model.geom_dataid[pad.geom_id]
        verts = model.mesh_vert[model.mesh_vertadr[mesh]:model.mesh_vertadr[mesh] + pad.nvert]
        world = data.geom_xpos[pad.geom_id] + verts @ data.geom_xmat[pad.geom_id].reshape(3, 3).T
        R = data.site_xmat[pad.site_id].reshape(3, 3)
        local = (world - data.site_xpos[pad.site_id]) @ R
        np.testing.assert_allclose(local[:, 2], 0.0, atol=1e-9)
        for i in range(8):
            for j in range(5):
                k = pad.index[i, j]
                np.testing.assert_allclose(local[k, :2], [(3.5 - i) * pitch, (2 - j) * pitch],
                                           atol=1e-9)
        # the pad faces the palm axis with straight fingers: Z toward the axis
        assert sorted(pad.index.ravel().tolist()) == list(range(40))


def test_pad_normal_points_toward_the_palm_axis():
    scene = build_scene([])
    data = scene.new_data()
    ee = pin.SE3(data.site_xmat[scene.ee_site].reshape(3, 3), data.site_xpos[scene.ee_site])
    expected = {'f1': [-1, 0, 0], 'f2': [-1, 0, 0], 'f3': [1, 0, 0]}
    for finger in FINGERS:
        pad = scene.pads[finger]
        R = data.site_xmat[pad.site_id].reshape(3, 3)
        ee_R_pad = ee.rotation.T @ R
        np.testing.assert_allclose(ee_R_pad[:, 2], expected[finger], atol=1e-9)   # Z
        np.testing.assert_allclose(ee_R_pad[:, 0], [0, 0, 1], atol=1e-9)          # X: tip


def _hold_handle_with_force(emu, force, seconds=1.0):
    """Push down on the centre of the handle's upper face (the hook grasp's grip point)
    with `force` N and return the handle angle when settled."""
    hb = emu.scene.body_id('office_door/handle')
    d = emu.data

    def push(model, data):
        M = emu.body_pose('office_door/handle')
        p = M.act(np.array([0.0, 0.0, 0.01]))
        f = M.rotation @ np.array([0.0, 0.0, -force])
        data.xfrc_applied[hb, :3] = f
        data.xfrc_applied[hb, 3:] = np.cross(p - data.xipos[hb], f)

    emu.before_step.append(push)
    try:
        for _ in range(int(seconds / emu.control_period)):
            emu.step()
    finally:
        emu.before_step.remove(push)
        d.xfrc_applied[hb] = 0.0
    return emu.object_joint_positions()['office_door/handle']


def test_door_handle_resists_like_the_first_paper():
    """000 §V: turning the handle takes roughly 10 N at the grip, then a hard stop."""
    obj = load_object_model(CONFIG / 'objects' / 'office_door.yaml')
    lo, hi = obj.part('handle').joint.range
    emu = Emulator.from_objects([obj])
    # force-angle curve from the static hold: find the force that holds mid-range
    q5 = _hold_handle_with_force(emu, 5.0)
    q10 = _hold_handle_with_force(emu, 10.0)
    slope = (q10 - q5) / 5.0                          # rad per N
    q_mid = (lo + hi) / 2
    f_mid = 5.0 + (q_mid - q5) / slope
    assert 5.0 <= f_mid <= 15.0, f'force at mid-range {f_mid:.1f} N'
    # a hard stop: far beyond the force that reaches the end, the handle stays at it
    f_end = 5.0 + (lo - q5) / slope
    q_hard = _hold_handle_with_force(emu, f_end + 30.0)
    assert lo - 0.01 <= q_hard <= lo + 0.005, q_hard
    # and it returns on its spring when released
    q_back = _hold_handle_with_force(emu, 0.0, seconds=1.5)
    assert abs(q_back - 0.0) < 0.02


def _ee_M(kin_locked, frame):
    ee = kin_locked.fk(PANDA_READY, 'ee')
    return ee.actInv(kin_locked.fk(PANDA_READY, frame))


def test_posture_hand_frames_sit_on_the_built_fingers():
    """EMH of config/hands/barrett.yaml against the model's geometry (docs/conventions.md)."""
    hand = load_hand_config('barrett')

    def kin(posture):
        q = hand.posture_targets(posture)
        locked = {('f1_spread' if k == 'spread' else k): v for k, v in q.items()}
        locked['f2_spread'] = locked.get('f1_spread', 0.0)
        return ArmKinematics(locked_q=locked)

    h = {p: hand.ee_M_hand(p).translation for p in hand.postures}
    np.testing.assert_allclose(h['hook_power'], [0.0, 0.0, 0.11], atol=1e-3)   # palm face
    k = kin('hook_precision')
    pads = [_ee_M(k, f'{f}_pad').translation for f in ('f1', 'f2')]
    assert h['hook_precision'][2] == pytest.approx(np.mean(pads, axis=0)[2], abs=3e-3)
    k = kin('one_finger_frontal')        # f3 tip end: pad frame + half the distal length
    tip = _ee_M(k, 'f3_pad') * pin.SE3(np.eye(3), np.array([0.028, 0.0, -0.01]))
    np.testing.assert_allclose(h['one_finger_frontal'], tip.translation, atol=3e-3)
    k = kin('one_finger_precision')      # back face of the bent f3 distal link
    back = _ee_M(k, 'f3_pad') * pin.SE3(np.eye(3), np.array([0.0, 0.0, -0.02]))
    np.testing.assert_allclose(h['one_finger_precision'], back.translation, atol=3e-3)
    k = kin('cylindrical_precision')
    centroid = np.mean([_ee_M(k, f'{f}_pad').translation for f in FINGERS], axis=0)
    assert h['cylindrical_precision'][2] == pytest.approx(centroid[2], abs=5e-3)


@pytest.mark.parametrize('path', OBJECT_FILES, ids=[p.stem for p in OBJECT_FILES])
def test_every_config_object_is_stable_at_the_timestep(path):
    emu = Emulator.from_objects([load_object_model(path)])
    q0 = emu.object_joint_positions()
    for _ in range(250):                                   # 0.5 s, no commands
        s = emu.step()
    assert np.all(np.isfinite(emu.data.qpos)) and np.all(np.isfinite(emu.data.qvel))
    assert all(abs(v) < 0.05 for v in s.object_velocities.values()), s.object_velocities
    assert all(abs(s.object_joints[k] - q0[k]) < 0.05 for k in q0)
    for name in emu.scene.free_bodies:                    # liftables rest where they are
        assert np.linalg.norm(emu.data.qvel[emu.model.body_dofadr[emu.scene.body_id(name)]:
                                            emu.model.body_dofadr[emu.scene.body_id(name)]
                                            + 3]) < 0.01
