"""Box geometry for the planner (000 §IV-B; 001 §5.2, §5.4; DESIGN.md, Planner contract).

Everything is computed with every joint at zero and expressed in the object frame O (the
root part's frame) unless a name says otherwise (`*_part`: in the part's own frame).

- Faces: the six faces of a part's box, index k = 2·axis + (0 for +, 1 for −), with centre,
  outward unit normal and area.
- Support face: the face of the parent the part stands on. Rule (the papers leave it open):
  among the parent's faces whose rectangle contains the projection of the part's centre,
  the one the part's box reaches farthest beyond (largest protrusion of a corner past the
  face plane); ties go to the face the part's centre lies farthest beyond. When no face
  rectangle contains the projected centre, all six compete.
- Clearance: the gap between the part's box and the support face plane, along the face
  normal (min over the part's corners; negative when the part is sunk into the parent).
  DESIGN.md's *gap* is clearance >= the hand's finger thickness.
- Size classes (DESIGN.md): elongated, compact, and for liftables small / large; any other
  part is 'other'. A *panel* (two extents much larger than the third, 001 Fig. 12 door) is
  used by the classifier.
- Direction relation: 'perpendicular' when the task direction is within 45° of the support
  face normal (a drawer pull), else 'parallel' (a sliding door).
- Rotational DOF -> translational task direction (000 §IV-B): the normal n of the largest
  box face perpendicular to the rotation axis; the sense is the one in which the grasped
  part's centre moves when the joint coordinate increases.

Per-model results are cached (weakly keyed by the model, which is immutable).
"""
from __future__ import annotations

from dataclasses import dataclass
import math
from typing import TYPE_CHECKING
import weakref

import numpy as np
import pinocchio as pin

from physint_ros.core.object_model import ObjectModel

if TYPE_CHECKING:  # pragma: no cover
    from physint_ros.core.hands import SizeThresholds

FACE_LABELS = ('+x', '-x', '+y', '-y', '+z', '-z')
_COS45 = math.sqrt(0.5)
_TIE = 1e-9


@dataclass(frozen=True)
class Face:
    """One face of a box: k = 2·axis + (0: +, 1: −). Vectors in O, `*_part` in the part."""

    part: str
    index: int
    center: np.ndarray        # m, in O
    normal: np.ndarray        # outward unit normal, in O
    area: float               # m^2
    center_part: np.ndarray   # m, in the part frame
    normal_part: np.ndarray   # in the part frame

    @property
    def axis(self) -> int:
        return self.index // 2

    @property
    def sign(self) -> int:
        return 1 if self.index % 2 == 0 else -1

    @property
    def label(self) -> str:
        return FACE_LABELS[self.index]


def box_faces_local(size) -> list[tuple[int, np.ndarray, np.ndarray, float]]:
    """(index, centre, outward normal, area) of the six faces of a box of full extents
    `size` (m), in the box frame (origin at the box centre)."""
    size = np.asarray(size, dtype=float)
    half = size / 2.0
    out = []
    for k in range(6):
        axis, sign = k // 2, (1.0 if k % 2 == 0 else -1.0)
        normal = np.zeros(3)
        normal[axis] = sign
        others = [size[j] for j in range(3) if j != axis]
        out.append((k, normal * half[axis], normal, float(others[0] * others[1])))
    return out


@dataclass(frozen=True)
class PartGeometry:
    """A part's box in O with its relation to its parent (all at joint zero)."""

    name: str
    oMp: pin.SE3
    R: np.ndarray             # oRp (columns: the part axes in O)
    center: np.ndarray        # box centre in O (m)
    size: np.ndarray
    half: np.ndarray
    faces: tuple[Face, ...]
    support: Face | None      # face of the parent the part stands on (None for the root)
    clearance: float          # m, along the support normal (inf for the root)

    def extent(self, u: np.ndarray) -> float:
        """Full extent of the part's box along the unit vector u (in O, m)."""
        return float(2.0 * (np.abs(self.R.T @ u) @ self.half))


