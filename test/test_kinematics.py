"""Arm kinematics (core.kinematics): one MJCF file for MuJoCo and pinocchio, DLS IK."""
import re

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from physint_ros.core.kinematics import (ArmKinematics, DifferentialIK, MODEL_FILE,
                                         PANDA_READY, PANDA_VELOCITY_LIMITS)


@pytest.fixture(scope='module')
def kin():
    return ArmKinematics()


@pytest.fixture(scope='module')
def mj():
    model = mujoco.MjModel.from_xml_path(str(MODEL_FILE))
    return model, mujoco.MjData(model)


def test_model_file_has_no_builtin_mesh_or_tactile():
    text = MODEL_FILE.read_text()
    assert 'builtin=' not in text and '<mesh' not in text and '<tactile' not in text


def test_core_does_not_import_mujoco():
    src = (MODEL_FILE.parent.parent / 'core' / 'kinematics.py').read_text()
    assert not re.search(r'^\s*(import|from)\s+mujoco', src, re.M)


def test_joint_names_and_panda_limits(kin):
    assert kin.joint_names == tuple(f'panda_joint{i}' for i in range(1, 8))
    np.testing.assert_allclose(kin.lower, [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973,
                                           -0.0175, -2.8973])
    np.testing.assert_allclose(kin.upper, [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525,
                                           2.8973])
    np.testing.assert_allclose(kin.velocity_limits, PANDA_VELOCITY_LIMITS)


def test_velocity_limits_match_the_model_velocity_servos(mj):
    model, _ = mj
    for i in range(7):
        act = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f'panda_joint{i + 1}_vel')
        assert model.actuator_ctrlrange[act][1] == pytest.approx(PANDA_VELOCITY_LIMITS[i])


@pytest.mark.parametrize('frame', ['ee', 'ft_sensor', 'f1_pad', 'f3_pad'])
def test_mujoco_and_pinocchio_agree_on_random_joint_vectors(kin, mj, frame):
    model, data = mj
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, frame)
    rng = np.random.default_rng(7)
    adr = [model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)]
           for j in kin.joint_names]
    for _ in range(50):
        q = rng.uniform(kin.lower, kin.upper)
        data.qpos[:] = 0.0
        data.qpos[adr] = q
        mujoco.mj_kinematics(model, data)
        base_M_frame = kin.fk(q, frame)
        np.testing.assert_allclose(base_M_frame.translation, data.site_xpos[site], atol=1e-9)
        np.testing.assert_allclose(base_M_frame.rotation, data.site_xmat[site].reshape(3, 3),
                                   atol=1e-9)


def test_flange_at_known_configuration(kin):
    # All zeros: the Panda flange is at x = 0.088, z = 0.333 + 0.316 + 0.384 - 0.107.
    M = kin.flange_pose(np.zeros(7))
    np.testing.assert_allclose(M.translation, [0.088, 0.0, 0.926], atol=1e-9)
    np.testing.assert_allclose(M.rotation @ [0, 0, 1], [0, 0, -1], atol=1e-9)


@pytest.mark.parametrize('reference', ['local', 'base'])
def test_jacobian_matches_finite_differences(kin, reference):
    q = PANDA_READY + 0.1
    J = kin.jacobian(q, 'ee', reference)
    base_M_ee0 = kin.fk(q)
    eps = 1e-6
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = eps
        base_M_ee1 = kin.fk(q + dq)
        # twist in ee axes about the ee origin
        v_local = pin.log6(base_M_ee0.actInv(base_M_ee1)).vector / eps
        if reference == 'base':
            R = base_M_ee0.rotation
            v = np.concatenate([R @ v_local[:3], R @ v_local[3:]])
        else:
            v = v_local
        np.testing.assert_allclose(J[:, i], v, atol=1e-5)


def test_locked_hand_joints_move_the_pad_frames():
    straight = ArmKinematics()
    bent = ArmKinematics(locked_q={'f3_prox': 1.0})
    a = straight.fk(PANDA_READY, 'f3_pad').translation
    b = bent.fk(PANDA_READY, 'f3_pad').translation
    assert np.linalg.norm(a - b) > 0.03
    np.testing.assert_allclose(straight.fk(PANDA_READY).translation,
                               bent.fk(PANDA_READY).translation)


