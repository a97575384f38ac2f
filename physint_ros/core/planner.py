"""The physical-interaction planner (001 §5.3–5.4; 000 §IV-B; DESIGN.md, Planner contract).

`plan(model, request)` turns an object action on a part (001 Table 1) into a
`PhysicalInteractionTask`: the grasp {P, H, G, HMG* = I, Sc} of 001 eq. 2 and the task
{T, v*, f*, Sf} of eq. 3, with limits and a pre-grasp. Every frame is in the object frame O
(the root part, joints at zero) except EMH (flange frame). Steps:

1. Class of the part (declared, else classify.py) and its allowed actions (Table 1). A
   turn on a fixed handle rigidly attached below a revolute joint (a lever fixed to its
   latch body) plans it as a door handle (a knob when compact) on that joint (DESIGN.md:
   an action on a rigidly attached part moves the nearest moving joint above it).
2. Task direction t in O, in DESIGN.md's order: the request's `direction` (sense known);
   its `sense` ('+'/'-' of the coordinate of the DOF joint: the part's own for turn, move
   and button push, the latch's for a rigid lever's turn, the nearest jointed ancestor
   for handle push); the joint itself (sense
   known when joint zero sits at one end of its range). `sense_unknown` keeps the axis
   only. A revolute DOF becomes a translational t by 000 §IV-B (geometry.py). Fallbacks:
   a button is pressed into its parent face; a door handle push without any jointed
   ancestor goes along the parent face normal, sense unknown; lift goes along world +Z.
3. Gap, size class and direction relation (geometry.py), preshape from Table 2.
4. Grasp frame OMG (001 §5.4.1): origin at the box centre for prehensile preshapes, at the
   centre of the box face whose outward normal is most opposed to t for hook / one-finger
   preshapes. Z_G = approach direction: t for non-prehensile grasps (and for a button
   push); for other prehensile grasps toward the parent (minus the support-face normal),
   or world-down for a part without a parent. Axis rule, so that HMG* = I: Y_G is the box
   axis of largest extent among those at least 30° away from Z_G, projected
   perpendicular to Z_G (a handle's long axis: what power grasps may rotate about and what
   a hook curls around); X_G = Y_G × Z_G, its sign chosen so that X_G points toward the
   parent face (the hook fingers wrap the far side), else up in the world, else along
   the box axis taken for Y_G (Y_G = +that axis).
5. Sc from the preshape kind (power: wy free; precision: wx; one-finger: wz).
6. Task frame OMT: `grasp_frame` (T = G; v* in G), or `joint_axis`: origin at the foot of
   the perpendicular from G's origin to the DOF joint axis, Z_T = the joint axis in the task
   sense (so v* is +wz for a revolute joint, +vz for a prismatic one), X_T toward G's
   origin (revolute; X_G projected when G is on the axis, and for prismatic joints).
7. v* (velocity references; 0 on every other axis), or for button push f* = +F along Z_T
   with Sf = [0,0,1,0,0,0]; stiffness K; limits (force cap 15 N as 000 §VI, torque cap,
   travel in T's units from the joint range, joint travel, timeout).
8. Pre-grasp OMP: G moved `pregrasp_offset_m` (0.10 m, 000 §V-A) back along −Z_G. When
   that segment enters another box of the object (a hook behind a pull handle), the
   pre-grasp goes to a free side of G instead: one of ±X_G, ±Y_G whose segment enters no
   other box and which clears the grasped box (the pre-grasp is out of its shadow),
   preferring the side most upward in the world (then the order +X, −X, +Y, −Y). The side
   is recorded in `approach` and `notes`; no free side at all is a PlanningError.

`planner='barrett4'` runs 000 §IV-B instead (four Barrett preshapes, three cases) for
turn / push / move; both agree on the door handle (hook power, G on the middle of the
handle's upper face, Z_G down).
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
import os

import numpy as np

from physint_msgs_py.records import Frame, PhysicalInteractionTask, TaskRequest
from physint_ros.core import geometry as geo
from physint_ros.core.classify import classify
from physint_ros.core.hands import GraspFit, GraspInfeasible, HandAdaptor, Posture, load_hand
from physint_ros.core.object_model import ObjectModel
from physint_ros.core.preshapes import IDEAL_PRESHAPES

# 001 Table 1: object class -> object actions.
ACTIONS: dict[str, tuple[str, ...]] = {
    'door_handle': ('turn', 'push'),
    'fixed_handle': ('push',),
    'button': ('push',),
    'knob': ('turn',),
    'slider': ('move',),
    'liftable': ('lift',),
    'door': (),
    'fixed': (),
}
ALL_ACTIONS = ('turn', 'push', 'move', 'lift')
OBJECT_ACTIONS = ('open', 'close')     # DESIGN.md, Object tasks: on a moving part (door,
#                                        drawer, lid), resolved to a push on its handle
PLANNERS = ('full', 'barrett4')
_IDENTITY = Frame([0.0, 0.0, 0.0], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
_SIDES = (('+X_G', 0, 1.0), ('-X_G', 0, -1.0), ('+Y_G', 1, 1.0), ('-Y_G', 1, -1.0))
TIP_CLEARANCE_M = 0.003        # a side-pushing fingertip off the parent face (m)
PARENT_FACE_PROBE_M = 0.06     # how far past the believed parent face it is felt for (m):
#                                2 cm of translation and 5 degrees at 0.4 m from O
PATCH_CLEARANCE_M = 0.03       # a pushing palm off the parent face: the believed pose is
#                                2-5 cm off at a handle (±5° about O, ±2 cm); the palm
#                                centred on the door handle was 5 mm off the door (m)


class PlanningError(ValueError):
    """A request the planner cannot serve; the message names object, part and action."""


@dataclass(frozen=True)
class PlannerParams:
    """Numbers the papers set by hand (001 §6.1: "manually set"); SI units."""

    linear_speed: float = 0.03             # m/s, v* along a translational task DOF
    angular_speed: float = 0.3             # rad/s, v* about a rotational task DOF
    lift_speed: float = 0.05               # m/s
    force_cap_N: float = 15.0              # 000 §VI: 15 N for the Barrett hand
    torque_cap_Nm: float = 1.5             # cap on torques about the task axes
    button_force_N: float = 5.0            # f* of button push, along +Z_T
    twist_press_force_N: float = 6.0       # f* along Z_G of a turn by a face contact: the
    #                                        normal force friction turns the part with
    side_press_force_N: float = 2.0        # f* along X_G of a fingertip side push onto the
    #                                        parent face (keeps the finger on a low part)
    pregrasp_offset_m: float = 0.10        # 000 §V-A: 100 mm back along the approach
    stiffness: tuple[float, ...] = (500.0, 500.0, 500.0, 20.0, 20.0, 20.0)  # K of eq. 5-6
    lift_height_m: float = 0.10
    default_travel_m: float = 0.30         # a prismatic DOF without a range
    default_travel_rad: float = math.pi / 2  # a revolute DOF without a range
    timeout_base_s: float = 10.0
    timeout_factor: float = 3.0            # timeout = base + factor * travel / speed


DEFAULT_PARAMS = PlannerParams()


@dataclass
class _Task:
    """The resolved task DOF (internal)."""

    t: np.ndarray                 # translational task direction in O (or rotation axis)
    sense_known: bool
    dof: str | None = None        # part carrying the DOF joint
    dof_type: str | None = None   # 'revolute' | 'prismatic'
    sign: float = 1.0             # task sense relative to the joint coordinate
    joint_sense: bool = False     # is `sign` known (the task moves the joint one way)?
    requested: bool = False       # t came from the request's direction
    rotation: bool = False        # the task DOF itself is a rotation (knob turn)
    notes: list[str] = field(default_factory=list)
    tips_at_face: bool = False    # the fingertips end at the parent face (a pinch there)


def allowed_actions(part_class: str) -> tuple[str, ...]:
    """Object actions of a class (001 Table 1)."""
    return ACTIONS[part_class]


def plan(model: ObjectModel, request: TaskRequest, hands_dir: str | os.PathLike | None = None,
         *, planner: str = 'full', params: PlannerParams = DEFAULT_PARAMS,
         posture: str | None = None) -> PhysicalInteractionTask:
    """Plan the physical interaction task of `request` on `model` (001 §5.4).

    `posture`: the hand posture to adapt the preshape to (one of the hand's alternatives
    for it, `plan_alternatives`); None: the first that fits.
    Raises PlanningError (a ValueError) for an unknown part or action, an action the part's
    class does not allow, or a task the geometry cannot support; HandConfigError for a bad
    hand; RecordError for an invalid request.
    """
    request.validate('TaskRequest')
    if request.action in OBJECT_ACTIONS:
        request, note = resolve_object_action(model, request, hands_dir)
        task = plan(model, request, hands_dir, planner=planner, params=params,
                    posture=posture)
        task.notes.append(note)
        return task
    where = f'{model.name}/{request.part}: action {request.action!r}'
    if planner not in PLANNERS:
        raise PlanningError(f'{where}: unknown planner {planner!r} '
                            f'(known: {", ".join(PLANNERS)})')
    if request.object and request.object != model.name:
        raise PlanningError(f'{where}: the request is for object {request.object!r} but the '
                            f'model is {model.name!r}')
    if request.part not in model:
        raise PlanningError(f'{model.name}: no part {request.part!r} for action '
                            f'{request.action!r} (parts: {", ".join(model.part_names)})')
    hand = load_hand(request.hand, hands_dir)
    cls = _class_for_action(model, request, classify(model, request.part, hand.thresholds),
                            hand)
    _check_action(model, request, cls, hand, where)
    if request.sense is not None and request.sense_unknown:
        raise PlanningError(f'{where}: sense {request.sense!r} and sense_unknown contradict '
                            f'each other; give one of them')
    if planner == 'barrett4':
        return _plan_barrett4(model, request, cls, hand, params, where, posture)
    return _plan_full(model, request, cls, hand, params, where, posture)


def plan_alternatives(model: ObjectModel, request: TaskRequest,
                      hands_dir: str | os.PathLike | None = None, *, planner: str = 'full',
                      params: PlannerParams = DEFAULT_PARAMS) -> list[PhysicalInteractionTask]:
    """The plan of `request` with each hand posture that fits the grasp, in the hand
    adaptor's preference order (the first is `plan`'s). Which of them the arm can carry
    out is for the whole-task check to say (core.feasibility.FeasibilityChecker.choose).
    Raises what `plan` raises when no posture fits."""
    if request.action in OBJECT_ACTIONS:
        request.validate('TaskRequest')
        request, note = resolve_object_action(model, request, hands_dir)
        out = plan_alternatives(model, request, hands_dir, planner=planner, params=params)
        for task in out:
            task.notes.append(note)
        return out
    first = plan(model, request, hands_dir, planner=planner, params=params)
    hand = load_hand(request.hand, hands_dir)
    out = [first]
    for name in hand.posture_names(first.preshape, request.action):
        if name == first.hand_posture:
            continue
        try:
            out.append(plan(model, request, hands_dir, planner=planner, params=params,
                            posture=name))
        except PlanningError:
            continue                     # this posture does not fit the grasp
    return out


def resolve_object_action(model: ObjectModel, request: TaskRequest,
                          hands_dir: str | os.PathLike | None = None
                          ) -> tuple[TaskRequest, str]:
    """`open` / `close` on a moving part as the push on its handle that does it (DESIGN.md,
    Object tasks; 001 §5.3), and a note saying how it was resolved.

    The moving part is the requested one, or the nearest part above it with a moving joint
    (an action on a rigidly attached part moves that joint). The part to grasp is the
    requested part when it is a handle, else the handle among the moving part's children
    farthest from a revolute joint's axis (the longest lever; the first one for a
    prismatic joint). The sense, `open` (`close` is the other one):
    - prismatic along the normal of the parent face the part stands on (a drawer): out of
      the parent, the side that carries its handle, read from the boxes, so a drawer at
      rest in the middle of its range still opens outward;
    - otherwise (a hinged or a sliding door, whose opening side the boxes cannot tell):
      away from the closed stop, the end of the range at the rest value 0; with 0 inside
      the range the sense is left unknown (`sense_unknown`) for the compliant task.
    An explicit `sense` or `direction` in the request wins. PlanningError when there is
    no moving part or no handle."""
    where = f'{model.name}/{request.part}: action {request.action!r}'
    if request.part not in model:
        raise PlanningError(f'{model.name}: no part {request.part!r} for action '
                            f'{request.action!r} (parts: {", ".join(model.part_names)})')
    thresholds = load_hand(request.hand, hands_dir).thresholds
    handles = ('door_handle', 'fixed_handle')
    cls = classify(model, request.part, thresholds)
    part = model.part(request.part)
    # a door handle turns on its own joint: what it opens is the part above it
    above = part.parent if cls == 'door_handle' else request.part
    moving = None if above is None else model.jointed_ancestor(above)
    if moving is None:
        raise PlanningError(f'{where}: neither {above or request.part!r} nor any part above '
                            f'it has a moving joint: there is nothing to {request.action}')
    point, axis = geo.joint_axis(model, moving.name)
    if cls in handles and request.part != moving.name:
        grasp = request.part
    else:
        found = [c.name for c in model.children(moving.name)
                 if classify(model, c.name, thresholds) in handles]
        if not found:
            kids = ', '.join(f'{c.name} ({classify(model, c.name, thresholds)})'
                             for c in model.children(moving.name)) or 'none'
            raise PlanningError(f'{where}: {moving.name!r} has no handle to grasp (its '
                                f'children: {kids}); give an action on a part instead')
        if moving.joint.type == 'revolute':
            def lever(name: str) -> float:
                d = geo.part_geometry(model, name).center - point
                return float(np.linalg.norm(d - (d @ axis) * axis))
            grasp = max(found, key=lever)
        else:
            grasp = found[0]
    fields = {**request.to_dict(), 'part': grasp, 'action': 'push'}
    how = f'{request.action} {moving.name!r} ({moving.joint.type}) by pushing {grasp!r}'
    if request.sense is not None or request.direction is not None or request.sense_unknown:
        return TaskRequest.from_dict(fields), f'{how}: the sense as requested'
    sign, why = None, ''
    support = geo.support_face(model, moving.name)
    if moving.joint.type == 'prismatic' and support is not None and \
            abs(float(axis @ support.normal)) >= math.sqrt(0.5):
        offset = geo.part_geometry(model, grasp).center - support.center
        sign = 1.0 if float(axis @ support.normal) > 0 else -1.0
        why = f'out of its parent, away from its face {support.label}'
        if float(offset @ support.normal) < 0:
            raise PlanningError(f'{where}: {grasp!r} is behind the face of the parent that '
                                f'{moving.name!r} moves out of: it cannot pull it open')
    if sign is None:
        sign = _joint_sign_from_range(moving.joint)
        if sign is not None:
            why = f'away from the closed stop at 0 of {moving.name!r}'
    if sign is None:
        fields['sense_unknown'] = True
        return TaskRequest.from_dict(fields), \
            f'{how}: sense unknown (0 is inside the range of {moving.name!r})'
    if request.action == 'close':
        sign, why = -sign, f'the opposite of opening ({why})'
    fields['sense'] = '+' if sign > 0 else '-'
    return TaskRequest.from_dict(fields), f'{how}: sense {fields["sense"]}, {why}'


def _rigid_turn_dof(model: ObjectModel, name: str, action: str) -> str | None:
    """The part whose revolute joint a turn of the rigidly attached part `name` moves: the
    nearest moving joint above it (DESIGN.md, Object tasks), when that joint is revolute;
    None when the part has a moving joint of its own, or no revolute joint is above it."""
    part = model.part(name)
    if action != 'turn' or part.parent is None or (part.joint is not None and
                                                   part.joint.moves):
        return None
    anc = model.jointed_ancestor(part.parent)
    return anc.name if anc is not None and anc.joint.type == 'revolute' else None


def _class_for_action(model: ObjectModel, request: TaskRequest, cls: str,
                      hand: HandAdaptor) -> str:
    """The class the part is planned as. A turn on a fixed handle rigidly attached below a
    revolute joint (a lever fixed to its latch body, as URDF / MJCF files model handles)
    turns that joint, so the part is planned as what it would be on the joint: a knob when
    compact, else a door handle (classify.py rule 4); any other case keeps `cls`."""
    if cls != 'fixed_handle' or _rigid_turn_dof(model, request.part, request.action) is None:
        return cls
    return 'knob' if geo.is_compact(model.part(request.part).size, hand.thresholds) \
        else 'door_handle'


def _check_action(model: ObjectModel, request: TaskRequest, cls: str, hand: HandAdaptor,
                  where: str) -> None:
    action = request.action
    if action in ACTIONS[cls]:
        return
    if action not in ALL_ACTIONS:
        raise PlanningError(f'{where}: unknown action (known actions: '
                            f'{", ".join(ALL_ACTIONS + OBJECT_ACTIONS)}; '
                            f'part {request.part!r} is a {cls}, '
                            f'which allows: {", ".join(ACTIONS[cls]) or "no actions"})')
    capable = [f'{n} ({c})' for n in model.part_names
               if action in ACTIONS[(c := classify(model, n, hand.thresholds))]]
    allows = f'allows only {", ".join(ACTIONS[cls])}' if ACTIONS[cls] else 'has no actions'
    raise PlanningError(f'{where}: class {cls!r} {allows} (001 Table 1); parts of '
                        f'{model.name!r} that allow {action!r}: '
                        f'{", ".join(capable) or "none"}')


# --- task direction -------------------------------------------------------------------------
def _unit(v, where: str) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    n = float(math.sqrt(float(v @ v)))
    if not math.isfinite(n) or n < 1e-9:
        raise PlanningError(f'{where}: direction must be a finite non-zero vector, got '
                            f'{list(map(float, v))}')
    return v / n


def _joint_sign_from_range(joint) -> float | None:
    if joint.range is None:
        return None
    lo, hi = joint.range
    if abs(lo) <= 1e-9:
        return 1.0
    if abs(hi) <= 1e-9:
        return -1.0
    return None


def _resolve_task(model: ObjectModel, request: TaskRequest, cls: str, grasped: str,
                  where: str) -> _Task:
    """The task DOF and direction t in O (DESIGN.md precedence; 000 §IV-B rotation rule)."""
    part = model.part(grasped)
    action = request.action
    g = geo.part_geometry(model, grasped)
    if action == 'lift':
        if request.sense is not None:
            raise PlanningError(f'{where}: sense {request.sense!r} needs a joint to refer to, '
                                f'and a liftable has none; give a direction')
        task = _Task(geo.world_up(model).copy(), True)
        task.notes.append('lift: task direction = world +Z')
        if request.direction is not None:
            task.t = _unit(request.direction, where)
            task.notes[-1] = 'task direction from the request'
        if request.sense_unknown:
            task.sense_known = False
        return task

    # The DOF joint.
    through = None
    if action in ('turn', 'move'):
        own = part.joint if part.joint is not None and part.joint.moves else None
        wanted = 'revolute' if action == 'turn' else 'prismatic'
        if own is not None and own.type != wanted:
            raise PlanningError(f'{where}: needs a {wanted} joint on {grasped!r}, which has a '
                                f'{own.type} joint')
        dof = grasped if own is not None else None
        if dof is None and part.declared_class not in ('door_handle', 'knob'):
            through = _rigid_turn_dof(model, grasped, action)   # see _class_for_action
            dof = through
        if dof is None and not (cls == 'knob' or request.direction is not None):
            raise PlanningError(f'{where}: {grasped!r} has no {wanted} joint of its own; '
                                f'give a direction')
    elif cls == 'door_handle':           # push: the door the handle belongs to
        anc = model.jointed_ancestor(part.parent) if part.parent is not None else None
        dof = None if anc is None else anc.name
    else:                                 # fixed handle / button push
        anc = model.jointed_ancestor(grasped)
        dof = None if anc is None else anc.name

    dof_type = None if dof is None else model.part(dof).joint.type
    rotation = cls == 'knob'
    t_plus, face_label = None, None
    if dof is not None:
        if dof_type == 'prismatic' or rotation:
            t_plus = geo.joint_axis(model, dof)[1]
        else:
            try:
                t_plus, face, _ = geo.rotational_task_direction(
                    model, dof, grasped, face_part=grasped if through is not None else None)
                face_label = face.label
            except ValueError as err:
                raise PlanningError(f'{where}: {err}') from None
    elif rotation and g.support is not None:   # a knob without a joint: turn about the normal
        t_plus = g.support.normal.copy()

    task = _Task(np.zeros(3), False, dof=dof, dof_type=dof_type, rotation=rotation)
    if through is not None:
        task.notes.append(f'{grasped!r} is rigidly attached: the turn moves the joint of '
                          f'{through!r}, the nearest moving joint above it')
    if request.direction is not None:
        task.t = _unit(request.direction, where)
        task.sense_known = task.requested = True
        task.notes.append('task direction from the request')
        if t_plus is not None:
            along = float(task.t @ t_plus)
            if rotation and abs(along) < 1e-6:
                raise PlanningError(f'{where}: the direction of a turn is the rotation axis; '
                                    f'{list(map(float, task.t))} is perpendicular to it')
            task.sign = 1.0 if along >= 0 else -1.0
            task.joint_sense = abs(along) > 1e-6
            if not task.joint_sense:
                task.notes.append(f'the direction is perpendicular to the motion of the joint '
                                  f'of {dof!r}')
            if rotation:
                task.t = task.sign * t_plus
    elif request.sense is not None:
        if t_plus is None:
            raise PlanningError(f'{where}: sense {request.sense!r} needs a joint to refer to, '
                                f'and {grasped!r} has no jointed ancestor; give a direction')
        task.sign = 1.0 if request.sense == '+' else -1.0
        task.t = task.sign * t_plus
        task.sense_known = task.joint_sense = True
        task.notes.append(f'sense {request.sense} of the joint of {dof!r}')
    else:
        sign = None if dof is None else _joint_sign_from_range(model.part(dof).joint)
        if sign is not None:
            task.sign, task.t, task.sense_known = sign, sign * t_plus, True
            task.joint_sense = True
            end = 'lower' if sign > 0 else 'upper'
            task.notes.append(f'sense {"+" if sign > 0 else "-"} from the joint of {dof!r}: '
                              f'zero is its {end} limit')
        elif cls == 'button' and action == 'push' and g.support is not None:
            task.t = -g.support.normal
            task.sense_known = True
            if t_plus is not None:
                along = float(task.t @ t_plus)
                task.sign, task.joint_sense = (1.0 if along >= 0 else -1.0), abs(along) > 1e-6
            task.notes.append('button push: into the parent face')
        elif t_plus is not None:
            task.t = t_plus.copy()
            task.notes.append(f'sense unknown: the joint of {dof!r} allows both; v_ref follows '
                              f'its + sense')
        elif cls == 'door_handle' and g.support is not None:
            task.t = -g.support.normal
            task.notes.append('no jointed ancestor: along the parent face normal, sense '
                              'unknown; v_ref pushes into the face')
        else:
            raise PlanningError(f'{where}: {grasped!r} has no jointed ancestor to take the '
                                f'task direction from; give a direction')
    if request.sense_unknown and task.sense_known:
        task.sense_known = False
        task.notes.append('sense_unknown: only the axis is kept')
    if face_label is not None and request.direction is None:
        task.notes.append(f'rotation of {dof!r} as a translation along the normal of its face '
                          f'{face_label} (000 §IV-B)')
    return task


# --- Table 2 ----------------------------------------------------------------------------------
def _preshape_full(cls: str, action: str, gap: bool, known: bool, relation: str | None,
                   size: str, notes: list[str]) -> str:
    """001 Table 2 with DESIGN.md's button rows."""
    if cls == 'door_handle' and action == 'turn':
        if gap:
            return 'hook_power' if known else 'cylindrical_power'
        return 'hook_precision' if known else 'cylindrical_precision'
    if action == 'push' and cls in ('fixed_handle', 'door_handle'):
        if cls == 'door_handle':
            notes.append('Table 2 has no door handle push rows: the fixed handle push rows')
        if gap:
            return 'hook_power' if known else 'cylindrical_power'
        if not known or relation == 'perpendicular':
            return 'cylindrical_precision'
        return 'hook_precision'
    if cls == 'button':
        return 'lateral' if gap and size == 'compact' else 'one_finger_frontal'
    if cls == 'knob':
        return 'lateral'
    if cls == 'slider':
        return 'one_finger_precision' if known else 'lateral'
    if cls == 'liftable':
        return 'cylindrical_power' if size == 'large' else 'cylindrical_precision'
    raise PlanningError(f'no Table 2 row for a {cls} {action}')  # Table 1 is checked first


