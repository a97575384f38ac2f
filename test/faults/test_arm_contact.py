"""The arm-link contact safety stop, in process (no ROS): the contact force between the arm
links link1-link7 (which the wrist F/T cannot feel) and anything else, summed over every
contact and watched at every physics substep, latches the safety stop above
`arm_contact_cap` (the node's `arm_contact_cap_N`, also read by the lockstep loop)."""
from __future__ import annotations

import mujoco
import numpy as np

from physint_ros.core.kinematics import ArmKinematics, PANDA_READY
from physint_ros.core.object_model import object_model_from_dict
from physint_ros.sim.emulator import Commands, Emulator, EmulatorConfig, TwistCommand
from physint_ros.sim.emulator_params import emulator_config, load_emulator_params
from physint_ros.sim.scene import DEFAULT_BASE

QUIET = dict(ft_force_noise=0.0, ft_torque_noise=0.0)


def summed_arm_contact(emu: Emulator) -> float:
    """The slow, obvious reference: every contact, its two bodies, mj_contactForce."""
    model, data = emu.model, emu.data
    arm = {model.body(f'link{i}').id for i in range(1, 8)}
    total, f = 0.0, np.zeros(6)
    for k in range(data.ncon):
        c = data.contact[k]
        b1, b2 = model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]
        if (b1 in arm) != (b2 in arm):
            mujoco.mj_contactForce(model, data, k, f)
            total += float(np.linalg.norm(f[:3]))
    return total


def shelf_over_the_elbow():
    """A narrow board over the elbow (link4 at the ready pose), clear of the arm at the
    start (measured: a 0.3 x 0.4 m board 7.5 cm over the joint, as test_emulator_motion
    places it, already presses link4 at 800-1700 N on the first step), touched after
    about 0.9 s of lifting the flange at 8 cm/s (the elbow rises 11 mm)."""
    elbow = DEFAULT_BASE * ArmKinematics().fk(PANDA_READY, 'link4')
    top = float(elbow.translation[2]) + 0.12
    return object_model_from_dict({
        'name': 'shelf', 'pose': {'xyz': [float(elbow.translation[0]), 0.0, top + 0.01]},
        'parts': [{'name': 'board', 'size': [0.12, 0.2, 0.02], 'class': 'fixed'}]})


def lift(emu: Emulator, cap: float, steps: int = 4000):
    up = np.array([0.0, 0.0, 0.08, 0.0, 0.0, 0.0])
    peak_ft, s = 0.0, None
    for _ in range(steps):
        s = emu.step(Commands(twists={'task': TwistCommand(up, 'base', emu.t)}))
        if s.stopped:
            break
        peak_ft = max(peak_ft, float(np.linalg.norm(s.wrench_external[:3])))
        # the summed contact equals the reference at the end of every period
        assert abs(emu.arm_contact()[2] - summed_arm_contact(emu)) < 1e-9
    return s, peak_ft


def test_an_elbow_pressed_into_a_shelf_stops_the_arm_on_the_summed_contact():
    cap = 25.0
    emu = Emulator.from_objects([shelf_over_the_elbow()],
                                config=EmulatorConfig(arm_contact_cap=cap, **QUIET))
    assert emu.arm_contact()[2] == 0.0                   # clear at the start
    s, peak_ft = lift(emu, cap)
    assert s.t > 0.5                                     # the motion brought the contact
    assert s.stopped and 'safety stop: arm link link' in s.stop_reason
    assert 'shelf/board' in s.stop_reason and 'summed over its contacts' in s.stop_reason
    assert f'(cap {cap:.1f} N)' in s.stop_reason
    # the first touch is a stiff impact (86 N measured): caught on the substep it happens
    assert emu.peak_arm_contact > cap and 'link' in emu.peak_arm_contact_where
    assert peak_ft < emu.config.safety_force_cap         # the wrist cap would not have
    # latched: the flange does not go on up, whatever is commanded
    z = s.world_M_ee.translation[2]
    for _ in range(50):
        s = emu.step(Commands(twists={'task': TwistCommand(np.array([0, 0, 0.08, 0, 0, 0.0]),
                                                           'base', emu.t)}))
    assert s.stopped and s.active_channels == ()
    assert s.world_M_ee.translation[2] < z + 2e-3


def test_free_motion_touches_no_arm_link():
    emu = Emulator.from_objects([], config=EmulatorConfig(**QUIET))
    s, _ = lift(emu, 25.0, steps=300)
    assert not s.stopped and emu.peak_arm_contact == 0.0


def test_the_cap_comes_from_the_params_file():
    params = load_emulator_params()
    assert params['arm_contact_cap_N'] == 25.0
    assert emulator_config(params).arm_contact_cap == 25.0
    assert emulator_config({**params, 'arm_contact_cap_N': 7.0}).arm_contact_cap == 7.0
