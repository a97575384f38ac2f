"""Task-oriented grasp selection among candidates (004 §III, Fig. 2-3).

For every candidate grasp (hand frame H in the object frame O):

1. pick pose of the flange   base_M_e = base_M_world . world_M_object . oMh . hMe,
   place pose                base_M_e = base_M_world . world_M_goal   . oMh . hMe;
2. end-state comfort (box A of Fig. 3): IK and the null-space search of eq. 8-9 at the
   pick, then at the place, with the object attached; a candidate with no configuration of
   finite clearance cost (eq. 7) is discarded (`ik_failed_pick` / `ik_failed_place`), the
   premature exits of Fig. 3;
3. confidence (box B): a straight retreat of the object off its support at both ends
   (`Retreat`, default 5 cm up), and a path between the two lifted configurations (RRT-Connect with
   cost-aware shortcutting, `path.py`); no path -> `no_path`;
4. total cost = C(q*_pick) + C(q*_place) + path_weight * (line integral of C on the path),
   the master objective C_0(y) + v(y) of eq. 2a, evaluated once per candidate (the paper's
   one-shot two-step reading of the Benders decomposition).

The best candidate is the feasible one of least total cost; `SelectionResult` carries it,
its joint path (pick -> lift -> transfer -> lower -> place) and every candidate's
breakdown. `naive=True` evaluates only the synthesiser's top-scoring candidate with the
first collision-free IK solution (no comfort search): 004's baseline.

Frames: `world` (Z up), the arm base `base` at `world_M_base` (default world [0, 0, 0.5],
docs/conventions.md), the flange `ee`, H of the posture (`EMH` from the hand config).
"""
from __future__ import annotations

from dataclasses import dataclass, field
import time
from typing import Mapping, Sequence

import numpy as np
import pinocchio as pin

from physint_ros.core.grasp_selection.candidates import BoxGraspGenerator, GraspCandidate, \
    GraspSynthesiser, top_candidate
from physint_ros.core.grasp_selection.collision import ArmGeometry, as_obstacles, \
    CollisionScene, Obstacle, SafetyRadii, touching_pairs
from physint_ros.core.grasp_selection.comfort import comfort_search, ComfortConfig, \
    first_valid_ik, FlangeIK, ik_seeds
from physint_ros.core.grasp_selection.hand_geometry import HandGeometry
from physint_ros.core.grasp_selection.path import _integral, edge_valid, PathConfig, \
    plan_path, SceneSpace
from physint_ros.core.kinematics import ArmKinematics, PANDA_READY
from physint_ros.core.object_model import ObjectModel
from physint_ros.core.se3 import se3_from_xyz_rpy

STATUSES = ('ok', 'ik_failed_pick', 'ik_failed_place', 'no_path')
DEFAULT_WORLD_M_BASE = se3_from_xyz_rpy([0.0, 0.0, 0.5], [0.0, 0.0, 0.0])


@dataclass(frozen=True)
class SelectionConfig:
    """Settings of the selection (m, rad)."""

    radii: SafetyRadii = SafetyRadii()
    delta: float = float(np.finfo(float).eps)   # eq. 6's machine precision
    comfort: ComfortConfig = ComfortConfig()
    path: PathConfig = PathConfig()
    lift_step_m: float = 0.01      # Cartesian step of the straight retreats (m)
    lift_alternatives: int = 4     # next-best comfort configurations tried when q*'s retreat
                                   # is blocked
    support_tol: float = 0.003     # object-obstacle distance (m) that counts as support
    end_margin_rad: float = 0.2    # the pick and place configurations keep this from every
                                   # joint limit: the grasp controller turns the hand up to
                                   # 10 deg about its axis to square a part (joint 7 at
                                   # 2.897 of 2.8973 rad could not, seed 8 trial 18)
    n_candidates: int = 10         # asked from the synthesiser when none are given
    path_weight: float = 1.0


