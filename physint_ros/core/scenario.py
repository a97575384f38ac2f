"""Scenario files (DESIGN.md, Scenario files; Scenarios and success).

A scenario names the objects of the scene (object-model names in config/objects/ or
paths relative to the scenario file: YAML models, or URDF / MJCF files converted on load
by physint_ros.importers; each with an optional world-pose override and an optional
`name` overriding the model's), the robot set-up, what to do (exactly one of `request`,
`task` or `object_task`), the believed-pose error bound, the ground-truth success
criterion and a timeout.

Pure Python (numpy, pinocchio, yaml): no rclpy, so the orchestrator, the benchmark, the
emulator and the tests share one loader. Errors are `ScenarioError` naming the file and
the field (`door_handle_turn.yaml: success.at_least: expected a finite number, got 'x'`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import pinocchio as pin
import yaml

from physint_msgs_py.records import PhysicalInteractionTask, TaskRequest
from physint_msgs_py.strict import RecordError
from physint_ros.core.object_model import (load_object_model, object_model_from_dict,
                                           ObjectModel, ObjectModelError)
from physint_ros.core.se3 import se3_from_xyz_rpy
from physint_ros.resources import resolve_named

DEFAULT_ROBOT_BASE = ((0.0, 0.0, 0.5), (0.0, 0.0, 0.0))   # docs/conventions.md: pedestal
DEFAULT_TIMEOUT_S = 60.0

_SCENARIO_KEYS = {'name', 'description', 'objects', 'robot', 'request', 'task', 'object_task',
                  'perception_error', 'success', 'timeout_s', 'hand', 'sensor_set'}
_OBJECT_KEYS = {'model', 'name', 'pose', 'dynamics'}
_DYNAMICS_KEYS = {'damping', 'friction', 'spring', 'rest', 'mass', 'stop_stiffness'}
_POSE_KEYS = {'xyz', 'rpy'}
_ROBOT_KEYS = {'base', 'joints'}
_PERCEPTION_KEYS = {'rotation_deg', 'translation_m', 'seed'}
_SUCCESS_KEYS = {'joint', 'at_least', 'force_cap', 'pose_goal', 'lift'}
_LIFT_KEYS = {'object', 'height_m', 'hold_s', 'slip_m'}
_FORCE_CAP_KEYS = {'reach_fraction', 'max_overshoot'}
_POSE_GOAL_KEYS = {'object', 'xyz', 'rpy', 'position_tol_m', 'rotation_tol_deg'}
_OBJECT_TASK_KEYS = {'name', 'object', 'travel'}
_SENSOR_SETS = ('ft', 'ft_tactile')

# Object tasks (001 §5.3): a name for a sequence of object actions. Each step is a partial
# TaskRequest; the object is the scenario's (or the one named with the object task). Every
# step but the last releases the part when done (TaskRequest.release: open the hand, back
# off), so the next one starts clear of the object; `travel` is the last step's.
OBJECT_TASKS: dict[str, tuple[dict[str, Any], ...]] = {
    'turn_handle': ({'part': 'handle', 'action': 'turn', 'sense': '-'},),
    # 001 §6.2.1: unlatch, then open by the handle (its door's hinge sense: DESIGN.md)
    'open_door': ({'part': 'handle', 'action': 'turn', 'sense': '-'},
                  {'part': 'door', 'action': 'open'}),
    'press_button': ({'part': 'button', 'action': 'push'},),
    'increase_volume': ({'part': 'knob', 'action': 'turn', 'sense': '+'},),
}


class ScenarioError(ValueError):
    """An invalid scenario file; the message names the file and the field."""


@dataclass(frozen=True)
class ScenarioObject:
    """One object of the scene: the model reference as written, the file it resolved to,
    and the model placed at its scenario world pose (the override, else the model's)."""

    ref: str
    path: Path
    model: ObjectModel
    pose_overridden: bool

    @property
    def name(self) -> str:
        return self.model.name


@dataclass(frozen=True)
class RobotSetup:
    """Pose of the arm base `world_M_base` and the optional initial arm joints (rad)."""

    world_M_base: pin.SE3
    joints: tuple[float, ...] | None = None
    base_xyz: tuple[float, float, float] = DEFAULT_ROBOT_BASE[0]
    base_rpy: tuple[float, float, float] = DEFAULT_ROBOT_BASE[1]


@dataclass(frozen=True)
class PerceptionError:
    """Bound of the believed-pose error of every object: rotation (deg) and translation
    (m); `seed` of the random draw (None: the consumer's default)."""

    rotation_deg: float = 0.0
    translation_m: float = 0.0
    seed: int | None = None


@dataclass(frozen=True)
class ForceCapCriterion:
    """The plan's force cap must be reached (peak force along the task direction at least
    `reach_fraction` of the cap) and never exceeded by more than `max_overshoot` of it."""

    reach_fraction: float = 0.9
    max_overshoot: float = 0.2


@dataclass(frozen=True)
class PoseGoal:
    """A ground-truth pose goal for an object's root (pick and place), in the world."""

    object: str
    world_M_goal: pin.SE3
    position_tol_m: float = 0.02
    rotation_tol_deg: float = 10.0


@dataclass(frozen=True)
class LiftGoal:
    """A ground-truth lift (DESIGN.md: lift_small, lift_large): the object's root raised at
    least `height_m` above its start (world z of its frame O), then held `hold_s` after the
    task ends, moving less than `slip_m` relative to the hand frame over that hold (slip in
    the hand, judged on the emulator's body pose, never on the controller's belief)."""

    object: str
    height_m: float = 0.10
    hold_s: float = 2.0
    slip_m: float = 0.005


@dataclass(frozen=True)
class SuccessCriterion:
    """Ground-truth success: joint `<object>/<part>` travelled at least `at_least` (rad or
    m, absolute, from its value when the task starts), optional force-cap check, optional
    pose goal."""

    joint: str | None = None
    at_least: float | None = None
    force_cap: ForceCapCriterion | None = None
    pose_goal: PoseGoal | None = None
    lift: LiftGoal | None = None


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. Exactly one of `request`, `task`, `object_task` is set;
    `steps()` turns any of them into the sequence the orchestrator sends."""

    name: str
    source: Path
    objects: tuple[ScenarioObject, ...]
    robot: RobotSetup
    request: TaskRequest | None
    task: PhysicalInteractionTask | None
    object_task: str | None
    object_task_object: str | None
    perception_error: PerceptionError
    success: SuccessCriterion
    timeout_s: float
    description: str = ''
    sensor_set: str = 'ft_tactile'
    raw: Mapping[str, Any] = field(default_factory=dict, repr=False)
    object_task_travel: float | None = None

    def object(self, name: str) -> ScenarioObject:
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise ScenarioError(f'{self.source}: no object {name!r} in the scenario '
                            f'(objects: {", ".join(o.name for o in self.objects)})')

    @property
    def models(self) -> list[ObjectModel]:
        return [o.model for o in self.objects]

    def steps(self) -> list[TaskRequest | PhysicalInteractionTask]:
        """What to execute, in order: requests to plan, or hand-written tasks."""
        if self.request is not None:
            return [self.request]
        if self.task is not None:
            return [self.task]
        obj = self.object_task_object or self.objects[0].name
        steps = OBJECT_TASKS[self.object_task]
        out = []
        for i, step in enumerate(steps):
            last = i == len(steps) - 1
            extra = {'release': True} if not last else \
                ({} if self.object_task_travel is None else {'travel': self.object_task_travel})
            out.append(TaskRequest.from_dict({'version': TaskRequest.VERSION, 'object': obj,
                                              'request_id': f'{self.name}/{i}', **step,
                                              **extra}))
        return out


# --- loading ---------------------------------------------------------------------------------
class _Check:
    def __init__(self, source: Path | str):
        self.source = source

    def fail(self, where: str, message: str):
        raise ScenarioError(f'{self.source}: {where}: {message}')

    def mapping(self, data: Any, allowed: set, where: str) -> Mapping:
        if not isinstance(data, Mapping):
            self.fail(where, f'expected a mapping, got {type(data).__name__} {data!r}')
        unknown = sorted(map(str, set(data) - allowed))
        if unknown:
            self.fail(where, f'unknown field(s) {", ".join(unknown)} '
                             f'(allowed: {", ".join(sorted(allowed))})')
        return data

    def number(self, data: Any, where: str, minimum: float | None = None,
               positive: bool = False) -> float:
        if isinstance(data, bool) or not isinstance(data, (int, float)) or \
                not math.isfinite(data):
            self.fail(where, f'expected a finite number, got {data!r}')
        if positive and data <= 0:
            self.fail(where, f'must be > 0, got {data!r}')
        if minimum is not None and data < minimum:
            self.fail(where, f'must be >= {minimum}, got {data!r}')
        return float(data)

    def vector(self, data: Any, n: int, where: str) -> tuple[float, ...]:
        if isinstance(data, (str, bytes)) or not isinstance(data, Sequence) or len(data) != n:
            self.fail(where, f'expected a list of {n} numbers, got {data!r}')
        return tuple(self.number(v, f'{where}[{i}]') for i, v in enumerate(data))

    def text(self, data: Any, where: str) -> str:
        if not isinstance(data, str) or not data:
            self.fail(where, f'expected a non-empty string, got {data!r}')
        return data

    def pose(self, data: Any, where: str) -> tuple[tuple, tuple]:
        data = self.mapping(data, _POSE_KEYS, where)
        return (self.vector(data.get('xyz', [0, 0, 0]), 3, f'{where}.xyz'),
                self.vector(data.get('rpy', [0, 0, 0]), 3, f'{where}.rpy'))


def _load_objects(check: _Check, data: Any, base: Path) -> tuple[ScenarioObject, ...]:
    if not isinstance(data, list) or not data:
        check.fail('objects', f'expected a non-empty list of {{model, pose}}, got {data!r}')
    out: list[ScenarioObject] = []
    for i, entry in enumerate(data):
        where = f'objects[{i}]'
        if isinstance(entry, str):
            entry = {'model': entry}
        entry = check.mapping(entry, _OBJECT_KEYS, where)
        ref = check.text(entry.get('model'), f'{where}.model')
        try:
            path = resolve_named('objects', ref, base)
        except FileNotFoundError as err:
            check.fail(f'{where}.model', str(err))
        try:
            model = load_object_model(path)       # a .urdf / .xml is converted on load
            if entry.get('name') is not None:
                model = _renamed(check, model, entry['name'], f'{where}.name')
            if entry.get('dynamics') is not None:
                model = _with_dynamics(check, model, path, entry['dynamics'],
                                       f'{where}.dynamics')
        except ObjectModelError as err:
            check.fail(f'{where}.model', f'invalid object model: {err}')
        overridden = 'pose' in entry
        if overridden:
            xyz, rpy = check.pose(entry['pose'], f'{where}.pose')
            model = model.with_world_pose(se3_from_xyz_rpy(xyz, rpy))
        if any(o.name == model.name for o in out):
            check.fail(f'{where}.model', f'object name {model.name!r} appears twice')
        out.append(ScenarioObject(ref, path, model, overridden))
    return tuple(out)


def _renamed(check: _Check, model: ObjectModel, name: Any, where: str) -> ObjectModel:
    """The model under the scenario's object name (an imported URDF / MJCF file keeps its
    robot / model name otherwise)."""
    name = check.text(name, where)
    if '/' in name:
        check.fail(where, f'expected a name without "/", got {name!r}')
    return ObjectModel(name, model.world_M_base, list(model), model.source, model.description)


def _with_dynamics(check: _Check, model: ObjectModel, path: Path, data: Any,
                   where: str) -> ObjectModel:
    """The model with the scenario's per-part dynamics overrides (emulator-only mechanics
    of this situation, e.g. a latched door): {part: {damping, friction, spring, rest,
    mass, stop_stiffness}}, merged over the model file's values (a YAML file's mapping as
    written; a converted URDF / MJCF model's own mapping)."""
    data = check.mapping(data, set(model.part_names), where)
    raw = yaml.safe_load(path.read_text()) if path.suffix.lower() in ('.yaml', '.yml') \
        else model.to_dict()
    raw['name'] = model.name
    parts = {p.get('name'): p for p in raw.get('parts', []) if isinstance(p, Mapping)}
    for part, values in data.items():
        values = check.mapping(values, _DYNAMICS_KEYS, f'{where}.{part}')
        for key, value in values.items():
            check.number(value, f'{where}.{part}.{key}')
        parts[part]['dynamics'] = {**(parts[part].get('dynamics') or {}), **values}
    overridden = object_model_from_dict(raw, f'{path} (dynamics from {check.source})')
    return overridden.with_world_pose(model.world_M_base)


