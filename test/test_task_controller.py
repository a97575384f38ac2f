"""Task controller: eq. 6 signs, eq. 7 against pinocchio, compliance, termination."""
import numpy as np
import pinocchio as pin
import pytest

from control_plans import make_plan, random_se3, rot
from physint_ros.core.control.task_controller import TaskController, TaskInputs

EE_M_S = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.03]))
WORLD_M_EE = pin.SE3(np.diag([1.0, -1.0, -1.0]), np.array([0.6, 0.0, 1.11]))


def link(hMg=None):
    """The grasp-link estimate HMG the task runs on (identity by default)."""
    return hMg if hMg is not None else pin.SE3.Identity()


def sensor_wrench_from_hand_on_object_in_t(ctrl, f_t, hMg=None):
    """The compensated sensor wrench (environment on hand, sensor frame) that gives f_t."""
    hMg = hMg if hMg is not None else pin.SE3.Identity()
    s_M_t = EE_M_S.actInv(ctrl.ee_M_task(hMg))
    return s_M_t.dualAction @ (-np.asarray(f_t, dtype=float))


def step(ctrl, f_t, t, hMg=None, phase='interacting', world_M_ee=WORLD_M_EE):
    w = None if f_t is None else sensor_wrench_from_hand_on_object_in_t(ctrl, f_t, hMg)
    return ctrl.step(TaskInputs(w, link(hMg), phase, world_M_ee), t)


def test_eq6_force_above_reference_moves_away():
    plan = make_plan(Sf=(0, 0, 1, 0, 0, 0), f_ref=(0, 0, 10.0, 0, 0, 0),
                     v_ref=(0.01, 0, 0, 0, 0, 0))
    ctrl = TaskController(plan, EE_M_S, lateral_gain=0.0, rot_gain=0.0)
    K = plan.stiffness[2]
    v_hard = ctrl.task_twist(np.array([0, 0, 15.0, 0, 0, 0]))
    v_soft = ctrl.task_twist(np.array([0, 0, 5.0, 0, 0, 0]))
    assert v_hard[2] == pytest.approx(-5.0 / K)        # pushing too hard: back off (-Z_T)
    assert v_soft[2] == pytest.approx(+5.0 / K)        # too soft: press on (+Z_T)
    assert v_hard[0] == pytest.approx(0.01)            # velocity axis keeps v*
    np.testing.assert_allclose(ctrl.task_twist(np.array([0, 0, 10.0, 0, 0, 0]))[[1, 2]], 0.0)


def test_eq6_sign_through_the_sensor_wrench():
    """The environment pushing the hand back harder than f* makes the flange retreat."""
    plan = make_plan(Sf=(0, 0, 1, 0, 0, 0), f_ref=(0, 0, 10.0, 0, 0, 0),
                     v_ref=(0, 0, 0, 0, 0, 0), force_cap=50.0)
    ctrl = TaskController(plan, EE_M_S, a_max=100.0)
    out = None
    for k in range(5):
        out = step(ctrl, [0, 0, 20.0, 0, 0, 0], 0.01 * k)
    v_world = WORLD_M_EE.rotation @ out.twist_ee[:3]
    # T's Z points down in the world (G_DOWN): retreating means moving up
    assert v_world[2] > 0
    assert out.force_along_task == pytest.approx(20.0)