@dataclass(frozen=True)
class Retreat:
    """Straight motion of the object away from its pick or place pose: a unit
    `direction` in the world (default up: lift off the support) and a `distance_m`. At the
    place it is run backwards: the object arrives along -direction."""

    direction: tuple[float, float, float] = (0.0, 0.0, 1.0)
    distance_m: float = 0.05

    def world_offset(self, fraction: float) -> np.ndarray:
        d = np.asarray(self.direction, dtype=float)
        n = float(np.linalg.norm(d))
        if n < 1e-9 or self.distance_m < 0:
            raise ValueError(f'Retreat: expected a non-zero direction and distance >= 0, got '
                             f'{self.direction} / {self.distance_m}')
        return d / n * self.distance_m * fraction


@dataclass
class CandidateResult:
    """One candidate's evaluation: status (STATUSES), costs (1/m^2, path: 1/m^2 * rad),
    configurations (rad), the full joint path and the time spent (s)."""

    candidate: GraspCandidate
    status: str
    detail: str = ''
    cost_pick: float = float('inf')
    cost_place: float = float('inf')
    cost_path: float = float('inf')
    q_pick: np.ndarray | None = None
    q_place: np.ndarray | None = None
    path: np.ndarray | None = None
    path_modes: list[str] | None = None     # collision mode per waypoint (collision.MODES)
    time_s: float = 0.0
    time_pick_s: float = 0.0
    time_place_s: float = 0.0
    time_path_s: float = 0.0
    search_time_s: dict[str, float] = field(default_factory=dict)  # IK + eq. 8 per end
    cost_ik: dict[str, float] = field(default_factory=dict)  # C(q_0): the IK solution's
    ik_solutions_pick: int = 0
    ik_solutions_place: int = 0
    path_direct: bool = False

    @property
    def total(self) -> float:
        return self.cost_pick + self.cost_place + self.cost_path

    def to_dict(self) -> dict:
        def f(x):
            return float(x) if np.isfinite(x) else None
        return {'label': self.candidate.label, 'score': float(self.candidate.score),
                'status': self.status, 'detail': self.detail, 'cost_pick': f(self.cost_pick),
                'cost_place': f(self.cost_place), 'cost_path': f(self.cost_path),
                'total': f(self.total), 'time_s': self.time_s,
                'path_waypoints': 0 if self.path is None else int(len(self.path))}


@dataclass
class SelectionResult:
    """The chosen grasp and its path, with every candidate's breakdown."""

    best: CandidateResult | None
    candidates: list[CandidateResult]
    time_s: float
    world_M_base: pin.SE3
    hand_joint_targets: dict[str, float] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.best is not None

    @property
    def grasp(self) -> GraspCandidate | None:
        """The chosen candidate: `oMh` (hand frame in O) and `posture`."""
        return None if self.best is None else self.best.candidate

    @property
    def path(self) -> np.ndarray | None:
        """(N, 7) arm joint path (rad): pick, lift, transfer, lower, place."""
        return None if self.best is None else self.best.path

    def breakdown(self) -> dict[str, int]:
        out = {s: 0 for s in STATUSES}
        for c in self.candidates:
            out[c.status] += 1
        return out

    def to_dict(self) -> dict:
        return {'success': self.success,
                'grasp': None if self.grasp is None else self.grasp.to_dict(),
                'hand_joint_targets': self.hand_joint_targets,
                'path': None if self.path is None else self.path.tolist(),
                'time_s': self.time_s, 'breakdown': self.breakdown(),
                'candidates': [c.to_dict() for c in self.candidates]}


