"""Grasp controller: two-step reaching, closing on contact, holding HMG on Sc (eq. 4)."""
import re

import numpy as np
import pinocchio as pin
import pytest

from control_plans import G_DOWN, integrate, make_plan, rot
from physint_ros.core.control.grasp_controller import GraspController, GraspInputs, pose_vector
from physint_ros.core.estimation.grasp_link import GraspLinkState, taxel_xy
from physint_ros.core.pad_frames import PadFrames

DT = 0.002
EE_M_S = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.03]))
WORLD_M_O = pin.SE3.Identity()


@pytest.fixture
def barrett():
    """A hand config of this test's own (config/hands/barrett.yaml's hook_power is a palm
    push without closing): a hook posture whose f1/f2 close until they touch."""
    return {'postures': {'hook_power': {
        'joints': {'spread': 0.0, 'f1_prox': 0.6, 'f1_dist': 0.6, 'f2_prox': 0.6,
                   'f2_dist': 0.6, 'f3_prox': 1.6, 'f3_dist': 0.8},
        'close': {'f1_prox': 1.4, 'f1_dist': 0.8, 'f2_prox': 1.4, 'f2_dist': 0.8}}}}


class KinematicHand:
    """A flange that integrates its twist, a handle top at world z = surface_z (a spring
    contact on the hand frame origin), and fingers that follow their targets and stop
    on the part at `touch` radians of the proximal joint."""

    def __init__(self, plan, world_M_ee, surface_z=1.0, touch=1.0, k=3000.0, wall_x=None,
                 wall_mu=0.0):
        self.plan = plan
        self.wall_x = wall_x        # a face at world x = wall_x (hand origin must stay below)
        self.wall_mu = wall_mu      # its friction on a hand sliding down it (x the normal)
        self.e_M_h = plan.hand_frame.to_se3()
        self.world_M_ee = world_M_ee
        self.surface_z = surface_z
        self.touch = touch
        self.k = k
        self.joints = dict(plan.hand_joint_targets)

    @property
    def world_M_hand(self):
        return self.world_M_ee * self.e_M_h

    def wrench(self):
        x, _, z = self.world_M_hand.translation
        f_world = np.array([0.0, 0.0, self.k * max(0.0, self.surface_z - z)])
        if self.wall_x is not None and x > self.wall_x:
            f_world[0] = -self.k * (x - self.wall_x)
            f_world[2] += self.wall_mu * abs(f_world[0])
        return self.sensor_wrench(f_world)

    def sensor_wrench(self, f_world):
        """A force on the hand (world axes, N, no torque) as the F/T reads it."""
        f_s = (self.world_M_ee * EE_M_S).rotation.T @ np.asarray(f_world, dtype=float)
        return np.concatenate([f_s, np.zeros(3)])

    def tactile(self):
        pads = {}
        for f in ('f1', 'f2', 'f3'):
            q = self.joints.get(f'{f}_prox', 0.0)
            pads[f] = np.full((8, 5), 30.0 if (f != 'f3' and q >= self.touch - 1e-3) else 0.0)
        return pads

    def follow(self, targets, dt):
        for name, q_cmd in targets.items():
            q = self.joints.get(name, 0.0)
            q += np.clip(q_cmd - q, -2.0 * dt, 2.0 * dt)
            if name.endswith('_prox') and not name.startswith('f3'):
                q = min(q, self.touch)
            self.joints[name] = q

    def inputs(self, grasp_link=None, task_phase='idle', wrench=True, tactile=True):
        return GraspInputs(self.world_M_ee, WORLD_M_O, dict(self.joints),
                           self.tactile() if tactile else None,
                           self.wrench() if wrench else None, grasp_link, task_phase)


def run(ctrl, hand, t_end, until=None):
    t, log = 0.0, []
    while t < t_end:
        out = ctrl.step(hand.inputs(), t)
        hand.world_M_ee = integrate(hand.world_M_ee, out.twist_ee, DT)
        hand.follow(out.finger_targets, DT)
        log.append((t, out, hand.world_M_hand))
        t += DT
        if until is not None and until(out):
            break
    return log


def start_pose():
    return pin.SE3(rot([1, 0, 0], 180.0) @ rot([0, 0, 1], 30.0) @ rot([1, 1, 0], 10.0),
                   np.array([0.35, 0.25, 1.35]))


def test_two_step_reach_preshape_close_and_interact(barrett):
    plan = make_plan()
    ctrl = GraspController(plan, barrett)
    hand = KinematicHand(plan, start_pose(), surface_z=1.0)
    log = run(ctrl, hand, 20.0, until=lambda o: o.phase == 'interacting')
    phases = [o.phase for _, o, _ in log]
    stages = [o.stage for _, o, _ in log]
    assert phases[-1] == 'interacting', (phases[-1], log[-1][1].reason)
    assert stages.index('approach') < stages.index('closing')
    # preshape commanded from the start
    assert log[0][1].finger_targets == plan.hand_joint_targets
    # the approach runs on the approach axis (the grasp frame's Z) toward the grasp
    o_M_g = plan.grasp_frame.to_se3()
    approach = [w.translation for _, o, w in log if o.stage == 'approach']
    lateral = [np.linalg.norm((p - o_M_g.translation)[:2]) for p in approach]
    assert max(lateral) < 0.004
    assert np.linalg.norm(approach[0] - plan.pregrasp_frame.to_se3().translation) < 0.005
    # the hand ends on the part with the fingers stopped on it by tactile contact
    assert abs(hand.world_M_hand.translation[2] - 1.0) < 0.003
    assert ctrl.finger_states == {'f1': 'contact', 'f2': 'contact'}
    assert log[-1][1].finger_targets['f1_prox'] == pytest.approx(1.0 + 0.08, abs=1e-6)
    # velocity and acceleration limits hold on every output (hand frame twist)
    v = np.array([np.linalg.norm(o.twist_hand[:3]) for _, o, _ in log])
    assert v.max() <= ctrl.params['v_max'] + 1e-9
    assert np.diff(v).max() <= ctrl.params['a_max'] * DT + 1e-9


def test_guarded_overtravel_finds_a_lower_part(barrett):
    """The part is 1 cm lower than believed: the hook approach keeps going until contact."""
    plan = make_plan()
    ctrl = GraspController(plan, barrett)
    hand = KinematicHand(plan, start_pose(), surface_z=0.99)
    log = run(ctrl, hand, 25.0, until=lambda o: o.phase == 'grasping')
    assert log[-1][1].phase == 'grasping' and 'contact' in log[-1][1].reason
    assert 'guarded' in [o.stage for _, o, _ in log]
    assert hand.world_M_hand.translation[2] == pytest.approx(0.99, abs=0.002)


def test_a_face_in_the_way_is_followed_not_pushed(barrett):
    """The part is believed 1 cm further than a face lets the hand go (a door face beside a
    handle): the compliant reach stops at the face with a few newtons, counts the blocked
    lateral goal as reached, and descends to the part."""
    plan = make_plan()
    ctrl = GraspController(plan, barrett)
    hand = KinematicHand(plan, start_pose(), surface_z=1.0, wall_x=0.59)
    log = run(ctrl, hand, 30.0, until=lambda o: o.phase != 'reaching')
    assert log[-1][1].phase == 'grasping', log[-1][1].reason
    assert log[-1][1].reason == 'contact on approach'
    assert hand.world_M_hand.translation[2] == pytest.approx(1.0, abs=0.003)
    assert hand.world_M_hand.translation[0] < 0.59 + 0.002
    wall_force = [abs(hand.k * (w.translation[0] - 0.59)) for _, _, w in log
                  if w.translation[0] > 0.59]
    assert wall_force and max(wall_force) < 8.0