# --- grasp frame ------------------------------------------------------------------------------
def _grasp_rotation(g: geo.PartGeometry, z: np.ndarray, support: geo.Face | None,
                    up: np.ndarray) -> np.ndarray:
    """oRg with Z_G = z (unit) and the X/Y rule of the module docstring (plain floats: this
    runs on every plan and numpy's per-call overhead dominates 3-vectors)."""
    rows = g.R.tolist()
    size = g.size.tolist()
    z0, z1, z2 = (float(v) for v in z)
    y, best_ext = None, -1.0
    for k in range(3):
        a0, a1, a2 = rows[0][k], rows[1][k], rows[2][k]
        d = a0 * z0 + a1 * z1 + a2 * z2
        p0, p1, p2 = a0 - d * z0, a1 - d * z1, a2 - d * z2
        n = math.sqrt(p0 * p0 + p1 * p1 + p2 * p2)
        if n >= 0.5 and size[k] > best_ext + 1e-9:
            y, best_ext = (p0 / n, p1 / n, p2 / n), size[k]
    y0, y1, y2 = y
    x0, x1, x2 = y1 * z2 - y2 * z1, y2 * z0 - y0 * z2, y0 * z1 - y1 * z0
    s = 0.0
    if support is not None:
        n0, n1, n2 = support.normal.tolist()
        s = -(x0 * n0 + x1 * n1 + x2 * n2)
    if abs(s) <= 1e-6:
        u0, u1, u2 = up.tolist()
        s = x0 * u0 + x1 * u1 + x2 * u2
    if s < -1e-6:
        x0, x1, x2, y0, y1, y2 = -x0, -x1, -x2, -y0, -y1, -y2
    return np.array([[x0, y0, z0], [x1, y1, z1], [x2, y2, z2]])