class GraspSelector:
    """Reusable selector: the arm (pinocchio, from the shared model file), its collision
    geometry, the hand and the settings, built once (a node keeps one)."""

    def __init__(self, kin: ArmKinematics | None = None, hand: HandGeometry | None = None,
                 config: SelectionConfig = SelectionConfig(),
                 synthesiser: GraspSynthesiser | None = None):
        self.kin = kin or ArmKinematics()
        self.arm = ArmGeometry(self.kin)
        self.hand = hand or HandGeometry.from_config()
        self.config = config
        self.ik = FlangeIK(self.kin, config.comfort)
        self.synthesiser = synthesiser or BoxGraspGenerator(self.hand)

    # --- public ---------------------------------------------------------------------------
    def select(self, model_or_objects: ObjectModel | Sequence[ObjectModel] |
               Mapping[str, ObjectModel], object_name: str | None, world_M_goal: pin.SE3,
               obstacles: Sequence[ObjectModel | Obstacle] = (),
               candidates: Sequence[GraspCandidate] | None = None, *,
               rng: np.random.Generator, world_M_base: pin.SE3 | None = None,
               naive: bool = False, object_may_touch: Sequence[str] = (),
               pick_retreat: Retreat = Retreat(), place_retreat: Retreat = Retreat()
               ) -> SelectionResult:
        """Choose the grasp for moving object `object_name` from its model pose to
        `world_M_goal` (pose of O in the world) among `candidates` (default: the
        synthesiser's `n_candidates`), avoiding `obstacles` (and every other object of
        `model_or_objects`). Randomness (IK seeds, RRT samples, synthesiser) from `rng`.

        `object_may_touch`: obstacles ("name" or "name/part") the carried object may enter
        while the robot may not, e.g. the zone where a person's hand will take the handle.
        `pick_retreat` / `place_retreat`: the straight motions off the support and into the
        goal (default 5 cm up; e.g. (-1, 0, 0) to slide into a shelf along +x).
        """
        t0 = time.perf_counter()
        obj, others = _target(model_or_objects, object_name)
        if not isinstance(world_M_goal, pin.SE3):
            raise TypeError(f'world_M_goal: expected pin.SE3, got {type(world_M_goal).__name__}')
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f'rng: expected numpy.random.Generator, got {type(rng).__name__}')
        world_M_base = DEFAULT_WORLD_M_BASE if world_M_base is None else world_M_base
        obs = as_obstacles([*others, *obstacles])
        world_M_object = obj.world_M_object()
        if candidates is None:
            candidates = self.synthesiser.candidates(obj, self.config.n_candidates, rng,
                                                     world_M_object)
        candidates = list(candidates)
        for c in candidates:
            if not isinstance(c, GraspCandidate):
                raise TypeError(f'candidates: expected GraspCandidate, got {type(c).__name__}')
        exempt = _exemptions(obj, world_M_object, world_M_goal, obs, self.config.support_tol,
                             object_may_touch)
        to_eval = [top_candidate(candidates)] if (naive and candidates) else candidates
        retreats = {'pick': pick_retreat, 'place': place_retreat}
        results = [self.evaluate(c, obj, world_M_object, world_M_goal, obs, exempt,
                                 world_M_base, rng, comfort=not naive, retreats=retreats)
                   for c in to_eval]
        ok = [r for r in results if r.status == 'ok']
        best = min(ok, key=lambda r: r.total) if ok else None
        targets = {} if best is None else \
            dict(self.hand.posture_joints.get(best.candidate.posture, {}))
        return SelectionResult(best, results, time.perf_counter() - t0, world_M_base, targets)

    def evaluate(self, cand: GraspCandidate, obj: ObjectModel, world_M_object: pin.SE3,
                 world_M_goal: pin.SE3, obstacles: Sequence[Obstacle],
                 exempt: Mapping[str, set], world_M_base: pin.SE3,
                 rng: np.random.Generator, comfort: bool = True,
                 retreats: Mapping[str, Retreat] | None = None) -> CandidateResult:
        """Steps 1-4 of the module docstring for one candidate."""
        t0 = time.perf_counter()
        cfg = self.config
        eMh = self.hand.posture_eMh(cand.posture)
        oMe = cand.oMe(eMh)
        width = cand.width if cand.width is not None else self.hand.max_width
        scene = CollisionScene(self.arm, obstacles, world_M_base, cfg.radii, cfg.delta,
                               self.hand, cand.posture, float(width), obj, oMe.inverse(),
                               exempt)
        base_M_world = world_M_base.inverse()
        out = CandidateResult(cand, 'ok')
        ends = {}
        base_M_e_at = {'pick': base_M_world * world_M_object * oMe,
                       'place': base_M_world * world_M_goal * oMe}
        # Premature exits first (004 Fig. 3): a pick or place pose where the hand, the wrist
        # or the object itself is within its safety radius needs no IK at all.
        for which in ('pick', 'place'):
            t = time.perf_counter()
            clear = scene.flange_pose_clear(base_M_e_at[which], which)
            setattr(out, f'time_{which}_s', time.perf_counter() - t)
            if not clear:
                out.status = f'ik_failed_{which}'
                out.detail = 'hand, wrist or object within its safety radius at the pose'
                out.time_s = time.perf_counter() - t0
                return out

        def roomy(q: np.ndarray) -> bool:
            """Within the joint limits less `end_margin_rad`."""
            return self.kin.within_limits(q, tol=-cfg.end_margin_rad)

        for which in ('pick', 'place'):
            t = time.perf_counter()
            base_M_e = base_M_e_at[which]
            first = _posture_seeds(base_M_e)
            seeds = first + ik_seeds(self.kin, rng, cfg.comfort.ik_attempts - 1)[1:]
            alternatives = []
            if comfort:
                res = comfort_search(self.ik, base_M_e,
                                     lambda q: scene.cost(q, which) if roomy(q)
                                     else float('inf'), rng, cfg.comfort, seeds)
                q, c, n_sol = res.q_best, res.cost_best, res.ik_solutions
                alternatives = _runners_up(res.visited, res.costs, cfg.lift_alternatives)
                if res.q0 is not None:
                    out.cost_ik[which] = res.cost0
            else:
                q, n_sol = first_valid_ik(self.ik, base_M_e,
                                          lambda q: roomy(q) and scene.is_valid(q, which),
                                          rng, cfg.comfort, seeds)
                c = scene.cost(q, which) if q is not None else float('inf')
            out.search_time_s[which] = time.perf_counter() - t
            setattr(out, f'time_{which}_s', getattr(out, f'time_{which}_s') +
                    out.search_time_s[which])
            setattr(out, f'ik_solutions_{which}', n_sol)
            if q is None or not np.isfinite(c):
                out.status = f'ik_failed_{which}'
                out.detail = 'unreachable' if n_sol == 0 else \
                    f'no collision-free configuration {cfg.end_margin_rad:g} rad inside ' \
                    f'the joint limits'
                out.time_s = time.perf_counter() - t0
                return out
            setattr(out, f'q_{which}', q)
            setattr(out, f'cost_{which}', c)
            ends[which] = ([(q, c)] + alternatives, base_M_e)
        t = time.perf_counter()
        lifts = {}
        for which in ('pick', 'place'):
            options, base_M_e = ends[which]
            retreat = (retreats or {}).get(which, Retreat())
            seg = None
            for q, c in options:     # the most comfortable configuration whose retreat is free
                seg = self._lift(scene, q, base_M_e, base_M_world, which, retreat)
                if seg is not None:
                    setattr(out, f'q_{which}', q)
                    setattr(out, f'cost_{which}', c)
                    break
            if seg is None:
                out.status, out.detail = 'no_path', f'lift blocked at {which}'
                out.time_path_s = time.perf_counter() - t
                out.time_s = time.perf_counter() - t0
                return out
            lifts[which] = seg
        ends = (lifts['pick'][-1], lifts['place'][-1])
        # `beside` from the supports too when both lifts end that far from them (a lift
        # straight up does; a slide out of a cubby ends on the support)
        mode = 'transfer' if all(scene.is_valid(q, 'transfer') for q in ends) else 'free'
        res = plan_path(SceneSpace(scene, mode), *ends, rng, cfg.path)
        out.time_path_s = time.perf_counter() - t
        if not res.found:
            out.status, out.detail = 'no_path', f'RRT-Connect: no path in {res.iterations} ' \
                                                 f'iterations'
            out.time_s = time.perf_counter() - t0
            return out
        lift_cost = 0.0
        for which in ('pick', 'place'):
            seg = lifts[which]
            costs = [scene.cost(q, which) for q in seg[:-1]] + [scene.cost(seg[-1], 'free')]
            lift_cost += _integral(seg, costs)
        out.cost_path = cfg.path_weight * (res.cost + lift_cost)
        out.path_direct = res.direct
        out.path = np.array(lifts['pick'] + list(res.path[1:-1]) + lifts['place'][::-1])
        n_pick, n_place = len(lifts['pick']), len(lifts['place'])
        out.path_modes = ['pick'] * (n_pick - 1) + ['free'] * (len(out.path) - n_pick - n_place
                                                               + 2) + ['place'] * (n_place - 1)
        out.time_s = time.perf_counter() - t0
        return out

    def verify(self, result: SelectionResult, model_or_objects, object_name: str | None,
               world_M_goal: pin.SE3, obstacles: Sequence[ObjectModel | Obstacle] = (),
               object_may_touch: Sequence[str] = (), resolution: float = 0.005
               ) -> tuple[bool, str]:
        """Independent check of a selection: the first waypoint holds the grasp at the
        pick, the last puts O at `world_M_goal` (1 mm, 0.5 deg), and every edge of the path
        is valid at `resolution` rad (finer than the planner's). Returns (ok, reason)."""
        if result.best is None or result.best.path is None:
            return False, 'no selection'
        obj, others = _target(model_or_objects, object_name)
        obs = as_obstacles([*others, *obstacles])
        cand = result.best.candidate
        cfg = self.config
        eMh = self.hand.posture_eMh(cand.posture)
        oMe = cand.oMe(eMh)
        width = cand.width if cand.width is not None else self.hand.max_width
        exempt = _exemptions(obj, obj.world_M_object(), world_M_goal, obs, cfg.support_tol,
                             object_may_touch)
        scene = CollisionScene(self.arm, obs, result.world_M_base, cfg.radii, cfg.delta,
                               self.hand, cand.posture, float(width), obj, oMe.inverse(),
                               exempt)
        path, modes = result.best.path, result.best.path_modes
        wMb = result.world_M_base
        for q, wMo, what in ((path[0], obj.world_M_object(), 'pick'),
                             (path[-1], world_M_goal, 'place')):
            err = pin.log6((wMb * self.ik.pose(q) * oMe.inverse()).actInv(wMo)).vector
            if np.linalg.norm(err[:3]) > 1e-3 or np.linalg.norm(err[3:]) > np.radians(0.5):
                return False, f'object not at its {what} pose (error {err.round(4).tolist()})'
        for k in range(len(path) - 1):
            pair = {modes[k], modes[k + 1]}
            mode = 'pick' if 'pick' in pair else 'place' if 'place' in pair else 'free'
            if not edge_valid(SceneSpace(scene, mode), path[k], path[k + 1], resolution,
                              check_ends=True):
                return False, f'edge {k} invalid at {resolution} rad ({mode})'
        return True, 'ok'

    def _lift(self, scene: CollisionScene, q: np.ndarray, base_M_e: pin.SE3,
              base_M_world: pin.SE3, mode: str, retreat: Retreat) -> list[np.ndarray] | None:
        """Joint path (rad) moving the flange straight along the retreat (world) from q:
        the contact with the support is allowed except at the end."""
        cfg = self.config
        path = [q]
        if retreat.distance_m <= 0:
            return path
        world_M_e = base_M_world.inverse() * base_M_e
        steps = max(1, int(np.ceil(retreat.distance_m / cfg.lift_step_m)))
        for k in range(1, steps + 1):
            world_M_lifted = pin.SE3(np.eye(3), retreat.world_offset(k / steps))
            base_M_e_lifted = base_M_world * world_M_lifted * world_M_e
            q_next = self.ik.project(path[-1], base_M_e_lifted)
            if q_next is None:
                return None
            check = 'free' if k == steps else mode
            if not scene.is_valid(q_next, check) or \
                    not edge_valid(SceneSpace(scene, mode), path[-1], q_next,
                                   cfg.path.fine_resolution):
                return None
            path.append(q_next)
        return path


