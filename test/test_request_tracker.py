"""core.requests.RequestTracker (issue 11): which request a node serves, without ROS."""
import pytest

from physint_msgs_py.records import TaskCancel
from physint_msgs_py.strict import RecordError
from physint_ros.core import requests as rq
from physint_ros.core.requests import RequestTracker


def test_a_request_is_served_once_and_a_resend_is_a_duplicate():
    tracker = RequestTracker()
    first = tracker.on_request('a')
    assert (first.verdict, first.acts, first.previous) == (rq.NEW, True, '')
    again = tracker.on_request('a')
    assert (again.verdict, again.acts) == (rq.DUPLICATE, False)
    assert tracker.current == 'a' and tracker.awaiting


def test_the_controllers_adopt_the_plan_of_the_current_request_once():
    tracker = RequestTracker()
    tracker.on_request('a')
    assert tracker.on_plan('a', 'plan a').verdict == rq.ADOPT
    assert not tracker.awaiting and tracker.running == ('a', 'plan a')
    assert tracker.on_plan('a', 'plan a').verdict == rq.DUPLICATE       # byte-identical
    changed = tracker.on_plan('a', 'plan a, planned again')
    assert changed.verdict == rq.CHANGED and not changed.acts            # never restarted
    assert tracker.on_request('a').verdict == rq.DUPLICATE


def test_a_new_id_preempts_an_active_request_and_not_a_finished_one():
    tracker = RequestTracker()
    tracker.on_request('a')
    tracker.on_plan('a', 'A')
    preempt = tracker.on_request('b')
    assert (preempt.verdict, preempt.previous) == (rq.PREEMPT, 'a')
    assert tracker.on_plan('b', 'B').verdict == rq.ADOPT
    tracker.finish('b')
    after = tracker.on_request('c')
    assert (after.verdict, after.previous) == (rq.NEW, 'b')


def test_an_older_id_is_stale_for_requests_and_plans():
    tracker = RequestTracker()
    tracker.on_request('a')
    tracker.on_request('b')
    stale = tracker.on_request('a')
    assert stale.verdict == rq.STALE and 'superseded by' in stale.reason and not stale.acts
    assert tracker.current == 'b'
    # a slow plan for 'a' after 'b' was requested: ignored, 'b' still waits for its own
    assert tracker.on_plan('a', 'A').verdict == rq.STALE
    assert tracker.on_plan('b', 'B').verdict == rq.ADOPT


def test_without_requests_a_plan_is_its_own_request():
    """The manual flow: plans published on `plan` with no request on task_request."""
    tracker = RequestTracker()
    first = tracker.on_plan('manual-1', 'M1')
    assert first.verdict == rq.ADOPT and tracker.current == 'manual-1'
    second = tracker.on_plan('manual-2', 'M2')
    assert (second.verdict, second.previous) == (rq.ADOPT, 'manual-1')
    assert tracker.on_plan('manual-1', 'M1').verdict == rq.STALE


def test_plans_without_an_id_are_told_apart_by_content():
    tracker = RequestTracker()
    assert tracker.on_plan('', 'P1').verdict == rq.ADOPT
    assert tracker.on_plan('', 'P1').verdict == rq.DUPLICATE
    assert tracker.on_plan('', 'P2').verdict == rq.ADOPT
    # requests without an id are each a new one (no idempotence without an id)
    assert tracker.on_request('').verdict == rq.PREEMPT
    assert tracker.on_request('').verdict == rq.PREEMPT
    assert tracker.on_plan('', 'P3').verdict == rq.ADOPT


def test_a_plan_that_overtakes_its_request_is_adopted_and_the_request_then_is_a_duplicate():
    tracker = RequestTracker()
    tracker.on_request('a')
    tracker.on_plan('a', 'A')                 # 'a' runs: nothing waits
    early = tracker.on_plan('b', 'B')
    assert (early.verdict, early.previous) == (rq.ADOPT, 'a')
    assert tracker.on_request('b').verdict == rq.DUPLICATE


def test_an_unknown_plan_waits_while_the_current_request_waits_for_its_plan():
    """A late-joining controller: the latched request 'b' and the latched plan of the
    earlier 'a' (the planner is still on 'b'); 'a' must not run."""
    tracker = RequestTracker()
    tracker.on_request('b')
    wait = tracker.on_plan('a', 'A')
    assert wait.verdict == rq.WAIT and not wait.acts and tracker.running is None
    assert tracker.on_plan('b', 'B').verdict == rq.ADOPT


def test_cancel_of_the_current_request_then_its_plan_and_resends_are_ignored():
    tracker = RequestTracker()
    tracker.on_request('a')
    tracker.on_plan('a', 'A')
    cancel = tracker.on_cancel('a')
    assert (cancel.verdict, cancel.acts) == (rq.CANCEL, True)
    assert not tracker.active()
    assert tracker.on_cancel('a').verdict == rq.DUPLICATE
    assert tracker.on_request('a').verdict == rq.CANCELLED
    assert tracker.on_plan('a', 'A again').verdict == rq.CANCELLED
    assert tracker.on_request('b').verdict == rq.NEW          # nothing to preempt


def test_cancel_before_its_request_and_of_old_or_finished_requests():
    tracker = RequestTracker()
    assert tracker.on_cancel('x').verdict == rq.UNKNOWN
    assert tracker.on_request('x').verdict == rq.CANCELLED
    tracker.on_request('a')
    tracker.on_request('b')
    assert tracker.on_cancel('a').verdict == rq.STALE
    assert tracker.current == 'b' and tracker.active()
    tracker.on_plan('b', 'B')
    tracker.finish('b')
    assert tracker.on_cancel('b').verdict == rq.FINISHED
    with pytest.raises(ValueError, match='request id'):
        tracker.on_cancel('')


def test_the_history_is_bounded():
    tracker = RequestTracker(history=3)
    for name in 'abcd':
        tracker.on_request(name)
    assert tracker.on_request('a').acts                   # forgotten, so new again
    assert tracker.on_request('c').verdict == rq.STALE
    with pytest.raises(ValueError, match='history'):
        RequestTracker(history=0)


def test_a_cancel_record_names_a_request():
    cancel = TaskCancel.from_json(TaskCancel(request_id='a', reason='stop').to_json())
    assert (cancel.request_id, cancel.reason) == ('a', 'stop')
    with pytest.raises(RecordError, match='TaskCancel.request_id'):
        TaskCancel.from_json('{"version": 1, "request_id": ""}')
