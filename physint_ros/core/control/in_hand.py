"""Where the part sits in a closed hand, read from the fingertip pads (002 §V-B).

A part enclosed between a pair of side-by-side fingers and a lone finger facing them
(the Barrett's f1 and f2 at spread 0, and f3) can sit turned about the approach axis (the
believed yaw was off and the pair's tips, which meet a narrow part first, did not square
it) or off centre along the pair's spread axis (one finger of the pair on the part's end
or on air). In a pick and place both carry into the place: the transport puts the hand,
not the part, where the plan says (measured, pick_place seed 8: of ten grasps turned
5-9 deg in the hand, nine were placed out of the 10 deg tolerance; grasps within 1.3 deg
all placed).

- Turn (`pad_turn`): the lone finger's pad lies on the middle of the face; the plane fit
  of its penetration depth (pressure / pad stiffness) over the touching taxels gives the
  face's rotation, mapped to hand axes by the pad's pose. Measured on those 20 grasps:
  within 0.5 deg of the ground truth from 0 to 9 deg.
- Offset along the spread axis (`pair_offset`): a pad of the pair that the part's end
  crosses touches on one side only, the end at the border of the touching taxels; a
  finger of the pair that closed on air has the end short of its pad's inner border.
  With the part's extent along that axis (the plan's), either gives where its centre is.

Pads are (rows, cols) pressure images (kPa), pad frames `hand_M_pad` (Z out of the pad,
taxel x = (3.5 - i)·pitch, y = (2 - j)·pitch: grasp_link.taxel_xy). Pure numpy + pinocchio.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Mapping

import numpy as np
import pinocchio as pin

from physint_ros.core.estimation.grasp_link import PAD_COLS, PAD_ROWS, taxel_xy


@dataclass(frozen=True)
class FingerRoles:
    """The pair of fingers whose pads face the same way, and the lone one facing them."""

    pair: tuple[str, str]
    lone: str


def finger_roles(hand_M_pad: Mapping[str, pin.SE3], cos_min: float = 0.9
                 ) -> FingerRoles | None:
    """The pair and the lone finger of a three-finger enclosing grasp: two pads whose
    normals agree within acos(cos_min) and a third facing them; None for any other hand
    layout (a spread pinch, a hand with two or four fingers)."""
    names = list(hand_M_pad)
    if len(names) != 3:
        return None
    normal = {f: np.array(hand_M_pad[f].rotation[:, 2]) for f in names}
    for lone in names:
        a, b = (f for f in names if f != lone)
        if normal[a] @ normal[b] >= cos_min and normal[lone] @ normal[a] <= -cos_min \
                and normal[lone] @ normal[b] <= -cos_min:
            return FingerRoles((a, b), lone)
    return None


def _taxels_h(hand_M_pad: pin.SE3, shape: tuple[int, int], pitch: float) -> np.ndarray:
    """(rows, cols, 3) taxel positions in the hand frame."""
    x, y = taxel_xy(pitch)
    if x.shape != shape:
        raise ValueError(f'tactile pad must have shape {x.shape}, got {shape}')
    local = np.stack([x, y, np.zeros_like(x)], axis=-1)
    return local @ np.array(hand_M_pad.rotation).T + np.array(hand_M_pad.translation)


def pad_turn(pressure_kpa: np.ndarray, hand_M_pad: pin.SE3, axis_h: np.ndarray,
             threshold_kpa: float, pitch: float, stiffness_kpa_per_mm: float
             ) -> float | None:
    """The face's rotation about `axis_h` (hand axes, unit) relative to the pad (rad, by
    the right-hand rule: the part turned that much in the hand), from a plane fit of the
    penetration depth over the touching taxels (002's tilt, without the quadrant gate:
    a firm squeeze touches every quadrant of a pad 5 deg off). None when the touch does
    not span two columns and two rows (no slope to fit)."""
    p = np.asarray(pressure_kpa, dtype=float)
    x, y = taxel_xy(pitch)
    if p.shape != x.shape:
        raise ValueError(f'tactile pad must have shape {x.shape}, got {p.shape}')
    touch = np.isfinite(p) & (p > threshold_kpa)
    rows, cols = np.nonzero(touch)
    if np.unique(rows).size < 2 or np.unique(cols).size < 2:
        return None
    depth = p[touch] / stiffness_kpa_per_mm * 1e-3
    A = np.column_stack([np.ones(depth.size), x[touch], y[touch]])
    _, slope_x, slope_y = np.linalg.lstsq(A, depth, rcond=None)[0]
    # deeper toward +y of the pad: the face is turned by -atan(slope) about the pad's X;
    # deeper toward +x: by +atan(slope) about its Y (grasp_link.read_pad's signs)
    tilt_pad = np.array([-math.atan(slope_y), math.atan(slope_x), 0.0])
    return float((np.array(hand_M_pad.rotation) @ tilt_pad) @ np.asarray(axis_h, float))


def _touched_span(pressure_kpa: np.ndarray, hand_M_pad: pin.SE3, spread_h: np.ndarray,
                  threshold_kpa: float, pitch: float
                  ) -> tuple[float, float, np.ndarray] | None:
    """(lowest, highest) taxel centre along `spread_h` that touches, with every taxel's
    coordinate along it; None when nothing touches."""
    p = np.asarray(pressure_kpa, dtype=float)
    s = _taxels_h(hand_M_pad, p.shape, pitch) @ np.asarray(spread_h, float)
    touch = np.isfinite(p) & (p > threshold_kpa)
    if not touch.any():
        return None
    return float(s[touch].min()), float(s[touch].max()), s


def _ends(pressure_kpa: np.ndarray, hand_M_pad: pin.SE3, spread_h: np.ndarray,
          threshold_kpa: float, pitch: float) -> tuple[float | None, float | None]:
    """Where along `spread_h` the part's ends lie on this pad: (the end toward -spread,
    the end toward +spread), each None when the touch reaches the pad's border there."""
    span = _touched_span(pressure_kpa, hand_M_pad, spread_h, threshold_kpa, pitch)
    if span is None:
        return None, None
    lo, hi, s = span
    half = 0.5 * pitch
    end_lo = lo - half if lo > float(s.min()) + half else None
    end_hi = hi + half if hi < float(s.max()) - half else None
    return end_lo, end_hi


