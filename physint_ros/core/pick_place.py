"""Pick and place (DESIGN.md, Scenarios: pick_place): a request with a goal pose -> the
task-oriented grasp selection of 004 -> a PhysicalInteractionTask.

`plan_pick_place(models, request, ...)` runs the selection for the request's object
(obstacles: every other model of the scene, plus any given) and translates the chosen
candidate with `task_from_selection`:

- grasp: the candidate's posture (preshape = its ideal preshape, `hand_joint_targets` =
  the posture's preshape joints), hand frame EMH of that posture, grasp frame OMG = the
  chosen hand pose in O (`oMh`), HMG* = I, Sc all ones (a lifted object is held on every
  DOF), pre-grasp OMP = G moved back along -Z_G by `pregrasp_offset_m`;
- task: the transport along `joint_path` (the selection's N x 7 arm path: pick, lift,
  transfer, lower, place), to `goal_frame` (world pose of O at the place); T = G, v* = 0,
  f* = 0, Sf = 0 (position-controlled transport), the force cap is the unexpected-contact
  threshold;
- `selection`: the per-candidate breakdown (SelectionResult.to_dict without the path).

A selection without a feasible candidate raises `PickPlaceError` whose message carries
the breakdown; a request without a goal is an error too. Pure: numpy + pinocchio.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import pinocchio as pin

from physint_msgs_py.records import Frame, PhysicalInteractionTask, PRESHAPES, TaskRequest
from physint_ros.core.grasp_selection import GraspCandidate, GraspSelector, Retreat, \
    SelectionResult
from physint_ros.core.grasp_selection.support import consistent_scene, SupportConfig
from physint_ros.core.geometry import part_geometry
from physint_ros.core.object_model import ObjectModel


class PickPlaceError(ValueError):
    """A pick-and-place request that cannot be planned (the message says why)."""


@dataclass(frozen=True)
class PickPlaceParams:
    """Numbers of the pick-and-place task (SI units)."""

    pregrasp_offset_m: float = 0.15        # back along the approach: 000 §V-A has 100 mm;
                                           # the Barrett power preshape's fingertips reach
                                           # ~8 cm past H, so 15 mm more clears a standing part
    contact_force_N: float = 15.0          # unexpected contact during the transport (N)
    torque_cap_Nm: float = 3.0             # ... and torque (N m, at the sensor)
    stiffness: tuple[float, ...] = (500.0, 500.0, 500.0, 20.0, 20.0, 20.0)
    joint_speed: float = 0.5               # rad/s of the fastest joint: the timeout estimate
    timeout_base_s: float = 20.0
    timeout_factor: float = 3.0
    lift_m: float = 0.10                   # Retreat at pick and place (m, world +Z);
                                           # measured: with 0.05 the transfer carries the
                                           # block's bottom ~2 cm over the table and the
                                           # block, creeping ~1 cm down in the soft
                                           # fingertip grip, touches it before the place
    # Measured in the lockstep loop (test_lockstep_pick_place): with the posture's own
    # preshape (cylindrical power prox 0.3 / dist 0.2) the tips of the emulated Barrett
    # land on top of a standing 2.8 cm part ("contact on approach" 11 cm short of the
    # grasp); with the fingers straight (every joint 0: a 3.3 cm gap between f3 and f1/f2)
    # the part slides in and the hand reaches the selected grasp. True: preshape open.
    open_preshape: bool = True
    # The believed scene made consistent before the selection (grasp_selection/support.py):
    # the liftable standing on its support, the support's top through the object's and the
    # goal's bottoms. None: plan on the believed poses as they are.
    support: SupportConfig | None = SupportConfig()
    # The synthesiser returns a sampled set (candidates.py: temperature); on the pick_place
    # scene only the grasps from above are feasible, and a set of 10 without one (2 of the
    # 20 bench-seed-0 trials) is no reason to give up: ask again, this many sets in all.
    candidate_rounds: int = 3


def is_pick_place(request: TaskRequest) -> bool:
    """A pick_place request: action `pick_place`, or `lift` with a goal pose."""
    return request.action == 'pick_place' or (request.action == 'lift' and
                                              request.goal is not None)


def _frame(iMj: pin.SE3) -> Frame:
    """Frame without -0.0 (DESIGN.md: clean output frames)."""
    f = Frame.from_se3(iMj)
    return Frame([v + 0.0 for v in f.xyz], [[v + 0.0 for v in row] for row in f.R])


def selection_breakdown(result: SelectionResult) -> dict:
    """SelectionResult.to_dict without the path (the plan carries it as joint_path)."""
    out = result.to_dict()
    out.pop('path', None)
    return json.loads(json.dumps(out))          # plain JSON values only


def describe_failure(result: SelectionResult) -> str:
    """One line: no feasible candidate, the counts by status and each candidate's."""
    counts = ', '.join(f'{k} {v}' for k, v in result.breakdown().items() if v)
    per = '; '.join(f'{c.candidate.label or "?"}: {c.status}'
                    f'{" (" + c.detail + ")" if c.detail else ""}'
                    for c in result.candidates[:10])
    if not result.candidates:
        return 'grasp selection: no candidate grasps on the object'
    return f'grasp selection: no feasible candidate among {len(result.candidates)} ' \
           f'({counts}): {per}'


