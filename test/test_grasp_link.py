"""Grasp-link estimator: the tactile quadrant rule (002 §V-B), F/T torque, trajectory."""
import numpy as np
import pinocchio as pin
import pytest

from control_plans import integrate, make_plan, rot
from physint_msgs_py.records import GraspLinkEstimate
from physint_ros.core.control.grasp_controller import GraspController, GraspInputs
from physint_ros.core.estimation.grasp_link import GraspLinkEstimator, GraspLinkInputs, \
    read_pad, taxel_xy

EE_M_S = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.03]))
PITCH = 0.0045
K_PAD = 40.0          # kPa per mm


def pad_from_plane(theta_y=0.0, phi_x=0.0, depth0=0.0005):
    """Pressure of a flat surface touching the pad, rotated by theta_y about pad Y and
    phi_x about pad X (the grasp frame's orientation in the pad frame)."""
    x, y = taxel_xy(PITCH)
    n = rot([1, 0, 0], np.degrees(phi_x)) @ rot([0, 1, 0], np.degrees(theta_y)) @ [0, 0, 1]
    # plane through (0, 0, -depth0) with inward normal n: penetration = n·p - n·p0
    pen = (n[0] * x + n[1] * y + n[2] * 0.0 + n[2] * depth0) / n[2]
    return np.clip(pen, 0.0, None) * 1e3 * K_PAD


def quadrant_pad(rows, cols, kpa=30.0):
    pad = np.zeros((8, 5))
    pad[np.ix_(rows, cols)] = kpa
    return pad


def test_quadrant_rule_each_case():
    all_rows, all_cols = range(8), range(5)
    cases = {
        'aligned': (all_rows, all_cols, 'aligned', (0, 0)),
        'upper': (range(0, 4), all_cols, 'tilted_y', (0, +1)),
        'lower': (range(4, 8), all_cols, 'tilted_y', (0, -1)),
        'left': (all_rows, range(0, 2), 'tilted_x', (-1, 0)),
        'right': (all_rows, range(3, 5), 'tilted_x', (+1, 0)),
        'upper_left_corner': (range(0, 2), range(0, 2), 'tilted_xy', (-1, +1)),
        'centre_line': (all_rows, [2], 'partial', (0, 0)),
    }
    for name, (rows, cols, label, signs) in cases.items():
        r = read_pad(quadrant_pad(list(rows), list(cols)))
        assert r.contact == label, name
        np.testing.assert_array_equal(np.sign(r.tilt), signs, err_msg=name)
    assert read_pad(np.zeros((8, 5))).contact == 'none'
    with pytest.raises(ValueError, match='shape'):
        read_pad(np.zeros((5, 8)))


@pytest.mark.parametrize('theta_deg, phi_deg', [(4.0, 0.0), (-3.0, 0.0), (0.0, 5.0),
                                                (0.0, -2.5), (3.0, -3.0)])
def test_tilt_magnitude_from_the_pressure_plane(theta_deg, phi_deg):
    pad = pad_from_plane(np.radians(theta_deg), np.radians(phi_deg), depth0=0.0)
    r = read_pad(pad)
    assert r.contact.startswith('tilted')
    assert np.degrees(r.tilt[1]) == pytest.approx(theta_deg, abs=0.3)
    assert np.degrees(r.tilt[0]) == pytest.approx(phi_deg, abs=0.3)


def test_edge_contact_uses_the_nominal_tilt():
    r = read_pad(quadrant_pad([0], range(5)))           # one row at the tip end
    assert r.contact == 'tilted_y'
    assert r.tilt[1] == pytest.approx(np.radians(2.0))


def engaged_estimator(plan=None, **kw):
    plan = plan or make_plan(preshape='one_finger_precision', Sc=(1, 1, 1, 1, 1, 1))
    est = GraspLinkEstimator(plan, ee_M_sensor=EE_M_S, **kw)
    est.reset(pin.SE3.Identity())
    return est


