"""F/T conditioning: hand-weight compensation, tare, low-pass (physint_ros.core.control.ft)."""
import numpy as np
import pinocchio as pin
import pytest
import yaml

from physint_ros.core.control.ft import FTConditioner

MASS = 1.2
COM = np.array([0.01, -0.005, 0.085])
G = np.array([0.0, 0.0, -9.81])


def raw_reading(world_R_sensor, external=np.zeros(6), bias=np.zeros(6)):
    """Slow, obvious model of the raw sensor: hand weight + external load + bias."""
    f_grav = MASS * world_R_sensor.T @ G
    return np.concatenate([f_grav, np.cross(COM, f_grav)]) + external + bias


def orientations(n=8, seed=3):
    rng = np.random.default_rng(seed)
    return [np.eye(3)] + [pin.exp3(rng.normal(size=3)) for _ in range(n)]


def test_hanging_hand_reads_zero_in_any_orientation():
    ft = FTConditioner(MASS, COM, cutoff_hz=0.0)
    for R in orientations():
        np.testing.assert_allclose(ft.step(raw_reading(R), R, 0.0), 0.0, atol=1e-12)


def test_raw_of_hanging_hand_points_along_gravity():
    ft = FTConditioner(MASS, COM)
    R = pin.exp3(np.array([0.3, -0.2, 0.1]))
    w = ft.gravity_wrench(R)
    np.testing.assert_allclose(R @ w[:3], MASS * G, atol=1e-12)


def test_external_wrench_is_recovered_with_its_sign():
    """Environment pushes the hand up (+Z world): the compensated force is +Z in world."""
    ft = FTConditioner(MASS, COM, cutoff_hz=0.0)
    R = pin.exp3(np.array([np.pi, 0.0, 0.0]))     # sensor Z pointing down
    f_env_world = np.array([0.0, 0.0, 5.0])
    f_env_s = R.T @ f_env_world
    external = np.concatenate([f_env_s, np.array([0.1, -0.2, 0.05])])
    out = ft.step(raw_reading(R, external), R, 0.0)
    np.testing.assert_allclose(out, external, atol=1e-12)
    np.testing.assert_allclose(R @ out[:3], f_env_world, atol=1e-12)


def test_tare_removes_bias_and_outputs_zero_meanwhile():
    bias = np.array([0.7, -0.3, 1.1, 0.02, -0.01, 0.03])
    ft = FTConditioner(MASS, COM, cutoff_hz=0.0)
    R = orientations()[2]
    ft.tare(samples=10)
    for k in range(10):
        assert ft.taring
        np.testing.assert_array_equal(ft.step(raw_reading(R, bias=bias), R, k * 1e-3), 0.0)
    assert not ft.taring
    np.testing.assert_allclose(ft.bias, bias, atol=1e-12)
    R2 = orientations()[5]
    np.testing.assert_allclose(ft.step(raw_reading(R2, bias=bias), R2, 0.02), 0.0, atol=1e-12)


def test_low_pass_first_order_step_response():
    fc = 20.0
    tau = 1.0 / (2 * np.pi * fc)
    ft = FTConditioner(MASS, COM, cutoff_hz=fc)
    R = np.eye(3)
    dt = 1e-4
    ft.step(raw_reading(R), R, 0.0)
    ext = np.array([0.0, 0.0, 10.0, 0, 0, 0])
    t, out = 0.0, None
    while t < tau - 1e-9:
        t += dt
        out = ft.step(raw_reading(R, ext), R, t)
    assert out[2] == pytest.approx(10.0 * (1 - np.exp(-1)), rel=0.02)
    np.testing.assert_allclose(ft.last_unfiltered, ext, atol=1e-12)


def test_from_hand_config(config_dir):
    cfg = yaml.safe_load((config_dir / 'hands' / 'barrett.yaml').read_text())
    ft = FTConditioner.from_hand_config(cfg, cutoff_hz=50.0)
    assert ft.mass == pytest.approx(cfg['mass'])
    np.testing.assert_allclose(ft.com_sensor, cfg['center_of_mass'])
    assert ft.cutoff_hz == 50.0
    with pytest.raises(ValueError, match='mass'):
        FTConditioner.from_hand_config({'center_of_mass': [0, 0, 0]})


def test_bad_inputs_are_rejected():
    with pytest.raises(ValueError, match='mass'):
        FTConditioner(-1.0, COM)
    ft = FTConditioner(MASS, COM)
    with pytest.raises(ValueError, match='6 finite'):
        ft.step(np.zeros(5), np.eye(3), 0.0)