def _load_robot(check: _Check, data: Any) -> RobotSetup:
    if data is None:
        return RobotSetup(se3_from_xyz_rpy(*DEFAULT_ROBOT_BASE))
    data = check.mapping(data, _ROBOT_KEYS, 'robot')
    xyz, rpy = DEFAULT_ROBOT_BASE
    if 'base' in data:
        xyz, rpy = check.pose(data['base'], 'robot.base')
    joints = None
    if data.get('joints') is not None:
        joints = check.vector(data['joints'], 7, 'robot.joints')
    return RobotSetup(se3_from_xyz_rpy(xyz, rpy), joints, tuple(xyz), tuple(rpy))


def _load_request(check: _Check, data: Any, objects) -> TaskRequest:
    if not isinstance(data, Mapping):
        check.fail('request', f'expected a mapping {{object, part, action, ...}}, got {data!r}')
    try:
        request = TaskRequest.from_dict({'version': TaskRequest.VERSION, **data}, 'request')
    except RecordError as err:  # the record's message already names request.<field>
        raise ScenarioError(f'{check.source}: {err}') from None
    names = [o.name for o in objects]
    if request.object not in names:
        check.fail('request.object', f'{request.object!r} is not an object of the scenario '
                                     f'(objects: {", ".join(names)})')
    model = objects[names.index(request.object)].model
    if request.part not in model:
        check.fail('request.part', f'object {request.object!r} has no part {request.part!r} '
                                   f'(parts: {", ".join(model.part_names)})')
    return request