class _ModelCache:
    def __init__(self):
        self.parts: dict[str, PartGeometry] = {}
        self.up: np.ndarray | None = None
        self.boxes: tuple | None = None
        self.memo: dict = {}      # for other core modules (classes by thresholds, ...)


_CACHES: 'weakref.WeakKeyDictionary[ObjectModel, _ModelCache]' = weakref.WeakKeyDictionary()


_LAST: list = [lambda: None, None]   # (weakref to the last model, its cache): fast path


def _cache(model: ObjectModel) -> _ModelCache:
    if _LAST[0]() is model:
        return _LAST[1]
    cache = _CACHES.get(model)
    if cache is None:
        cache = _CACHES[model] = _ModelCache()
    _LAST[0], _LAST[1] = weakref.ref(model), cache
    return cache


def model_memo(model: ObjectModel) -> dict:
    """A per-model dict, dropped with the model, for results derived from its geometry."""
    return _cache(model).memo


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """3-vector cross product (numpy's np.cross costs ~20 µs on small vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _corners(half: np.ndarray) -> np.ndarray:
    signs = np.array([[sx, sy, sz] for sx in (1, -1) for sy in (1, -1) for sz in (1, -1)],
                     dtype=float)
    return signs * half


def part_geometry(model: ObjectModel, name: str) -> PartGeometry:
    """The cached geometry of a part (ObjectModelError for an unknown part)."""
    cache = _cache(model)
    geo = cache.parts.get(name)
    if geo is not None:
        return geo
    part = model.part(name)
    oMp = model.object_M_part(name)
    R = np.array(oMp.rotation)
    center = np.array(oMp.translation)
    faces = tuple(Face(name, k, R @ c + center, R @ n, area, c, n)
                  for k, c, n, area in box_faces_local(part.size))
    support, clearance = None, math.inf
    if part.parent is not None:
        parent = part_geometry(model, part.parent)
        k, clearance = _support_in_parent(part.parent_M_part, part.half, parent.half)
        support = parent.faces[k]
    geo = PartGeometry(name, oMp, R, center, part.size, part.half, faces, support, clearance)
    cache.parts[name] = geo
    return geo


def _support_in_parent(pMc: pin.SE3, half: np.ndarray,
                       parent_half: np.ndarray) -> tuple[int, float]:
    """(support face index, clearance) of a child box `half` at pose pMc in a parent box."""
    corners = _corners(half) @ np.array(pMc.rotation).T + np.array(pMc.translation)
    centre = np.array(pMc.translation)
    best, best_key, best_clear = None, None, None
    candidates = []
    for k in range(6):
        axis, sign = k // 2, (1.0 if k % 2 == 0 else -1.0)
        others = [j for j in range(3) if j != axis]
        inside = all(abs(centre[j]) <= parent_half[j] + 1e-9 for j in others)
        candidates.append((k, axis, sign, inside))
    if not any(c[3] for c in candidates):
        candidates = [(k, a, s, True) for k, a, s, _ in candidates]
    for k, axis, sign, inside in candidates:
        if not inside:
            continue
        along = sign * corners[:, axis] - parent_half[axis]
        key = (float(along.max()), sign * centre[axis] - parent_half[axis])
        if best_key is None or key[0] > best_key[0] + _TIE or \
                (abs(key[0] - best_key[0]) <= _TIE and key[1] > best_key[1] + _TIE):
            best, best_key, best_clear = k, key, float(along.min())
    return best, best_clear


def support_face(model: ObjectModel, name: str) -> Face | None:
    """The face of the parent (in O) the part stands on; None for the root."""
    return part_geometry(model, name).support


def clearance(model: ObjectModel, name: str) -> float:
    """Gap (m) between the part's box and its support face plane; inf for the root."""
    return part_geometry(model, name).clearance


def has_gap(model: ObjectModel, name: str, finger_thickness: float) -> bool:
    """DESIGN.md gap: clearance to the parent >= the finger thickness (always for a root)."""
    return part_geometry(model, name).clearance >= finger_thickness - 1e-12


# --- size classes --------------------------------------------------------------------------
def _sorted_extents(size) -> tuple[float, float, float]:
    e = sorted((float(v) for v in size), reverse=True)
    return e[0], e[1], e[2]


