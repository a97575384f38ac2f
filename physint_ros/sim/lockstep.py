"""In-process lockstep loop: the MuJoCo emulator and the real control-core classes.

Per control period (no real-time pacing: as fast as the CPU allows):

    sensors -> FTConditioner (tare, low-pass, hand weight) -> compensated wrench
            -> GraspLinkEstimator (F/T, tactile, hand trajectory) -> HMG estimate
            -> GraspController (eq. 4: reach, preshape, close, hold HMG on Sc)
            -> TaskController (eq. 5-7: compliant task motion, done / failed)
            -> Emulator.step(grasp twist + task twist + finger targets)

The controllers see the *believed* object pose (the true pose composed with an error of
`perception_error` = rotation deg / translation m, drawn with a seeded numpy Generator);
the ground-truth joint values are used for scoring only.

`run_scenario_lockstep(plan, objects, ...)` returns a result dict (success, reason,
duration, phase durations, peak forces, object travel, time series). From a shell:

    python -m physint_ros.sim.lockstep door_handle_turn --rotation-deg 3 --translation-m 0.01
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass
import json
import sys
import time
from typing import Any, Mapping, Sequence

import numpy as np
import pinocchio as pin

from physint_msgs_py.records import PhysicalInteractionTask
from physint_ros.core.control.ft import FTConditioner
from physint_ros.core.control.grasp_controller import GraspController, GraspInputs
from physint_ros.core.control.task_controller import TaskController, TaskInputs
from physint_ros.core.control.transport import TransportController
from physint_ros.core.estimation.grasp_link import GraspLinkEstimator, GraspLinkInputs
from physint_ros.core.object_model import ObjectModel
from physint_ros.core.scenario import LiftGoal, LiftJudge, perturb_pose, PoseGoal
from physint_ros.sim.emulator import Commands, Emulator, EmulatorConfig, TwistCommand
from physint_ros.sim.scene import build_scene, FINGERS

PHASES = ('idle', 'reaching', 'grasping', 'interacting', 'done', 'failed')


@dataclass(frozen=True)
class SuccessSpec:
    """Ground-truth success: joint `<object>/<part>` travelled at least `at_least` (rad or
    m) from its start value; with `force_cap`, the peak force along the task direction
    reached `reach_fraction`·cap and stayed at most (1 + max_overshoot)·cap."""

    joint: str | None = None
    at_least: float | None = None
    force_cap: bool = True
    reach_fraction: float = 0.9
    max_overshoot: float = 0.2
    pose_goal: PoseGoal | None = None      # pick_place: O within its tolerances of the goal
    undisturbed_m: float = 0.005           # pick_place: other free bodies moved at most this
    lift: LiftGoal | None = None           # lift: raised, held, no slip (core.scenario)


def _series_dict(rows: list[tuple], names: Sequence[str]) -> dict[str, list[float]]:
    if not rows:
        return {n: [] for n in names}
    cols = list(zip(*rows))
    return {n: [float(v) for v in c] for n, c in zip(names, cols)}


def _hand_com(hand_cfg, plan: PhysicalInteractionTask) -> np.ndarray:
    """Centre of mass of the hand for the F/T gravity compensation (ft_sensor frame): the
    plan's posture's own (config/hands/<hand>.yaml: postures.<p>.center_of_mass) when the
    plan preshapes the fingers as that posture does, else the hand's (fingers straight).
    Curled fingers move it by up to 5 cm; with the straight-finger value a hand pitched
    135 degrees from its tare reads a phantom 0.15 N m (measured, pull hook)."""
    entry = hand_cfg.postures.get(plan.hand_posture) or {}
    joints = {k: float(v) for k, v in (entry.get('joints') or {}).items()}
    planned = {k: float(v) for k, v in plan.hand_joint_targets.items()}
    if entry.get('center_of_mass') is not None and joints == planned:
        return np.asarray(entry['center_of_mass'], dtype=float)
    return np.asarray(hand_cfg.center_of_mass, dtype=float)


class Lockstep:
    """The lockstep loop as an object: `step()` runs one control period, `run()` until the
    task ends (plus `settle_s`) or `timeout_s`, then `result()` scores it. The emulator
    (`emu`), the conditioner (`ft`), the estimator, both controllers and the latest
    outputs are attributes, for tests and plots. Arguments: `run_scenario_lockstep`."""

    def __init__(self, plan: PhysicalInteractionTask, objects: Sequence[str | ObjectModel],
                 *, world_M_base: pin.SE3 | None = None,
                 q_arm0: Sequence[float] | None = None,
                 perception_error: Mapping[str, float] | tuple[float, float] | None = None,
                 exact_error: bool = True, seed: int = 0, timeout_s: float = 40.0,
                 success: SuccessSpec | None = None, sensor_set: str = 'ft_tactile',
                 physics_dt: float = 0.001, control_period: float = 0.002,
                 ft_cutoff_hz: float = 60.0, settle_s: float = 0.3,
                 grasp_params: Mapping[str, Any] | None = None,
                 task_params: Mapping[str, Any] | None = None,
                 estimator_params: Mapping[str, Any] | None = None,
                 emulator_config: EmulatorConfig | None = None,
                 record_every: int = 5,
                 feasibility: 'FeasibilityChecker | None' = None,
                 alternatives: Sequence[PhysicalInteractionTask] = ()):
        self.wall0 = time.perf_counter()
        rng = np.random.default_rng(seed)
        if perception_error is None:
            rot_deg, trans_m = 0.0, 0.0
        elif isinstance(perception_error, Mapping):
            rot_deg = float(perception_error.get('rotation_deg', 0.0))
            trans_m = float(perception_error.get('translation_m', 0.0))
        else:
            rot_deg, trans_m = (float(v) for v in perception_error)
        self.plan = plan
        self.perception = {'rotation_deg': rot_deg, 'translation_m': trans_m, 'seed': seed,
                           'exact': exact_error}
        self.success = success or SuccessSpec()
        self.timeout_s = float(timeout_s)
        self.settle_s = float(settle_s)
        self.sensor_set = sensor_set
        self.record_every = max(1, int(record_every))
        scene = build_scene(objects, world_M_base=world_M_base, q_arm0=q_arm0,
                            hand0=plan.hand_joint_targets, timestep=physics_dt)
        cfg = emulator_config or EmulatorConfig(control_period=control_period,
                                                seed=int(rng.integers(2 ** 31)))
        self.emu = Emulator(scene, cfg, rng=np.random.default_rng(int(rng.integers(2 ** 31))))
        model = next((m for m in scene.objects if m.name == plan.object), None)
        if model is None:
            raise ValueError(f'Lockstep: the plan is for object {plan.object!r}, the scene has '
                             f'{[m.name for m in scene.objects]}')
        self.world_M_object_true = model.world_M_object()
        self.world_M_object = perturb_pose(self.world_M_object_true, rot_deg, trans_m, rng,
                                           exact=exact_error)
        self.rejected = ''
        self.feasibility = None
        if feasibility is not None and not plan.joint_path and not plan.reach_path:
            # whole-task check on the believed pose, as the planner node does it
            self.feasibility = feasibility.choose(
                [plan, *alternatives], model, self.world_M_object, scene.world_M_base,
                scene.q_arm0, others=[m for m in scene.objects if m.name != model.name])
            if self.feasibility.feasible:
                plan = self.plan = self.feasibility.plan
            else:
                self.rejected = self.feasibility.reason
        hand_cfg = scene.hand
        self.ee_M_sensor = hand_cfg.ee_M_ft
        self.e_M_h = plan.hand_frame.to_se3()
        self.ft = FTConditioner(hand_cfg.mass, _hand_com(hand_cfg, plan), cutoff_hz=ft_cutoff_hz)
        self.ft.tare(samples=50)
        est_params = {'pad_pitch_m': hand_cfg.pad.pitch,
                      'pad_stiffness_kpa_per_mm': hand_cfg.pad.stiffness_kpa_per_mm,
                      **dict(estimator_params or {})}
        self.estimator = GraspLinkEstimator(plan, sensor_set=sensor_set,
                                            ee_M_sensor=self.ee_M_sensor,
                                            pad_frames=self.pad_frames, **est_params)
        self.grasp = GraspController(plan, {'postures': hand_cfg.postures},
                                     world_M_base=scene.world_M_base,
                                     **{'use_tactile': sensor_set == 'ft_tactile',
                                        **dict(grasp_params or {})})
        # A plan with a joint path (pick_place) runs the transport as its task phase; the
        # grasp controller reaches and closes on the selected grasp as for any plan.
        if plan.joint_path:
            self.task = TransportController(plan, scene.world_M_base, self.ee_M_sensor,
                                            **dict(task_params or {}))
        else:
            self.task = TaskController(plan, self.ee_M_sensor, **dict(task_params or {}))
        self.free0 = {name: self.emu.body_pose(name) for name in scene.free_bodies}
        self.lift_body = None
        self.lift_judge = None
        if self.success.lift is not None:
            self.lift_body, self.lift_judge = self._lift_judge(scene, self.success.lift)
        self.h_M_s = self.e_M_h.actInv(self.ee_M_sensor)
        joint = self.success.joint
        self.q0 = self.emu.object_joint_positions().get(joint) if joint else None
        self.rows: list[tuple] = []
        self.phase_t: dict[str, float] = {}
        self.peak = {'force_task': 0.0, 'force_lateral': 0.0, 'torque': 0.0,
                     'constrained_force': 0.0, 'constrained_torque': 0.0, 'free_torque': 0.0,
                     'force_norm': 0.0}
        self.peak_raw = dict(self.peak)
        self._window: list[dict] = []
        self._interacted = False
        self.grasp_phase, self.task_phase, self.phase = 'idle', 'idle', 'idle'
        self.end_t: float | None = None
        self.reason = ''
        self.k = 0
        self.sensors = self.emu.sensors
        self.state = None
        self.g_out = None
        self.t_out = None
        self.wrench = None

    PEAK_WINDOW = 5            # control periods of the running median of the peaks
    SERIES = ('t', 'phase', 'force_task', 'force_task_filtered', 'force_lateral', 'torque',
              'joint', 'x', 'y', 'z', 'quality')

    def pad_frames(self, _joints=None) -> dict[str, pin.SE3]:
        """hand_M_pad of every fingertip pad, from the robot's own (emulated) kinematics."""
        world_M_hand = self.emu.sensors.world_M_ee * self.e_M_h
        return {f: world_M_hand.actInv(self.emu.site_pose(f'{f}_pad')) for f in FINGERS}

    def _lift_judge(self, scene, goal: LiftGoal) -> tuple[str, LiftJudge]:
        """The free body of the lifted object (its root) and a judge started from its
        ground-truth pose; the run must go on for the hold (settle_s >= hold_s)."""
        model = next((m for m in scene.objects if m.name == goal.object), None)
        body = None if model is None else f'{model.name}/{model.root}'
        if body not in scene.free_bodies:
            raise ValueError(f'Lockstep: success.lift.object {goal.object!r} is not a free '
                             f'body of the scene (free: {sorted(scene.free_bodies)})')
        self.settle_s = max(self.settle_s, goal.hold_s + 0.05)
        return body, LiftJudge(goal, self.emu.body_pose(body))

    @property
    def finished(self) -> bool:
        return self.end_t is not None and self.sensors.t - self.end_t >= self.settle_s

    def step(self) -> None:
        """One control period: sensors -> estimator -> controllers -> emulator."""
        sensors = self.sensors
        t = sensors.t
        world_M_ee = sensors.world_M_ee
        world_R_s = (world_M_ee * self.ee_M_sensor).rotation
        compensated = self.ft.step(sensors.wrench, world_R_s, t)
        wrench = None if self.ft.taring or self.k == 0 else compensated
        self.wrench = wrench
        tactile = {f: np.asarray(v, dtype=float) for f, v in sensors.tactile.items()}
        joints = sensors.hand_dict()
        state = self.estimator.step(GraspLinkInputs(
            world_M_ee, wrench, tactile, joints,
            hMg_model=self.grasp.model_hMg(world_M_ee, self.world_M_object),
            grasp_phase=self.grasp_phase,
            grasp_closed=any(s in ('contact', 'stalled')
                             for s in self.grasp.finger_states.values())), t)
        link = state if state.engaged else None
        g_out = self.grasp.step(GraspInputs(world_M_ee, self.world_M_object, joints, tactile,
                                            wrench, link, self.task_phase), t)
        t_out = self.task.step(TaskInputs(wrench, link, g_out.phase, world_M_ee), t)
        self.state, self.g_out, self.t_out = state, g_out, t_out
        self.grasp_phase, self.task_phase = g_out.phase, t_out.status.phase
        phase = self.task_phase if self.task_phase in ('done', 'failed') else g_out.phase
        if g_out.phase == 'failed':
            phase = 'failed'
        self._score(phase, t, world_M_ee)
        if phase in ('done', 'failed') and self.end_t is None:
            self.end_t = t
            self.reason = t_out.status.reason if self.task_phase in ('done', 'failed') \
                else g_out.reason
        if sensors.stopped and self.end_t is None:
            self.end_t, self.reason, phase = t, sensors.stop_reason, 'failed'
        self.phase = phase
        cmd = Commands(twists={'grasp': TwistCommand(g_out.twist_ee, 'ee', t),
                               'task': TwistCommand(t_out.twist_ee, 'ee', t)},
                       hand=getattr(t_out, 'finger_targets', None) or g_out.finger_targets,
                       posture=g_out.posture if g_out.posture is not None
                       else getattr(t_out, 'posture', None), posture_t=t)
        self.sensors = self.emu.step(cmd)
        self.k += 1
        if self.lift_judge is not None:      # ground truth: body pose, true hand frame
            self.lift_judge.observe(self.sensors.t, self.emu.body_pose(self.lift_body),
                                    self.emu.site_pose('ee') * self.e_M_h,
                                    self.task_phase == 'done')

    def _score(self, phase: str, t: float, world_M_ee: pin.SE3) -> None:
        """Peaks from the unfiltered compensated wrench (hand on object) in the
        controller's task frame T and at the hand frame H, from the first interaction
        step on; the ground-truth joint. Each peak is kept twice: raw (one control period)
        and as the running median of `PEAK_WINDOW` periods, which drops the one-sample
        impulses of MuJoCo's box-box contacts switching contact sets but keeps any
        overshoot that lasts longer than a few milliseconds (the scored value)."""
        self.phase_t[phase] = self.phase_t.get(phase, 0.0) + self.emu.control_period
        task = self.task
        raw_env = self.ft.last_unfiltered
        f_t = task.hand_on_object_in_task(raw_env, self.state.hMg)
        f_task = float(f_t[:3] @ task.dir_t) if task.kind != 'angular' else 0.0
        f_lat = float(np.linalg.norm(f_t[:3] - f_task * task.dir_t))
        w_h = -(self.h_M_s.dualAction @ raw_env)
        Sc = np.asarray(self.plan.Sc, dtype=float)
        if self.grasp_phase == 'interacting':
            self._interacted = True
        if getattr(self, '_interacted', False):
            sample = {'force_task': f_task, 'force_lateral': f_lat,
                      'torque': float(np.linalg.norm(f_t[3:])),
                      'force_norm': float(np.linalg.norm(f_t[:3])),
                      'constrained_force': float(np.linalg.norm(Sc[:3] * w_h[:3])),
                      'constrained_torque': float(np.linalg.norm(Sc[3:] * w_h[3:])),
                      'free_torque': float(np.linalg.norm((1 - Sc[3:]) * w_h[3:]))}
            self._window.append(sample)
            if len(self._window) > self.PEAK_WINDOW:
                self._window.pop(0)
            for key, value in sample.items():
                self.peak_raw[key] = max(self.peak_raw[key], value)
                if len(self._window) == self.PEAK_WINDOW:
                    med = float(np.median([w[key] for w in self._window]))
                    self.peak[key] = max(self.peak[key], med)
        if self.k % self.record_every == 0:
            joint = self.success.joint
            q = self.sensors.object_joints.get(joint, 0.0) if joint else 0.0
            p = (world_M_ee * self.e_M_h).translation
            self.rows.append((t, PHASES.index(phase), f_task, self.t_out.force_along_task,
                              f_lat, float(np.linalg.norm(f_t[3:])), q, p[0], p[1], p[2],
                              self.state.quality))

    def run(self) -> dict:
        if self.rejected:            # the plan failed its whole-task check: nothing moves
            self.end_t, self.reason, self.phase = self.sensors.t, \
                f'plan rejected: {self.rejected}', 'failed'
            return self.result()
        while not self.finished:
            if self.sensors.t >= self.timeout_s and self.end_t is None:
                self.end_t = self.sensors.t
                self.reason = (f'lockstep timeout after {self.timeout_s:.1f} s '
                               f'(phase {self.phase})')
                break
            self.step()
        return self.result()

    def result(self) -> dict:
        joint = self.success.joint
        task, grasp, peak, crit = self.task, self.grasp, self.peak, self.success
        q_end = self.emu.object_joint_positions().get(joint) if joint else None
        travel = abs(q_end - self.q0) if joint else None
        cap = task.force_cap
        checks = {'task_done': task.phase == 'done'}
        if joint and crit.at_least is not None:
            checks['joint_travel'] = bool(travel >= crit.at_least)
        if crit.force_cap and cap:
            checks['force_cap_reached'] = bool(peak['force_task'] >= crit.reach_fraction * cap)
            checks['force_cap_not_exceeded'] = bool(
                peak['force_task'] <= (1 + crit.max_overshoot) * cap)
        pose_result = {}
        if crit.pose_goal is not None:
            pose_result = self._pose_goal_result(crit)
            checks['pose_goal'] = pose_result['pose_goal_met']
            checks['no_unexpected_contact'] = bool(
                task.phase == 'done' and not pose_result['disturbed'])
        lift_result = {}
        if self.lift_judge is not None:
            checks.update(self.lift_judge.checks())
            lift_result = self.lift_judge.summary()
        final_phase = task.phase if task.phase in ('done', 'failed') else self.phase
        if self.rejected:
            final_phase = 'failed'
        state = self.state
        return {**pose_result, **lift_result,
            'success': bool(all(checks.values())),
            'reason': self.reason,
            'checks': checks,
            'final_phase': final_phase,
            'duration_s': float(self.end_t if self.end_t is not None else self.sensors.t),
            'phase_durations_s': {p: round(self.phase_t[p], 4) for p in PHASES
                                  if p in self.phase_t},
            'force_cap_N': cap,
            'peak_force_along_task_N': peak['force_task'],
            'peak_force_lateral_N': peak['force_lateral'],
            'peak_torque_Nm': peak['torque'],
            'peak_force_N': peak['force_norm'],
            'peak_constrained_force_N': peak['constrained_force'],
            'peak_constrained_torque_Nm': peak['constrained_torque'],
            'peak_free_torque_Nm': peak['free_torque'],
            'peak_force_along_task_raw_N': self.peak_raw['force_task'],
            'peak_force_lateral_raw_N': self.peak_raw['force_lateral'],
            'peak_torque_raw_Nm': self.peak_raw['torque'],
            'object_joint': joint,
            'object_travel': travel,
            'object_joint_final': q_end,
            'task_travel_estimate': float(task.travel),
            'grasp_reason': grasp.reason,
            'finger_states': grasp.finger_states,
            'grasp_link_quality': float(state.quality) if state is not None else 0.0,
            'grasp_link_delta_deg': [float(v) for v in np.degrees(state.delta)]
            if state is not None else [],
            'perception_error': dict(self.perception),
            'sensor_set': self.sensor_set,
            'hand_posture': self.plan.hand_posture,
            'plan_rejected': self.rejected,
            'feasibility': None if self.feasibility is None else self.feasibility.summary(),
            'wall_time_s': time.perf_counter() - self.wall0,
            'series': _series_dict(self.rows, self.SERIES),
        }


    def _pose_goal_result(self, crit: SuccessSpec) -> dict:
        """Ground truth of a pose goal: O's error to the goal (m, deg), and which other
        free bodies moved (an obstacle knocked is a collision)."""
        goal = crit.pose_goal
        model = next(m for m in self.emu.scene.objects if m.name == goal.object)
        world_M_o = self.emu.body_pose(f'{model.name}/{model.root}')
        error = goal.world_M_goal.actInv(world_M_o)
        err_m = float(np.linalg.norm(error.translation))
        err_deg = float(np.degrees(np.linalg.norm(pin.log3(error.rotation))))
        disturbed = {}
        for name, M0 in self.free0.items():
            if name.split('/')[0] == goal.object:
                continue
            moved = float(np.linalg.norm(self.emu.body_pose(name).translation -
                                         M0.translation))
            if moved > crit.undisturbed_m:
                disturbed[name] = moved
        return {'pose_goal_met': bool(err_m <= goal.position_tol_m and
                                      err_deg <= goal.rotation_tol_deg),
                'placement_error_m': err_m, 'placement_error_deg': err_deg,
                'object_final_xyz': [float(v) for v in world_M_o.translation],
                'disturbed': disturbed,
                'peak_contact_force_N': float(getattr(self.task, 'peak_contact_force', 0.0)),
                'task_stage': getattr(self.task, 'stage', '')}