def pair_offset(touches: Mapping[str, tuple[np.ndarray, pin.SE3]], closed_on_air: str | None,
                hand_M_pad: Mapping[str, pin.SE3], roles: FingerRoles, extent_m: float,
                spread_h: np.ndarray, threshold_kpa: float, pitch: float,
                lone: tuple[np.ndarray, pin.SE3] | None = None) -> float | None:
    """Where the part's centre is along `spread_h` (m, hand axes, from the hand frame
    origin's line), or None when the pads do not tell.

    touches: the pair's pads at their first touch, {finger: (pressure, hand_M_pad)};
    closed_on_air: the finger of the pair that closed without touching, if one did (the
    part's end is then short of its pad: the centre is put at the pad's inner border
    less half the extent and half a pitch); hand_M_pad: the pads as preshaped (for that
    border); lone: the lone finger's pad now: a pair pad's one-sided touch that would put
    the part off what the lone pad touches is a face turned against that pad, not an end
    (measured: one outer column of f2 read as an end 62 mm off).
    """
    spread_h = np.asarray(spread_h, float)
    half_extent = 0.5 * float(extent_m)
    if closed_on_air is not None:
        other = roles.pair[1] if closed_on_air == roles.pair[0] else roles.pair[0]
        s = _taxels_h(hand_M_pad[closed_on_air], (PAD_ROWS, PAD_COLS), pitch) @ spread_h
        side = math.copysign(1.0, float(hand_M_pad[closed_on_air].translation @ spread_h)
                             - float(hand_M_pad[other].translation @ spread_h))
        inner = float(s.min()) if side > 0 else float(s.max())
        # the end half a pitch short of the inner taxel's border, the centre half the
        # extent on from it
        return inner - side * (pitch + half_extent)
    centres = []
    for finger in roles.pair:
        if finger not in touches:
            continue
        pressure, frame = touches[finger]
        end_lo, end_hi = _ends(pressure, frame, spread_h, threshold_kpa, pitch)
        if end_lo is not None and end_hi is not None:
            continue                    # a part narrower than the pad: not this case
        if end_hi is not None:
            centres.append(end_hi - half_extent)
        elif end_lo is not None:
            centres.append(end_lo + half_extent)
    span = None if lone is None or not centres else \
        _touched_span(*lone, spread_h, threshold_kpa, pitch)
    if span is not None:
        lo, hi = span[0] - 0.5 * pitch, span[1] + 0.5 * pitch
        centres = [c for c in centres
                   if c - half_extent <= lo + pitch and c + half_extent >= hi - pitch]
    return float(np.mean(centres)) if centres else None


__all__ = ['FingerRoles', 'finger_roles', 'pad_turn', 'pair_offset']
