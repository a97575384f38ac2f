"""physint-plan: plan a physical interaction task and print it as JSON (DESIGN.md, CLI).

    physint-plan MODEL.yaml PART ACTION [--direction X,Y,Z] [--sense +|-] [--sense-unknown]
                 [--hand ideal|barrett|parallel_jaw] [--task-frame grasp_frame|joint_axis]
                 [--planner full|barrett4]

MODEL is a path or a name in config/objects/. The output is the PhysicalInteractionTask
record (`to_dict()`), frames in the object frame O. Bad input: exit status 2 and one line
`physint-plan: error: ...` on stderr.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Sequence

from physint_msgs_py.records import HANDS, TASK_FRAME_PLACEMENTS, TaskRequest
from physint_ros.core.object_model import load_object_model
from physint_ros.core.planner import plan, PLANNERS
from physint_ros.resources import resolve_named

PROG = 'physint-plan'


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, no usage block
        raise _UsageError(message)


def _direction(text: str) -> list[float]:
    parts = text.split(',')
    try:
        values = [float(v) for v in parts]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f'expected three numbers X,Y,Z, got {text!r}')
    if math.sqrt(sum(v * v for v in values)) < 1e-9:
        raise argparse.ArgumentTypeError(f'must be a non-zero vector, got {text!r}')
    return values


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog=PROG, description='Plan a physical interaction task (001 §5) and '
                                            'print it as JSON (frames in the object frame).')
    parser.add_argument('model', help='object model: a YAML path or a name in config/objects/')
    parser.add_argument('part', help='the part to act on')
    parser.add_argument('action', help='object action (001 Table 1): turn, push, move, lift')
    parser.add_argument('--direction', type=_direction, metavar='X,Y,Z',
                        help='task direction in the object frame (the sense is then known)')
    parser.add_argument('--sense', choices=('+', '-'),
                        help="sense of the coordinate of the part's (or its ancestor's) joint")
    parser.add_argument('--sense-unknown', action='store_true',
                        help='keep only the axis of the task direction')
    parser.add_argument('--hand', choices=HANDS, default='barrett')
    parser.add_argument('--task-frame', choices=TASK_FRAME_PLACEMENTS, default='grasp_frame')
    parser.add_argument('--planner', choices=PLANNERS, default='full',
                        help='full (001 §5) or barrett4 (000 §IV-B)')
    return parser


def _join_negative_direction(argv: list[str]) -> list[str]:
    """`--direction -1,0,0` would read as an option; rewrite it as `--direction=-1,0,0`."""
    out, i = [], 0
    while i < len(argv):
        if argv[i] == '--direction' and i + 1 < len(argv) and argv[i + 1].startswith('-') \
                and len(argv[i + 1]) > 1 and (argv[i + 1][1].isdigit() or argv[i + 1][1] == '.'):
            out.append(f'--direction={argv[i + 1]}')
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = build_parser().parse_args(_join_negative_direction(argv))
        path = resolve_named('objects', args.model)
        model = load_object_model(path)
        request = TaskRequest(object=model.name, part=args.part, action=args.action,
                              direction=args.direction, sense=args.sense,
                              sense_unknown=args.sense_unknown, hand=args.hand,
                              task_frame=args.task_frame)
        record = plan(model, request, planner=args.planner)
    except (_UsageError, ValueError, OSError) as err:
        message = ' '.join(str(err).split())
        print(f'{PROG}: error: {message}', file=sys.stderr)
        return 2
    print(json.dumps(record.to_dict(), indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