def test_a_hook_sliding_down_a_face_with_friction_has_not_landed(barrett):
    """A hook finger beside a face it rubs on (a drawer front behind its bar pull, the
    belief 1 cm too far): the face's friction pushes back along the approach, up to 1.8
    times its normal force (the emulator's F/T read 1.53 on the drawer front, pads mu
    1.2). That is no landing on the part's top (contact_cone 2.5): the hook goes on down
    to the part without a contact search (with the cone at 1.5 it searched at every
    offset, drawer_pull seed 1 trials 8 and 16)."""
    barrett['postures']['hook_power']['contact'] = 'hook'
    plan = make_plan()
    ctrl = GraspController(plan, barrett)
    hand = KinematicHand(plan, start_pose(), surface_z=1.0, wall_x=0.59, wall_mu=1.8)
    log = run(ctrl, hand, 30.0, until=lambda o: o.phase != 'reaching')
    assert not [o for _, o, _ in log if o.stage == 'retreat']
    assert log[-1][1].phase == 'grasping', log[-1][1].reason
    assert hand.world_M_hand.translation[2] == pytest.approx(1.0, abs=0.003)
    # it did rub on the face on the way down, with more push back than contact_force_N
    rub = [hand.wall_mu * hand.k * (w.translation[0] - 0.59) for _, o, w in log
           if o.stage == 'approach' and w.translation[0] > 0.59]
    assert rub and max(rub) > ctrl.params['contact_force_N']


def test_early_contact_stops_the_approach(barrett):
    plan = make_plan()
    ctrl = GraspController(plan, barrett)
    hand = KinematicHand(plan, start_pose(), surface_z=1.01)
    log = run(ctrl, hand, 25.0, until=lambda o: o.phase == 'grasping')
    assert log[-1][1].reason == 'contact on approach'
    np.testing.assert_array_equal(log[-1][1].twist_ee, 0.0)
    assert hand.world_M_hand.translation[2] > 1.008


@pytest.mark.parametrize('offset_deg', [(5.0, 10.0, -4.0), (-3.0, -20.0, 6.0)])
def test_interacting_converges_on_constrained_dofs_and_leaves_the_free_one(barrett,
                                                                           offset_deg):
    """Integrate the twist on a kinematic hand: HMG -> HMG* on Sc, the free Y rotation
    kept (within its +-15 deg band)."""
    plan = make_plan(Sc=(1, 1, 1, 1, 0, 1))
    ctrl = GraspController(plan, barrett)
    ctrl.phase, ctrl.stage = 'interacting', 'holding'
    world_M_g = WORLD_M_O * plan.grasp_frame.to_se3()
    rx, ry, rz = offset_deg
    h0_M_g = pin.SE3(rot([1, 0, 0], rx) @ rot([0, 1, 0], ry) @ rot([0, 0, 1], rz),
                     np.array([0.006, -0.004, 0.003]))
    e_M_h = plan.hand_frame.to_se3()
    world_M_ee = world_M_g * h0_M_g.inverse() * e_M_h.inverse()
    ry0 = pose_vector(h0_M_g)[4]
    t = 0.0
    for _ in range(int(6.0 / DT)):
        h_M_g = (world_M_ee * e_M_h).actInv(world_M_g)
        est = GraspLinkState(h_M_g, 1.0, ['test'], 'aligned')
        out = ctrl.step(GraspInputs(world_M_ee, WORLD_M_O, {}, None, np.zeros(6), est,
                                    'interacting'), t)
        assert out.phase == 'interacting'
        world_M_ee = integrate(world_M_ee, out.twist_ee, DT)
        t += DT
    h = pose_vector((world_M_ee * e_M_h).actInv(world_M_g))
    np.testing.assert_allclose(h[[0, 1, 2]], 0.0, atol=2e-4)
    np.testing.assert_allclose(h[[3, 5]], 0.0, atol=np.radians(0.2))
    # the free DOF is kept within +-15 deg of HMG*, and brought back to that edge beyond
    expected = np.clip(ry0, -np.radians(15.0), np.radians(15.0))
    assert h[4] == pytest.approx(expected, abs=np.radians(1.5))


def test_stale_wrench_and_missing_tactile_give_zero_twist(barrett):
    plan = make_plan()
    ctrl = GraspController(plan, barrett)
    hand = KinematicHand(plan, start_pose())
    for k in range(50):
        out = ctrl.step(hand.inputs(), k * DT)
    assert np.linalg.norm(out.twist_ee) > 0
    out = ctrl.step(hand.inputs(wrench=False), 50 * DT)
    np.testing.assert_array_equal(out.twist_ee, 0.0)
    assert 'stale' in out.reason and out.phase == 'reaching'
    # closing without tactile: hold still, fingers frozen
    log = run(ctrl, hand, 25.0, until=lambda o: o.phase == 'grasping')
    targets = dict(log[-1][1].finger_targets)
    t = log[-1][0]
    for k in range(20):
        out = ctrl.step(hand.inputs(tactile=False), t + (k + 1) * DT)
        np.testing.assert_array_equal(out.twist_ee, 0.0)
        assert 'tactile' in out.reason
    assert out.finger_targets == targets


class SqueezeHand(KinematicHand):
    """Fingers that, once on the part, curl round it and press it into its table: up to
    40 N up on the hand, built over 0.2 s of squeeze (one wrench read per 2 ms step) while
    the hand holds its height, relieved as the hand rises with the part (3000 N/m: the
    part comes off the table's compression in 13 mm)."""

    def __init__(self, plan, world_M_ee, **kw):
        super().__init__(plan, world_M_ee, **kw)
        self.z_touch, self.reads, self.up = None, 0, 0.0

    def wrench(self):
        w = super().wrench()
        if any(self.joints.get(f'{f}_prox', 0.0) >= self.touch - 1e-3 for f in ('f1', 'f2')):
            z = self.world_M_hand.translation[2]
            self.z_touch = z if self.z_touch is None else self.z_touch
            self.reads += 1
            squeeze = 40.0 * min(1.0, self.reads / 100)
            up = self.up = max(0.0, squeeze - 3000.0 * (z - self.z_touch))
            w[:3] += (self.world_M_ee * EE_M_S).rotation.T @ np.array([0.0, 0.0, up])
        return w


def test_a_lift_yields_to_the_squeeze_pressing_the_part_into_its_support(barrett):
    """While a lift's fingers close (`limits.yield_while_closing`, the planner's), the arm
    yields back along the approach axis to the push on the hand (close_compliance)
    instead of holding the approach's end: it rises,
    at the hold speed limit (v_hold), while the squeeze builds, so the push into the
    table ends the closing well under the 40 N it reaches when held (the lift's 45 N
    safety stop fired on it at the task's first step, lift_large seed 1 trial 5). Other
    plans hold their pose: a pinch whose tips must reach the parent face yielded off it
    and closed on air (sliding_door_unknown_sense seed 7, 4 of 20)."""
    def closed(plan):
        ctrl = GraspController(plan, barrett)
        hand = SqueezeHand(plan, start_pose(), surface_z=1.0)
        log = run(ctrl, hand, 30.0, until=lambda o: o.phase == 'interacting')
        assert ctrl.phase == 'interacting', log[-1][1].reason
        return hand.up, hand.world_M_hand.translation[2] - hand.z_touch

    lift = make_plan()
    lift.limits['yield_while_closing'] = 1.0
    force, rise = closed(lift)
    held, held_rise = closed(make_plan())                       # a handle turn
    assert held == pytest.approx(40.0, abs=0.5) and abs(held_rise) < 1e-4
    assert 0.004 < rise < 0.013 and force < 30.0
    assert force == pytest.approx(40.0 - 3000.0 * rise, abs=0.5)


def test_stall_stops_a_finger_without_tactile(barrett):
    plan = make_plan()
    ctrl = GraspController(plan, barrett, use_tactile=False)
    hand = KinematicHand(plan, start_pose())
    run(ctrl, hand, 30.0, until=lambda o: o.phase == 'interacting')
    assert ctrl.phase == 'interacting'
    assert ctrl.finger_states == {'f1': 'stalled', 'f2': 'stalled'}


def test_task_done_and_failed_end_the_grasp(barrett):
    for task_phase, phase in (('done', 'done'), ('failed', 'failed')):
        ctrl = GraspController(make_plan(), barrett)
        ctrl.phase = 'interacting'
        est = GraspLinkState(pin.SE3.Identity(), 1.0, [], 'aligned')
        out = ctrl.step(GraspInputs(pin.SE3(G_DOWN, np.array([0.6, 0, 1.11])), WORLD_M_O, {},
                                    None, np.zeros(6), est, task_phase), 0.0)
        assert out.phase == phase
        np.testing.assert_array_equal(out.twist_ee, 0.0)