def _load_task(check: _Check, data: Any, base: Path) -> PhysicalInteractionTask:
    if isinstance(data, str):  # a file next to the scenario (YAML or JSON)
        path = Path(data) if Path(data).is_absolute() else base / data
        try:
            data = yaml.safe_load(path.read_text())
        except OSError as err:
            check.fail('task', f'cannot read {path} ({err.strerror})')
        except yaml.YAMLError as err:
            check.fail('task', f'{path} is not valid YAML/JSON ({err})')
    if not isinstance(data, Mapping):
        check.fail('task', f'expected a PhysicalInteractionTask mapping, got {data!r}')
    data = dict(data)
    data.setdefault('version', PhysicalInteractionTask.VERSION)
    try:
        return PhysicalInteractionTask.from_dict(data, 'task')
    except RecordError as err:  # names task.<field>
        raise ScenarioError(f'{check.source}: {err}') from None


def _load_success(check: _Check, data: Any, objects) -> SuccessCriterion:
    data = check.mapping(data, _SUCCESS_KEYS, 'success')
    joint = at_least = force_cap = pose_goal = None
    if 'joint' in data:
        joint = check.text(data['joint'], 'success.joint')
        obj, _, part = joint.partition('/')
        models = {o.name: o.model for o in objects}
        if obj not in models or not part:
            check.fail('success.joint', f'expected "<object>/<part>" with an object of the '
                                        f'scenario ({", ".join(models)}), got {joint!r}')
        if part not in models[obj]:
            check.fail('success.joint', f'object {obj!r} has no part {part!r}')
        jp = models[obj].part(part)
        if jp.joint is None or not jp.joint.moves:
            check.fail('success.joint', f'part {joint!r} has no moving joint')
        if 'at_least' not in data:
            check.fail('success.at_least', 'required with success.joint (travel, rad or m)')
        at_least = check.number(data['at_least'], 'success.at_least', positive=True)
    elif 'at_least' in data:
        check.fail('success.at_least', 'needs success.joint')
    if 'force_cap' in data:
        fc = data['force_cap']
        if fc is True:
            fc = {}
        fc = check.mapping(fc, _FORCE_CAP_KEYS, 'success.force_cap')
        force_cap = ForceCapCriterion(
            check.number(fc.get('reach_fraction', 0.9), 'success.force_cap.reach_fraction',
                         positive=True),
            check.number(fc.get('max_overshoot', 0.2), 'success.force_cap.max_overshoot',
                         minimum=0.0))
    if 'pose_goal' in data:
        pg = check.mapping(data['pose_goal'], _POSE_GOAL_KEYS, 'success.pose_goal')
        obj = check.text(pg.get('object'), 'success.pose_goal.object')
        if obj not in [o.name for o in objects]:
            check.fail('success.pose_goal.object', f'{obj!r} is not an object of the scenario')
        xyz, rpy = check.pose({k: pg[k] for k in ('xyz', 'rpy') if k in pg},
                              'success.pose_goal')
        pose_goal = PoseGoal(obj, se3_from_xyz_rpy(xyz, rpy),
                             check.number(pg.get('position_tol_m', 0.02),
                                          'success.pose_goal.position_tol_m', positive=True),
                             check.number(pg.get('rotation_tol_deg', 10.0),
                                          'success.pose_goal.rotation_tol_deg', positive=True))
    lift = _load_lift(check, data['lift'], objects) if 'lift' in data else None
    if joint is None and pose_goal is None and lift is None:
        check.fail('success', 'expected a joint goal {joint, at_least}, a pose_goal or a lift')
    return SuccessCriterion(joint, at_least, force_cap, pose_goal, lift)


