"""Cross-process test helpers: node processes on a private domain, an in-test rclpy node
on its own Context, and deadline-based waiting (no sleeps)."""
from __future__ import annotations

import os
from pathlib import Path
import sys
import time
from typing import Callable

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from physint_ros import procs
from physint_ros.dds import localhost_env


def file_domain(offset: int, span: int) -> int:
    """A domain id for one test file: `offset + (pid % span)`; files pass disjoint ranges
    (conftest's session domain is 100-199, the emulator tests 160-219)."""
    return offset + os.getpid() % span


class Graph:
    """An rclpy node in this test process on `domain`, with its own Context."""

    def __init__(self, domain: int, name: str = 'test_probe'):
        self.domain = domain
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node(name, context=self.context,
                                      start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)

    def wait_for(self, predicate: Callable[[], bool], timeout: float) -> bool:
        """Spin until `predicate()` holds (True) or `timeout` s pass (False)."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                return False
            self.executor.spin_once(timeout_sec=0.02)
        return True

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


class Nodes:
    """Node processes started for a test module; `stop()` ends every process group."""

    def __init__(self, domain: int, log_dir: Path):
        self.domain = domain
        self.log_dir = log_dir
        self.children: list[procs.Child] = []

    def start(self, node: str, *params: str, name: str | None = None,
              module: str | None = None) -> procs.Child:
        argv = [sys.executable, '-m', module or f'physint_ros.nodes.{node}', '--ros-args']
        for p in params:
            argv += ['-p', p]
        env = localhost_env(dict(os.environ), domain_id=self.domain)
        env['PYTHONUNBUFFERED'] = '1'
        child = procs.start(name or node, argv, env, self.log_dir)
        self.children.append(child)
        return child

    def stop(self) -> dict[str, str]:
        return procs.stop_all(self.children)


def cli_env(domain: int) -> dict[str, str]:
    env = localhost_env(dict(os.environ), domain_id=domain)
    env['PYTHONUNBUFFERED'] = '1'
    return env


def node_processes(domain: int) -> list[tuple[int, str]]:
    """(pid, cmdline) of every live physint node process on `domain` (scans /proc)."""
    out = []
    for entry in os.listdir('/proc'):
        if not entry.isdigit():
            continue
        try:
            cmdline = Path(f'/proc/{entry}/cmdline').read_bytes().replace(b'\0', b' ')
            if b'physint_ros.nodes.' not in cmdline:
                continue
            environ = Path(f'/proc/{entry}/environ').read_bytes().split(b'\0')
            stat = Path(f'/proc/{entry}/stat').read_text()
        except OSError:
            continue
        if stat[stat.rfind(')') + 2] == 'Z':
            continue
        if f'ROS_DOMAIN_ID={domain}'.encode() in environ:
            out.append((int(entry), cmdline.decode(errors='replace')))
    return out
