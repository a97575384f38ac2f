"""Pick and place, execution: the transport controller on an ideal arm (pure: the flange
integrates the commanded twist), and the lockstep loop on the pick_place scenario (the
grasp controller reaches and closes on the selected grasp; the transport, release and
retreat follow; ground truth: O within 2 cm / 10 deg of the goal, nothing else moved)."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from physint_ros.core.control.task_controller import TaskInputs
from physint_ros.core.control.transport import TransportController
from physint_ros.core.grasp_selection import GraspSelector
from physint_ros.core.pick_place import plan_pick_place
from physint_ros.core.scenario import load_scenario
from physint_ros.core.episode import Episode
from physint_ros.sim.lockstep import Lockstep

DT = 0.002


@pytest.fixture(scope='module')
def scenario():
    return load_scenario('pick_place')


@pytest.fixture(scope='module')
def plan(scenario):
    task, _ = plan_pick_place(scenario.models, scenario.request, GraspSelector(),
                              rng=np.random.default_rng(0),
                              world_M_base=scenario.robot.world_M_base)
    return task


def _ideal_run(plan, scenario, wrench_at=None, t_end=80.0, start=None, log=None, hMg=None):
    """The controller on an arm that moves exactly as commanded (ee twist integrated),
    from waypoint 0 or `start` (a flange pose), with the grasp-link estimate `hMg` (None:
    not engaged); `log`: a list to get (t, world_M_ee, stage)."""
    ctl = TransportController(plan, scenario.robot.world_M_base)
    world_M_ee = ctl.waypoints[0] if start is None else start
    stages, t = [], 0.0
    out = None
    while t < t_end:
        w = np.zeros(6) if wrench_at is None else wrench_at(ctl, t)
        out = ctl.step(TaskInputs(w, hMg, 'interacting', world_M_ee), t)
        if log is not None:
            log.append((t, world_M_ee, out.stage))
        if not stages or stages[-1] != out.stage:
            stages.append(out.stage)
        if out.status.phase in ('done', 'failed'):
            break
        world_M_ee = world_M_ee * pin.exp6(pin.Motion(out.twist_ee * DT))
        t += DT
    return ctl, out, stages, world_M_ee, t


def test_transport_follows_the_path_releases_and_retreats(plan, scenario):
    ctl, out, stages, world_M_ee, t = _ideal_run(plan, scenario)
    assert out.status.phase == 'done', (stages, out.status.reason)
    assert stages == ['transport', 'lower', 'release', 'retreat', 'done']
    assert out.finger_targets == plan.hand_joint_targets        # released
    # retreated straight back along -Z_H from the place pose
    place = ctl.waypoints[-1]
    back = place.actInv(world_M_ee).translation
    e_M_h = plan.hand_frame.to_se3()
    np.testing.assert_allclose(e_M_h.rotation.T @ back, [0, 0, -0.08], atol=0.006)
    assert t < 60.0
    # the speed limit held (m/s, flange)
    assert ctl.limiter.limits.v_max <= 0.15


def test_transport_lifts_from_a_grasp_off_the_planned_pose_and_places_on_plan(plan, scenario):
    """A regrasp left the hand turned 9 deg about its approach axis and 15 mm aside of the
    planned pick pose: the transport starts from there (the offset fades along the path,
    so the part is not twisted back on its support: under 1 deg in the first 0.5 s) and
    the hand still holds the planned place pose at the release (2 mm, 0.5 deg)."""
    e_M_h = plan.hand_frame.to_se3()
    turn = pin.SE3(pin.exp3(np.radians(9.0) * np.array([0.0, 0.0, 1.0])),
                   np.array([0.0, 0.015, 0.0]))
    planned = TransportController(plan, scenario.robot.world_M_base).waypoints
    start = planned[0] * e_M_h * turn * e_M_h.inverse()
    log = []
    ctl, out, stages, world_M_ee, t = _ideal_run(plan, scenario, start=start, log=log)
    assert out.status.phase == 'done', (stages, out.status.reason)
    early = [M for t_k, M, _ in log if t_k <= 0.5][-1]
    assert np.degrees(np.linalg.norm(pin.log3(start.rotation.T @ early.rotation))) < 1.0
    hold = next(M for _, M, stage in log if stage == 'release')
    err = pin.log6(planned[-1].actInv(hold)).vector
    assert np.linalg.norm(err[:3]) < 0.002 and np.degrees(np.linalg.norm(err[3:])) < 0.5


def test_the_place_is_turned_by_the_parts_turn_in_the_hand(plan, scenario):
    """The grasp-link estimate reads the part turned 6 deg about the approach axis in the
    hand: the descent turns the hand back by as much about that axis, so the part (not
    the hand) is placed as planned (the hold at the release within 2 mm / 0.5 deg)."""
    turn = np.radians(6.0)
    z_h = plan.HMG_star.to_se3().rotation[:, 2]
    hMg = pin.SE3(pin.exp3(turn * z_h), np.zeros(3)) * plan.HMG_star.to_se3()
    log = []
    ctl, out, stages, _, _ = _ideal_run(plan, scenario, log=log, hMg=hMg)
    assert out.status.phase == 'done', (stages, out.status.reason)
    assert ctl.place_turn == pytest.approx(turn)
    e_M_h = plan.hand_frame.to_se3()
    planned = TransportController(plan, scenario.robot.world_M_base).waypoints[-1]
    expected = planned * e_M_h * pin.SE3(pin.exp3(-turn * z_h), np.zeros(3)) * e_M_h.inverse()
    hold = next(M for _, M, stage in log if stage == 'release')
    err = pin.log6(expected.actInv(hold)).vector
    assert np.linalg.norm(err[:3]) < 0.002 and np.degrees(np.linalg.norm(err[3:])) < 0.5
    # the part's frame, through the estimate, is where the plan puts it
    part = hold * e_M_h * hMg
    part_planned = planned * e_M_h * plan.HMG_star.to_se3()
    assert np.degrees(np.linalg.norm(pin.log3(part_planned.rotation.T @ part.rotation))) < 0.5


def test_transport_holds_the_arms_redundancy_on_the_planned_path(plan, scenario):
    """The flange poses fix six joints; the posture reference (the tracked waypoint's
    joint vector, whose flange pose that waypoint is) keeps the seventh on the path."""
    ctl = TransportController(plan, scenario.robot.world_M_base)
    world_M_ee, t, seen = ctl.waypoints[0], 0.0, set()
    while t < 20.0 and ctl.stage != 'release':
        out = ctl.step(TaskInputs(np.zeros(6), None, 'interacting', world_M_ee), t)
        assert out.posture is not None, out.stage
        fk = scenario.robot.world_M_base * ctl.kin.flange_pose(out.posture)
        assert np.linalg.norm(fk.actInv(ctl.waypoints[out.waypoint]).translation) < 1e-9
        seen.add(out.waypoint)
        world_M_ee = world_M_ee * pin.exp6(pin.Motion(out.twist_ee * DT))
        t += DT
    assert len(seen) > len(ctl.waypoints) // 2
    np.testing.assert_allclose(ctl.joints[0], plan.joint_path[0])


def test_transport_stops_on_unexpected_contact(plan, scenario):
    def bump(ctl, t):                     # 20 N sideways once the transfer is under way
        return np.array([20.0, 0, 0, 0, 0, 0]) if ctl.k > len(ctl.waypoints) // 2 and \
            ctl.stage == 'transport' else np.zeros(6)
    ctl, out, stages, _, _ = _ideal_run(plan, scenario, bump)
    assert out.status.phase == 'failed'
    assert 'unexpected contact' in out.status.reason
    assert 'release' not in stages
    assert np.allclose(out.twist_ee, 0.0)


def test_transport_places_where_the_support_takes_the_weight(plan, scenario):
    """The hand still presses the block on the pick support when the transport starts
    (that wrench is no reference for the place), carries its 1.2 N weight (+Z_H: the
    hand points down), and the support takes the weight 15 mm above the planned place
    pose (the block hangs lower in the grasp): the hand releases there, not at the
    descent's start and not after pressing on to the planned pose."""
    final, reasons = None, {}

    def weight(ctl, t):
        nonlocal final
        final = ctl.waypoints[-1].translation
        reasons.setdefault(ctl.stage, ctl.reason)
        if ctl.k < 3:
            return np.array([2.9, 0.5, -4.3, 0, 0, 0])
        return np.zeros(6) if ctl._last_p is not None and \
            ctl._last_p[2] - final[2] < 0.015 else np.array([0, 0, 1.2, 0, 0, 0])
    ctl, out, stages, _, _ = _ideal_run(plan, scenario, weight)
    assert stages == ['transport', 'lower', 'release', 'retreat', 'done'], out.status.reason
    assert 'support felt' in reasons['release']
    above = ctl._hold.translation[2] - final[2]
    assert 0.01 < above < 0.015


