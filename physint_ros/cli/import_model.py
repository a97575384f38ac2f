"""physint-import: an articulated object from URDF or MJCF as a box-tree model (DESIGN.md,
Running it; physint_ros.importers).

    physint-import FILE.urdf|FILE.xml [-o MODEL.yaml] [--name NAME]

Prints the model's YAML (the config/objects/*.yaml format) or writes it to MODEL.yaml.
The output is validated by the same loader as a hand-written model before it is
printed or written. Bad input: exit status 2 and one line `physint-import: error: ...`
on stderr (naming the file and the element).
"""
from __future__ import annotations

import argparse
from pathlib import Path
import sys
from typing import Sequence

from physint_ros.core.object_model import object_model_from_dict
from physint_ros.importers import import_model_dict, model_yaml

PROG = 'physint-import'


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, no usage block
        raise _UsageError(message)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog=PROG, description='Convert a URDF or MJCF articulated object into '
                     'a box-tree object model (YAML).')
    parser.add_argument('file', help='a .urdf or MJCF .xml file')
    parser.add_argument('-o', '--output', help='write the YAML here instead of printing it')
    parser.add_argument('--name', help='object name (default: the URDF robot name or the '
                        'MJCF model attribute, else the file name)')
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = build_parser().parse_args(argv)
        data = import_model_dict(args.file, args.name)
        object_model_from_dict(data, args.file)          # validate before writing
        text = model_yaml(data, Path(args.file).name)
        if args.output:
            Path(args.output).write_text(text)
    except (_UsageError, ValueError, OSError) as err:
        message = ' '.join(str(err).split())
        print(f'{PROG}: error: {message}', file=sys.stderr)
        return 2
    if not args.output:
        sys.stdout.write(text)
    return 0


if __name__ == '__main__':
    sys.exit(main())
