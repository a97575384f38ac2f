"""physint-run's supervisor: the five node processes and the graph they form.

- the node command lines (`node_argv`: the params file, the scenario, the episode's draw,
  the clock; `parse_sets`: the --set overrides);
- `Supervisor`: starts the nodes (physint_ros.procs, each in its own process group, with
  the localhost DDS settings of the run's domain), reports a child that died, restarts
  it when the run allows (`--respawn NODE`, at most RESPAWN_LIMIT times), stops them
  all (SIGINT, SIGTERM, SIGKILL), turns SIGINT / SIGTERM of the orchestrator into a flag,
  and waits for the graph to be ready, asking the monitor (cli/monitor.py) what its node
  sees.

No rclpy import here: the graph queries go through the monitor's node.
"""
from __future__ import annotations

import os
from pathlib import Path
import signal
import sys
import time

from physint_ros import procs
from physint_ros.core.kinematics import PANDA_READY
from physint_ros.core.scenario import Scenario
from physint_ros.dds import localhost_env
from physint_ros.resources import config_dir

NODES = ('mujoco_emulator', 'object_model_server', 'interaction_planner', 'grasp_controller',
         'task_controller')
SIM_CLOCK_HZ = 500.0    # /clock rate on simulation time: one tick per control period
# Nodes on simulation time. The object server and the planner keep the wall clock: they
# run no control loop, and a /clock subscription at 500 Hz costs each ~13 % of a core.
SIM_CLOCK_NODES = ('mujoco_emulator', 'grasp_controller', 'task_controller')


#: s the whole stop may take (SIGINT 5 + dump 0.5 + SIGTERM 3 + dump 0.5 + SIGKILL 2 + reap)
#: before the orchestrator dumps its own stacks
STOP_WATCHDOG_S = 20.0
RESPAWN_LIMIT = 3       # restarts of one node per run (a node that keeps dying fails it)
#: nodes --respawn may restart: not the emulator (the world: a new one starts it over) nor
#: the grasp controller (its F/T tare and grasp state die with it; a new one reaches for
#: the part again from the hand that holds it, measured: the reach times out)
RESPAWNABLE = ('object_model_server', 'interaction_planner', 'task_controller')
STACK_TAIL_LINES = 80


def log(text: str) -> None:
    print(f'[physint-run] {text}', file=sys.stderr, flush=True)


# --- node command lines ----------------------------------------------------------------------
def node_argv(name: str, scenario: Scenario, args, extra: dict[str, list[str]]) -> list[str]:
    """The command line of one node process."""
    argv = [sys.executable, '-m', f'physint_ros.nodes.{name}', '--ros-args']
    params_file = config_dir() / 'params' / f'{name}.yaml'
    if params_file.is_file():
        argv += ['--params-file', str(params_file)]
    params: list[str] = []
    if not args.wall_clock and name in SIM_CLOCK_NODES:   # the emulator's clock (run.py)
        params += ['sim_time:=true', f'rate_clock:={SIM_CLOCK_HZ}'] \
            if name == 'mujoco_emulator' else ['use_sim_time:=true']
    if name in ('mujoco_emulator', 'object_model_server'):
        params.append(f'scenario:={scenario.source}')
    episode = getattr(args, 'episode', None)
    if name == 'mujoco_emulator' and episode is not None:
        params.append(f'seed:={episode.seed}')         # the sensor noise, as in lockstep
    if name == 'mujoco_emulator' and getattr(args, 'rtf', None) is not None:
        params.append(f'real_time_factor:={float(args.rtf)}')
    if name == 'object_model_server' and episode is not None:
        # the episode's draw, made there with the same function (core.episode)
        params += [f'rotation_error_deg:={episode.rotation_deg!r}',
                   f'translation_error_m:={episode.translation_m!r}',
                   f'seed:={episode.seed}', f'exact_error:={str(episode.exact).lower()}']
    if name == 'grasp_controller':
        params.append(f'sensor_set:={args.sensor_set or scenario.sensor_set}')
    if name in ('interaction_planner', 'task_controller', 'grasp_controller'):
        # the arm paths: pick_place's transport, every plan's approved reach
        base = [*scenario.robot.base_xyz, *scenario.robot.base_rpy]
        params.append(f'robot_base:=[{", ".join(repr(float(v)) for v in base)}]')
    if name == 'interaction_planner':
        q0 = scenario.robot.joints if scenario.robot.joints is not None else PANDA_READY
        params.append(f'robot_joints:=[{", ".join(repr(float(v)) for v in q0)}]')
    params += extra.get(name, [])
    for param in params:
        argv += ['-p', param]
    return argv


