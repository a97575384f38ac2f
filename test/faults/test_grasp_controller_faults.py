"""Faults at the grasp controller, alone on a private domain (test/faults, domains 50-58):
this process plays the emulator (ee pose, raw wrench, hand joints, tactile pads), the
object-model server (believed object pose) and the task controller (task/status).

- every input topic gets garbage (NaN / inf / out-of-range wrenches, wrong frame ids,
  non-unit quaternions, tactile images of the wrong size, encoding or frame, joint states
  with mismatched sizes, NaN or repeated names, malformed JSON): each is dropped, counted
  by topic on /diagnostics (`grasp_controller: dropped messages`), logged once per topic,
  and the reach goes on from the valid streams with finite twists;
- each required stream silenced in turn (the F/T stream, the believed object pose: the
  object-model server gone, the ee pose: the emulator gone): the twist is zero within the
  stream's timeout plus one period and the plan fails with a reason naming the stream
  after input_loss_timeout_s; a new plan is served afterwards;
- parameters flipped out of range are rejected with the reason.
"""
from __future__ import annotations

import math
import time

import pytest

from fault_helpers import (bad_joint_states, bad_pose, bad_tactile, bad_wrench, close_probe,
                           first_zero_after, garbage_strings, grasp_probe, LOSS_S,
                           OBJECT_TIMEOUT_S, POSE_TIMEOUT_S, RATE_HZ, set_parameter, SLACK_S,
                           start_door_plan, statuses_of, twist_values, WRENCH_TIMEOUT_S)


@pytest.fixture(scope='module')
def grasp(tmp_path_factory):
    g = grasp_probe(tmp_path_factory.mktemp('grasp_controller'))
    yield g
    how = close_probe(g)
    assert all(v == 'exit 0' for v in how.values()), how


def statuses(g, request_id):
    return statuses_of(g, request_id)


def start_plan(g, request_id: str) -> None:
    start_door_plan(g, request_id, 'reaching')


def test_garbage_on_every_input_is_dropped_and_counted(grasp):
    g = grasp
    start_plan(g, 'garbage-1')
    t0 = time.monotonic()
    for _ in range(3):
        for text in garbage_strings():
            g.pubs['task/status'].publish(text)
            g.pubs['plan'].publish(text)
        for kind in ('nan', 'inf', 'range', 'frame'):
            g.pubs['ft/wrench'].publish(bad_wrench(kind))
        for kind in ('nan', 'quat', 'zero_quat', 'frame'):
            g.pubs['ee_pose'].publish(bad_pose(kind))
            g.pubs['objects/office_door/pose'].publish(bad_pose(kind))
        for kind in ('size', 'encoding', 'nan', 'frame'):
            g.pubs['tactile/f1'].publish(bad_tactile(kind, 'f1'))
        for kind in ('sizes', 'nan', 'repeat'):
            g.pubs['hand/joint_states'].publish(bad_joint_states(kind))
        g.spin_for(0.05)
    # best effort sensor streams and depth-1 topics: part of each burst arrives
    least = {'ft/wrench': 6, 'ee_pose': 6, 'objects/office_door/pose': 1, 'tactile/f1': 6,
             'hand/joint_states': 4, 'task/status': 6, 'plan': 1}

    def counted():
        dropped = g.diag.dropped('grasp_controller')
        return all(dropped.get(k, 0) >= n for k, n in least.items())
    assert g.wait_for(counted, 10.0), g.diag.dropped('grasp_controller')
    later = g.twists.since(t0)
    assert later and all(all(math.isfinite(v) for v in twist_values(m)) for m in later)
    assert statuses(g, 'garbage-1')[-1].phase == 'reaching'
    child = g.nodes.children[0]
    assert child.alive()
    log = child.log_path.read_text()
    for name in least:
        assert f'ignoring {name}: ' in log, (name, log[-2000:])


@pytest.mark.parametrize('stream, timeout_s', [
    ('ft/wrench', WRENCH_TIMEOUT_S), ('objects/office_door/pose', OBJECT_TIMEOUT_S),
    ('ee_pose', POSE_TIMEOUT_S)])
def test_a_silenced_stream_stops_the_arm_and_fails_the_plan_naming_it(grasp, stream,
                                                                       timeout_s):
    g = grasp
    request_id = f'silence-{stream.replace("/", "-")}'
    start_plan(g, request_id)
    g.feed.on.discard(stream)
    t_cut = g.feed.last_mono[stream]
    period = 1.0 / RATE_HZ
    assert g.wait_for(lambda: first_zero_after(g.twists, t_cut) is not None and
                      len(g.twists.since(t_cut)) > 10, 5.0), \
        [(s.phase, s.reason) for s in statuses(g, request_id)[-3:]]
    stop_s = first_zero_after(g.twists, t_cut)
    assert stop_s <= timeout_s + period + SLACK_S, (stream, stop_s)
    assert g.wait_for(lambda: any(s.phase == 'failed' for s in statuses(g, request_id)),
                      timeout_s + LOSS_S + 5.0), \
        [(s.phase, s.reason) for s in statuses(g, request_id)[-3:]]
    final = next(s for s in statuses(g, request_id) if s.phase == 'failed')
    assert f'input lost: {stream} stale' in final.reason, final.reason
    assert all(not any(twist_values(m)) for m in g.twists.since(t_cut + stop_s))


def test_the_node_still_serves_a_new_plan_after_the_faults(grasp):
    start_plan(grasp, 'after-faults')


@pytest.mark.parametrize('name, value', [
    ('rate_hz', 0.0), ('input_loss_timeout_s', -1.0), ('object_pose_timeout_s', math.inf),
    ('sensor_set', 'lidar'), ('status_timeout_s', 0.0)])
def test_parameters_out_of_range_are_rejected_with_a_reason(grasp, name, value):
    result = set_parameter(grasp, 'grasp_controller', name, value)
    assert not result.successful
    assert name in result.reason, result.reason