@pytest.mark.parametrize('seed', range(5))
def test_eq7_chain_against_pinocchio_motion_of_the_task_frame(seed):
    rng = np.random.default_rng(seed)
    e_M_h, h_M_g, g_M_t = random_se3(rng), random_se3(rng), random_se3(rng)
    plan = make_plan(e_M_h=e_M_h, g_M_t=g_M_t)
    ctrl = TaskController(plan, EE_M_S)
    v_t = rng.normal(size=6) * 0.1
    e_M_t = ctrl.ee_M_task(h_M_g)
    np.testing.assert_allclose(e_M_t.homogeneous, (e_M_h * h_M_g * g_M_t).homogeneous,
                               atol=1e-12)
    v_e = e_M_h.action @ h_M_g.action @ g_M_t.action @ v_t     # eq. 7
    # Move the flange by v_e for a short time and look at the task frame's own motion.
    dt = 1e-6
    e0_M_e1 = pin.exp6(pin.Motion(v_e * dt))
    t0_M_t1 = e_M_t.inverse() * e0_M_e1 * e_M_t
    np.testing.assert_allclose(pin.log6(t0_M_t1).vector / dt, v_t, atol=1e-6)
    # ... and the velocity of T's origin, as a point carried by the flange (ee axes).
    r = e_M_t.translation
    v_point_e = v_e[:3] + np.cross(v_e[3:], r)
    np.testing.assert_allclose(v_point_e, e_M_t.rotation @ v_t[:3], atol=1e-12)
    np.testing.assert_allclose(v_e[3:], e_M_t.rotation @ v_t[3:], atol=1e-12)


def test_controller_output_follows_eq7_through_the_estimated_link():
    rng = np.random.default_rng(7)
    h_M_g = pin.SE3(rot([1, 0, 0], 8.0), np.array([0.003, -0.002, 0.001]))
    plan = make_plan(g_M_t=random_se3(rng, 0.05))
    ctrl = TaskController(plan, EE_M_S, a_max=1e3, alpha_max=1e3, cap_gain=1.0)
    out = step(ctrl, [0, 0, 1.0, 0, 0, 0], 0.0, hMg=h_M_g)
    out = step(ctrl, [0, 0, 1.0, 0, 0, 0], 0.001, hMg=h_M_g)
    e_M_t = ctrl.ee_M_task(h_M_g)
    expected = e_M_t.action @ np.array([0, 0, 0.02, 0, 0, 0])
    np.testing.assert_allclose(out.twist_ee, expected, atol=1e-9)


def test_lateral_compliance_yields_to_tangential_force():
    plan = make_plan()
    ctrl = TaskController(plan, EE_M_S, lateral_gain=0.004, lateral_deadband_N=0.5)
    v = ctrl.task_twist(np.array([3.0, -2.0, 5.0, 0.0, 0.0, 0.0]))
    # hand pushes the object +X_T: the object pushes back, the hand gives way along -X_T
    assert v[0] < 0 and v[1] > 0
    lateral = np.array([3.0, -2.0])
    expected = -0.004 * lateral * (np.linalg.norm(lateral) - 0.5) / np.linalg.norm(lateral)
    np.testing.assert_allclose(v[:2], expected)
    # rotational compliance: a torque makes the hand turn with it
    v = ctrl.task_twist(np.array([0, 0, 5.0, 0.5, 0.0, -0.2]))
    assert v[3] < 0 and v[5] > 0
    # inside the deadband nothing moves sideways
    np.testing.assert_allclose(ctrl.task_twist(np.array([0.3, 0.2, 5.0, 0, 0, 0]))[:2], 0.0)


def test_a_plan_without_lateral_compliance_does_not_yield_sideways():
    """limits.lateral_compliance 0 (a palm pushing a lever): a tangential force moves
    the hand neither way; the rotational compliance and the task speed stay."""
    plan = make_plan()
    plan.limits['lateral_compliance'] = 0.0
    ctrl = TaskController(plan, EE_M_S, lateral_gain=0.004, lateral_deadband_N=0.5)
    v = ctrl.task_twist(np.array([3.0, -2.0, 5.0, 0.5, 0.0, 0.0]))
    np.testing.assert_allclose(v[:2], 0.0)
    assert v[2] == pytest.approx(0.02) and v[3] < 0


def test_speed_along_task_decreases_toward_the_cap():
    plan = make_plan(force_cap=15.0)
    ctrl = TaskController(plan, EE_M_S, cap_gain=0.002, cap_margin=1.1)
    speeds = [ctrl.task_twist(np.array([0, 0, f, 0, 0, 0]))[2] for f in (0, 5, 10, 14, 16.4)]
    assert speeds[0] == pytest.approx(0.02) and speeds[1] == pytest.approx(0.02)
    assert all(a >= b for a, b in zip(speeds, speeds[1:]))
    assert speeds[3] == pytest.approx(0.002 * (16.5 - 14))
    assert speeds[4] > 0.0      # still moving at the cap, so the cap is reached


