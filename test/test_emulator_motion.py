"""Emulator motion: twist tracking, joint limits, watchdogs, safety cap, command checks."""
import numpy as np
import pinocchio as pin
import pytest

from physint_ros.core.kinematics import ArmKinematics, PANDA_READY
from physint_ros.core.object_model import object_model_from_dict
from physint_ros.sim.emulator import (CHANNELS, CommandError, Commands, ConfigError, Emulator,
                                      EmulatorConfig, RealTimePacer, TwistCommand)
from physint_ros.sim.scene import build_scene, DEFAULT_BASE

QUIET = dict(ft_force_noise=0.0, ft_torque_noise=0.0)


def _twist(v, frame, t, channel='task'):
    return Commands(twists={channel: TwistCommand(np.asarray(v, dtype=float), frame, t)})


def _measure_twist(emu, v, frame, seconds=0.6, skip=0.2):
    """Run a constant twist; return the flange twist measured from the poses (finite
    differences over the last part), in the command's frame (ee: at the start pose)."""
    poses, times = [], []
    n = int(seconds / emu.control_period)
    for k in range(n):
        s = emu.step(_twist(v, frame, emu.t))
        if k * emu.control_period >= skip:
            poses.append(s.world_M_ee)
            times.append(s.t)
    M0, M1 = poses[0], poses[-1]
    dt = times[-1] - times[0]
    world_R_base = DEFAULT_BASE.rotation
    v_lin = world_R_base.T @ (M1.translation - M0.translation) / dt          # base axes
    w = world_R_base.T @ (M0.rotation @ pin.log3(M0.rotation.T @ M1.rotation)) / dt
    if frame == 'ee':
        R = world_R_base.T @ M0.rotation            # base_R_ee (constant for pure ee motion
        return np.concatenate([R.T @ v_lin, R.T @ w])     # only when w = 0)
    return np.concatenate([v_lin, w])


@pytest.mark.parametrize('frame, v', [
    ('base', [0.05, -0.03, 0.04, 0.0, 0.0, 0.0]),
    ('base', [0.0, 0.0, 0.0, 0.2, -0.1, 0.3]),
    ('ee', [0.03, 0.02, -0.04, 0.0, 0.0, 0.0]),
])
def test_constant_twist_gives_that_flange_velocity_within_5_percent(frame, v):
    emu = Emulator.from_objects([], config=EmulatorConfig(**QUIET))
    measured = _measure_twist(emu, v, frame)
    v = np.asarray(v)
    assert np.linalg.norm(measured - v) <= 0.05 * np.linalg.norm(v), measured


def test_measured_ee_twist_agrees_with_the_command():
    emu = Emulator.from_objects([], config=EmulatorConfig(**QUIET))
    v = np.array([0.02, 0.03, -0.01, 0.1, 0.0, -0.2])
    for _ in range(150):
        s = emu.step(_twist(v, 'ee', emu.t))
    np.testing.assert_allclose(s.ee_twist, v, atol=0.05 * np.linalg.norm(v))


def test_channels_are_summed():
    emu = Emulator.from_objects([], config=EmulatorConfig(**QUIET))
    a = np.array([0.03, 0.0, 0.0, 0.0, 0.0, 0.0])
    b = np.array([0.0, 0.0, 0.02, 0.0, 0.0, 0.0])
    for _ in range(150):
        s = emu.step(Commands(twists={'grasp': TwistCommand(a, 'base', emu.t),
                                      'task': TwistCommand(b, 'base', emu.t)}))
    assert s.active_channels == ('grasp', 'task')
    v_base = np.concatenate([s.world_M_ee.rotation @ s.ee_twist[:3],
                             s.world_M_ee.rotation @ s.ee_twist[3:]])
    np.testing.assert_allclose(v_base, a + b, atol=2e-3)


def test_joint_limits_hold():
    kin = ArmKinematics()
    emu = Emulator.from_objects([], config=EmulatorConfig(**QUIET))
    # spin about the flange axis (joint 7 saturates), then stretch out of reach
    for v in ([0, 0, 0, 0, 0, 2.0], [0.5, 0.0, 0.3, 0, 0, 0]):
        for _ in range(1500):
            s = emu.step(_twist(v, 'ee', emu.t))
            assert np.all(s.arm_q >= kin.lower - 0.005) and np.all(s.arm_q <= kin.upper + 0.005)
            assert np.all(np.isfinite(s.arm_q))
    assert np.all(np.abs(s.arm_dq) < kin.velocity_limits + 0.05)