def _opposed_face(g: geo.PartGeometry, t: np.ndarray) -> geo.Face:
    """The face whose outward normal is most opposed to t (ties: lower face index)."""
    best, best_dot = None, math.inf
    for face in g.faces:
        d = float(face.normal @ t)
        if d < best_dot - 1e-9:
            best, best_dot = face, d
    return best


def _reach_along(g: geo.PartGeometry, origin: np.ndarray, u: np.ndarray) -> float:
    """How far the box reaches beyond `origin` along u (m)."""
    return float((g.center - origin) @ u) + float(np.abs(g.R.T @ u) @ g.half)


def _pregrasp(model: ObjectModel, g: geo.PartGeometry, oRg: np.ndarray, origin: np.ndarray,
              offset: float, notes: list[str], where: str) -> tuple[str, np.ndarray]:
    """(approach label, pre-grasp origin in O): −Z_G, else the free side rule."""
    back = -oRg[:, 2]
    hits = geo.segment_hits(model, origin, origin + offset * back, exclude=(g.name,))
    if not hits:
        return '-Z_G', origin + offset * back
    up = geo.world_up(model)
    # most upward first (ties keep the +X, -X, +Y, -Y order); the first free side wins
    sides = sorted(((-round(float(sign * oRg[:, col] @ up), 6), i, label, sign * oRg[:, col])
                    for i, (label, col, sign) in enumerate(_SIDES)), key=lambda c: c[:2])
    best = None
    for _, _, label, u in sides:
        if _reach_along(g, origin, u) >= offset - 1e-9:
            continue
        if not geo.segment_hits(model, origin, origin + offset * u, exclude=(g.name,)):
            best = (label, u)
            break
    if best is None:
        raise PlanningError(f'{where}: no free pre-grasp side: -Z_G runs into '
                            f'{", ".join(hits)} and every side of the grasp frame is blocked '
                            f'or within the part')
    notes.append(f'pre-grasp on {best[0]}: -Z_G runs into {", ".join(hits)}')
    return best[0], origin + offset * best[1]


