"""Shared test set-up: localhost-only DDS and a private ROS_DOMAIN_ID per test session."""
import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
CONFIG = REPO / 'config'

# Before anything imports rclpy: loopback-only DDS and a domain no other run uses.
from physint_ros.dds import localhost_env  # noqa: E402

localhost_env(os.environ, domain_id=int(os.environ.get('PHYSINT_TEST_DOMAIN_ID',
                                                       100 + os.getpid() % 100)))


def pytest_configure(config):
    config.addinivalue_line('markers', 'slow: a long ROS run left to `make test-all` '
                                       '(`make test` deselects it)')


@pytest.fixture
def config_dir() -> Path:
    return CONFIG
