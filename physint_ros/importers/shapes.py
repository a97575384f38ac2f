"""Oriented bounding boxes of MuJoCo geoms (the box-tree model has boxes only).

A box stays a box; a sphere, capsule, cylinder or ellipsoid becomes the box that bounds it
in its own frame (MuJoCo's primitives are symmetric about their frame, whose z is the
capsule / cylinder axis); a mesh becomes an oriented bounding box of its vertices.

Meshes are read with `trimesh` (imported here, lazily, only when a mesh is met: most
articulated objects are primitives). trimesh's minimal-volume OBB
(`trimesh.bounds.oriented_bounds`) needs scipy's convex hull, which the project does not
depend on, so the box is chosen among two candidate orientations computed with numpy
alone: the mesh file's own axes (CAD parts are usually modelled axis-aligned, where that
box is the tight one) and the principal axes of the vertex cloud (a rotated part); the
smaller volume wins. That is deterministic and exact for boxes and axis-aligned parts, and
at worst the principal-axes box for anything else.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin


class ShapeError(ValueError):
    """A geom that has no box: unsupported type, or a mesh that cannot be read."""


@dataclass(frozen=True)
class Obb:
    """An oriented box: full extents `size` (m) and its centre frame `geom_M_box`."""

    size: np.ndarray
    geom_M_box: pin.SE3


def primitive_obb(kind: str, mj_size: np.ndarray) -> Obb:
    """The bounding box of a MuJoCo primitive from its compiled `geom_size` (half sizes /
    radius, half-length), in the geom frame. kind: box, sphere, capsule, cylinder,
    ellipsoid."""
    s = np.asarray(mj_size, dtype=float)
    if kind == 'box':
        size = 2.0 * s[:3]
    elif kind == 'sphere':
        size = np.full(3, 2.0 * s[0])
    elif kind == 'capsule':
        size = np.array([2.0 * s[0], 2.0 * s[0], 2.0 * (s[1] + s[0])])
    elif kind == 'cylinder':
        size = np.array([2.0 * s[0], 2.0 * s[0], 2.0 * s[1]])
    elif kind == 'ellipsoid':
        size = 2.0 * s[:3]
    else:
        raise ShapeError(f'geom type {kind!r} has no bounding box here (supported: box, '
                         f'sphere, capsule, cylinder, ellipsoid, mesh)')
    return Obb(size, pin.SE3.Identity())


def points_obb(points: np.ndarray) -> Obb:
    """The smaller of the axis-aligned and the principal-axes bounding box of `points`
    (n x 3, in the geom frame); see the module docstring."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(pts) < 4:
        raise ShapeError(f'a mesh needs at least 4 vertices for a box, got {len(pts)}')
    centred = pts - pts.mean(axis=0)
    _, vecs = np.linalg.eigh(centred.T @ centred)
    if np.linalg.det(vecs) < 0:
        vecs[:, 0] = -vecs[:, 0]
    best = None
    for R in (np.eye(3), vecs):
        local = pts @ R                        # coordinates along the candidate axes
        lo, hi = local.min(axis=0), local.max(axis=0)
        size = hi - lo
        volume = float(np.prod(np.maximum(size, 1e-12)))
        if best is None or volume < best[0] * (1.0 - 1e-9):
            best = (volume, size, R, R @ ((lo + hi) / 2.0))
    _, size, R, centre = best
    return Obb(size, pin.SE3(R, centre))


def mesh_vertices(path: Path, scale: np.ndarray, refpos: np.ndarray,
                  refquat: np.ndarray) -> np.ndarray:
    """The vertices of a mesh file in the geom frame, as MuJoCo places them: scaled, then
    `refpos` subtracted and rotated by the conjugate of `refquat` (w, x, y, z).
    Raises ShapeError naming the file when it is missing or unreadable."""
    if not path.is_file():
        raise ShapeError(f'mesh file {str(path)!r} not found')
    import trimesh                              # lazily: only a mesh needs it
    try:
        mesh = trimesh.load(str(path), force='mesh')
        vertices = np.asarray(mesh.vertices, dtype=float)
    except Exception as err:                    # trimesh raises many types per format
        raise ShapeError(f'mesh file {str(path)!r} cannot be read by trimesh ({err})') from None
    if vertices.size == 0:
        raise ShapeError(f'mesh file {str(path)!r} has no vertices')
    return oriented_vertices(vertices, scale, refpos, refquat)


def oriented_vertices(vertices: np.ndarray, scale: np.ndarray, refpos: np.ndarray,
                      refquat: np.ndarray) -> np.ndarray:
    """Vertices (n x 3) of a MuJoCo mesh asset in its geom frame (see mesh_vertices)."""
    w, x, y, z = (float(v) for v in refquat)
    R = pin.Quaternion(w, x, y, z).normalized().matrix()
    return (np.asarray(vertices).reshape(-1, 3) * np.asarray(scale) - refpos) @ R


def _signed_permutations() -> list[np.ndarray]:
    out = []
    for perm in ((0, 1, 2), (1, 2, 0), (2, 0, 1), (0, 2, 1), (2, 1, 0), (1, 0, 2)):
        for signs in ((1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1),
                      (-1, -1, -1), (-1, 1, 1), (1, -1, 1), (1, 1, -1)):
            P = np.zeros((3, 3))
            for col, (row, s) in enumerate(zip(perm, signs)):
                P[row, col] = s
            if np.linalg.det(P) > 0:
                out.append(P)
    return out


_PROPER = _signed_permutations()      # the 24 rotations that map a box onto itself


def canonical_box(size: np.ndarray, frame_M_box: pin.SE3) -> tuple[np.ndarray, pin.SE3]:
    """The same box with its axes relabelled (one of the 24 proper signed permutations)
    to lie closest to the frame it is expressed in (largest trace of the rotation).

    A box has 24 equivalent frames; the planner's rules read the box axes (the grasp
    frame's Y is a box axis, face labels name box axes), so a capsule authored with
    `fromto` along x must give the box a hand-written model would write, size [L, d, d]
    at identity, not [d, d, L] turned about y."""
    best = None
    for P in _PROPER:
        R = frame_M_box.rotation @ P
        score = float(np.trace(R))
        if best is None or score > best[0] + 1e-9:
            best = (score, R, np.abs(P.T) @ np.asarray(size, dtype=float))
    _, R, new_size = best
    return new_size, pin.SE3(R, frame_M_box.translation.copy())