def test_lockstep_reaches_and_closes_on_the_selected_grasp(plan, scenario):
    ls = Lockstep(plan, Episode(scenario, timeout_s=20.0))
    q_grasp = np.asarray(plan.joint_path[0])
    while ls.grasp_phase not in ('interacting', 'failed') and ls.sensors.t < 20.0:
        ls.step()
        if ls.grasp_phase in ('reaching', 'grasping'):   # the redundancy held at the path's
            np.testing.assert_array_equal(ls.g_out.posture, q_grasp)     # grasp configuration
    assert ls.grasp_phase == 'interacting', ls.g_out.reason
    assert np.max(np.abs(ls.sensors.arm_q - q_grasp)) < 0.1
    world_M_h = ls.sensors.world_M_ee * ls.e_M_h
    world_M_g = ls.world_M_object * plan.grasp_frame.to_se3()
    assert np.linalg.norm(world_M_g.actInv(world_M_h).translation) < 0.01
    assert any(s in ('contact', 'stalled') for s in ls.grasp.finger_states.values())
    assert ls.task.stage == 'transport'


def test_pick_place_lockstep_places_the_block_within_tolerance(plan, scenario):
    ls = Lockstep(plan, Episode(scenario))
    result = ls.run()
    assert result['checks']['task_done'], result['reason']
    assert result['placement_error_m'] <= 0.02
    assert result['placement_error_deg'] <= 10.0
    assert result['disturbed'] == {}
    assert result['success']