def _exemptions(obj: ObjectModel, world_M_object: pin.SE3, world_M_goal: pin.SE3,
                obstacles: Sequence[Obstacle], tol: float,
                object_may_touch: Sequence[str]) -> dict[str, set]:
    """Allowed object contacts per collision mode: the supports at pick and at place, and
    the `object_may_touch` obstacles everywhere."""
    names = {o.name: o for o in obstacles}
    always = set()
    for ref in object_may_touch:
        oname, _, pname = str(ref).partition('/')
        if oname not in names:
            raise ValueError(f'object_may_touch: no obstacle {oname!r} '
                             f'(obstacles: {", ".join(names)})')
        boxes = [b for b, _, _ in names[oname].boxes]
        if pname and pname not in boxes:
            raise ValueError(f'object_may_touch: obstacle {oname!r} has no part {pname!r} '
                             f'(parts: {", ".join(boxes)})')
        always |= {(p.name, oname, b) for p in obj for b in boxes if not pname or b == pname}
    return {'free': set(always),
            'pick': touching_pairs(obj, world_M_object, obstacles, tol) | always,
            'place': touching_pairs(obj, world_M_goal, obstacles, tol) | always}


def _runners_up(visited: Sequence[np.ndarray], costs: Sequence[float], n: int,
                spacing: float = 0.2) -> list[tuple[np.ndarray, float]]:
    """The next `n` cheapest finite-cost configurations after the best, each at least
    `spacing` rad from those already taken."""
    order = np.argsort(costs)
    taken: list[tuple[np.ndarray, float]] = []
    best = None
    for k in order:
        c = float(costs[k])
        if not np.isfinite(c):
            break
        q = visited[k]
        if best is None:
            best = q
            continue
        if len(taken) >= n:
            break
        if all(np.linalg.norm(q - p) >= spacing for p, _ in [(best, 0.0)] + taken):
            taken.append((q, c))
    return taken