# --- task frame, references, limits -----------------------------------------------------------
def _task_frame(model: ObjectModel, request: TaskRequest, task: _Task, oRg: np.ndarray,
                g_origin: np.ndarray, where: str) -> tuple[np.ndarray, np.ndarray, bool]:
    """(oRt, origin of T in O, rotational?) for the requested placement (001 §5.4.2)."""
    if request.task_frame == 'grasp_frame':
        return oRg, g_origin, task.rotation
    if task.dof is None:
        raise PlanningError(f'{where}: task_frame joint_axis needs a joint, and '
                            f'{request.part!r} has no jointed ancestor; use grasp_frame')
    point, axis = geo.joint_axis(model, task.dof)
    z = task.sign * axis
    origin = point + float((g_origin - point) @ axis) * axis
    radial = g_origin - origin
    r = math.sqrt(float(radial @ radial))
    if task.dof_type == 'revolute' and r > 1e-6:
        x = radial / r
    else:
        x = None
        for col in (0, 1):
            c = oRg[:, col] - float(oRg[:, col] @ z) * z
            n = math.sqrt(float(c @ c))
            if n > 1e-6:
                x = c / n
                break
    R = np.empty((3, 3))
    R[:, 0], R[:, 1], R[:, 2] = x, geo.cross(z, x), z
    return R, origin, task.dof_type == 'revolute'