def test_reach_timeout_fails(barrett):
    ctrl = GraspController(make_plan(), barrett, reach_timeout_s=0.1)
    hand = KinematicHand(make_plan(), start_pose())
    log = run(ctrl, hand, 0.3)
    assert log[-1][1].phase == 'failed' and 'timeout' in log[-1][1].reason


def test_unknown_posture_and_params_are_rejected(barrett):
    with pytest.raises(ValueError, match='posture'):
        GraspController(make_plan(posture='no_such'), barrett)
    with pytest.raises(ValueError, match='unknown parameters'):
        GraspController(make_plan(), barrett, gian=1.0)


class SpikeHand(KinematicHand):
    """The kinematic hand with an extra force along the flange's -Z between t0 and t1:
    the inertial spike of a watchdog stop (short) or a collision (held)."""

    def __init__(self, *args, spike_N, t0, t1, **kw):
        super().__init__(*args, **kw)
        self.spike_N, self.t0, self.t1, self.t = spike_N, t0, t1, 0.0

    def wrench(self):
        w = super().wrench()
        if self.t0 <= self.t < self.t1:
            w[2] -= self.spike_N
        return w


def _reach_with_spike(barrett, duration_s):
    plan = make_plan()
    ctrl = GraspController(plan, barrett)
    hand = SpikeHand(plan, start_pose(), surface_z=1.0, spike_N=20.0, t0=0.5,
                     t1=0.5 + duration_s)
    t, out = 0.0, None
    while t < 1.0:
        hand.t = t
        out = ctrl.step(hand.inputs(), t)
        hand.world_M_ee = integrate(hand.world_M_ee, out.twist_ee, DT)
        hand.follow(out.finger_targets, DT)
        t += DT
        if out.phase == 'failed':
            break
    return out


def test_a_short_inertial_spike_while_reaching_is_not_a_collision(barrett):
    """18 N for 8 ms is what a watchdog stop at 0.15 m/s reads (measured in the
    emulator); 20 N for 10 ms must not end the reach."""
    out = _reach_with_spike(barrett, 0.010)
    assert out.phase == 'reaching', out.reason


def test_a_held_collision_while_reaching_fails(barrett):
    out = _reach_with_spike(barrett, 0.2)
    assert out.phase == 'failed'
    assert out.reason.startswith('unexpected contact while reaching (20.')


@pytest.mark.parametrize('contact', [None, 'enclose'])
def test_fingers_closing_on_air_are_a_failed_grasp(barrett, contact):
    """A posture that needs finger contact (contact: enclose, or closing targets when the
    config does not say) and whose fingers all reached their targets untouched holds
    nothing: after the contact search (every step closes on air too) the grasp fails
    instead of handing an empty hand to the task."""
    if contact is not None:
        barrett['postures']['hook_power']['contact'] = contact
    plan = make_plan()
    ctrl = GraspController(plan, barrett)
    hand = KinematicHand(plan, start_pose(), touch=10.0)     # the fingers never touch
    log = run(ctrl, hand, 120.0, until=lambda o: o.phase in ('interacting', 'failed'))
    assert sum(o.stage == 'retreat' and p.stage != 'retreat' for (_, p, _), (_, o, _)
               in zip(log, log[1:])) == ctrl.params['enclose_search_steps']
    out = log[-1][1]
    assert out.phase == 'failed', out.reason
    assert 'closed on air' in out.reason
    assert ctrl.finger_states == {'f1': 'closed', 'f2': 'closed'}


def test_a_push_posture_needs_no_finger_contact(barrett):
    """contact: face (a palm or fingertip push) has nothing to close: the grasp is made
    when the part is met, whatever the closing targets say."""
    barrett['postures']['hook_power']['contact'] = 'face'
    plan = make_plan()
    ctrl = GraspController(plan, barrett)
    assert not ctrl.needs_finger_contact and ctrl.overtravel == pytest.approx(0.02)
    hand = KinematicHand(plan, start_pose(), touch=10.0)
    log = run(ctrl, hand, 30.0, until=lambda o: o.phase in ('interacting', 'failed'))
    assert log[-1][1].phase == 'interacting', log[-1][1].reason


class OffsetPartHand(KinematicHand):
    """The part is `part_dx` along world x from where it is believed: the fingers touch it
    only when the hand frame closes within 5 mm of it (x), else they close on air."""

    def __init__(self, plan, world_M_ee, part_dx, **kw):
        super().__init__(plan, world_M_ee, **kw)
        self.part_x = plan.grasp_frame.to_se3().translation[0] + part_dx
        self.closed_at = []

    def follow(self, targets, dt):
        near = abs(self.world_M_hand.translation[0] - self.part_x) < 0.005
        self.touch = 1.0 if near else 10.0
        super().follow(targets, dt)


def grasp_offset_part(barrett, hand_cls, dx: float):
    """An enclosing grasp (hook_power made `enclose`) of a part `dx` along X_G from where
    it is believed, run until it interacts (asserted): (plan, X_G, ctrl, hand, log)."""
    barrett['postures']['hook_power']['contact'] = 'enclose'
    plan = make_plan()
    x_g = plan.grasp_frame.to_se3().rotation[:, 0]
    assert abs(x_g[0]) == pytest.approx(1.0)       # X_G along world x in make_plan
    ctrl = GraspController(plan, barrett)
    hand = hand_cls(plan, start_pose(), part_dx=dx * x_g[0], surface_z=0.9)
    log = run(ctrl, hand, 60.0, until=lambda o: o.phase in ('interacting', 'failed'))
    assert log[-1][1].phase == 'interacting', log[-1][1].reason
    return plan, x_g, ctrl, hand, log


def test_fingers_closing_on_air_search_along_the_opening_axis(barrett):
    """An enclosing grasp that closes on air missed the part sideways: the controller opens,
    backs off along the approach axis, moves the believed G along X_G by -8, +8, -16,
    +16 mm, ... and approaches again; it grasps the part where it is (+16 mm along X_G) and
    keeps that G for the task (the model grasp link says the hand is on the part)."""
    plan, x_g, ctrl, hand, log = grasp_offset_part(barrett, OffsetPartHand, 0.016)
    reasons = [o.reason for _, o, _ in log if o.reason.startswith('contact search')]
    assert [r.rsplit('; ', 1)[1] for r in reasons] == [
        f'G {d} mm along X_G' for d in ('-8', '+8', '-16', '+16')]
    assert 'retreat' in [o.stage for _, o, _ in log]
    assert hand.world_M_hand.translation[0] == pytest.approx(hand.part_x, abs=0.004)
    g_shift = ctrl.g_shift
    np.testing.assert_allclose(g_shift, 0.016 * x_g, atol=1e-9)
    hMg = ctrl.model_hMg(hand.world_M_ee, WORLD_M_O)
    assert np.linalg.norm(hMg.translation[:2]) < 0.004


class OneSidedHand(OffsetPartHand):
    """A part between two fingers but off their centre: f1 meets it (and pushes it) while
    f2 closes on air, unless the hand frame closes within 5 mm of it (both touch)."""

    def follow(self, targets, dt):
        near = abs(self.world_M_hand.translation[0] - self.part_x) < 0.005
        self.blocked = {'f1': True, 'f2': near}
        for name, q_cmd in targets.items():
            q = self.joints.get(name, 0.0)
            q += np.clip(q_cmd - q, -2.0 * dt, 2.0 * dt)
            if name in ('f1_prox', 'f2_prox') and self.blocked[name[:2]]:
                q = min(q, 1.0)
            self.joints[name] = q

    def tactile(self):
        pads = super().tactile()
        blocked = getattr(self, 'blocked', {})
        for f in ('f1', 'f2'):
            on = blocked.get(f, False) and self.joints.get(f'{f}_prox', 0.0) >= 1.0 - 1e-3
            pads[f][:] = 30.0 if on else 0.0
        return pads


class LandedHand(OffsetPartHand):
    """The part `part_dx` along world x from where it is believed, its top 5 cm above the
    grasp: more than 5 mm off it, the fingertip on its side lands on that top (a spring
    contact 20 mm off H along x, read by the F/T with its lever arm); within 5 mm the
    fingers pass beside it and close on it."""

    def __init__(self, plan, world_M_ee, part_dx, **kw):
        super().__init__(plan, world_M_ee, part_dx, **kw)
        self.land_z = plan.grasp_frame.to_se3().translation[2] + 0.05

    def wrench(self):
        h = self.world_M_hand.translation
        if abs(h[0] - self.part_x) < 0.005:
            return super().wrench()
        f = np.array([0.0, 0.0, self.k * max(0.0, self.land_z - h[2])])
        p_c = h + np.array([np.copysign(0.02, self.part_x - h[0]), 0.0, 0.0])
        world_M_s = self.world_M_ee * EE_M_S
        m = np.cross(p_c - world_M_s.translation, f)
        return np.concatenate([world_M_s.rotation.T @ f, world_M_s.rotation.T @ m])


