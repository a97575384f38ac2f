"""End-state comfort: inverse kinematics, then the null-space search of 004 eq. 8-9.

A pick or place fixes the flange pose `base_M_e` (the grasp and the object pose fix it);
the 7-DOF arm keeps one degree of redundancy, the self-motion manifold of joint vectors
with that flange pose. 004 §III-B explores it: start from an IK solution q_0, perturb the
configuration in the null space of the flange task,

    Delta q_k = (I - J_k^+ J_k) v                                               (eq. 9)

evaluate the clearance cost C(q_k) at every step, stop when the walk is back near q_0, and
keep q* = argmin C(q_k)                                                          (eq. 8).

Choices the paper leaves open, fixed here:
- v is the previous step's direction scaled to the step length (the first one is the null
  vector of J at q_0), and Delta q is rescaled to that length: with a fixed v the projected
  step shrinks to zero where v leaves the null space; with this v the walk follows the
  manifold at a constant pace. Each step is followed by a Newton correction
  q <- q + J^+ log6(e_M_e_des) back onto the flange pose (eq. 9 is first order), so every
  visited q has the flange pose to ~1e-10.
- The walk goes one way until it is back near q_0 (the manifold is closed) or meets a joint
  limit; after a limit it goes the other way from q_0.
- Several IK seeds can land on different self-motion manifolds (elbow, wrist branches);
  `comfort_search` walks up to `max_manifolds` of them and returns the best over all.

IK itself is the shared damped-least-squares `core.kinematics.DifferentialIK` iterated on
the pose error (pinocchio Jacobians and log6), within the joint limits.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
import pinocchio as pin

from physint_ros.core.kinematics import ArmKinematics, DifferentialIK, PANDA_READY


@dataclass(frozen=True)
class ComfortConfig:
    """Null-space search and IK settings (rad, m)."""

    step: float = 0.06              # |Delta q| per null-space step (rad)
    max_steps: int = 260            # steps over both directions of one manifold
    ik_attempts: int = 8            # IK seeds tried (the first: the comfortable posture)
    max_manifolds: int = 2          # distinct IK solutions whose manifold is walked
    ik_iterations: int = 80
    ik_tol: float = 1e-6            # |log6| of the flange pose error at convergence
    correction_tol: float = 1e-10
    correction_iterations: int = 6


@dataclass
class ComfortResult:
    """Outcome of eq. 8: the best configuration and what the search visited."""

    q_best: np.ndarray | None
    cost_best: float
    q0: np.ndarray | None
    cost0: float
    visited: list[np.ndarray] = field(default_factory=list)
    costs: list[float] = field(default_factory=list)
    ik_solutions: int = 0
    closed_loops: int = 0

    @property
    def found(self) -> bool:
        return self.q_best is not None and np.isfinite(self.cost_best)


class FlangeIK:
    """Position IK for the flange by iterating the shared DifferentialIK (DLS).

    `margin`: rad kept from the joint limits (DifferentialIK's bound)."""

    def __init__(self, kin: ArmKinematics, config: ComfortConfig = ComfortConfig(),
                 margin: float = 0.01):
        self.kin = kin
        self.config = config
        self.frame_id = kin.frame_id('ee')
        self.dik = DifferentialIK(kin, 'ee', posture_gain=0.0, margin=margin,
                                  damping=1e-4, damping_max=0.05)
        self.data = kin.model.createData()

    # --- kinematics on our own data (no shared state with other users of kin) -------------
    def pose(self, q: np.ndarray) -> pin.SE3:
        """base_M_e at q."""
        pin.framesForwardKinematics(self.kin.model, self.data, q)
        return pin.SE3(self.data.oMf[self.frame_id])

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """6 x 7 flange Jacobian, LOCAL (twist of the flange in its own frame)."""
        pin.computeJointJacobians(self.kin.model, self.data, q)
        pin.updateFramePlacement(self.kin.model, self.data, self.frame_id)
        return pin.getFrameJacobian(self.kin.model, self.data, self.frame_id, pin.LOCAL)

    def error(self, q: np.ndarray, base_M_e: pin.SE3) -> np.ndarray:
        """log6 of the flange pose error, in the flange frame ([v; w], m and rad)."""
        return np.array(pin.log6(self.pose(q).actInv(base_M_e)).vector)

    def solve(self, base_M_e: pin.SE3, q_seed: np.ndarray) -> np.ndarray | None:
        """A joint vector (rad) within the limits whose flange pose is `base_M_e`
        (|log6 error| < ik_tol), or None. Gives up early when the error stalls."""
        q = np.clip(np.asarray(q_seed, dtype=float), self.kin.lower, self.kin.upper)
        best = np.inf
        since = 0
        for _ in range(self.config.ik_iterations):
            err = self.error(q, base_M_e)
            norm = float(np.linalg.norm(err))
            if norm < self.config.ik_tol:
                return q if self.kin.within_limits(q) else None
            if norm < 0.9 * best:
                best, since = norm, 0
            else:
                since += 1
                if since > 8:
                    return None
            q = self.dik.step(q, err, 1.0, 'local').q_next
        return None

    def project(self, q: np.ndarray, base_M_e: pin.SE3) -> np.ndarray | None:
        """Newton correction back onto the flange pose (q += J^+ e); None if it fails."""
        for _ in range(self.config.correction_iterations):
            err = self.error(q, base_M_e)
            if np.linalg.norm(err) < self.config.correction_tol:
                return q
            J = self.jacobian(q)
            q = q + J.T @ np.linalg.solve(J @ J.T, err)
        return q if np.linalg.norm(self.error(q, base_M_e)) < 1e3 * self.config.correction_tol \
            else None


def null_space_direction(J: np.ndarray) -> np.ndarray:
    """Unit vector spanning the null space of a 6 x 7 Jacobian (its last right singular
    vector)."""
    return np.linalg.svd(J)[2][-1]


def null_space_step(ik: FlangeIK, q: np.ndarray, base_M_e: pin.SE3, v: np.ndarray,
                    step: float | None = None) -> np.ndarray | None:
    """One step of eq. 9: q + (I - J^+ J) v (rescaled to `step` rad when given), then the
    Newton correction onto the flange pose. None when the step degenerates."""
    J = ik.jacobian(q)
    v = np.asarray(v, dtype=float)
    try:   # (I - J^+ J) v with J^+ = J^T (J J^T)^-1, the right pseudo-inverse of eq. 9
        dq = v - J.T @ np.linalg.solve(J @ J.T, J @ v)
    except np.linalg.LinAlgError:
        return None
    norm = float(np.linalg.norm(dq))
    if norm < 1e-12:
        return None
    if step is not None:
        dq *= step / norm
    return ik.project(q + dq, base_M_e)


def walk_manifold(ik: FlangeIK, q0: np.ndarray, base_M_e: pin.SE3,
                  cost: Callable[[np.ndarray], float], config: ComfortConfig,
                  out: ComfortResult) -> bool:
    """Walk the self-motion manifold through q0 (eq. 8), appending to `out`. True when the
    walk came back near q0 (a closed loop)."""
    step = config.step
    n0 = null_space_direction(ik.jacobian(q0))
    budget = config.max_steps
    for sense in (1.0, -1.0):
        q, v = q0, sense * step * n0
        travelled, far = 0.0, False
        while budget > 0:
            budget -= 1
            q_new = null_space_step(ik, q, base_M_e, v, step)
            if q_new is None or not ik.kin.within_limits(q_new):
                break
            travelled += float(np.linalg.norm(q_new - q))
            d0 = float(np.linalg.norm(q_new - q0))
            far = far or d0 > 3 * step
            if far and d0 < 1.5 * step:
                return True
            out.visited.append(q_new)
            out.costs.append(cost(q_new))
            v = (q_new - q) * (step / max(float(np.linalg.norm(q_new - q)), 1e-12))
            q = q_new
    return False


def ik_seeds(kin: ArmKinematics, rng: np.random.Generator | None, n: int,
             first: Sequence[float] | None = None) -> list[np.ndarray]:
    """IK seeds: the comfortable posture (or `first`), then uniform draws in the limits."""
    seeds = [np.asarray(PANDA_READY if first is None else first, dtype=float)]
    while len(seeds) < n:
        if rng is None:
            break
        seeds.append(rng.uniform(kin.lower, kin.upper))
    return seeds


def comfort_search(ik: FlangeIK, base_M_e: pin.SE3, cost: Callable[[np.ndarray], float],
                   rng: np.random.Generator | None, config: ComfortConfig | None = None,
                   seeds: Sequence[np.ndarray] | None = None) -> ComfortResult:
    """IK at `base_M_e` (flange pose in the base frame), then the null-space search of
    eq. 8-9 on up to `max_manifolds` distinct IK solutions. Returns the configuration of
    least clearance cost C (`cost`, 1/m^2); `found` is False when no IK solution exists or
    every visited configuration has an infinite cost."""
    config = config or ik.config
    if seeds is None:
        seeds = ik_seeds(ik.kin, rng, config.ik_attempts)
    out = ComfortResult(None, float('inf'), None, float('inf'))
    for seed in seeds:
        if out.ik_solutions >= config.max_manifolds:
            break
        q0 = ik.solve(base_M_e, seed)
        if q0 is None:
            continue
        if out.visited and min(float(np.linalg.norm(q0 - qv)) for qv in out.visited) \
                < 2 * config.step:
            continue           # on a manifold already walked
        out.ik_solutions += 1
        c0 = cost(q0)
        if out.q0 is None:
            out.q0, out.cost0 = q0, c0
        out.visited.append(q0)
        out.costs.append(c0)
        if walk_manifold(ik, q0, base_M_e, cost, config, out):
            out.closed_loops += 1
    if out.costs:
        k = int(np.argmin(out.costs))
        if np.isfinite(out.costs[k]):
            out.q_best, out.cost_best = out.visited[k], float(out.costs[k])
    return out


def first_valid_ik(ik: FlangeIK, base_M_e: pin.SE3, valid: Callable[[np.ndarray], bool],
                   rng: np.random.Generator | None, config: ComfortConfig | None = None,
                   seeds: Sequence[np.ndarray] | None = None) -> tuple[np.ndarray | None, int]:
    """The naive baseline's IK: the first collision-free IK solution over the seeds (what a
    planner does with a single grasp), no comfort search. Returns (q or None, solutions)."""
    config = config or ik.config
    if seeds is None:
        seeds = ik_seeds(ik.kin, rng, config.ik_attempts)
    solutions = 0
    for seed in seeds:
        q = ik.solve(base_M_e, seed)
        if q is None:
            continue
        solutions += 1
        if valid(q):
            return q, solutions
    return None, solutions