def _posture_seeds(base_M_e: pin.SE3) -> list[np.ndarray]:
    """The comfortable posture turned toward the target: joint 1 at its azimuth, and joint
    7 matching the flange's yaw about the vertical (exact for a flange pointing down, where
    the flange yaw is q1 - q7 in the ready posture); then the same with joint 7 as is."""
    seed = PANDA_READY.copy()
    x, y = base_M_e.translation[:2]
    seed[0] = float(np.clip(np.arctan2(y, x), -2.8, 2.8))
    x_axis = base_M_e.rotation[:, 0]
    yaw = float(np.arctan2(x_axis[1], x_axis[0]))
    turned = seed.copy()
    turned[6] = float(np.clip(np.arctan2(np.sin(seed[0] - yaw), np.cos(seed[0] - yaw)),
                              -2.85, 2.85))
    return [turned, seed]


def _target(model_or_objects, object_name) -> tuple[ObjectModel, list[ObjectModel]]:
    if isinstance(model_or_objects, ObjectModel):
        if object_name not in (None, model_or_objects.name):
            raise ValueError(f'select_grasp: object_name {object_name!r} does not match the '
                             f'model {model_or_objects.name!r}')
        return model_or_objects, []
    if isinstance(model_or_objects, Mapping):
        models = list(model_or_objects.values())
    else:
        models = list(model_or_objects)
    names = [m.name for m in models]
    if object_name not in names:
        raise ValueError(f'select_grasp: no object {object_name!r} among {names}')
    target = models[names.index(object_name)]
    return target, [m for m in models if m is not target]


