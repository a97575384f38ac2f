"""Task-oriented grasp selection (004): end-state comfort and confidence among candidates.

    from physint_ros.core.grasp_selection import select_grasp
    result = select_grasp(objects, 'gs_tee_object', world_M_goal, obstacles,
                          rng=np.random.default_rng(0))
    result.grasp.oMh, result.grasp.posture, result.hand_joint_targets, result.path

Modules: `candidates` (GraspCandidate, the box-model synthesiser), `hand_geometry` (hand
boxes), `collision` (pinocchio/coal scene, clearance cost eq. 6-7), `comfort` (IK and the
null-space search eq. 8-9), `path` (RRT-Connect + cost-aware shortcutting), `select`
(the two-step selection of 004 Fig. 3).
"""
from physint_ros.core.grasp_selection.candidates import BoxGraspGenerator, GraspCandidate, \
    GraspSynthesiser, top_candidate
from physint_ros.core.grasp_selection.collision import Obstacle, SafetyRadii
from physint_ros.core.grasp_selection.select import CandidateResult, GraspSelector, Retreat, \
    select_grasp, SelectionConfig, SelectionResult

__all__ = ['BoxGraspGenerator', 'CandidateResult', 'GraspCandidate', 'GraspSelector',
           'GraspSynthesiser', 'Obstacle', 'Retreat', 'SafetyRadii', 'select_grasp',
           'SelectionConfig', 'SelectionResult', 'top_candidate']