@pytest.mark.parametrize('dx', [0.012, -0.012])
def test_a_fingertip_landed_on_the_part_moves_g_toward_it(barrett, dx):
    """An enclosing approach stopped 5 cm short of the grasp by a contact 20 mm off H
    (the F/T torque's lever arm): a fingertip sits on the part's top, so the part lies
    under that finger. The controller backs off and moves G by 8 mm steps that way
    (one or two for a part 12 mm off, as the approach drifts along +x), never the other
    way as the blind -8, +8, -16 ... sequence does, and grasps the part there."""
    _, x_g, ctrl, hand, log = grasp_offset_part(barrett, LandedHand, dx)
    reasons = [o.reason for _, o, _ in log if o.reason.startswith('contact search')]
    sign = '+' if dx > 0 else '-'
    assert 1 <= len(reasons) <= 2 and reasons == [
        f'contact search: a fingertip landed on the part; G {sign}{8 * (k + 1)} mm along X_G'
        for k in range(len(reasons))], reasons
    assert hand.world_M_hand.translation[0] == pytest.approx(hand.part_x, abs=0.005)
    g_shift = ctrl.o_M_g.translation - ctrl._o_M_g0.translation
    np.testing.assert_allclose(g_shift, np.copysign(0.008 * len(reasons), dx) * x_g,
                               atol=1e-9)


def test_a_pinch_with_one_finger_on_air_searches_after_opening(barrett):
    """Two fingers closing (a pinch): one stopped by the part, the other closed on air, so
    the part sits off the pinch's centre and would slip out (measured on
    sliding_door_unknown_sense). It is no grasp: the hand opens while holding still (the
    squeeze is no collision), backs off and searches along X_G; the part 8 mm off is
    pinched at the second step."""
    _, _, ctrl, hand, log = grasp_offset_part(barrett, OneSidedHand, 0.008)
    searches = [o.reason for _, o, _ in log if o.reason.startswith('contact search: a pinch')]
    assert searches and 'f1: contact' in searches[0] and 'f2: closed' in searches[0], searches
    opening = [(o, h) for _, o, h in log if o.reason == 'contact search: opening the hand']
    assert opening and all(not np.any(o.twist_ee) for o, _ in opening)
    assert hand.world_M_hand.translation[0] == pytest.approx(hand.part_x, abs=0.005)
    assert set(ctrl.finger_states.values()) <= {'contact', 'stalled'}, ctrl.finger_states


def test_a_search_that_never_finds_the_part_fails_with_the_offsets(barrett):
    barrett['postures']['hook_power']['contact'] = 'enclose'
    plan = make_plan()
    ctrl = GraspController(plan, barrett, enclose_search_steps=2)
    hand = KinematicHand(plan, start_pose(), touch=10.0, surface_z=0.9)
    log = run(ctrl, hand, 60.0, until=lambda o: o.phase in ('interacting', 'failed'))
    out = log[-1][1]
    assert out.phase == 'failed'
    assert out.reason == ('grasp failed: every finger closed on air (f1: closed, f2: closed) '
                          'at every offset along X_G (-8, +8 mm)')


def test_a_hook_stopped_on_its_way_in_searches_along_z_g(barrett):
    """A hook is stopped behind its part (guarded, along Z_H), never on its way in: a push
    back along the approach is the part's top. The controller backs off 2 cm and moves G
    along Z_G; a surface everywhere in the way ends the search."""
    barrett['postures']['hook_power']['contact'] = 'hook'
    plan = make_plan()
    ctrl = GraspController(plan, barrett, search_steps=2)
    hand = KinematicHand(plan, start_pose(), surface_z=1.03)
    log = run(ctrl, hand, 60.0, until=lambda o: o.phase in ('grasping', 'failed'))
    out = log[-1][1]
    assert out.phase == 'failed', out.reason
    assert out.reason == ('grasp failed: the hook met the part on its way in at every offset '
                          'along Z_G (-15, +15 mm)')
    # each retreat backs 2 cm off the surface before the next approach
    z_retreat = [w.translation[2] for _, o, w in log if o.stage == 'retreat']
    assert max(z_retreat) > 1.03 + 0.015
    # never pressed the part harder than the contact criterion needs
    assert max(hand.k * max(0.0, 1.03 - w.translation[2]) for _, _, w in log) < 8.0


def test_a_guarded_overtravel_held_short_by_a_yielding_part_grasps(barrett):
    """A handle that yields on a soft spring holds the hand short of the 2 cm overtravel
    with less than the contact force (3 N): no progress for stall_window_s is the part,
    the grasp is made there (the door run waited for its 30 s reach timeout)."""
    plan = make_plan()
    ctrl = GraspController(plan, barrett)
    hand = KinematicHand(plan, start_pose(), surface_z=0.99, k=100.0)   # 1 N at 1 cm
    t, out = 0.0, None
    while t < 40.0:
        out = ctrl.step(hand.inputs(), t)
        moved = integrate(hand.world_M_ee, out.twist_ee, DT)
        if (moved * hand.e_M_h).translation[2] < 0.985:       # blocked 5 mm into it
            moved = pin.SE3(moved.rotation, np.array([*moved.translation[:2],
                                                      hand.world_M_ee.translation[2]]))
        hand.world_M_ee = moved
        hand.follow(out.finger_targets, DT)
        t += DT
        if out.phase != 'reaching':
            break
    assert out.phase == 'grasping' and out.reason == 'guarded overtravel held by the part'
    assert hand.world_M_hand.translation[2] == pytest.approx(0.985, abs=0.002)


def test_a_step_another_follows_releases_and_backs_off_before_it_is_done(barrett):
    """limits.release_m (an object task's step with a next one): when the task is done the
    fingers go back to the preshape, the hand holds still, then backs off along the
    approach axis by release_m, away from the part, and only then is the grasp done."""
    plan = make_plan()
    plan.limits['release_m'] = 0.10
    ctrl = GraspController(plan, barrett)
    hand = KinematicHand(plan, start_pose(), surface_z=1.0)
    run(ctrl, hand, 20.0, until=lambda o: o.phase == 'interacting')
    assert ctrl.phase == 'interacting'
    est = GraspLinkState(pin.SE3.Identity(), 1.0, [], 'aligned')
    z0 = hand.world_M_hand.translation.copy()
    t, log = 20.0, []
    while t < 30.0:
        out = ctrl.step(GraspInputs(hand.world_M_ee, WORLD_M_O, dict(hand.joints),
                                    hand.tactile(), hand.wrench(), est, 'done'), t)
        hand.world_M_ee = integrate(hand.world_M_ee, out.twist_ee, DT)
        hand.follow(out.finger_targets, DT)
        log.append((t, out, hand.world_M_hand.translation.copy()))
        t += DT
        if out.phase == 'done':
            break
    stages = [o.stage for _, o, _ in log]
    assert stages[0] == 'release' and 'depart' in stages and log[-1][1].phase == 'done'
    assert 'released and backed off 100 mm' in log[-1][1].reason
    # the fingers open to the preshape at once, and the hand holds still meanwhile
    assert log[0][1].finger_targets == plan.hand_joint_targets
    held = [p for _, o, p in log if o.stage == 'release']
    assert max(np.linalg.norm(p - z0) for p in held) < 0.002
    assert log[stages.index('depart') - 1][0] - log[0][0] == pytest.approx(
        ctrl.params['release_s'], abs=2 * DT)
    # backed off straight up along the approach axis (Z_G down: the pre-grasp side)
    moved = log[-1][2] - z0
    assert moved[2] == pytest.approx(0.10, abs=0.006)
    assert np.linalg.norm(moved[:2]) < 0.005


def test_without_release_a_done_task_ends_the_grasp_at_once(barrett):
    ctrl = GraspController(make_plan(), barrett)
    assert ctrl.release_m == 0.0


