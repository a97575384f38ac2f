"""Robot-obstacle distances and the clearance cost of 004 eq. 4-7, on pinocchio + coal.

The robot R is the arm's capsules from the model file (`panda_barrett.xml`, loaded with
`pin.buildGeomFromMJCF` on the arm-only model of `core.kinematics.ArmKinematics`), the hand
(the flange cylinder and palm of the file, and finger boxes closed on the grasped part from
`HandGeometry`) and the carried object (its boxes, rigidly attached to the flange by the
grasp). The obstacles O are object models (box trees): each model is one obstacle o whose
parts are the b_j of eq. 4. Everything lives in one `pin.GeometryModel` whose universe is
the arm base `base`; `pin.computeDistances` fills the distance matrix D(R, o) (eq. 4) and
the minimum over the parts of o gives D_min (eq. 5).

Clearance cost (eq. 6-7), one term per robot geometry l and obstacle o:
    C(q) = sum_o sum_l 1 / (d_min(l, o)^2 + delta)   if every d_min(l, o) >= rho_l,
           +inf                                       otherwise.
004 uses one safety radius rho = 2.5 cm. Here rho_l depends on what l is: the arm links
keep 004's 2.5 cm; the hand and the carried object must come close to the table and to the
goal box's walls at pick and place, so they get a smaller margin (`SafetyRadii`), but only
from the obstacles the object touches at pick or place (its supports: the table, the goal
box); from the others (a pillar beside the path) they keep `beside`, 004's 2.5 cm, as the
arm does, and in mode 'transfer' (the path between two lifts that end clear of the
supports) from the supports too. Contacts the task requires (the object on its support
at pick, on the goal's floor at place) are exempt in the matching `mode` ('pick',
'place'; 'free' and 'transfer' check every pair).

Self-collision pairs (carried object vs. the arm, hand vs. the upper arm) only make a
configuration invalid; they are not obstacles, so they do not add to the cost.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import coal
import numpy as np
import pinocchio as pin

from physint_ros.core.grasp_selection.hand_geometry import HandGeometry
from physint_ros.core.kinematics import ArmKinematics
from physint_ros.core.object_model import ObjectModel

MODES = ('free', 'transfer', 'pick', 'place')
# Model-file geometries that belong to the hand (the rest of the file's geoms are the arm;
# the file's finger geoms are replaced by HandGeometry's closed fingers).
_HAND_FRAMES = ('link8', 'palm')
_FINGER_PREFIXES = ('f1_', 'f2_', 'f3_')
# Arm links the carried object / the hand may hit (the wrist links next to the flange
# cannot reach them within the joint limits).
_OBJECT_SELF_LINKS = ('link0', 'link1', 'link2', 'link3', 'link4', 'link5')
_HAND_SELF_LINKS = ('link0', 'link1', 'link2', 'link3')


@dataclass(frozen=True)
class SafetyRadii:
    """Safety radii rho (m) of 004 eq. 7 per robot group."""

    arm: float = 0.025
    hand: float = 0.005
    object: float = 0.005
    # the hand and the carried object from an obstacle that is no support (nothing the
    # object touches at pick or place): the believed pose of a pillar beside the path is
    # off by up to 3 cm at its faces under ±5° / ±2 cm, and at 5 mm a fingertip swept it
    # 6-15 mm aside in 2 of 20 pick-and-place draws (seed 1)
    beside: float = 0.025

    def of(self, group: str, support: bool = True) -> float:
        """rho of `group` from a support (`support`) or from any other obstacle."""
        rho = float(getattr(self, group))
        return rho if support or group == 'arm' else max(rho, float(self.beside))


def clearance_cost(d_min: np.ndarray, rho: np.ndarray, delta: float) -> float:
    """Eq. 6-7 on a D_min matrix: `d_min[l, o]` the distance (m) from robot part l to
    obstacle o (+inf: not counted), `rho[l]` its safety radius (m), or `rho[l, o]` one per
    obstacle. Returns sum 1 / (d^2 + delta) over the finite entries, +inf if any
    d_min[l, o] < rho."""
    d_min = np.asarray(d_min, dtype=float)
    rho = np.asarray(rho, dtype=float)
    rho = rho.reshape(-1, 1) if rho.ndim == 1 else rho
    if np.any(d_min < rho):
        return float('inf')
    finite = np.isfinite(d_min)
    return float(np.sum(1.0 / (d_min[finite] ** 2 + delta)))


@dataclass(frozen=True)
class Obstacle:
    """One obstacle o of eq. 7: a name and its boxes (full extents, pose in world)."""

    name: str
    boxes: tuple[tuple[str, np.ndarray, pin.SE3], ...]

    @classmethod
    def from_model(cls, model: ObjectModel) -> 'Obstacle':
        wMo = model.world_M_object()
        return cls(model.name, tuple((p.name, np.asarray(p.size, dtype=float),
                                      wMo * model.object_M_part(p.name)) for p in model))

    @classmethod
    def box(cls, name: str, size: Sequence[float], world_M_box: pin.SE3) -> 'Obstacle':
        return cls(name, ((name, np.asarray(size, dtype=float), world_M_box),))


def as_obstacles(items: Sequence[ObjectModel | Obstacle]) -> list[Obstacle]:
    out = []
    for item in items:
        if isinstance(item, Obstacle):
            out.append(item)
        elif isinstance(item, ObjectModel):
            out.append(Obstacle.from_model(item))
        else:
            raise TypeError(f'obstacles: expected ObjectModel or Obstacle, got '
                            f'{type(item).__name__}')
    return out


def box_distance(size_a, world_M_a: pin.SE3, size_b, world_M_b: pin.SE3) -> float:
    """Signed distance (m) between two boxes (coal; negative when they overlap)."""
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    return float(coal.distance(coal.Box(*map(float, size_a)),
                               coal.Transform3s(world_M_a.rotation, world_M_a.translation),
                               coal.Box(*map(float, size_b)),
                               coal.Transform3s(world_M_b.rotation, world_M_b.translation),
                               req, res))


def touching_pairs(obj: ObjectModel, world_M_object: pin.SE3, obstacles: Sequence[Obstacle],
                   tol: float = 0.003) -> set[tuple[str, str, str]]:
    """(object part, obstacle, obstacle part) within `tol` (m) with O at `world_M_object`:
    the supports of the object, exempt at pick / place."""
    out = set()
    for part in obj:
        wMp = world_M_object * obj.object_M_part(part.name)
        for obs in obstacles:
            for bname, size, wMb in obs.boxes:
                if box_distance(part.size, wMp, size, wMb) < tol:
                    out.add((part.name, obs.name, bname))
    return out


@dataclass(frozen=True)
class _RobotGeom:
    name: str
    group: str
    parent_joint: int
    parent_frame: int
    placement: pin.SE3            # in the parent joint frame
    shape: object
    link: str                     # model-file body name, or 'hand' / 'object'
    obj_part: str | None = None


class ArmGeometry:
    """The arm's own geometries, read once per ArmKinematics from its model file.

    `geometry`: a `pin.GeometryModel` to use instead of the file's (tests, other arms);
    geometries on frames `link8` / `palm` count as the hand, the rest as the arm, and the
    file's finger geometries are dropped (HandGeometry closes the fingers per grasp)."""

    def __init__(self, kin: ArmKinematics, geometry: pin.GeometryModel | None = None):
        self.kin = kin
        full = geometry if geometry is not None else \
            pin.buildGeomFromMJCF(kin.model, str(kin.model_path), pin.GeometryType.COLLISION)
        self.ee_frame = kin.frame_id('ee')
        ee = kin.model.frames[self.ee_frame]
        self.ee_joint = ee.parentJoint
        self.joint_M_ee = pin.SE3(ee.placement)
        self.geoms: list[_RobotGeom] = []
        for go in full.geometryObjects:
            frame = kin.model.frames[go.parentFrame].name
            if frame.startswith(_FINGER_PREFIXES):
                continue
            group = 'hand' if frame in _HAND_FRAMES else 'arm'
            self.geoms.append(_RobotGeom(go.name, group, go.parentJoint, go.parentFrame,
                                         pin.SE3(go.placement), go.geometry, frame))