def _travel(model: ObjectModel, task: _Task, params: PlannerParams, action: str,
            where: str) -> float:
    """Travel of the DOF joint in the task sense (rad or m).

    A sense the joint range forbids is a PlanningError, unless the request gave the direction
    explicitly: that overrides the model (001 §6.2.1 opens doors without a hinge model), so
    it only earns a note and the travel of the range's larger side.
    """
    if action == 'lift':
        return params.lift_height_m
    if task.dof is None:
        return params.default_travel_rad if task.rotation else params.default_travel_m
    joint = model.part(task.dof).joint
    if joint.range is None:
        return params.default_travel_rad if joint.type == 'revolute' else \
            params.default_travel_m
    lo, hi = joint.range
    if not (task.sense_known and task.joint_sense):
        return max(hi, -lo)
    travel = hi if task.sign > 0 else -lo
    if travel <= 1e-12 and task.requested:
        task.notes.append(f'the requested direction moves the joint of {task.dof!r} out of its '
                          f'range [{lo:g}, {hi:g}]: the request overrides the model')
        return max(hi, -lo)
    if travel <= 1e-12:
        raise PlanningError(f'{where}: the joint of {task.dof!r} cannot move in the '
                            f'{"+" if task.sign > 0 else "-"} sense (range [{lo:g}, {hi:g}])')
    return travel