def world_M_ee_default(plan):
    return plan.grasp_frame.to_se3() * plan.hand_frame.to_se3().inverse()


def test_tactile_cue_gives_the_orientation_correction():
    plan = make_plan(preshape='one_finger_precision')
    est = engaged_estimator(plan, filter_tau_s=0.0, use_trajectory=False)
    pad = pad_from_plane(np.radians(4.0), 0.0, depth0=0.0)
    state = est.step(GraspLinkInputs(world_M_ee_default(plan), None, {'f3': pad}), 0.0)
    assert state.contact == 'tilted_y' and state.sources == ['tactile']
    np.testing.assert_allclose(state.delta, [0.0, np.radians(4.0), 0.0], atol=np.radians(0.3))
    np.testing.assert_allclose(state.hMg.rotation, rot([0, 1, 0], np.degrees(state.delta[1])),
                               atol=1e-9)
    # aligned: back to identity, higher quality
    state2 = est.step(GraspLinkInputs(world_M_ee_default(plan), None,
                                      {'f3': quadrant_pad(range(8), range(5))}), 0.01)
    assert state2.contact == 'aligned' and state2.quality > state.quality
    np.testing.assert_allclose(state2.hMg.rotation, np.eye(3), atol=1e-9)
    rec = state2.to_record(1.5)
    assert GraspLinkEstimate.from_json(rec.to_json()) == rec


def test_pad_pose_maps_pad_axes_to_hand_axes():
    plan = make_plan()
    h_M_pad = pin.SE3(rot([0, 0, 1], 90.0), np.zeros(3))   # pad X = hand Y
    est = engaged_estimator(plan, filter_tau_s=0.0, use_trajectory=False)
    est.pad_frames = lambda joints: {'f1': h_M_pad}
    pad = pad_from_plane(np.radians(3.0), 0.0, depth0=0.0)  # about pad Y = hand -X
    state = est.step(GraspLinkInputs(world_M_ee_default(plan), None, {'f1': pad}), 0.0)
    np.testing.assert_allclose(state.delta, [-np.radians(3.0), 0.0, 0.0], atol=np.radians(0.3))


def test_ft_torque_cue_and_sensor_set_ablation():
    plan = make_plan(Sc=(1, 1, 1, 1, 1, 1))
    wrench_h = np.array([0.0, 0.0, -8.0, 0.35, -0.2, 0.0])    # environment on hand, at H
    h_M_s = plan.hand_frame.to_se3().actInv(EE_M_S)
    wrench_s = h_M_s.inverse().dualAction @ wrench_h
    tilted_pad = quadrant_pad(range(0, 4), range(5))
    for sensor_set in ('ft', 'ft_tactile'):
        est = engaged_estimator(plan, sensor_set=sensor_set, filter_tau_s=0.0,
                                use_trajectory=False, ft_rot_stiffness_Nm_per_rad=3.0,
                                ft_torque_deadband_Nm=0.05)
        state = est.step(GraspLinkInputs(world_M_ee_default(plan), wrench_s,
                                         {'f1': tilted_pad}), 0.0)
        if sensor_set == 'ft':
            assert state.sources == ['ft_torque'] and state.contact == 'force'
            np.testing.assert_allclose(state.delta, [0.3 / 3.0, -0.15 / 3.0, 0.0], atol=1e-9)
        else:
            assert state.sources == ['tactile', 'ft_torque']
            assert state.contact == 'tilted_y'
            assert state.delta[1] > -0.15 / 3.0          # tactile pulls Y toward +
    # about a free axis (power grasp: Sc wy = 0) a torque is a lever arm, not a misalignment
    est = engaged_estimator(make_plan(Sc=(1, 1, 1, 1, 0, 1)), sensor_set='ft',
                            filter_tau_s=0.0, use_trajectory=False)
    state = est.step(GraspLinkInputs(world_M_ee_default(plan), wrench_s, None), 0.0)
    np.testing.assert_allclose(state.delta, [0.3 / 3.0, 0.0, 0.0], atol=1e-9)