def _load_lift(check: _Check, data: Any, objects) -> LiftGoal:
    """`success.lift: {object, height_m, hold_s, slip_m}`: the object must be a free body
    of the scene (a root part without a joint: what the emulator lets fall and rise)."""
    data = check.mapping(data, _LIFT_KEYS, 'success.lift')
    obj = check.text(data.get('object'), 'success.lift.object')
    models = {o.name: o.model for o in objects}
    if obj not in models:
        check.fail('success.lift.object', f'{obj!r} is not an object of the scenario '
                                          f'({", ".join(models)})')
    root = models[obj].part(models[obj].root)
    if root.joint is not None:
        check.fail('success.lift.object', f'{obj!r} is tied to the world by the joint of its '
                                          f'root part {root.name!r}: it cannot be lifted')
    return LiftGoal(obj,
                    check.number(data.get('height_m', 0.10), 'success.lift.height_m',
                                 positive=True),
                    check.number(data.get('hold_s', 2.0), 'success.lift.hold_s',
                                 minimum=0.0),
                    check.number(data.get('slip_m', 0.005), 'success.lift.slip_m',
                                 positive=True))


def scenario_from_dict(data: Any, source: Path | str = '<dict>',
                       base: Path | None = None) -> Scenario:
    """Validate a scenario mapping; object references resolve against `base` (the
    scenario file's folder) and then config/objects/."""
    check = _Check(source)
    base = Path(base) if base is not None else Path.cwd()
    data = check.mapping(data, _SCENARIO_KEYS, 'scenario')
    name = check.text(data.get('name'), 'name')
    objects = _load_objects(check, data.get('objects'), base)
    robot = _load_robot(check, data.get('robot'))
    given = [k for k in ('request', 'task', 'object_task') if data.get(k) is not None]
    if len(given) != 1:
        check.fail('request', f'expected exactly one of request, task, object_task; '
                              f'got {", ".join(given) if given else "none"}')
    request = task = object_task = object_task_object = object_task_travel = None
    if given[0] == 'request':
        request = _load_request(check, data['request'], objects)
    elif given[0] == 'task':
        task = _load_task(check, data['task'], base)
        if task.object not in [o.name for o in objects]:
            check.fail('task.object', f'{task.object!r} is not an object of the scenario')
    else:
        ot = data['object_task']
        if isinstance(ot, str):
            ot = {'name': ot}
        ot = check.mapping(ot, _OBJECT_TASK_KEYS, 'object_task')
        object_task = check.text(ot.get('name'), 'object_task.name')
        if object_task not in OBJECT_TASKS:
            check.fail('object_task', f'unknown object task {object_task!r} '
                                      f'(known: {", ".join(sorted(OBJECT_TASKS))})')
        if 'object' in ot:
            object_task_object = check.text(ot['object'], 'object_task.object')
            if object_task_object not in [o.name for o in objects]:
                check.fail('object_task.object',
                           f'{object_task_object!r} is not an object of the scenario')
        if 'travel' in ot:
            object_task_travel = check.number(ot['travel'], 'object_task.travel',
                                              positive=True)
    pe = check.mapping(data.get('perception_error') or {}, _PERCEPTION_KEYS,
                       'perception_error')
    seed = pe.get('seed')
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
        check.fail('perception_error.seed', f'expected an integer, got {seed!r}')
    perception = PerceptionError(
        check.number(pe.get('rotation_deg', 0.0), 'perception_error.rotation_deg', 0.0),
        check.number(pe.get('translation_m', 0.0), 'perception_error.translation_m', 0.0),
        seed)
    if 'success' not in data:
        check.fail('success', 'required (a ground-truth joint travel or a pose goal)')
    success = _load_success(check, data['success'], objects)
    timeout_s = check.number(data.get('timeout_s', DEFAULT_TIMEOUT_S), 'timeout_s',
                             positive=True)
    sensor_set = data.get('sensor_set', 'ft_tactile')
    if sensor_set not in _SENSOR_SETS:
        check.fail('sensor_set', f'expected one of {", ".join(_SENSOR_SETS)}, '
                                 f'got {sensor_set!r}')
    if request is not None and 'hand' in data:
        check.fail('hand', 'give the hand inside request')
    return Scenario(name, Path(source), objects, robot, request, task, object_task,
                    object_task_object, perception, success, timeout_s,
                    str(data.get('description', '')), sensor_set, dict(data),
                    object_task_travel=object_task_travel)


