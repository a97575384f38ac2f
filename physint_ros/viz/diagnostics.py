"""Diagnostics as plain data (issue 13; no rclpy): the statuses the emulator and the two
controllers publish on `/diagnostics` (diagnostic_msgs/DiagnosticArray) about once a
second, and the counters they are computed from.

A `Status` is one diagnostic_msgs/DiagnosticStatus: `name` "<node>: <subsystem>",
`level` OK / WARN / ERROR, a one-line `message`, `hardware_id` and key/value pairs (values
as strings, as the message carries them). Levels:

- a rate below RATE_WARN_FRACTION of its target, a stale input or command channel, new
  malformed (dropped) messages since the last report, a poor grasp link while
  interacting: WARN;
- a safety stop, a failed task: ERROR.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Mapping

import numpy as np
import pinocchio as pin

OK, WARN, ERROR = 0, 1, 2              # diagnostic_msgs/DiagnosticStatus levels
LEVEL_NAMES = {OK: 'OK', WARN: 'WARN', ERROR: 'ERROR'}
RATE_WARN_FRACTION = 0.8               # achieved / target below this: WARN
LINK_QUALITY_WARN = 0.3                # grasp-link quality below this while engaged: WARN
HARDWARE_ID = 'physint'


@dataclass
class Status:
    name: str
    level: int
    message: str
    values: dict[str, str] = field(default_factory=dict)
    hardware_id: str = HARDWARE_ID


def _fmt(value) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return 'inf' if math.isinf(value) else f'{value:.4g}'
    return str(value)


def values(**kv) -> dict[str, str]:
    return {k: _fmt(v) for k, v in kv.items()}


class RateMeter:
    """Events per second between two reports: `tick()` on each event, `rate(t)` (t in s of
    the clock the meter runs on) returns the rate since the previous `rate` call."""

    def __init__(self, t0: float | None = None):
        self.count = 0
        self._n0 = 0
        self._t0: float | None = t0      # None: the first `rate` call only starts the window
        self.last = 0.0

    def tick(self, n: int = 1) -> None:
        self.count += n

    def rate(self, t: float) -> float:
        if self._t0 is not None and t > self._t0:
            self.last = (self.count - self._n0) / (t - self._t0)
        self._t0, self._n0 = t, self.count
        return self.last


class DropCounter:
    """Malformed or rejected messages by topic (cumulative) and whether any came since the
    last report."""

    def __init__(self, log_every_s: float = 1.0):
        self.counts: dict[str, int] = {}
        self._reported = 0
        self._log_every_s = log_every_s
        self._logged: dict[str, float] = {}

    def log_due(self, what: str, t: float) -> bool:
        """Whether a drop on `what` at time `t` (s) should be logged: the first one, then
        at most one per `log_every_s` per topic (garbage on one topic hides no other)."""
        if t - self._logged.get(what, -math.inf) < self._log_every_s:
            return False
        self._logged[what] = t
        return True

    def drop(self, what: str) -> None:
        self.counts[what] = self.counts.get(what, 0) + 1

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    def new_since_report(self) -> int:
        new = self.total - self._reported
        self._reported = self.total
        return new


def rate_status(name: str, what: str, achieved_hz: float, target_hz: float,
                active: bool = True, **extra) -> Status:
    """`what` rate achieved against its target; WARN below RATE_WARN_FRACTION of it while
    `active` (a controller without a plan does not step)."""
    kv = values(achieved_hz=achieved_hz, target_hz=target_hz, **extra)
    if active and achieved_hz < RATE_WARN_FRACTION * target_hz:
        return Status(name, WARN, f'{what} {achieved_hz:.0f} Hz < '
                                  f'{RATE_WARN_FRACTION:.0%} of {target_hz:.0f} Hz', kv)
    return Status(name, OK, f'{what} {achieved_hz:.0f} Hz' if active else f'{what} idle', kv)


def watchdog_status(name: str, channel: str, last_command_t: float | None, now: float,
                    timeout_s: float, received: int) -> Status:
    """A twist channel's watchdog: `idle` (never commanded, OK), `active` (a command within
    `timeout_s`, OK) or `stale` (commanded before, silent for longer: the channel
    contributes zero, WARN). Times in s on one clock (the emulator's simulation time)."""
    if last_command_t is None:
        state, level, silent = 'idle', OK, math.inf
    else:
        silent = max(now - last_command_t, 0.0)
        state, level = ('active', OK) if silent <= timeout_s else ('stale', WARN)
    message = {'idle': f'{channel}/twist: no command yet',
               'active': f'{channel}/twist active',
               'stale': f'{channel}/twist stale: silent {silent:.2f} s > watchdog '
                        f'{timeout_s:g} s, contributes zero'}[state]
    return Status(name, level, message, values(state=state, silent_s=silent,
                                               timeout_s=timeout_s, received=received))


def safety_status(name: str, stopped: bool, reason: str) -> Status:
    if stopped:
        return Status(name, ERROR, f'safety stop: {reason}', values(stopped=True, reason=reason))
    return Status(name, OK, 'armed', values(stopped=False))


def drops_status(name: str, drops: DropCounter) -> Status:
    """Dropped (malformed or rejected) messages: WARN when some came since the last
    report; the cumulative counts by topic as values."""
    new = drops.new_since_report()
    kv = values(total=drops.total, new=new, **{f'dropped {k}': v
                                              for k, v in sorted(drops.counts.items())})
    if new:
        return Status(name, WARN, f'{new} malformed message(s) dropped since the last report',
                      kv)
    return Status(name, OK, f'{drops.total} dropped in all', kv)


def inputs_status(name: str, ages_s: Mapping[str, float], timeouts_s: Mapping[str, float],
                  active: bool) -> Status:
    """Freshness of the inputs (age of the newest message, s; inf: never): WARN when one
    is older than its timeout while `active` (a plan is running)."""
    stale = [k for k, age in ages_s.items() if age > timeouts_s[k]]
    kv = values(**{f'{k} age_s': v for k, v in ages_s.items()})
    if active and stale:
        return Status(name, WARN, f'stale: {", ".join(stale)}', kv)
    return Status(name, OK, 'inputs fresh' if not stale else 'no plan', kv)


def grasp_link_status(name: str, quality: float | None, engaged: bool,
                      sources: list[str] | None = None, contact: str = '') -> Status:
    """The grasp-link estimate's quality in [0, 1]; WARN below LINK_QUALITY_WARN while the
    link is engaged (the grasp is locked and the task uses it)."""
    if quality is None:
        return Status(name, OK, 'no estimate yet', values(engaged=engaged))
    kv = values(quality=quality, engaged=engaged, sources=','.join(sources or []),
                contact=contact)
    if engaged and quality < LINK_QUALITY_WARN:
        return Status(name, WARN, f'grasp link quality {quality:.2f} < {LINK_QUALITY_WARN}',
                      kv)
    return Status(name, OK, f'grasp link quality {quality:.2f}', kv)


def grasp_link_pose_status(name: str, hMg: pin.SE3 | None, engaged: bool, age_s: float,
                           force_along_task_N: float) -> Status:
    """The grasp link a consumer runs on (the `grasp_link` pose, HMG): its age, and how far
    it is from identity (mm, deg); its quality is the producer's (grasp_link_status)."""
    if hMg is None:
        return Status(name, OK, 'no grasp link yet',
                      values(engaged=engaged, force_along_task_N=force_along_task_N))
    kv = values(engaged=engaged, age_s=age_s, force_along_task_N=force_along_task_N,
                offset_mm=1000.0 * float(np.linalg.norm(hMg.translation)),
                rotation_deg=math.degrees(float(np.linalg.norm(pin.log3(hMg.rotation)))))
    return Status(name, OK, f'grasp link {age_s:.3f} s old', kv)


def phase_status(name: str, phase: str, reason: str, request_id: str) -> Status:
    """The controller's phase: ERROR when failed (a safety stop names itself in the
    reason), else OK."""
    kv = values(phase=phase, reason=reason, request_id=request_id)
    if phase == 'failed':
        return Status(name, ERROR, f'failed: {reason}', kv)
    return Status(name, OK, phase + (f': {reason}' if reason else ''), kv)