def _adapt(hand: HandAdaptor, preshape: str, g: geo.PartGeometry, task: _Task,
           origin: np.ndarray, oRg: np.ndarray, where: str, name: str | None = None,
           action: str | None = None) -> tuple[Posture, np.ndarray]:
    """The hand adaptor step (001 §5.1): the first posture of the preshape that fits the
    grasp, and the grasp origin for it.

    The fit is measured on the grasp frame: the part's width along X_G and depth along
    Z_G, whether the grasp face faces the parent (its outward normal opposed to the support
    face normal: the hand must reach behind the part, into the clearance `g.clearance`),
    and whether the task turns the part about Z_G. A non-enclosing posture standing in for
    a prehensile preshape touches the part from the approach side, so G moves from the box
    centre to the centre of the face the approach meets (normal most opposed to Z_G), as
    001 §5.4.1 places G for hook and one-finger grasps. A fingertip side push
    (`reach_past_h`: the finger goes on past H toward the parent) moves G out along the
    support normal just enough that the tip stays `TIP_CLEARANCE_M` off the parent face,
    within the grasp face. `name`: the posture to use (it must fit). No fitting posture:
    PlanningError with the hand's reasons.
    """
    z = oRg[:, 2]
    behind = False
    if g.support is not None and not IDEAL_PRESHAPES[preshape].prehensile:
        face = _opposed_face(g, task.t)
        behind = float(face.normal @ g.support.normal) < -0.5
    twist = task.rotation and abs(float(task.t @ z)) > 0.9
    room, out_max = math.inf, 0.0
    if g.support is not None and IDEAL_PRESHAPES[preshape].prehensile:
        # G may move out along the approach to 2 mm short of the part's outer face
        room = 0.5 * g.extent(z) + max(0.0, float(g.clearance))
        out_max = max(0.0, 0.5 * g.extent(z) - 0.002)
    fit = GraspFit(g.extent(oRg[:, 0]), g.extent(z), behind, float(g.clearance), twist,
                   room + out_max)
    try:
        posture, skipped = hand.select(preshape, fit, name, action)   # a lift: its own
    except GraspInfeasible as err:
        raise PlanningError(f'{where}: {err}') from None
    task.notes.extend(skipped)
    if IDEAL_PRESHAPES[preshape].prehensile and posture.contact in ('face', 'point'):
        face = _opposed_face(g, z)
        task.notes.append(f'{posture.name} pushes on face {face.label}: G on its centre')
        origin = np.array(face.center)
    if posture.contact_patch is not None and g.support is not None:
        origin = _patch_off_parent(posture, g, oRg, np.asarray(origin), task.notes)
    if posture.reach_past_h is not None and g.support is not None:
        n = g.support.normal
        half = 0.5 * g.extent(n)
        shift = min(max(0.0, posture.reach_past_h + TIP_CLEARANCE_M - half),
                    max(0.0, half - 0.002))
        if shift > 0.0:
            origin = np.asarray(origin) + shift * n
            task.notes.append(f'{posture.name}: G {1e3 * shift:.1f} mm out from the face '
                              f'centre, the fingertip {1e3 * TIP_CLEARANCE_M:.0f} mm off '
                              f'the parent face')
    if posture.tips_past_h is not None and math.isfinite(room):
        shift = min(max(0.0, posture.tips_past_h + TIP_CLEARANCE_M - room), out_max)
        task.tips_at_face = posture.tips_past_h + TIP_CLEARANCE_M >= room
        if shift > 0.0:            # the fingertips stay off the parent face
            origin = np.asarray(origin) - shift * z
            task.notes.append(f'{posture.name}: G {1e3 * shift:.1f} mm back along the '
                              f'approach, the fingertips {1e3 * TIP_CLEARANCE_M:.0f} mm off '
                              f'the parent face')
    return posture, np.asarray(origin)


def _patch_off_parent(posture: Posture, g: geo.PartGeometry, oRg: np.ndarray,
                      origin: np.ndarray, notes: list[str]) -> np.ndarray:
    """G slid out along the support normal, within the pushing patch, until the patch's
    edge is `PATCH_CLEARANCE_M` off the parent face (or as far as the part stays wholly
    under the patch): a palm centred on a handle nearly touches the door behind it."""
    n = g.support.normal
    sx, sy = posture.contact_patch
    # H = G at the grasp (HMG* = I): the patch spans X_G x Y_G
    reach = 0.5 * (sx * abs(float(oRg[:, 0] @ n)) + sy * abs(float(oRg[:, 1] @ n)))
    room = float((origin - g.support.center) @ n) - reach      # patch edge to the parent
    shift = min(max(0.0, PATCH_CLEARANCE_M - room), max(0.0, reach - 0.5 * g.extent(n)))
    if shift <= 0.0:
        return origin
    notes.append(f'{posture.name}: G {1e3 * shift:.1f} mm out from the face centre, the '
                 f'pushing face {1e3 * (room + shift):.0f} mm off the parent face')
    return origin + shift * n


def _turned_as_lever(model: ObjectModel, grasped: str, dof: str) -> bool:
    """Is the grasped part the lever its DOF turns: the DOF is its own joint, or it has no
    moving joint and is rigidly attached below the DOF (a lever fixed to its latch, as
    URDF / MJCF files model handles)? A handle with a joint of its own that pushes the
    door above it open is not."""
    if dof == grasped:
        return True
    part = model.part(grasped)
    if part.joint is not None and part.joint.moves or part.parent is None:
        return False
    above = model.jointed_ancestor(part.parent)
    return above is not None and above.name == dof


def _patch_to_lever_end(model: ObjectModel, dof: str, posture: Posture,
                        g: geo.PartGeometry, oRg: np.ndarray, origin: np.ndarray,
                        notes: list[str]) -> np.ndarray:
    """G slid along a lever, away from its pivot, until the pushing patch's outer edge is
    at the lever's free end. A flat patch translating along G's arc meets a turning lever
    at its edge nearest the pivot (the lever tilts away under the rest of it), so the push
    acts at that edge's radius: centred on the office door's handle (G 5.1 cm out) the
    palm pushed at 1.4-3.6 cm and needed 14.3 N at the stop, a whisker under the 15 N
    cap that ends the turn (measured, lockstep); at the end it pushes 1.5 cm further out.
    Only for the lever the DOF turns (`_turned_as_lever`): a door pushed open by its
    handle (door_open's second step) keeps its push point (moved toward the handle's
    pivot end, the arm met the door and panda_joint5's limit in 2 of 20 trials)."""
    point, axis = geo.joint_axis(model, dof)
    z = oRg[:, 2]
    lever = origin - point - float((origin - point) @ axis) * axis
    lever -= float(lever @ z) * z                 # along the pushed face, not off it
    if float(np.linalg.norm(lever)) < 1e-9:
        return origin
    u = lever / float(np.linalg.norm(lever))
    r = float((origin - point) @ u)
    sx, sy = posture.contact_patch
    reach = 0.5 * (sx * abs(float(oRg[:, 0] @ u)) + sy * abs(float(oRg[:, 1] @ u)))
    r_end = float((g.center - point) @ u) + 0.5 * g.extent(u)    # the lever's free end
    shift = r_end - reach - r
    if shift <= 0.0:
        return origin
    notes.append(f'{posture.name}: G {1e3 * shift:.1f} mm along the lever, away from its '
                 f'pivot: the pushing face ends at the lever\'s free end')
    return origin + shift * u


def _press(oRt: np.ndarray, axis: np.ndarray, force: float, f_ref: list[float],
           Sf: list[int], notes: list[str], why: str) -> None:
    """A force reference mixed into a velocity task (001 eq. 6): f* = `force` along the T
    axis parallel to `axis` (a unit vector in O), Sf = 1 there. A turn by a face contact
    presses along Z_G (friction at the face carries the torque); a fingertip side push
    presses along X_G onto the parent face, so the finger keeps its overlap with a low
    part instead of riding up off its edge."""
    along = oRt.T @ axis
    k = int(np.argmax(np.abs(along)))
    f_ref[k] = float(force * np.sign(along[k]))
    Sf[k] = 1
    notes.append(f'{why}: f* = {force:g} N along {"XYZ"[k]}_T')


