"""Child processes of the orchestrator: each node in its own session and process group,
output to a log file, stopped with SIGINT, then SIGTERM, then SIGKILL, each with a
deadline, so that nothing outlives the run (physint-run, the benchmark, the tests). A
child still running when its SIGINT deadline passes is sent SIGUSR1 first: a node dumps
its threads' stacks into its log (faulthandler), so a hang at teardown reports where it
hangs.

No ROS here: the caller builds the command lines and the environment
(physint_ros.dds.localhost_env).
"""
from __future__ import annotations

from dataclasses import dataclass, field
import os
from pathlib import Path
import signal
import subprocess
import time
from typing import Mapping, Sequence


@dataclass
class Child:
    """One started process: its name, command line, log file and Popen handle."""

    name: str
    argv: list[str]
    log_path: Path
    popen: subprocess.Popen
    started: float = field(default_factory=time.monotonic)
    stacks_dumped: bool = False       # SIGUSR1 sent at a stop (its stacks are in the log)

    @property
    def pid(self) -> int:
        return self.popen.pid

    @property
    def pgid(self) -> int:
        return self.popen.pid      # start_new_session: the child leads its own group

    def alive(self) -> bool:
        return self.popen.poll() is None

    @property
    def returncode(self) -> int | None:
        return self.popen.poll()

    def log_tail(self, lines: int = 20) -> str:
        try:
            text = self.log_path.read_text(errors='replace')
        except OSError:
            return ''
        return '\n'.join(text.splitlines()[-lines:])

    def signal(self, sig: int) -> bool:
        """Send `sig` to the child process itself; False when it is gone."""
        try:
            os.kill(self.pid, sig)
            return True
        except (ProcessLookupError, PermissionError):
            return False

    def signal_group(self, sig: int) -> bool:
        """Send `sig` to the child's whole process group; False when it is gone."""
        try:
            os.killpg(self.pgid, sig)
            return True
        except (ProcessLookupError, PermissionError):
            return False


def start(name: str, argv: Sequence[str], env: Mapping[str, str], log_dir: Path,
          cwd: str | os.PathLike | None = None, log_name: str | None = None) -> Child:
    """Start `argv` in a new session (its own process group, no controlling terminal: a
    Ctrl-C in the terminal reaches only the orchestrator, which stops the children in
    order) with stdout and stderr to `<log_dir>/<log_name or name>.log`."""
    log_dir.mkdir(parents=True, exist_ok=True)
    log_path = log_dir / f'{log_name or name}.log'
    with open(log_path, 'wb') as log:
        popen = subprocess.Popen(list(argv), env=dict(env), stdout=log,
                                 stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                 cwd=cwd, start_new_session=True)
    return Child(name, list(argv), log_path, popen)


def group_members(pgid: int) -> list[int]:
    """Pids of live processes in process group `pgid` (scans /proc; Linux)."""
    out = []
    for entry in os.listdir('/proc'):
        if not entry.isdigit():
            continue
        try:
            with open(f'/proc/{entry}/stat', 'rb') as f:
                stat = f.read().decode(errors='replace')
        except OSError:
            continue
        # pid (comm) state ppid pgrp ...; comm may hold spaces and parentheses
        fields = stat[stat.rfind(')') + 2:].split()
        if len(fields) > 2 and int(fields[2]) == pgid and fields[0] != 'Z':
            out.append(int(entry))
    return out


def _wait_all(children: Sequence[Child], deadline: float) -> None:
    while time.monotonic() < deadline:
        if not any(c.alive() or group_members(c.pgid) for c in children):
            return
        time.sleep(0.02)


#: s a child gets to write its stacks after SIGUSR1
DUMP_WAIT_S = 0.5


def dump_stacks(children: Sequence[Child]) -> None:
    """SIGUSR1 to each live child: a physint node (nodes.common.run_node registers
    faulthandler on it) writes every thread's Python stack to its log; then a short wait.
    Only sent to a child that has run long enough to have registered the handler (the
    default action of SIGUSR1 is to terminate)."""
    sent = False
    for child in children:
        if child.alive() and time.monotonic() - child.started > STACK_HANDLER_AFTER_S:
            sent = child.signal(signal.SIGUSR1) or sent
            child.stacks_dumped = True
    if sent:
        time.sleep(DUMP_WAIT_S)


#: a child older than this has imported its node module and registered its SIGUSR1
#: handler (run_node does it first, before rclpy.init)
STACK_HANDLER_AFTER_S = 5.0


def stop_all(children: Sequence[Child], int_timeout: float = 5.0, term_timeout: float = 3.0,
             kill_timeout: float = 2.0) -> dict[str, str]:
    """Stop every child's process group: SIGINT (the nodes' clean shutdown), then SIGTERM
    after `int_timeout` s, then SIGKILL after `term_timeout` s; reap them. Returns
    name -> how it ended ('exit 0', 'SIGTERM', 'SIGKILL', ...)."""
    sent: dict[str, str] = {}
    steps = ((signal.SIGINT, int_timeout), (signal.SIGTERM, term_timeout),
             (signal.SIGKILL, kill_timeout))
    for sig, timeout in steps:
        pending = [c for c in children if c.alive() or group_members(c.pgid)]
        if not pending:
            break
        if sig is not signal.SIGINT:
            dump_stacks(pending)            # before escalating: where is it stuck?
        for child in pending:
            child.signal_group(sig)
            sent[child.name] = sig.name
        _wait_all(pending, time.monotonic() + timeout)
    how: dict[str, str] = {}
    for child in children:
        try:
            code = child.popen.wait(timeout=1.0)
        except subprocess.TimeoutExpired:
            how[child.name] = 'still running'
            continue
        text = f'exit {code}' if code >= 0 else f'killed by {signal.Signals(-code).name}'
        if sent.get(child.name) not in (None, 'SIGINT'):
            text += f' (after {sent[child.name]})'
        how[child.name] = text
    return how