def test_free_dof_hand_rotation_leaves_the_grasp_frame_in_place():
    """Power grasp, Y free: the hand rolls 10 deg about Y; G does not roll with it."""
    plan = make_plan(Sc=(1, 1, 1, 1, 0, 1))
    est = engaged_estimator(plan, sensor_set='ft', filter_tau_s=0.0, use_trajectory=False)
    world_M_ee = world_M_ee_default(plan)
    e_M_h = plan.hand_frame.to_se3()
    est.step(GraspLinkInputs(world_M_ee, np.zeros(6), None), 0.0)
    world_M_hand = world_M_ee * e_M_h * pin.SE3(rot([0, 1, 0], 10.0) @ rot([1, 0, 0], 4.0),
                                                  np.zeros(3))
    state = est.step(GraspLinkInputs(world_M_hand * e_M_h.inverse(), np.zeros(6), None), 0.01)
    world_R_g = (world_M_hand * state.hMg).rotation
    g0 = plan.grasp_frame.to_se3().rotation
    # about Y the grasp frame stayed put; about X (constrained) it turned with the hand
    residual = pin.log3(g0.T @ world_R_g)
    assert abs(residual[1]) < np.radians(0.5)
    assert residual[0] == pytest.approx(np.radians(4.0), abs=np.radians(0.5))


def _walk(est, plan, t_dir_world, steps=200, closed=True):
    world_M_ee = world_M_ee_default(plan)
    state = None
    for k in range(steps):
        world_M_ee = pin.SE3(world_M_ee.rotation, world_M_ee.translation + 1e-4 * t_dir_world)
        state = est.step(GraspLinkInputs(world_M_ee, np.zeros(6), None, grasp_closed=closed),
                         0.002 * k)
    return world_M_ee, state


def test_trajectory_tangent_aligns_the_task_frame_with_the_motion():
    """A power grasp (Y free) pulls along a direction 12 deg off the planned one about Y
    (a hinge the model does not know); the estimate turns T's axis onto the motion
    (001 §6.2.1)."""
    plan = make_plan(Sc=(1, 1, 1, 1, 0, 1))
    est = engaged_estimator(plan, sensor_set='ft', filter_tau_s=0.0)
    e_M_h = plan.hand_frame.to_se3()
    world_R_hand = (world_M_ee_default(plan) * e_M_h).rotation
    t_dir_world = world_R_hand @ rot([0, 1, 0], 12.0) @ [0, 0, 1]
    world_M_ee, state = _walk(est, plan, t_dir_world)
    assert 'trajectory' in state.sources
    g_M_t = plan.grasp_frame.to_se3().actInv(plan.task_frame.to_se3())
    world_R_t = (world_M_ee * e_M_h * state.hMg * g_M_t).rotation
    np.testing.assert_allclose(world_R_t @ [0, 0, 1], t_dir_world, atol=1e-6)
    # a deviation about a constrained axis (X) is left to the F/T and tactile cues
    est = engaged_estimator(plan, sensor_set='ft', filter_tau_s=0.0)
    _, state = _walk(est, plan, world_R_hand @ rot([1, 0, 0], 12.0) @ [0, 0, 1])
    np.testing.assert_allclose(state.delta, 0.0, atol=1e-9)
    # and a hand that does not hold the part (a palm pushing it) may slide: no cue
    est = engaged_estimator(plan, sensor_set='ft', filter_tau_s=0.0)
    _, state = _walk(est, plan, t_dir_world, closed=False)
    assert 'trajectory' not in state.sources
    np.testing.assert_allclose(state.delta, 0.0, atol=1e-9)