def test_pick_place_under_a_drawn_error_reaches_onto_the_planned_branch():
    """Benchmark seed 1, trial 3 (±5° / ±2 cm): the Cartesian reach ended with
    panda_joint7 5.4 rad from the planned grasp's and the transport pressed link4 on the
    pillar (safety stop, 28.9 N). With the planned reach onto the path's branch
    (FeasibilityChecker, joint_path plans) the block is placed and nothing else moves."""
    from physint_ros.cli.bench import trial_seed
    from physint_ros.sim.lockstep import run_named_scenario
    res = run_named_scenario('pick_place', rotation_deg=5.0, translation_m=0.02,
                             seed=trial_seed(1, 'pick_place', 3), sensor_set='ft_tactile',
                             record_every=50)
    assert res['success'], res['reason']
    assert res['disturbed'] == {}
    assert res['feasibility']['reason'] == 'feasible'


def test_the_selection_keeps_the_pick_configuration_off_the_joint_limits(scenario):
    """Benchmark seed 8, trial 18's believed pose (±5° / ±2 cm): the most comfortable pick
    configuration put panda_joint7 at 2.897 of its 2.8973 rad limit, where the grasp
    controller's 9 deg regrasp turn could not go (a kinematic-limit stop). The selection
    keeps the pick and place configurations `end_margin_rad` inside every limit; without
    the margin the same draw plans at the limit."""
    from physint_ros.cli.bench import trial_seed
    from physint_ros.core.episode import believed_models
    from physint_ros.core.grasp_selection.select import SelectionConfig
    seed = trial_seed(8, 'pick_place', 18)
    episode = Episode(scenario, seed=seed, rotation_deg=5.0, translation_m=0.02)
    believed = believed_models(scenario.models, episode.believed_poses(scenario.models))
    ends = {}
    for margin in (0.2, 0.0):
        selector = GraspSelector(config=SelectionConfig(end_margin_rad=margin))
        task, _ = plan_pick_place(believed, scenario.request, selector,
                                  rng=np.random.default_rng(seed),
                                  world_M_base=scenario.robot.world_M_base)
        kin = selector.kin
        q = np.asarray([task.joint_path[0], task.joint_path[-1]])
        ends[margin] = float(np.min(np.minimum(q - kin.lower, kin.upper - q)))
    assert ends[0.2] >= 0.2 - 1e-9
    assert ends[0.0] < 0.05
