"""A believed scene made physically consistent before the selection plans on it.

The believed pose of every object carries its own perception error (core.episode draws
one per object), so a liftable believed at its pose and the table believed at its own do
not agree: the block is believed tilted into the table top, or floating a few mm above it.
The selection then rejects grasps for the wrong reason (the carried object "within its
safety radius" of the table it stands on, or a 3-5 mm gap: too far to count as its
support, too near for the safety radius), and the grasp itself is planned with the block's
tilt while the real block stands square on its support.

What is known besides the believed poses: the liftable rests on its support (it stands
there), and the requested goal puts it on its support too (a place is a pose resting on a
support). So:

- the support's top plane is fitted through the contact points it must carry: the
  believed bottom centre of the liftable and the bottom centre of the goal pose (the
  request's, exact), keeping the believed top normal as closely as those points allow
  (`fit_normal`); the support box moves rigidly onto that plane (`move_onto_plane`);
- the liftable's up axis is the fused estimate of the contact normal (its own believed up
  and the fitted plane's normal: two independent measurements of one direction), and it
  stands on the fitted plane with its bottom centre where it was believed
  (`stand_on_plane`).

Only the planner's use of the models changes: the episode's draw, the served poses and the
world stay as they are. Pure numpy + pinocchio.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pinocchio as pin

from physint_ros.core.object_model import ObjectModel
from physint_ros.core.se3 import rotation_between

WORLD_UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class SupportConfig:
    """How far the believed scene may be corrected (m, rad)."""

    reach_m: float = 0.06          # a support's top plane within this of the object's
                                   # bottom (either side): 2 cm translation + the 5 deg
                                   # tilt of a table top 0.3 m from the contact
    max_tilt_rad: float = 0.2      # a believed tilt beyond this is not a perception error:
                                   # the object is left as believed
    own_up_weight: float = 0.5     # weight of the object's own believed up in the fused
                                   # contact normal (0: the support's normal alone)


def box_axis_along(R: np.ndarray, direction: np.ndarray) -> tuple[int, float]:
    """The box axis (column of R) most aligned with `direction`, and the sign (+1 / -1)
    that makes it point along it."""
    dots = R.T @ np.asarray(direction, dtype=float)
    k = int(np.argmax(np.abs(dots)))
    return k, float(np.sign(dots[k]) or 1.0)


def top_face(size: Sequence[float], world_M_box: pin.SE3,
             up: np.ndarray = WORLD_UP) -> tuple[np.ndarray, np.ndarray]:
    """(outward unit normal, centre point) of the box face that faces `up` most."""
    R = np.asarray(world_M_box.rotation)
    k, s = box_axis_along(R, up)
    n = s * R[:, k]
    return n, np.asarray(world_M_box.translation) + n * 0.5 * float(size[k])


def bottom_centre(size: Sequence[float], world_M_box: pin.SE3,
                  up: np.ndarray = WORLD_UP) -> np.ndarray:
    """Centre of the box face that faces down (against `up`) most: where it stands."""
    R = np.asarray(world_M_box.rotation)
    k, s = box_axis_along(R, up)
    return np.asarray(world_M_box.translation) - s * R[:, k] * 0.5 * float(size[k])


def fit_normal(n0: np.ndarray, points: Sequence[np.ndarray]) -> np.ndarray:
    """The unit normal closest to `n0` of a plane through every point of `points` (one or
    two points: a plane through two points keeps one degree of freedom of tilt, about the
    line between them; the normal is n0 with its component along that line removed)."""
    n0 = np.asarray(n0, dtype=float) / np.linalg.norm(n0)
    if len(points) < 2:
        return n0
    if len(points) > 2:
        raise ValueError(f'fit_normal: one or two points, got {len(points)}')
    d = np.asarray(points[1], dtype=float) - np.asarray(points[0], dtype=float)
    length = float(np.linalg.norm(d))
    if length < 1e-6:
        return n0
    d /= length
    n = n0 - float(np.dot(n0, d)) * d
    return n / np.linalg.norm(n)


def move_onto_plane(world_M_box: pin.SE3, size: Sequence[float], normal: np.ndarray,
                    point: np.ndarray) -> pin.SE3:
    """The box moved rigidly so that its top face lies in the plane (unit `normal`, through
    `point`): turned by the smallest rotation from its top normal onto `normal` about the
    top-face point nearest `point`, then shifted along `normal`."""
    n_top, top_point = top_face(size, world_M_box)
    p = np.asarray(point, dtype=float)
    pivot = p - float(np.dot(p - top_point, n_top)) * n_top   # on the top face's plane
    R = pin.exp3(rotation_between(n_top, normal))
    turned = pin.SE3(R @ world_M_box.rotation,
                     pivot + R @ (np.asarray(world_M_box.translation) - pivot))
    _, new_top = top_face(size, turned)
    shift = float(np.dot(p - new_top, normal)) * np.asarray(normal, dtype=float)
    return pin.SE3(turned.rotation, np.asarray(turned.translation) + shift)


def stand_on_plane(world_M_box: pin.SE3, size: Sequence[float], up: np.ndarray,
                   normal: np.ndarray, point: np.ndarray) -> pin.SE3:
    """The standing box with its up axis turned onto `up` (smallest rotation) and its
    bottom centre on the plane (unit `normal`, through `point`), at the plane point
    nearest to its believed bottom centre."""
    n_top, _ = top_face(size, world_M_box, up)
    R = pin.exp3(rotation_between(n_top, up)) @ np.asarray(world_M_box.rotation)
    bottom = bottom_centre(size, world_M_box, n_top)
    normal = np.asarray(normal, dtype=float)
    on_plane = bottom - float(np.dot(bottom - np.asarray(point, dtype=float), normal)) * normal
    k, s = box_axis_along(R, up)
    return pin.SE3(R, on_plane + s * R[:, k] * 0.5 * float(size[k]))


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Angle (deg) between two unit vectors."""
    return float(np.degrees(np.arccos(np.clip(np.dot(a, b), -1.0, 1.0))))


