"""Faults at the task controller, alone on a private domain (test/faults, domains 50-58):
this process plays the emulator (ee pose) and the grasp controller (compensated wrench,
grasp/status `grasping`, then `interacting`, the grasp link HMG) through DDS.

- every input topic gets garbage (malformed JSON, NaN / inf / out-of-range wrenches,
  non-unit quaternions, wrong frame ids, a grasp link outside frame `hand`): each is dropped,
  counted by topic on /diagnostics (`task_controller: dropped messages`), and the node
  keeps commanding finite twists from the valid stream;
- each required stream silenced in turn (compensated wrench, grasp link,
  grasp/status, ee pose; the grasp controller or the emulator gone): the twist is zero
  within the stream's timeout plus one period, the status says `<stream> stale` while
  holding, then `failed` with a reason naming the stream after input_loss_timeout_s;
  the next plan runs again (the node still serves);
- parameters flipped out of range are rejected by the on-set callback with the reason.
"""
from __future__ import annotations

import math
import time

import numpy as np
import pytest

from fault_helpers import (bad_pose, bad_wrench, close_probe, first_zero_after,
                           garbage_strings, LINK_TIMEOUT_S, LOSS_S, POSE_TIMEOUT_S, RATE_HZ,
                           set_parameter, SLACK_S, start_door_plan, STATUS_TIMEOUT_S,
                           statuses_of, task_probe, twist_values, WRENCH_TIMEOUT_S)


@pytest.fixture(scope='module')
def task(tmp_path_factory):
    """The task controller and a probe playing its inputs (all on)."""
    g = task_probe(tmp_path_factory.mktemp('task_controller'))
    yield g
    how = close_probe(g)
    assert all(v == 'exit 0' for v in how.values()), how
def statuses(g, request_id):
    return statuses_of(g, request_id)


def start_plan(g, request_id: str) -> None:
    start_door_plan(g, request_id, 'interacting')


def test_garbage_on_every_input_is_dropped_and_counted(task):
    g = task
    start_plan(g, 'garbage-1')
    t0 = time.monotonic()
    for _ in range(3):
        for text in garbage_strings():
            for name in ('grasp/status', 'plan'):
                g.pubs[name].publish(text)
        for kind in ('nan', 'quat', 'zero_quat'):
            g.pubs['grasp_link'].publish(bad_pose(kind, frame='hand'))
        g.pubs['grasp_link'].publish(bad_pose('ok', frame='world'))   # HMG is in `hand`
        for kind in ('nan', 'inf', 'range', 'frame'):
            g.pubs['ft/wrench_compensated'].publish(bad_wrench(kind))
        for kind in ('nan', 'quat', 'zero_quat', 'frame'):
            g.pubs['ee_pose'].publish(bad_pose(kind))
        g.spin_for(0.05)
    expected = {'grasp/status', 'grasp_link', 'plan', 'ft/wrench_compensated',
                'ee_pose'}

    # sensor streams are best effort and command topics keep the newest message only:
    # part of a burst arrives (depth 20 for status, 1 for the grasp link and the plan)
    least = {'ee_pose': 6, 'ft/wrench_compensated': 6, 'grasp/status': 6,
             'grasp_link': 1, 'plan': 1}

    def counted():
        dropped = g.diag.dropped('task_controller')
        return all(dropped.get(k, 0) >= n for k, n in least.items())
    assert g.wait_for(counted, 10.0), g.diag.dropped('task_controller')
    # the plan kept running on the valid streams: finite twists, the same plan
    later = g.twists.since(t0)
    assert later and all(all(math.isfinite(v) for v in twist_values(m)) for m in later)
    assert statuses(g, 'garbage-1')[-1].phase == 'interacting'
    assert g.nodes.children[0].alive()
    log = g.nodes.children[0].log_path.read_text()
    for name in expected:           # one clear line per topic (throttled per topic)
        assert f'ignoring {name}: ' in log, (name, log[-2000:])


@pytest.mark.parametrize('stream, timeout_s', [
    ('ft/wrench_compensated', WRENCH_TIMEOUT_S), ('grasp_link', LINK_TIMEOUT_S),
    ('grasp/status', STATUS_TIMEOUT_S), ('ee_pose', POSE_TIMEOUT_S)])
def test_a_silenced_stream_stops_the_arm_and_fails_the_plan_naming_it(task, stream, timeout_s):
    g = task
    request_id = f'silence-{stream.replace("/", "-")}'
    start_plan(g, request_id)
    g.feed.on.discard(stream)
    t_cut = g.feed.last_mono[stream]        # the stream's last message
    period = 1.0 / RATE_HZ
    assert g.wait_for(lambda: first_zero_after(g.twists, t_cut) is not None and
                      len(g.twists.since(t_cut)) > 10, 5.0), \
        ([twist_values(m) for m in g.twists.since(t_cut)][-3:],
         [(s.phase, s.reason) for s in statuses(g, request_id)[-3:]])
    stop_s = first_zero_after(g.twists, t_cut)
    assert stop_s <= timeout_s + period + SLACK_S, (stream, stop_s)

    def failed():
        return any(s.phase == 'failed' for s in statuses(g, request_id))
    assert g.wait_for(failed, timeout_s + LOSS_S + 5.0), \
        [(s.phase, s.reason) for s in statuses(g, request_id)[-3:]]
    final = next(s for s in statuses(g, request_id) if s.phase == 'failed')
    assert f'input lost: {stream} stale' in final.reason, final.reason
    # held still while stale, failed after the loss timeout: zero twists from the stop on
    assert all(not any(twist_values(m)) for m in g.twists.since(t_cut + stop_s))
    assert g.wait_for(lambda: g.diag.latest('task_controller: phase')[1].get('phase')
                      == 'failed', 5.0)


def test_a_force_beyond_the_task_safety_cap_ends_the_task_not_the_node(task):
    """60 N on the hand: beyond the task's safety force (3 x the 15 N cap), within the
    sensor's range: the task fails with the safety reason, the arm stops, the node lives."""
    g = task
    start_plan(g, 'over-cap')
    t0 = time.monotonic()
    g.wrench = np.array([0.0, 0.0, 60.0, 0.0, 0.0, 0.0])
    assert g.wait_for(lambda: any(s.phase == 'failed' for s in statuses(g, 'over-cap')), 5.0)
    final = next(s for s in statuses(g, 'over-cap') if s.phase == 'failed')
    assert 'safety stop: |f| = 60.0 N > 45.0 N' in final.reason, final.reason
    assert g.wait_for(lambda: (first_zero_after(g.twists, t0) or 0.0) > 0.0, 2.0)
    assert g.nodes.children[0].alive()


def test_the_node_still_serves_a_new_plan_after_the_faults(task):
    start_plan(task, 'after-faults')


@pytest.mark.parametrize('name, value', [
    ('rate_hz', -5.0), ('input_loss_timeout_s', 0.0), ('wrench_timeout_s', math.nan),
    ('grasp_status_timeout_s', -1.0), ('status_rate_hz', 0.0)])
def test_parameters_out_of_range_are_rejected_with_a_reason(task, name, value):
    result = set_parameter(task, 'task_controller', name, value)
    assert not result.successful
    assert name in result.reason, result.reason