def test_done_on_force_cap_then_zero_twist():
    ctrl = TaskController(make_plan(force_cap=15.0), EE_M_S)
    t = 0.0
    for f in np.linspace(0.0, 14.9, 50):
        out = step(ctrl, [0, 0, f, 0, 0, 0], t)
        t += 0.002
        assert out.status.phase == 'interacting'
    v_before = WORLD_M_EE.rotation @ out.twist_ee[:3]
    out = step(ctrl, [0, 0, 15.2, 0, 0, 0], t)
    assert out.status.phase == 'done' and 'force cap' in out.status.reason
    v_done = WORLD_M_EE.rotation @ out.twist_ee[:3]
    # braking to rest at a_brake (no jolt): slower than before, never faster into the part
    assert v_done[2] > v_before[2] and np.linalg.norm(v_done) < np.linalg.norm(v_before)
    for k in range(1, 11):
        out = step(ctrl, [0, 0, 1.0, 0, 0, 0], t + 0.002 * k)
        assert out.status.phase == 'done'
    np.testing.assert_allclose(out.twist_ee, 0.0, atol=1e-12)
    assert ctrl.peak_force_along_task == pytest.approx(15.2)
    # done, but the arm stopped a little into the stop: it backs off until at the cap
    for k in range(20):
        out = step(ctrl, [0, 0, 18.0, 0, 0, 0], t + 0.004 + 0.002 * k)
    assert out.status.phase == 'done'
    v_world = WORLD_M_EE.rotation @ out.twist_ee[:3]
    assert v_world[2] > 0 and np.linalg.norm(v_world[:2]) < 1e-9     # up: away from the part
    out = step(ctrl, [0, 0, 14.0, 0, 0, 0], t + 0.1)
    np.testing.assert_array_equal(out.twist_ee, 0.0)


def test_stale_wrench_gives_zero_twist_then_resumes():
    ctrl = TaskController(make_plan(), EE_M_S)
    out = None
    for k in range(20):
        out = step(ctrl, [0, 0, 2.0, 0, 0, 0], 0.002 * k)
    assert np.linalg.norm(out.twist_ee) > 0
    out = step(ctrl, None, 0.05)
    np.testing.assert_array_equal(out.twist_ee, 0.0)
    assert out.status.phase == 'interacting' and 'stale' in out.status.reason
    out = step(ctrl, [0, 0, 2.0, 0, 0, 0], 0.052)
    assert 0 < np.linalg.norm(out.twist_ee) < 0.02     # ramps up again from rest


def test_missing_grasp_link_stops():
    ctrl = TaskController(make_plan(), EE_M_S)
    out = ctrl.step(TaskInputs(np.zeros(6), None, 'interacting', WORLD_M_EE), 0.0)
    np.testing.assert_array_equal(out.twist_ee, 0.0)
    assert 'grasp link' in out.status.reason


def test_phases_mirror_the_grasp_controller_and_fail_with_it():
    ctrl = TaskController(make_plan(), EE_M_S)
    for phase in ('idle', 'reaching', 'grasping'):
        out = step(ctrl, [0, 0, 0, 0, 0, 0], 0.0, phase=phase)
        assert out.status.phase == phase
        np.testing.assert_array_equal(out.twist_ee, 0.0)
    out = step(ctrl, [0, 0, 0, 0, 0, 0], 0.0, phase='failed')
    assert out.status.phase == 'failed' and 'grasp' in out.status.reason