def task_from_selection(request: TaskRequest, model: ObjectModel, result: SelectionResult,
                        world_M_goal: pin.SE3, selector: GraspSelector,
                        params: PickPlaceParams = PickPlaceParams(),
                        planned: ObjectModel | None = None, notes: Sequence[str] = ()
                        ) -> PhysicalInteractionTask:
    """The PhysicalInteractionTask of a successful selection (module docstring).
    `model`: the object at its believed pose (the pose the controllers get); `planned`:
    the object as the selection planned on it (the consistent scene's, default `model`):
    the grasp frame is the chosen hand pose of `planned`'s O expressed in `model`'s O, so
    the hand goes where the selection put it."""
    if not result.success:
        raise PickPlaceError(describe_failure(result))
    cand: GraspCandidate = result.grasp
    planned = model if planned is None else planned
    o_M_planned = model.world_M_object().actInv(planned.world_M_object())
    oMg = o_M_planned * cand.oMh                     # G = the chosen hand pose, HMG* = I
    eMh = selector.hand.posture_eMh(cand.posture)
    oMp = oMg * pin.SE3(np.eye(3), np.array([0.0, 0.0, -params.pregrasp_offset_m]))
    path = np.asarray(result.path, dtype=float)
    steps = np.abs(np.diff(path, axis=0)).max(axis=1) if len(path) > 1 else np.zeros(1)
    travel_rad = float(np.sum(steps))
    timeout = params.timeout_base_s + params.timeout_factor * travel_rad / params.joint_speed
    preshape = cand.preshape if cand.preshape in PRESHAPES else \
        (cand.posture if cand.posture in PRESHAPES else 'cylindrical_power')
    part = cand.part or model.root
    world_t = world_M_goal.translation - model.world_M_object().translation
    norm = float(np.linalg.norm(world_t))
    direction_o = model.world_M_object().rotation.T @ (world_t / norm) if norm > 1e-9 \
        else np.array([0.0, 0.0, 1.0])
    eye = _frame(pin.SE3.Identity())
    return PhysicalInteractionTask(
        object=model.name, part=part, part_class='liftable', action='pick_place',
        preshape=preshape, hand=request.hand, hand_posture=cand.posture,
        hand_joint_targets={k: 0.0 if params.open_preshape else float(v)
                            for k, v in result.hand_joint_targets.items()},
        hand_frame=_frame(eMh), grasp_frame=_frame(oMg), HMG_star=eye, Sc=[1] * 6,
        task_frame=_frame(oMg), v_ref=[0.0] * 6, f_ref=[0.0] * 6, Sf=[0] * 6,
        stiffness=[float(v) for v in params.stiffness],
        limits={'force_cap_N': params.contact_force_N, 'torque_cap_Nm': params.torque_cap_Nm,
                'travel': float(norm), 'travel_joint_rad': travel_rad,
                'timeout_s': float(math.ceil(timeout)),
                # the place is as good as the part's pose in the hand: the grasp controller
                # squares and centres it along Y_G by touch (core.control.in_hand)
                'part_extent_y_m': part_geometry(model, part).extent(oMg.rotation[:, 1])},
        pregrasp_offset_m=params.pregrasp_offset_m, pregrasp_frame=_frame(oMp),
        approach='-Z_G', direction=[float(v) + 0.0 for v in direction_o], sense_known=True,
        gap=True, size_class='large', planner='full', task_frame_placement='grasp_frame',
        request_id=request.request_id,
        notes=[f'pick_place: grasp {cand.label or cand.posture} selected among '
               f'{len(result.candidates)} candidates (004) in {result.time_s:.2f} s',
               *notes, 'task = transport along joint_path (T = G, position controlled)'],
        joint_path=[[float(v) for v in q] for q in path],
        goal_frame=_frame(world_M_goal), selection=selection_breakdown(result))


