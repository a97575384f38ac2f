"""Event-driven control (`control_trigger: wrench`) at the task controller, alone on the
faults' private domain: this process plays the emulator and the grasp controller through
DDS (fault_helpers.task_probe), with the compensated wrench at 200 Hz and the node's
timer at only 5 Hz, so that what drives the steps shows in the twist rate:

- every wrench sample gets its own twist, stamped with that sample (a step per arrival,
  not per timer tick);
- the wrench stream silenced: the slow timer still steps (a stale input must stop the
  arm, not leave it on the last twist) and the task fails naming the stream.
"""
from __future__ import annotations

import time

import pytest

from fault_helpers import (close_probe, first_zero_after, LOSS_S, SLACK_S, start_door_plan,
                           statuses_of, task_probe, WRENCH_TIMEOUT_S)
from physint_ros.nodes.common import stamp_s

TIMER_HZ = 5.0           # the fallback timer: far below the 200 Hz wrench stream


@pytest.fixture(scope='module')
def task(tmp_path_factory):
    g = task_probe(tmp_path_factory.mktemp('task_trigger'), rate_hz=TIMER_HZ,
                   params=('control_trigger:=wrench',))
    yield g
    how = close_probe(g)
    assert all(v == 'exit 0' for v in how.values()), how


def test_each_wrench_sample_is_stepped_on_arrival(task):
    g = task
    start_door_plan(g, 'trigger-1', 'interacting')
    t0 = time.monotonic()
    g.spin_for(2.0)
    twists = g.twists.since(t0)
    rate = len(twists) / 2.0
    stamps = {stamp_s(m) for m in twists}
    # ~200 twists/s, one per sample (the 5 Hz timer alone would give 5)
    assert rate > 100.0, rate
    assert len(stamps) > 0.9 * len(twists), (len(stamps), len(twists))


def test_a_silenced_wrench_still_stops_the_arm_and_fails_the_plan(task):
    g = task
    request_id = 'trigger-silence'
    start_door_plan(g, request_id, 'interacting')
    stream = 'ft/wrench_compensated'
    g.feed.on.discard(stream)
    t_cut = g.feed.last_mono[stream]
    assert g.wait_for(lambda: first_zero_after(g.twists, t_cut) is not None, 5.0)
    stop_s = first_zero_after(g.twists, t_cut)
    # within the wrench timeout plus the timer's 1.5 periods of waiting for a sample
    assert stop_s <= WRENCH_TIMEOUT_S + 2.5 / TIMER_HZ + SLACK_S, stop_s

    def failed():
        return any(s.phase == 'failed' for s in statuses_of(g, request_id))
    assert g.wait_for(failed, WRENCH_TIMEOUT_S + LOSS_S + 5.0)
    final = next(s for s in statuses_of(g, request_id) if s.phase == 'failed')
    assert f'input lost: {stream} stale' in final.reason, final.reason
