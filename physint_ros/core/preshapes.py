"""The eight ideal task-oriented hand preshapes (001 §5.1, Fig. 9) and their grasp rules.

An ideal preshape is a hand posture of an imaginary, fully dexterous hand plus a hand frame
H (001 §5.1). What the planner needs from it:

- `prehensile`: does the hand enclose the part? It decides where the grasp frame goes
  (001 §5.4.1: centre of the box for prehensile grasps, centre of the face opposed to the
  task direction for hook and one-finger grasps).
- `kind`: power, precision or one_finger, which fixes the grasp-redundant DOF (001 §5.4.1):
  power preshapes leave the rotation about Y_H free, precision preshapes the rotation about
  X_H, one-finger preshapes the rotation about Z_H.
- `Sc`: the resulting 6-entry diagonal of 001 eq. 2, ordered [vx vy vz wx wy wz], 1 =
  constrained by the grasp, 0 = grasp-redundant.
- `ideal_eMh`: the hand frame of the ideal hand in an imaginary flange frame (Z out of the
  flange, metres). Real hands take EMH from their hand config; the ideal hand uses these.

The names match `physint_msgs_py.records.PRESHAPES`.
"""
from __future__ import annotations

from dataclasses import dataclass

import pinocchio as pin

from physint_msgs_py.records import PRESHAPES as PRESHAPE_NAMES
from physint_ros.core.se3 import se3_from_xyz_rpy

# Sc per kind (001 §5.4.1): the grasp-redundant rotation is 0, everything else 1.
SC_BY_KIND = {
    'power': (1, 1, 1, 1, 0, 1),       # rotation about Y_H free (e.g. about a handle axis)
    'precision': (1, 1, 1, 0, 1, 1),   # rotation about X_H free (about the opposition line)
    'one_finger': (1, 1, 1, 1, 1, 0),  # rotation about Z_H free (about the fingertip normal)
}
FREE_ROTATION_BY_KIND = {'power': 'wy', 'precision': 'wx', 'one_finger': 'wz'}


@dataclass(frozen=True)
class IdealPreshape:
    """One ideal task-oriented hand preshape (001 §5.1)."""

    name: str
    prehensile: bool
    kind: str                              # power | precision | one_finger
    description: str
    hand_frame_xyz: tuple[float, float, float]  # ideal EMH origin (m), axes = flange axes

    @property
    def Sc(self) -> tuple[int, ...]:
        """Grasp selection diagonal [vx vy vz wx wy wz] (001 eq. 2, §5.4.1)."""
        return SC_BY_KIND[self.kind]

    @property
    def free_rotation(self) -> str:
        """The grasp-redundant rotation of this preshape: 'wx', 'wy' or 'wz'."""
        return FREE_ROTATION_BY_KIND[self.kind]

    @property
    def ideal_eMh(self) -> pin.SE3:
        """EMH of the ideal hand: H on the contact entity of Fig. 9, Z along the flange."""
        return se3_from_xyz_rpy(self.hand_frame_xyz, (0.0, 0.0, 0.0))


IDEAL_PRESHAPES: dict[str, IdealPreshape] = {p.name: p for p in (
    IdealPreshape(
        'hook_power', False, 'power',
        'hook posture, contact on the inner fingers near the palm, no opposing thumb; '
        'envelops a handle and pushes along Z_H (and X_H), e.g. turning a handle',
        (0.0, 0.0, 0.10)),
    IdealPreshape(
        'hook_precision', False, 'precision',
        'hook posture with H at the fingertips; pushes along Z_H when the part cannot be '
        'enveloped, e.g. a sliding door with a flush handle',
        (0.0, 0.0, 0.17)),
    IdealPreshape(
        'cylindrical_power', True, 'power',
        'thumb opposing the fingers, enveloping; H at the centre of the palm-fingertip '
        'polyhedron; forces in every direction',
        (0.0, 0.0, 0.14)),
    IdealPreshape(
        'cylindrical_precision', True, 'precision',
        'thumb opposing the fingers, fingertip contact; H at the fingertip centroid; small '
        'parts, forces along X_H',
        (0.0, 0.0, 0.20)),
    IdealPreshape(
        'one_finger_frontal', False, 'one_finger',
        'index finger straight, H at its tip; pushes small parts such as buttons along +Z_H',
        (0.0, 0.0, 0.22)),
    IdealPreshape(
        'one_finger_precision', False, 'one_finger',
        'index finger with H on the inner fingertip pad; sensitive tactile tasks, e.g. '
        'tipping a book or pushing a slider',
        (0.0, 0.0, 0.20)),
    IdealPreshape(
        'pinch', True, 'precision',
        'index and thumb opposed, H midway between the tips; small parts and prismatic '
        'controls',
        (0.0, 0.0, 0.19)),
    IdealPreshape(
        'lateral', True, 'precision',
        'thumb against the side of the index, H between them; precision with considerable '
        'force and torque, e.g. turning a knob',
        (0.0, 0.0, 0.17)),
)}

if tuple(IDEAL_PRESHAPES) != tuple(PRESHAPE_NAMES):  # the message layer is the contract
    raise ImportError(f'preshapes.py and physint_msgs_py.records.PRESHAPES disagree: '
                      f'{tuple(IDEAL_PRESHAPES)} vs {tuple(PRESHAPE_NAMES)}')


def ideal_preshape(name: str) -> IdealPreshape:
    """The ideal preshape called `name`; ValueError listing the known ones otherwise."""
    try:
        return IDEAL_PRESHAPES[name]
    except KeyError:
        raise ValueError(f'unknown ideal preshape {name!r} '
                         f'(known: {", ".join(IDEAL_PRESHAPES)})') from None