def run_scenario_lockstep(plan: PhysicalInteractionTask,
                          objects: Sequence[str | ObjectModel], **kw) -> dict:
    """Run `plan` against the emulator in lockstep and score it on ground truth.

    objects: object names / models of the scene (the plan's object among them).
    Keyword arguments (all optional): world_M_base, q_arm0 (robot set-up);
    perception_error {'rotation_deg', 'translation_m'} (or a pair) of the believed pose,
    exact_error (exact magnitudes, else uniform up to them); seed (numpy Generator of the
    perception error and of the sensor noise); timeout_s (simulated s); success
    (SuccessSpec); sensor_set ('ft' | 'ft_tactile'); physics_dt, control_period (s);
    ft_cutoff_hz; settle_s (simulated s recorded after the end: the overshoot after the
    stop counts); grasp_params, task_params, estimator_params (controller parameters);
    emulator_config; record_every (control periods per time-series sample);
    feasibility (a FeasibilityChecker: the whole-task check on the believed pose first, a
    rejected plan ends the run at t = 0) and alternatives (the plan with the hand's other
    postures: the check takes the first the arm can carry out).
    Returns a JSON-serialisable dict (module docstring).
    """
    return Lockstep(plan, objects, **kw).run()


def run_named_scenario(name_or_path: str, *, rotation_deg: float | None = None,
                       translation_m: float | None = None, seed: int = 0,
                       sensor_set: str | None = None, timeout_s: float | None = None,
                       world_M_base: pin.SE3 | None = None, check_feasibility: bool = True,
                       object_poses: Mapping[str, pin.SE3] | None = None, **kw) -> dict:
    """Load a scenario (config/scenarios/), plan its request, run it in lockstep.
    `world_M_base` overrides the scenario's robot base pose; `object_poses` the world pose
    of objects by name (the model's frame, as a scenario's `pose:`: furniture elsewhere);
    `check_feasibility` runs the
    whole-task check (core.feasibility) on the believed pose before anything moves, as
    the interaction planner node does (a rejected plan ends the run at t = 0)."""
    from physint_ros.core.pick_place import is_pick_place, plan_pick_place
    from physint_ros.core.planner import plan_alternatives
    from physint_ros.core.scenario import load_scenario

    sc = load_scenario(name_or_path)
    steps = sc.steps()
    if len(steps) != 1:
        raise ValueError(f'{sc.source}: lockstep runs one-step scenarios, got {len(steps)}')
    step = steps[0]
    base = sc.robot.world_M_base if world_M_base is None else world_M_base
    models = list(sc.models)
    for name, M in (object_poses or {}).items():
        k = next((i for i, m in enumerate(models) if m.name == name), None)
        if k is None:
            raise ValueError(f'{sc.source}: object_poses names {name!r}, the scene has '
                             f'{[m.name for m in models]}')
        models[k] = models[k].with_world_pose(M)
    by_name = {m.name: m for m in models}
    alternatives: list[PhysicalInteractionTask] = []
    if isinstance(step, PhysicalInteractionTask):
        plan = step
    elif is_pick_place(step):
        plan, _ = plan_pick_place(models, step, _selector(), rng=np.random.default_rng(seed),
                                  world_M_base=base)
    else:
        plan, *alternatives = plan_alternatives(by_name[step.object], step)
    err = sc.perception_error
    crit = sc.success
    fc = crit.force_cap
    success = SuccessSpec(crit.joint, crit.at_least, fc is not None,
                          fc.reach_fraction if fc else 0.9, fc.max_overshoot if fc else 0.2,
                          crit.pose_goal, lift=crit.lift)
    return run_scenario_lockstep(
        plan, models, feasibility=_checker() if check_feasibility else None,
        alternatives=alternatives,
        world_M_base=base,
        q_arm0=sc.robot.joints,
        perception_error={'rotation_deg': err.rotation_deg if rotation_deg is None
                          else rotation_deg,
                          'translation_m': err.translation_m if translation_m is None
                          else translation_m},
        seed=seed, timeout_s=sc.timeout_s if timeout_s is None else timeout_s,
        success=success,
        sensor_set=sensor_set or sc.sensor_set, **kw)


