"""In-process lockstep loop: the MuJoCo emulator and the real control-core classes.

Per control period (no real-time pacing: as fast as the CPU allows):

    sensors -> FTConditioner (tare, low-pass, hand weight) -> compensated wrench
            -> GraspLinkEstimator (F/T, tactile, hand trajectory) -> HMG estimate
            -> GraspController (eq. 4: reach, preshape, close, hold HMG on Sc)
            -> TaskController (eq. 5-7: compliant task motion, done / failed)
            -> Emulator.step(grasp twist + task twist + finger targets)

The controllers are built by core.pipeline from config/params/*.yaml, as the nodes build
them, and get each sensor stream at the emulator node's publish rate. They see the
*believed* object pose, drawn by the episode (core.episode) from its seed: the draw the
object-model server makes for the same seed. The episode judges on ground truth.

`run_named_scenario(name, ...)` returns the episode's result dict (success, reason,
checks, duration, phase durations, peak forces, object travel, time series) plus what
only the loop knows (grasp-link quality, feasibility, wall time). From a shell:

    python -m physint_ros.sim.lockstep door_handle_turn --rotation-deg 3 --translation-m 0.01
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any, Mapping, Sequence, TYPE_CHECKING

import numpy as np
import pinocchio as pin

from physint_msgs_py.records import PhysicalInteractionTask
from physint_ros.core import pipeline
from physint_ros.core.control.grasp_controller import GraspInputs
from physint_ros.core.control.task_controller import TaskInputs
from physint_ros.core.episode import believed_models, Episode
from physint_ros.core.estimation.grasp_link import GraspLinkInputs
from physint_ros.core.hands import load_hand
from physint_ros.core.object_model import ObjectModel
from physint_ros.core.pad_frames import PadFrames
from physint_ros.core.pipeline import PipelineParams
from physint_ros.sim.emulator import Commands, Emulator, TwistCommand
from physint_ros.sim.emulator_params import (emulator_config, load_emulator_params,
                                             periods_per_sample, stream_every)
from physint_ros.sim.scene import build_scene

if TYPE_CHECKING:
    from physint_ros.core.feasibility import FeasibilityChecker



class Lockstep:
    """The lockstep loop as an object: `step()` runs one control period, `run()` until the
    episode ends (plus its settle time) or times out, then `result()` scores it.

    The pipeline is the nodes' (core.pipeline, from config/params/*.yaml) and the
    emulator's config the emulator node's (sim.emulator_params); each sensor stream
    reaches the controllers at the emulator node's publish rate (the last sample is held
    in between, as the nodes hold their latest message), and the grasp link reaches the
    task controller at the grasp controller's `estimate_rate_hz`. The believed object pose
    is the episode's draw (core.episode), the same the object-model server serves.

    plan: the plan to run (the first of `alternatives` the feasibility check accepts);
    episode: the trial (core.episode.Episode) that draws, records, ends and judges it;
    objects: the scene (default: the scenario's models); world_M_base, q_arm0: the robot
    set-up (default: the scenario's); params: PipelineParams (default: the files');
    emulator_params: the emulator node's parameters (default: its file), with
    `emulator_overrides` (EmulatorConfig fields); feasibility: a FeasibilityChecker (the
    whole-task check on the believed pose first: a rejected plan ends the run at t = 0).
    The emulator, the controllers and the latest outputs are attributes, for tests."""

    def __init__(self, plan: PhysicalInteractionTask, episode: Episode, *,
                 objects: Sequence[str | ObjectModel] | None = None,
                 world_M_base: pin.SE3 | None = None,
                 q_arm0: Sequence[float] | None = None,
                 params: PipelineParams | None = None,
                 emulator_params: Mapping[str, Any] | None = None,
                 emulator_overrides: Mapping[str, Any] | None = None,
                 feasibility: 'FeasibilityChecker | None' = None,
                 alternatives: Sequence[PhysicalInteractionTask] = (),
                 next_steps: Sequence[Any] = (), plan_step: Any = None):
        self.wall0 = time.perf_counter()
        sc = episode.scenario
        self.episode = episode
        self.plan = plan
        self.timeout_s = episode.timeout_s
        self.sensor_set = episode.sensor_set
        self.params = (params or PipelineParams.from_params_files()).with_sensor_set(
            episode.sensor_set)
        ep = dict(emulator_params or load_emulator_params())
        self.every = {s: stream_every(ep, s) for s in
                      ('wrench', 'ee_pose', 'joint_states', 'tactile', 'object_joints')}
        self.every['estimate'] = periods_per_sample(self.params.estimate_rate_hz,
                                                    float(ep['control_period']))
        models = list(objects) if objects is not None else list(sc.models)
        scene = build_scene(models, world_M_base=world_M_base if world_M_base is not None
                            else sc.robot.world_M_base,
                            q_arm0=q_arm0 if q_arm0 is not None else sc.robot.joints,
                            hand0=plan.hand_joint_targets, timestep=float(ep['timestep']))
        self.emu = Emulator(scene, emulator_config(
            ep, **{'seed': episode.seed, **dict(emulator_overrides or {})}))
        self.scene = scene
        self.checker = feasibility
        self.hand = load_hand(scene.hand.source)
        self.ee_M_sensor = self.hand.ft_sensor
        self.ft = pipeline.conditioner(self.hand, self.params, plan)
        self.roots = {m.name: f'{m.name}/{m.root}' for m in scene.objects}
        self.k = 0
        self.sensors = self.emu.sensors
        self.wrench = None          # the held compensated wrench (None: taring)
        self._held: dict[str, Any] = {}
        self._next_steps = list(next_steps)
        self._plan_step = plan_step
        self.steps: list[dict] = []       # per step: plan, how it ended, its part's travel
        episode.begin(self.sensors.t, self.sensors.object_joints, self._root_poses())
        self._use(plan, alternatives, scene.q_arm0)

    def _use(self, plan: PhysicalInteractionTask,
             alternatives: Sequence[PhysicalInteractionTask], q_start) -> None:
        """Run `plan` from here: the whole-task check from the arm's configuration
        `q_start` (the first of the posture alternatives it accepts), then fresh
        controllers, as the nodes build them when a plan arrives."""
        scene, episode = self.scene, self.episode
        model = next((m for m in scene.objects if m.name == plan.object), None)
        if model is None:
            raise ValueError(f'Lockstep: the plan is for object {plan.object!r}, the scene has '
                             f'{[m.name for m in scene.objects]}')
        believed = episode.believed_poses(scene.objects)
        self.world_M_object = believed[model.name]
        self.rejected = ''
        self.feasibility = None
        if self.checker is not None and not plan.reach_path:
            # whole-task check on the believed poses, as the planner node does it
            self.feasibility = self.checker.choose(
                [plan, *alternatives], model, self.world_M_object, scene.world_M_base,
                q_start, others=believed_models(
                    [m for m in scene.objects if m.name != model.name], believed))
            if self.feasibility.feasible:
                plan = self.feasibility.plan
            else:
                self.rejected = self.feasibility.reason
        self.plan = plan
        # gravity compensation with the posture the check chose (the grasp controller
        # node's _adopt_plan): a conditioner built for another posture reads a phantom
        # wrench (the sliding door's side push fell from 17 to 9 of 20 under error)
        self.ft.com_sensor = pipeline.hand_center_of_mass(self.hand, plan)
        joints = self.sensors.object_joints
        own = f'{plan.object}/{plan.part}'
        self.steps.append({'request_id': plan.request_id, 'part': plan.part,
                           'action': plan.action, 'hand_posture': plan.hand_posture,
                           'rejected': self.rejected, 'task_reason': '',
                           'grasp_reason': '', 'joint': own if own in joints else None,
                           'joint_travel': 0.0, '_q0': joints.get(own)})
        hand, prm = self.hand, self.params
        self.e_M_h = plan.hand_frame.to_se3()
        pads = PadFrames(self.e_M_h)
        self.estimator = pipeline.estimator(plan, hand, prm, pad_frames=pads)
        self.grasp = pipeline.grasp_controller(plan, hand, prm, scene.world_M_base,
                                               pad_frames=pads)
        self.task = pipeline.task_controller(plan, hand, prm, scene.world_M_base)
        self.grasp_phase, self.task_phase, self.phase = 'idle', 'idle', 'idle'
        self.state = None
        self.g_out = None
        self.t_out = None
        self._link = None           # the grasp link as the task controller last got it
        self._engaged = False
        episode.use_plan(plan, self.ee_M_sensor)
        episode.phase(self.sensors.t, 'reaching')

    def _next_step(self) -> None:
        """The next step of an object task, planned now (as the planner node plans the
        request the orchestrator sends when a step is done) and checked from where the
        arm is; the F/T is tared again, free of contact after the release (the grasp
        controller node's `tare_on_plan`)."""
        plan, *alternatives = self._plan_step(self._next_steps.pop(0))
        self.ft.tare(self.params.tare_samples)
        self.wrench = None
        self._use(plan, alternatives, self.sensors.arm_q.copy())
        if self.rejected:
            self.episode.end(self.sensors.t, 'failed', f'plan rejected: {self.rejected}')

    def _root_poses(self) -> dict[str, pin.SE3]:
        return {name: self.emu.body_pose(body) for name, body in self.roots.items()}

    @property
    def finished(self) -> bool:
        return self.episode.finished(self.sensors.t)

    def _due(self, stream: str) -> bool:
        return self.k % self.every[stream] == 0

    def _sample(self) -> None:
        """Refresh the held sensor values that the emulator node publishes this period."""
        s, held = self.sensors, self._held
        if self._due('ee_pose'):
            held['world_M_ee'] = s.world_M_ee
            self.episode.hand(s.t, s.world_M_ee)
        if self._due('joint_states'):
            held['joints'] = s.hand_dict()
        if self._due('tactile'):
            held['tactile'] = {f: np.asarray(v, dtype=float) for f, v in s.tactile.items()}
        if self._due('wrench'):            # the grasp controller node's _on_wrench
            world_R_s = (s.world_M_ee * self.ee_M_sensor).rotation
            compensated = self.ft.step(s.wrench, world_R_s, s.t)
            self.wrench = None if self.ft.taring else compensated
            if self.wrench is not None and self.state is not None:
                self.episode.wrench(s.t, self.wrench, self.state.hMg)
        if self._due('object_joints'):      # ground truth, for the judge only
            self.episode.joints(s.t, s.object_joints)
            rec = self.steps[-1]
            if rec['joint'] is not None:      # the grasped part's own joint, per step
                rec['joint_travel'] = max(rec['joint_travel'],
                                          abs(s.object_joints[rec['joint']] - rec['_q0']))
            for name, M in self._root_poses().items():
                self.episode.body(s.t, name, M)

    def step(self) -> None:
        """One control period: sensors -> estimator -> controllers -> emulator."""
        t = self.sensors.t
        self._sample()
        if self.rejected:                  # a later step's plan failed its check: hold
            self.sensors = self.emu.step(Commands())
            self.k += 1
            return
        held = self._held
        world_M_ee, joints, tactile = held['world_M_ee'], held['joints'], held['tactile']
        wrench = self.wrench
        state = self.estimator.step(GraspLinkInputs(
            world_M_ee, wrench, tactile, joints,
            hMg_model=self.grasp.model_hMg(world_M_ee, self.world_M_object),
            grasp_phase=self.grasp_phase), t)
        link = state if state.engaged else None
        g_out = self.grasp.step(GraspInputs(world_M_ee, self.world_M_object, joints, tactile,
                                            wrench, link, self.task_phase), t)
        if state.engaged != self._engaged or self._due('estimate'):
            # grasp_link (PoseStamped HMG), as the task controller node subscribes to it
            self._link = state.hMg if state.engaged else None
            self._engaged = state.engaged
        t_out = self.task.step(TaskInputs(wrench, self._link, g_out.phase, world_M_ee), t)
        self.state, self.g_out, self.t_out = state, g_out, t_out
        self.grasp_phase, self.task_phase = g_out.phase, t_out.status.phase
        phase = self.task_phase if self.task_phase in ('done', 'failed') else g_out.phase
        if g_out.phase == 'failed':
            phase = 'failed'
        if phase == 'done' and g_out.phase != 'done':
            phase = 'interacting'            # releasing the part (a step another follows)
        if phase in ('done', 'failed') or self.sensors.stopped:
            self.steps[-1].update(task_reason=t_out.status.reason, grasp_reason=g_out.reason)
        if phase == 'done' and self._next_steps:
            self.sensors = self.emu.step(self._commands(g_out, t_out, t))
            self.k += 1
            self._next_step()
            return
        if phase != self.phase:
            self.episode.phase(t, phase)
        if phase in ('done', 'failed'):
            self.episode.end(t, phase, t_out.status.reason if self.task_phase in
                             ('done', 'failed') else g_out.reason)
        if self.sensors.stopped:
            self.episode.end(t, 'failed', self.sensors.stop_reason)
            phase = 'failed'
        self.phase = phase
        self.sensors = self.emu.step(self._commands(g_out, t_out, t))
        self.k += 1

    @staticmethod
    def _commands(g_out, t_out, t: float) -> Commands:
        return Commands(twists={'grasp': TwistCommand(g_out.twist_ee, 'ee', t),
                                'task': TwistCommand(t_out.twist_ee, 'ee', t)},
                        hand=getattr(t_out, 'finger_targets', None) or g_out.finger_targets,
                        posture=g_out.posture if g_out.posture is not None
                        else getattr(t_out, 'posture', None), posture_t=t)

    def run(self) -> dict:
        ep = self.episode
        if self.rejected:            # the plan failed its whole-task check: nothing moves
            ep.end(self.sensors.t, 'failed', f'plan rejected: {self.rejected}')
            return self.result()
        while not self.finished:
            if ep.timed_out(self.sensors.t) and ep.end_t is None:
                ep.end(self.sensors.t, 'failed', f'lockstep timeout after '
                       f'{self.timeout_s:.1f} s (phase {self.phase})')
                break
            self.step()
        return self.result()

    def result(self) -> dict:
        """The episode's judgement plus what only the in-process loop knows."""
        task, grasp, state = self.task, self.grasp, self.state
        out = self.episode.result(task.force_cap)
        out.update({
            'task_travel_estimate': float(task.travel),
            'grasp_reason': grasp.reason,
            'finger_states': grasp.finger_states,
            'grasp_shift_m': [float(v) for v in grasp.g_shift],
            'grasp_link_quality': float(state.quality) if state is not None else 0.0,
            'grasp_link_delta_deg': [float(v) for v in np.degrees(state.delta)]
            if state is not None else [],
            'hand_posture': self.plan.hand_posture,
            'plan_rejected': self.rejected,
            'feasibility': None if self.feasibility is None else self.feasibility.summary(),
            'peak_contact_force_N': float(getattr(task, 'peak_contact_force', 0.0)),
            'task_stage': getattr(task, 'stage', ''),
            'steps': [{k: v for k, v in rec.items() if not k.startswith('_')}
                      for rec in self.steps],
            'wall_time_s': time.perf_counter() - self.wall0,
        })
        return out


def run_named_scenario(name_or_path: str, *, rotation_deg: float | None = None,
                       translation_m: float | None = None, seed: int | None = None,
                       exact_error: bool = False, sensor_set: str | None = None,
                       timeout_s: float | None = None, world_M_base: pin.SE3 | None = None,
                       check_feasibility: bool = True,
                       object_poses: Mapping[str, pin.SE3] | None = None,
                       pose_errors: Mapping[str, pin.SE3] | None = None,
                       record_every: int = 1, **kw) -> dict:
    """Load a scenario (config/scenarios/), plan its request, run it in lockstep.

    rotation_deg, translation_m: bounds of the believed-pose error (default: the
    scenario's; `exact_error`: exactly these magnitudes), drawn from `seed` by the
    episode (core.episode: the draw physint-run's object-model server makes with the same
    seed); `world_M_base` overrides the scenario's robot base pose; `object_poses` the
    world pose of objects by name (the model's frame, as a scenario's `pose:`: furniture
    elsewhere); `check_feasibility` runs the whole-task check (core.feasibility) on the
    believed pose before anything moves, as the interaction planner node does (a rejected
    plan ends the run at t = 0); `pose_errors`: set believed-pose errors by object (O_M_O',
    instead of the draw: core.episode); `record_every`: wrench samples per series row. Other
    keywords go to `Lockstep` (params, emulator_params, emulator_overrides)."""
    from physint_ros.core.pick_place import is_pick_place, plan_pick_place
    from physint_ros.core.planner import plan_alternatives
    from physint_ros.core.scenario import load_scenario

    sc = load_scenario(name_or_path)
    step, *next_steps = sc.steps()
    base = sc.robot.world_M_base if world_M_base is None else world_M_base
    models = list(sc.models)
    for name, M in (object_poses or {}).items():
        k = next((i for i, m in enumerate(models) if m.name == name), None)
        if k is None:
            raise ValueError(f'{sc.source}: object_poses names {name!r}, the scene has '
                             f'{[m.name for m in models]}')
        models[k] = models[k].with_world_pose(M)
    episode = Episode(sc, seed=seed, rotation_deg=rotation_deg, translation_m=translation_m,
                      exact=exact_error, sensor_set=sensor_set, timeout_s=timeout_s,
                      record_every=record_every, pose_errors=pose_errors)
    # the planner plans on the models the object-model server serves: the believed poses
    believed = believed_models(models, episode.believed_poses(models))

    def plan_step(step) -> list[PhysicalInteractionTask]:
        """[plan, *posture alternatives] of a step, as the planner node makes them."""
        if isinstance(step, PhysicalInteractionTask):
            return [step]
        if is_pick_place(step):
            return [plan_pick_place(believed, step, _selector(),
                                    rng=np.random.default_rng(episode.seed),
                                    world_M_base=base)[0]]
        return plan_alternatives(next(m for m in believed if m.name == step.object), step)

    plan, *alternatives = plan_step(step)
    return Lockstep(plan, episode, objects=models, world_M_base=base, q_arm0=sc.robot.joints,
                    feasibility=_checker() if check_feasibility else None,
                    alternatives=alternatives, next_steps=next_steps, plan_step=plan_step,
                    **kw).run()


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
    parser.add_argument('--seed', type=int, default=None)
    parser.add_argument('--exact', action='store_true',
                        help='apply the error bounds as exact magnitudes')
    parser.add_argument('--sensor-set', choices=('ft', 'ft_tactile'), default=None)
    parser.add_argument('--base-z', type=float, default=None,
                        help='override the robot base height (m), base at x = y = 0')
    args = parser.parse_args(argv)
    base = None if args.base_z is None else pin.SE3(np.eye(3), np.array([0.0, 0.0, args.base_z]))
    result = run_named_scenario(args.scenario, rotation_deg=args.rotation_deg,
                                translation_m=args.translation_m, seed=args.seed,
                                exact_error=args.exact,
                                sensor_set=args.sensor_set, world_M_base=base)
    print(json.dumps(summary(result), indent=2))
    return 0 if result['success'] else 1


if __name__ == '__main__':
    sys.exit(main())
