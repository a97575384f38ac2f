"""Whole-task feasibility (core.feasibility) against hand-checkable cases: a reachable
door handle (every approved configuration really puts the flange where the plan needs it,
within the margins), the same door out of reach (rejected at once, the reason names the
pose), a margin no configuration can keep, an obstacle on the arm, and the variant and
task-motion algebra."""
from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from physint_ros.core.feasibility import (closer_pregrasp, FeasibilityChecker, FeasibilityConfig,
                                          rotate_about_approach, task_motion)
from physint_ros.core.kinematics import PANDA_READY
from physint_ros.core.object_model import object_model_from_dict
from physint_ros.core.planner import plan as make_plan
from physint_ros.core.scenario import load_scenario
from physint_ros.core.se3 import se3_from_xyz_rpy


@pytest.fixture(scope='module')
def checker():
    return FeasibilityChecker()


@pytest.fixture(scope='module')
def door():
    sc = load_scenario('door_handle_turn')
    step = sc.steps()[0]
    model = sc.object(step.object).model
    return sc, model, make_plan(model, step)


def _flange_targets(plan, model, world_M_object, world_M_base, samples):
    h_M_e = plan.HMG_star.to_se3().inverse() * plan.hand_frame.to_se3().inverse()
    base_M_o = world_M_base.actInv(world_M_object)
    poses = [plan.pregrasp_frame.to_se3(), plan.grasp_frame.to_se3(),
             *(M for _, M in task_motion(model, plan, samples))]
    return [base_M_o * M * h_M_e for M in poses]


def test_reachable_door_handle_is_approved_with_real_configurations(checker, door):
    sc, model, plan = door
    result = checker.check(plan, model, model.world_M_object(), sc.robot.world_M_base,
                           sc.robot.joints, others=sc.models)
    assert result.feasible, result.reason
    cfg = checker.config
    names = [c.name for c in result.checks]
    assert names[:2] == ['pre-grasp', 'grasp'] and len(names) == 2 + cfg.task_samples
    targets = _flange_targets(result.plan, model, model.world_M_object(),
                              sc.robot.world_M_base, cfg.task_samples)
    for check, target in zip(result.checks, targets):
        # the approved joint vector puts the flange on the plan's pose ...
        err = pin.log6(checker.kin.flange_pose(check.q).actInv(target)).vector
        assert np.linalg.norm(err) < 1e-5, check.name
        # ... within the limits' margin, away from singularities and the furniture
        assert np.all(check.q >= checker.kin.lower + cfg.joint_margin_rad - 1e-9)
        assert np.all(check.q <= checker.kin.upper - cfg.joint_margin_rad + 1e-9)
        assert check.sigma_min >= cfg.min_singular_value
        assert check.clearance_m >= cfg.arm_clearance_m
    # the reach starts where the robot starts and ends in the approved pre-grasp posture
    path = result.plan.reach_path
    assert np.allclose(path[0], PANDA_READY if sc.robot.joints is None else sc.robot.joints)
    assert np.allclose(path[-1], result.checks[0].q)
    assert result.plan.feasibility['feasible'] is True


def test_door_out_of_reach_is_rejected_at_once_with_the_pose_named(checker, door,
                                                                    monkeypatch):
    """Beyond the arm's reach bound (0.86 m from the shoulder) no IK is even tried."""
    sc, model, plan = door
    calls = []
    solve = checker.ik.solve
    monkeypatch.setattr(checker.ik, 'solve', lambda *a, **k: calls.append(1) or solve(*a, **k))
    world_M_far = se3_from_xyz_rpy([1.60, 0.30, 0.0], [0.0, 0.0, -math.pi / 2])
    result = checker.check(plan, model, world_M_far, sc.robot.world_M_base, None)
    assert not result.feasible
    assert 'office_door/handle turn: out of reach: pre-grasp: no IK solution' in result.reason
    assert 'the arm reaches about 0.86 m' in result.reason
    assert result.plan is None
    assert calls == []
    assert result.elapsed_ms < 1000.0


