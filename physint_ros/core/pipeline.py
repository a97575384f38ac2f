"""One assembly of the control pipeline, for the ROS nodes and the in-process loop.

    raw F/T -> FTConditioner -> GraspLinkEstimator -> GraspController -> TaskController
                                                                        (TransportController)

is built for a plan from one parameter set, `PipelineParams`, read from the files the
nodes are started with (config/params/grasp_controller.yaml and task_controller.yaml,
`ros__parameters`), and from the hand config through `core.hands.load_hand` (the only
loader the controllers use). The grasp_controller and task_controller nodes declare
exactly `PipelineParams.effective()` as ROS parameters and build their core objects with
the functions below; the lockstep loop reads the same files and calls the same
functions, so an in-process result speaks for the ROS graph.

Hand properties are not parameters: the pad pitch and the pad stiffness of the tactile
model come from the hand's `geometry.pad`, the centre of mass of the F/T compensation from
the plan's posture.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pinocchio as pin
import yaml

from physint_msgs_py.records import PhysicalInteractionTask
from physint_ros.core.control.ft import FTConditioner
from physint_ros.core.control.grasp_controller import GraspController
from physint_ros.core.control.task_controller import TaskController
from physint_ros.core.control.transport import TransportController
from physint_ros.core.estimation.grasp_link import GraspLinkEstimator
from physint_ros.core.hands import HandAdaptor
from physint_ros.resources import config_dir

SENSOR_SETS = ('ft', 'ft_tactile')
# estimator parameters that are properties of the hand (geometry.pad), never parameters
HAND_ESTIMATOR_KEYS = ('pad_pitch_m', 'pad_stiffness_kpa_per_mm')
# per core class: the prefix of its ROS parameters, its defaults, what is set otherwise
CORE_GROUPS = {
    'grasp': (GraspController.DEFAULTS, ('use_tactile',)),       # from sensor_set
    'estimator': (GraspLinkEstimator.DEFAULTS, HAND_ESTIMATOR_KEYS),
    'task': (TaskController.DEFAULTS, ()),
    'transport': (TransportController.DEFAULTS, ()),
}
GROUP_NODE = {'grasp': 'grasp_controller', 'estimator': 'grasp_controller',
              'task': 'task_controller', 'transport': 'task_controller'}


def declarable(defaults: Mapping[str, Any], exclude=()) -> dict[str, Any]:
    """The defaults a node declares as ROS parameters: numbers (ints as floats, so a YAML
    `2` and `2.0` are the same parameter) and bools; None / text / list defaults keep the
    core's own rule and are not parameters."""
    out = {}
    for key, value in defaults.items():
        if key in exclude or value is None or isinstance(value, (str, list, tuple, dict)):
            continue
        out[key] = float(value) if isinstance(value, int) and not isinstance(value, bool) \
            else value
    return out


def read_ros_params(path: str | Path, node: str) -> dict[str, Any]:
    """`<node>.ros__parameters` of a ROS 2 params file, nested keys joined with dots (the
    names `--params-file` gives them)."""
    path = Path(path)
    data = yaml.safe_load(path.read_text()) or {}
    try:
        params = data[node]['ros__parameters']
    except (KeyError, TypeError):
        raise ValueError(f'{path}: no {node}.ros__parameters') from None

    def flat(prefix: str, value: Any):
        if isinstance(value, Mapping):
            for k, v in value.items():
                yield from flat(f'{prefix}.{k}' if prefix else str(k), v)
        else:
            yield prefix, value
    return dict(flat('', params))