def _turn_per_grasp(hand: HandAdaptor, task: _Task, travel: float) -> float:
    """A turn of the part itself (a knob) is planned for at most the hand's `max_turn_rad`
    per grasp: the wrist cannot follow a longer one, and regrasping is not planned (the
    rest of the range needs a new request)."""
    limit = hand.max_turn_rad
    if not task.rotation or limit is None or travel <= limit:
        return travel
    task.notes.append(f'turn limited to {limit:.3f} rad of the joint\'s {travel:.3f} rad: '
                      f'the most one {hand.name} grasp turns ({hand.source}: max_turn_rad)')
    return float(limit)


def _frame(M_R: np.ndarray, M_t: np.ndarray) -> Frame:
    return Frame((M_t + 0.0).tolist(), (M_R + 0.0).tolist())   # + 0.0: no -0.0 in the JSON


def _finish(model: ObjectModel, request: TaskRequest, cls: str, hand: HandAdaptor,
            params: PlannerParams, where: str, task: _Task, grasped: str, preshape: str,
            origin: np.ndarray, oRg: np.ndarray, gap: bool, size: str, planner: str,
            posture_name: str | None = None) -> PhysicalInteractionTask:
    """Steps 5-8 shared by both planners: Sc, task frame, references, limits, pre-grasp."""
    g = geo.part_geometry(model, grasped)
    notes = task.notes
    posture, origin = _adapt(hand, preshape, g, task, origin, oRg, where, posture_name,
                             request.action)
    lever = False
    if posture.contact_patch is not None and task.dof_type == 'revolute' and \
            not task.rotation and _turned_as_lever(model, grasped, task.dof):
        origin = _patch_to_lever_end(model, task.dof, posture, g, oRg, origin, notes)
        lever = True
    oRt, ot, rotational = _task_frame(model, request, task, oRg, origin, where)
    v_ref = [0.0] * 6
    f_ref = [0.0] * 6
    Sf = [0] * 6
    button = cls == 'button' and request.action == 'push'
    speed = params.lift_speed if request.action == 'lift' else params.linear_speed
    if button:
        f_ref[2] = params.button_force_N
        Sf[2] = 1
    elif request.task_frame == 'joint_axis':
        if rotational:
            v_ref[5] = params.angular_speed
        else:
            v_ref[2] = speed
    elif rotational:
        w = params.angular_speed * (oRt.T @ task.t)
        v_ref[3:] = w.tolist()
    else:
        v_ref[:3] = (speed * (oRt.T @ task.t)).tolist()

    if rotational and posture.contact == 'face':
        _press(oRt, oRg[:, 2], params.twist_press_force_N, f_ref, Sf, notes,
               'turn by friction on the face (press)')
    if posture.reach_past_h is not None and not rotational and not button:
        _press(oRt, oRg[:, 0], params.side_press_force_N, f_ref, Sf, notes,
               'side push: the fingertip pressed on the parent face')

    travel_range = _travel(model, task, params, request.action, where)
    travel_joint = _turn_per_grasp(hand, task, travel_range)
    if request.travel is not None and (request.travel < travel_joint or task.dof is None):
        # the request's travel, capped by the joint's range (a lift has no joint: its own)
        notes.append(f'planned travel {request.travel:g} from the request (the default or '
                     f'what the range and the hand allow: {travel_joint:g})')
        travel_joint = float(request.travel)
    if rotational or request.action == 'lift' or task.dof is None or \
            task.dof_type == 'prismatic':
        travel = travel_joint
    else:  # a revolute DOF driven as a translation at G: arc length at G's origin
        point, axis = geo.joint_axis(model, task.dof)
        radial = origin - point - float((origin - point) @ axis) * axis
        travel = travel_joint * math.sqrt(float(radial @ radial))
    rate = params.angular_speed if rotational else speed
    limits = {'force_cap_N': params.force_cap_N, 'torque_cap_Nm': params.torque_cap_Nm,
              'travel': float(travel), 'travel_joint': float(travel_joint),
              'timeout_s': params.timeout_base_s + params.timeout_factor * travel / rate}
    joint = None if task.dof is None else model.part(task.dof).joint
    if task.dof_type == 'prismatic' or request.action == 'lift':
        # a straight task motion is what the whole-task check predicts: the controllers may
        # keep the arm on its approved configurations (a hand turning with a handle or a
        # knob yields and slides off the rigid prediction: measured, a door handle at 17 deg
        # of yaw then stopped 0.02 rad short of its stop)
        limits['follow_approved_postures'] = 1.0
        # ... and its travel is a displacement along the direction it starts in
        # (TaskController._update_travel), not a path length
        limits['straight_travel'] = 1.0
    if joint is not None and joint.range is not None and travel_joint >= travel_range - 1e-12:
        # the planned travel runs to the end of the joint's range: the task ends at the
        # stop (the force cap), the travel estimate only past it (TaskController)
        limits['travel_to_stop'] = 1.0
    if lever:
        # a palm pushing a lever holds nothing: the tangential force is the friction of
        # the tilting bar, and yielding to it walks the palm off the 2 cm bar (the door
        # handle at its stop, 12-15 N: 2 of 20 draws at bench seed 1, measured)
        limits['lateral_compliance'] = 0.0
        notes.append('no lateral compliance: a palm pushing a lever')
    if request.action == 'lift':
        # a lifted part hangs in the grasp: the torque and the lateral force at T are its
        # weight off T and its inertia, nothing to yield to; the compliances integrated
        # them (the 0.6 kg box: the hand turned 40 deg, went 15 cm aside and sank 6 cm)
        limits['rotational_compliance'] = 0.0
        limits['lateral_compliance'] = 0.0
        notes.append('lift: no rotational or lateral compliance (the part hangs in the '
                     'grasp)')
        # the part stands on its support: fingers curling round it while the arm holds
        # its height press it into the support (the 0.6 kg box on the table: 42 N on the
        # F/T, and the 45 N safety stop at the lift's first step); the grasp controller
        # backs off along the approach while they close
        limits['yield_while_closing'] = 1.0
    if task.tips_at_face:
        # the pinch is made with the fingertips at the parent face: the grasp controller
        # goes on along the approach until they touch it (a face further than believed
        # leaves them closing in front of the part)
        limits['tips_at_parent_face'] = 1.0
    if request.release:
        # a step another one follows (an object task): when done, open the hand and back
        # off to the pre-grasp distance, so the next step starts clear of the object
        limits['release_m'] = float(params.pregrasp_offset_m)
    if posture.reach_past_h is not None:
        # the side of a fingertip on a strip is a point contact: it passes no torque, so a
        # torque the F/T reads at T comes from a contact off T, and yielding to it (the
        # task controller's rotational compliance) turns the finger off the part
        limits['rotational_compliance'] = 0.0
        notes.append('side push: no rotational compliance (a point contact)')
        if g.support is not None:
            # the fingertip must overlap the part's side, 3 mm off a parent face whose
            # depth the pose error moves (5 degrees of yaw put the sliding door's strip,
            # 0.36 m from O, 31 mm deeper, and the tip passed in front of it): a guarded
            # overtravel of the grasp controller that meets nothing feels along X_G for it
            limits['parent_face_probe_m'] = PARENT_FACE_PROBE_M
            limits['tip_clearance_m'] = TIP_CLEARANCE_M
    approach, p_origin = _pregrasp(model, g, oRg, origin, params.pregrasp_offset_m, notes,
                                   where)
    eMh = posture.eMh
    hand_frame = Frame(eMh.translation.tolist(), eMh.rotation.tolist())
    return PhysicalInteractionTask(
        object=model.name, part=grasped, part_class=cls, action=request.action,
        preshape=preshape, hand=request.hand, hand_posture=posture.name,
        hand_joint_targets=dict(posture.joints),
        hand_frame=hand_frame,
        grasp_frame=_frame(oRg, origin), HMG_star=Frame(_IDENTITY.xyz, _IDENTITY.R),
        Sc=list(IDEAL_PRESHAPES[preshape].Sc), task_frame=_frame(oRt, ot),
        v_ref=v_ref, f_ref=f_ref, Sf=Sf, stiffness=list(params.stiffness), limits=limits,
        pregrasp_offset_m=params.pregrasp_offset_m, pregrasp_frame=_frame(oRg, p_origin),
        approach=approach, direction=task.t.tolist(), sense_known=task.sense_known, gap=gap,
        size_class=size, planner=planner, task_frame_placement=request.task_frame,
        request_id=request.request_id, notes=notes)