def test_errors_name_what_was_expected(kin):
    with pytest.raises(ValueError, match='expected 7 values'):
        kin.fk([0.0] * 6)
    with pytest.raises(ValueError, match='no frame'):
        kin.fk(PANDA_READY, 'nowhere')
    with pytest.raises(ValueError, match='reference'):
        kin.jacobian(PANDA_READY, 'ee', 'world')
    with pytest.raises(ValueError, match='not joints'):
        ArmKinematics(locked_q={'elbow': 1.0})
    with pytest.raises(ValueError, match='non-finite'):
        DifferentialIK(kin).step(PANDA_READY, [np.nan, 0, 0, 0, 0, 0], 0.01)


def test_ik_produces_the_twist_away_from_limits(kin):
    ik = DifferentialIK(kin)
    v = np.array([0.05, -0.02, 0.03, 0.1, -0.2, 0.3])
    for reference in ('local', 'base'):
        res = ik.step(PANDA_READY, v, 0.002, reference)
        np.testing.assert_allclose(res.twist_achieved, v, atol=1e-4)
        assert not res.saturated.any()


def test_ik_posture_term_stays_in_the_null_space(kin):
    q = PANDA_READY + np.array([0.3, -0.2, 0.4, 0.2, -0.3, 0.2, 0.5])
    v = np.array([0.02, 0.0, -0.01, 0.0, 0.0, 0.0])
    with_posture = DifferentialIK(kin, posture_gain=2.0).step(q, v, 0.002, 'base')
    without = DifferentialIK(kin, posture_gain=0.0).step(q, v, 0.002, 'base')
    np.testing.assert_allclose(with_posture.twist_achieved, v, atol=1e-4)
    assert np.linalg.norm(with_posture.dq - without.dq) > 1e-3
    # the posture term reduces the distance to the comfortable posture
    assert np.linalg.norm(with_posture.q_next - PANDA_READY) < \
        np.linalg.norm(without.q_next - PANDA_READY)


def test_ik_respects_velocity_limits(kin):
    ik = DifferentialIK(kin)
    res = ik.step(PANDA_READY, [3.0, 0, 0, 0, 0, 4.0], 0.002, 'base')
    assert np.all(np.abs(res.dq) <= kin.velocity_limits + 1e-9)
    assert res.saturated.any()


def test_ik_never_leaves_the_joint_limits(kin):
    ik = DifferentialIK(kin, margin=0.02)
    q = PANDA_READY.copy()
    dt = 0.01
    for _ in range(600):       # 6 s of a rotation about the flange axis: joint 7 saturates
        q = ik.step(q, [0.0, 0.0, 0.0, 0.0, 0.0, 1.5], dt, 'local').q_next
        assert kin.within_limits(q)
    assert q[6] == pytest.approx(kin.upper[6] - 0.02, abs=1e-6) or \
        q[6] == pytest.approx(kin.lower[6] + 0.02, abs=1e-6)


def test_ik_stays_bounded_at_a_singularity(kin):
    ik = DifferentialIK(kin)
    q = np.array([0.0, 0.0, 0.0, -0.0698, 0.0, 0.0, 0.0])   # stretched, wrist aligned
    res = ik.step(q, [0.0, 0.0, 0.5, 0.0, 0.0, 0.0], 0.002, 'base')
    assert np.all(np.isfinite(res.dq))
    assert np.all(np.abs(res.dq) <= kin.velocity_limits + 1e-9)


def test_saturation_never_moves_the_flange_against_the_command():
    """Joints at their margins: whatever the command, the achieved flange twist never points
    against it, and a zero command moves nothing (the posture term stays in the exact
    null space). Before the fix, 95 of these 3000 draws moved backward and 951 moved on a
    zero command."""
    kin = ArmKinematics()
    ik = DifferentialIK(kin)
    rng = np.random.default_rng(1)
    backward = moved_on_zero = 0
    for _ in range(3000):
        q = rng.uniform(kin.lower, kin.upper)
        for j in rng.choice(7, 2, replace=False):
            q[j] = kin.lower[j] + 0.021 if rng.random() < 0.5 else kin.upper[j] - 0.021
        v = rng.normal(size=6) * 10 ** rng.uniform(-4, 0) * np.array([.1, .1, .1, .5, .5, .5])
        achieved = ik.step(q, v, 0.002).twist_achieved
        backward += float(achieved @ v) < 0.0
        moved_on_zero += np.linalg.norm(ik.step(q, np.zeros(6), 0.002).twist_achieved) > 1e-6
    assert backward == 0 and moved_on_zero == 0