def is_elongated(size, thresholds: 'SizeThresholds') -> bool:
    """Longest extent >= elongated_ratio x the second (DESIGN.md)."""
    e1, e2, _ = _sorted_extents(size)
    return e1 >= thresholds.elongated_ratio * e2 - 1e-12


def is_compact(size, thresholds: 'SizeThresholds') -> bool:
    """Not elongated and longest extent <= compact_max (DESIGN.md)."""
    return not is_elongated(size, thresholds) and max(size) <= thresholds.compact_max + 1e-12


def is_panel(size, thresholds: 'SizeThresholds') -> bool:
    """Two extents considerably larger than the third (001 Fig. 12, door): the second
    extent >= elongated_ratio x the smallest and wider than a compact part."""
    _, e2, e3 = _sorted_extents(size)
    return e2 >= thresholds.elongated_ratio * e3 - 1e-12 and e2 > thresholds.compact_max


def size_class(size, thresholds: 'SizeThresholds', liftable: bool = False) -> str:
    """'small' / 'large' for a liftable (longest <= small_max), else 'elongated',
    'compact' or 'other' (DESIGN.md, size classes)."""
    if liftable:
        return 'small' if max(size) <= thresholds.small_max + 1e-12 else 'large'
    if is_elongated(size, thresholds):
        return 'elongated'
    if is_compact(size, thresholds):
        return 'compact'
    return 'other'


def direction_relation(direction, face: Face | None) -> str | None:
    """'perpendicular' when `direction` (in O) is within 45° of the face normal, else
    'parallel'; None without a face (a root part)."""
    if face is None:
        return None
    d = np.asarray(direction, dtype=float)
    return 'perpendicular' if abs(float(d @ face.normal)) >= _COS45 * math.sqrt(
        float(d @ d)) else 'parallel'