class CollisionScene:
    """Distances, validity and clearance cost for one grasp (hand posture + carried object).

    `arm`: ArmGeometry. `obstacles`: Obstacle list (world poses). `world_M_base`: the arm
    base in the world. `hand`, `posture`, `width`: the closed hand (None: no fingers).
    `obj`, `eMo`: the carried object and its pose in the flange frame (None: empty hand).
    `exempt`: per mode, (object part, obstacle, obstacle part) contacts that are allowed.
    """

    def __init__(self, arm: ArmGeometry, obstacles: Sequence[Obstacle], world_M_base: pin.SE3,
                 radii: SafetyRadii = SafetyRadii(), delta: float = float(np.finfo(float).eps),
                 hand: HandGeometry | None = None, posture: str | None = None,
                 width: float | None = None, obj: ObjectModel | None = None,
                 eMo: pin.SE3 | None = None,
                 exempt: Mapping[str, set] | None = None):
        if delta < 0:
            raise ValueError(f'CollisionScene: delta must be >= 0, got {delta!r}')
        self.arm = arm
        self.kin = arm.kin
        self.model = arm.kin.model
        self.data = self.model.createData()
        self.radii = radii
        self.delta = float(delta)
        self.obstacles = list(obstacles)
        base_M_world = world_M_base.inverse()
        robot = list(arm.geoms)
        jMe = arm.joint_M_ee
        if hand is not None and posture is not None and width is not None:
            for box in hand.finger_boxes(posture, width):
                robot.append(_RobotGeom(f'hand/{box.name}', 'hand', arm.ee_joint, arm.ee_frame,
                                        jMe * box.eM_box, coal.Box(*map(float, box.size)),
                                        'hand'))
        if obj is not None:
            if eMo is None:
                raise ValueError('CollisionScene: a carried object needs eMo')
            for part in obj:
                robot.append(_RobotGeom(f'object/{part.name}', 'object', arm.ee_joint,
                                        arm.ee_frame, jMe * eMo * obj.object_M_part(part.name),
                                        coal.Box(*map(float, part.size)), 'object', part.name))
        self.robot = robot
        gm = pin.GeometryModel()
        for g in robot:
            gm.addGeometryObject(pin.GeometryObject(g.name, g.parent_joint, g.parent_frame,
                                                    g.placement, g.shape))
        obstacle_ids = []   # (geometry id, obstacle index, obstacle name, part name)
        for oi, obs in enumerate(self.obstacles):
            for bname, size, wMb in obs.boxes:
                gid = gm.addGeometryObject(pin.GeometryObject(
                    f'obstacle/{obs.name}/{bname}', 0, 0, base_M_world * wMb,
                    coal.Box(*map(float, size))))
                obstacle_ids.append((gid, oi, obs.name, bname))
        supports = {key[1] for pairs in (exempt or {}).values() for key in pairs}
        # 'transfer': 'free' with the supports no longer supports, so the hand and the
        # carried object keep `beside` from them too, as between two lifts that end clear
        # of them (the object creeps and tilts in the soft grip: a path planned 5 mm over
        # the table carried a block's bottom 11 mm over it into it, pick_place, measured)
        rho = {mode: np.array([[radii.of(g.group, obs.name in supports and mode != 'transfer')
                                for obs in self.obstacles] for g in robot]
                              ).reshape(len(robot), len(self.obstacles)) for mode in MODES}
        pair_robot, pair_obstacle, pair_self, keys = [], [], [], []
        for li, g in enumerate(robot):
            for gid, oi, oname, bname in obstacle_ids:
                gm.addCollisionPair(pin.CollisionPair(li, gid))
                pair_robot.append(li)
                pair_obstacle.append(oi)
                pair_self.append(False)
                keys.append((g.obj_part, oname, bname))
        by_link = {}
        for li, g in enumerate(robot):
            by_link.setdefault(g.link, []).append(li)
        for li, g in enumerate(robot):
            links = _OBJECT_SELF_LINKS if g.group == 'object' else \
                _HAND_SELF_LINKS if g.group == 'hand' else ()
            for link in links:
                for lj in by_link.get(link, []):
                    gm.addCollisionPair(pin.CollisionPair(lj, li))
                    pair_robot.append(li)
                    pair_obstacle.append(-1)
                    pair_self.append(True)
                    keys.append((None, None, None))
        self.geom_model = gm
        self.pair_robot = np.asarray(pair_robot, dtype=int)
        self.pair_obstacle = np.asarray(pair_obstacle, dtype=int)
        self.pair_self = np.asarray(pair_self, dtype=bool)
        # per mode, each pair's safety radius (0 for the self-collision pairs)
        self.pair_rho = {mode: np.where(self.pair_self, 0.0,
                                        r[self.pair_robot, np.maximum(self.pair_obstacle, 0)])
                         for mode, r in rho.items()}
        self.n_pairs = len(pair_robot)
        exempt = {m: set(v) for m, v in (exempt or {}).items()}
        own = tuple(m for m in MODES if m != 'transfer')      # 'transfer' takes 'free's
        unknown = sorted(set(exempt) - set(own))
        if unknown:
            raise ValueError(f'CollisionScene: exempt modes must be in {own}, got {unknown}')
        self.active = {}
        self.gdata = {}
        for mode in MODES:
            allowed = exempt.get('free' if mode == 'transfer' else mode, set())
            mask = np.array([k[0] is not None and k in allowed for k in keys],
                            dtype=bool)
            self.active[mode] = ~mask
            gd = pin.GeometryData(gm)
            for k in range(self.n_pairs):
                gd.collisionRequests[k].security_margin = float(self.pair_rho[mode][k])
                if mask[k]:
                    gd.deactivateCollisionPair(k)
            self.gdata[mode] = gd
        self._obstacle_pairs = ~self.pair_self
        attached = np.array([g.parent_joint == arm.ee_joint for g in robot], dtype=bool)
        self._attached_pairs = self._obstacle_pairs & attached[self.pair_robot]
        self.n_robot = len(robot)
        self.n_obstacles = len(self.obstacles)
        self.rho = rho                  # mode -> (n_robot, n_obstacles) safety radii (m)

    # --- eq. 4-5 --------------------------------------------------------------------------
    def pair_distances(self, q: np.ndarray) -> np.ndarray:
        """Distance (m) of every collision pair at q (robot-obstacle pairs, then self)."""
        gd = self.gdata['free']
        pin.computeDistances(self.model, self.data, self.geom_model, gd, q)
        return np.fromiter((r.min_distance for r in gd.distanceResults), float, self.n_pairs)

    def min_distances(self, q: np.ndarray, mode: str = 'free') -> np.ndarray:
        """D_min of eq. 5 for every obstacle: an (n_robot, n_obstacles) matrix of the
        distance (m) from each robot geometry l to the nearest part of obstacle o
        (+inf where every pair is exempt in `mode`)."""
        d = self.pair_distances(q)
        return self._dmin(d, mode)

    def _dmin(self, d: np.ndarray, mode: str) -> np.ndarray:
        use = self._obstacle_pairs & self.active[_mode(mode)]
        out = np.full((self.n_robot, self.n_obstacles), np.inf)
        np.minimum.at(out, (self.pair_robot[use], self.pair_obstacle[use]), d[use])
        return out

    # --- eq. 6-7 --------------------------------------------------------------------------
    def cost(self, q: np.ndarray, mode: str = 'free') -> float:
        """Clearance cost C(q) of eq. 7 (1/m^2): +inf inside a safety radius, in self
        collision or outside the joint limits."""
        q = np.asarray(q, dtype=float)
        if not self.kin.within_limits(q):
            return float('inf')
        d = self.pair_distances(q)
        active = self.active[_mode(mode)]
        if np.any(d[self.pair_self & active] < 0.0):
            return float('inf')
        return clearance_cost(self._dmin(d, mode), self.rho[_mode(mode)], self.delta)

    def is_valid(self, q: np.ndarray, mode: str = 'free') -> bool:
        """True when C(q) is finite: joint limits, every d_min >= rho, no self collision
        (coal collision checks with the safety radius as security margin, early exit)."""
        q = np.asarray(q, dtype=float)
        if not self.kin.within_limits(q):
            return False
        return not pin.computeCollisions(self.model, self.data, self.geom_model,
                                         self.gdata[_mode(mode)], q, True)

    def flange_pose_clear(self, base_M_e: pin.SE3, mode: str = 'free') -> bool:
        """Whether the geometries rigidly attached to the flange (wrist link, hand, carried
        object) respect their safety radii with the flange at `base_M_e`: a test without
        any joint vector, so a pick or place pose that no configuration can reach safely is
        rejected before IK (the premature exit of 004 Fig. 3)."""
        active = self.active[_mode(mode)]
        jMe_inv = self.arm.joint_M_ee.inverse()
        placements = {}
        for k in np.nonzero(self._attached_pairs & active)[0]:
            pair = self.geom_model.collisionPairs[int(k)]
            li = pair.first
            if li not in placements:
                go = self.geom_model.geometryObjects[li]
                M = base_M_e * jMe_inv * go.placement
                placements[li] = (go.geometry, coal.Transform3s(M.rotation, M.translation))
            ob = self.geom_model.geometryObjects[pair.second]
            req, res = coal.DistanceRequest(), coal.DistanceResult()
            shape, tf = placements[li]
            d = coal.distance(shape, tf, ob.geometry,
                              coal.Transform3s(ob.placement.rotation, ob.placement.translation),
                              req, res)
            if d < self.pair_rho[mode][k]:
                return False
        return True


def _mode(mode: str) -> str:
    if mode not in MODES:
        raise ValueError(f'mode must be one of {MODES}, got {mode!r}')
    return mode