class SlabHand(KinematicHand):
    """The top of a slab at world z = 1.0 (a spring contact with Coulomb-free sliding)
    that ends at world x = edge_x: the finger's footprint (distal_length along X_H,
    centred on H) stays on it while its rear, 20 mm behind H, is over the slab; beyond,
    nothing under (a free face, as a bookshelf row's end). A wall at x = wall_x, where
    given, stands up from the slab (a taller neighbour)."""

    def __init__(self, plan, world_M_ee, edge_x, wall_x=None, **kw):
        super().__init__(plan, world_M_ee, surface_z=1.0, **kw)
        self.edge_x = edge_x
        self.slab_wall_x = wall_x

    def wrench(self):
        x, _, z = self.world_M_hand.translation
        f_world = np.zeros(3)
        if x - 0.020 < self.edge_x:
            f_world[2] = self.k * max(0.0, 1.0 - z)
        if self.slab_wall_x is not None and x + 0.020 > self.slab_wall_x:
            f_world[0] = -self.k * (x + 0.020 - self.slab_wall_x)
        return self.sensor_wrench(f_world)


def edge_plan(barrett, edge_o_x=0.62):
    """make_plan with a free face at x = edge_o_x of O (20 mm beyond G along X_G) and a
    finger 40 mm long, 20 mm wide."""
    barrett['geometry'] = {'distal_length': 0.040, 'finger_width': 0.020}
    plan = make_plan()
    plan.limits['free_edge_x_m'] = edge_o_x
    return plan


@pytest.mark.parametrize('dx', [0.015, -0.015])
def test_an_edge_search_puts_g_its_planned_distance_from_the_edge_felt(barrett, dx):
    """The slab's free edge is `dx` from where the model puts it. Landed on the top, the
    finger slides toward the edge pressing lightly, falls off it, and the edge is where
    the footprint's rear lost the support; G moves `dx` (the planned 20 mm from the edge
    kept), the hand backs off, lands there and grasps; the edge is searched once."""
    plan = edge_plan(barrett)
    ctrl = GraspController(plan, barrett)
    hand = SlabHand(plan, start_pose(), edge_x=0.62 + dx)
    log = run(ctrl, hand, 60.0, until=lambda o: o.phase in ('grasping', 'failed'))
    out = log[-1][1]
    assert out.phase == 'grasping' and out.reason == 'contact on approach', out.reason
    found = [o.reason for _, o, _ in log if 'felt' in o.reason]
    assert len(set(found)) == 1 and 'the edge at x = +0.620 of O' in found[0], found
    g_shift = ctrl.g_shift
    np.testing.assert_allclose(g_shift, [dx, 0.0, 0.0], atol=0.002)
    x, _, z = hand.world_M_hand.translation
    assert x == pytest.approx(0.60 + dx, abs=0.003) and z == pytest.approx(1.0, abs=0.003)
    # the slide pressed lightly: never more than a few newtons into the top
    sliding = [hand.k * max(0.0, 1.0 - w.translation[2]) for _, o, w in log
               if o.stage == 'edge' and w.translation[0] - 0.020 < hand.edge_x]
    assert sliding and max(sliding) < 6.0
    # and fell off it: the hand went edge_drop_m below the top beyond the edge
    assert min(w.translation[2] for _, o, w in log if o.stage == 'edge') < 0.98


def test_an_edge_search_held_back_by_a_step_up_grasps_where_it_is(barrett):
    """A taller neighbour 5 mm ahead of the footprint: the slide meets a wall, not an edge;
    the search gives up at once (no push past 2.5 x edge_block_N) and grasps there, G
    unmoved."""
    plan = edge_plan(barrett)
    ctrl = GraspController(plan, barrett)
    hand = SlabHand(plan, start_pose(), edge_x=1.0, wall_x=0.625)
    log = run(ctrl, hand, 60.0, until=lambda o: o.phase in ('grasping', 'failed'))
    out = log[-1][1]
    assert out.phase == 'grasping' and out.reason.startswith('edge search blocked'), out.reason
    np.testing.assert_array_equal(ctrl.o_M_g.translation,
                                  plan.grasp_frame.to_se3().translation)
    # stopped at the wall (the footprint's front at x = 0.625), pressing it no more than
    # the 2.5 x edge_block_N beyond the pad's friction (edge_friction x the 2 N press)
    # that ends the search at once
    prm = ctrl.params
    most = 2.5 * prm['edge_block_N'] + prm['edge_friction'] * 1.1 * prm['edge_force_N']
    wall = [hand.k * max(0.0, w.translation[0] + 0.02 - 0.625) for _, _, w in log]
    assert 0.605 < hand.world_M_hand.translation[0] < 0.605 + most / hand.k
    assert max(wall) < most


class GrippedSlabHand(SlabHand):
    """A slab whose top grips the finger once it slides: from where the finger first
    pressed it, a force across the slide grows `k_grip` N/m with the travel along x (the
    book: the pad's static friction under the landing press held the slide's first
    millimetre at 16.5 N, 9.7 N of it against the slide and the rest along the pad
    normal)."""

    def __init__(self, *a, k_grip=5000.0, **kw):
        super().__init__(*a, **kw)
        self.k_grip, self.x0 = k_grip, None

    def wrench(self):
        w = super().wrench()
        x, _, z = self.world_M_hand.translation
        if z < 0.999 and self.x0 is None:
            self.x0 = x
        if self.x0 is not None and z < 1.0:
            w = w + self.sensor_wrench(np.array([0.0, self.k_grip * abs(x - self.x0), 0.0]))
        return w


def test_an_edge_search_held_past_the_collision_force_grasps_where_it_is(barrett):
    """The slide's force past reach_collision_force_N (here across it, so the resistance
    along it stays under 2.5 x edge_block_N) ends the search as a step up does, and the
    hand grasps there: it is the landing's grip, not an unexpected contact (failed)."""
    plan = edge_plan(barrett)
    ctrl = GraspController(plan, barrett)
    hand = GrippedSlabHand(plan, start_pose(), edge_x=1.0)
    log = run(ctrl, hand, 60.0, until=lambda o: o.phase in ('grasping', 'failed'))
    out = log[-1][1]
    assert out.phase == 'grasping' and out.reason.startswith('edge search blocked'), out.reason
    assert any(o.stage == 'edge' for _, o, _ in log)
    # stopped within the few millimetres the grip takes to pass the collision force
    prm = ctrl.params
    assert abs(hand.world_M_hand.translation[0] - hand.x0) < \
        1.5 * prm['reach_collision_force_N'] / hand.k_grip + 1e-3


def test_no_edge_within_the_sweep_grasps_where_the_slide_ended(barrett):
    plan = edge_plan(barrett)
    ctrl = GraspController(plan, barrett)
    hand = SlabHand(plan, start_pose(), edge_x=1.0)
    log = run(ctrl, hand, 60.0, until=lambda o: o.phase in ('grasping', 'failed'))
    assert log[-1][1].reason == 'no edge within 100 mm'
    assert hand.world_M_hand.translation[0] == pytest.approx(0.70, abs=0.003)


class SideSlabHand(SlabHand):
    """SlabHand whose slab has its side face at x = edge_x all the way down (and, with
    front_y, a front face at y = front_y: the slab is y > front_y): a footprint (40 mm
    along x, 20 mm along y, centred on H) inside the slab is pushed back along the
    shallowest penetration, up (the top), +x (the side) or -y (the front)."""

    def __init__(self, plan, world_M_ee, edge_x, front_y=-np.inf, **kw):
        super().__init__(plan, world_M_ee, edge_x, **kw)
        self.front_y = front_y

    def wrench(self):
        x, y, z = self.world_M_hand.translation
        depth = np.array([self.edge_x - (x - 0.020), y + 0.010 - self.front_y, 1.0 - z])
        f_world = np.zeros(3)
        if np.all(depth > 0.0):
            k = int(np.argmin(depth))
            f_world[k] = (1.0, -1.0, 1.0)[k] * self.k * depth[k]
        return self.sensor_wrench(f_world)