def test_watchdog_stops_motion_within_its_timeout_plus_one_period():
    timeout = 0.05
    emu = Emulator.from_objects([], config=EmulatorConfig(watchdog={'grasp': timeout,
                                                                     'task': timeout}, **QUIET))
    v = np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.0])
    for _ in range(100):                     # moving steadily
        emu.step(_twist(v, 'base', emu.t))
    t_last = emu.t
    emu.step(_twist(v, 'base', t_last))      # the last command
    deadline = t_last + timeout + emu.control_period
    speeds = []
    while emu.t < deadline + 0.08:
        s = emu.step()
        speeds.append((s.t, np.linalg.norm(s.ee_twist[:3]), s.active_channels,
                       np.abs(s.arm_dq_command).max()))
    for t, speed, active, dq_cmd in speeds:
        if t < t_last + timeout - 1e-9:
            assert active == ('task',) and dq_cmd > 0.01
        if t > deadline + 1e-9:
            assert active == () and dq_cmd == 0.0
    # the servo reference stops at the deadline; the arm brakes within ~10 ms of it
    speed_v = np.linalg.norm(v)
    assert max(sp for t, sp, *_ in speeds if t >= deadline + 0.01) < 0.25 * speed_v
    assert max(sp for t, sp, *_ in speeds if t >= deadline + 0.06) < 0.02 * speed_v
    assert min(sp for t, sp, *_ in speeds if t < t_last + timeout - 0.005) > 0.9 * speed_v


def test_watchdogs_are_per_channel():
    emu = Emulator.from_objects([], config=EmulatorConfig(watchdog={'grasp': 0.02, 'task': 0.2},
                                                          **QUIET))
    v = [0.02, 0, 0, 0, 0, 0]
    emu.step(Commands(twists={'grasp': TwistCommand(v, 'base', emu.t),
                              'task': TwistCommand(v, 'base', emu.t)}))
    for _ in range(20):
        s = emu.step()
    assert s.active_channels == ('task',)


def _wall(x=0.52):
    """A fixed wall below and in front of the ready pose's hand, face at world x = x."""
    return object_model_from_dict({'name': 'wall', 'pose': {'xyz': [x + 0.05, 0.0, 0.9]},
                                   'parts': [{'name': 'wall', 'size': [0.1, 0.6, 0.8],
                                              'class': 'fixed'}]})


def test_safety_cap_stops_the_arm_and_says_why():
    cap = 30.0
    emu = Emulator.from_objects([_wall()], config=EmulatorConfig(safety_force_cap=cap, **QUIET))
    v = [0.05, 0.0, 0.0, 0.0, 0.0, 0.0]      # into the wall
    for _ in range(3000):
        s = emu.step(_twist(v, 'base', emu.t))
        if s.stopped:
            break
    assert s.stopped and 'force' in s.stop_reason and f'{cap:.1f} N' in s.stop_reason
    assert np.linalg.norm(s.wrench_external[:3]) > cap
    # stays stopped: further twists are ignored and the arm holds
    x_stop = s.world_M_ee.translation.copy()
    for _ in range(100):
        s = emu.step(_twist([-0.05, 0, 0, 0, 0, 0], 'base', emu.t))
    assert s.stopped and s.active_channels == ()
    assert np.linalg.norm(s.world_M_ee.translation - x_stop) < 0.003
    assert np.linalg.norm(s.wrench_external[:3]) < 2 * cap     # not pushing on
    emu.clear_stop()
    for _ in range(100):
        s = emu.step(_twist([-0.05, 0, 0, 0, 0, 0], 'base', emu.t))
    assert not s.stopped and s.world_M_ee.translation[0] < x_stop[0] - 0.005


def test_bad_commands_are_refused_and_leave_the_state_unchanged():
    emu = Emulator.from_objects([], config=EmulatorConfig(**QUIET))
    with pytest.raises(CommandError, match='6 values'):
        TwistCommand([0.0] * 5, 'ee', 0.0)
    with pytest.raises(CommandError, match='non-finite'):
        TwistCommand([np.nan, 0, 0, 0, 0, 0], 'ee', 0.0)
    with pytest.raises(CommandError, match='non-finite'):
        TwistCommand([np.inf, 0, 0, 0, 0, 0], 'base', 0.0)
    with pytest.raises(CommandError, match="'ee' or 'base'"):
        TwistCommand([0.0] * 6, 'world', 0.0)
    good = TwistCommand([0.01, 0, 0, 0, 0, 0], 'ee', 0.0)
    with pytest.raises(CommandError, match='unknown twist channel'):
        emu.step(Commands(twists={'nav': good}))
    with pytest.raises(CommandError, match='unknown hand joint'):
        emu.step(Commands(hand={'f4_prox': 0.3}))
    with pytest.raises(CommandError, match='non-finite'):
        emu.step(Commands(hand={'f1_prox': float('nan')}, twists={'task': good}))
    assert emu.t == 0.0 and emu.hand_targets['f1_prox'] == 0.0
    assert set(CHANNELS) == {'grasp', 'task'}


def test_control_period_must_be_a_whole_multiple_of_the_timestep():
    scene = build_scene([], timestep=0.001)
    with pytest.raises(ConfigError, match='whole multiple'):
        Emulator(scene, EmulatorConfig(control_period=0.0025))
    with pytest.raises(ConfigError, match='whole multiple'):
        Emulator(scene, EmulatorConfig(control_period=0.0005))
    assert Emulator(scene, EmulatorConfig(control_period=0.004)).n_substeps == 4
    with pytest.raises(ConfigError, match='watchdog'):
        Emulator(scene, EmulatorConfig(watchdog={'grasp': 0.0}))