_DEFAULT: dict[SelectionConfig, GraspSelector] = {}


def select_grasp(model_or_objects: ObjectModel | Sequence[ObjectModel] |
                 Mapping[str, ObjectModel], object_name: str | None, world_M_goal: pin.SE3,
                 obstacles: Sequence[ObjectModel | Obstacle] = (),
                 candidates: Sequence[GraspCandidate] | None = None, *,
                 rng: np.random.Generator, world_M_base: pin.SE3 | None = None,
                 config: SelectionConfig | None = None, selector: GraspSelector | None = None,
                 naive: bool = False, object_may_touch: Sequence[str] = (),
                 pick_retreat: Retreat = Retreat(), place_retreat: Retreat = Retreat()
                 ) -> SelectionResult:
    """Select the grasp of `object_name` for placing its frame O at `world_M_goal`
    (004 §III). See GraspSelector.select; a default selector (the package's Panda model,
    the Barrett hand) is built on first use and kept, one per config."""
    if selector is None:
        config = config or SelectionConfig()
        selector = _DEFAULT.get(config)
        if selector is None:
            selector = _DEFAULT[config] = GraspSelector(config=config)
    return selector.select(model_or_objects, object_name, world_M_goal, obstacles, candidates,
                           rng=rng, world_M_base=world_M_base, naive=naive,
                           object_may_touch=object_may_touch, pick_retreat=pick_retreat,
                           place_retreat=place_retreat)