# --- the full planner (001 §5.4) ----------------------------------------------------------------
def _plan_full(model: ObjectModel, request: TaskRequest, cls: str, hand: HandAdaptor,
               params: PlannerParams, where: str, posture: str | None = None
               ) -> PhysicalInteractionTask:
    name = request.part
    g = geo.part_geometry(model, name)
    task = _resolve_task(model, request, cls, name, where)
    gap = g.clearance >= hand.finger_thickness - 1e-12
    size = geo.size_class(g.size, hand.thresholds, liftable=cls == 'liftable')
    relation = geo.direction_relation(task.t, g.support)
    preshape = _preshape_full(cls, request.action, gap, task.sense_known, relation, size,
                              task.notes)
    up = geo.world_up(model)
    if IDEAL_PRESHAPES[preshape].prehensile:
        origin = g.center
        if cls == 'button':
            z = task.t
        elif g.support is not None:
            z = -g.support.normal
        else:
            z = -up
    else:
        origin = _opposed_face(g, task.t).center
        z = task.t
    oRg = _grasp_rotation(g, z, g.support, up)
    return _finish(model, request, cls, hand, params, where, task, name, preshape,
                   np.array(origin), oRg, gap, size, 'full', posture)


# --- the four-preshape Barrett planner (000 §IV-B) ----------------------------------------------
def _plan_barrett4(model: ObjectModel, request: TaskRequest, cls: str, hand: HandAdaptor,
                   params: PlannerParams, where: str, posture: str | None = None
                   ) -> PhysicalInteractionTask:
    """000 §IV-B: search for a handle, transform the task, select the grasp (three cases).

    Preshapes: hook power, hook precision, precision (-> cylindrical_precision), cylindrical
    (-> cylindrical_power). Case 1 (the line along t through the grasped box meets its
    parent): hook power on the face perpendicular to t most upward in the world, else
    precision at the centre. Case 2 (parallel, sense known): hook power / hook precision on
    the face opposed to t (the face the force is applied to). Case 3 (parallel, unknown):
    cylindrical / precision at the centre.
    """
    if request.action not in ('turn', 'push', 'move') or cls == 'knob':
        raise PlanningError(f'{where}: planner barrett4 (000 §IV-B) plans translational tasks '
                            f'on articulated parts (door handle turn/push, handle and button '
                            f'push, slider move); use planner full for a {cls} {request.action}')
    thresholds = hand.thresholds
    name = request.part
    notes: list[str] = []
    if not geo.is_elongated(model.part(name).size, thresholds):
        for child in model.descendants(name):
            if geo.is_elongated(child.size, thresholds):
                notes.append(f'search for handles: grasping {child.name!r} under {name!r}')
                name = child.name
                break
    g = geo.part_geometry(model, name)
    task = _resolve_task(model, request, cls, name, where)
    task.notes[:0] = notes
    gap = g.clearance >= hand.finger_thickness - 1e-12
    size = geo.size_class(g.size, thresholds)
    up = geo.world_up(model)
    parent = model.part(name).parent
    meets_parent = parent is not None and parent in geo.segment_hits(
        model, g.center - 100.0 * task.t, g.center + 100.0 * task.t, exclude=(name,))
    z_centre = -g.support.normal if g.support is not None else -up
    if meets_parent:
        task.notes.append('000 case 1: the task line meets the parent')
        if gap:
            preshape = 'hook_power'
            faces = [f for f in g.faces if abs(float(f.normal @ task.t)) < 1e-6]
            if not faces:
                faces = sorted(g.faces, key=lambda f: abs(float(f.normal @ task.t)))[:4]
            face = max(faces, key=lambda f: (float(f.normal @ up), -f.index))
            origin, z = face.center, -face.normal
        else:
            preshape, origin, z = 'cylindrical_precision', g.center, z_centre
    elif task.sense_known:
        task.notes.append('000 case 2: parallel to the parent, sense known')
        preshape = 'hook_power' if gap else 'hook_precision'
        origin, z = _opposed_face(g, task.t).center, task.t
    else:
        task.notes.append('000 case 3: parallel to the parent, sense unknown')
        preshape = 'cylindrical_power' if gap else 'cylindrical_precision'
        origin, z = g.center, z_centre
    oRg = _grasp_rotation(g, z, g.support, up)
    return _finish(model, request, cls, hand, params, where, task, name, preshape,
                   np.array(origin), oRg, gap, size, 'barrett4', posture)


__all__ = ['ACTIONS', 'ALL_ACTIONS', 'DEFAULT_PARAMS', 'PLANNERS', 'PlannerParams',
           'PlanningError', 'allowed_actions', 'plan', 'plan_alternatives']