def test_a_margin_no_configuration_keeps_names_the_joint(door):
    sc, model, plan = door
    strict = FeasibilityChecker(config=FeasibilityConfig(joint_margin_rad=1.5))
    result = strict.check(plan, model, model.world_M_object(), sc.robot.world_M_base, None)
    assert not result.feasible
    assert 'panda_joint' in result.reason and 'from its' in result.reason
    assert 'margin 1.5' in result.reason


def test_an_obstacle_on_the_elbow_is_avoided_or_named(checker, door):
    sc, model, plan = door
    ok = checker.check(plan, model, model.world_M_object(), sc.robot.world_M_base, None)
    q_grasp = ok.checks[1].q
    elbow = sc.robot.world_M_base * checker.kin.fk(q_grasp, 'link4')
    block = object_model_from_dict({
        'name': 'block_on_elbow', 'pose': {'xyz': [float(v) for v in elbow.translation],
                                           'rpy': [0, 0, 0]},
        'parts': [{'name': 'box', 'size': [0.12, 0.12, 0.12]}]}, '<test>')
    result = checker.check(plan, model, model.world_M_object(), sc.robot.world_M_base, None,
                           others=[block])
    if result.feasible:        # another arm posture: it must keep clear of the block
        scene = checker.scene(sc.robot.world_M_base, [block], {}, {})
        for check in result.checks:
            assert checker.arm_clearance(scene, check.q) >= checker.config.arm_clearance_m
    else:
        assert 'block_on_elbow' in result.reason or 'no collision-free' in result.reason


def test_rotating_about_the_approach_keeps_the_task_motion(door):
    _, _, plan = door
    turned = rotate_about_approach(plan, 180.0)
    G0, G1 = plan.grasp_frame.to_se3(), turned.grasp_frame.to_se3()
    assert np.allclose(G0.translation, G1.translation)
    assert np.allclose(G0.rotation[:, 2], G1.rotation[:, 2])          # same approach
    assert np.allclose(G0.rotation[:, 0], -G1.rotation[:, 0])
    T0, T1 = plan.task_frame.to_se3(), turned.task_frame.to_se3()
    v0 = T0.rotation @ np.asarray(plan.v_ref[:3])
    v1 = T1.rotation @ np.asarray(turned.v_ref[:3])
    assert np.allclose(v0, v1) and np.linalg.norm(v0) > 0            # same motion in O


def test_task_motion_turns_g_about_the_handle_axis(door):
    _, model, plan = door
    samples = task_motion(model, plan, 4)
    assert [n for n, _ in samples] == ['task 25%', 'task 50%', 'task 75%', 'task 100%']
    o_M_g0 = plan.grasp_frame.to_se3()
    o_M_g1 = samples[-1][1]
    angle = np.linalg.norm(pin.log3(o_M_g1.rotation @ o_M_g0.rotation.T))
    assert angle == pytest.approx(plan.limits['travel_joint'], abs=1e-9)
    # the handle goes down (sense '-'), G moves along the plan's direction at the start
    first = samples[0][1].translation - o_M_g0.translation
    assert float(first @ np.asarray(plan.direction)) > 0


