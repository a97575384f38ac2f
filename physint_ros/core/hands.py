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


CONTACTS = ('enclose', 'hook', 'face', 'point')
# Postures that touch the part with a surface (several contact points) or enclose it can
# turn it about the approach axis by friction; a hook or one fingertip (one point of a
# condim-3 box contact, no torsional friction) cannot.
TWIST_CONTACTS = ('enclose', 'face')


class GraspInfeasible(ValueError):
    """No posture of the hand can make the grasp; the message gives every reason."""


@dataclass(frozen=True)
class GraspFit:
    """What a posture must accommodate at a grasp (the planner measures it, 001 §5.4.1).

    width: the part's extent along X_G (the fingers' closing axis, X_H with HMG* = I);
    depth: its extent along Z_G (the approach axis); behind: the grasp face faces the part's
    parent, so the hand must reach into the clearance `gap` behind the part; twist: the task
    turns the part about Z_G (a knob), so the contact must carry a torque about its normal;
    room_past_g: how far the fingertips of an enclosing grasp may go past G along Z_G
    before they meet the parent face (half the part's depth plus the gap behind it, plus
    how far G may move out along the approach, to 2 mm short of the outer face).
    Lengths in metres.
    """

    width: float
    depth: float
    behind: bool = False
    gap: float = math.inf
    twist: bool = False
    room_past_g: float = math.inf   # m along Z_G from G to the parent face (enclosing)


@dataclass(frozen=True)
class Posture:
    """One real posture: preshape joint targets, closing targets (rad or m), EMH, and what
    the hand can do in it (None = no limit, the ideal hand).

    contact: how the posture touches the part (CONTACTS): `enclose` (fingers close on it:
    the grasp needs finger contact), `hook` (pads hooked behind it), `face` (the palm face
    pushes), `point` (one fingertip pushes). opening: the widest part along X_H it takes;
    depth: the deepest along Z_H; reach_behind: the clearance the posture needs to reach
    behind a part (None: it cannot, e.g. a palm push); center_of_mass: the hand's centre
    of mass in this posture (ft_sensor frame), for the F/T gravity compensation (curled
    fingers move it by up to 5 cm from the straight-finger value); reach_past_h: how far
    the finger reaches past H along +X_H (a side push with a fingertip: the planner keeps
    the tip off the part's parent face); tips_past_h: how far the fingertips of an
    enclosing posture reach past H along Z_H (they must not need to pass the parent face);
    contact_patch: the (X_H, Y_H) size of the face that pushes, centred on H (a palm: the
    planner slides G within it to keep the patch off the part's parent face).
    """

    name: str
    joints: Mapping[str, float]
    close: Mapping[str, float]
    eMh: pin.SE3
    contact: str | None = None
    opening: float | None = None
    depth: float | None = None
    reach_behind: float | None = None
    center_of_mass: np.ndarray | None = None   # m, ft_sensor frame; None: the hand's
    reach_past_h: float | None = None          # m the finger reaches past H along +X_H
    tips_past_h: float | None = None           # m the fingertips reach past H along +Z_H
    contact_patch: tuple[float, float] | None = None   # m, X_H x Y_H of the pushing face

    @property
    def needs_finger_contact(self) -> bool:
        """An enclosing grasp is made only when fingers close on the part."""
        return self.contact == 'enclose' or (self.contact is None and bool(self.close))

    def misfit(self, fit: GraspFit) -> str | None:
        """Why this posture cannot make the grasp `fit`, or None when it can."""
        tol = 1e-9
        if self.opening is not None and fit.width > self.opening + tol:
            return (f'the part is {1e3 * fit.width:.0f} mm wide along X_G, wider than its '
                    f'{1e3 * self.opening:.0f} mm opening')
        if self.depth is not None and fit.depth > self.depth + tol:
            return (f'the part is {1e3 * fit.depth:.0f} mm deep along Z_G, deeper than the '
                    f'{1e3 * self.depth:.0f} mm it takes')
        if fit.behind and self.contact is not None:
            if self.reach_behind is None:
                return 'the grasp face faces the parent and this posture cannot reach behind it'
            if fit.gap < self.reach_behind - tol:
                return (f'the {1e3 * fit.gap:.0f} mm gap behind the part is narrower than the '
                        f'{1e3 * self.reach_behind:.0f} mm it needs to reach behind')
        if self.tips_past_h is not None and fit.room_past_g < self.tips_past_h - tol:
            return (f'its fingertips reach {1e3 * self.tips_past_h:.0f} mm past H, the '
                    f'parent face is {1e3 * fit.room_past_g:.0f} mm past G')
        if fit.twist and self.contact is not None and self.contact not in TWIST_CONTACTS:
            return (f'a {self.contact} contact carries no torque about the approach axis '
                    f'(a turn needs {" or ".join(TWIST_CONTACTS)})')
        return None


@dataclass(frozen=True)
class PadSpec:
    """A fingertip tactile pad (config/hands/<hand>.yaml geometry.pad): the emulator's taxel
    grid and the estimator's pressure-to-depth model come from the same numbers."""

    rows: int
    cols: int
    pitch: float                  # m between taxel centres
    stiffness_kpa_per_mm: float   # pressure per penetration depth


