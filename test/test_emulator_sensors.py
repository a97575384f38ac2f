"""Emulator sensors: wrist F/T (raw, sensor frame, hand on sensor), tactile pads, stiffness."""
import numpy as np
import pinocchio as pin
import pytest

from physint_ros.core.kinematics import ArmKinematics, PANDA_READY
from physint_ros.core.object_model import object_model_from_dict
from physint_ros.sim.emulator import Commands, Emulator, EmulatorConfig, GRAVITY, TwistCommand
from physint_ros.sim.scene import DEFAULT_BASE, FINGERS

QUIET = dict(ft_force_noise=0.0, ft_torque_noise=0.0, tactile_noise=0.0)
# Wrist rotated so the hand points sideways: the centre of mass gives a torque.
Q_SIDEWAYS = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 0.2, 0.785])


def _settle(emu, seconds=0.3):
    s = emu.sensors
    for _ in range(int(seconds / emu.control_period)):
        s = emu.step()
    return s


@pytest.mark.parametrize('q0', [PANDA_READY, Q_SIDEWAYS], ids=['down', 'sideways'])
def test_static_hand_reads_its_weight_and_centre_of_mass_torque(q0):
    emu = Emulator.from_objects([], q_arm0=q0, config=EmulatorConfig(**QUIET))
    s = _settle(emu)
    hand = emu.scene.hand
    R_world_ft = emu.site_pose('ft_sensor').rotation
    g_ft = R_world_ft.T @ np.array([0.0, 0.0, -GRAVITY])   # gravity in sensor axes
    weight = hand.mass * GRAVITY
    # the force is the weight, along gravity (hand on sensor)
    assert np.linalg.norm(s.wrench[:3]) == pytest.approx(weight, rel=0.02)
    np.testing.assert_allclose(s.wrench[:3] / weight, g_ft / GRAVITY, atol=0.02)
    # the torque is c x m g for the configured centre of mass
    expected_m = np.cross(hand.center_of_mass, hand.mass * g_ft)
    np.testing.assert_allclose(s.wrench[3:], expected_m, atol=0.02 * weight * 0.085)
    if q0 is Q_SIDEWAYS:
        assert np.linalg.norm(expected_m) > 0.5            # the check is not vacuous
    np.testing.assert_allclose(s.wrench_external, 0.0, atol=0.03 * weight)


@pytest.mark.parametrize('f_world', [[0.0, 0.0, 15.0], [10.0, -5.0, 0.0], [0.0, 8.0, -6.0]])
def test_known_external_force_on_the_palm_is_read_back(f_world):
    """A force at the palm's face centre (ee z = 0.11) is read back within 5 %: force and
    the torque it makes about the sensor origin, in sensor axes."""
    emu = Emulator.from_objects([], config=EmulatorConfig(**QUIET))
    _settle(emu, 0.1)
    palm = emu.scene.body_id('palm')
    f_world = np.asarray(f_world, dtype=float)

    def push(model, data):
        p = emu.site_pose('ee').act(np.array([0.0, 0.0, 0.11]))
        data.xfrc_applied[palm, :3] = f_world
        data.xfrc_applied[palm, 3:] = np.cross(p - data.xipos[palm], f_world)

    emu.before_step.append(push)
    s = _settle(emu, 0.4)
    world_M_ft = emu.site_pose('ft_sensor')
    # the environment pushes the hand with f: the hand pushes the sensor with +f too
    # (quasi-static: the sensor holds the hand against gravity and f)
    f_ft = world_M_ft.rotation.T @ f_world
    p_ft = world_M_ft.actInv(emu.site_pose('ee').act(np.array([0.0, 0.0, 0.11])))
    m_ft = np.cross(p_ft, f_ft)
    measured = s.wrench_external
    assert np.linalg.norm(measured[:3] - f_ft) <= 0.05 * np.linalg.norm(f_ft)
    assert np.linalg.norm(measured[3:] - m_ft) <= 0.05 * max(np.linalg.norm(m_ft), 0.1)


@pytest.mark.parametrize('direction', [[1, 0, 0], [0, 1, 0], [0, 0, 1]])
def test_a_15N_push_moves_the_hand_less_than_5mm(direction):
    emu = Emulator.from_objects([], config=EmulatorConfig(**QUIET))
    _settle(emu, 0.1)
    p0 = emu.body_pose('palm').translation.copy()
    palm = emu.scene.body_id('palm')
    emu.data.xfrc_applied[palm, :3] = 15.0 * np.asarray(direction, dtype=float)
    _settle(emu, 0.5)
    moved = np.linalg.norm(emu.body_pose('palm').translation - p0)
    assert moved < 0.005, f'{moved * 1e3:.2f} mm'