def fused_up(own_up: np.ndarray, support_normal: np.ndarray, own_weight: float) -> np.ndarray:
    """The contact normal from the object's own believed up and its support's normal,
    weighted (`own_weight` for the object's)."""
    v = own_weight * np.asarray(own_up, dtype=float) + \
        (1.0 - own_weight) * np.asarray(support_normal, dtype=float)
    return v / np.linalg.norm(v)


@dataclass(frozen=True)
class SupportContact:
    """A standing box's support: the obstacle model and part, its believed top plane
    (outward unit normal, a point) and the signed height (m) of the box's bottom centre
    above that plane (negative: believed sunk into it)."""

    model: str
    part: str
    normal: np.ndarray
    point: np.ndarray
    height_m: float


def root_box(model: ObjectModel, world_M_object: pin.SE3) -> tuple[np.ndarray, pin.SE3]:
    """(size, world pose) of the root part's box with O at `world_M_object`: the box that
    stands on the support (a liftable is one rigid box tree resting on its root)."""
    root = model.part(model.root)
    return np.asarray(root.size, dtype=float), world_M_object * model.object_M_part(root.name)


def find_support(size: Sequence[float], world_M_box: pin.SE3,
                 obstacles: Sequence[ObjectModel],
                 config: SupportConfig = SupportConfig()) -> SupportContact | None:
    """The obstacle part whose top face is under the box's bottom centre and nearest to it
    (within `reach_m` either side, the top face tilted at most `max_tilt_rad` from the
    box's up axis), or None: nothing the box could be standing on."""
    up, _ = top_face(size, world_M_box)
    bottom = bottom_centre(size, world_M_box)
    best: SupportContact | None = None
    for m in obstacles:
        if not isinstance(m, ObjectModel):      # a bare Obstacle box: no model to move
            continue
        wMo = m.world_M_object()
        for part in m:
            wMp = wMo * m.object_M_part(part.name)
            n, p = top_face(part.size, wMp)
            if float(np.dot(n, up)) < np.cos(config.max_tilt_rad):
                continue
            height = float(np.dot(bottom - p, n))
            if abs(height) > config.reach_m or not _over_face(part.size, wMp, n, bottom):
                continue
            if best is None or abs(height) < abs(best.height_m):
                best = SupportContact(m.name, part.name, n, p, height)
    return best