def test_a_pregrasp_near_a_box_gets_a_stand_off_and_a_clear_path(checker):
    """The drawer's pull hook is pre-grasped from above with the distal links 1 cm in front
    of the drawer (the planned pre-grasp passes the 2 mm arm clearance). The believed pose
    is centimetres off there, so the reach path ends at a stand-off: the pre-grasp moved
    along an axis of G by one of `pregrasp_shifts_m` until the hand clears every box by
    `pregrasp_clearance_m`; the plan's pre-grasp itself is unchanged (the grasp controller
    servoes on to it at approach speed)."""
    from physint_ros.core.grasp_selection.path import interpolate
    sc = load_scenario('drawer_pull')
    step = sc.steps()[0]
    model = sc.object(step.object).model
    plan = make_plan(model, step)
    result = checker.check(plan, model, model.world_M_object(), sc.robot.world_M_base,
                           sc.robot.joints, others=sc.models)
    assert result.feasible, result.reason
    cfg = checker.config
    assert result.checks[0].clearance_m < cfg.pregrasp_clearance_m   # the case at hand
    assert result.plan.pregrasp_frame == plan.pregrasp_frame
    assert any('stand-off' in n for n in result.plan.notes), result.plan.notes
    q_end = np.asarray(result.plan.reach_path[-1])
    scene_all = checker.scene(sc.robot.world_M_base, sc.models, {}, {},
                              arm=checker.arm_with_fingers(plan.hand_joint_targets))
    assert checker.arm_clearance(scene_all, q_end, 'robot') >= cfg.pregrasp_clearance_m
    # the stand-off is the pre-grasp moved along one axis of G by one of the shifts
    h_M_e = plan.HMG_star.to_se3().inverse() * plan.hand_frame.to_se3().inverse()
    base_M_o = sc.robot.world_M_base.actInv(model.world_M_object())
    o_M_p = plan.pregrasp_frame.to_se3()
    o_M_end = base_M_o.inverse() * checker.kin.flange_pose(q_end) * h_M_e.inverse()
    shift = o_M_p.rotation.T @ (o_M_end.translation - o_M_p.translation)
    assert np.count_nonzero(np.abs(shift) > 1e-4) == 1
    assert np.max(np.abs(shift)) == pytest.approx(
        min(d for d in cfg.pregrasp_shifts_m if d >= np.max(np.abs(shift)) - 1e-4), abs=1e-4)
    np.testing.assert_allclose(o_M_end.rotation, o_M_p.rotation, atol=1e-5)
    # the whole path keeps at least the arm clearance, the hand included
    path = [np.asarray(q) for q in result.plan.reach_path]
    for a, b in zip(path[:-1], path[1:]):
        for q in interpolate(a, b, cfg.path_resolution_rad):
            assert checker.arm_clearance(scene_all, q, 'robot') >= cfg.arm_clearance_m - 1e-9


def test_a_pregrasp_out_of_reach_comes_closer_along_the_approach(checker):
    """door_open's handle from the 0.5 m pedestal: the palm-down pre-grasp 0.10 m above
    the handle has no IK solution at this believed pose (trial 2 of the benchmark at
    --seed 0); 80 mm above it has, so the plan goes out with the pre-grasp there, on the
    same approach line and orientation."""
    from physint_ros.cli.bench import trial_seed
    from physint_ros.core.episode import believed_models, Episode
    from physint_ros.core.planner import plan_alternatives
    sc = load_scenario('door_open')
    episode = Episode(sc, seed=trial_seed(0, 'door_open', 2), rotation_deg=5.0,
                      translation_m=0.02)
    model = believed_models(sc.models, episode.believed_poses(sc.models))[0]
    plans = plan_alternatives(model, sc.steps()[0])
    first = checker.check(plans[0], model, model.world_M_object(), sc.robot.world_M_base,
                          sc.robot.joints, others=[])
    assert first.feasible
    assert first.plan.pregrasp_offset_m == pytest.approx(0.08)
    assert first.variants['+0 deg'].startswith('pre-grasp: no IK solution')
    assert first.variants['+0 deg, pre-grasp 80 mm'] == 'ok'
    o_M_g = plans[0].grasp_frame.to_se3()
    p0, p1 = plans[0].pregrasp_frame.to_se3(), first.plan.pregrasp_frame.to_se3()
    np.testing.assert_allclose(p1.rotation, p0.rotation, atol=1e-12)
    d0, d1 = p0.translation - o_M_g.translation, p1.translation - o_M_g.translation
    assert np.linalg.norm(d1) == pytest.approx(0.08, abs=1e-9)
    np.testing.assert_allclose(d1 / 0.08, d0 / np.linalg.norm(d0), atol=1e-9)
    # the planned pre-grasp, where it is reachable, is never moved
    assert closer_pregrasp(plans[0], 0.10).pregrasp_frame.to_se3().isApprox(p0, 1e-9)