@dataclass(frozen=True)
class PipelineParams:
    """Everything that shapes the control pipeline's behaviour, in one place.

    sensor_set: 'ft' or 'ft_tactile' (the estimator's sources and the grasp law's tactile
    terms); ft_cutoff_hz: low-pass of the compensated wrench the controllers and the judge
    see; tare_samples: raw samples of a tare; estimate_rate_hz: rate at which the grasp
    link reaches the task controller (the lock of the grasp goes at once); grasp /
    estimator / task / transport: overrides of the core classes' DEFAULTS."""

    sensor_set: str = 'ft_tactile'
    ft_cutoff_hz: float = 30.0
    tare_samples: int = 50
    estimate_rate_hz: float = 100.0
    grasp: Mapping[str, Any] = field(default_factory=dict)
    estimator: Mapping[str, Any] = field(default_factory=dict)
    task: Mapping[str, Any] = field(default_factory=dict)
    transport: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        if self.sensor_set not in SENSOR_SETS:
            raise ValueError(f'PipelineParams: sensor_set must be one of {SENSOR_SETS}, got '
                             f'{self.sensor_set!r}')
        for group, (defaults, exclude) in CORE_GROUPS.items():
            bad = sorted(set(getattr(self, group)) - set(declarable(defaults, exclude)))
            if bad:
                raise ValueError(f'PipelineParams: unknown {group} parameter(s) {bad} '
                                 f'(known: {sorted(declarable(defaults, exclude))})')

    @classmethod
    def from_params_files(cls, params_dir: str | Path | None = None,
                          **overrides: Any) -> 'PipelineParams':
        """From config/params/{grasp_controller,task_controller}.yaml (or `params_dir`),
        then `overrides` (field=value; a group's mapping is merged over the file's)."""
        folder = Path(params_dir) if params_dir is not None else config_dir() / 'params'
        files = {n: read_ros_params(folder / f'{n}.yaml', n)
                 for n in ('grasp_controller', 'task_controller')}
        g = files['grasp_controller']
        kw: dict[str, Any] = {k: g[k] for k in ('sensor_set', 'ft_cutoff_hz', 'tare_samples',
                                                'estimate_rate_hz') if k in g}
        for group, node in GROUP_NODE.items():
            prefix = f'{group}.'
            kw[group] = {k[len(prefix):]: v for k, v in files[node].items()
                         if k.startswith(prefix)}
        for key, value in overrides.items():
            if key in CORE_GROUPS:
                kw[key] = {**kw.get(key, {}), **dict(value or {})}
            elif value is not None:
                kw[key] = value
        return cls(**kw)

    def with_sensor_set(self, sensor_set: str | None) -> 'PipelineParams':
        return self if sensor_set is None else replace(self, sensor_set=sensor_set)

    def group(self, name: str) -> dict[str, Any]:
        """A core class's keyword arguments: its declarable defaults, then the overrides."""
        defaults, exclude = CORE_GROUPS[name]
        return {**declarable(defaults, exclude), **dict(getattr(self, name))}

    def effective(self) -> dict[str, Any]:
        """Every parameter by its ROS name with the value the pipeline runs with (what the
        two controller nodes must report on their parameter servers)."""
        out: dict[str, Any] = {'sensor_set': self.sensor_set,
                               'ft_cutoff_hz': float(self.ft_cutoff_hz),
                               'tare_samples': int(self.tare_samples),
                               'estimate_rate_hz': float(self.estimate_rate_hz)}
        for group in CORE_GROUPS:
            for key, value in self.group(group).items():
                out[f'{group}.{key}'] = float(value) if isinstance(value, int) and \
                    not isinstance(value, bool) else value
        return out


# --- the builders (one per core object; the nodes and the lockstep loop call these) --------
def conditioner(hand: HandAdaptor, params: PipelineParams,
                plan: PhysicalInteractionTask | None = None) -> FTConditioner:
    """The F/T conditioner of `hand`, its gravity compensation with the centre of mass of
    the plan's posture when the plan preshapes the fingers as that posture does (curled
    fingers move it by up to 5 cm: a hand pitched 135 degrees read a phantom 0.15 N m with
    the straight-finger value, measured on the pull hook), tared."""
    ft = FTConditioner(hand.mass, hand_center_of_mass(hand, plan), cutoff_hz=params.ft_cutoff_hz)
    ft.tare(params.tare_samples)
    return ft


def hand_center_of_mass(hand: HandAdaptor, plan: PhysicalInteractionTask | None):
    """Centre of mass (ft_sensor frame) of the hand as the plan preshapes it."""
    if plan is not None and plan.hand_posture in hand.postures and \
            dict(hand.postures[plan.hand_posture].joints) == dict(plan.hand_joint_targets):
        return hand.posture_center_of_mass(plan.hand_posture)
    return np.asarray(hand.center_of_mass, dtype=float)


def estimator(plan: PhysicalInteractionTask, hand: HandAdaptor, params: PipelineParams,
              pad_frames=None) -> GraspLinkEstimator:
    """The grasp-link estimator of the plan; the tactile model from the hand's pads."""
    pad = {} if hand.pad is None else {'pad_pitch_m': hand.pad.pitch,
                                       'pad_stiffness_kpa_per_mm': hand.pad.stiffness_kpa_per_mm}
    return GraspLinkEstimator(plan, sensor_set=params.sensor_set, ee_M_sensor=hand.ft_sensor,
                              pad_frames=pad_frames, **pad, **params.group('estimator'))


def grasp_controller(plan: PhysicalInteractionTask, hand: HandAdaptor, params: PipelineParams,
                     world_M_base: pin.SE3, kin=None, pad_frames=None) -> GraspController:
    """The grasp controller of the plan (eq. 4 of 000), tactile terms with `ft_tactile`;
    `pad_frames` (the estimator's) lets it read where the part sits in the hand."""
    return GraspController(plan, hand, ee_M_sensor=hand.ft_sensor, world_M_base=world_M_base,
                           kin=kin, use_tactile=params.sensor_set == 'ft_tactile',
                           pad_frames=pad_frames, **params.group('grasp'))


def task_controller(plan: PhysicalInteractionTask, hand: HandAdaptor, params: PipelineParams,
                    world_M_base: pin.SE3, kin=None) -> TaskController | TransportController:
    """The task phase of the plan: the transport for a plan with a joint path (pick and
    place), else the task-frame controller (eq. 5-7 of 000)."""
    if plan.joint_path:
        return TransportController(plan, world_M_base, hand.ft_sensor, kin=kin,
                                   **params.group('transport'))
    return TaskController(plan, hand.ft_sensor, **params.group('task'))