def load_object_models(refs: Sequence[str], poses: Sequence[float] = ()) -> list[ObjectModel]:
    """Object models by name (config/objects/) or path; `poses` is empty or 6 numbers
    (x y z roll pitch yaw) per object overriding its world pose (the node parameter form).
    Raises ValueError on a pose list of the wrong length, ObjectModelError on a bad model."""
    if poses and len(poses) != 6 * len(refs):
        raise ValueError(f'object poses: expected 6 numbers (x y z roll pitch yaw) per object '
                         f'({6 * len(refs)}), got {len(poses)}')
    models = []
    for i, ref in enumerate(refs):
        model = load_object_model(resolve_named('objects', ref))
        if poses:
            model = model.with_world_pose(se3_from_xyz_rpy(poses[6 * i:6 * i + 3],
                                                           poses[6 * i + 3:6 * i + 6]))
        models.append(model)
    return models


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a scenario by name (config/scenarios/<name>.yaml) or path; errors name the
    file and the field."""
    try:
        path = resolve_named('scenarios', name_or_path)
    except FileNotFoundError as err:
        raise ScenarioError(str(err)) from None
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as err:
        raise ScenarioError(f'{path}: cannot read scenario ({err.strerror})') from None
    except yaml.YAMLError as err:
        raise ScenarioError(f'{path}: not valid YAML ({err})') from None
    return scenario_from_dict(data, path, path.parent)


# --- believed poses ---------------------------------------------------------------------------
def perturb_pose(world_M_object: pin.SE3, rotation_deg: float, translation_m: float,
                 rng: np.random.Generator, exact: bool = False) -> pin.SE3:
    """A believed pose: the true `world_M_object` composed with an error, a rotation about
    a uniformly random axis through O and a translation in a uniformly random direction
    (world axes). Bounded (default): the angle is uniform in +-`rotation_deg` and the
    length in [0, `translation_m`]; `exact`: exactly those magnitudes (the lockstep tests'
    "3 deg / 1 cm"). Zero bounds return the true pose; `rng` is the caller's."""
    if rotation_deg < 0 or translation_m < 0:
        raise ValueError(f'perturb_pose: bounds must be >= 0, got {rotation_deg}, '
                         f'{translation_m}')
    axis = rng.normal(size=3)
    axis /= max(np.linalg.norm(axis), 1e-12)
    direction = rng.normal(size=3)
    direction /= max(np.linalg.norm(direction), 1e-12)
    angle = math.radians(rotation_deg) * (1.0 if exact else rng.uniform(-1.0, 1.0))
    length = translation_m * (1.0 if exact else rng.uniform(0.0, 1.0))
    return pin.SE3(pin.exp3(axis * angle) @ world_M_object.rotation,
                   world_M_object.translation + length * direction)


