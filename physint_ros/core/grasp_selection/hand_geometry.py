"""Collision geometry of the Barrett-like hand for grasp selection (004 §III-A, Fig. 4).

The hand is a few boxes in the flange frame `ee`: the palm box of the hand config
(`config/hands/<hand>.yaml: geometry.palm`) and one box per finger, *closed on the grasped
part*: from the finger's base on the palm surface to its contact on the part's face at the
depth of the hand frame H, plus a short tip. The fingers of the emulator's model file are at
whatever joint angles are locked, so grasp selection uses these boxes instead (004 models
the robot and the hand as "volumetric shapes composed of discrete parts").

Geometry of a closed cylindrical grasp (postures `cylindrical_power` / `cylindrical_precision`
of 001 Fig. 10): f1 and f2 sit at ee x > 0 and close along -x, f3 at ee x < 0 closes along
+x, so the closing axis is the hand X axis and the part's width is measured along it. A
finger cannot open beyond straight (proximal joint >= 0), so the widest part a finger
reaches is 2 (|x_base| - pad half thickness) - the aperture.

Lengths in metres, frames in `ee` unless stated.
"""
from __future__ import annotations

from dataclasses import dataclass
import os
from pathlib import Path
from typing import Mapping

import numpy as np
import pinocchio as pin
import yaml

from physint_ros.core.hands import load_hand
from physint_ros.resources import resolve_named

# Half thickness of a finger link along its closing direction (the model file's finger boxes
# are 0.02 x 0.022 x length; the pad is on the inner face).
FINGER_HALF_THICKNESS = 0.01
# Postures that hold a part between f1/f2 and f3 (the grasps a pick-and-place can use).
PREHENSILE_POSTURES = ('cylindrical_power', 'cylindrical_precision')


@dataclass(frozen=True)
class HandBox:
    """One box of the hand: `size` full extents (m), pose `eM_box` in the flange frame."""

    name: str
    size: np.ndarray
    eM_box: pin.SE3


@dataclass(frozen=True)
class HandGeometry:
    """Palm, finger bases and postures (EMH, joint targets) of a three-finger hand."""

    name: str
    palm_size: np.ndarray                  # full extents (m)
    palm_center: np.ndarray                # in ee (m)
    finger_base: Mapping[str, np.ndarray]  # proximal joint positions in ee (m)
    finger_length: float                   # proximal + distal (m)
    finger_width: float                    # along the finger's hinge axis (m)
    eMh: Mapping[str, pin.SE3]             # hand frame H per posture
    posture_joints: Mapping[str, Mapping[str, float]]
    tip_extension: float = 0.005           # finger box beyond the contact line (m)

    @classmethod
    def from_config(cls, name_or_path: str | os.PathLike = 'barrett') -> 'HandGeometry':
        """Read `geometry` from the hand YAML and the postures through core.hands."""
        adaptor = load_hand(name_or_path)
        path = Path(adaptor.source) if Path(adaptor.source).is_file() else \
            resolve_named('hands', name_or_path)
        data = yaml.safe_load(path.read_text())
        geo = data.get('geometry') if isinstance(data, Mapping) else None
        if not isinstance(geo, Mapping) or 'palm' not in geo or 'finger_base' not in geo:
            raise ValueError(f'{path}: geometry: expected palm and finger_base (the grasp '
                             f'selection hand boxes), got {geo!r}')
        bases = {str(k): np.asarray(v, dtype=float) for k, v in geo['finger_base'].items()}
        for k, v in bases.items():
            if v.shape != (3,):
                raise ValueError(f'{path}: geometry.finger_base.{k}: expected 3 numbers')
        return cls(
            name=adaptor.name,
            palm_size=np.asarray(geo['palm']['size'], dtype=float),
            palm_center=np.asarray(geo['palm']['center'], dtype=float),
            finger_base=bases,
            finger_length=float(geo['proximal_length']) + float(geo['distal_length']),
            finger_width=float(geo['finger_width']),
            eMh={k: p.eMh for k, p in adaptor.postures.items()},
            posture_joints={k: dict(p.joints) for k, p in adaptor.postures.items()})

    # --- derived quantities ---------------------------------------------------------------
    @property
    def palm_surface_z(self) -> float:
        """ee z of the palm surface (m)."""
        return float(self.palm_center[2] + self.palm_size[2] / 2)

    @property
    def max_width(self) -> float:
        """Widest part (m) the fingers close on with the part centred on the hand axis."""
        reach = min(abs(float(b[0])) for b in self.finger_base.values())
        return 2.0 * (reach - FINGER_HALF_THICKNESS)

    def palm_gap(self, posture: str) -> float:
        """Distance (m) from the palm surface to the hand frame H along the approach."""
        return float(self.posture_eMh(posture).translation[2]) - self.palm_surface_z

    def posture_eMh(self, posture: str) -> pin.SE3:
        try:
            return self.eMh[posture]
        except KeyError:
            raise ValueError(f'hand {self.name!r} has no posture {posture!r} '
                             f'(postures: {", ".join(self.eMh)})') from None

    def palm_box(self) -> HandBox:
        return HandBox('palm', self.palm_size.copy(),
                       pin.SE3(np.eye(3), self.palm_center.copy()))

    def finger_boxes(self, posture: str, width: float) -> list[HandBox]:
        """Finger boxes closed on a part of `width` (m, along hand X) centred on the hand
        axis, contacts at the depth of H. Raises ValueError when the part is wider than the
        aperture or deeper than the fingers reach."""
        eMh = self.posture_eMh(posture)
        if not np.allclose(eMh.rotation, np.eye(3), atol=1e-9):
            raise ValueError(f'finger_boxes: posture {posture!r} has a rotated hand frame; '
                             f'only cylindrical postures (H along the flange axis) are modelled')
        if not 0.0 < width <= self.max_width + 1e-9:
            raise ValueError(f'finger_boxes: width must be in (0, {self.max_width:.4f}] m, '
                             f'got {width!r}')
        z_h = float(eMh.translation[2])
        boxes = []
        for name, base in sorted(self.finger_base.items()):
            side = 1.0 if base[0] > 0 else -1.0
            contact = np.array([side * (width / 2 + FINGER_HALF_THICKNESS), base[1], z_h])
            start = np.array([base[0], base[1], self.palm_surface_z])
            axis = contact - start
            length = float(np.linalg.norm(axis))
            if length > self.finger_length + 1e-9:
                raise ValueError(f'finger_boxes: {name} reaches {self.finger_length:.3f} m, '
                                 f'the contact is {length:.3f} m away')
            z = axis / length
            y = np.array([0.0, 1.0, 0.0])
            x = np.cross(y, z)
            total = length + self.tip_extension
            center = start + z * (total / 2)
            boxes.append(HandBox(name, np.array([2 * FINGER_HALF_THICKNESS, self.finger_width,
                                                 total]),
                                 pin.SE3(np.column_stack([x, y, z]), center)))
        return boxes

    def boxes(self, posture: str, width: float) -> list[HandBox]:
        """Palm and closed fingers."""
        return [self.palm_box(), *self.finger_boxes(posture, width)]
