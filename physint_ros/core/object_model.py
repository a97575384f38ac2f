"""Box-tree object models (DESIGN.md, Object model; 001 §5.2.1; 000 §IV-A).

An object is a tree of boxes. Each part has its own frame at the box centre, a pose in
its parent's frame (with every joint at zero), an optional joint to its parent, and an
optional declared class. The object frame O is the root part's frame; the model's `pose`
places the root's parent frame (the world side of a root joint) in the world.

Joint convention: for a joint of type revolute with unit `axis` a and `origin` p (both in
the part frame), parentMpart(q) = parentMpart(0) · T(p) · R(a, q) · T(-p); for prismatic,
parentMpart(q) = parentMpart(0) · T(a q).
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

import numpy as np
import pinocchio as pin
import yaml

from physint_ros.core.se3 import se3_from_xyz_rpy

JOINT_TYPES = ('revolute', 'prismatic', 'fixed')
PART_CLASSES = ('door_handle', 'fixed_handle', 'button', 'knob', 'slider', 'door', 'liftable',
                'fixed')
_MODEL_KEYS = {'name', 'pose', 'parts', 'description'}
_PART_KEYS = {'name', 'parent', 'size', 'pose', 'joint', 'class', 'dynamics'}
_JOINT_KEYS = {'type', 'axis', 'origin', 'range'}
_DYNAMICS_KEYS = {'damping', 'friction', 'spring', 'rest', 'mass', 'stop_stiffness'}
_POSE_KEYS = {'xyz', 'rpy'}


class ObjectModelError(ValueError):
    """An invalid object model; the message names the file, the part and the field."""


@dataclass(frozen=True)
class Joint:
    """A one-DOF (or fixed) link between a part and its parent (or the world, for a root)."""

    type: str
    axis: np.ndarray = field(default_factory=lambda: np.zeros(3))    # unit, in the part frame
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))  # point on the axis (m)
    range: tuple[float, float] | None = None                          # rad or m

    @property
    def moves(self) -> bool:
        return self.type != 'fixed'

    def motion(self, q: float) -> pin.SE3:
        """partAtZero M partAtQ: the displacement of the part frame at joint value q."""
        if self.type == 'revolute':
            part_M_pivot = pin.SE3(np.eye(3), self.origin)     # a frame on the axis
            pivot_M_turned = pin.SE3(pin.exp3(self.axis * q), np.zeros(3))
            return part_M_pivot * pivot_M_turned * part_M_pivot.inverse()
        if self.type == 'prismatic':
            return pin.SE3(np.eye(3), self.axis * q)
        return pin.SE3.Identity()

    def to_dict(self) -> dict:
        out: dict[str, Any] = {'type': self.type}
        if self.moves:
            out['axis'] = self.axis.tolist()
            out['origin'] = self.origin.tolist()
        if self.range is not None:
            out['range'] = list(self.range)
        return out


@dataclass(frozen=True)
class Dynamics:
    """Emulator-only mechanics of a part's joint (and the part's mass when free).

    damping (N·s/m or N·m·s/rad), friction (Coulomb friction loss, N or N·m),
    spring (stiffness, N/m or N·m/rad) toward `rest` (m or rad), mass (kg, None: from a
    default density), stop_stiffness (stiffness of the joint-range stop, None: MuJoCo's).
    """

    damping: float = 0.0
    friction: float = 0.0
    spring: float = 0.0
    rest: float = 0.0
    mass: float | None = None
    stop_stiffness: float | None = None

    def to_dict(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if v not in (None,)}


@dataclass(frozen=True)
class Part:
    """One box: full extents `size` (m), pose `parent_M_part` at joint zero."""

    name: str
    parent: str | None
    size: np.ndarray
    parent_M_part: pin.SE3
    joint: Joint | None = None
    declared_class: str | None = None
    dynamics: Dynamics = field(default_factory=Dynamics)

    @property
    def half(self) -> np.ndarray:
        return self.size / 2.0


class ObjectModel:
    """A validated box tree. Parts are kept in file order; the root comes first."""

    def __init__(self, name: str, world_M_base: pin.SE3, parts: Sequence[Part],
                 source: str = '<dict>', description: str = ''):
        self.name = name
        self.world_M_base = world_M_base
        self.source = source
        self.description = description
        self._parts = {p.name: p for p in parts}
        self._children: dict[str, list[str]] = {p.name: [] for p in parts}
        for p in parts:
            if p.parent is not None:
                self._children[p.parent].append(p.name)
        self.root = next(p.name for p in parts if p.parent is None)
        self._object_M_part: dict[str, pin.SE3] = {}

    # --- structure -------------------------------------------------------------------
    def __iter__(self) -> Iterator[Part]:
        return iter(self._parts.values())

    def __len__(self) -> int:
        return len(self._parts)

    def __contains__(self, name: str) -> bool:
        return name in self._parts

    @property
    def part_names(self) -> list[str]:
        return list(self._parts)

    def part(self, name: str) -> Part:
        """The part called `name`; ObjectModelError listing the known parts otherwise."""
        try:
            return self._parts[name]
        except KeyError:
            raise ObjectModelError(f'{self.source}: object {self.name!r} has no part {name!r} '
                                   f'(parts: {", ".join(self._parts)})') from None

    def children(self, name: str) -> list[Part]:
        return [self._parts[c] for c in self._children[self.part(name).name]]

    def parent(self, name: str) -> Part | None:
        parent = self.part(name).parent
        return None if parent is None else self._parts[parent]

    def ancestors(self, name: str) -> list[Part]:
        """The part itself, then its parent, ..., up to the root."""
        chain = [self.part(name)]
        while chain[-1].parent is not None:
            chain.append(self._parts[chain[-1].parent])
        return chain

    def jointed_ancestor(self, name: str) -> Part | None:
        """The part or its nearest ancestor with a moving joint (None when all are fixed)."""
        for p in self.ancestors(name):
            if p.joint is not None and p.joint.moves:
                return p
        return None

    def descendants(self, name: str) -> list[Part]:
        out, stack = [], list(self._children[self.part(name).name])
        while stack:
            child = stack.pop(0)
            out.append(self._parts[child])
            stack.extend(self._children[child])
        return out

    # --- kinematics ------------------------------------------------------------------
    def object_M_part(self, name: str) -> pin.SE3:
        """Pose of a part frame in O (the root's frame) with every joint at zero."""
        if name not in self._object_M_part:
            part = self.part(name)
            if part.parent is None:
                self._object_M_part[name] = pin.SE3.Identity()
            else:
                self._object_M_part[name] = self.object_M_part(part.parent) * part.parent_M_part
        return self._object_M_part[name]

    def world_M_object(self) -> pin.SE3:
        """Pose of O in the world at joint zero (model pose · root pose)."""
        return self.world_M_base * self._parts[self.root].parent_M_part

    def object_M_part_at(self, name: str, q: Mapping[str, float]) -> pin.SE3:
        """Pose of a part in O's zero-configuration frame with joint values `q` by part name
        (missing joints at zero). A root joint moves the whole object, O included."""
        o_M_p = pin.SE3.Identity()
        for p in reversed(self.ancestors(name)):
            step = pin.SE3.Identity() if p.parent is None else p.parent_M_part
            if p.joint is not None:
                step = step * p.joint.motion(float(q.get(p.name, 0.0)))
            o_M_p = o_M_p * step
        return o_M_p

    def with_world_pose(self, world_M_base: pin.SE3) -> 'ObjectModel':
        """The same model placed elsewhere in the world (scenario override)."""
        return ObjectModel(self.name, world_M_base, list(self._parts.values()), self.source,
                           self.description)

    # --- serialisation ---------------------------------------------------------------
    def to_dict(self) -> dict:
        """The YAML mapping (DESIGN.md format) of this model; round-trips through from_dict."""
        parts = []
        for p in self:
            entry: dict[str, Any] = {'name': p.name, 'size': p.size.tolist()}
            if p.parent is not None:
                entry['parent'] = p.parent
            entry['pose'] = _pose_dict(p.parent_M_part)
            if p.joint is not None:
                entry['joint'] = p.joint.to_dict()
            if p.declared_class is not None:
                entry['class'] = p.declared_class
            if p.dynamics != Dynamics():
                entry['dynamics'] = p.dynamics.to_dict()
            parts.append(entry)
        out = {'name': self.name, 'pose': _pose_dict(self.world_M_base), 'parts': parts}
        if self.description:
            out['description'] = self.description
        return out


def _pose_dict(iMj: pin.SE3) -> dict:
    return {'xyz': [float(v) for v in iMj.translation],
            'rpy': [float(v) for v in pin.rpy.matrixToRpy(iMj.rotation)]}


# --- loading and validation ----------------------------------------------------------------
class _Checker:
    """Builds error messages of the form `<file>: part 'handle': joint.axis: ...`."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, where: str, message: str) -> None:
        raise ObjectModelError(f'{self.source}: {where}: {message}')

    def keys(self, data: Any, allowed: set, where: str) -> Mapping:
        if not isinstance(data, Mapping):
            self.fail(where, f'expected a mapping, got {type(data).__name__}')
        unknown = sorted(set(data) - allowed)
        if unknown:
            self.fail(where, f'unknown field(s) {", ".join(map(str, unknown))} '
                             f'(allowed: {", ".join(sorted(allowed))})')
        return data

    def vector(self, data: Any, n: int, where: str) -> np.ndarray:
        if isinstance(data, (str, bytes)) or not isinstance(data, Sequence) or len(data) != n:
            self.fail(where, f'expected a list of {n} numbers, got {data!r}')
        try:
            out = np.array([float(v) for v in data], dtype=float)
        except (TypeError, ValueError):
            self.fail(where, f'expected a list of {n} numbers, got {data!r}')
        if any(isinstance(v, bool) for v in data) or not np.all(np.isfinite(out)):
            self.fail(where, f'expected {n} finite numbers, got {data!r}')
        return out

    def number(self, data: Any, where: str) -> float:
        if isinstance(data, bool) or not isinstance(data, (int, float)) or \
                not math.isfinite(data):
            self.fail(where, f'expected a finite number, got {data!r}')
        return float(data)

    def pose(self, data: Any, where: str) -> pin.SE3:
        data = self.keys(data, _POSE_KEYS, where)
        xyz = self.vector(data.get('xyz', [0, 0, 0]), 3, f'{where}.xyz')
        rpy = self.vector(data.get('rpy', [0, 0, 0]), 3, f'{where}.rpy')
        return se3_from_xyz_rpy(xyz, rpy)


def _load_joint(check: _Checker, data: Any, where: str) -> Joint:
    data = check.keys(data, _JOINT_KEYS, where)
    jtype = data.get('type')
    if jtype not in JOINT_TYPES:
        check.fail(f'{where}.type', f'expected one of {", ".join(JOINT_TYPES)}, got {jtype!r}')
    axis = np.zeros(3)
    origin = check.vector(data.get('origin', [0, 0, 0]), 3, f'{where}.origin')
    if jtype != 'fixed':
        if 'axis' not in data:
            check.fail(f'{where}.axis', f'required for a {jtype} joint')
        axis = check.vector(data['axis'], 3, f'{where}.axis')
        norm = float(np.linalg.norm(axis))
        if norm < 1e-9:
            check.fail(f'{where}.axis', f'must be non-zero, got {data["axis"]!r}')
        axis = axis / norm
    rng = None
    if 'range' in data:
        lo, hi = check.vector(data['range'], 2, f'{where}.range')
        if not lo < hi:
            check.fail(f'{where}.range', f'expected [lower, upper] with lower < upper, '
                                         f'got {data["range"]!r}')
        if not lo <= 0.0 <= hi:
            check.fail(f'{where}.range', f'must contain 0 (the modelled configuration), '
                                         f'got {data["range"]!r}')
        rng = (float(lo), float(hi))
    return Joint(jtype, axis, origin, rng)


def _load_dynamics(check: _Checker, data: Any, where: str) -> Dynamics:
    data = check.keys(data, _DYNAMICS_KEYS, where)
    values = {}
    for key in _DYNAMICS_KEYS & set(data):
        values[key] = check.number(data[key], f'{where}.{key}')
        if key != 'rest' and values[key] < 0:
            check.fail(f'{where}.{key}', f'must be >= 0, got {data[key]!r}')
    if values.get('mass') == 0.0:
        check.fail(f'{where}.mass', 'must be > 0')
    return Dynamics(**values)


def object_model_from_dict(data: Any, source: str = '<dict>') -> ObjectModel:
    """Validate a model mapping (DESIGN.md format) and build the ObjectModel.

    Raises ObjectModelError naming `source`, the part and the field: unknown or duplicate
    part, unknown parent, cycle, several or no roots, non-positive size, zero axis, bad
    range, unknown class or joint type, unknown keys.
    """
    check = _Checker(source)
    data = check.keys(data, _MODEL_KEYS, 'model')
    name = data.get('name')
    if not isinstance(name, str) or not name or '/' in name:
        check.fail('name', f'expected a non-empty name without "/", got {name!r}')
    world_M_base = check.pose(data.get('pose', {}), 'pose')
    raw_parts = data.get('parts')
    if not isinstance(raw_parts, list) or not raw_parts:
        check.fail('parts', 'expected a non-empty list of parts')
    parts: list[Part] = []
    seen: set[str] = set()
    for i, raw in enumerate(raw_parts):
        label = raw.get('name') if isinstance(raw, Mapping) else None
        where = f'part {label!r}' if isinstance(label, str) else f'parts[{i}]'
        raw = check.keys(raw, _PART_KEYS, where)
        if not isinstance(label, str) or not label or '/' in label:
            check.fail(f'{where}.name', f'expected a non-empty name without "/", got {label!r}')
        if label in seen:
            check.fail(f'{where}.name', 'duplicate part name')
        seen.add(label)
        parent = raw.get('parent')
        if parent is not None and not isinstance(parent, str):
            check.fail(f'{where}.parent', f'expected a part name, got {parent!r}')
        if 'size' not in raw:
            check.fail(f'{where}.size', 'required (full extents x y z in metres)')
        size = check.vector(raw['size'], 3, f'{where}.size')
        if np.any(size <= 0):
            check.fail(f'{where}.size', f'every extent must be > 0, got {raw["size"]!r}')
        pose = check.pose(raw.get('pose', {}), f'{where}.pose')
        joint = _load_joint(check, raw['joint'], f'{where}.joint') if 'joint' in raw else None
        declared = raw.get('class')
        if declared is not None and declared not in PART_CLASSES:
            check.fail(f'{where}.class',
                       f'unknown class {declared!r} (known: {", ".join(PART_CLASSES)})')
        dynamics = _load_dynamics(check, raw['dynamics'], f'{where}.dynamics') \
            if 'dynamics' in raw else Dynamics()
        parts.append(Part(label, parent, size, pose, joint, declared, dynamics))

    roots = [p.name for p in parts if p.parent is None]
    if len(roots) != 1:
        check.fail('parts', f'expected exactly one root part (no parent), got {roots}')
    names = {p.name for p in parts}
    for p in parts:
        if p.parent is not None and p.parent not in names:
            check.fail(f'part {p.name!r}.parent', f'unknown parent {p.parent!r}')
    by_name = {p.name: p for p in parts}
    for p in parts:  # cycle detection: walking up must reach the root within len(parts)
        node, steps = p, 0
        while node.parent is not None:
            node, steps = by_name[node.parent], steps + 1
            if steps > len(parts):
                check.fail(f'part {p.name!r}.parent', 'the parent chain forms a cycle')
    # The root first, so the tree can be built in order.
    parts.sort(key=lambda p: p.parent is not None)
    return ObjectModel(name, world_M_base, parts, source, str(data.get('description', '')))


# Other file formats (URDF, MJCF) by suffix: the loader is registered from outside the core
# (physint_ros.importers, which needs MuJoCo's parser), so the core stays free of MuJoCo
# while every caller of load_object_model (scenarios, the model server, physint-plan, the
# emulator) accepts those files once the importers package is imported (physint_ros does).
ModelLoader = Callable[[Path], ObjectModel]
_MODEL_FORMATS: dict[str, ModelLoader] = {}
_EXTERNAL_FORMATS = {'.urdf': 'URDF', '.xml': 'MJCF'}


def register_model_format(suffix: str, loader: ModelLoader) -> None:
    """Make load_object_model read files ending in `suffix` (e.g. '.urdf') with `loader`,
    which returns a validated ObjectModel or raises ObjectModelError naming the file."""
    if not suffix.startswith('.') or suffix.lower() in ('.yaml', '.yml'):
        raise ValueError(f'register_model_format: expected a suffix such as ".urdf" other '
                         f'than .yaml, got {suffix!r}')
    _MODEL_FORMATS[suffix.lower()] = loader


def load_object_model(path: str | Path) -> ObjectModel:
    """Load and validate a model file; errors name the file. YAML (DESIGN.md format), or a
    registered format by suffix (URDF .urdf, MJCF .xml: converted on load)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in _MODEL_FORMATS:
        return _MODEL_FORMATS[suffix](path)
    if suffix in _EXTERNAL_FORMATS:
        raise ObjectModelError(f'{path}: a {_EXTERNAL_FORMATS[suffix]} model needs the '
                               f'importer (import physint_ros.importers)')
    try:
        text = path.read_text()
    except OSError as err:
        raise ObjectModelError(f'{path}: cannot read object model ({err.strerror})') from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ObjectModelError(f'{path}: not valid YAML ({err})') from None
    return object_model_from_dict(data, str(path))
