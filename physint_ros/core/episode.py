"""One scenario trial, the same object in-process, through ROS and in the benchmark.

After dm_control's `Task`: an `Episode` draws the believed poses from its seed (once, here:
with the same seed the lockstep loop and the object-model server see the same error),
records each sample it is fed, decides when the trial ends (the task's end plus a settle
time, or the timeout) and scores it on ground truth. Its callers only feed it:

    episode = Episode(scenario, seed=3, rotation_deg=5, translation_m=0.02)
    believed = episode.believed_poses()          # {object name: world_M_object}
    episode.begin(t, joints, root_poses); episode.use_plan(plan, hand.ft_sensor)
    ... episode.phase(t, phase); episode.wrench(t, w, hMg); episode.joints(t, q);
        episode.body(t, name, world_M_root); episode.hand(t, world_M_ee)
    episode.end(t, phase, reason); ... until episode.finished(t)
    result = episode.result()

Each criterion is judged on one signal, everywhere (docs/design.md, Judging):
- travel: the largest |q - q0| of the success joint (the emulator's joint value) from the
  start of the trial;
- force: the compensated wrench the controllers see (tared, gravity-compensated, low-passed
  at the pipeline's ft_cutoff_hz: `ft/wrench_compensated`), moved to the task frame
  through the grasp link, from the first interaction sample on: peak along the task
  direction (`free`, what the cap limits) and across it (`constrained`);
- disturbance (with a pose goal): the largest displacement of every other object's frame
  O from where it was at the start (the emulator's root pose);
- pose goal: the object's final frame O against the goal; lift: `LiftJudge`.
"""
from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np
import pinocchio as pin

from physint_msgs_py.records import PhysicalInteractionTask
from physint_ros.core.object_model import ObjectModel
from physint_ros.core.scenario import (LiftJudge, perturb_pose, pose_goal_error, Scenario,
                                       success_checks)

SETTLE_S = 0.5           # measured after the end: an overshoot after the stop counts
UNDISTURBED_M = 0.005    # with a pose goal, other objects may move at most this
PHASES = ('idle', 'planning', 'reaching', 'grasping', 'interacting', 'done', 'failed')
SERIES = ('t', 'phase', 'force_free', 'force_constrained', 'torque', 'joint')


def draw_believed_poses(models: Sequence[ObjectModel], rotation_deg: float,
                        translation_m: float, seed: int, exact: bool = False
                        ) -> dict[str, pin.SE3]:
    """The believed world pose of every object's frame O: the true pose composed with a
    rotation about a random axis and a translation in a random direction (core.scenario
    perturb_pose: magnitudes uniform up to the bounds, or exactly them), drawn in the
    models' order from one numpy Generator seeded with `seed`."""
    rng = np.random.default_rng(int(seed))
    return {m.name: perturb_pose(m.world_M_object(), rotation_deg, translation_m, rng,
                                 exact=exact) for m in models}


def believed_models(models: Sequence[ObjectModel], believed: Mapping[str, pin.SE3]
                    ) -> list[ObjectModel]:
    """The models at their believed poses (what the object-model server publishes and the
    planner plans on): each model's world pose set so that its frame O lands on
    `believed[name]`."""
    out = []
    for m in models:
        root_M_parent = m.part(m.root).parent_M_part.inverse()
        out.append(m.with_world_pose(believed[m.name] * root_M_parent))
    return out


