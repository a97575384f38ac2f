"""Which request a node serves: requests are idempotent and addressable (issue 11).

Pure Python, no rclpy: the planner and the two controller nodes each hold a
RequestTracker and feed it what arrives on `task_request` / `task_spec` (a request id),
`task_cancel` (the id to cancel) and, for the controllers, `plan` (its request id and its
content); the tracker answers with a Decision and the node acts on it.

What the ids mean (docs/design.md, Requests):

- A request id names one request for its whole life; a request sent again with the same
  id is the same request (`duplicate`: nothing is planned or executed again).
- *Current* is the newest request id the node has heard on a request topic. A new id
  replaces the current one (`new`, or `preempt` when the current one was still active:
  not finished, not cancelled). An id heard before that is no longer current is `stale`
  and ignored (a re-send of an older request, e.g. after a newer one); so is an id that
  was cancelled (`cancelled`).
- A controller executes a plan only if it answers the current request. Until the node has
  heard any request, and whenever the current request is not waiting for its plan (its
  plan runs or it finished), a plan with an id the node never heard (hand-written plans
  published on `plan`, `physint-plan` output, or a plan that overtook its own request
  between topics) counts as its own request and is adopted (`adopt`); while the current
  request waits for its plan, such a plan is kept back (`wait`) and offered again when
  the next request arrives. A plan identical to the one running (same content) is a
  `duplicate`; another plan with the running plan's (non-empty) request id is ignored
  (`changed`: a request is executed once, never restarted mid-task).
- `task_cancel` names a request id (never empty): the current one is stopped (`cancel`);
  a finished one is left alone (`finished`); an unknown id is remembered, so that the
  request arriving later is ignored (`cancelled`); an older id is `stale`.
- An empty request id is not idempotent: every request without an id is new (the
  behaviour before ids), and plans without an id are told apart by their content.

The history of ids is bounded (`history`, oldest forgotten first).
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from typing import Hashable

# verdicts: act on the first group, ignore the second
NEW, PREEMPT, ADOPT, CANCEL = 'new', 'preempt', 'adopt', 'cancel'
DUPLICATE, STALE, CANCELLED, FINISHED, CHANGED, WAIT, UNKNOWN = (
    'duplicate', 'stale', 'cancelled', 'finished', 'changed', 'wait', 'unknown')
ACTIONS = (NEW, PREEMPT, ADOPT, CANCEL)


@dataclass(frozen=True)
class Decision:
    """What to do with one message: `verdict` (module docstring), the id it is about,
    `previous` (the current id before it: the request preempted, or the running plan's id
    a plan replaces; '' when none) and a one-line `reason` for the log."""

    verdict: str
    request_id: str
    previous: str = ''
    reason: str = ''

    @property
    def acts(self) -> bool:
        """True when the node acts (serves, holds, adopts, stops); False: ignore it."""
        return self.verdict in ACTIONS


class _Ids:
    """An insertion-ordered set of at most `limit` ids (the oldest go first)."""

    def __init__(self, limit: int):
        self.limit = limit
        self._ids: OrderedDict[str, None] = OrderedDict()

    def add(self, request_id: str) -> None:
        self._ids[request_id] = None
        self._ids.move_to_end(request_id)
        while len(self._ids) > self.limit:
            self._ids.popitem(last=False)

    def discard(self, request_id: str) -> None:
        self._ids.pop(request_id, None)

    def __contains__(self, request_id: str) -> bool:
        return request_id in self._ids


class RequestTracker:
    """The request state of one node (module docstring)."""

    def __init__(self, history: int = 1000):
        if history < 1:
            raise ValueError(f'history must be >= 1, got {history}')
        self.current: str | None = None        # newest request id heard (None: none yet)
        self.awaiting = False                  # the current request has no plan adopted
        self.running: tuple[str, Hashable] | None = None   # (request id, content) adopted
        self._seen = _Ids(history)
        self._cancelled = _Ids(history)
        self._finished = _Ids(history)

    # --- queries ---------------------------------------------------------------------------
    def active(self) -> bool:
        """The current request is neither finished nor cancelled (it waits for its plan or
        its plan runs)."""
        return self.current is not None and self.current not in self._finished \
            and self.current not in self._cancelled \
            and (self.awaiting or self.running is not None)

    def is_cancelled(self, request_id: str) -> bool:
        return bool(request_id) and request_id in self._cancelled

    # --- events ----------------------------------------------------------------------------
    def on_request(self, request_id: str) -> Decision:
        """A request (task_request or task_spec) with this id arrived."""
        current = self.current
        if request_id:
            if request_id in self._cancelled:
                return Decision(CANCELLED, request_id, current or '',
                                f'request {request_id!r} was cancelled: ignored')
            if request_id == current:
                return Decision(DUPLICATE, request_id, current,
                                f'request {request_id!r} is already the current request: '
                                f'nothing new')
            if request_id in self._seen:
                return Decision(STALE, request_id, current or '',
                                f'stale request {request_id!r} ignored: superseded by '
                                f'{current!r}')
            self._seen.add(request_id)
        verdict = PREEMPT if self.active() else NEW
        self.current, self.awaiting = request_id, True
        self._finished.discard(request_id)          # '' only: a new request without an id
        reason = f'request {request_id!r}' + (f' preempts {current!r}' if verdict == PREEMPT
                                              else ' accepted')
        return Decision(verdict, request_id, current or '', reason)

    def on_cancel(self, request_id: str) -> Decision:
        """A cancel of this (non-empty) request id arrived."""
        if not request_id:
            raise ValueError('a cancel names a request id, got an empty one')
        current = self.current or ''
        if request_id in self._cancelled:
            return Decision(DUPLICATE, request_id, current,
                            f'request {request_id!r} is already cancelled')
        self._cancelled.add(request_id)
        if request_id == current:
            if request_id in self._finished:
                return Decision(FINISHED, request_id, current,
                                f'request {request_id!r} already finished: nothing to cancel')
            self.awaiting = False
            return Decision(CANCEL, request_id, current, f'request {request_id!r} cancelled')
        if request_id in self._seen:
            return Decision(STALE, request_id, current,
                            f'cancel of {request_id!r} ignored: not the current request '
                            f'({current!r})')
        self._seen.add(request_id)
        return Decision(UNKNOWN, request_id, current,
                        f'cancel of unknown request {request_id!r}: remembered, the request '
                        f'will be ignored')

    def on_plan(self, request_id: str, content: Hashable) -> Decision:
        """A plan answering `request_id` arrived; `content` tells plans apart (its JSON)."""
        running = self.running
        previous = running[0] if running is not None else ''
        if self.is_cancelled(request_id):
            return Decision(CANCELLED, request_id, previous,
                            f'plan for cancelled request {request_id!r} ignored')
        if running is not None and running[1] == content:
            return Decision(DUPLICATE, request_id, previous,
                            f'plan {request_id!r} is already running')
        if running is not None and request_id and running[0] == request_id:
            return Decision(CHANGED, request_id, previous,
                            f'another plan for running request {request_id!r} ignored: a '
                            f'request is executed once')
        if self.awaiting and request_id == self.current:
            return self._adopt(request_id, content, previous)
        if request_id and request_id in self._seen:
            return Decision(STALE, request_id, previous,
                            f'stale plan {request_id!r} ignored: the current request is '
                            f'{self.current!r}')
        if self.awaiting:
            return Decision(WAIT, request_id, previous,
                            f'plan {request_id!r} waits: the current request '
                            f'{self.current!r} has no plan yet')
        if request_id:          # a plan without a request of its own is one
            self._seen.add(request_id)
        self.current = request_id
        return self._adopt(request_id, content, previous)

    def _adopt(self, request_id: str, content: Hashable, previous: str) -> Decision:
        self.running, self.awaiting = (request_id, content), False
        self._finished.discard(request_id)          # '' only: a new plan without an id
        return Decision(ADOPT, request_id, previous, f'plan {request_id!r} adopted' +
                        (f' (replaces {previous!r})' if previous else ''))

    def finish(self, request_id: str) -> None:
        """The task of `request_id` ended (done or failed): a later request is `new`, not a
        preemption, and a cancel of it is `finished`."""
        self._finished.add(request_id)
