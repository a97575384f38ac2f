"""Markers of the plan and the robot as plain data (issue 13; no rclpy, no MuJoCo).

Everything is expressed in the `world` frame of DESIGN.md (Conventions: frames), the frame
of the believed object poses and of `ee_pose`; no TF tree is needed to display it.

A `MarkerSpec` is one visualization_msgs/Marker: a CUBE (an object part box at its
believed pose, `scale` its full extents in m) or an ARROW given by two points (start, end
in world, m; `scale` = shaft diameter, head diameter, head length, m), or a DELETE of a
(namespace, id) that the same builder fills on other inputs. Namespaces and ids depend
only on the model and on which element it is, never on the order of arrival, so RViz and
Foxglove replace markers instead of piling them up:

- `objects/<object>`, id = part index in the model: the box of each part at joint zero
  (interaction_planner);
- `plan/grasp`, `plan/task`, `plan/hand`, `plan/pregrasp`, ids 0 x, 1 y, 2 z: triads of
  G, T, H (= G·HMG*^-1) and the pre-grasp P; `plan/task_direction` 0: the task direction
  at T's origin (interaction_planner);
- `live/hand`, ids 0-2: triad of the hand frame now, world_M_ee · EMH (task_controller);
- `live/force` 0: the force the hand exerts along the task direction at T's origin
  (length proportional to the force, signed), 1: the force cap on the same scale
  (task_controller).

The plan's frames come from the PhysicalInteractionTask (OMG, OMT, OMP in the object frame
O; EMH; HMG*) placed with the believed world_M_object.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np
import pinocchio as pin

from physint_msgs_py.records import PhysicalInteractionTask
from physint_ros.core.object_model import ObjectModel
from physint_ros.core.se3 import quat_xyzw

WORLD = 'world'
CUBE, ARROW, DELETE = 'cube', 'arrow', 'delete'
AXIS_COLORS = ((0.9, 0.1, 0.1), (0.1, 0.8, 0.1), (0.1, 0.3, 0.95))     # x red, y green, z blue

PLAN_FRAMES = ('grasp', 'task', 'hand', 'pregrasp')
#: triad length (m) and shaft diameter (m) per plan frame: nested sizes keep coincident
#: frames apart (G and H coincide when HMG* = I)
TRIAD_SIZES = {'grasp': (0.10, 0.008), 'task': (0.14, 0.005), 'hand': (0.07, 0.012),
               'pregrasp': (0.06, 0.005)}
LIVE_HAND_SIZE = (0.09, 0.01)
TASK_DIRECTION_LENGTH = 0.2          # m
FORCE_SCALE = 0.01                   # m of arrow per N (15 N -> 0.15 m)
MIN_ARROW = 1e-3                     # m: RViz warns on zero-length arrows
BOX_RGBA = (0.6, 0.6, 0.65, 0.5)
TARGET_PART_RGBA = (1.0, 0.6, 0.1, 0.8)
TASK_DIRECTION_RGBA = (0.9, 0.1, 0.9, 1.0)
CAP_RGBA = (0.9, 0.2, 0.2, 0.35)


@dataclass(frozen=True)
class MarkerSpec:
    """One marker (module docstring): `kind` cube, arrow or delete; `position` (m) and
    `orientation` (x, y, z, w) of a cube's centre in `frame_id`; `points` (start, end) of
    an arrow; `scale` (m) and `color` (r, g, b, a in 0..1)."""

    ns: str
    id: int
    kind: str
    frame_id: str = WORLD
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    scale: tuple[float, float, float] = (0.0, 0.0, 0.0)
    color: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    points: tuple[tuple[float, float, float], ...] = ()

    @property
    def length(self) -> float:
        """An arrow's length (m); 0 for other kinds."""
        if self.kind != ARROW:
            return 0.0
        return float(np.linalg.norm(np.subtract(self.points[1], self.points[0])))


def _tuple(v: Iterable[float]) -> tuple:
    return tuple(float(x) for x in v)


def arrow(ns: str, id_: int, start: Sequence[float], end: Sequence[float], diameter: float,
          color: Sequence[float], frame_id: str = WORLD) -> MarkerSpec:
    """An arrow from `start` to `end` (m, in `frame_id`) with a shaft of `diameter` (m)
    and a head twice as wide and at most a third of the length long."""
    length = float(np.linalg.norm(np.subtract(end, start)))
    head = min(3.0 * diameter, length / 3.0)
    return MarkerSpec(ns, id_, ARROW, frame_id, scale=(diameter, 2.0 * diameter, head),
                      color=_tuple(color), points=(_tuple(start), _tuple(end)))


def delete(ns: str, id_: int, frame_id: str = WORLD) -> MarkerSpec:
    return MarkerSpec(ns, id_, DELETE, frame_id)


def triad(ns: str, world_M_frame: pin.SE3, length: float, diameter: float,
          alpha: float = 1.0) -> list[MarkerSpec]:
    """Three arrows along the x (id 0, red), y (1, green), z (2, blue) axes of the frame
    at `world_M_frame`, each `length` m long."""
    origin = world_M_frame.translation
    R = world_M_frame.rotation
    return [arrow(ns, i, origin, origin + length * R[:, i], diameter, (*AXIS_COLORS[i], alpha))
            for i in range(3)]


