"""physint-run: the launch-free orchestrator (DESIGN.md, Running it).

    physint-run SCENARIO [--plot out.png] [--record out.mcap] [--domain-id N]
                [--timeout S] [--startup-timeout S] [--log-dir DIR] [--set NODE:PARAM:=VALUE]
                [--rotation-deg D] [--translation-m M] [--seed N] [--exact]
                [--sensor-set ft|ft_tactile] [--rtf R] [--wall-clock] [--respawn NODE]

1. loads the scenario (a name in config/scenarios/ or a path) and checks it;
2. starts the five nodes as separate processes (`python -m physint_ros.nodes.<name>
   --ros-args --params-file config/params/<name>.yaml -p ...`), each in its own process
   group, with the localhost DDS settings and a private ROS_DOMAIN_ID, output in
   <log-dir>/<node>.log;
3. waits, with a deadline, for the graph: the five nodes present, the latched object
   models received, the emulator and the grasp controller publishing, the planner
   subscribed to the request topics (task_request, task_spec) and both controllers to
   the plan;
4. sends the scenario's request(s) (or publishes its hand-written plan), one request id
   per step (`<scenario>-<pid>-<step>`; a request re-sent when no plan came keeps its id,
   so it is never planned nor executed twice), follows `task/status` and `grasp/status`,
   measures on ground truth and on the wrench stream; on Ctrl-C or a timeout it cancels
   the current request (`task_cancel`: the controllers hold the arm still) and waits up to
   CANCEL_WAIT_S for both controllers to report it before the graph is torn down;
   a node that dies during the task ends the run, unless `--respawn NODE` names it: it is
   then started again (same command line; at most supervisor.RESPAWN_LIMIT times) and the
   request re-sent with its id, so the task resumes from the current state (the grasp
   controller holds the part while the task controller is gone, and a task controller
   restarted mid-task counts the travel already done; a restarted planner or object-model
   server changes nothing that runs: a re-plan of the re-sent request that fails is
   logged, the plan received runs on). The grasp controller and the emulator are not
   respawned (supervisor.RESPAWNABLE: their state dies with them);
   By default the graph runs on the emulator's clock: the emulator publishes /clock at
   500 Hz and stamps with simulation time, the two controllers run with use_sim_time, so
   their timers tick once per control period and staleness is judged in simulation
   time (on 2 cores the emulator does not always keep up with the wall clock, and a
   wall-clock staleness check then stops the arm in mid-motion); --wall-clock turns
   this off;
5. stops every child (SIGINT, SIGTERM, SIGKILL with deadlines), also on Ctrl-C, and
   prints one JSON summary as the last line of stdout (progress goes to stderr).

Summary keys: success, reason, checks (each criterion of the scenario's success block),
final_phase, scenario, sensor_set, perception_error (the believed-pose draw: bounds, seed,
exact), duration_s (request to the end, simulated s: the graph's clock), duration_wall_s
(wall s), phase_durations_s (simulated s of each phase as reported, planning_wall the wall
s to the plan), force_cap_N; over the interaction, from
`ft/wrench_compensated` moved to the task frame through the published grasp link (the
same frames as the task controller): peak_force_N (|f|), peak_force_free_N (the force the
hand exerts along the task direction, the free DOF of the mechanism and what the cap
limits), peak_force_constrained_N (|f| across the task direction: the DOFs the mechanism
constrains), peak_torque_hand_Nm; object_joint, object_travel (largest |q - q0| of the
success joint, ground truth from `sim/object_joints`, rad or m), object_travel_final;
with a pose goal, placement_error_m / placement_error_deg (the object frame O's final
error to the goal, ground truth from `sim/objects/<name>/pose`) and disturbed; with a lift
goal, the lift judge's figures; control_rate_hz (the lower of the two controllers' twist
rates received here while the task ran, per second of the graph's clock: simulated
seconds by default) and control_rates_hz, control_rates_wall_hz (per wall second); clock
(sim or wall); emulator (real-time factor, step time, safety stop, lag); domain_id,
log_dir, plot, record (path, messages, topics), shutdown (how each child ended),
children (their pids), restarts (with --respawn: each restarted node's deaths).

Modules: cli/supervisor.py (node command lines, the processes, signals, the graph check),
cli/monitor.py (this process's rclpy node: requests out, status and ground truth in, the
Episode fed), this file (arguments, the run sequence, the summary).

Exit status: 0 on success, 1 on failure, 2 on a bad scenario or arguments, 130 on Ctrl-C.
"""
from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path
import sys
import tempfile
import time

