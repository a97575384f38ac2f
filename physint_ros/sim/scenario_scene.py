"""What the emulator needs from a scene reference: objects, robot base, initial joints.

A reference is a scenario (a name in config/scenarios/ or a path; parsed by the shared
loader physint_ros.core.scenario) or a list of object references (names in
config/objects/ or paths) with optional world poses. Used by the emulator node, the
snapshot CLI and the benchmark.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import pinocchio as pin

from physint_ros.core.object_model import ObjectModel
from physint_ros.core.scenario import load_object_models
from physint_ros.resources import resolve_named
from physint_ros.sim.scene import DEFAULT_BASE


@dataclass(frozen=True)
class SceneSetup:
    """Objects placed in the world, the arm base pose and the initial arm joints (None:
    the emulator's default posture)."""

    objects: list[ObjectModel]
    world_M_base: pin.SE3
    q_arm0: np.ndarray | None
    source: str


def from_scenario(name_or_path: str | Path) -> SceneSetup:
    """The scene of a scenario file (objects at their scenario poses, robot set-up)."""
    from physint_ros.core.scenario import load_scenario   # the shared loader
    scenario = load_scenario(name_or_path)
    joints = scenario.robot.joints
    return SceneSetup(objects=list(scenario.models), world_M_base=scenario.robot.world_M_base,
                      q_arm0=None if joints is None else np.asarray(joints, dtype=float),
                      source=str(scenario.source))


def from_objects(objects: Sequence[str | Path], poses: Sequence[float] = (),
                 world_M_base: pin.SE3 | None = None,
                 q_arm0: Sequence[float] | None = None) -> SceneSetup:
    """Objects by name or path; `poses` is empty or 6 numbers (x y z roll pitch yaw) per
    object overriding its world pose."""
    objects = [o for o in objects if str(o)]
    models = load_object_models(objects, poses)
    return SceneSetup(objects=models, world_M_base=world_M_base or DEFAULT_BASE,
                      q_arm0=None if q_arm0 is None else np.asarray(q_arm0, dtype=float),
                      source=', '.join(str(o) for o in objects) or '(no objects)')


def resolve_scene(reference: str | Path) -> SceneSetup:
    """A scenario if `reference` names one (config/scenarios/ or a scenario file), else an
    object model (config/objects/ or a model file)."""
    try:
        resolve_named('scenarios', reference)
    except FileNotFoundError:
        pass
    else:
        path = Path(reference)
        if not path.is_file() or _looks_like_scenario(path):
            return from_scenario(reference)
    try:
        return from_objects([reference])
    except FileNotFoundError:
        raise FileNotFoundError(f'{reference!r} is neither a scenario (config/scenarios/ or a '
                                f'scenario file) nor an object model (config/objects/ or a '
                                f'model file)') from None


def _looks_like_scenario(path: Path) -> bool:
    import yaml
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError):
        return False
    return isinstance(data, dict) and 'objects' in data and 'parts' not in data