def parse_sets(sets: list[str]) -> dict[str, list[str]]:
    """--set NODE:PARAM:=VALUE items as {node: ['PARAM:=VALUE', ...]}; ValueError on a
    malformed item or an unknown node."""
    out: dict[str, list[str]] = {}
    for item in sets:
        node, sep, rest = item.partition(':')
        if not sep or node not in NODES or ':=' not in rest:
            raise ValueError(f'--set: expected NODE:PARAM:=VALUE with NODE one of '
                             f'{", ".join(NODES)}, got {item!r}')
        out.setdefault(node, []).append(rest)
    return out


# --- the processes -------------------------------------------------------------------------
class Supervisor:
    """The run's child processes and the orchestrator's signals."""

    def __init__(self, scenario: Scenario, args, domain_id: int, log_dir: Path):
        self.scenario = scenario
        self.args = args
        self.domain_id = domain_id
        self.log_dir = log_dir
        self.children: list[procs.Child] = []
        self.interrupted = False
        self._old_handlers: dict = {}
        self._env: dict[str, str] = {}
        self.restarts: dict[str, list[str]] = {}     # node: how each of its deaths went
        self.started: float | None = None            # time.monotonic() at start()

    # signals: SIGINT / SIGTERM only set `interrupted`; the run then stops in order
    def catch_signals(self) -> None:
        import faulthandler
        # `kill -USR1 <physint-run>` prints where the orchestrator is (a hang reports itself)
        faulthandler.register(signal.SIGUSR1, all_threads=True)
        self._old_handlers = {s: signal.signal(s, self._on_signal)
                              for s in (signal.SIGINT, signal.SIGTERM)}

    def restore_signals(self) -> None:
        import faulthandler
        faulthandler.unregister(signal.SIGUSR1)
        for s, handler in self._old_handlers.items():
            signal.signal(s, handler)
        self._old_handlers = {}

    def _on_signal(self, signum, _frame) -> None:
        if not self.interrupted:
            log(f'{signal.Signals(signum).name}: stopping')
        self.interrupted = True

    def start(self) -> None:
        """Start the five nodes (NODES) on the run's domain, logs in `log_dir`."""
        self.started = time.monotonic()
        env = localhost_env(dict(os.environ), self.domain_id)
        env['PYTHONUNBUFFERED'] = '1'
        self._env = env
        extra = parse_sets(self.args.set)
        for name in NODES:
            argv = node_argv(name, self.scenario, self.args, extra)
            self.children.append(procs.start(name, argv, env, self.log_dir))
        log(f'started {", ".join(f"{c.name} ({c.pid})" for c in self.children)}; domain '
            f'{self.domain_id}; logs in {self.log_dir}')

    def dead_child(self) -> procs.Child | None:
        return next((c for c in self.children if not c.alive()), None)

    def respawn(self, child: procs.Child, death: str) -> bool:
        """Start the dead `child` again, the same command line, its log in
        `<node>.restart<k>.log`, when `--respawn` names it and it has been restarted fewer
        than RESPAWN_LIMIT times; True when it was."""
        deaths = self.restarts.get(child.name, [])
        if child.name not in (getattr(self.args, 'respawn', None) or ()) or \
                len(deaths) >= RESPAWN_LIMIT:
            return False
        deaths.append(death)
        self.restarts[child.name] = deaths
        new = procs.start(child.name, child.argv, self._env, self.log_dir,
                          log_name=f'{child.name}.restart{len(deaths)}')
        self.children[self.children.index(child)] = new
        log(f'{death}: restarted as pid {new.pid} ({len(deaths)} of {RESPAWN_LIMIT})')
        return True

    @staticmethod
    def death(child: procs.Child, when: str = '') -> str:
        """'<node> died (killed by SIGKILL, exit status -9) <when>' or '<node> exited with
        status N <when>': which process, how, for the run's reason."""
        code = child.returncode
        if code is not None and code < 0:
            try:
                how = f'killed by {signal.Signals(-code).name}'
            except ValueError:
                how = f'killed by signal {-code}'
            text = f'{child.name} died ({how}, exit status {code})'
        else:
            text = f'{child.name} exited with status {code}'
        return f'{text} {when}'.rstrip()

    def stop(self) -> dict[str, str]:
        """Stop every child; {name: how it ended}. A child that did not end on SIGINT had
        its stacks dumped into its log (procs.dump_stacks): its log tail goes to stderr.
        The orchestrator's own stacks go to stderr if stopping takes far longer than the
        deadlines allow."""
        import faulthandler
        faulthandler.dump_traceback_later(STOP_WATCHDOG_S, exit=False)
        try:
            how = procs.stop_all(self.children)
        finally:
            faulthandler.cancel_dump_traceback_later()
        for child in self.children:
            ended = how.get(child.name, '')
            if ended != 'exit 0' and (child.stacks_dumped or 'after' in ended or
                                      ended == 'still running'):
                log(f'{child.name} did not stop on SIGINT ({ended}); its log tail, with the '
                    f'stacks it dumped on SIGUSR1:\n{child.log_tail(STACK_TAIL_LINES)}')
        return how

    def log_tails(self, reason: str) -> None:
        """The log tail of every child that failed or that the reason names, to stderr."""
        for child in self.children:
            if child.returncode not in (0, None) or reason and child.name in reason:
                log(f'--- {child.name} log tail ---\n{child.log_tail()}')

    # --- the graph ---------------------------------------------------------------------------
    def graph_missing(self, monitor) -> list[str]:
        """What the graph still lacks, as seen by the monitor's node: the five nodes, the
        streams the monitor has received, the planner's and the controllers'
        subscriptions."""
        node = monitor.node
        missing = []
        names = set(node.get_node_names())
        missing += [f'node {n}' for n in NODES if n not in names]
        missing += monitor.streams_missing()
        # the request topics are transient-local (a request is not lost before the planner
        # matches), but the run's clock starts with the request: wait for the planner
        for name in ('task_request', 'task_spec'):
            subs = {i.node_name for i in node.get_subscriptions_info_by_topic(f'/physint/{name}')}
            if 'interaction_planner' not in subs:
                missing.append(f'planner on {name}')
        plan_subs = {i.node_name for i in node.get_subscriptions_info_by_topic('/physint/plan')}
        missing += [f'{n} on plan' for n in ('grasp_controller', 'task_controller')
                    if n not in plan_subs]
        return missing

    def wait_graph(self, monitor, timeout: float) -> str | None:
        """Spin the monitor until the graph is ready: None then, else the reason it is not
        (interrupted, a child died, `timeout` s passed since the children were started:
        the monitor's own start-up counts, it took the nodes' whole start on 2 loaded
        cores, and a 0.5 s deadline then found all five up at its first look)."""
        start = self.started if self.started is not None else time.monotonic()
        deadline = start + timeout
        while True:
            monitor.spin(0.1)
            if self.interrupted:
                return 'interrupted while waiting for the graph'
            dead = self.dead_child()
            if dead is not None:
                return self.death(dead, 'during start-up')
            missing = self.graph_missing(monitor)
            late = time.monotonic() > deadline
            if not missing and not late:
                log(f'graph ready after {monitor.now():.1f} s')
                return None
            if late:       # a deadline: a graph first seen ready after it is not in time
                return (f'graph not ready after {timeout:g} s: ' +
                        (f'missing {"; ".join(missing)}' if missing else
                         f'first seen ready {time.monotonic() - start:.1f} s after the '
                         f'start'))