# --- objects -------------------------------------------------------------------------------
def box_markers(models: Iterable[ObjectModel], highlight: tuple[str, str] | None = None
                ) -> list[MarkerSpec]:
    """A CUBE per part of every model at its pose in world with every joint at zero
    (`model.world_M_object()`: the models of `objects/models` sit at their believed
    poses), scaled to the part's full extents; `highlight` = (object, part) of the plan is
    drawn in orange."""
    out = []
    for model in models:
        world_M_object = model.world_M_object()
        for index, part in enumerate(model):
            world_M_part = world_M_object * model.object_M_part(part.name)
            color = TARGET_PART_RGBA if highlight == (model.name, part.name) else BOX_RGBA
            out.append(MarkerSpec(f'objects/{model.name}', index, CUBE,
                                  position=_tuple(world_M_part.translation),
                                  orientation=_tuple(quat_xyzw(world_M_part.rotation)),
                                  scale=_tuple(part.size), color=color))
    return out


# --- the plan ------------------------------------------------------------------------------
def plan_frames(plan: PhysicalInteractionTask, world_M_object: pin.SE3) -> dict[str, pin.SE3]:
    """world_M_<frame> of the plan's grasp G (O·OMG), task T (O·OMT), hand H at the grasp
    (G·HMG*^-1) and pre-grasp P (O·OMP)."""
    world_M_g = world_M_object * plan.grasp_frame.to_se3()
    return {'grasp': world_M_g,
            'task': world_M_object * plan.task_frame.to_se3(),
            'hand': world_M_g * plan.HMG_star.to_se3().inverse(),
            'pregrasp': world_M_object * plan.pregrasp_frame.to_se3()}


def plan_markers(plan: PhysicalInteractionTask, world_M_object: pin.SE3) -> list[MarkerSpec]:
    """Triads of the plan's G, T, H and pre-grasp frames and the task direction (an arrow
    of TASK_DIRECTION_LENGTH at T's origin; deleted when the plan has none, e.g. a pick
    and place), all in world for the believed `world_M_object`."""
    frames = plan_frames(plan, world_M_object)
    out = []
    for name in PLAN_FRAMES:
        length, diameter = TRIAD_SIZES[name]
        out += triad(f'plan/{name}', frames[name], length, diameter,
                     alpha=0.6 if name == 'pregrasp' else 1.0)
    direction = world_M_object.rotation @ np.asarray(plan.direction, dtype=float)
    norm = float(np.linalg.norm(direction))
    if norm > 1e-9:
        start = frames['task'].translation
        out.append(arrow('plan/task_direction', 0, start,
                         start + TASK_DIRECTION_LENGTH * direction / norm, 0.01,
                         TASK_DIRECTION_RGBA))
    else:
        out.append(delete('plan/task_direction', 0))
    return out


def clear_plan_markers() -> list[MarkerSpec]:
    """DELETEs of every plan marker (no plan, or the plan's object is unknown)."""
    return [delete(f'plan/{name}', i) for name in PLAN_FRAMES for i in range(3)] + \
        [delete('plan/task_direction', 0)]


# --- live ----------------------------------------------------------------------------------
def force_color(force_N: float, cap_N: float | None) -> tuple[float, float, float, float]:
    """Green below 80 % of the cap, orange up to the cap, red at or beyond it."""
    if not cap_N:
        return (0.1, 0.8, 0.1, 1.0)
    ratio = force_N / cap_N
    if ratio >= 1.0:
        return (1.0, 0.0, 0.0, 1.0)
    if ratio >= 0.8:
        return (1.0, 0.55, 0.0, 1.0)
    return (0.1, 0.8, 0.1, 1.0)


def force_markers(world_M_task: pin.SE3, direction_t: Sequence[float] | None,
                  force_N: float, cap_N: float | None, scale_m_per_N: float = FORCE_SCALE
                  ) -> list[MarkerSpec]:
    """The force the hand exerts along the task direction at T's origin: id 0 the
    measured force (length |force_N|·scale, along +d when pushing along the task direction,
    -d against it), id 1 the force cap (cap_N·scale along +d, translucent; deleted without
    a cap). `direction_t` is the unit task direction in T's axes (None or zero: no
    translational task direction, both deleted)."""
    d_t = np.zeros(3) if direction_t is None else np.asarray(direction_t, dtype=float)
    norm = float(np.linalg.norm(d_t))
    if norm < 1e-9:
        return [delete('live/force', 0), delete('live/force', 1)]
    d_w = world_M_task.rotation @ (d_t / norm)
    start = world_M_task.translation
    length = max(abs(float(force_N)) * scale_m_per_N, MIN_ARROW)
    sign = 1.0 if force_N >= 0 else -1.0
    out = [arrow('live/force', 0, start, start + sign * length * d_w, 0.012,
                 force_color(float(force_N), cap_N))]
    if cap_N:
        out.append(arrow('live/force', 1, start, start + cap_N * scale_m_per_N * d_w, 0.03,
                         CAP_RGBA))
    else:
        out.append(delete('live/force', 1))
    return out


def live_hand_markers(world_M_hand: pin.SE3) -> list[MarkerSpec]:
    """Triad of the hand frame now (world_M_ee · EMH)."""
    return triad('live/hand', world_M_hand, *LIVE_HAND_SIZE)
