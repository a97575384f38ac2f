"""Online estimation of the physical interaction frames: the grasp link HMG (001 §4.3.3)."""
from physint_ros.core.estimation.grasp_link import GraspLinkEstimator, GraspLinkInputs, \
    GraspLinkState, read_pad

__all__ = ['GraspLinkEstimator', 'GraspLinkInputs', 'GraspLinkState', 'read_pad']