# --- judging ---------------------------------------------------------------------------------
def success_checks(success: SuccessCriterion, *, task_done: bool,
                   joint_travel: float | None = None, peak_force_along_task: float = 0.0,
                   force_cap: float | None = None,
                   world_M_object_final: pin.SE3 | None = None) -> dict[str, bool]:
    """The named checks of a scenario's success block on ground truth (all must hold):
    task_done; joint_travel >= at_least; force cap reached (peak force along the task
    direction >= reach_fraction * cap) and not exceeded (<= (1 + max_overshoot) * cap);
    the pose goal within its tolerances."""
    checks = {'task_done': bool(task_done)}
    if success.joint is not None:
        checks['joint_travel'] = joint_travel is not None and \
            joint_travel >= float(success.at_least)
    if success.force_cap is not None:
        fc = success.force_cap
        if force_cap is None or force_cap <= 0:
            checks['force_cap_reached'] = False
        else:
            checks['force_cap_reached'] = peak_force_along_task >= fc.reach_fraction * force_cap
            checks['force_cap_not_exceeded'] = \
                peak_force_along_task <= (1.0 + fc.max_overshoot) * force_cap
    if success.pose_goal is not None:
        goal = success.pose_goal
        if world_M_object_final is None:
            checks['pose_goal'] = False
        else:
            err_m, err_deg = pose_goal_error(goal, world_M_object_final)
            checks['pose_goal'] = bool(err_m <= goal.position_tol_m and
                                       err_deg <= goal.rotation_tol_deg)
    return checks