from physint_ros.cli.monitor import Monitor
from physint_ros.cli.plot import plot_profile
from physint_ros.cli.supervisor import log, parse_sets, RESPAWNABLE, Supervisor
from physint_ros.core.episode import Episode
from physint_ros.core.scenario import load_scenario, Scenario, ScenarioError
from physint_ros.dds import localhost_env

REPLAN_AFTER_S = 3.0    # re-send a request (same id) that got no plan nor error
CANCEL_WAIT_S = 1.0     # wall s to wait for the controllers to report a cancel


def default_domain_id() -> int:
    """A private domain per run: 150 + pid % 80 (the tests use 100-199 via conftest and
    pass their own)."""
    return 150 + os.getpid() % 80


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='physint-run', description=__doc__.split('\n')[0])
    p.add_argument('scenario', help='scenario name (config/scenarios/) or path')
    p.add_argument('--plot', type=Path, help='force/torque profile PNG')
    p.add_argument('--record', type=Path, help='MCAP file of every topic')
    p.add_argument('--domain-id', type=int, default=None, help='ROS_DOMAIN_ID (default: '
                   'private, 150 + pid %% 80)')
    p.add_argument('--timeout', type=float, default=None,
                   help='seconds from the request to give up (default: the scenario\'s)')
    p.add_argument('--startup-timeout', type=float, default=60.0,
                   help='seconds to wait for the graph (default 60)')
    p.add_argument('--log-dir', type=Path, default=None,
                   help='node logs (default: a new folder under the temp dir)')
    p.add_argument('--rotation-deg', type=float, default=None,
                   help='believed-pose rotation error bound (overrides the scenario)')
    p.add_argument('--translation-m', type=float, default=None,
                   help='believed-pose translation error bound (overrides the scenario)')
    p.add_argument('--seed', type=int, default=None, help='seed of the pose error and noise')
    p.add_argument('--exact', action='store_true',
                   help='apply the error bounds as exact magnitudes (random axis, direction)')
    p.add_argument('--sensor-set', choices=('ft', 'ft_tactile'), default=None)
    p.add_argument('--rtf', type=float, default=None,
                   help='emulator real-time factor (sim s per wall s; default: its params '
                   'file, 1.0); below 1 leaves the controllers more CPU per simulated second')
    p.add_argument('--wall-clock', action='store_true',
                   help='run the nodes on wall time instead of the emulator\'s /clock')
    p.add_argument('--respawn', action='append', default=[], choices=RESPAWNABLE,
                   metavar='NODE', help='restart this node if it dies during the task and '
                   'send the request again (repeatable; the object-model server, the planner '
                   'or the task controller)')
    p.add_argument('--set', action='append', default=[], metavar='NODE:PARAM:=VALUE',
                   help='extra node parameter, e.g. grasp_controller:rate_hz:=1000')
    return p


