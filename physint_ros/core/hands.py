"""Hand configs and hand adaptors (001 §5.1, Fig. 10; DESIGN.md, Planner contract).

A hand adaptor maps each ideal preshape (physint_ros.core.preshapes) onto a posture of a
real hand: its joint targets, its closing targets and its hand frame EMH (in the flange
frame `ee`). It also carries what the planner and the F/T compensation need from the hand:
finger thickness (the gap test), size-class thresholds, mass and centre of mass.

`config/hands/<name>.yaml` holds real hands (barrett, parallel_jaw). The `ideal` hand is
built here: identity mapping, hand frames from the ideal preshape definitions.

Keys the planner does not read (geometry, joint_limits, ...) are left to the emulator and
are not checked here; the keys it reads are checked strictly, with errors naming the file
and the field.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
import os
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pinocchio as pin
import yaml

from physint_ros.core.preshapes import IDEAL_PRESHAPES
from physint_ros.core.se3 import se3_from_xyz_rpy
from physint_ros.resources import resolve_named

IDEAL = 'ideal'
IDEAL_FINGER_THICKNESS = 0.025  # m, DESIGN.md's Barrett default


class HandConfigError(ValueError):
    """An invalid hand config; the message names the file and the field."""


@dataclass(frozen=True)
class SizeThresholds:
    """Size-class thresholds (DESIGN.md, Planner contract; metres unless stated).

    elongated_ratio: longest extent >= ratio x the second -> elongated (also the panel test:
    the second >= ratio x the smallest). compact_max: not elongated and longest <= this ->
    compact. liftable_max: a free part up to this size is liftable, and a rigid child up to it
    can be a fixed handle. small_max: a liftable up to this is small. handle_max: the longest
    an elongated part on a revolute joint may be to count as a door handle (a hand-size box).
    """

    elongated_ratio: float = 3.0
    compact_max: float = 0.08
    liftable_max: float = 0.30
    small_max: float = 0.06
    handle_max: float = 0.45


@dataclass(frozen=True)
class Posture:
    """One real posture: preshape joint targets, closing targets (rad or m), EMH."""

    name: str
    joints: Mapping[str, float]
    close: Mapping[str, float]
    eMh: pin.SE3


@dataclass(frozen=True)
class HandAdaptor:
    """A hand config plus the ideal-preshape -> posture mapping (001 §5.1 hand adaptor)."""

    name: str
    source: str
    finger_thickness: float                       # m
    thresholds: SizeThresholds
    mass: float                                   # kg beyond the F/T sensor
    center_of_mass: np.ndarray                    # m, in the ft_sensor frame
    mapping: Mapping[str, str]                    # ideal preshape -> posture name
    postures: Mapping[str, Posture]
    ft_sensor: pin.SE3 = field(default_factory=pin.SE3.Identity)  # eeMft
    # action -> {ideal preshape -> posture}: overrides of `mapping` for one object action
    # (a lift encloses a whole box: config/hands/barrett.yaml action_adaptor)
    action_mapping: Mapping[str, Mapping[str, str]] = field(default_factory=dict)

    def posture_name(self, preshape: str, action: str | None = None) -> str:
        """The posture this hand adopts for an ideal preshape, for `action` when the hand
        config overrides the mapping for that action."""
        override = self.action_mapping.get(action, {}) if action is not None else {}
        if preshape in override:
            return override[preshape]
        try:
            return self.mapping[preshape]
        except KeyError:
            raise ValueError(f'{self.source}: hand {self.name!r} has no mapping for preshape '
                             f'{preshape!r} (mapped: {", ".join(self.mapping)})') from None

    def posture(self, preshape: str, action: str | None = None) -> Posture:
        return self.postures[self.posture_name(preshape, action)]

    def joint_targets(self, preshape: str) -> dict[str, float]:
        """Preshape joint targets (rad or m), set before the approach."""
        return dict(self.posture(preshape).joints)

    def close_targets(self, preshape: str) -> dict[str, float]:
        """Where the fingers go when told to close (they stop on contact)."""
        return dict(self.posture(preshape).close)

    def eMh(self, preshape: str) -> pin.SE3:
        """Hand frame H of the adapted posture in the flange frame `ee`."""
        return self.posture(preshape).eMh


# --- the ideal hand ------------------------------------------------------------------------
def ideal_hand() -> HandAdaptor:
    """The ideal hand of 001 §5.1: every ideal preshape is its own posture."""
    postures = {name: Posture(name, {}, {}, p.ideal_eMh) for name, p in IDEAL_PRESHAPES.items()}
    return HandAdaptor(IDEAL, '<ideal hand>', IDEAL_FINGER_THICKNESS, SizeThresholds(), 0.0,
                       np.zeros(3), {name: name for name in IDEAL_PRESHAPES}, postures)


_IDEAL = ideal_hand()


# --- loading and validation ----------------------------------------------------------------
def _fail(source: str, where: str, message: str) -> None:
    raise HandConfigError(f'{source}: {where}: {message}')


def _number(source: str, value: Any, where: str, positive: bool = False,
            nonnegative: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value):
        _fail(source, where, f'expected a finite number, got {value!r}')
    if positive and value <= 0:
        _fail(source, where, f'must be > 0, got {value!r}')
    if nonnegative and value < 0:
        _fail(source, where, f'must be >= 0, got {value!r}')
    return float(value)


def _vector(source: str, value: Any, n: int, where: str) -> np.ndarray:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        _fail(source, where, f'expected a list of {n} numbers, got {value!r}')
    return np.array([_number(source, v, f'{where}[{i}]') for i, v in enumerate(value)])


def _mapping(source: str, value: Any, where: str) -> Mapping:
    if not isinstance(value, Mapping):
        _fail(source, where, f'expected a mapping, got {type(value).__name__} {value!r}')
    return value


def _pose(source: str, value: Any, where: str) -> pin.SE3:
    value = _mapping(source, value, where)
    unknown = sorted(set(value) - {'xyz', 'rpy'})
    if unknown:
        _fail(source, where, f'unknown field(s) {", ".join(map(str, unknown))} '
                             f'(allowed: rpy, xyz)')
    xyz = _vector(source, value.get('xyz', [0, 0, 0]), 3, f'{where}.xyz')
    rpy = _vector(source, value.get('rpy', [0, 0, 0]), 3, f'{where}.rpy')
    return se3_from_xyz_rpy(xyz, rpy)


def _targets(source: str, value: Any, where: str) -> dict[str, float]:
    value = _mapping(source, value, where)
    out = {}
    for joint, target in value.items():
        if not isinstance(joint, str) or not joint:
            _fail(source, where, f'joint names must be non-empty strings, got {joint!r}')
        out[joint] = _number(source, target, f'{where}.{joint}')
    return out


def hand_from_dict(data: Any, source: str = '<dict>') -> HandAdaptor:
    """Validate a hand config mapping and build its adaptor.

    Required: finger_thickness (> 0), mass (>= 0), center_of_mass [3], adaptor (every ideal
    preshape -> a posture name defined in postures), postures (each with joints, optional
    close, hand_frame {xyz, rpy}). Optional: name, size_thresholds, ft_sensor.
    Raises HandConfigError naming `source` and the field.
    """
    data = _mapping(source, data, 'hand config')
    for key in ('finger_thickness', 'mass', 'center_of_mass', 'adaptor', 'postures'):
        if key not in data:
            _fail(source, key, 'required')
    name = data.get('name', Path(source).stem)
    if not isinstance(name, str) or not name:
        _fail(source, 'name', f'expected a non-empty string, got {name!r}')
    thickness = _number(source, data['finger_thickness'], 'finger_thickness', positive=True)
    mass = _number(source, data['mass'], 'mass', nonnegative=True)
    com = _vector(source, data['center_of_mass'], 3, 'center_of_mass')

    raw_thresholds = _mapping(source, data.get('size_thresholds', {}), 'size_thresholds')
    allowed = set(SizeThresholds.__dataclass_fields__)
    unknown = sorted(set(raw_thresholds) - allowed)
    if unknown:
        _fail(source, 'size_thresholds', f'unknown field(s) {", ".join(map(str, unknown))} '
                                         f'(allowed: {", ".join(sorted(allowed))})')
    thresholds = SizeThresholds(**{
        k: _number(source, v, f'size_thresholds.{k}', positive=True)
        for k, v in raw_thresholds.items()})
    if thresholds.elongated_ratio <= 1.0:
        _fail(source, 'size_thresholds.elongated_ratio',
              f'must be > 1, got {thresholds.elongated_ratio}')
    if thresholds.small_max > thresholds.liftable_max:
        _fail(source, 'size_thresholds.small_max',
              f'must be <= liftable_max ({thresholds.liftable_max}), got {thresholds.small_max}')

    raw_postures = _mapping(source, data['postures'], 'postures')
    if not raw_postures:
        _fail(source, 'postures', 'expected at least one posture')
    postures = {}
    for pname, raw in raw_postures.items():
        where = f'postures.{pname}'
        raw = _mapping(source, raw, where)
        if 'joints' not in raw:
            _fail(source, f'{where}.joints', 'required (the preshape joint targets)')
        if 'hand_frame' not in raw:
            _fail(source, f'{where}.hand_frame', 'required (EMH of the posture, {xyz, rpy})')
        joints = _targets(source, raw['joints'], f'{where}.joints')
        close = _targets(source, raw.get('close') or {}, f'{where}.close')
        postures[str(pname)] = Posture(str(pname), joints, close,
                                       _pose(source, raw['hand_frame'], f'{where}.hand_frame'))

    raw_adaptor = _mapping(source, data['adaptor'], 'adaptor')
    unknown = sorted(set(raw_adaptor) - set(IDEAL_PRESHAPES))
    if unknown:
        _fail(source, 'adaptor', f'unknown ideal preshape(s) {", ".join(map(str, unknown))} '
                                 f'(known: {", ".join(IDEAL_PRESHAPES)})')
    missing = [p for p in IDEAL_PRESHAPES if p not in raw_adaptor]
    if missing:
        _fail(source, 'adaptor', f'no posture for ideal preshape(s) {", ".join(missing)}')
    for preshape, posture in raw_adaptor.items():
        if posture not in postures:
            _fail(source, f'adaptor.{preshape}', f'unknown posture {posture!r} '
                                                 f'(postures: {", ".join(postures)})')
    ft_sensor = _pose(source, data['ft_sensor'], 'ft_sensor') if 'ft_sensor' in data \
        else pin.SE3.Identity()
    action_mapping = _action_adaptor(source, data.get('action_adaptor') or {}, postures)
    return HandAdaptor(name, source, thickness, thresholds, mass, com, dict(raw_adaptor),
                       postures, ft_sensor, action_mapping)


def _action_adaptor(source: str, value: Any, postures: Mapping[str, Posture]
                    ) -> dict[str, dict[str, str]]:
    """`action_adaptor: {action: {ideal preshape: posture}}`: per-action overrides of the
    adaptor (a lift needs postures that open over a whole box). Every preshape must be an
    ideal one and every posture defined; the action is any object action name."""
    value = _mapping(source, value, 'action_adaptor')
    out: dict[str, dict[str, str]] = {}
    for action, mapping in value.items():
        where = f'action_adaptor.{action}'
        if not isinstance(action, str) or not action:
            _fail(source, 'action_adaptor', f'action names must be non-empty strings, '
                                            f'got {action!r}')
        mapping = _mapping(source, mapping, where)
        for preshape, posture in mapping.items():
            if preshape not in IDEAL_PRESHAPES:
                _fail(source, f'{where}.{preshape}', f'unknown ideal preshape '
                                                     f'(known: {", ".join(IDEAL_PRESHAPES)})')
            if posture not in postures:
                _fail(source, f'{where}.{preshape}', f'unknown posture {posture!r} '
                                                     f'(postures: {", ".join(postures)})')
        out[action] = {str(k): str(v) for k, v in mapping.items()}
    return out


_CACHE: dict[tuple, tuple[tuple, HandAdaptor]] = {}


def _resolve(name_or_path: str | os.PathLike, hands_dir: str | os.PathLike | None) -> Path:
    """hands_dir/<name>[.yaml] when hands_dir is given, else a path or config/hands/<name>."""
    if hands_dir is not None:
        stem = str(name_or_path).removesuffix('.yaml')
        tried = []
        for candidate in (Path(hands_dir) / f'{stem}.yaml', Path(name_or_path)):
            tried.append(str(candidate))
            if candidate.is_file():
                return candidate
        raise HandConfigError(f'no hand config {str(name_or_path)!r} '
                              f'(looked at: {", ".join(tried)})')
    try:
        return resolve_named('hands', name_or_path)
    except FileNotFoundError as err:
        raise HandConfigError(str(err).replace('no hands file', 'no hand config')) from None


def load_hand(name_or_path: str | os.PathLike = 'barrett',
              hands_dir: str | os.PathLike | None = None) -> HandAdaptor:
    """The adaptor of a hand: 'ideal', a name in `hands_dir` (default config/hands/), or a
    path to a hand YAML. Parsed once per file version (path, mtime, size).

    Raises HandConfigError for a missing, unreadable or invalid file.
    """
    if str(name_or_path) == IDEAL:
        return _IDEAL
    key = (str(name_or_path), None if hands_dir is None else str(hands_dir))
    cached = _CACHE.get(key)
    if cached is not None:
        path = cached[1].source
        try:
            st = os.stat(path)
            if (st.st_mtime_ns, st.st_size) == cached[0]:
                return cached[1]
        except OSError:
            pass
    path = _resolve(name_or_path, hands_dir)
    try:
        st = os.stat(path)
        text = Path(path).read_text()
    except OSError as err:
        raise HandConfigError(f'{path}: cannot read hand config ({err.strerror})') from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise HandConfigError(f'{path}: not valid YAML ({err})') from None
    adaptor = hand_from_dict(data, str(path))
    _CACHE[key] = ((st.st_mtime_ns, st.st_size), adaptor)
    return adaptor