_SELECTOR = []
_CHECKER = []


def _checker():
    """One FeasibilityChecker per process (building it loads the arm model)."""
    if not _CHECKER:
        from physint_ros.core.feasibility import FeasibilityChecker
        _CHECKER.append(FeasibilityChecker())
    return _CHECKER[0]


def _selector():
    """One GraspSelector per process (building it loads the arm and hand models)."""
    if not _SELECTOR:
        from physint_ros.core.grasp_selection import GraspSelector
        _SELECTOR.append(GraspSelector())
    return _SELECTOR[0]


def summary(result: Mapping[str, Any]) -> dict:
    """The result without the time series (what the CLI prints)."""
    return {k: v for k, v in result.items() if k != 'series'}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog='python -m physint_ros.sim.lockstep',
        description='Run a scenario in-process against the MuJoCo emulator (lockstep).')
    parser.add_argument('scenario', help='scenario name (config/scenarios/) or path')
    parser.add_argument('--rotation-deg', type=float, default=None)
    parser.add_argument('--translation-m', type=float, default=None)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--sensor-set', choices=('ft', 'ft_tactile'), default=None)
    parser.add_argument('--base-z', type=float, default=None,
                        help='override the robot base height (m), base at x = y = 0')
    args = parser.parse_args(argv)
    base = None if args.base_z is None else pin.SE3(np.eye(3), np.array([0.0, 0.0, args.base_z]))
    result = run_named_scenario(args.scenario, rotation_deg=args.rotation_deg,
                                translation_m=args.translation_m, seed=args.seed,
                                sensor_set=args.sensor_set, world_M_base=base)
    print(json.dumps(summary(result), indent=2))
    return 0 if result['success'] else 1


if __name__ == '__main__':
    sys.exit(main())