def test_fingers_reach_every_posture():
    emu = Emulator.from_objects([], config=EmulatorConfig(**QUIET))
    for posture in emu.scene.hand.postures:
        targets = emu.scene.hand.posture_targets(posture)
        peak = 0.0
        for _ in range(1000):                 # 2 s: fingers move at <= 1.5 rad/s
            s = emu.step(Commands(hand=targets))
            peak = max(peak, float(np.linalg.norm(s.wrench_external[:3])))
        assert peak < 3.0, (posture, peak)    # a preshape does not shake the F/T sensor
        got = s.hand_dict()
        for name, value in targets.items():
            assert got[name] == pytest.approx(value, abs=0.02), (posture, name)
        assert np.abs(s.hand_dq).max() < 0.05
        if 'spread' in targets:       # f2 follows the spread command mirrored
            f2 = emu.data.qpos[emu.scene.hand_qpos['f2_spread']]
            assert f2 == pytest.approx(targets['spread'], abs=0.02)


def test_same_seed_same_run():
    def run(seed):
        emu = Emulator.from_objects(['office_door'], config=EmulatorConfig(seed=seed))
        out = []
        for k in range(100):
            s = emu.step(_twist([0.02, 0.0, 0.01, 0, 0, 0.1], 'ee', emu.t))
            out.append(np.concatenate([s.arm_q, s.wrench]))
        return np.array(out)
    np.testing.assert_array_equal(run(5), run(5))


def test_real_time_pacer_keeps_the_factor():
    now = [0.0]
    slept = []

    def clock():
        return now[0]

    def sleep(dt):
        slept.append(dt)
        now[0] += dt

    pacer = RealTimePacer(rtf=0.5, clock=clock, sleep=sleep)
    pacer.wait(0.0)
    for k in range(1, 11):
        now[0] += 0.001              # the step itself costs 1 ms of wall time
        assert pacer.wait(0.01 * k) == 0.0
    assert now[0] == pytest.approx(0.2)          # 0.1 s of sim at rtf 0.5
    fast = RealTimePacer(rtf=0.0, clock=clock, sleep=sleep)
    fast.wait(0.0)
    n = len(slept)
    fast.wait(5.0)
    assert len(slept) == n


def test_an_arm_link_pressed_on_the_world_stops_the_arm_although_the_wrist_feels_nothing():
    """A shelf 3 cm above the elbow (link4 at the ready pose): raising the flange lifts the
    elbow into it. The wrist F/T sees nothing of that contact; the arm-contact cap does."""
    kin = ArmKinematics()
    elbow = DEFAULT_BASE * kin.fk(PANDA_READY, 'link4')
    top = float(elbow.translation[2]) + 0.045 + 0.03          # capsule radius + 3 cm
    shelf = object_model_from_dict({
        'name': 'shelf', 'pose': {'xyz': [float(elbow.translation[0]), 0.0, top + 0.01]},
        'parts': [{'name': 'board', 'size': [0.3, 0.4, 0.02], 'class': 'fixed'}]})
    cap = 25.0
    emu = Emulator.from_objects([shelf], config=EmulatorConfig(arm_contact_cap=cap, **QUIET))
    peak_ft = 0.0
    for _ in range(4000):
        s = emu.step(_twist([0.0, 0.0, 0.06, 0.0, 0.0, 0.0], 'base', emu.t))
        if s.stopped:
            break
        peak_ft = max(peak_ft, float(np.linalg.norm(s.wrench_external[:3])))
    assert s.stopped and 'arm link link' in s.stop_reason and 'shelf/board' in s.stop_reason
    assert f'cap {cap:.1f} N' in s.stop_reason
    # up to the stop the wrist sensor read far less than the contact (and its own cap)
    assert peak_ft < cap < emu.config.safety_force_cap



def test_a_twist_blocked_by_a_joint_limit_ends_in_a_stop_that_names_the_joint():
    """Spinning about the flange axis drives the wrist joints into their limits: once the
    flange has followed less than half the command for limit_stop_s, the arm stops and
    says which joints; with limit_stop_s = 0 it never stops."""
    emu = Emulator.from_objects([], config=EmulatorConfig(limit_stop_s=0.3, **QUIET))
    t_blocked = None
    for _ in range(3000):
        s = emu.step(_twist([0, 0, 0, 0, 0, 2.0], 'ee', emu.t))
        if t_blocked is None and s.t > 0.2 and abs(s.ee_twist[5]) < 1.0:
            t_blocked = s.t
        if s.stopped:
            break
    assert s.stopped and s.stop_reason.startswith('kinematic limit: ')
    assert 'panda_joint7' in s.stop_reason and 'position limit' in s.stop_reason
    assert t_blocked is not None and 0.25 <= s.t - t_blocked <= 0.6
    off = Emulator.from_objects([], config=EmulatorConfig(limit_stop_s=0.0, **QUIET))
    for _ in range(1500):
        s = off.step(_twist([0, 0, 0, 0, 0, 2.0], 'ee', off.t))
    assert not s.stopped