def test_travel_done_from_the_motion_of_the_grasp_frame():
    plan = make_plan(travel=0.03, force_cap=15.0)
    ctrl = TaskController(plan, EE_M_S, travel_margin=1.0)
    world_M_ee = WORLD_M_EE
    out = None
    for k in range(40):
        # T's Z is world -Z: move the flange down 1 mm per step
        world_M_ee = pin.SE3(world_M_ee.rotation,
                             world_M_ee.translation - np.array([0, 0, 0.001]))
        out = step(ctrl, [0, 0, 3.0, 0, 0, 0], 0.01 * k, world_M_ee=world_M_ee)
        if out.status.phase != 'interacting':
            break
    assert out.status.phase == 'done' and 'travel' in out.status.reason
    assert out.travel == pytest.approx(0.03, abs=1.5e-3)
    # by default a translation ends at the planned travel (the path length of the estimated
    # G is the part's), a turn at 1.5 x (a part turned by friction slips under the hand)
    ctrl = TaskController(plan, EE_M_S)
    assert ctrl.params['travel_margin'] == pytest.approx(1.0)
    assert ctrl.params['turn_travel_margin'] == pytest.approx(1.5)


def _tip_push(turn_per_mm_rad: float, steps: int = 60):
    """A book-style push (v* along -X_T, f* into the part along +Z_T, limits.travel 30 mm
    and travel_turn_rad 0.2): T moves 1 mm a step along -X_T turning `turn_per_mm_rad`
    about Y_T (d x n: the part tips about a hinge below the contact). Returns the step
    the task ended at, its output and the controller."""
    from dataclasses import replace
    base = make_plan(Sf=(0, 0, 1, 0, 0, 0), f_ref=(0, 0, 10.0, 0, 0, 0),
                     v_ref=(-0.02, 0, 0, 0, 0, 0), travel=0.03, force_cap=15.0)
    plan = replace(base, limits={**base.limits, 'travel_turn_rad': 0.2})
    ctrl = TaskController(plan, EE_M_S)
    ee_M_t = ctrl.ee_M_task(pin.SE3.Identity())
    world_M_t0 = WORLD_M_EE * ee_M_t
    out = None
    for k in range(steps):
        world_M_t = world_M_t0 * pin.SE3(rot((0, 1, 0), np.degrees(k * turn_per_mm_rad)),
                                         np.array([-0.001 * k, 0.0, 0.0]))
        out = step(ctrl, [0, 0, 10.0, 0, 0, 0], 0.01 * k,
                   world_M_ee=world_M_t * ee_M_t.inverse())
        if out.status.phase != 'interacting':
            return k, out, ctrl
    return steps, out, ctrl


def test_a_tip_push_ends_when_both_its_turn_and_its_travel_are_done():
    """limits.travel_turn_rad (the book): the part's turn, read as T's rotation about
    d x n, must be done as well as the travel; each alone overstates the tip (the pad
    creeps along the top; a pad near the edge rocks over it)."""
    # turning 0.02 rad per mm: the 0.2 rad after 10 mm, the travel (30 mm) ends it
    k, out, ctrl = _tip_push(0.02)
    assert out.status.phase == 'done' and 'turn and travel done' in out.status.reason
    assert 29 <= k <= 31 and ctrl.turn == pytest.approx(0.02 * k, abs=0.011)
    # 0.005 rad per mm: the 30 mm travel alone does not end it; the turn does, at 40 mm
    k, out, ctrl = _tip_push(0.005)
    assert out.status.phase == 'done' and 'turn and travel done' in out.status.reason
    assert 39 <= k <= 41 and out.travel == pytest.approx(0.040, abs=1.5e-3)
    # no turn (the pad slides over a part that does not tip), or a turn the wrong way:
    # 1.5 x the travel bounds the push
    for rate in (0.0, -0.01):
        k, out, ctrl = _tip_push(rate)
        assert out.status.phase == 'done' and out.status.reason.startswith('travel done'), \
            out.status.reason
        assert 44 <= k <= 46 and 'turned' in out.status.reason
        assert ctrl.turn == pytest.approx(rate * k, abs=0.011)


def test_a_turn_goal_needs_a_force_axis_across_the_task_direction_and_a_travel():
    from dataclasses import replace
    base = make_plan(travel=0.03)             # v* along Z_T, no force axis
    with pytest.raises(ValueError, match='travel_turn_rad'):
        TaskController(replace(base, limits={**base.limits, 'travel_turn_rad': 0.2}),
                       EE_M_S)
    # a tip push with no travel: the turn alone never ends it
    base = make_plan(Sf=(0, 0, 1, 0, 0, 0), f_ref=(0, 0, 10.0, 0, 0, 0),
                     v_ref=(-0.02, 0, 0, 0, 0, 0))
    with pytest.raises(ValueError, match='limits.travel'):
        TaskController(replace(base, limits={**base.limits, 'travel_turn_rad': 0.2}),
                       EE_M_S)


