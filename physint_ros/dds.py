"""Localhost-only DDS defaults for every process the project starts (DESIGN.md, last section).

A variable the user has already set is kept, so multi-machine use is plain DDS.
"""
from __future__ import annotations

import os
from typing import MutableMapping

from physint_ros.resources import config_dir

PROFILE_FILE = 'fastdds_localhost.xml'


def localhost_env(env: MutableMapping[str, str] | None = None,
                  domain_id: int | None = None) -> MutableMapping[str, str]:
    """Fill `env` (default: a copy of os.environ) with the localhost DDS settings.

    Sets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, RMW_IMPLEMENTATION=rmw_fastrtps_cpp and
    the loopback Fast DDS profile unless already present; `domain_id`, when given,
    replaces ROS_DOMAIN_ID (tests and the orchestrator use a private one).
    """
    env = dict(os.environ) if env is None else env
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    if 'FASTRTPS_DEFAULT_PROFILES_FILE' not in env and 'FASTDDS_DEFAULT_PROFILES_FILE' not in env:
        profile = str(config_dir() / PROFILE_FILE)
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = profile
        env['FASTDDS_DEFAULT_PROFILES_FILE'] = profile
    if domain_id is not None:
        env['ROS_DOMAIN_ID'] = str(int(domain_id))
    return env


def apply_localhost_defaults() -> None:
    """Apply localhost_env to this process before rclpy.init (node entry points call it)."""
    localhost_env(os.environ)