def _book_checks(checker, seed, trial):
    """The book press checked at the believed pose of benchmark trial `trial` at --seed
    `seed`, ±5° / ±2 cm, and at the true pose: (believed, true) Feasibility."""
    from physint_ros.cli.bench import trial_seed
    from physint_ros.core.episode import believed_models, Episode
    sc = load_scenario('book_grasp')
    plan = sc.steps()[0]
    episode = Episode(sc, seed=trial_seed(seed, 'book_grasp', trial), rotation_deg=5.0,
                      translation_m=0.02)
    model = believed_models(sc.models, episode.believed_poses(sc.models))[0]
    true = sc.object(plan.object).model
    return tuple(checker.check(plan, m, m.world_M_object(), sc.robot.world_M_base,
                               sc.robot.joints, others=[]) for m in (model, true))


def test_a_one_finger_press_no_quarter_turn_fits_is_turned_30_degrees(checker):
    """The book press (hand-written, one-finger precision) at trial 15 of the benchmark at
    --seed 1, ±5° / ±2 cm: every quarter turn fails (panda_joint7 near its limit along the
    task, the others' pre-grasps out of reach), so the fallback turns the hand 30° about
    the approach and the plan goes out; at the true pose the unturned press is kept."""
    result, nominal = _book_checks(checker, 1, 15)
    assert result.feasible, result.variants
    assert all(result.variants[k] != 'ok' for k in ('+0 deg', '+90 deg', '-90 deg',
                                                     '+180 deg'))
    assert abs(result.variant_deg) == 30.0
    assert result.variants[f'{result.variant_deg:+.0f} deg'] == 'ok'
    assert nominal.feasible and nominal.variant_deg == 0.0
    assert '+30 deg' not in nominal.variants and '-30 deg' not in nominal.variants


def test_a_one_finger_hand_along_a_row_of_books_is_rejected_naming_the_neighbour(checker):
    """Benchmark trial 1 at --seed 0, ±5° / ±2 cm: the press turned -90° lays the finger
    along the row of books, its proximal link on the taller green book and the palm on the
    blue one (measured in the emulator: the edge search was blocked and the red book did
    not tip). The hand but the link at H must clear every box but the pressed part, so
    that variant is rejected, the neighbour named, and another is chosen."""
    result, nominal = _book_checks(checker, 0, 1)
    assert result.feasible, result.variants
    assert result.variants['-90 deg'].startswith('grasp: the hand')
    assert 'bookshelf/book_green' in result.variants['-90 deg']
    assert 'one finger on the part' in result.variants['-90 deg']
    assert result.variant_deg != -90.0
    # at the true pose the unturned press is still the one chosen
    assert nominal.feasible and nominal.variant_deg == 0.0


def test_a_plan_with_its_own_arm_path_gets_a_reach_onto_that_path(checker):
    """Pick and place (a joint_path from the grasp on, the selection's): the check plans
    only the reach, to the pre-grasp on the grasp configuration's IK branch. At this draw
    (benchmark seed 1, trial 3) the Cartesian reach from the ready posture ended with
    panda_joint7 5.4 rad from the planned grasp's, and link4 then met the pillar."""
    from physint_ros.cli.bench import trial_seed
    from physint_ros.core.episode import believed_models, Episode
    from physint_ros.core.grasp_selection import GraspSelector
    from physint_ros.core.pick_place import plan_pick_place
    sc = load_scenario('pick_place')
    seed = trial_seed(1, 'pick_place', 3)
    episode = Episode(sc, seed=seed, rotation_deg=5.0, translation_m=0.02)
    believed = believed_models(sc.models, episode.believed_poses(sc.models))
    plan, _ = plan_pick_place(believed, sc.request, GraspSelector(),
                              rng=np.random.default_rng(seed),
                              world_M_base=sc.robot.world_M_base)
    block = next(m for m in believed if m.name == plan.object)
    q_start = PANDA_READY.copy()                       # the scenario's start (None: ready)
    assert sc.robot.joints is None
    result = checker.check(plan, block, block.world_M_object(), sc.robot.world_M_base,
                           q_start, others=[m for m in believed if m.name != plan.object])
    assert result.feasible and result.reason == 'feasible', result.reason
    path = np.asarray(result.plan.reach_path)
    np.testing.assert_allclose(path[0], q_start)
    assert result.plan.joint_path == plan.joint_path          # the selection's path stands
    # the reach ends at the pre-grasp, on the grasp's branch
    base_M_o = sc.robot.world_M_base.actInv(block.world_M_object())
    g_M_e = plan.HMG_star.to_se3().inverse() * plan.hand_frame.to_se3().inverse()
    target = base_M_o * plan.pregrasp_frame.to_se3() * g_M_e
    reached = checker.kin.flange_pose(path[-1])
    assert np.linalg.norm(reached.actInv(target).translation) < 1e-3
    q_grasp = np.asarray(plan.joint_path[0])
    assert np.max(np.abs(path[-1] - q_grasp)) < 1.0, path[-1] - q_grasp
    # a long way round from the start: joint 7 at 2.697 rad, 1.9 from the ready posture's,
    # since the selection keeps the grasp configuration 0.2 rad inside the limits (it was
    # at -2.871 of its -2.897 rad limit, 3.7 rad away, before; the bound was 2.0)
    assert abs(q_start[6] - q_grasp[6]) > 1.5
    # every configuration of the reach inside the limits and clear of the boxes
    scene = checker.scene(sc.robot.world_M_base, believed,
                          {m.name: m.world_M_object() for m in believed}, {},
                          arm=checker.arm_with_fingers(plan.hand_joint_targets))
    assert all(checker.kin.within_limits(q) for q in path)
    assert min(checker.arm_clearance(scene, q, 'robot') for q in path) >= \
        checker.config.arm_clearance_m