@dataclass(frozen=True)
class HandAdaptor:
    """A hand config plus the ideal-preshape -> posture mapping (001 §5.1 hand adaptor)."""

    name: str
    source: str
    finger_thickness: float                       # m
    thresholds: SizeThresholds
    mass: float                                   # kg beyond the F/T sensor
    center_of_mass: np.ndarray                    # m, in the ft_sensor frame
    mapping: Mapping[str, str | tuple[str, ...]]  # ideal preshape -> posture name(s)
    postures: Mapping[str, Posture]
    ft_sensor: pin.SE3 = field(default_factory=pin.SE3.Identity)  # eeMft
    max_turn_rad: float | None = None             # the most one grasp turns a part (rad)
    # action -> {ideal preshape -> posture}: overrides of `mapping` for one object action
    # (a lift encloses a whole box: config/hands/barrett.yaml action_adaptor)
    action_mapping: Mapping[str, Mapping[str, str]] = field(default_factory=dict)
    pad: PadSpec | None = None                    # geometry.pad; None: a hand without pads
    finger_width: float = 0.0                     # geometry.finger_width (m); 0: not given
    distal_length: float = 0.0                    # geometry.distal_length (m); 0: not given
    # joints (rad) that turn the fingers outward past any preshape, clear of a part the
    # hand moves round (the grasp controller's regrasp); empty: the preshape's opening
    splay: Mapping[str, float] = field(default_factory=dict)

    def posture_names(self, preshape: str, action: str | None = None) -> tuple[str, ...]:
        """The postures this hand may adopt for an ideal preshape, in preference order (for
        `action` when the hand config overrides the mapping for that action)."""
        override = self.action_mapping.get(action, {}) if action is not None else {}
        if preshape in override:
            return (override[preshape],)
        try:
            names = self.mapping[preshape]
        except KeyError:
            raise ValueError(f'{self.source}: hand {self.name!r} has no mapping for preshape '
                             f'{preshape!r} (mapped: {", ".join(self.mapping)})') from None
        return (names,) if isinstance(names, str) else tuple(names)

    def posture_name(self, preshape: str, action: str | None = None) -> str:
        """The posture this hand adopts for an ideal preshape when nothing rules it out
        (the first of `adaptor.<preshape>`, or of the action's override)."""
        return self.posture_names(preshape, action)[0]

    def fitting(self, preshape: str, fit: GraspFit, action: str | None = None
                ) -> tuple[list[Posture], list[tuple[str, str]]]:
        """Every posture of `adaptor.<preshape>` (for `action`) that can make the grasp
        `fit`, in preference order, and (name, reason) for each that cannot."""
        ok, reasons = [], []
        for name in self.posture_names(preshape, action):
            why = self.postures[name].misfit(fit)
            if why is None:
                ok.append(self.postures[name])
            else:
                reasons.append((name, why))
        return ok, reasons

    def select(self, preshape: str, fit: GraspFit, name: str | None = None,
               action: str | None = None) -> tuple[Posture, list[str]]:
        """The first posture of `adaptor.<preshape>` that can make the grasp `fit` (001
        §5.1: the adaptor maps the ideal preshape onto what the real hand can do), or the
        one called `name` among them, and one note per posture passed over. Raises
        GraspInfeasible naming every reason."""
        ok, reasons = self.fitting(preshape, fit, action)
        if name is not None:
            ok = [p for p in ok if p.name == name]
            if not ok and name not in self.posture_names(preshape, action):
                reasons = [(name, f'not a posture of {preshape} '
                                  f'({", ".join(self.posture_names(preshape, action))})')]
            reasons = [r for r in reasons if r[0] == name]
        if ok:
            return ok[0], [f'{self.name} posture {n!r} passed over: {w}' for n, w in reasons]
        raise GraspInfeasible(f'hand {self.name!r} ({self.source}) cannot make the '
                              f'{preshape} grasp: ' +
                              '; '.join(f'posture {n!r}: {w}' for n, w in reasons))

    def posture(self, preshape: str, action: str | None = None) -> Posture:
        """The default posture of an ideal preshape (the first alternative)."""
        return self.postures[self.posture_name(preshape, action)]

    def joint_targets(self, preshape: str) -> dict[str, float]:
        """Preshape joint targets (rad or m), set before the approach."""
        return dict(self.posture(preshape).joints)

    def close_targets(self, preshape: str) -> dict[str, float]:
        """Where the fingers go when told to close (they stop on contact)."""
        return dict(self.posture(preshape).close)

    def posture_center_of_mass(self, posture: str) -> np.ndarray:
        """Centre of mass (ft_sensor frame, m) of the hand in `posture`: the posture's own
        when the config gives it, else the hand's (fingers straight)."""
        com = self.postures[posture].center_of_mass if posture in self.postures else None
        return np.array(self.center_of_mass if com is None else com, dtype=float)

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