def test_jacobian_and_pose_give_the_same_bits_as_jacobian_and_fk(kin):
    # the emulator takes the flange rotation of its twist sum from the Jacobian pass
    rng = np.random.default_rng(3)
    for _ in range(200):
        q = rng.uniform(kin.lower, kin.upper)
        J, M = kin.jacobian_and_pose(q, 'ee', 'base')
        F = kin.fk(q, 'ee')
        fid = kin.frame_id('ee')        # the original sequence: all frames, then J
        pin.computeJointJacobians(kin.model, kin.data, q)
        pin.updateFramePlacements(kin.model, kin.data)
        J_ref = np.array(pin.getFrameJacobian(kin.model, kin.data, fid, pin.LOCAL_WORLD_ALIGNED))
        assert np.array_equal(J, J_ref)
        assert np.array_equal(M.rotation, F.rotation)
        assert np.array_equal(M.translation, F.translation)


def test_full_svd_pinv_is_the_thin_svd_pinv_bit_for_bit(kin):
    # DifferentialIK shares one full SVD between the pinv and the null space
    ik = DifferentialIK(kin)
    rng = np.random.default_rng(4)
    for _ in range(200):
        J = kin.jacobian(rng.uniform(kin.lower, kin.upper), 'ee', 'base')
        U, s, Vt = np.linalg.svd(J)
        assert np.array_equal(ik.pinv(J), ik._damped_pinv(U, s, Vt[:J.shape[0]]))


def test_step_with_jacobian_is_step(kin):
    ik = DifferentialIK(kin, posture_gain=0.5)
    rng = np.random.default_rng(5)
    for _ in range(100):
        q = rng.uniform(kin.lower + 0.05, kin.upper - 0.05)
        v = rng.normal(0.0, 0.1, 6)
        a = ik.step(q, v, 0.002, reference='base')
        b = ik.step_with_jacobian(q, v, 0.002, kin.jacobian(q, 'ee', 'base'))
        assert np.array_equal(a.dq, b.dq) and np.array_equal(a.twist_achieved, b.twist_achieved)


def test_unsaturated_fast_path_is_the_general_step_bit_for_bit(kin):
    # DifferentialIK._step_unsaturated (floats per joint) against _step_general (numpy)
    ik = DifferentialIK(kin, posture_gain=0.5, posture_speed_max=0.5)
    rng = np.random.default_rng(6)
    fast = 0
    for i in range(600):
        q = rng.uniform(kin.lower, kin.upper)
        v = rng.normal(0.0, [0.05] * 3 + [0.3] * 3) * (i % 7 != 0)     # some zero twists
        dt = float(rng.choice([0.002, 0.01]))
        J = kin.jacobian(q, 'ee', 'base')
        a = ik._step_unsaturated(q, v, dt, J)
        b = ik._step_general(q, v, dt, J)
        if a is None:
            continue
        fast += 1
        for name in ('dq', 'twist_achieved', 'q_next', 'saturated'):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name
            assert np.array_equal(np.signbit(getattr(a, name)), np.signbit(getattr(b, name)))
    assert fast > 100


def test_direct_svd_is_numpys_svd(kin):
    from physint_ros.core.kinematics import _svd_full
    rng = np.random.default_rng(7)
    for _ in range(100):
        J = kin.jacobian(rng.uniform(kin.lower, kin.upper), 'ee', 'base')
        for a, b in zip(_svd_full(J), np.linalg.svd(J)):
            assert np.array_equal(a, b)


def test_the_reach_bound_holds_and_is_attained():
    """ArmKinematics.reach_bound: no configuration puts the flange further from the
    shoulder (joint 2's origin) than the bound, and a local search from the furthest of
    the random ones gets within 1 mm of it (the bound is tight)."""
    kin = ArmKinematics()
    shoulder, reach = kin.reach_bound()
    np.testing.assert_allclose(shoulder, [0.0, 0.0, 0.333], atol=1e-9)
    assert reach == pytest.approx(0.858, abs=1e-3)
    rng = np.random.default_rng(0)

    def dist(q):
        return float(np.linalg.norm(kin.flange_pose(q).translation - shoulder))

    best_q = max((rng.uniform(kin.lower, kin.upper) for _ in range(2000)), key=dist)
    best = dist(best_q)
    assert best <= reach
    for _ in range(3000):
        q = np.clip(best_q + rng.normal(size=7) * 0.05, kin.lower, kin.upper)
        if (d := dist(q)) > best:
            best, best_q = d, q
    assert reach - 1e-3 < best <= reach + 1e-12
