"""Grasp candidates from any synthesiser, and a task-agnostic box-model generator (004 §III).

004 selects among the candidates of an off-the-shelf grasp synthesiser (GPD, GQ-CNN,
GraspNet); each candidate is a hand pose on the object and the synthesiser's own score.
`GraspCandidate` is that: the hand frame H in the object frame O (`oMh`), the hand posture,
the score (higher = better, the synthesiser's scale) and a label. Anything that returns a
list of them (`GraspSynthesiser`) can feed `select_grasp`.

`BoxGraspGenerator` is the built-in synthesiser on the box-tree model: antipodal face
grasps of the Barrett cylindrical postures on every part whose width fits the aperture,
from every face direction, with the two rolls (f3 on either side) and several positions
along the part, kept only when the hand boxes clear the other parts. Its score is about
stability only (close to the centre of mass, power over precision, a firm width), never
about the task: the top-scoring candidate is the "naive" baseline of 004 §IV.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Protocol, Sequence

import coal
import numpy as np
import pinocchio as pin

from physint_ros.core.grasp_selection.hand_geometry import HandGeometry, PREHENSILE_POSTURES
from physint_ros.core.object_model import ObjectModel

_AXES = np.eye(3)


@dataclass(frozen=True)
class GraspCandidate:
    """One grasp: hand frame H in the object frame O, the posture that forms it.

    `oMh`: pose of H in O (Z = approach direction into the part, X = closing axis).
    `posture`: the hand's posture name (config/hands/<hand>.yaml: postures).
    `score`: the synthesiser's quality (higher is better; only its order matters).
    `width`: the part's extent along the closing axis (m), for the finger geometry.
    `part`, `preshape`: the grasped part and the ideal preshape, when known.
    """

    oMh: pin.SE3
    posture: str
    score: float = 0.0
    label: str = ''
    width: float | None = None
    part: str | None = None
    preshape: str | None = None

    def oMe(self, eMh: pin.SE3) -> pin.SE3:
        """Flange pose in O for the hand frame EMH of the posture."""
        return self.oMh * eMh.inverse()

    def to_dict(self) -> dict:
        return {'label': self.label, 'posture': self.posture, 'score': float(self.score),
                'part': self.part, 'preshape': self.preshape, 'width': self.width,
                'oMh': {'xyz': [float(v) for v in self.oMh.translation],
                        'R': [[float(v) for v in row] for row in self.oMh.rotation]}}


class GraspSynthesiser(Protocol):
    """Anything that proposes grasps on an object model (GPD, GQ-CNN, ... or the box one)."""

    def candidates(self, model: ObjectModel, n: int, rng: np.random.Generator | None = None,
                   world_M_object: pin.SE3 | None = None) -> list[GraspCandidate]:
        ...


def center_of_mass(model: ObjectModel) -> np.ndarray:
    """Centre of mass of the box tree in O (m): declared part masses, else uniform density."""
    masses, centers = [], []
    for part in model:
        volume = float(np.prod(part.size))
        mass = part.dynamics.mass if part.dynamics.mass is not None else 1000.0 * volume
        masses.append(mass)
        centers.append(model.object_M_part(part.name).translation)
    masses = np.asarray(masses)
    return (np.asarray(centers) * masses[:, None]).sum(axis=0) / masses.sum()


def _box_shape(size: np.ndarray) -> coal.Box:
    return coal.Box(*map(float, size))


def _distance(shape_a, ref_M_a: pin.SE3, shape_b, ref_M_b: pin.SE3) -> float:
    """Distance (m) between two shapes placed in one common frame `ref`."""
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    return float(coal.distance(shape_a, coal.Transform3s(ref_M_a.rotation, ref_M_a.translation),
                               shape_b, coal.Transform3s(ref_M_b.rotation, ref_M_b.translation),
                               req, res))


@dataclass
class BoxGraspGenerator:
    """Antipodal face grasps on a box-tree model, ranked by a stability-only score.

    `hand`: hand geometry (default the Barrett config). `postures`: which postures to use.
    `offset_step`: spacing (m) of grasp positions along a part. `clearance`: minimum
    distance (m) of the hand boxes to the other parts of the object (and to the support
    plane when the object's world pose is given). `score_noise`: standard deviation of the
    noise a real synthesiser's score carries (sensor noise); `temperature`: how strongly
    `candidates` samples toward high scores (a synthesiser returns a sampled, ranked set,
    not always the same top n). Both only act when an rng is given.
    """

    hand: HandGeometry = field(default_factory=HandGeometry.from_config)
    postures: Sequence[str] = PREHENSILE_POSTURES
    offset_step: float = 0.03
    clearance: float = 0.003
    min_width: float = 0.005
    score_noise: float = 0.05
    temperature: float = 0.5

    # --- the whole pool -------------------------------------------------------------------
    def pool(self, model: ObjectModel, world_M_object: pin.SE3 | None = None
             ) -> list[GraspCandidate]:
        """Every feasible grasp on the model, best stability score first.

        With `world_M_object`, grasps whose hand would reach below the object's support
        plane (the lowest point of the object, Z up) are dropped, as a synthesiser working
        on a point cloud of the object on its table never proposes them.
        """
        com = center_of_mass(model)
        extent = max(float(np.max(p.size)) for p in model)
        shapes = {p.name: (_box_shape(p.size), model.object_M_part(p.name)) for p in model}
        support_z = None
        if world_M_object is not None:
            support_z = min(float(np.min(_box_corners(p.size, world_M_object *
                                                      model.object_M_part(p.name))[:, 2]))
                            for p in model)
        out = []
        for part in model:
            oMp = model.object_M_part(part.name)
            for posture in self.postures:
                gap = self.hand.palm_gap(posture)
                for ia in range(3):
                    for sa in (1.0, -1.0):
                        for ic in range(3):
                            if ic == ia:
                                continue
                            width = float(part.size[ic])
                            if not self.min_width <= width <= self.hand.max_width + 1e-9:
                                continue
                            it = 3 - ia - ic
                            half_depth = float(part.size[ia]) / 2
                            depth = min(half_depth, gap - self.clearance)
                            if depth <= 0:
                                continue
                            for s in self._offsets(float(part.size[it])):
                                for roll in (1.0, -1.0):
                                    cand = self._candidate(model, part.name, oMp, posture,
                                                           ia, sa, ic, it, roll, s,
                                                           half_depth - depth, width,
                                                           com, extent)
                                    if cand is None:
                                        continue
                                    if not self._clear(model, cand, shapes, world_M_object,
                                                       support_z):
                                        continue
                                    out.append(cand)
        out.sort(key=lambda c: -c.score)
        return out

    def _offsets(self, length: float) -> list[float]:
        usable = length / 2 - self.hand.finger_width / 2 - 0.005
        if usable < self.offset_step / 2:
            return [0.0]
        n = int(math.floor(usable / self.offset_step))
        return [k * self.offset_step for k in range(-n, n + 1)]

    def _candidate(self, model, part, oMp, posture, ia, sa, ic, it, roll, s, shift, width,
                   com, extent) -> GraspCandidate | None:
        z_p = -sa * _AXES[ia]            # approach: into the part, from its +sa face
        x_p = roll * _AXES[ic]
        y_p = np.cross(z_p, x_p)
        origin_p = s * _AXES[it] + sa * shift * _AXES[ia]
        pMh = pin.SE3(np.column_stack([x_p, y_p, z_p]), origin_p)
        oMh = oMp * pMh
        d_com = float(np.linalg.norm(oMh.translation - com))
        power = 1.0 if posture == 'cylindrical_power' else 0.0
        score = 0.55 * math.exp(-d_com / (0.25 * extent)) + 0.3 * power \
            + 0.15 * (1.0 - width / max(self.hand.max_width, 1e-9))
        face = ('+' if sa > 0 else '-') + 'xyz'[ia]
        label = (f'{part}:{posture.split("_")[1]}:{face}:close{"xyz"[ic]}:'
                 f'{"r0" if roll > 0 else "r180"}:s{s:+.3f}')
        return GraspCandidate(oMh, posture, round(score, 6), label, width, part,
                              posture)

    def _clear(self, model, cand, shapes, world_M_object, support_z) -> bool:
        eMh = self.hand.posture_eMh(cand.posture)
        oMe = cand.oMe(eMh)
        boxes = self.hand.boxes(cand.posture, float(cand.width))
        for box in boxes:
            shape = _box_shape(box.size)
            oMb = oMe * box.eM_box
            for name, (pshape, oMp) in shapes.items():
                if name == cand.part and box.name != 'palm':
                    continue           # fingers touch the grasped part by design
                if _distance(shape, oMb, pshape, oMp) < self.clearance:
                    return False
            if world_M_object is not None:
                support = coal.Halfspace(np.array([0.0, 0.0, 1.0]), support_z)
                if _distance(shape, world_M_object * oMb, support, pin.SE3.Identity()) \
                        < self.clearance:
                    return False
        return True

    # --- a synthesiser's answer -----------------------------------------------------------
    def candidates(self, model: ObjectModel, n: int = 10,
                   rng: np.random.Generator | None = None,
                   world_M_object: pin.SE3 | None = None) -> list[GraspCandidate]:
        """`n` candidates ranked by score (best first). Without an rng: the top n of the
        pool. With one: a sampled set as a synthesiser returns it (score noise, then n
        drawn without replacement with probability ~ exp(score / temperature))."""
        if n < 1:
            raise ValueError(f'candidates: n must be >= 1, got {n!r}')
        pool = self.pool(model, world_M_object)
        if not pool:
            return []
        if rng is None:
            return pool[:n]
        scores = np.array([c.score for c in pool]) + rng.normal(0.0, self.score_noise,
                                                                len(pool))
        weights = np.exp((scores - scores.max()) / self.temperature)
        k = min(n, len(pool))
        picked = rng.choice(len(pool), size=k, replace=False, p=weights / weights.sum())
        out = [GraspCandidate(pool[i].oMh, pool[i].posture, round(float(scores[i]), 6),
                              pool[i].label, pool[i].width, pool[i].part, pool[i].preshape)
               for i in picked]
        out.sort(key=lambda c: -c.score)
        return out


def _box_corners(size: np.ndarray, ref_M_box: pin.SE3) -> np.ndarray:
    """The 8 corners (rows, m) of a box of full extents `size`, in the frame `ref`."""
    half = np.asarray(size, dtype=float) / 2
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return (ref_M_box.rotation @ (signs * half).T).T + ref_M_box.translation


def top_candidate(candidates: Sequence[GraspCandidate]) -> GraspCandidate:
    """The naive choice of 004 §IV: the synthesiser's top-scoring candidate."""
    if not candidates:
        raise ValueError('top_candidate: no candidates')
    return max(candidates, key=lambda c: c.score)


__all__ = ['BoxGraspGenerator', 'GraspCandidate', 'GraspSynthesiser', 'center_of_mass',
           'top_candidate']