def test_a_straight_task_counts_its_displacement_not_its_path_length():
    """limits.straight_travel (the planner's, for lifts and prismatic parts): the flange
    zigzags 2 mm sideways on each 1 mm step along the task direction (world -Z here); the
    path of T is sqrt(5) x longer than its displacement, which alone counts."""
    from dataclasses import replace
    base = make_plan(travel=0.03, force_cap=15.0)
    travels = {}
    for straight in (False, True):
        limits = {**base.limits, **({'straight_travel': 1.0} if straight else {})}
        ctrl = TaskController(replace(base, limits=limits), EE_M_S, travel_margin=1.0)
        world_M_ee, out = WORLD_M_EE, None
        for k in range(20):
            side = 0.002 if k % 2 else -0.002
            world_M_ee = pin.SE3(WORLD_M_EE.rotation, WORLD_M_EE.translation +
                                 np.array([side, 0.0, -0.001 * (k + 1)]))
            out = step(ctrl, [0, 0, 3.0, 0, 0, 0], 0.01 * k, world_M_ee=world_M_ee)
            if out.status.phase != 'interacting':
                break
        travels[straight] = (out.travel, k, out.status.phase)
    # the path length ended the task early (after 13 of 30 mm), the displacement did not
    assert travels[False][2] == 'done' and travels[False][1] < 15, travels
    assert travels[True][2] == 'interacting', travels
    assert travels[True][0] == pytest.approx(0.019, abs=1e-3)


def test_timeout_lost_contact_and_safety_fail():
    ctrl = TaskController(make_plan(timeout=1.0), EE_M_S)
    step(ctrl, [0, 0, 1.0, 0, 0, 0], 0.0)
    out = step(ctrl, [0, 0, 1.0, 0, 0, 0], 1.01)
    assert out.status.phase == 'failed' and 'timeout' in out.status.reason

    ctrl = TaskController(make_plan(), EE_M_S, lost_time_s=0.5)
    step(ctrl, [0, 0, 5.0, 0, 0, 0], 0.0)
    out = None
    for k in range(1, 40):
        out = step(ctrl, [0, 0, 0.0, 0, 0, 0], 0.02 * k)
        if out.status.phase != 'interacting':
            break
    assert out.status.phase == 'failed' and out.status.reason == 'lost contact'

    ctrl = TaskController(make_plan(force_cap=15.0), EE_M_S)
    out = step(ctrl, [60.0, 0, 0, 0, 0, 0], 0.0)
    assert out.status.phase == 'failed' and 'safety' in out.status.reason
    ctrl = TaskController(make_plan(force_cap=15.0), EE_M_S, safety_torque_Nm=2.0)
    out = step(ctrl, [0, 0, 5.0, 0, 2.5, 0], 0.0)
    assert out.status.phase == 'failed' and '|m|' in out.status.reason


def test_twist_is_rate_limited():
    ctrl = TaskController(make_plan(v_ref=(0, 0, 0.5, 0, 0, 0)), EE_M_S, v_max=0.05,
                          a_max=0.3, cap_gain=1.0)
    speeds = []
    for k in range(400):
        out = step(ctrl, [0, 0, 1.0, 0, 0, 0], 0.001 * k)
        speeds.append(np.linalg.norm(out.twist_ee[:3]))
    assert max(speeds) <= 0.05 + 1e-12
    assert np.max(np.diff(speeds)) <= 0.3 * 0.001 + 1e-12


def test_bad_plan_and_params_are_rejected():
    with pytest.raises(ValueError, match='stiffness'):
        TaskController(make_plan(Sf=(0, 0, 1, 0, 0, 0), stiffness=(1, 1, 0, 1, 1, 1)))
    with pytest.raises(ValueError, match='unknown parameters'):
        TaskController(make_plan(), lateral_gian=0.1)


