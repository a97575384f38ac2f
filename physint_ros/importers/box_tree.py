"""A compiled MuJoCo model (reader.py) as a box-tree model mapping (DESIGN.md format).

Mapping, body by body (parents first, as MuJoCo numbers them):

- A body becomes a part named after the body; its box is its largest geom (by volume;
  ties: the first in the file), its axes relabelled to lie closest to the parent part's
  frame (a box has 24 equivalent frames; the planner reads box axes, and a hand-written
  model aligns a door with its carcass whatever frame the file's body has). Of a body's
  geoms only the colliding ones count when it has any (URDF <collision>, or MJCF geoms
  with contype/conaffinity), else its visual ones: a link with a collision box and the
  same box as visual must give one part.
- Every other geom of the body becomes a rigidly attached child part, written as the
  hand-written models write a rigid child (chest_of_drawers.yaml's handles): a part with
  a parent and no `joint`. It is named after the geom, or `<body>_<n>` when unnamed (n:
  the geom's position among the body's geoms, from 0).
- Geoms directly in the worldbody (an MJCF carcass authored without a body) make a root
  part of their own, named after its largest geom (`base` when unnamed); otherwise the
  single top-level body is the root, and a joint on it ties the object to the world.
- Part frames sit at box centres, so a pose is re-expressed between boxes:
  parentPart_M_part = (parentBody_M_parentBox)^-1 · parentBody_M_body · body_M_box.
- A hinge becomes `revolute`, a slide `prismatic`; the axis and the point on it move from
  the body frame into the part (box) frame (object_model.py's joint convention). MuJoCo's
  `ref` is the value at which the file's poses hold, and the box tree models the pose at
  joint zero, so range and rest are taken relative to it (q_box_tree = q_mujoco - ref).
  A body without a joint (URDF fixed) is a rigid child. Ball and free joints, and more
  than one joint on a body, have no box-tree equivalent: an error naming the joint.
- An unlimited hinge (URDF `continuous`, MJCF `limited="false"`) gets the range
  [-pi, pi]: one full turn whichever way, and zero in its middle, so the planner treats
  the sense as unknown unless the request gives it (a range with zero at an end would
  claim a closed stop the mechanism does not have). An unlimited slide keeps no range.
- dynamics: damping (dof_damping), friction (dof_frictionloss), spring (jnt_stiffness),
  rest (qpos_spring - ref), written only when non-zero. Mass is not imported.
"""
from __future__ import annotations

from dataclasses import replace
import math
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin

from physint_ros.importers.errors import ModelImportError
from physint_ros.importers.reader import GeomBox, ReadModel
from physint_ros.importers.shapes import canonical_box

CONTINUOUS_RANGE = (-math.pi, math.pi)
_DIGITS = 12          # rounding of the written numbers (m, rad): float noise off, 1e-12


def box_tree_dict(read: ReadModel, name: str | None = None) -> dict[str, Any]:
    """The model mapping (object_model_from_dict's input) of a read URDF / MJCF model.
    `name` overrides the file's model name (else the file stem when the file has none)."""
    mj, path = read.mj, read.source
    by_body: dict[int, list[GeomBox]] = {}
    for g in read.geoms:
        by_body.setdefault(g.body, []).append(g)
    for body, geoms in by_body.items():
        colliding = [g for g in geoms if g.collision]
        by_body[body] = colliding or geoms

    parts: list[dict[str, Any]] = []
    body_M_part: dict[int, pin.SE3] = {}      # body frame -> the frame of its part's box
    part_of: dict[int, str] = {}
    top = [b for b in range(1, mj.nbody) if mj.body_parentid[b] == 0]
    if by_body.get(0):
        root_box = _aligned(_largest(by_body[0]), pin.SE3.Identity())
        by_body[0] = [root_box if g is _largest(by_body[0]) else g for g in by_body[0]]
        root = root_box.name or 'base'
        _add_body_parts(parts, mj, 0, root, by_body[0], None, pin.SE3.Identity(), None)
        body_M_part[0], part_of[0] = root_box.body_M_box, root
    elif len(top) != 1:
        names = [_body_name(mj, b) for b in top]
        raise ModelImportError(f'{path}: expected one top-level body (the object\'s root) or '
                               f'geoms in the worldbody, got bodies {names}')
    for b in range(1, mj.nbody):
        bname = _body_name(mj, b)
        geoms = by_body.get(b)
        if not geoms:
            raise ModelImportError(f'{path}: body {bname!r} has no geometry (the box-tree '
                                   f'model needs a box for every part)')
        parent_body = int(mj.body_parentid[b])
        parentBody_M_body = pin.SE3(_rotation(mj.body_quat[b]),
                                    np.array(mj.body_pos[b], dtype=float))
        if parent_body == 0 and 0 not in part_of:
            parent, parentPart_M_body = None, parentBody_M_body
        else:
            parent = part_of[parent_body]
            parentPart_M_body = body_M_part[parent_body].actInv(parentBody_M_body)
        box = _aligned(_largest(geoms), parentPart_M_body)
        geoms = [box if g is _largest(geoms) else g for g in geoms]
        joint, dynamics = _joint(mj, b, box.body_M_box, path)
        _add_body_parts(parts, mj, b, bname, geoms, parent, parentPart_M_body * box.body_M_box,
                        joint, dynamics)
        body_M_part[b], part_of[b] = box.body_M_box, bname
    model_name = name or read.name or path.stem
    return {'name': model_name, 'pose': {'xyz': [0.0, 0.0, 0.0], 'rpy': [0.0, 0.0, 0.0]},
            'description': f'imported from {path.name}', 'parts': parts}


