"""core.episode: one draw per seed, one judge per criterion, one termination rule."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from physint_ros.core.episode import draw_believed_poses, Episode, SETTLE_S, UNDISTURBED_M
from physint_ros.core.planner import plan as make_plan
from physint_ros.core.scenario import load_scenario


@pytest.fixture(scope='module')
def door():
    sc = load_scenario('door_handle_turn')
    return sc, make_plan(sc.object(sc.request.object).model, sc.request)


def test_the_draw_is_fixed_by_the_seed_and_within_the_bounds(door):
    sc, _ = door
    models = sc.models
    a = draw_believed_poses(models, 5.0, 0.02, seed=7)
    b = Episode(sc, seed=7, rotation_deg=5.0, translation_m=0.02).believed_poses()
    assert a['office_door'].isApprox(b['office_door'], 1e-12)
    other = draw_believed_poses(models, 5.0, 0.02, seed=8)['office_door']
    assert not other.isApprox(a['office_door'], 1e-6)
    true = models[0].world_M_object()
    for seed in range(20):
        err = true.actInv(draw_believed_poses(models, 5.0, 0.02, seed)['office_door'])
        moved = draw_believed_poses(models, 5.0, 0.02, seed)['office_door'].translation - \
            true.translation
        assert np.degrees(np.linalg.norm(pin.log3(err.rotation))) <= 5.0 + 1e-9
        assert np.linalg.norm(moved) <= 0.02 + 1e-12
    exact = draw_believed_poses(models, 3.0, 0.01, seed=1, exact=True)['office_door']
    assert np.linalg.norm(exact.translation - true.translation) == pytest.approx(0.01)
    assert np.degrees(np.linalg.norm(pin.log3(true.rotation.T @ exact.rotation))) == \
        pytest.approx(3.0)


def test_set_pose_errors_replace_the_draw_for_the_named_object_only():
    """001 §6.2.3's protocol: 5 deg about one axis of O, nothing else wrong."""
    sc = load_scenario('pick_place')                  # three objects
    err = pin.SE3(pin.exp3(np.array([0.0, np.radians(-5.0), 0.0])), np.zeros(3))
    ep = Episode(sc, seed=3, rotation_deg=5.0, translation_m=0.02,
                 pose_errors={'pp_block': err})
    believed = ep.believed_poses()
    for m in sc.models:
        true = m.world_M_object()
        expected = true * err if m.name == 'pp_block' else true
        assert believed[m.name].isApprox(expected, 1e-12), m.name
    # about O's own Y axis, not the world's: on the cabinet (O yawed -90 deg) the believed
    # Y axis of O is the true one
    cab = load_scenario('sliding_door')
    R = cab.models[0].world_M_object().rotation
    got = Episode(cab, pose_errors={cab.models[0].name: err}).believed_poses()
    np.testing.assert_allclose(got[cab.models[0].name].rotation[:, 1], R[:, 1], atol=1e-12)
    assert not np.allclose(got[cab.models[0].name].rotation[:, 0], R[:, 0], atol=1e-3)
    assert ep.perception['pose_errors']['pp_block']['rotation_deg'] == \
        pytest.approx([0.0, -5.0, 0.0])
    with pytest.raises(ValueError, match="pose_errors name \\['no_such'\\]"):
        Episode(sc, pose_errors={'no_such': err}).believed_poses()


def test_travel_is_the_largest_excursion_and_force_counts_from_the_interaction(door):
    sc, plan = door
    ep = Episode(sc)
    joint = sc.success.joint
    ep.begin(1.0, {joint: 0.05}, {})
    ep.use_plan(plan, pin.SE3.Identity())
    ep.phase(1.0, 'reaching')
    push = np.array([3.0, -4.0, 0.0, 0.0, 0.0, 0.0])          # |f| = 5 N
    ep.wrench(1.5, 10 * push, plan.HMG_star.to_se3())         # before the interaction
    assert ep.peaks['force'] == 0.0
    ep.phase(2.0, 'interacting')
    for k, q in enumerate((0.05, -0.3, -0.85, -0.4)):          # turns, then springs back
        ep.joints(2.0 + 0.1 * k, {joint: q})
        ep.wrench(2.0 + 0.1 * k, push, plan.HMG_star.to_se3())
    ep.end(2.4, 'done', 'force cap reached')
    ep.end(2.5, 'failed', 'later')                             # the first end counts
    r = ep.result(force_cap=15.0)
    assert r['object_travel'] == pytest.approx(0.9)            # |-0.85 - 0.05|
    assert r['object_travel_final'] == pytest.approx(0.45)
    assert r['peak_force_N'] == pytest.approx(5.0)             # a pure force keeps its norm
    assert r['peak_force_free_N'] <= 5.0 + 1e-9
    assert r['checks']['joint_travel'] and not r['checks']['force_cap_reached']
    assert not r['success'] and 'not met: force_cap_reached' in r['reason']
    assert r['duration_s'] == pytest.approx(1.4) and r['final_phase'] == 'done'
    assert len(r['series']['t']) == 4 and r['series']['joint'][-1] == pytest.approx(-0.45)
    assert not ep.finished(2.4 + SETTLE_S - 1e-3) and ep.finished(2.4 + SETTLE_S)


def test_a_knocked_obstacle_fails_the_pose_goal_scenario():
    sc = load_scenario('pick_place')
    goal = sc.success.pose_goal
    roots = {m.name: m.world_M_object() for m in sc.models}
    others = [n for n in roots if n != goal.object]
    assert others, 'pick_place has obstacles'
    ep = Episode(sc)
    ep.t0 = 0.0                     # judged from here without a plan (no force terms)
    ep.roots0 = dict(roots)
    ep.roots = dict(roots)
    ep.body(1.0, goal.object, goal.world_M_goal)
    ep.end(1.0, 'done', 'placed')
    assert ep.checks(None)['pose_goal'] and ep.checks(None)['no_unexpected_contact']
    bumped = pin.SE3(roots[others[0]])
    bumped.translation = bumped.translation + np.array([2 * UNDISTURBED_M, 0, 0])
    ep.body(1.1, others[0], bumped)
    assert ep.disturbed() == {others[0]: pytest.approx(2 * UNDISTURBED_M)}
    assert not ep.checks(None)['no_unexpected_contact']