def test_free_estimator_returns_the_model_prior_and_locks_on_interaction():
    plan = make_plan()
    est = GraspLinkEstimator(plan, ee_M_sensor=EE_M_S)
    hMg_prior = pin.SE3(rot([0, 1, 0], 3.0), np.array([0.001, 0.002, 0.004]))
    state = est.step(GraspLinkInputs(world_M_ee_default(plan), np.zeros(6), None,
                                     hMg_model=hMg_prior, grasp_phase='grasping'), 0.0)
    assert not state.engaged and state.sources == ['model'] and state.quality < 0.5
    assert state.hMg.isApprox(hMg_prior)
    state = est.step(GraspLinkInputs(world_M_ee_default(plan), np.zeros(6), None,
                                     hMg_model=hMg_prior, grasp_phase='interacting'), 0.01)
    assert state.engaged and est.engaged
    np.testing.assert_allclose(state.hMg.translation, 0.0)      # where the grasp holds it
    np.testing.assert_allclose(state.hMg.rotation, hMg_prior.rotation, atol=1e-12)
    with pytest.raises(ValueError, match='sensor_set'):
        GraspLinkEstimator(plan, sensor_set='vision')


def test_closed_loop_tactile_alignment_on_a_flat_surface():
    """002 §V-B: the grasp controller rotates the pad until all four quadrants touch."""
    plan = make_plan(preshape='one_finger_precision', posture='one_finger_precision',
                     Sc=(1, 1, 1, 1, 1, 1), e_M_h=pin.SE3(np.eye(3), np.array([0, 0, 0.18])))
    ctrl = GraspController(plan, None)
    ctrl.phase, ctrl.stage = 'interacting', 'holding'
    est = engaged_estimator(plan, sensor_set='ft_tactile', use_trajectory=False,
                            filter_tau_s=0.02)
    world_M_g = plan.grasp_frame.to_se3()
    e_M_h = plan.hand_frame.to_se3()
    true_h_M_g = pin.SE3(rot([0, 1, 0], 6.0) @ rot([1, 0, 0], -4.0), np.zeros(3))
    world_M_ee = world_M_g * true_h_M_g.inverse() * e_M_h.inverse()
    dt, contacts = 0.002, []
    for k in range(3000):
        h_M_g = (world_M_ee * e_M_h).actInv(world_M_g)
        ang = pin.log3(h_M_g.rotation)
        pad = pad_from_plane(ang[1], ang[0], depth0=0.0002)
        state = est.step(GraspLinkInputs(world_M_ee, None, {'f3': pad}), k * dt)
        out = ctrl.step(GraspInputs(world_M_ee, pin.SE3.Identity(), {}, {'f3': pad},
                                    np.zeros(6), state, 'interacting'), k * dt)
        world_M_ee = integrate(world_M_ee, out.twist_ee, dt)
        contacts.append(state.contact)
    assert contacts[0] != 'aligned' and contacts[-1] == 'aligned'
    residual = np.degrees(np.linalg.norm(
        pin.log3((world_M_ee * e_M_h).actInv(world_M_g).rotation)))
    assert residual < 1.0


def test_span_test_is_the_unique_count_test():
    # read_pad's plane fit asks whether the touched taxels span an axis
    from physint_ros.core.estimation.grasp_link import _spans, taxel_xy
    pitch = 0.0045
    x, y = taxel_xy(pitch)
    rng = np.random.default_rng(0)
    for _ in range(500):
        touch = rng.random((8, 5)) < rng.uniform(0.02, 0.5)
        for v in (x[touch], y[touch]):
            assert _spans(v, pitch) == (np.unique(np.round(v / pitch, 3)).size >= 2)


def test_direct_least_squares_is_numpys():
    from physint_ros.core.estimation.grasp_link import _lstsq
    rng = np.random.default_rng(1)
    for _ in range(300):
        m = int(rng.integers(2, 40))
        cols = [rng.normal(size=m) for _ in range(int(rng.integers(1, 3)))]
        A = np.column_stack([np.ones(m)] + cols)
        b = rng.normal(size=m) * 1e-3
        assert np.array_equal(_lstsq(A, b), np.linalg.lstsq(A, b, rcond=None)[0])
