"""Decorative geoms in a MuJoCo scene: physint_ros.viz.markers records drawn into an
`MjvScene` after `update_scene` (visual only; the physics never sees them).

MuJoCo draws what `scene.geoms[:scene.ngeom]` holds, so a geom is added by initialising
the next free slot with `mjv_initGeom` (for an arrow, `mjv_connector` then sets its
size, pose and length between two points) and incrementing `ngeom`. Arrows and cubes in
`world` are drawn; DELETE records are skipped.
"""
from __future__ import annotations

from typing import Iterable

import numpy as np

from physint_ros.viz.markers import ARROW, CUBE, MarkerSpec, WORLD


class OverlayError(ValueError):
    pass


def add_marker_geoms(mujoco, scene, specs: Iterable[MarkerSpec]) -> int:
    """Append one geom per arrow or cube of `specs` to `scene` (an MjvScene, e.g.
    `Renderer.scene` after `update_scene`); return how many were added. Raises
    OverlayError when a record is not in `world` or the scene has no free slot."""
    added = 0
    for spec in specs:
        if spec.kind not in (ARROW, CUBE):
            continue
        if spec.frame_id != WORLD:
            raise OverlayError(f'marker {spec.ns}/{spec.id}: frame_id must be {WORLD!r} '
                               f'(the scene has no TF), got {spec.frame_id!r}')
        if scene.ngeom >= scene.maxgeom:
            raise OverlayError(f'scene is full ({scene.maxgeom} geoms): cannot add marker '
                               f'{spec.ns}/{spec.id}')
        geom = scene.geoms[scene.ngeom]
        rgba = np.asarray(spec.color, dtype=np.float32)
        if spec.kind == ARROW:
            mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3),
                                np.eye(3).ravel(), rgba)
            start, end = (np.asarray(p, dtype=float) for p in spec.points)
            mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, spec.scale[0] / 2.0,
                                 start, end)
        else:
            x, y, z, w = spec.orientation
            mat = np.zeros(9)
            mujoco.mju_quat2Mat(mat, np.array([w, x, y, z], dtype=float))
            mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_BOX,
                                np.asarray(spec.scale, dtype=float) / 2.0,
                                np.asarray(spec.position, dtype=float), mat, rgba)
        geom.category = mujoco.mjtCatBit.mjCAT_DECOR
        scene.ngeom += 1
        added += 1
    return added