def test_force_reference_task_done_when_held():
    """A button push (f* along Z_T, Sf = [0,0,1,0,0,0], no v*) is done once the force
    has held within 10 % of f* for force_hold_s, not before, and a force off the
    reference restarts the clock."""
    plan = make_plan(Sf=(0, 0, 1, 0, 0, 0), f_ref=(0, 0, 5.0, 0, 0, 0), v_ref=(0,) * 6,
                     travel=0.008, timeout=60.0)
    ctrl = TaskController(plan, EE_M_S)
    assert ctrl.kind == 'force'
    t = 0.0
    for _ in range(200):                                   # 0.4 s at the reference
        out = step(ctrl, [0, 0, 5.0, 0, 0, 0], t)
        t += 0.002
    assert out.status.phase == 'interacting'
    out = step(ctrl, [0, 0, 3.0, 0, 0, 0], t)              # off the reference: clock reset
    t += 0.002
    for _ in range(400):                                   # 0.8 s held: not yet
        out = step(ctrl, [0, 0, 4.8, 0, 0, 0], t)
        t += 0.002
    assert out.status.phase == 'interacting'
    while out.status.phase == 'interacting' and t < 3.0:
        out = step(ctrl, [0, 0, 4.8, 0, 0, 0], t)
        t += 0.002
    assert out.status.phase == 'done' and 'force reference held' in out.status.reason


def test_a_controller_joining_mid_interaction_resumes_the_travel_done():
    """Restarted while the grasp controller holds the part (issue 11): the travel already
    done is counted from the plan's task frame O·OMT, and the task goes on to the planned
    travel; a controller that saw the grasp first starts from zero wherever the hand is."""
    world_M_object = pin.SE3.Identity()            # make_plan: O is the world frame
    plan = make_plan(travel=0.03, force_cap=15.0)
    e_M_h = plan.hand_frame.to_se3()

    def ee_at(depth=0.0, turn=0.0):
        # T = H (identity grasp link and GMT): down `depth` along T's Z, turned about it
        world_M_hand = plan.task_frame.to_se3() * pin.SE3(rot([0, 0, 1], np.degrees(turn)),
                                                          np.array([0.0, 0.0, depth]))
        return world_M_hand * e_M_h.inverse()

    ctrl = TaskController(plan, EE_M_S, travel_margin=1.0)
    w = sensor_wrench_from_hand_on_object_in_t(ctrl, [0, 0, 3.0, 0, 0, 0])
    out = ctrl.step(TaskInputs(w, link(), 'interacting', ee_at(0.02), world_M_object), 0.01)
    assert ctrl.resumed_from == pytest.approx(0.02, abs=1e-9)
    assert out.travel == pytest.approx(0.02, abs=1e-9) and out.twist_ee[2] != 0.0
    for k, depth in enumerate(np.arange(0.021, 0.035, 0.001)):
        out = ctrl.step(TaskInputs(w, link(), 'interacting', ee_at(depth), world_M_object),
                        0.02 + 0.01 * k)
        if out.status.phase != 'interacting':
            break
    assert out.status.phase == 'done' and depth == pytest.approx(0.03, abs=1.5e-3)

    fresh = TaskController(plan, EE_M_S)
    fresh.step(TaskInputs(w, link(), 'grasping', ee_at(0.02), world_M_object), 0.0)
    out = fresh.step(TaskInputs(w, link(), 'interacting', ee_at(0.02), world_M_object), 0.01)
    assert fresh.resumed_from is None and out.travel == 0.0

    turn = make_plan(v_ref=(0, 0, 0, 0, 0, 0.5), travel=0.6)
    ctrl = TaskController(turn, EE_M_S)
    w = sensor_wrench_from_hand_on_object_in_t(ctrl, [0, 0, 0, 0, 0, 0.2])
    out = ctrl.step(TaskInputs(w, link(), 'interacting', ee_at(turn=0.25), world_M_object),
                    0.0)
    assert out.travel == pytest.approx(0.25, abs=1e-9)
    ctrl = TaskController(turn, EE_M_S)
    out = ctrl.step(TaskInputs(w, link(), 'interacting', ee_at(turn=-0.1), world_M_object),
                    0.0)
    assert out.travel == pytest.approx(-0.1, abs=1e-9)