class Episode:
    """A trial of `scenario` (module docstring). Bounds and seed default to the scenario's
    perception_error (seed 0 without one); `exact` applies the bounds as magnitudes."""

    def __init__(self, scenario: Scenario, *, seed: int | None = None,
                 rotation_deg: float | None = None, translation_m: float | None = None,
                 exact: bool = False, sensor_set: str | None = None,
                 timeout_s: float | None = None, record_every: int = 1,
                 pose_errors: Mapping[str, pin.SE3] | None = None):
        pe = scenario.perception_error
        # set errors instead of a draw: believed O = true O . error (in O's axes), for the
        # named objects; the others exact (a protocol like 001 §6.2.3's: 5 deg about each
        # axis of the object frame, both signs); in process only (the object-model server
        # draws from the seed)
        self.pose_errors = dict(pose_errors) if pose_errors is not None else None
        self.record_every = max(1, int(record_every))
        self._samples = 0
        self.scenario = scenario
        self.success = scenario.success
        self.rotation_deg = float(pe.rotation_deg if rotation_deg is None else rotation_deg)
        self.translation_m = float(pe.translation_m if translation_m is None
                                   else translation_m)
        self.seed = int(seed if seed is not None else (pe.seed or 0))
        self.exact = bool(exact)
        self.sensor_set = sensor_set or scenario.sensor_set
        self.timeout_s = float(scenario.timeout_s if timeout_s is None else timeout_s)
        lift = self.success.lift
        self.settle_s = SETTLE_S if lift is None else max(SETTLE_S, lift.hold_s + 0.05)
        self._believed: dict[str, pin.SE3] | None = None
        self.t0: float | None = None
        self.end_t: float | None = None
        self.end_phase = ''
        self.reason = ''
        self.plan: PhysicalInteractionTask | None = None
        self._frames = None
        self.phase_t: dict[str, float] = {}
        self._phase: tuple[float, str] | None = None
        self.interacting = False
        self.q0: float | None = None
        self.q_last: float | None = None
        self.travel = 0.0
        self.peaks = {'force': 0.0, 'free': 0.0, 'constrained': 0.0, 'torque': 0.0}
        self.rows: list[tuple] = []
        self.roots0: dict[str, pin.SE3] = {}
        self.roots: dict[str, pin.SE3] = {}
        self.world_M_ee: pin.SE3 | None = None
        self.lift_judge: LiftJudge | None = None
        self.task_done = False

    # --- the draw ----------------------------------------------------------------------------
    @property
    def perception(self) -> dict[str, Any]:
        if self.pose_errors is not None:
            return {'pose_errors': {
                name: {'rotation_deg': [round(math.degrees(v), 6) for v in
                                        pin.log3(M.rotation)],
                       'translation_m': [round(float(v), 6) for v in M.translation]}
                for name, M in self.pose_errors.items()}}
        return {'rotation_deg': self.rotation_deg, 'translation_m': self.translation_m,
                'seed': self.seed, 'exact': self.exact}

    def believed_poses(self, models: Sequence[ObjectModel] | None = None
                       ) -> dict[str, pin.SE3]:
        """{object: believed world_M_object}, drawn once (the scenario's models by default;
        the object-model server passes the same list in the same order)."""
        if self._believed is None:
            listed = list(models if models is not None else self.scenario.models)
            if self.pose_errors is None:
                self._believed = draw_believed_poses(listed, self.rotation_deg,
                                                     self.translation_m, self.seed, self.exact)
            else:
                unknown = sorted(set(self.pose_errors) - {m.name for m in listed})
                if unknown:
                    raise ValueError(f'Episode: pose_errors name {unknown}, the scene has '
                                     f'{[m.name for m in listed]}')
                self._believed = {m.name: m.world_M_object() * self.pose_errors.get(
                    m.name, pin.SE3.Identity()) for m in listed}
        return self._believed

    # --- recording ---------------------------------------------------------------------------
    def begin(self, t: float, joints: Mapping[str, float],
              roots: Mapping[str, pin.SE3]) -> None:
        """Start the trial at time t (the request) from the ground truth then: the object
        joints and every object's root pose (frame O). Travel and disturbance are judged
        from here, also when no plan ever comes."""
        self.t0 = float(t)
        joint = self.success.joint
        self.q0 = None if joint is None else joints.get(joint)
        self.roots0 = {k: pin.SE3(v) for k, v in roots.items()}
        self.roots = dict(self.roots0)
        lift = self.success.lift
        if lift is not None:
            if lift.object not in roots:
                raise ValueError(f'{self.scenario.source}: success.lift.object '
                                 f'{lift.object!r} has no ground-truth pose (objects: '
                                 f'{sorted(roots)})')
            self.lift_judge = LiftJudge(lift, roots[lift.object])

    def use_plan(self, plan: PhysicalInteractionTask, ee_M_sensor: pin.SE3) -> None:
        """The plan being executed (its task frames give the force's free and constrained
        axes); the next step of an object task switches to its plan, same trial."""
        from physint_ros.core.control.task_controller import TaskController
        self.plan = plan
        self._frames = None if plan.joint_path else TaskController(plan, ee_M_sensor)
        self.h_M_s = plan.hand_frame.to_se3().actInv(ee_M_sensor)

    def phase(self, t: float, phase: str) -> None:
        """The run's phase at t (time per phase; the force is judged from 'interacting')."""
        if self._phase is not None:
            t_prev, name = self._phase
            self.phase_t[name] = self.phase_t.get(name, 0.0) + max(0.0, t - t_prev)
        self._phase = (float(t), phase)
        if phase == 'interacting':
            self.interacting = True
        if phase == 'done':
            self.task_done = True

    def wrench(self, t: float, wrench: np.ndarray, hMg: pin.SE3) -> None:
        """A compensated wrench sample (sensor frame, environment on hand) with the grasp
        link of that moment."""
        if not self.interacting or self.plan is None or \
                self.end_t is not None and t > self.end_t + self.settle_s:
            return
        w = np.asarray(wrench, dtype=float)
        w_hand = -(self.h_M_s.dualAction @ w)          # hand on object, at H, hand axes
        if self._frames is not None:      # an angular task has no free force axis
            f_t = self._frames.hand_on_object_in_task(w, hMg)
            free = float(f_t[:3] @ self._frames.dir_t) if self._frames.kind != 'angular' \
                else 0.0
            across = float(np.linalg.norm(f_t[:3] - free * self._frames.dir_t))
            force = float(np.linalg.norm(f_t[:3]))
        else:                                          # a transport: no task direction
            free, force = 0.0, float(np.linalg.norm(w_hand[:3]))
            across = force
        torque = float(np.linalg.norm(w_hand[3:]))
        p = self.peaks
        p['force'] = max(p['force'], force)
        p['free'] = max(p['free'], free)
        p['constrained'] = max(p['constrained'], across)
        p['torque'] = max(p['torque'], torque)
        self._samples += 1
        if (self._samples - 1) % self.record_every == 0:
            phase = PHASES.index(self._phase[1]) if self._phase and \
                self._phase[1] in PHASES else 0
            joint = self.q_last - self.q0 if self.q_last is not None and \
                self.q0 is not None else 0.0
            self.rows.append((float(t) - self.t0, phase, free, across, torque, joint))

    def joints(self, t: float, joints: Mapping[str, float]) -> None:
        """Ground-truth object joint values."""
        joint = self.success.joint
        if joint is None or joint not in joints:
            return
        q = float(joints[joint])
        if self.q0 is None:
            self.q0 = q
        self.q_last = q
        self.travel = max(self.travel, abs(q - self.q0))

    def hand(self, t: float, world_M_ee: pin.SE3) -> None:
        """The emulator's flange pose (the lift's slip is judged in the true hand frame)."""
        self.world_M_ee = world_M_ee

    def body(self, t: float, name: str, world_M_root: pin.SE3) -> None:
        """Ground-truth world pose of an object's frame O."""
        self.roots[name] = world_M_root
        if self.lift_judge is not None and name == self.success.lift.object and \
                self.world_M_ee is not None and self.plan is not None:
            self.lift_judge.observe(t, world_M_root,
                                    self.world_M_ee * self.plan.hand_frame.to_se3(),
                                    self.task_done)

    # --- termination -------------------------------------------------------------------------
    def end(self, t: float, phase: str, reason: str) -> None:
        """The run ended at t (the first call counts): 'done' or 'failed', why."""
        if self.end_t is None:
            self.end_t, self.end_phase, self.reason = float(t), phase, reason
            self.phase(t, phase)

    def finished(self, t: float) -> bool:
        """Ended and settled (a lift's hold included)."""
        return self.end_t is not None and t - self.end_t >= self.settle_s

    def timed_out(self, t: float) -> bool:
        return self.t0 is not None and t - self.t0 >= self.timeout_s

    # --- scoring -----------------------------------------------------------------------------
    def disturbed(self) -> dict[str, float]:
        """Objects other than the goal's that moved more than UNDISTURBED_M (m)."""
        goal = self.success.pose_goal
        out = {}
        for name, M0 in self.roots0.items():
            if goal is None or name == goal.object:
                continue
            moved = float(np.linalg.norm(self.roots[name].translation - M0.translation))
            if moved > UNDISTURBED_M:
                out[name] = moved
        return out

    def checks(self, force_cap: float | None) -> dict[str, bool]:
        """The named checks of the scenario's success block (all must hold)."""
        goal = self.success.pose_goal
        done = self.end_phase == 'done'
        checks = success_checks(self.success, task_done=done,
                                joint_travel=self.travel if self.q0 is not None else None,
                                peak_force_along_task=self.peaks['free'], force_cap=force_cap,
                                world_M_object_final=self.roots.get(goal.object)
                                if goal is not None else None)
        if goal is not None:
            checks['no_unexpected_contact'] = bool(done and not self.disturbed())
        if self.success.lift is not None:
            if self.lift_judge is None:
                checks.update({'lift_height': False, 'lift_held': False,
                               'lift_no_slip': False})
            else:
                checks.update(self.lift_judge.checks())
        return checks

    def result(self, force_cap: float | None = None) -> dict[str, Any]:
        """The judged trial: success, reason, checks and the figures (module docstring),
        times in the clock the episode was fed (simulated s), JSON-serialisable."""
        checks = self.checks(force_cap)
        success = self.end_phase == 'done' and all(checks.values())
        reason = self.reason
        if self.end_phase == 'done' and not success:
            reason = f'{reason}; but not met: ' + ', '.join(k for k, v in checks.items()
                                                           if not v)
        if self.end_t is None:
            reason = reason or 'did not end'
        out: dict[str, Any] = {
            'success': bool(success), 'reason': reason, 'checks': checks,
            'final_phase': self.end_phase or 'failed',
            'duration_s': None if self.t0 is None or self.end_t is None
            else round(self.end_t - self.t0, 4),
            'phase_durations_s': {p: round(v, 4) for p, v in self.phase_t.items()},
            'force_cap_N': force_cap,
            'peak_force_N': self.peaks['force'], 'peak_force_free_N': self.peaks['free'],
            'peak_force_constrained_N': self.peaks['constrained'],
            'peak_torque_hand_Nm': self.peaks['torque'],
            'object_joint': self.success.joint,
            'object_travel': self.travel if self.q0 is not None else None,
            'object_travel_final': abs(self.q_last - self.q0)
            if self.q0 is not None and self.q_last is not None else None,
            'perception_error': self.perception, 'sensor_set': self.sensor_set,
        }
        goal = self.success.pose_goal
        if goal is not None:
            final = self.roots.get(goal.object)
            out['placement_error_m'], out['placement_error_deg'] = \
                (None, None) if final is None else pose_goal_error(goal, final)
            out['disturbed'] = self.disturbed()
        if self.lift_judge is not None:
            out.update(self.lift_judge.summary())
        out['series'] = {name: [r[k] for r in self.rows] for k, name in enumerate(SERIES)}
        return out
