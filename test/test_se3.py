"""The SE(3) conventions of DESIGN.md on pinocchio, against plain linear algebra (pinocchio
bindings_SE3 style): rpy order, composition, iWj = iMj.action for twists and its dual for
wrenches, log6 / exp6."""
import numpy as np
import pinocchio as pin
import pytest

from physint_ros.core import se3


@pytest.fixture
def rng():
    return np.random.default_rng(7)


def _random_pose(rng) -> pin.SE3:
    return pin.exp6(pin.Motion(rng.normal(size=6)))


def test_rpy_matches_rz_ry_rx(rng):
    r, p, y = rng.uniform(-np.pi, np.pi, 3)
    Rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    Ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    Rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    M = se3.se3_from_xyz_rpy([1, 2, 3], [r, p, y])
    np.testing.assert_allclose(M.rotation, Rz @ Ry @ Rx, atol=1e-12)


def test_composition_and_inverse_match_homogeneous_matrices(rng):
    aMb, bMc = _random_pose(rng), _random_pose(rng)
    np.testing.assert_allclose((aMb * bMc).homogeneous, aMb.homogeneous @ bMc.homogeneous,
                               atol=1e-12)
    np.testing.assert_allclose(aMb.inverse().homogeneous, np.linalg.inv(aMb.homogeneous),
                               atol=1e-12)


def test_twist_transform_gives_the_velocity_of_points(rng):
    """iWj moves a twist from j to i: the velocity of any point agrees in both frames."""
    iMj = _random_pose(rng)
    twist_j = rng.normal(size=6)
    twist_i = iMj.action @ twist_j
    point_j = rng.normal(size=3)
    vel_point_j = twist_j[:3] + np.cross(twist_j[3:], point_j)
    point_i = iMj.act(point_j)
    vel_point_i = twist_i[:3] + np.cross(twist_i[3:], point_i)
    np.testing.assert_allclose(vel_point_i, iMj.rotation @ vel_point_j, atol=1e-12)


def test_wrench_transform_preserves_power(rng):
    """The dual action keeps twist · wrench invariant (reciprocity, 001 eq. 1)."""
    iMj = _random_pose(rng)
    twist_j, wrench_j = rng.normal(size=6), rng.normal(size=6)
    twist_i = iMj.action @ twist_j
    wrench_i = iMj.dualAction @ wrench_j
    assert twist_i @ wrench_i == pytest.approx(twist_j @ wrench_j, rel=1e-12)


def test_log_exp_round_trip(rng):
    M = _random_pose(rng)
    assert pin.exp6(pin.log6(M)).isApprox(M, 1e-10)
