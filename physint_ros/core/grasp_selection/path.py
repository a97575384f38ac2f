"""A path between the optimal pick and place configurations: the primal of 004 eq. 2b.

RRT-Connect (Kuffner & LaValle 2000) in joint space, every edge checked at a fixed joint
resolution against the safety radii (a configuration is valid when the clearance cost
eq. 7 is finite), then cost-aware shortcutting: a straight shortcut between two waypoints
replaces the sub-path only when it is valid *and* its cost integral is lower. The cost of a
path is the line integral of C(q) (eq. 7) along it,

    v = sum_k (C(q_k) + C(q_k+1)) / 2 * |q_k+1 - q_k|        (1/m^2 * rad)

on the path resampled at `cost_resolution`: the confidence effect of 004 (clearance along
the whole motion). Why a sampling planner and not an optimiser: 004 Table I reports that
the optimisers (CHOMP, TrajOpt) fail most often in the tight pick-and-place scene while
RRTConnect with the eq. 7 cost succeeds; shortcutting on the cost recovers much of the
optimality at a bounded price. The straight edge is tried first (often free in open
scenes). Iterations and shortcut rounds are bounded; randomness comes from the caller's
Generator only.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


class PathSpace(Protocol):
    """What the planner needs from the scene: joint limits, validity and cost C(q)."""

    lower: np.ndarray
    upper: np.ndarray

    def is_valid(self, q: np.ndarray) -> bool:
        ...

    def cost(self, q: np.ndarray) -> float:
        ...


@dataclass(frozen=True)
class PathConfig:
    """Planner settings (rad unless stated)."""

    extend_step: float = 0.35         # RRT extension length (L2 in joint space)
    resolution: float = 0.025         # edge check while growing the trees: max joint change
    fine_resolution: float = 0.005    # edge check of shortcuts and of the returned path
    max_iterations: int = 1500        # RRT-Connect iterations (samples), over all attempts
    attempts: int = 3                 # re-plans when the path fails the fine check
    shortcut_rounds: int = 40
    cost_resolution: float = 0.1      # resampling of the cost integral


@dataclass
class PathResult:
    """The path (list of joint vectors, start and goal included) or None."""

    path: list[np.ndarray] | None
    iterations: int = 0
    cost: float = float('inf')
    length: float = float('inf')
    direct: bool = False
    shortcuts: int = 0
    tree_nodes: int = 0

    @property
    def found(self) -> bool:
        return self.path is not None


class SceneSpace:
    """Adapts a CollisionScene (one mode) to the planner."""

    def __init__(self, scene, mode: str = 'free'):
        self.scene = scene
        self.mode = mode
        self.lower = scene.kin.lower
        self.upper = scene.kin.upper

    def is_valid(self, q: np.ndarray) -> bool:
        return self.scene.is_valid(q, self.mode)

    def cost(self, q: np.ndarray) -> float:
        return self.scene.cost(q, self.mode)


def interpolate(q_a: np.ndarray, q_b: np.ndarray, resolution: float) -> np.ndarray:
    """Points from q_a to q_b (both included) with no joint changing by more than
    `resolution` between neighbours: an (n, dof) array."""
    n = max(1, int(np.ceil(float(np.max(np.abs(q_b - q_a))) / resolution)))
    s = np.linspace(0.0, 1.0, n + 1)[:, None]
    return q_a + s * (q_b - q_a)


def edge_valid(space: PathSpace, q_a: np.ndarray, q_b: np.ndarray, resolution: float,
               check_ends: bool = False) -> bool:
    """Every interpolated point of the straight edge is valid (ends too if asked)."""
    pts = interpolate(q_a, q_b, resolution)
    inner = pts if check_ends else pts[1:-1]
    if len(inner) == 0:
        return True
    # Check from both ends toward the middle: a blocked edge is found sooner on average.
    order = np.argsort(np.abs(np.arange(len(inner)) - (len(inner) - 1) / 2))[::-1]
    return all(space.is_valid(inner[i]) for i in order)


def resample(path: list[np.ndarray], resolution: float) -> list[np.ndarray]:
    out = [path[0]]
    for a, b in zip(path[:-1], path[1:]):
        out.extend(interpolate(a, b, resolution)[1:])
    return out


def path_length(path: list[np.ndarray]) -> float:
    return float(sum(np.linalg.norm(b - a) for a, b in zip(path[:-1], path[1:])))


def _integral(pts, costs) -> float:
    total = 0.0
    for k in range(len(pts) - 1):
        total += 0.5 * (costs[k] + costs[k + 1]) * float(np.linalg.norm(pts[k + 1] - pts[k]))
    return total


class _Tree:
    def __init__(self, root: np.ndarray, capacity: int):
        self.nodes = np.empty((capacity, root.size))
        self.nodes[0] = root
        self.parent = np.full(capacity, -1, dtype=int)
        self.n = 1

    def nearest(self, q: np.ndarray) -> int:
        d = np.sum((self.nodes[:self.n] - q) ** 2, axis=1)
        return int(np.argmin(d))

    def add(self, q: np.ndarray, parent: int) -> int:
        if self.n == len(self.nodes):
            self.nodes = np.vstack([self.nodes, np.empty_like(self.nodes)])
            self.parent = np.concatenate([self.parent, np.full(len(self.parent), -1)])
        self.nodes[self.n] = q
        self.parent[self.n] = parent
        self.n += 1
        return self.n - 1

    def branch(self, i: int) -> list[np.ndarray]:
        out = []
        while i >= 0:
            out.append(self.nodes[i].copy())
            i = self.parent[i]
        return out          # from node i back to the root


def _steer(q_from: np.ndarray, q_to: np.ndarray, step: float) -> tuple[np.ndarray, bool]:
    d = q_to - q_from
    norm = float(np.linalg.norm(d))
    if norm <= step:
        return q_to.copy(), True
    return q_from + d * (step / norm), False


def rrt_connect(space: PathSpace, q_start: np.ndarray, q_goal: np.ndarray,
                rng: np.random.Generator, config: PathConfig) -> tuple[list | None, int, int]:
    """Bidirectional RRT; returns (path or None, iterations used, tree nodes)."""
    trees = [_Tree(q_start, 256), _Tree(q_goal, 256)]
    res = config.resolution
    for it in range(1, config.max_iterations + 1):
        a, b = trees[0], trees[1]
        q_rand = rng.uniform(space.lower, space.upper)
        i_near = a.nearest(q_rand)
        q_new, _ = _steer(a.nodes[i_near], q_rand, config.extend_step)
        if space.is_valid(q_new) and edge_valid(space, a.nodes[i_near], q_new, res):
            i_new = a.add(q_new, i_near)
            # connect: greedy extensions of the other tree toward q_new
            j = b.nearest(q_new)
            while True:
                q_b, reached = _steer(b.nodes[j], q_new, config.extend_step)
                if not (reached or space.is_valid(q_b)) or \
                        not edge_valid(space, b.nodes[j], q_b, res):
                    break
                if reached:
                    branch_a = a.branch(i_new)[::-1]
                    branch_b = b.branch(j)
                    path = branch_a + branch_b
                    if np.linalg.norm(path[0] - q_start) > 1e-9:   # a was the goal tree
                        path = path[::-1]
                    return path, it, a.n + b.n
                j = b.add(q_b, j)
        trees.reverse()
    return None, config.max_iterations, trees[0].n + trees[1].n


def shortcut(space: PathSpace, path: list[np.ndarray], rng: np.random.Generator,
             config: PathConfig) -> tuple[list[np.ndarray], list[float], int]:
    """Cost-aware shortcutting: replace a sub-path by a straight edge when the edge is
    valid and its cost integral is lower. Works on the path resampled at cost_resolution,
    with the cost of every waypoint cached."""
    pts = resample(path, config.cost_resolution)
    costs = [space.cost(q) for q in pts]
    accepted = 0
    for _ in range(config.shortcut_rounds):
        if len(pts) < 3:
            break
        i, j = sorted(rng.choice(len(pts), size=2, replace=False))
        if j - i < 2:
            continue
        seg = list(interpolate(pts[i], pts[j], config.cost_resolution))
        if not edge_valid(space, pts[i], pts[j], config.fine_resolution):
            continue
        seg_costs = [costs[i]] + [space.cost(q) for q in seg[1:-1]] + [costs[j]]
        if not np.all(np.isfinite(seg_costs)):
            continue
        if _integral(seg, seg_costs) < _integral(pts[i:j + 1], costs[i:j + 1]):
            pts = pts[:i] + seg + pts[j + 1:]
            costs = costs[:i] + seg_costs + costs[j + 1:]
            accepted += 1
    return pts, costs, accepted


def path_valid(space: PathSpace, path: list[np.ndarray], resolution: float) -> bool:
    """Every edge of the path valid at `resolution` (the waypoints included)."""
    return all(edge_valid(space, a, b, resolution, check_ends=True)
               for a, b in zip(path[:-1], path[1:]))


def plan_path(space: PathSpace, q_start: np.ndarray, q_goal: np.ndarray,
              rng: np.random.Generator, config: PathConfig = PathConfig()) -> PathResult:
    """A valid path from q_start to q_goal with a low clearance-cost integral, or
    PathResult(path=None) when the ends are invalid or the iterations run out.

    Trees grow with edges checked at `resolution`; the shortcut path is then checked at
    `fine_resolution` and, when an edge fails there (a thin violation between two coarse
    checks), planned again (`attempts`, sharing `max_iterations`)."""
    q_start = np.asarray(q_start, dtype=float)
    q_goal = np.asarray(q_goal, dtype=float)
    if not (space.is_valid(q_start) and space.is_valid(q_goal)):
        return PathResult(None)
    budget = config.max_iterations
    used, nodes = 0, 0
    for attempt in range(config.attempts):
        direct = attempt == 0 and edge_valid(space, q_start, q_goal, config.resolution)
        if direct:
            pts = resample([q_start, q_goal], config.cost_resolution)
            costs, accepted = [space.cost(q) for q in pts], 0
        else:
            if budget <= 0:
                break
            sub = PathConfig(**{**config.__dict__, 'max_iterations': budget})
            raw, it, n = rrt_connect(space, q_start, q_goal, rng, sub)
            used, nodes, budget = used + it, nodes + n, budget - it
            if raw is None:
                break
            pts, costs, accepted = shortcut(space, raw, rng, config)
        if path_valid(space, pts, config.fine_resolution) and np.all(np.isfinite(costs)):
            return PathResult(pts, used, _integral(pts, costs), path_length(pts),
                              direct=direct, shortcuts=accepted, tree_nodes=nodes)
    return PathResult(None, used, tree_nodes=nodes)