def _turn_off_axis(centre_gain: float, offset=(0.015, 0.0, 0.0), seconds: float = 3.0):
    """A knob turned by a fingertip pressed off its axis (001 §6.2.1's trajectory rule in
    rotation form): T's origin is the believed centre, the true axis is `offset` (in T0)
    away. The tip sticks to the knob face through a lateral spring of 2000 N/m and the
    knob turns with the hand; the controller sees that spring's force and a 6 N press.
    Returns (controller, largest lateral force over the last second, N)."""
    plan = make_plan(Sf=(0, 0, 1, 0, 0, 0), f_ref=(0, 0, 6.0, 0, 0, 0),
                     v_ref=(0, 0, 0, 0, 0, -0.3), travel=3.0, force_cap=15.0, timeout=30.0)
    ctrl = TaskController(plan, EE_M_S, centre_gain=centre_gain, a_max=100.0,
                          alpha_max=100.0)
    world_M_ee = WORLD_M_EE
    w_M_t0 = world_M_ee * ctrl.ee_M_task(pin.SE3.Identity())
    axis_w = w_M_t0.rotation @ ctrl.dir_t                       # the turn, in the world
    c_w = w_M_t0.act(np.asarray(offset, dtype=float))          # a point on the true axis
    k_s, dt, worst = 2000.0, 0.002, 0.0
    for k in range(int(seconds / dt)):
        w_M_t = world_M_ee * ctrl.ee_M_task(pin.SE3.Identity())
        turned = pin.log3(w_M_t.rotation @ w_M_t0.rotation.T) @ axis_w
        # where the knob has carried the face point the tip first touched
        p_k = c_w + pin.exp3(axis_w * turned) @ (w_M_t0.translation - c_w)
        f_env_w = k_s * (p_k - w_M_t.translation)                # knob on the tip
        f_t = -(w_M_t.rotation.T @ f_env_w)                       # hand on knob, in T
        f_t[2] = 6.0
        out = step(ctrl, np.concatenate([f_t, np.zeros(3)]), k * dt, world_M_ee=world_M_ee)
        assert out.status.phase == 'interacting', out.status.reason
        world_M_ee = pin.SE3(world_M_ee * pin.exp6(pin.Motion(out.twist_ee * dt)))
        if k * dt >= seconds - 1.0:
            worst = max(worst, float(np.linalg.norm(f_t[:2])))
    return ctrl, worst


def test_a_turn_finds_the_true_axis_from_the_lateral_compliance():
    """The rotation centre moves onto the true axis (15 mm off the believed one), so the
    tip orbits it and the lateral force that held the knob back falls to the deadband
    (0.5 N); without it the compliance alone follows the orbit with ω r / lateral_gain +
    deadband = 0.3 · 0.015 / 0.004 + 0.5 = 1.6 N against the knob."""
    ctrl, worst = _turn_off_axis(centre_gain=2.0)
    np.testing.assert_allclose(ctrl.centre, [0.015, 0.0, 0.0], atol=1.5e-3)
    assert worst < 0.6
    fixed, worst_fixed = _turn_off_axis(centre_gain=0.0)
    np.testing.assert_allclose(fixed.centre, 0.0)
    assert worst_fixed == pytest.approx(1.6, abs=0.1)
    # the other way round, and bounded by centre_max_m
    ctrl, _ = _turn_off_axis(centre_gain=2.0, offset=(0.0, -0.012, 0.0))
    np.testing.assert_allclose(ctrl.centre, [0.0, -0.012, 0.0], atol=1.5e-3)
    ctrl, _ = _turn_off_axis(centre_gain=2.0, offset=(0.08, 0.0, 0.0), seconds=2.0)
    assert np.linalg.norm(ctrl.centre) == pytest.approx(ctrl.params['centre_max_m'])