def _over_face(size: Sequence[float], world_M_box: pin.SE3, n: np.ndarray,
               point: np.ndarray) -> bool:
    """Whether `point` projects onto the box face of outward normal `n` (inside its
    extents along the two other box axes)."""
    local = np.asarray(world_M_box.rotation).T @ (np.asarray(point) -
                                                  np.asarray(world_M_box.translation))
    k, _ = box_axis_along(np.asarray(world_M_box.rotation), n)
    half = 0.5 * np.asarray(size, dtype=float)
    return all(abs(local[i]) <= half[i] for i in range(3) if i != k)


@dataclass
class ConsistentScene:
    """The believed scene made consistent (module docstring): the liftable `obj` resting
    on its support, the `obstacles` with the support moved onto the fitted plane, and
    what was done (`notes`, one line each; empty: the scene was left as believed)."""

    obj: ObjectModel
    obstacles: list[ObjectModel]
    notes: list[str]


def consistent_scene(obj: ObjectModel, world_M_goal: pin.SE3 | None,
                     obstacles: Sequence[ObjectModel],
                     config: SupportConfig = SupportConfig()) -> ConsistentScene:
    """The liftable `obj` (at its believed pose) standing on its believed support, the
    support's top plane through the object's believed bottom centre and, when the goal
    stands on the same support part, the goal's bottom centre (`world_M_goal`: pose of O
    at the place). No support under the object: the scene is returned as believed."""
    size, wMb = root_box(obj, obj.world_M_object())
    contact = find_support(size, wMb, obstacles, config)
    if contact is None:
        return ConsistentScene(obj, list(obstacles), [])
    points = [bottom_centre(size, wMb)]
    notes = []
    if world_M_goal is not None:
        g_size, g_wMb = root_box(obj, world_M_goal)
        at_goal = find_support(g_size, g_wMb, obstacles, config)
        if at_goal is not None and (at_goal.model, at_goal.part) == (contact.model,
                                                                     contact.part):
            points.append(bottom_centre(g_size, g_wMb))
    normal = fit_normal(contact.normal, points)
    support = next(m for m in obstacles if m.name == contact.model)
    s_wMp = support.world_M_object() * support.object_M_part(contact.part)
    s_size = support.part(contact.part).size
    moved = move_onto_plane(s_wMp, s_size, normal, points[0])
    new_support = support.with_world_pose(moved * s_wMp.inverse() * support.world_M_base)
    through = 'object and goal bottoms' if len(points) > 1 else 'object bottom'
    notes.append(f'support {contact.model}/{contact.part}: top plane through the {through} '
                 f'(turned {_angle_deg(contact.normal, normal):.1f} deg, object believed '
                 f'{1e3 * contact.height_m:+.1f} mm above its top)')
    up_own, _ = top_face(size, wMb)
    up = fused_up(up_own, normal, config.own_up_weight)
    stood = stand_on_plane(wMb, size, up, normal, points[0])
    o_M_root = obj.object_M_part(obj.root)
    wMo = stood * o_M_root.inverse()
    root_M = obj.part(obj.root).parent_M_part
    new_obj = obj.with_world_pose(wMo * root_M.inverse())
    moved_mm = 1e3 * np.linalg.norm(wMo.translation - obj.world_M_object().translation)
    notes.append(f'{obj.name} stands on it: turned {_angle_deg(up_own, up):.1f} deg and '
                 f'moved {moved_mm:.1f} mm from its believed pose')
    others = [new_support if m.name == contact.model else m for m in obstacles]
    return ConsistentScene(new_obj, others, notes)