def test_a_finger_that_meets_nothing_beyond_the_free_edge_feels_the_face_from_beside(
        barrett):
    """The slab ends 45 mm short of where the model puts its free face: the finger goes
    down beyond it and its guarded overtravel meets nothing. Below the believed top it
    moves toward the part until it feels the slab's side; G goes its planned 20 mm from
    the face felt, the hand lands on the top, the edge search confirms the face, and G
    ends 45 mm back."""
    plan = edge_plan(barrett)
    ctrl = GraspController(plan, barrett)
    hand = SideSlabHand(plan, start_pose(), edge_x=0.575)
    log = run(ctrl, hand, 90.0, until=lambda o: o.phase in ('grasping', 'failed'))
    out = log[-1][1]
    assert out.phase == 'grasping' and out.reason == 'contact on approach', out.reason
    felt = {o.reason for _, o, _ in log if 'from beside;' in o.reason}
    assert len(felt) == 1, felt
    at = float(re.search(r'felt the face at x = ([-+.\d]+) of O', felt.pop()).group(1))
    assert at == pytest.approx(0.575, abs=0.002)      # 3 N into the side: 1 mm
    assert not any('mm past G (beyond' in o.reason for _, o, _ in log)   # no blind steps
    assert any('the edge at x = +0.620 of O felt' in o.reason for _, o, _ in log)
    g_shift = ctrl.g_shift
    np.testing.assert_allclose(g_shift, [-0.045, 0.0, 0.0], atol=0.002)
    x, _, z = hand.world_M_hand.translation
    assert x == pytest.approx(0.555, abs=0.003) and z == pytest.approx(1.0, abs=0.003)
    # the side was pressed no harder than the feel's threshold and a few mm of overshoot
    assert max(hand.k * max(0.0, 0.575 - (w.translation[0] - 0.020)) for _, o, w in log
               if o.stage == 'feel' and w.translation[2] < 0.99) < 15.0


def test_nothing_felt_beside_steps_g_back_30_mm_and_lands_again(barrett):
    """The slab's side 150 mm short of the model's face (beyond the 120 mm the feel
    sweeps): nothing is felt, and G steps 30 mm at a time toward the part and the hand
    lands again, three times; then it grasps where the last overtravel ended."""
    plan = edge_plan(barrett)
    ctrl = GraspController(plan, barrett)
    hand = SideSlabHand(plan, start_pose(), edge_x=0.45)
    log = run(ctrl, hand, 120.0, until=lambda o: o.phase in ('grasping', 'failed'))
    assert log[-1][1].reason == 'guarded overtravel done without contact', log[-1][1].reason
    steps = [o.reason for _, o, _ in log if 'mm past G (beyond' in o.reason]
    assert len(steps) == 3 and all('G -30 mm along x of O' in r for r in steps)
    g_shift = ctrl.g_shift
    np.testing.assert_allclose(g_shift, [-0.09, 0.0, 0.0], atol=1e-9)


def test_a_plan_without_a_free_edge_grasps_where_a_missed_overtravel_ends(barrett):
    """Without limits.free_edge_*, nothing says which way the part is: a guarded
    overtravel that meets nothing grasps there, as before."""
    plan = make_plan()
    ctrl = GraspController(plan, barrett)
    hand = KinematicHand(plan, start_pose(), surface_z=0.90)
    log = run(ctrl, hand, 60.0, until=lambda o: o.phase in ('grasping', 'failed'))
    assert log[-1][1].reason == 'guarded overtravel done without contact'
    assert not any(o.reason.startswith('contact search') for _, o, _ in log)


def test_a_support_lost_at_the_end_of_the_sweep_still_finds_the_edge(barrett):
    """The face 70 mm beyond G: the footprint's rear leaves it 90 mm into the 100 mm
    sweep; the fall goes on past the sweep and the edge is found (it gave up 'no edge
    within 100 mm' 10 mm into the fall: bookshelf, seed 4, trials 0 and 4)."""
    plan = edge_plan(barrett)
    ctrl = GraspController(plan, barrett)
    hand = SlabHand(plan, start_pose(), edge_x=0.67)
    log = run(ctrl, hand, 60.0, until=lambda o: o.phase in ('grasping', 'failed'))
    assert log[-1][1].reason == 'contact on approach', log[-1][1].reason
    g_shift = ctrl.g_shift
    np.testing.assert_allclose(g_shift, [0.05, 0.0, 0.0], atol=0.002)


def test_a_finger_in_front_of_the_part_feels_along_the_row_then_into_it(barrett):
    """The slab's front 50 mm deeper than the model's (limits.free_face_y_m, a face felt,
    never slid to) and its side where the model has it: the finger goes down in front of
    it. The feel along x (the free edge first) meets nothing in 120 mm; the feel into the
    slab, from where the first began, meets the front; G goes its planned 30 mm behind
    it (50 mm deeper), the finger lands on the top, and the edge search keeps G's x."""
    plan = edge_plan(barrett)
    plan.limits['free_face_y_m'] = -0.03
    ctrl = GraspController(plan, barrett)
    hand = SideSlabHand(plan, start_pose(), edge_x=0.62, front_y=0.02)
    log = run(ctrl, hand, 120.0, until=lambda o: o.phase in ('grasping', 'failed'))
    assert log[-1][1].reason == 'contact on approach', log[-1][1].reason
    order = [o.reason for _, o, _ in log if o.reason.startswith('contact search: nothing past')]
    assert ['x = +0.620' in order[0], 'y = -0.030' in order[1]] == [True, True], order
    felt = [o.reason for _, o, _ in log if 'from beside;' in o.reason]
    at = float(re.search(r'felt the face at y = ([-+.\d]+) of O', felt[0]).group(1))
    assert len(felt) == 1 and at == pytest.approx(0.02, abs=0.002)
    g_shift = ctrl.g_shift
    np.testing.assert_allclose(g_shift, [0.0, 0.05, 0.0], atol=0.003)


class StripOnAFace(KinematicHand):
    """The hand origin is a fingertip that side-pushes a strip standing on a parent face:
    the face at world x = wall_x (normal -x, X_G toward it), the strip 12 mm deep off it,
    its side (facing the approach, +z) at z = surface_z and 20 mm long below it."""

    def wrench(self):
        x, _, z = self.world_M_hand.translation
        f_world = np.zeros(3)
        if x > self.wall_x:
            f_world[0] = -self.k * (x - self.wall_x)
        into_x, into_z = x - (self.wall_x - 0.012), self.surface_z - z
        if into_x > 0.0 and 0.0 < into_z < 0.02:         # inside the strip: its nearest face
            if into_x < into_z:
                f_world[0] = -self.k * into_x
            else:
                f_world[2] = self.k * into_z
        return self.sensor_wrench(f_world)


@pytest.mark.parametrize('probe', [True, False])
def test_a_side_push_that_passed_in_front_of_the_part_feels_for_the_parent_face(barrett,
                                                                                 probe):
    """The parent face 30 mm deeper than believed (the sliding door's strip, 5 degrees of
    yaw at 0.36 m from O): the planned tip, 3 mm off the believed face, passes 18 mm in
    front of the 12 mm strip and its guarded overtravel meets nothing. With the planner's
    `parent_face_probe_m` it feels along X_G for the face where it is (the strip's front,
    22 mm: 1 mm into the spring at contact_force_N) and 30 mm on (the face, 34 mm), takes
    the deeper, and approaches again 3 mm off the face felt: the fingertip lands on the
    strip's side. Without it the hand starts the task in front of the strip (sliding_door
    seed 7 trial 13: lost contact)."""
    barrett['postures']['side_push'] = {'contact': 'point', 'close': {},
                                        'joints': dict(barrett['postures']['hook_power']
                                                       ['joints'])}
    plan = make_plan(posture='side_push', preshape='one_finger_precision')
    if probe:
        plan.limits.update(parent_face_probe_m=0.06, tip_clearance_m=0.003)
    ctrl = GraspController(plan, barrett)
    hand = StripOnAFace(plan, start_pose(), surface_z=1.0, wall_x=0.633)
    log = run(ctrl, hand, 60.0, until=lambda o: o.phase != 'reaching')
    x, _, z = hand.world_M_hand.translation
    if not probe:
        assert log[-1][1].reason == 'guarded overtravel done without contact'
        assert x == pytest.approx(0.6, abs=0.002)
        return
    assert 'probe' in [o.stage for _, o, _ in log]
    assert log[-1][1].phase == 'grasping', log[-1][1].reason
    assert log[-1][1].reason == 'contact on approach'
    assert x == pytest.approx(0.63, abs=0.002)             # 3 mm off the face felt
    assert z == pytest.approx(1.0, abs=0.003)              # on the strip's side
    assert ctrl.g_shift[0] == pytest.approx(0.030, abs=0.002)