class Run:
    """One orchestrated run: the supervisor's processes, the monitor's node, the steps;
    `execute()` returns the summary dict."""

    def __init__(self, scenario: Scenario, args, domain_id: int):
        self.scenario = scenario
        self.args = args
        self.domain_id = domain_id
        self.timeout = float(args.timeout if args.timeout is not None else scenario.timeout_s)
        self.log_dir = args.log_dir or Path(
            tempfile.mkdtemp(prefix=f'physint-run-{scenario.name}-'))
        # the trial: the draw the object-model server makes, the judge, the settle time
        self.episode: Episode = args.episode
        self.monitor = Monitor(scenario, self.episode, domain_id, args.record)
        self.supervisor = Supervisor(scenario, args, domain_id, self.log_dir)
        self.end_t: float | None = None

    @property
    def interrupted(self) -> bool:
        return self.supervisor.interrupted

    def execute(self) -> dict:
        mon, sup = self.monitor, self.supervisor
        sup.catch_signals()
        reason, phase = '', 'failed'
        shutdown: dict[str, str] = {}
        record_counts = None
        try:
            sup.start()
            mon.open()
            reason = sup.wait_graph(mon, self.args.startup_timeout)
            if reason is None:
                mon.begin_trial()
                # the scenario's timeout counts on the graph's clock (simulated seconds by
                # default); the wall deadline only guards against a stalled emulator
                rtf = self.args.rtf if self.args.rtf else 1.0
                deadline = time.monotonic() + (self.timeout if self.args.wall_clock else
                                               2.0 * self.timeout / rtf + 10.0)
                for i, step in enumerate(self.scenario.steps()):
                    phase, reason = self._follow(step, i, deadline)
                    if phase != 'done':
                        break
                if reason == 'interrupted' or reason.startswith('timeout'):
                    self._cancel(reason)
                self.end_t = mon.now()
                self.episode.end(mon.sim_t if mon.sim_t is not None else 0.0, phase, reason)
                if not self.interrupted:
                    self._settle()
                mon.measuring = False
        except Exception as err:  # noqa: BLE001 - report, then still stop the children
            reason = f'orchestrator error: {type(err).__name__}: {err}'
            log(reason)
        finally:
            record_counts = mon.close_recorder()
            shutdown = sup.stop()
            sup.restore_signals()
            mon.close()
        if phase != 'done' or self.interrupted:
            sup.log_tails(reason or '')
        return self._summary(phase, reason or '', shutdown, record_counts)

    def _follow(self, step, index: int, deadline: float) -> tuple[str, str]:
        """(phase, reason) of one step: done, failed, or failed on a timeout."""
        mon = self.monitor
        request_id = f'{self.scenario.name}-{os.getpid()}-{index}'
        mon.send(step, request_id)
        sent = time.monotonic()
        while True:
            mon.spin(0.05)
            if self.interrupted:
                return 'failed', 'interrupted'
            dead = self.supervisor.dead_child()
            if dead is not None:
                death = self.supervisor.death(dead, 'during the task')
                if not self.supervisor.respawn(dead, death):
                    return 'failed', death
                mon.resend(step)        # latched: the new node gets it when it matches
                continue
            if mon.planner_error is not None:
                return 'failed', f'planning failed: {mon.planner_error}'
            if mon.plan is None and time.monotonic() - sent > REPLAN_AFTER_S:
                log('no plan yet: sending the request again')
                mon.resend(step)
                sent = time.monotonic()
            emu = mon.emulator_status or {}
            if emu.get('stopped'):
                return 'failed', f'emulator safety stop: {emu.get("reason", "")}'
            if mon.grasp_status is not None and mon.grasp_status.phase == 'failed':
                return 'failed', f'grasp failed: {mon.grasp_status.reason}'
            if mon.task_status is not None and mon.task_status.phase in ('done', 'failed'):
                # a step that releases the part is over when the hand has backed off
                releasing = mon.task_status.phase == 'done' and \
                    getattr(step, 'release', False) and \
                    (mon.grasp_status is None or mon.grasp_status.phase != 'done')
                if not releasing:
                    return mon.task_status.phase, mon.task_status.reason
            sim_elapsed = mon.sim_elapsed()
            if (not self.args.wall_clock and sim_elapsed > self.timeout) or \
                    time.monotonic() > deadline:
                phase = mon.task_status.phase if mon.task_status else 'planning'
                clock = 'wall' if self.args.wall_clock or sim_elapsed <= self.timeout \
                    else 'simulated'
                return 'failed', f'timeout after {self.timeout:g} s {clock} (phase {phase})'

    def _cancel(self, reason: str) -> None:
        """Cancel the current request and wait (CANCEL_WAIT_S, wall) until both controllers
        report it stopped, so the arm holds still before the children are stopped."""
        mon = self.monitor
        mon.cancel(reason)
        guard = time.monotonic() + CANCEL_WAIT_S

        def stopped(status) -> bool:
            return status is not None and status.phase == 'failed' and \
                status.reason.startswith('cancelled')
        while time.monotonic() < guard and not (stopped(mon.task_status) and
                                               stopped(mon.grasp_status)):
            mon.spin(0.05)

    def _settle(self) -> None:
        """Keep measuring until the episode has settled on the graph's clock (an overshoot
        after the stop counts; a lift's hold), with a wall guard for a stalled emulator."""
        mon = self.monitor
        rtf = self.args.rtf if self.args.rtf else 1.0
        guard = time.monotonic() + self.episode.settle_s / rtf + 5.0
        while not self.episode.finished(mon.sim_t or 0.0) and time.monotonic() < guard \
                and not self.interrupted:
            mon.spin(0.05)

    def _summary(self, phase: str, reason: str, shutdown: dict, record_counts) -> dict:
        sc, mon, episode = self.scenario, self.monitor, self.episode
        episode.end(mon.sim_t or 0.0, phase, reason)
        judged = episode.result(mon.force_cap)
        if self.interrupted:
            judged['success'] = False
        marks = sorted(mon.phase_marks)
        durations: dict[str, float] = {}
        if mon.plan_received_t is not None and mon.request_t is not None:
            durations['planning_wall'] = round(mon.plan_received_t - mon.request_t, 4)
        durations.update(judged['phase_durations_s'])
        rates, rates_wall = mon.control_rates(self.args.wall_clock)
        emu = mon.emulator_status or {}
        end_wall = (self.end_t if self.end_t is not None else mon.now()) - (mon.request_t or 0.0)
        summary = {
            **judged,
            'scenario': sc.name,
            'phase_durations_s': durations,
            'duration_wall_s': round(end_wall, 3) if mon.request_t is not None else None,
            'control_rate_hz': min(rates.values()) if all(rates.values()) else 0.0,
            'control_rates_hz': rates,
            'control_rates_wall_hz': rates_wall,
            'clock': 'wall' if self.args.wall_clock else 'sim',
            'emulator': {k: emu.get(k) for k in
                         ('real_time_factor', 'step_ms', 'stopped', 'reason', 'lag_s')},
            'domain_id': self.domain_id,
            'log_dir': str(self.log_dir),
            'plot': None,
            'record': None,
            'shutdown': shutdown,
            'children': {c.name: c.pid for c in self.supervisor.children},
            'restarts': dict(self.supervisor.restarts),
        }
        series = summary.pop('series')
        if self.args.plot:
            try:
                fc = sc.success.force_cap
                plot_profile(series, self.args.plot,
                             f'{sc.name}: {"success" if summary["success"] else "failure"}',
                             mon.force_cap, fc.max_overshoot if fc else 0.2, marks)
                summary['plot'] = str(self.args.plot)
            except Exception as err:  # noqa: BLE001 - the summary still goes out
                log(f'plot failed: {err}')
        if record_counts is not None:
            summary['record'] = {'path': str(self.args.record),
                                 'messages': sum(record_counts.values()),
                                 'topics': len(record_counts)}
        return summary


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        scenario = load_scenario(args.scenario)
        parse_sets(args.set)
    except (ScenarioError, ValueError) as err:
        print(f'error: {err}', file=sys.stderr)
        return 2
    if args.timeout is not None and not (math.isfinite(args.timeout) and args.timeout > 0):
        print(f'error: --timeout must be > 0, got {args.timeout}', file=sys.stderr)
        return 2
    if args.rtf is not None and not (math.isfinite(args.rtf) and args.rtf > 0):
        print(f'error: --rtf must be > 0, got {args.rtf}', file=sys.stderr)
        return 2
    if args.rtf is not None and args.rtf != 1.0 and args.wall_clock:
        print('error: --rtf other than 1 needs simulation time (drop --wall-clock)',
              file=sys.stderr)
        return 2
    try:
        args.episode = Episode(scenario, seed=args.seed, rotation_deg=args.rotation_deg,
                               translation_m=args.translation_m, exact=args.exact,
                               sensor_set=args.sensor_set, timeout_s=args.timeout)
    except ValueError as err:
        print(f'error: {err}', file=sys.stderr)
        return 2
    domain_id = args.domain_id if args.domain_id is not None else default_domain_id()
    localhost_env(os.environ, domain_id)     # this process too, before rclpy is loaded
    run = Run(scenario, args, domain_id)
    summary = run.execute()
    print(json.dumps(summary), flush=True)
    if run.interrupted:
        return 130
    return 0 if summary['success'] else 1


if __name__ == '__main__':
    raise SystemExit(main())