def test_ft_noise_is_seeded_and_of_the_configured_size():
    cfg = EmulatorConfig(ft_force_noise=0.2, ft_torque_noise=0.01, seed=42)
    runs = []
    for _ in range(2):
        emu = Emulator.from_objects([], config=cfg)
        runs.append(np.array([emu.step().wrench for _ in range(400)]))
    np.testing.assert_array_equal(runs[0], runs[1])
    std = runs[0][100:].std(axis=0)
    np.testing.assert_allclose(std[:3], 0.2, rtol=0.25)
    np.testing.assert_allclose(std[3:], 0.01, rtol=0.25)
    other = Emulator.from_objects([], config=EmulatorConfig(ft_force_noise=0.2, seed=43))
    assert not np.array_equal(np.array([other.step().wrench for _ in range(10)]),
                              runs[0][:10])


# --- tactile ---------------------------------------------------------------------------------
def _plate(size_xy, pad_xy=(0.0, 0.0), tilt=(0.0, 0.0), gap=0.002, finger='f3'):
    """A fixed box 10 mm thick facing the pad of `finger` (hand at the ready pose), its
    centre at pad (x, y), `gap` m off the pad, rotated by `tilt` = (about pad X, about pad
    Y) rad."""
    world_M_pad = DEFAULT_BASE * ArmKinematics().fk(PANDA_READY, f'{finger}_pad')
    pad_M_box = pin.SE3(pin.rpy.rpyToMatrix(tilt[0], tilt[1], 0.0),
                        np.array([pad_xy[0], pad_xy[1], gap + 0.005]))
    M = world_M_pad * pad_M_box
    return object_model_from_dict({
        'name': 'plate',
        'pose': {'xyz': M.translation.tolist(),
                 'rpy': pin.rpy.matrixToRpy(M.rotation).tolist()},
        'parts': [{'name': 'plate', 'size': [size_xy[0], size_xy[1], 0.01], 'class': 'fixed'}]})


def _press(plate, force=10.0, finger='f3'):
    """Move the hand along the pad normal until the external force reaches `force` N."""
    emu = Emulator.from_objects([plate], config=EmulatorConfig(**QUIET))
    z_base = emu.site_pose(f'{finger}_pad').rotation[:, 2]     # base = world axes here
    s = emu.sensors
    for _ in range(1500):
        if np.linalg.norm(s.wrench_external[:3]) >= force:
            break
        s = emu.step(Commands(twists={'task': TwistCommand(np.r_[0.01 * z_base, 0, 0, 0],
                                                           'base', emu.t)}))
    else:
        pytest.fail('the pad never touched the plate')
    return emu, _settle(emu, 0.15)


def test_pressed_fingertip_lights_the_taxels_under_the_contact_only():
    pitch = 0.0045
    # a 9 x 9 mm stud centred between rows 1-2 and columns 1-2: its edges fall between taxels
    stud = _plate((2 * pitch, 2 * pitch), pad_xy=(2.0 * pitch, 1.0 * pitch + pitch / 2))
    emu, s = _press(stud)
    image = s.tactile['f3']
    assert image.shape == (8, 5) and image.dtype == np.float32
    lit = image > 0.0
    expected = np.zeros((8, 5), dtype=bool)
    expected[1:3, 0:2] = True          # rows 1-2 (x = 2.5, 1.5 pitch), columns 0-1 (y > 0)
    np.testing.assert_array_equal(lit, expected)
    assert image[lit].min() > 1.0      # kPa
    for other in ('f1', 'f2'):
        assert not s.tactile[other].any()


def test_flat_press_covers_all_quadrants_and_matches_the_normal_force():
    plate = _plate((0.05, 0.04), pad_xy=(0.003, 0.0))
    emu, s = _press(plate)
    image = s.tactile['f3'].astype(float)
    assert (image > 0).all()                                   # all four quadrants
    taxel_area = emu.scene.hand.pad.pitch ** 2                 # m^2
    force_from_pad = image.sum() * 1e3 * taxel_area            # N
    normal = abs(s.wrench_external[:3] @ (emu.site_pose('ft_sensor').rotation.T
                                          @ emu.site_pose('f3_pad').rotation[:, 2]))
    assert force_from_pad == pytest.approx(normal, rel=0.25)