class TipsOverAStrip(KinematicHand):
    """A two-finger pinch (tips 20 mm wide, 15-35 mm either side of H along X_H = world
    +x, ending at H's height) over a 20 mm strip standing 12 mm on a parent face tilted
    5 degrees about Y (its +x side higher): each tip stops on the strip's top where it
    overlaps it, else on the face; the F/T reads their forces and the torque about H."""

    def __init__(self, plan, world_M_ee, strip_x, face_z, **kw):
        super().__init__(plan, world_M_ee, **kw)
        self.strip_x, self.face_z, self.slope = strip_x, face_z, np.tan(np.radians(5.0))

    def wrench(self):
        x, _, z = self.world_M_hand.translation
        f_h, m_h = np.zeros(3), np.zeros(3)
        for side in (1.0, -1.0):
            lo, hi = sorted((x + side * 0.015, x + side * 0.035))
            centre = 0.5 * (lo + hi)
            floor = self.face_z + self.slope * centre
            if hi > self.strip_x - 0.01 and lo < self.strip_x + 0.01:
                floor = self.face_z + self.slope * self.strip_x + 0.012
            p = self.k * max(0.0, floor - z)            # up on the tip: back along Z_H
            f_h[2] -= p
            m_h[1] += (centre - x) * p                  # m_y = x·p about H (X_H = +x)
        s_M_h = EE_M_S.actInv(self.e_M_h)
        w = s_M_h.act(pin.Force(f_h, m_h))
        return np.concatenate([w.linear, w.angular])


@pytest.mark.parametrize('step', [0.006, 1.0])
def test_a_landing_deeper_than_one_on_the_parts_top_is_the_parent_face(barrett, step):
    """The strip 10 mm along +X_G: the f1 tip lands on its top and G moves 8 mm toward it;
    the tips now straddle it, but the face is 3 mm nearer than believed and tilted, so f1
    meets it first, off H on the same side. 10 mm deeper than the landing on the top, it
    is the face (landed_top_step_m): close here, the strip between the tips. Read as
    another landing (the step out of reach), G went on past the strip (sliding door seed
    7 trial 0)."""
    barrett['postures']['tip_pinch'] = {'contact': 'enclose', 'joints': dict(
        barrett['postures']['hook_power']['joints']), 'close': dict(
        barrett['postures']['hook_power']['close'])}
    plan = make_plan(posture='tip_pinch', preshape='cylindrical_precision')
    plan.limits['tips_at_parent_face'] = 1.0
    ctrl = GraspController(plan, barrett, landed_top_step_m=step)
    hand = TipsOverAStrip(plan, start_pose(), strip_x=0.610, face_z=1.003 - 0.6 * np.tan(
        np.radians(5.0)))
    log = run(ctrl, hand, 40.0, until=lambda o: o.phase == 'grasping')
    reasons = [o.reason for _, o, _ in log if o.reason.startswith('contact search')]
    assert reasons and 'a fingertip landed on the part' in reasons[0]
    offset = hand.strip_x - hand.world_M_hand.translation[0]     # strip centre from H
    if step < 1.0:
        assert log[-1][1].reason == 'contact on approach'
        assert abs(offset) < 0.005                               # between the tips
        assert ctrl.g_shift[0] == pytest.approx(0.008, abs=1e-6)
    else:
        assert ctrl.g_shift[0] == pytest.approx(0.016, abs=1e-6)     # on, past the strip


def _pinch_at_face(barrett, **params):
    barrett['postures']['tip_pinch'] = {'contact': 'enclose', 'joints': dict(
        barrett['postures']['hook_power']['joints']), 'close': dict(
        barrett['postures']['hook_power']['close'])}
    plan = make_plan(posture='tip_pinch', preshape='cylindrical_precision')
    plan.limits['tips_at_parent_face'] = 1.0
    return plan, GraspController(plan, barrett, **params)


def test_a_pinch_at_the_face_goes_on_50_mm_past_g_for_it(barrett):
    """The face 40 mm deeper than believed (the sliding door's strip was 37 mm deeper,
    seed 7 trial 17, and 20 mm of overtravel closed the tips in front of it): the guarded
    overtravel reaches it with the strip between the tips."""
    plan, ctrl = _pinch_at_face(barrett)
    slope = np.tan(np.radians(5.0))
    hand = TipsOverAStrip(plan, start_pose(), strip_x=0.6, face_z=0.96 - 0.6 * slope)
    log = run(ctrl, hand, 40.0, until=lambda o: o.phase != 'reaching')
    assert log[-1][1].reason == 'contact on approach'
    assert hand.world_M_hand.translation[2] < 0.965          # down at the face


def test_a_pinch_closed_on_air_after_a_tip_stopped_on_the_top_searches_that_side_first(
        barrett):
    """The overtravel past G stopped on the strip's top under f1 (+X_G), the fingers
    closed on air: the contact search's first step is toward f1 (+8 mm), not the fixed
    -8 mm first (sliding door seed 7 trial 12 went the wrong way first)."""
    plan, ctrl = _pinch_at_face(barrett)
    slope = np.tan(np.radians(5.0))
    hand = TipsOverAStrip(plan, start_pose(), strip_x=0.61, face_z=0.983 - 0.6 * slope,
                          touch=5.0)                         # the fingers never touch
    log = run(ctrl, hand, 40.0, until=lambda o: o.stage == 'retreat')
    assert 'every finger closed on air' in log[-1][1].reason, log[-1][1].reason
    assert ctrl.g_shift[0] == pytest.approx(0.008, abs=1e-6)


class BodyBesideADoor(KinematicHand):
    """What a side push's fingertip meets on its way (down, along the approach) when the
    parent face is nearer than believed: beyond x = 0.595 the cabinet's fixed body (its
    end at z = 1.03, 12 kN/m: 7 N at contact, the emulator read 6.1-8.1 N), before it the
    sliding door's edge (also at z = 1.03), which gives way at 3.3 N (it slides: the
    emulator read 3.3-3.4 N at contact)."""

    def wrench(self):
        x, _, z = self.world_M_hand.translation
        into = max(0.0, 1.03 - z)
        f_up = 12000.0 * into if x > 0.595 else min(3.3, self.k * into) if x > 0.565 else 0.0
        return self.sensor_wrench(np.array([0.0, 0.0, f_up]))


@pytest.mark.parametrize('rigid_N', [5.0, 1e9])
def test_a_side_push_stopped_by_what_does_not_give_way_lifts_off_the_face(barrett,
                                                                          rigid_N):
    """The planned tip depth is beyond the door's thickness: the approach meets the
    cabinet's fixed body (sliding_door seed 8 trials 7, 9, 17: the task's force cap fired
    at once). Past rigid_contact_N at contact it lifts 25 mm off the face and approaches
    again: it meets the door's edge, which gives way, and grasps there. Without the rule
    it grasps the body."""
    barrett['postures']['side_push'] = {'contact': 'point', 'close': {},
                                        'joints': dict(barrett['postures']['hook_power']
                                                       ['joints'])}
    plan = make_plan(posture='side_push', preshape='one_finger_precision')
    plan.limits.update(parent_face_probe_m=0.06, tip_clearance_m=0.003)
    ctrl = GraspController(plan, barrett, rigid_contact_N=rigid_N)
    hand = BodyBesideADoor(plan, start_pose())
    log = run(ctrl, hand, 60.0, until=lambda o: o.phase != 'reaching')
    assert log[-1][1].reason == 'contact on approach', log[-1][1].reason
    x = hand.world_M_hand.translation[0]
    lifted = any('does not give way' in o.reason for _, o, _ in log)
    if rigid_N < 1e9:
        assert lifted and x == pytest.approx(0.575, abs=0.002)     # on the door's edge
        assert ctrl.g_shift[0] == pytest.approx(-0.025, abs=1e-6)
    else:
        assert not lifted and x == pytest.approx(0.6, abs=0.002)   # on the body


