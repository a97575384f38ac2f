"""The structured records of the physint topics (DESIGN.md, Topics and Planner contract).

Frames are `Frame` values {"xyz": [3], "R": [3x3 rows]}; twists [v; w], wrenches [f; m];
selection matrices are their 6-entry diagonals of 0/1.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np

from physint_msgs_py.strict import check_choice, check_len, Record, RecordError

PRESHAPES = ('hook_power', 'hook_precision', 'cylindrical_power', 'cylindrical_precision',
             'one_finger_frontal', 'one_finger_precision', 'pinch', 'lateral')
HANDS = ('ideal', 'barrett', 'parallel_jaw')
TASK_FRAME_PLACEMENTS = ('grasp_frame', 'joint_axis')
PHASES = ('idle', 'reaching', 'grasping', 'interacting', 'done', 'failed')
SENSOR_SETS = ('ft', 'ft_tactile')
ARM_JOINTS = 7                 # joint_path rows: panda_joint1 ... panda_joint7 (rad)


def _check_selection(values: list, where: str) -> None:
    check_len(values, 6, where)
    if any(v not in (0, 1) for v in values):
        raise RecordError(f'{where}: entries must be 0 or 1, got {values}')


@dataclass
class Frame(Record):
    """Pose of a frame: origin `xyz` (m) and rotation `R` (rows) in the named parent."""

    VERSION = None
    xyz: list[float]
    R: list[list[float]]

    def validate(self, where: str) -> None:
        check_len(self.xyz, 3, f'{where}.xyz')
        R = np.asarray(self.R, dtype=float)
        if R.shape != (3, 3) or not np.allclose(R @ R.T, np.eye(3), atol=1e-6) \
                or np.linalg.det(R) < 0:
            raise RecordError(f'{where}.R: expected a 3x3 rotation matrix, got {self.R}')

    @classmethod
    def from_se3(cls, M) -> 'Frame':
        return cls([float(v) for v in M.translation],
                   [[float(v) for v in row] for row in M.rotation])

    def to_se3(self):
        import pinocchio as pin
        return pin.SE3(np.asarray(self.R, dtype=float), np.asarray(self.xyz, dtype=float))


@dataclass
class ObjectModels(Record):
    """`objects/models`: every object model the server loaded, each the YAML mapping of
    DESIGN.md (Object model) with its world pose, validated again by the receiver."""

    models: list[dict[str, Any]]
    source_files: list[str] = field(default_factory=list)


@dataclass
class TaskRequest(Record):
    """`task_request`: an object action on a part (001 Table 1), or a hand-written task.

    `request_id` names the request for its whole life (core/requests.py): sent again with
    the same id it is the same request (planned once, executed once, never restarted); a
    new id preempts the running task (its status: failed, "preempted by <new id>"); an id
    heard before that is no longer current is stale and ignored; `task_cancel` stops it.
    An empty id is not idempotent (every request without an id is a new one). The topic
    is reliable and transient-local (QOS_REQUEST): a request sent before the planner
    matched is still delivered.
    """

    object: str
    part: str
    action: str
    direction: Optional[list[float]] = None     # unit vector in O: the sense is then known
    sense: Optional[str] = None                 # '+' or '-' of the part's (ancestor's) joint
    sense_unknown: bool = False
    hand: str = 'barrett'
    task_frame: str = 'grasp_frame'
    request_id: str = ''
    goal: Optional[Frame] = None                # pick_place: world pose of O at the place
    travel: Optional[float] = None              # planned joint travel (rad or m), capped by
    #                                             the joint range (None: the whole range)
    release: bool = False                       # when done, open the hand and back off (a
    #                                             step of an object task another follows)

    def validate(self, where: str) -> None:
        if self.direction is not None:
            check_len(self.direction, 3, f'{where}.direction')
            if float(np.linalg.norm(self.direction)) < 1e-9:
                raise RecordError(f'{where}.direction: must be non-zero')
        if self.sense is not None:
            check_choice(self.sense, ('+', '-'), f'{where}.sense')
        check_choice(self.hand, HANDS, f'{where}.hand')
        check_choice(self.task_frame, TASK_FRAME_PLACEMENTS, f'{where}.task_frame')
        if self.travel is not None and not self.travel > 0:
            raise RecordError(f'{where}.travel: must be > 0 (rad or m), got {self.travel!r}')


@dataclass
class TaskCancel(Record):
    """`task_cancel`: stop the request `request_id` (never empty). The controllers hold
    still (zero twists), keep the finger targets (the hand opens nothing) and report
    `failed` with the reason "cancelled" (plus this record's `reason`, if any) under that
    request id; the planner answers `failed` "cancelled" on `planner/status`. Cancelling a
    finished request does nothing; a cancel that arrives before its request makes the
    request be ignored. Reliable, transient-local (QOS_REQUEST), like `task_request`."""

    request_id: str
    reason: str = ''                   # why, appended to the statuses' "cancelled"

    def validate(self, where: str) -> None:
        if not self.request_id:
            raise RecordError(f'{where}.request_id: a cancel names a request id, got an '
                              f'empty one')


@dataclass
class PhysicalInteractionTask(Record):
    """`plan`: grasp {P, H, G, HMG*, Sc} (001 eq. 2) + task {T, v*, f*, Sf} (eq. 3).

    Frames: `grasp_frame` = OMG and `task_frame` = OMT in the object frame O (root part,
    joints at zero); `hand_frame` = EMH in the flange frame; `pregrasp_frame` = OMP, the
    pose the hand frame reaches first (G moved back along the chosen approach side).
    """

    object: str
    part: str
    part_class: str = field(metadata={'json': 'class'})
    action: str
    preshape: str                      # ideal preshape (snake_case)
    hand: str
    hand_posture: str                  # adapted posture name of that hand
    hand_joint_targets: dict[str, float]
    hand_frame: Frame                  # EMH
    grasp_frame: Frame                 # OMG
    HMG_star: Frame                    # desired grasp link (identity for the planner)
    Sc: list[int]
    task_frame: Frame                  # OMT
    v_ref: list[float]                 # v* in T: [v; w] (m/s, rad/s)
    f_ref: list[float]                 # f* in T: [f; m] (N, N·m)
    Sf: list[int]
    stiffness: list[float]             # diagonal of K in eq. 5-6 (N/m, N·m/rad)
    limits: dict[str, float]           # force_cap_N, travel (m or rad), timeout_s, ...
    pregrasp_offset_m: float
    pregrasp_frame: Frame              # OMP
    approach: str                      # which side the pre-grasp is on, e.g. "-Z_G"
    direction: list[float]             # task direction in O (unit)
    sense_known: bool
    gap: bool
    size_class: str
    planner: str = 'full'              # 'full' (001 §5) or 'barrett4' (000 §IV-B)
    task_frame_placement: str = 'grasp_frame'
    request_id: str = ''
    notes: list[str] = field(default_factory=list)
    # pick_place (004): the selected grasp's arm joint path (rad; pick, lift, transfer,
    # lower, place; one list of ARM_JOINTS values per waypoint), the world pose of O at
    # the place, and the selection's per-candidate breakdown (SelectionResult.to_dict
    # without the path). Empty / None for every other action.
    joint_path: list[list[float]] = field(default_factory=list)
    goal_frame: Optional[Frame] = None
    selection: dict[str, Any] = field(default_factory=dict)
    # Whole-task feasibility (core.feasibility): the collision-checked arm joint path from
    # the start configuration to the approved pre-grasp configuration (rad; the grasp
    # controller reaches along it), and the check's summary (configurations at the
    # pre-grasp, the grasp and the task samples, margins). Empty when not checked.
    reach_path: list[list[float]] = field(default_factory=list)
    feasibility: dict[str, Any] = field(default_factory=dict)

    def validate(self, where: str) -> None:
        check_choice(self.preshape, PRESHAPES, f'{where}.preshape')
        for i, q in enumerate(self.joint_path):
            check_len(q, ARM_JOINTS, f'{where}.joint_path[{i}]')
        for i, q in enumerate(self.reach_path):
            check_len(q, ARM_JOINTS, f'{where}.reach_path[{i}]')
        check_choice(self.hand, HANDS, f'{where}.hand')
        check_choice(self.task_frame_placement, TASK_FRAME_PLACEMENTS,
                     f'{where}.task_frame_placement')
        for name in ('Sc', 'Sf'):
            _check_selection(getattr(self, name), f'{where}.{name}')
        for name in ('v_ref', 'f_ref', 'stiffness'):
            check_len(getattr(self, name), 6, f'{where}.{name}')
        check_len(self.direction, 3, f'{where}.direction')
        if self.pregrasp_offset_m < 0:
            raise RecordError(f'{where}.pregrasp_offset_m: must be >= 0')


@dataclass
class GraspLinkEstimate(Record):
    """The estimated grasp link HMG with a quality figure in [0, 1] and what fed it."""

    HMG: Frame
    quality: float
    sources: list[str]                 # e.g. ["tactile", "ft_torque", "trajectory"]
    contact: str = 'none'              # tactile state: none, partial, aligned, ...
    stamp: float = 0.0


@dataclass
class TaskStatus(Record):
    """`task/status` (and `grasp/status`, `planner/status`): a phase of PHASES and why it
    is there, for the request `request_id`. A task stopped by a cancel is `failed` with a
    reason starting "cancelled"; one replaced by a newer request is `failed` with
    "preempted by <new id>"; the planner answers an ignored stale request with `failed`
    "stale request ..." under the stale id."""

    phase: str
    reason: str = ''
    request_id: str = ''
    stamp: float = 0.0
    travel: float = 0.0                # progress along the task (m or rad, estimated)

    def validate(self, where: str) -> None:
        check_choice(self.phase, PHASES, f'{where}.phase')