def _capabilities(source: str, raw: Mapping, where: str) -> dict[str, Any]:
    """The optional capability fields of a posture (Posture docstring)."""
    out: dict[str, Any] = {}
    if 'contact' in raw:
        if raw['contact'] not in CONTACTS:
            _fail(source, f'{where}.contact', f'expected one of {", ".join(CONTACTS)}, got '
                                              f'{raw["contact"]!r}')
        out['contact'] = raw['contact']
    for key in ('opening', 'depth', 'reach_behind', 'reach_past_h', 'tips_past_h'):
        if raw.get(key) is not None:
            out[key] = _number(source, raw[key], f'{where}.{key}', positive=True)
    if raw.get('center_of_mass') is not None:
        out['center_of_mass'] = _vector(source, raw['center_of_mass'], 3,
                                        f'{where}.center_of_mass')
    if raw.get('contact_patch') is not None:
        patch = _vector(source, raw['contact_patch'], 2, f'{where}.contact_patch')
        if np.any(patch <= 0):
            _fail(source, f'{where}.contact_patch', f'expected two sizes > 0, got '
                                                    f'{patch.tolist()}')
        out['contact_patch'] = (float(patch[0]), float(patch[1]))
    return out


def _adaptor_entry(source: str, names: Any, postures: Mapping[str, Posture],
                   where: str) -> str | tuple[str, ...]:
    """A posture name, or a non-empty list of them (alternatives in preference order)."""
    listed = [names] if isinstance(names, str) else names
    if not isinstance(listed, (list, tuple)) or not listed:
        _fail(source, where, f'expected a posture name or a non-empty list of them, got '
                             f'{names!r}')
    for posture in listed:
        if posture not in postures:
            _fail(source, where, f'unknown posture {posture!r} '
                                 f'(postures: {", ".join(postures)})')
    return names if isinstance(names, str) else tuple(listed)


def hand_from_dict(data: Any, source: str = '<dict>') -> HandAdaptor:
    """Validate a hand config mapping and build its adaptor.

    Required: finger_thickness (> 0), mass (>= 0), center_of_mass [3], adaptor (every ideal
    preshape -> a posture name defined in postures), postures (each with joints, optional
    close, hand_frame {xyz, rpy}, and the capabilities of Posture). Optional: name,
    size_thresholds, ft_sensor, max_turn_rad.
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
                                       _pose(source, raw['hand_frame'], f'{where}.hand_frame'),
                                       **_capabilities(source, raw, where))

    raw_adaptor = _mapping(source, data['adaptor'], 'adaptor')
    unknown = sorted(set(raw_adaptor) - set(IDEAL_PRESHAPES))
    if unknown:
        _fail(source, 'adaptor', f'unknown ideal preshape(s) {", ".join(map(str, unknown))} '
                                 f'(known: {", ".join(IDEAL_PRESHAPES)})')
    missing = [p for p in IDEAL_PRESHAPES if p not in raw_adaptor]
    if missing:
        _fail(source, 'adaptor', f'no posture for ideal preshape(s) {", ".join(missing)}')
    adaptor = {}
    for preshape, names in raw_adaptor.items():
        adaptor[preshape] = _adaptor_entry(source, names, postures, f'adaptor.{preshape}')
    ft_sensor = _pose(source, data['ft_sensor'], 'ft_sensor') if 'ft_sensor' in data \
        else pin.SE3.Identity()
    action_mapping = _action_adaptor(source, data.get('action_adaptor') or {}, postures)
    max_turn = None if data.get('max_turn_rad') is None else \
        _number(source, data['max_turn_rad'], 'max_turn_rad', positive=True)
    geometry = data.get('geometry') or {}
    finger = [0.0, 0.0]
    for k, key in enumerate(('finger_width', 'distal_length')):
        raw = geometry.get(key) if isinstance(geometry, Mapping) else None
        if raw is not None:
            finger[k] = _number(source, raw, f'geometry.{key}', positive=True)
    splay = _targets(source, data.get('splay') or {}, 'splay')
    return HandAdaptor(name, source, thickness, thresholds, mass, com, adaptor,
                       postures, ft_sensor, max_turn, action_mapping, _pad(source, data),
                       *finger, splay)


def _pad(source: str, data: Mapping) -> PadSpec | None:
    """`geometry.pad: {rows, cols, pitch, stiffness_kpa_per_mm}`, or None without one."""
    geometry = data.get('geometry') or {}
    raw = geometry.get('pad') if isinstance(geometry, Mapping) else None
    if raw is None:
        return None
    raw = _mapping(source, raw, 'geometry.pad')
    for key in ('rows', 'cols', 'pitch', 'stiffness_kpa_per_mm'):
        if key not in raw:
            _fail(source, f'geometry.pad.{key}', 'required')
    rows, cols = (int(_number(source, raw[k], f'geometry.pad.{k}', positive=True))
                  for k in ('rows', 'cols'))
    return PadSpec(rows, cols, _number(source, raw['pitch'], 'geometry.pad.pitch', positive=True),
                   _number(source, raw['stiffness_kpa_per_mm'],
                           'geometry.pad.stiffness_kpa_per_mm', positive=True))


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
