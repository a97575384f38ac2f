"""SE(3) helpers against pinocchio and plain linear algebra (pinocchio bindings_SE3 style)."""
import numpy as np
import pinocchio as pin
import pytest

from physint_ros.core import se3


@pytest.fixture
def rng():
    return np.random.default_rng(7)


def _random_pose(rng) -> pin.SE3:
    return se3.exp6(rng.normal(size=6))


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
    twist_i = se3.twist_transform(iMj) @ twist_j
    point_j = rng.normal(size=3)
    vel_point_j = twist_j[:3] + np.cross(twist_j[3:], point_j)
    point_i = iMj.act(point_j)
    vel_point_i = twist_i[:3] + np.cross(twist_i[3:], point_i)
    np.testing.assert_allclose(vel_point_i, iMj.rotation @ vel_point_j, atol=1e-12)


def test_wrench_transform_preserves_power(rng):
    """The dual action keeps twist · wrench invariant (reciprocity, 001 eq. 1)."""
    iMj = _random_pose(rng)
    twist_j, wrench_j = rng.normal(size=6), rng.normal(size=6)
    twist_i = se3.twist_transform(iMj) @ twist_j
    wrench_i = se3.wrench_transform(iMj) @ wrench_j
    assert twist_i @ wrench_i == pytest.approx(twist_j @ wrench_j, rel=1e-12)


def test_log_exp_round_trip(rng):
    M = _random_pose(rng)
    assert se3.exp6(se3.log6(M)).isApprox(M, 1e-10)


def test_frame_from_z_is_right_handed_and_keeps_z():
    M = se3.frame_from_z([0, 0, -2], [1, 1, 0])
    R = M.rotation
    np.testing.assert_allclose(R[:, 2], [0, 0, -1])
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    with pytest.raises(ValueError, match='parallel'):
        se3.frame_from_z([0, 0, 1], [0, 0, 5])


def test_frame_dict_round_trip_and_errors(rng):
    M = _random_pose(rng)
    assert se3.frame_from_dict(se3.frame_to_dict(M)).isApprox(M, 1e-12)
    with pytest.raises(ValueError, match='grasp.xyz: expected 3 finite'):
        se3.frame_from_dict({'xyz': [0, 1], 'R': np.eye(3).tolist()}, 'grasp')
