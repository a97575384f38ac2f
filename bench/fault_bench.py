"""Fault injection: how fast each fault is detected, the peak force, and how it ends.

    python bench/fault_bench.py [--skip-graph] [--domain-id N]

Cases (the injection helpers of test/faults/fault_helpers.py, through DDS on a private
domain; a second process plays what a node alone lacks):

1. task controller alone: each required stream silenced (compensated wrench, grasp-link
   estimate, grasp/status, ee pose), NaN and out-of-range wrenches, a force beyond the
   task's safety cap; detected = the twist is zero for good (ms after the stream's last
   message), or the drop counted on /diagnostics (ms, bounded by its 4 Hz rate);
2. grasp controller alone: F/T stream, believed object pose, ee pose silenced; NaN wrench;
3. emulator alone: a task twist stream that stops (detected = the channel no longer
   active on emulator/status at 100 Hz), a twist beyond the arm's limits (dropped, the
   flange does not move);
4. the whole graph (`physint-run door_handle_turn`, real-time factor 0.5): each of the
   four other nodes killed mid-interaction, and the F/T stream muted (the emulator's
   fault_mute); detected (wall ms, from DDS publication timestamps): a dead controller's
   channel no longer active at the emulator (its watchdog); a dead planner or object
   server: the controllers' last twist (the orchestrator stopped the graph); the mute:
   both controllers' twists zero for good; peak = the raw wrist force after the fault;
5. in process: an elbow lifted into a shelf (the arm-link contact cap); detected = from
   the first touch to the latched stop (simulated ms); peak = the summed contact;
6. restart and resume (`physint-run --respawn NODE`): each node that may be respawned
   (supervisor.RESPAWNABLE) killed 2.5 s (wall) into the interaction (the task
   controller at fault_helpers.RESUME_KILL_AT_M of the turn's travel) and restarted, the
   request re-sent; resumed = the run succeeds on the handle's joint (ground truth), with
   its final angle.

Prints a table (fault, detected in ms, peak force, outcome) and, last, one JSON line:
{"cases": N, "undetected": U, "over_cap": C, "dead_nodes": D, "max_stop_ms": M,
"respawns": R, "resumed": K}, where a
case is over the cap when the raw wrist force exceeded the emulator's safety cap (80 N),
a node is dead when a process other than the killed one did not end with exit 0, and
max_stop_ms is the largest detection time of the cases that stop the arm.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / 'test' / 'faults'))

import fault_helpers as fh  # noqa: E402

CASES: list[dict] = []


def case(fault: str, detected_ms: float | None, peak_n: float, outcome: str, *,
         stop: bool = True, over_cap: bool = False, dead: int = 0) -> None:
    CASES.append({'fault': fault, 'detected_ms': detected_ms, 'peak_N': float(peak_n),
                  'outcome': outcome, 'stop': bool(stop), 'over_cap': bool(over_cap),
                  'dead': int(dead)})
    ms = '-' if detected_ms is None else f'{detected_ms:.0f}'
    print(f'{fault:52s} {ms:>8s} {peak_n:8.1f}  {outcome[:90]}', flush=True)


def _final_reason(g, request_id: str, deadline_s: float) -> str:
    g.wait_for(lambda: any(s.phase == 'failed' for s in fh.statuses_of(g, request_id)),
               deadline_s)
    failed = [s for s in fh.statuses_of(g, request_id) if s.phase == 'failed']
    return f'failed: {failed[0].reason}' if failed else 'NOT FAILED'


def _silence(g, node: str, stream: str, phase: str, timeout_s: float) -> None:
    request_id = f'bench-{node}-{stream.replace("/", "-")}'
    fh.start_door_plan(g, request_id, phase)
    g.feed.on.discard(stream)
    t_cut = g.feed.last_mono[stream]
    g.wait_for(lambda: fh.first_zero_after(g.twists, t_cut) is not None and
               len(g.twists.since(t_cut)) > 10, 5.0)
    stop = fh.first_zero_after(g.twists, t_cut)
    reason = _final_reason(g, request_id, timeout_s + fh.LOSS_S + 5.0)
    case(f'{node}: {stream} silenced', None if stop is None else 1e3 * stop, 0.0, reason)


def _garbage_wrench(g, node: str, topic: str, phase: str) -> None:
    request_id = f'bench-{node}-nan'
    fh.start_door_plan(g, request_id, phase)
    before = g.diag.dropped(node).get(topic, 0)
    t0 = time.monotonic()
    for kind in ('nan', 'inf', 'range', 'frame'):
        g.pubs[topic].publish(fh.bad_wrench(kind))
    detected = g.wait_for(lambda: g.diag.dropped(node).get(topic, 0) > before, 5.0)
    ms = 1e3 * (time.monotonic() - t0) if detected else None
    finite = all(all(np.isfinite(fh.twist_values(m))) for m in g.twists.since(t0))
    case(f'{node}: NaN/inf/1000 N/wrong-frame {topic}', ms, 0.0,
         f'dropped {g.diag.dropped(node).get(topic, 0) - before} (counted), twists '
         f'{"finite" if finite else "NOT FINITE"}, phase '
         f'{fh.statuses_of(g, request_id)[-1].phase}', stop=False)


def controller_cases(tmp: Path, domain: int) -> None:
    g = fh.task_probe(tmp / 'task', domain)
    for stream, timeout in (('ft/wrench_compensated', fh.WRENCH_TIMEOUT_S),
                            ('grasp_link', fh.LINK_TIMEOUT_S),
                            ('grasp/status', fh.STATUS_TIMEOUT_S),
                            ('ee_pose', fh.POSE_TIMEOUT_S)):
        _silence(g, 'task_controller', stream, 'interacting', timeout)
    _garbage_wrench(g, 'task_controller', 'ft/wrench_compensated', 'interacting')
    fh.start_door_plan(g, 'bench-over-cap', 'interacting')
    t0 = time.monotonic()
    g.wrench = np.array([0.0, 0.0, 60.0, 0.0, 0.0, 0.0])
    reason = _final_reason(g, 'bench-over-cap', 5.0)
    stop = fh.first_zero_after(g.twists, t0)
    case('task_controller: 60 N on the hand (task cap 45 N)',
         None if stop is None else 1e3 * stop, 60.0, reason)
    how = fh.close_probe(g)
    dead = sum(v != 'exit 0' for v in how.values())
    g = fh.grasp_probe(tmp / 'grasp', domain)
    for stream, timeout in (('ft/wrench', fh.WRENCH_TIMEOUT_S),
                            ('objects/office_door/pose', fh.OBJECT_TIMEOUT_S),
                            ('ee_pose', fh.POSE_TIMEOUT_S)):
        _silence(g, 'grasp_controller', stream, 'reaching', timeout)
    _garbage_wrench(g, 'grasp_controller', 'ft/wrench', 'reaching')
    how = fh.close_probe(g)
    dead += sum(v != 'exit 0' for v in how.values())
    if dead:
        CASES[-1]['dead'] += dead


def emulator_cases(tmp: Path, domain: int) -> None:
    from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
    from std_msgs.msg import String
    nodes = fh.Nodes(domain, tmp / 'emulator')
    nodes.start('mujoco_emulator', 'scenario:=door_handle_turn', 'rate_status:=100.0')
    g = fh.Graph(domain, 'emulator_bench_probe')
    status = fh.Inbox(g, String, '/physint/emulator/status', fh.QOS_STATUS)
    ee = fh.Inbox(g, PoseStamped, '/physint/ee_pose', fh.QOS_SENSOR)
    wrench = fh.Inbox(g, WrenchStamped, '/physint/ft/wrench', fh.QOS_SENSOR)
    pub = g.node.create_publisher(TwistStamped, '/physint/task/twist', fh.QOS_COMMAND)
    g.wait_for(lambda: len(status.items) > 5 and pub.get_subscription_count() >= 1,
               fh.START_S)
    down = TwistStamped()
    down.header.frame_id = 'base'
    down.twist.linear.z = -0.03
    sent = []
    timer = g.node.create_timer(0.01, lambda: (pub.publish(down),
                                               sent.append(time.monotonic())))
    g.spin_for(0.5)
    timer.cancel()
    g.node.destroy_timer(timer)
    t_last = sent[-1]
    g.wait_for(lambda: fh.channel_off_after({'emulator/status': status}, 'task', t_last)
               is not None, 5.0)
    off = fh.channel_off_after({'emulator/status': status}, 'task', t_last)
    peak = max(np.linalg.norm([w.wrench.force.x, w.wrench.force.y, w.wrench.force.z])
               for w in wrench.items)
    case('emulator: task twist stream stops (watchdog)', None if off is None else 1e3 * off,
         peak, f'task channel off after {1e3 * off:.0f} ms (watchdog 50 ms)' if off else
         'channel still active', over_cap=peak > fh.SAFETY_CAP_N)
    g.spin_for(0.5)
    z0 = ee.items[-1].pose.position.z
    n = len(ee.items)
    for _ in range(20):
        pub.publish(fh.bad_twist('fast'))
        g.spin_for(0.01)
    g.wait_for(lambda: len(ee.items) > n + 20, 5.0)
    moved = abs(ee.items[-1].pose.position.z - z0)
    case('emulator: 5 m/s twist (beyond the arm limits)', 0.0, 0.0,
         f'dropped, flange moved {1e3 * moved:.2f} mm', stop=moved < 1e-3)
    g.close()
    how = nodes.stop()
    CASES[-1]['dead'] += sum(v != 'exit 0' for v in how.values())


def raw_peak_after(seen, t: float) -> float:
    """The largest raw wrist force (N) published at or after wall time `t`."""
    forces = [np.linalg.norm([w.wrench.force.x, w.wrench.force.y, w.wrench.force.z])
              for w, r in zip(seen['ft/wrench'].items, seen['ft/wrench'].times) if r >= t]
    return max(forces) if forces else 0.0


def graph_cases(tmp: Path, domain: int) -> None:
    for fault in ('kill grasp_controller', 'kill task_controller',
                  'kill interaction_planner', 'kill object_model_server', 'mute wrench'):
        run_dir = tmp / fault.replace(' ', '_')
        run_dir.mkdir(parents=True)
        try:
            run = fh.run_with_fault(fault, run_dir, domain)
        except (AssertionError, TimeoutError) as err:
            case(f'graph: {fault}', None, 0.0, f'BENCH ERROR: {err}', dead=1)
            continue
        seen, t, summary = run['seen'], run['t_fault'], run['summary']
        killed = fault.split()[1] if fault.startswith('kill ') else None
        channels = {'grasp_controller': ['grasp'], 'task_controller': ['task']}.get(
            killed, ['grasp', 'task'])
        if fault == 'mute wrench':      # both controllers hold: zero twists for good
            offs = [fh.first_zero_after(seen[f'{c}/twist'], t) for c in channels]
        elif killed in ('grasp_controller', 'task_controller'):     # the watchdog
            offs = [fh.channel_off_after(seen, c, t) for c in channels]
        else:       # the orchestrator stops the graph: the controllers' last twist
            offs = [max((r for r in seen[f'{c}/twist'].times if r >= t), default=None)
                    for c in channels]
            offs = [None if o is None else o - t for o in offs]
        detected = None if any(o is None for o in offs) else 1e3 * max(offs)
        peak = raw_peak_after(seen, t)
        stopped = any(json.loads(m.data)['stopped'] for m in seen['emulator/status'].items)
        dead = sum(how != 'exit 0' for name, how in summary['shutdown'].items()
                   if name != killed)
        case(f'graph: {fault}', detected, peak,
             summary['reason'] + (' [EMULATOR SAFETY STOP]' if stopped else ''),
             over_cap=peak > fh.SAFETY_CAP_N, dead=dead)


RESPAWNS: list[dict] = []


def respawn_cases(tmp: Path, domain: int) -> None:
    from physint_ros.cli.supervisor import RESPAWNABLE
    for node in RESPAWNABLE:
        run_dir = tmp / f'respawn_{node}'
        run_dir.mkdir(parents=True)
        at_travel = fh.RESUME_KILL_AT_M if node == 'task_controller' else None
        try:
            run = fh.run_with_fault(f'kill {node}', run_dir, domain,
                                    run_args=('--respawn', node), at_travel=at_travel,
                                    delay_s=2.5)
        except (AssertionError, TimeoutError) as err:
            RESPAWNS.append({'node': node, 'resumed': False, 'over_cap': False})
            print(f'{"respawn: " + node:52s} {"-":>8s} {0.0:8.1f}  BENCH ERROR: {err}')
            continue
        summary, seen, t = run['summary'], run['seen'], run['t_fault']
        peak = raw_peak_after(seen, t)
        ok = bool(summary['success']) and run['returncode'] == 0
        RESPAWNS.append({'node': node, 'resumed': ok, 'over_cap': peak > fh.SAFETY_CAP_N,
                         'travel': summary.get('object_travel_final')})
        outcome = (f'resumed: success, handle at {summary["object_travel_final"]:.2f} rad'
                   if ok else f'NOT resumed: {summary["reason"]}')
        restarts = len(summary.get('restarts', {}).get(node, []))
        print(f'{"respawn: " + node:52s} {"-":>8s} {peak:8.1f}  {outcome[:80]} '
              f'({restarts} restart)', flush=True)


def arm_contact_case() -> None:
    from physint_ros.sim.emulator import Commands, Emulator, EmulatorConfig, TwistCommand
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / 'test' / 'faults'))
    from test_arm_contact import QUIET, shelf_over_the_elbow
    emu = Emulator.from_objects([shelf_over_the_elbow()],
                                config=EmulatorConfig(arm_contact_cap=25.0, **QUIET))
    up = np.array([0.0, 0.0, 0.08, 0.0, 0.0, 0.0])
    touch, s, peak_ft = None, None, 0.0
    for _ in range(4000):
        s = emu.step(Commands(twists={'task': TwistCommand(up, 'base', emu.t)}))
        peak_ft = max(peak_ft, float(np.linalg.norm(s.wrench_external[:3])))
        if touch is None and emu.peak_arm_contact > 0:
            touch = s.t
        if s.stopped:
            break
    detected = None if not s.stopped or touch is None else 1e3 * (s.t - touch)
    case('in process: elbow lifted into a shelf', detected, emu.peak_arm_contact,
         f'{s.stop_reason} (wrist saw {peak_ft:.1f} N)', over_cap=peak_ft > fh.SAFETY_CAP_N)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    p.add_argument('--skip-graph', action='store_true', help='no physint-run cases')
    p.add_argument('--domain-id', type=int, default=fh.DOMAIN)
    args = p.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix='fault-bench-'))
    print(f'{"fault":52s} {"det. ms":>8s} {"peak N":>8s}  outcome', flush=True)
    arm_contact_case()
    controller_cases(tmp, args.domain_id)
    emulator_cases(tmp, args.domain_id)
    if not args.skip_graph:
        graph_cases(tmp, args.domain_id)
        respawn_cases(tmp, args.domain_id)
    stops = [c['detected_ms'] for c in CASES if c['stop'] and c['detected_ms'] is not None]
    print(json.dumps({
        'cases': len(CASES),
        'undetected': sum(c['detected_ms'] is None or 'NOT' in c['outcome'] for c in CASES),
        'over_cap': int(sum(c['over_cap'] for c in CASES + RESPAWNS)),
        'dead_nodes': int(sum(c['dead'] for c in CASES)),
        'max_stop_ms': round(max(stops), 1) if stops else None,
        'respawns': len(RESPAWNS), 'resumed': sum(r['resumed'] for r in RESPAWNS)}),
        flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