# --- the part squared in the hand by touch (core.control.in_hand, pick and place) --------
SQUARE_HAND = {
    'postures': {'cyl': {
        'contact': 'enclose',
        'joints': {'spread': 0.0, 'f1_prox': 0.0, 'f1_dist': 0.0, 'f2_prox': 0.0,
                   'f2_dist': 0.0, 'f3_prox': 0.0, 'f3_dist': 0.0},
        'close': {'f1_prox': 1.4, 'f2_prox': 1.4, 'f3_prox': 1.4}}},
    'geometry': {'pad': {'rows': 8, 'cols': 5, 'pitch': 0.0045, 'stiffness_kpa_per_mm': 68.0}},
    'splay': {'f1_prox': -0.6, 'f2_prox': -0.6, 'f3_prox': -0.6}}


class TurnedPartHand(KinematicHand):
    """A block standing turned `yaw_deg` about the world vertical from where it is
    believed, centred under G: the three straight fingers stop on it at 0.1 rad, f1 and
    f2 pads touched across their width, f3's pad pressed by the face as turned against
    the hand (a plane through the pad centre, 0.3 mm in: its penetration over the taxels
    of the model's f3 pad, at the hand's current yaw)."""

    def __init__(self, plan, world_M_ee, yaw_deg, **kw):
        super().__init__(plan, world_M_ee, touch=0.1, **kw)
        self.world_R_part = rot([0, 0, 1], yaw_deg) @ plan.grasp_frame.to_se3().rotation
        self.pads = PadFrames(plan.hand_frame.to_se3())

    def follow(self, targets, dt):
        for name, q_cmd in targets.items():
            q = self.joints.get(name, 0.0)
            q += np.clip(q_cmd - q, -2.0 * dt, 2.0 * dt)
            self.joints[name] = min(q, self.touch) if name.endswith('_prox') else q

    def turn_in_hand(self):
        """The part's rotation about the hand's approach axis Z_H (rad)."""
        return float(pin.log3(self.world_M_hand.rotation.T @ self.world_R_part)[2])

    def tactile(self):
        on = {f: self.joints.get(f'{f}_prox', 0.0) >= self.touch - 1e-3
              for f in ('f1', 'f2', 'f3')}
        pads = {f: np.full((8, 5), 30.0 if on[f] and f != 'f3' else 0.0)
                for f in ('f1', 'f2', 'f3')}
        if on['f3']:
            frame = self.pads(self.joints)['f3']
            x, y = taxel_xy(0.0045)
            taxels = np.stack([x, y, np.zeros_like(x)], axis=-1) @ frame.rotation.T
            normal = rot([0, 0, 1], np.degrees(self.turn_in_hand())) @ frame.rotation[:, 2]
            pads['f3'] = 68.0e3 * np.clip(taxels @ normal + 0.0003, 0.0, None)
        return pads


def square_in_hand(yaw_deg, hand_cls=None, **params):
    """A pick-and-place-like plan (limits.part_extent_y_m) closing round a block turned
    yaw_deg (hand_cls, default TurnedPartHand), with the model's pad frames and the grasp
    controller's `params`: (ctrl, hand, log), run until it interacts."""
    plan = make_plan(preshape='cylindrical_power', posture='cyl',
                     joints=SQUARE_HAND['postures']['cyl']['joints'])
    plan.limits['part_extent_y_m'] = 0.06
    ctrl = GraspController(plan, SQUARE_HAND, pad_frames=PadFrames(plan.hand_frame.to_se3()),
                           **params)
    hand = (hand_cls or TurnedPartHand)(plan, start_pose(), yaw_deg, surface_z=0.9)
    log = run(ctrl, hand, 60.0, until=lambda o: o.phase in ('interacting', 'failed'))
    assert log[-1][1].phase == 'interacting', log[-1][1].reason
    return ctrl, hand, log


@pytest.mark.parametrize('yaw_deg', [6.0, -8.0])
def test_a_part_turned_in_the_hand_is_grasped_again_square(yaw_deg):
    """The lone finger's pad reads the block turned in the hand: the controller lets go
    (fingers to the hand's splay, holding still), backs off, turns the hand about its
    approach axis by what it read, brings the fingers back to the preshape and closes
    again; the second grasp holds the block square (within 1 deg), so it interacts."""
    ctrl, hand, log = square_in_hand(yaw_deg)
    regrasps = [o.reason for _, o, _ in log if o.reason.startswith('regrasp')]
    assert len(set(regrasps)) == 1, set(regrasps)
    read = float(re.search(r'sits ([-+0-9.]+) deg', regrasps[0]).group(1))
    # the part turned +yaw about the world vertical is turned -yaw about Z_H (pointing down)
    assert read == pytest.approx(-yaw_deg, abs=0.5)
    assert abs(np.degrees(hand.turn_in_hand())) < 1.0
    splayed = [o for _, o, _ in log if o.finger_targets.get('f3_prox') == -0.6]
    assert splayed and not any(np.any(o.twist_ee) for o in splayed[:5])
    closing = [o for _, o, _ in log if o.stage == 'closing']
    assert closing[-1].finger_targets['f3_prox'] > 0.0          # closed from the preshape
    assert ctrl.finger_states == {'f1': 'contact', 'f2': 'contact', 'f3': 'contact'}


def test_a_part_square_within_the_tolerance_is_not_grasped_again():
    """1.5 deg (under regrasp_turn_deg): the first grasp stands, no regrasp."""
    ctrl, hand, log = square_in_hand(1.5)
    assert not [o for _, o, _ in log if o.reason.startswith('regrasp')]
    assert abs(np.degrees(hand.turn_in_hand())) == pytest.approx(1.5, abs=1.0)


def test_a_part_carried_along_the_plans_arm_path_is_not_held_against_it(barrett):
    """Pick and place (a plan with its own joint path): the transport moves the hand and
    the part goes with it, so the grasp controller sends no twist while interacting,
    whatever the grasp-link estimate reads (a 4 deg in-hand turn had held the arm still
    at a waypoint, the two controllers' twists cancelling). Without a joint path the same
    estimate is held (eq. 4)."""
    est = GraspLinkState(pin.SE3(rot([0, 0, 1], 4.0), np.zeros(3)), 1.0, ['test'], 'tilted_x')
    twists = {}
    for carried in (True, False):
        plan = make_plan(Sc=(1, 1, 1, 1, 1, 1))
        if carried:
            plan.joint_path = [[0.0] * 7, [0.1] * 7]
        ctrl = GraspController(plan, barrett)
        ctrl.phase, ctrl.stage = 'interacting', 'holding'
        world_M_ee = start_pose()
        outs = [ctrl.step(GraspInputs(world_M_ee, WORLD_M_O, {}, None, np.zeros(6), est,
                                      'interacting'), k * DT) for k in range(200)]
        assert all(o.phase == 'interacting' for o in outs)
        twists[carried] = max(np.linalg.norm(o.twist_ee) for o in outs)
    assert twists[True] == 0.0 and twists[False] > 0.01, twists


class OneAirFingerHand(TurnedPartHand):
    """The block square in the hand but f2 past its end: f2 closes on air (no stop, no
    touch) while f1 and f3 stop on the block."""

    def follow(self, targets, dt):
        for name, q_cmd in targets.items():
            q = self.joints.get(name, 0.0)
            q += np.clip(q_cmd - q, -2.0 * dt, 2.0 * dt)
            stops = name.endswith('_prox') and not name.startswith('f2')
            self.joints[name] = min(q, self.touch) if stops else q

    def tactile(self):
        pads = super().tactile()
        pads['f2'][:] = 0.0
        return pads


def test_a_finger_closed_on_air_beside_the_part_goes_back_to_the_preshape():
    """A pick-and-place-like grasp (no regrasp left) with f2 closed on air past the
    block's end, f1 and f3 holding it: f2 goes back to its preshape at once, while the
    others hold (curled past the end it swept the end's corner when the hand opened at
    the place and turned a block placed within 1 deg by 37 deg)."""
    ctrl, hand, log = square_in_hand(0.0, OneAirFingerHand, regrasps=0)
    assert ctrl.finger_states == {'f1': 'contact', 'f2': 'closed', 'f3': 'contact'}
    targets = log[-1][1].finger_targets
    assert targets['f2_prox'] == 0.0                       # the preshape
    assert targets['f1_prox'] > 0.1 and targets['f3_prox'] > 0.1   # squeezing