# --- joints and task directions ------------------------------------------------------------
def joint_axis(model: ObjectModel, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(point on the axis, unit axis) of a part's joint, in O at joint zero."""
    memo = _cache(model).memo
    key = ('joint_axis', name)
    if key not in memo:
        part = model.part(name)
        if part.joint is None or not part.joint.moves:
            raise ValueError(f'{model.name}/{name}: no moving joint')
        g = part_geometry(model, name)
        memo[key] = (g.R @ part.joint.origin + g.center, g.R @ part.joint.axis)
    point, axis = memo[key]
    return point.copy(), axis.copy()


def rotational_task_direction(model: ObjectModel, dof_part: str,
                              grasped_part: str, face_part: str | None = None
                              ) -> tuple[np.ndarray, Face, float]:
    """000 §IV-B: a revolute DOF of `dof_part` as a translational direction (in O).

    Of the four faces of `dof_part`'s box whose normals are perpendicular to the joint axis,
    take the largest (ties: the lower face index); the direction is ±its normal, signed so
    that it is the motion of `grasped_part`'s centre when the joint coordinate increases.
    Returns (direction for q increasing, that face, speed factor |v·n| per unit joint rate,
    m/rad). Raises ValueError when the grasped centre does not move along that normal.
    `face_part`: take the faces from this part's box instead (a lever rigidly attached to
    the latch body that carries the joint turns like a handle: its own faces count).
    """
    memo = _cache(model).memo
    key = ('rotational_task_direction', dof_part, grasped_part, face_part)
    if key not in memo:
        memo[key] = _rotational_task_direction(model, dof_part, grasped_part,
                                               face_part or dof_part)
    t_plus, face, speed = memo[key]
    return t_plus.copy(), face, speed


def _rotational_task_direction(model: ObjectModel, dof_part: str, grasped_part: str,
                               face_part: str) -> tuple[np.ndarray, Face, float]:
    point, axis = joint_axis(model, dof_part)
    geo = part_geometry(model, face_part)
    best = None
    for face in geo.faces:
        if abs(float(face.normal @ axis)) < 1e-6:
            if best is None or face.area > best.area + 1e-12:
                best = face
    if best is None:  # an axis oblique to every face: fall back to the most perpendicular
        best = min(geo.faces, key=lambda f: (abs(float(f.normal @ axis)), -f.area))
    velocity = cross(axis, part_geometry(model, grasped_part).center - point)
    along = float(velocity @ best.normal)
    if abs(along) < 1e-9:
        raise ValueError(f'{model.name}/{grasped_part}: its centre does not move along the '
                         f'normal of face {best.label} of {face_part!r} when the joint of '
                         f'{dof_part!r} turns (it lies on or in line with the axis)')
    return (best.normal if along > 0 else -best.normal), best, abs(along)


def world_up(model: ObjectModel) -> np.ndarray:
    """The world +Z axis expressed in O (unit)."""
    cache = _cache(model)
    if cache.up is None:
        cache.up = np.array(model.world_M_object().rotation)[2, :].copy()
    return cache.up


# --- collision of an approach segment ------------------------------------------------------
_SMALL = 16  # up to this many boxes a plain-Python slab test beats numpy's call overhead


def _boxes(model: ObjectModel) -> tuple:
    cache = _cache(model)
    if cache.boxes is None:
        names = model.part_names
        poses = [model.object_M_part(n) for n in names]     # no faces / support needed here
        pRo = np.concatenate([M.rotation.T for M in poses])                    # (3n, 3)
        pRo_c = np.concatenate([M.rotation.T @ M.translation for M in poses])  # (3n,)
        halves = np.concatenate([model.part(n).half for n in names])           # (3n,)
        scalar = None
        if len(names) <= _SMALL:
            scalar = [(n, tuple(map(tuple, M.rotation.T.tolist())), tuple(M.translation.tolist()),
                       tuple(model.part(n).half.tolist())) for n, M in zip(names, poses)]
        cache.boxes = (names, pRo, pRo_c, halves, scalar)
    return cache.boxes


def segment_hits(model: ObjectModel, start, end, exclude: tuple[str, ...] = (),
                 tol: float = 1e-6) -> list[str]:
    """Parts whose box interior (shrunk by `tol`) the segment start->end (in O) enters.

    Touching a face, or sliding along it, is not entering. Slab test: plain Python for
    small models, vectorised over the model's boxes for large ones.
    """
    names, pRo, pRo_c, halves, scalar = _boxes(model)
    if len(names) <= _SMALL:
        return _segment_hits_small(scalar, start, end, exclude, tol)
    start = np.asarray(start, dtype=float)
    n = len(names)
    p0 = (pRo @ start - pRo_c).reshape(n, 3)
    d = (pRo @ (np.asarray(end, dtype=float) - start)).reshape(n, 3)
    h = (halves - tol).reshape(n, 3)
    inv = 1.0 / (d + 1e-300)   # d == 0: huge slopes give the right empty / full slab
    t1 = (-h - p0) * inv
    t2 = (h - p0) * inv
    t_in = np.maximum(np.minimum(t1, t2).max(axis=1), 0.0)
    t_out = np.minimum(np.maximum(t1, t2).min(axis=1), 1.0)
    return [names[i] for i in np.flatnonzero(t_in < t_out) if names[i] not in exclude]


def _segment_hits_small(boxes, start, end, exclude, tol) -> list[str]:
    sx, sy, sz = float(start[0]), float(start[1]), float(start[2])
    dx, dy, dz = float(end[0]) - sx, float(end[1]) - sy, float(end[2]) - sz
    out = []
    for name, rows, (cx, cy, cz), half in boxes:
        if name in exclude:
            continue
        t_in, t_out = 0.0, 1.0
        for (r0, r1, r2), h in zip(rows, half):
            p = r0 * (sx - cx) + r1 * (sy - cy) + r2 * (sz - cz)
            d = r0 * dx + r1 * dy + r2 * dz
            h -= tol
            if abs(d) < 1e-15:
                if abs(p) >= h:
                    t_in = 2.0
                    break
                continue
            a, b = (-h - p) / d, (h - p) / d
            if a > b:
                a, b = b, a
            t_in, t_out = max(t_in, a), min(t_out, b)
            if t_in >= t_out:
                break
        if t_in < t_out:
            out.append(name)
    return out