def plan_pick_place(models: Mapping[str, ObjectModel] | Sequence[ObjectModel],
                    request: TaskRequest, selector: GraspSelector, *,
                    rng: np.random.Generator, world_M_object: pin.SE3 | None = None,
                    world_M_base: pin.SE3 | None = None,
                    candidates: Sequence[GraspCandidate] | None = None,
                    obstacles: Sequence[ObjectModel] = (),
                    params: PickPlaceParams = PickPlaceParams()
                    ) -> tuple[PhysicalInteractionTask, SelectionResult]:
    """Select the grasp of `request.object` for placing O at `request.goal` and return the
    plan with the selection. `models`: the scene (the object and its obstacles);
    `world_M_object`: the believed pose of O (default: the model's); `world_M_base`: the
    arm base (default the selector's, world z 0.5). Raises PickPlaceError."""
    if not is_pick_place(request):
        raise PickPlaceError(f'not a pick_place request: action {request.action!r} '
                             f'(expected pick_place, or lift with a goal)')
    if request.goal is None:
        raise PickPlaceError(f'pick_place on {request.object!r} needs a goal (the world '
                             f'pose of the object frame O at the place), got none')
    scene = dict(models) if isinstance(models, Mapping) else {m.name: m for m in models}
    model = scene.get(request.object)
    if model is None:
        raise PickPlaceError(f'unknown object {request.object!r} (known: '
                             f'{", ".join(scene)})')
    if world_M_object is not None:
        root_M = model.part(model.root).parent_M_part
        model = model.with_world_pose(world_M_object * root_M.inverse())
    others = [m for name, m in scene.items() if name != request.object] + list(obstacles)
    world_M_goal = request.goal.to_se3()
    planned, others, notes = model, others, []
    if params.support is not None:
        c = consistent_scene(model, world_M_goal, others, params.support)
        planned, others, notes = c.obj, c.obstacles, c.notes
    retreat = Retreat((0.0, 0.0, 1.0), params.lift_m)

    def select(batch: Sequence[GraspCandidate] | None) -> SelectionResult:
        return selector.select(planned, planned.name, world_M_goal, others, batch, rng=rng,
                               world_M_base=world_M_base, pick_retreat=retreat,
                               place_retreat=retreat)

    result = select(candidates)
    if candidates is None:
        result = _ask_again(result, select, selector, planned, rng, params.candidate_rounds)
    if not result.success:
        raise PickPlaceSelectionError(describe_failure(result), result)
    return task_from_selection(request, model, result, world_M_goal, selector, params,
                               planned, notes), result


def _ask_again(result: SelectionResult, select, selector: GraspSelector, model: ObjectModel,
               rng: np.random.Generator, rounds: int) -> SelectionResult:
    """Up to `rounds` - 1 more candidate sets from the selector's synthesiser while no
    candidate is feasible, each without the grasps already evaluated; a failure carries
    every evaluated candidate."""
    tried = list(result.candidates)
    for _ in range(max(0, rounds - 1)):
        if result.success:
            break
        seen = {c.candidate.label for c in tried}
        batch = [c for c in selector.synthesiser.candidates(
            model, selector.config.n_candidates, rng, model.world_M_object())
            if not c.label or c.label not in seen]
        if not batch:
            break
        result = select(batch)
        tried += result.candidates
    if not result.success:
        result.candidates = tried
    return result


class PickPlaceSelectionError(PickPlaceError):
    """No feasible candidate: `result` carries the per-candidate breakdown."""

    def __init__(self, message: str, result: SelectionResult):
        super().__init__(message)
        self.result = result