@pytest.mark.parametrize('axis, sign', [('y', +1), ('y', -1), ('x', +1), ('x', -1)])
def test_tilted_pad_shifts_the_pressure_toward_one_half(axis, sign):
    """002 §V-B quadrant rule: upper vs lower half = rotation about the pad Y axis,
    left vs right half = rotation about X. Pressed with 5 N: since the proximal joints may
    open outward (to -0.6 rad, for the lift postures) the finger's servo (kp 200 N m/rad)
    gives about 5 mrad about the pad Y axis under a 10 N press at the pad, which a 12 mrad
    tilt of the plate must not drown (at 0 rad the joint stop used to hold the finger)."""
    angle = sign * 0.012
    tilt = (0.0, angle) if axis == 'y' else (angle, 0.0)
    emu, s = _press(_plate((0.05, 0.04), pad_xy=(0.003, 0.0), tilt=tilt), force=5.0)
    image = s.tactile['f3'].astype(float)
    upper, lower = image[:4].sum(), image[4:].sum()
    left, right = image[:, :2].sum(), image[:, 3:].sum()
    if axis == 'y':     # +rotation about Y brings the x > 0 (upper, tip) side closer
        assert (upper > 1.5 * lower) if sign > 0 else (lower > 1.5 * upper)
    else:               # +rotation about X brings the y < 0 (right) side closer
        assert (right > 1.5 * left) if sign > 0 else (left > 1.5 * right)


def test_tactile_reads_every_finger():
    for finger in FINGERS:
        plate = _plate((0.05, 0.04), pad_xy=(0.003, 0.0), finger=finger)
        _, s = _press(plate, force=5.0, finger=finger)
        assert s.tactile[finger].max() > 1.0
        assert all(not s.tactile[f].any() for f in FINGERS if f != finger)


def test_pressing_15N_on_a_wall_moves_the_hand_less_than_5mm():
    """Arm servo + contact compliance: with 15 N on the palm face against a fixed wall, the
    flange is within 5 mm of where the joint servo references put it."""
    from physint_ros.core.object_model import object_model_from_dict as model
    wall = model({'name': 'wall', 'pose': {'xyz': [0.307, 0.0, 0.916]},  # 7 mm under the hand
                  'parts': [{'name': 'wall', 'size': [0.4, 0.4, 0.1], 'class': 'fixed'}]})
    folded = {f'{f}_{j}': v for f in ('f1', 'f2', 'f3') for j, v in (('prox', 2.44),
                                                                      ('dist', 0.84))}
    emu = Emulator.from_objects([wall], hand0=folded, config=EmulatorConfig(**QUIET))
    s = emu.sensors
    for _ in range(3000):
        if np.linalg.norm(s.wrench_external[:3]) >= 15.0:
            break
        s = emu.step(Commands(twists={'task': TwistCommand([0, 0, -0.003, 0, 0, 0], 'base',
                                                           emu.t)}))
    s = _settle(emu, 0.3)
    assert 13.0 < np.linalg.norm(s.wrench_external[:3]) < 25.0
    commanded = DEFAULT_BASE * ArmKinematics().fk(s.arm_q_command)
    moved = np.linalg.norm(commanded.translation - s.world_M_ee.translation)
    assert moved < 0.005, f'{moved * 1e3:.2f} mm'
    depth = max((-c.dist for c in emu.data.contact[:emu.data.ncon]), default=0.0)
    assert depth < 0.005


def test_one_six_vector_draw_is_the_two_three_vector_noise_draws():
    # Emulator._read draws the F/T noise as 0 + std * standard_normal(6): the numbers of
    # normal(0, force_std, 3) then normal(0, torque_std, 3) from the same generator
    scale = np.array(3 * [0.05] + 3 * [0.002])
    a, b = np.random.default_rng(11), np.random.default_rng(11)
    for _ in range(2000):
        two = np.concatenate([a.normal(0.0, 0.05, 3), a.normal(0.0, 0.002, 3)])
        one = 0.0 + b.standard_normal(6) * scale
        assert np.array_equal(two, one) and np.array_equal(np.signbit(two), np.signbit(one))
    assert a.normal() == b.normal()