def pose_goal_error(goal: PoseGoal, world_M_object: pin.SE3) -> tuple[float, float]:
    """(m, deg) of the object's frame O from the goal: the translation and the rotation
    angle of goal_M_object."""
    goal_M_object = goal.world_M_goal.actInv(world_M_object)
    return (float(np.linalg.norm(goal_M_object.translation)),
            math.degrees(float(np.linalg.norm(pin.log3(goal_M_object.rotation)))))


class LiftJudge:
    """Judges a `LiftGoal` from ground-truth samples (the emulator's body pose of the object
    and the true hand frame), the same in-process (sim/lockstep.py) and through ROS
    (cli/monitor.py, from `sim/objects/<name>/pose`), so the two transports cannot disagree.

    `observe` every sample; the hold starts at the first sample with `done` (the task
    controller reported done: the lift has ended) and lasts `goal.hold_s`. Over the hold:
    the lowest rise of O above its start (world z) and the largest motion of O in the hand
    frame from where it sat when the hold began (slip in the hand; the rotation is reported
    too). Before the hold only the peak rise is tracked."""

    def __init__(self, goal: LiftGoal, world_M_object0: pin.SE3):
        self.goal = goal
        self.z0 = float(world_M_object0.translation[2])
        self.t_hold: float | None = None
        self.held_s = 0.0
        self.peak_rise_m = 0.0
        self.hold_rise_m: float | None = None
        self.slip_m = 0.0
        self.slip_deg = 0.0
        self._h_M_o0: pin.SE3 | None = None

    def observe(self, t: float, world_M_object: pin.SE3, world_M_hand: pin.SE3,
                done: bool) -> None:
        """One ground-truth sample at time t (s)."""
        rise = float(world_M_object.translation[2]) - self.z0
        self.peak_rise_m = max(self.peak_rise_m, rise)
        if not done and self.t_hold is None:
            return
        h_M_o = world_M_hand.actInv(world_M_object)
        if self.t_hold is None:
            self.t_hold, self._h_M_o0 = float(t), h_M_o
        if t - self.t_hold > self.goal.hold_s + 1e-9:
            return                                   # the hold is over: later motion is not judged
        self.held_s = float(t) - self.t_hold
        self.hold_rise_m = rise if self.hold_rise_m is None else min(self.hold_rise_m, rise)
        moved = self._h_M_o0.actInv(h_M_o)
        self.slip_m = max(self.slip_m, float(np.linalg.norm(moved.translation)))
        self.slip_deg = max(self.slip_deg,
                            math.degrees(float(np.linalg.norm(pin.log3(moved.rotation)))))

    def checks(self) -> dict[str, bool]:
        """lift_height: the lowest rise over the hold >= height_m; lift_held: the hold
        lasted hold_s (the run went on that long after done); lift_no_slip: slip < slip_m."""
        g = self.goal
        return {'lift_height': self.hold_rise_m is not None and
                self.hold_rise_m >= g.height_m,
                'lift_held': self.t_hold is not None and self.held_s >= g.hold_s - 1e-6,
                'lift_no_slip': self.t_hold is not None and self.slip_m < g.slip_m}

    def summary(self) -> dict[str, Any]:
        """The measured figures (m, deg, s) for the result dict / the JSON summary."""
        return {'lift_object': self.goal.object,
                'lift_rise_m': self.hold_rise_m, 'lift_peak_rise_m': self.peak_rise_m,
                'lift_slip_m': self.slip_m, 'lift_slip_deg': self.slip_deg,
                'lift_held_s': self.held_s}