def test_the_reach_path_keeps_the_widest_clearance_some_path_keeps(checker, door):
    """A box 4 cm from the straight reach (the door's pre-grasp from the ready posture):
    the straight segment keeps 3 cm but not 5, so the reach goes round it with 5 cm
    (`path_clearance_m`, widest first: the believed neighbours are up to 6 cm off); with
    3 cm alone the straight segment stands."""
    from physint_ros.core.grasp_selection.path import interpolate
    sc, model, plan = door
    ok = checker.check(plan, model, model.world_M_object(), sc.robot.world_M_base, None)
    q_start, q_goal = PANDA_READY.copy(), ok.checks[0].q
    arm = checker.arm_with_fingers(plan.hand_joint_targets)
    mid = sc.robot.world_M_base * checker.kin.flange_pose(0.5 * (q_start + q_goal))

    def scene_with_box(up):
        box = object_model_from_dict({
            'name': 'box_over_the_path',
            'pose': {'xyz': [float(v) for v in mid.translation + [0.0, 0.0, up]],
                     'rpy': [0, 0, 0]},
            'parts': [{'name': 'box', 'size': [0.04, 0.04, 0.04]}]}, '<test>')
        return checker.scene(sc.robot.world_M_base, [box], {}, {}, arm=arm)

    def straight_clearance(scene):
        return min(checker.arm_clearance(scene, q, 'robot')
                   for q in interpolate(q_start, q_goal, checker.config.path_resolution_rad))

    lo, hi = 0.0, 0.4                  # the box's height over the mid flange for 4 cm
    for _ in range(30):
        up = 0.5 * (lo + hi)
        lo, hi = (up, hi) if straight_clearance(scene_with_box(up)) < 0.04 else (lo, up)
    scene = scene_with_box(hi)
    assert 0.035 < straight_clearance(scene) < 0.045
    ends = min(checker.arm_clearance(scene, q, 'robot') for q in (q_start, q_goal))
    assert ends > 0.05
    path = checker._reach_path(scene, q_start, q_goal, np.random.default_rng(0))
    assert path is not None and len(path) > 2
    np.testing.assert_allclose(path[0], q_start)
    np.testing.assert_allclose(path[-1], q_goal)
    for a, b in zip(path[:-1], path[1:]):
        for q in interpolate(a, b, checker.config.path_resolution_rad):
            assert checker.arm_clearance(scene, q, 'robot') >= 0.05 - 1e-9
    narrow = FeasibilityChecker(checker.kin, FeasibilityConfig(path_clearance_m=(0.03,)))
    straight = narrow._reach_path(scene, q_start, q_goal, np.random.default_rng(0))
    assert len(straight) == 2
