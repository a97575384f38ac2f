"""End to end: `physint-run pick_place` as a subprocess (five node processes through DDS on
a private domain): the planner selects the grasp and plans the arm path, the grasp
controller reaches and closes, the task controller's transport follows the path, lowers,
has the grasp controller release (task/hand_targets) and retreats; judged on the ground
truth pose of the block (sim/objects/pp_block/pose) within 2 cm / 10 deg of the goal."""
from __future__ import annotations

import json
import subprocess
import sys
import time

from ros_helpers import cli_env, node_processes

DOMAIN = 231                   # apart from the other files' ranges (1-99, 100-230)
RUN_DEADLINE_S = 240.0


def test_pick_place_succeeds_end_to_end(tmp_path):
    start = time.monotonic()
    # rtf 0.5: on 2 shared cores the controllers then get twice the CPU per simulated s
    cmd = [sys.executable, '-m', 'physint_ros.cli.run', 'pick_place', '--rtf', '0.5',
           '--domain-id', str(DOMAIN), '--log-dir', str(tmp_path / 'logs')]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=RUN_DEADLINE_S,
                            env=cli_env(DOMAIN))
    elapsed = time.monotonic() - start
    lines = [ln for ln in result.stdout.strip().splitlines() if ln.strip()]
    assert lines, ('physint-run printed nothing on stdout', result.stderr[-3000:])
    summary = json.loads(lines[-1])
    assert summary['success'], (summary, result.stderr[-3000:])
    assert result.returncode == 0
    assert summary['checks'] == {'task_done': True, 'pose_goal': True,
                                 'no_unexpected_contact': True}
    assert summary['placement_error_m'] <= 0.02
    assert summary['placement_error_deg'] <= 10.0
    assert 'placed' in summary['reason'] and 'retreated' in summary['reason']
    # No collision: the transport's own contact monitor (an F/T change above the plan's
    # cap fails the task) never tripped, which task_done above asserts; the emulator never
    # hit its safety stop; and the peak, set when the block meets the goal surface (10.8
    # and 20.0 N in two measured runs), stays well under the emulator's 80 N safety cap.
    assert summary['emulator']['stopped'] is False, summary['emulator']
    assert summary['peak_force_N'] < 40.0, summary['peak_force_N']
    assert summary['duration_s'] < 60.0 and elapsed < RUN_DEADLINE_S
    assert node_processes(DOMAIN) == []
    assert all(how == 'exit 0' for how in summary['shutdown'].values()), summary['shutdown']
