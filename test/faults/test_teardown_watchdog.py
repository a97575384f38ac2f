"""A hang at teardown reports itself (the 1-in-7 physint-run hang was never explained):

- procs.stop_all sends SIGUSR1 to a child still running at its SIGINT deadline, before
  SIGTERM: a child that registered faulthandler (every node does, in run_node) writes the
  stacks of all its threads into its log, so the log says where it was stuck;
- run_node's own teardown watchdog: a node whose destroy_node hangs dumps its stacks after
  TEARDOWN_WATCHDOG_S without being asked, and exits (status 0, with a log line) after
  TEARDOWN_EXIT_S rather than wait for the orchestrator's SIGKILL (seen once, 2026-12-21:
  the object-model server stuck in rclpy's destroy_node, in the type-description service's
  destroy).
"""
from __future__ import annotations

import os
import sys
import time

from fault_helpers import DOMAIN
from physint_ros import procs
from physint_ros.dds import localhost_env
from physint_ros.nodes.common import TEARDOWN_EXIT_S, TEARDOWN_WATCHDOG_S

STUCK = '''
import faulthandler, signal, time
faulthandler.register(signal.SIGUSR1, all_threads=True)
signal.signal(signal.SIGINT, lambda *a: None)          # ignores the polite stop
def stuck_in_teardown():
    while True:
        time.sleep(0.05)
print('ready', flush=True)
stuck_in_teardown()
'''

HANGING_NODE = '''
import time
from rclpy.node import Node
from physint_ros.nodes.common import run_node

class HangingNode(Node):
    def __init__(self):
        super().__init__('hanging_node')
        self.get_logger().info('ready')

    def destroy_node(self):
        hang_in_destroy_node()

def hang_in_destroy_node():
    while True:
        time.sleep(0.05)

raise SystemExit(run_node(HangingNode))
'''


def _wait_for_text(child, text: str, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if text in child.log_path.read_text(errors='replace'):
            return True
        time.sleep(0.05)
    return False


def test_a_child_stuck_at_stop_gets_its_stacks_dumped_before_sigterm(tmp_path):
    env = localhost_env(dict(os.environ), DOMAIN)
    child = procs.start('stuck', [sys.executable, '-c', STUCK], env, tmp_path)
    assert _wait_for_text(child, 'ready', 30.0)
    child.started -= procs.STACK_HANDLER_AFTER_S           # its handler is registered
    how = procs.stop_all([child], int_timeout=0.5, term_timeout=2.0)
    assert how['stuck'] == 'killed by SIGTERM (after SIGTERM)', how
    assert child.stacks_dumped
    log = child.log_path.read_text()
    assert 'stuck_in_teardown' in log and 'Current thread' in log, log


def test_a_node_whose_teardown_hangs_dumps_its_own_stacks(tmp_path):
    env = localhost_env(dict(os.environ), DOMAIN)
    env['PYTHONUNBUFFERED'] = '1'
    child = procs.start('hanging_node', [sys.executable, '-c', HANGING_NODE], env, tmp_path)
    assert _wait_for_text(child, 'ready', 30.0), child.log_path.read_text()
    start = time.monotonic()
    child.signal_group(2)                                  # SIGINT: the node's clean stop
    assert _wait_for_text(child, 'hang_in_destroy_node', TEARDOWN_WATCHDOG_S + 5.0), \
        child.log_path.read_text()
    assert time.monotonic() - start >= TEARDOWN_WATCHDOG_S - 0.5
    assert child.alive()                                   # it reports first, then ...
    # ... gives up on the teardown at TEARDOWN_EXIT_S and exits by itself, saying so
    assert _wait_for_text(child, 'teardown hung', TEARDOWN_EXIT_S + 3.0), \
        child.log_path.read_text()
    how = procs.stop_all([child], int_timeout=3.0, term_timeout=3.0)
    assert how['hanging_node'] == 'exit 0', how
    assert time.monotonic() - start < TEARDOWN_EXIT_S + 3.0