def _add_body_parts(parts: list, mj: mujoco.MjModel, body: int, part_name: str,
                    geoms: list[GeomBox], parent: str | None, parent_M_part: pin.SE3,
                    joint: dict | None, dynamics: dict | None = None) -> None:
    """The body's part, then one rigid child part per other geom."""
    box = _largest(geoms)
    entry: dict[str, Any] = {'name': part_name}
    if parent is not None:
        entry['parent'] = parent
    entry['size'] = _numbers(box.size)
    entry['pose'] = _pose(parent_M_part)
    if joint is not None:
        entry['joint'] = joint
    if dynamics:
        entry['dynamics'] = dynamics
    parts.append(entry)
    body_name = _body_name(mj, body) if body else part_name
    for g in geoms:
        if g is box:
            continue
        g = _aligned(g, box.body_M_box.inverse())
        parts.append({'name': g.name or f'{body_name}_{g.index}', 'parent': part_name,
                      'size': _numbers(g.size),
                      'pose': _pose(box.body_M_box.actInv(g.body_M_box))})


def _joint(mj: mujoco.MjModel, body: int, body_M_part: pin.SE3, path) -> tuple:
    """(joint mapping or None, dynamics mapping or None) of a body (module docstring)."""
    n = int(mj.body_jntnum[body])
    if n == 0:
        return None, None
    first = int(mj.body_jntadr[body])
    names = [mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_JOINT, j) or f'#{j}'
             for j in range(first, first + n)]
    kind = mujoco.mjtJoint(mj.jnt_type[first]).name.removeprefix('mjJNT_').lower()
    where = f'{path}: body {_body_name(mj, body)!r}: joint {names[0]!r}'
    if n > 1:
        raise ModelImportError(f'{path}: body {_body_name(mj, body)!r} has {n} joints '
                               f'({", ".join(names)}); a box-tree part has at most one')
    if kind not in ('hinge', 'slide'):
        raise ModelImportError(f'{where}: type {kind!r} is not supported (the box-tree model '
                               f'has revolute, continuous, prismatic and fixed joints)')
    R = body_M_part.rotation
    axis = R.T @ np.array(mj.jnt_axis[first], dtype=float)
    qadr, dadr = int(mj.jnt_qposadr[first]), int(mj.jnt_dofadr[first])
    ref = float(mj.qpos0[qadr])
    joint: dict[str, Any] = {'type': 'revolute' if kind == 'hinge' else 'prismatic',
                             'axis': _numbers(axis)}
    if kind == 'hinge':
        joint['origin'] = _numbers(body_M_part.actInv(np.array(mj.jnt_pos[first], dtype=float)))
    if mj.jnt_limited[first]:
        lo, hi = (float(v) - ref for v in mj.jnt_range[first])
        joint['range'] = _numbers([lo, hi])
    elif kind == 'hinge':
        joint['range'] = list(CONTINUOUS_RANGE)
    dynamics = {'damping': float(mj.dof_damping[dadr]),
                'friction': float(mj.dof_frictionloss[dadr]),
                'spring': float(mj.jnt_stiffness[first]),
                'rest': float(mj.qpos_spring[qadr]) - ref}
    dynamics = {k: _number(v) for k, v in dynamics.items() if abs(v) > 10 ** -_DIGITS}
    return joint, dynamics or None


def _aligned(box: GeomBox, frame_M_body: pin.SE3) -> GeomBox:
    """The same box with its axes relabelled to lie closest to `frame` (its parent part's
    frame): what a hand-written model would write (shapes.canonical_box)."""
    size, frame_M_box = canonical_box(box.size, frame_M_body * box.body_M_box)
    return replace(box, size=size, body_M_box=frame_M_body.actInv(frame_M_box))


def _largest(geoms: list[GeomBox]) -> GeomBox:
    best = geoms[0]
    for g in geoms[1:]:
        if float(np.prod(g.size)) > float(np.prod(best.size)) * (1.0 + 1e-9):
            best = g
    return best


def _body_name(mj: mujoco.MjModel, body: int) -> str:
    return mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_BODY, body) or f'body_{body}'


def _rotation(quat_wxyz) -> np.ndarray:
    w, x, y, z = (float(v) for v in quat_wxyz)
    return pin.Quaternion(w, x, y, z).normalized().matrix()


def _number(v: float) -> float:
    return round(float(v), _DIGITS) + 0.0            # + 0.0: no -0.0 in the YAML


def _numbers(values) -> list[float]:
    return [_number(v) for v in values]


def _pose(iMj: pin.SE3) -> dict[str, list[float]]:
    return {'xyz': _numbers(iMj.translation),
            'rpy': _numbers(pin.rpy.matrixToRpy(iMj.rotation))}
