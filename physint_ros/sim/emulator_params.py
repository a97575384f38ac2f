"""The emulator's parameters, from the file the mujoco_emulator node is started with.

config/params/mujoco_emulator.yaml gives the physics (timestep, control period), the
safety caps (the wrist wrench's and the arm links' contact force), the sensor noise, the finger servo speed, the twist watchdogs and the rate of
every published stream. The node builds its `EmulatorConfig` with `emulator_config`; the
lockstep loop reads the same file, builds the same config, and delivers each sensor
stream to the controllers at the node's publish rate (`stream_every`), so that in-process
and ROS runs see the same sample rates.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from physint_ros.core.pipeline import read_ros_params
from physint_ros.resources import config_dir
from physint_ros.sim.emulator import EmulatorConfig

NODE = 'mujoco_emulator'
CHANNELS = ('grasp', 'task')


def load_emulator_params(path: str | Path | None = None) -> dict[str, Any]:
    """`mujoco_emulator.ros__parameters` of config/params/mujoco_emulator.yaml (or `path`)."""
    return read_ros_params(path or config_dir() / 'params' / f'{NODE}.yaml', NODE)


def emulator_config(p: Mapping[str, Any], **overrides: Any) -> EmulatorConfig:
    """The EmulatorConfig of the parameters `p` (node parameter names), then `overrides`
    (EmulatorConfig fields, e.g. seed)."""
    kw = dict(control_period=float(p['control_period']),
              watchdog={c: float(p[f'watchdog_{c}']) for c in CHANNELS},
              safety_force_cap=float(p['safety_force_cap']),
              safety_torque_cap=float(p['safety_torque_cap']),
              arm_contact_cap=float(p.get('arm_contact_cap_N',
                                          EmulatorConfig.arm_contact_cap)),
              ft_force_noise=float(p['ft_force_noise']),
              ft_torque_noise=float(p['ft_torque_noise']),
              tactile_noise=float(p['tactile_noise']), seed=int(p['seed']),
              finger_speed=float(p['finger_speed']))
    kw.update(overrides)
    return EmulatorConfig(**kw)


def stream_every(p: Mapping[str, Any], stream: str) -> int:
    """Control periods between two samples of `stream` (rate_<stream> of the node)."""
    try:
        return periods_per_sample(float(p[f'rate_{stream}']), float(p['control_period']))
    except ValueError as err:
        raise ValueError(f'{NODE} parameter rate_{stream}: {err}') from None


def periods_per_sample(rate_hz: float, control_period: float) -> int:
    """Control periods between two samples of a stream sent at `rate_hz` (a node sends on
    the periods where the rate's phase wraps, at most once per period)."""
    if rate_hz <= 0 or rate_hz > 1.0 / control_period + 1e-9:
        raise ValueError(f'{rate_hz:g} Hz must be in (0, {1.0 / control_period:g}] (the '
                         f'control rate)')
    return max(1, round(1.0 / (rate_hz * control_period)))
