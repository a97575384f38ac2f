"""Automatic classification of object parts (001 §5.2.2, Fig. 12; DESIGN.md size classes).

The declared `class` of a part wins. Otherwise, with e1 >= e2 >= e3 the sorted extents,
*elongated*, *compact* and *panel* as in physint_ros.core.geometry, and the thresholds of
the hand config:

1. no moving joint and no parent: *liftable* when e1 <= liftable_max, else *fixed*
   (DESIGN.md);
2. no moving joint, with a parent: *fixed_handle* when the box is hand-size (elongated or
   compact, e1 <= liftable_max: "a hand-size box rigidly attached", Fig. 12), else *fixed*;
3. moving joint, panel (001's door: two extents much larger than the third) or a bulky box
   (neither compact nor elongated-and-hand-size): *door*. This also covers what 001 does
   not list: drawers (a panel moving along its thin axis) and books (tipping about an edge),
   parts that carry no action of their own;
4. revolute: compact -> *knob*; elongated with e1 <= handle_max -> *door_handle*;
5. prismatic, compact or elongated-and-hand-size: *button* when the joint axis is within
   45° of the normal of the parent face the part stands on, *slider* otherwise.

A compact prismatic root (no parent face to compare the axis with) cannot be classified:
ClassificationError, asking for a declared class.
"""
from __future__ import annotations

import numpy as np

from physint_ros.core import geometry as geo
from physint_ros.core.hands import SizeThresholds
from physint_ros.core.object_model import ObjectModel, ObjectModelError

DEFAULT_THRESHOLDS = SizeThresholds()


class ClassificationError(ObjectModelError):
    """A part the rules of Fig. 12 cannot place; declare its class in the model."""


def auto_classify(model: ObjectModel, name: str,
                  thresholds: SizeThresholds = DEFAULT_THRESHOLDS) -> str:
    """The class of a part from its geometry and joint alone (ignores a declared class)."""
    part = model.part(name)
    size = part.size
    e1 = float(max(size))
    moving = part.joint is not None and part.joint.moves
    elongated = geo.is_elongated(size, thresholds)
    compact = geo.is_compact(size, thresholds)
    if not moving:
        if part.parent is None:
            return 'liftable' if e1 <= thresholds.liftable_max + 1e-12 else 'fixed'
        if (elongated or compact) and e1 <= thresholds.liftable_max + 1e-12:
            return 'fixed_handle'
        return 'fixed'
    if part.joint.type == 'revolute':
        if compact:
            return 'knob'
        if elongated and e1 <= thresholds.handle_max + 1e-12 and \
                not geo.is_panel(size, thresholds):
            return 'door_handle'
        return 'door'
    # prismatic
    hand_size = compact or (elongated and e1 <= thresholds.liftable_max + 1e-12 and
                            not geo.is_panel(size, thresholds))
    if not hand_size:
        return 'door'
    face = geo.support_face(model, name)
    if face is None:
        raise ClassificationError(
            f'{model.source}: part {name!r}: a compact part on a prismatic joint to the world '
            f'has no parent face to tell a button from a slider; declare its class')
    _, axis = geo.joint_axis(model, name)
    return 'button' if abs(float(np.dot(axis, face.normal))) >= np.sqrt(0.5) else 'slider'


def classify(model: ObjectModel, name: str,
             thresholds: SizeThresholds = DEFAULT_THRESHOLDS) -> str:
    """The part's class: the declared one when present, else auto_classify."""
    memo = geo.model_memo(model)
    key = ('class', name, thresholds)
    cls = memo.get(key)
    if cls is None:
        part = model.part(name)
        cls = part.declared_class if part.declared_class is not None else \
            auto_classify(model, name, thresholds)
        memo[key] = cls
    return cls


def classify_all(model: ObjectModel,
                 thresholds: SizeThresholds = DEFAULT_THRESHOLDS) -> dict[str, str]:
    """{part name: class} for every part, in model order."""
    return {name: classify(model, name, thresholds) for name in model.part_names}
