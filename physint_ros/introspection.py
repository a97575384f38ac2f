"""Message introspection without rosidl_runtime_py (not in the PyPI wheels): message
classes by type name, messages as plain data / YAML, and full `ros2msg` definitions
(the text rosbag2 stores as an MCAP schema) from the installed `.msg` files.

No node, no graph: physint-topic and the MCAP recorder pass their node in themselves.
"""
from __future__ import annotations

import array
import importlib
import os
from pathlib import Path
import re
import sys
from typing import Any

import numpy as np
import yaml

MSGDEF_SEPARATOR = '=' * 80
PRIMITIVES = {'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16',
              'uint16', 'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'}


def get_message(type_name: str) -> type:
    """The Python class of `pkg/msg/Type` (or `pkg/Type`); ValueError when unknown."""
    parts = type_name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ValueError(f'expected a message type "pkg/msg/Type", got {type_name!r}')
    pkg, kind, name = parts
    try:
        module = importlib.import_module(f'{pkg}.{kind}')
        return getattr(module, name)
    except (ImportError, AttributeError):
        raise ValueError(f'message type {type_name!r} is not installed') from None


def message_to_data(msg: Any) -> Any:
    """A message as nested dicts / lists / numbers / strings, fields in definition order
    (what `ros2 topic echo` prints)."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return {name: message_to_data(getattr(msg, name))
                for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)):
        return [message_to_data(v) for v in msg]
    if isinstance(msg, (array.array, np.ndarray)):
        return [v.item() if hasattr(v, 'item') else v for v in msg]
    if isinstance(msg, bytes):
        return list(msg)
    if isinstance(msg, np.generic):
        return msg.item()
    return msg


class _OrderedDumper(yaml.SafeDumper):
    pass


def _represent_list(dumper, data):
    flow = all(not isinstance(v, (dict, list)) for v in data)
    return dumper.represent_sequence('tag:yaml.org,2002:seq', data, flow_style=flow)


_OrderedDumper.add_representer(list, _represent_list)


def message_to_yaml(msg: Any) -> str:
    """YAML text of a message, fields in definition order, arrays of numbers inline."""
    return yaml.dump(message_to_data(msg), Dumper=_OrderedDumper, sort_keys=False,
                     default_flow_style=False, allow_unicode=True, width=100)


# --- message definitions ------------------------------------------------------------------
def share_dirs() -> list[Path]:
    """Where installed interface packages keep `<pkg>/msg/*.msg`: the ament prefixes,
    $VIRTUAL_ENV and this interpreter's prefix (the PyPI wheels install under
    <venv>/share/<pkg>/msg)."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    if os.environ.get('VIRTUAL_ENV'):
        prefixes.append(os.environ['VIRTUAL_ENV'])
    prefixes.append(sys.prefix)
    out = []
    for prefix in prefixes:
        share = Path(prefix) / 'share'
        if share.is_dir() and share not in out:
            out.append(share)
    return out


def msg_file(type_name: str) -> Path:
    """The `.msg` file of `pkg/msg/Type`; FileNotFoundError naming where it looked."""
    pkg, _, name = _split(type_name)
    tried = []
    for share in share_dirs():
        path = share / pkg / 'msg' / f'{name}.msg'
        tried.append(str(path))
        if path.is_file():
            return path
    raise FileNotFoundError(f'no definition of {type_name} (looked at: {", ".join(tried)})')


def _split(type_name: str) -> tuple[str, str, str]:
    parts = type_name.split('/')
    if len(parts) == 2:
        return parts[0], 'msg', parts[1]
    if len(parts) == 3:
        return parts[0], parts[1], parts[2]
    raise ValueError(f'expected "pkg/msg/Type", got {type_name!r}')


def field_types(text: str, package: str) -> list[str]:
    """The non-primitive field types of a `.msg` text, as `pkg/msg/Type`, in order."""
    out = []
    for line in text.splitlines():
        tokens = line.split('#', 1)[0].split()
        if len(tokens) < 2:
            continue
        base = re.sub(r'(\[[^\]]*\])$', '', tokens[0])   # Type[], Type[3], Type[<=3]
        base = re.sub(r'<=\d+$', '', base)                 # string<=10
        if base in PRIMITIVES or base in ('time', 'duration'):
            continue
        if base == 'Header':
            dep = 'std_msgs/msg/Header'
        elif '/' in base:
            pkg, _, name = base.rpartition('/')
            dep = f'{pkg.split("/")[0]}/msg/{name}'
        else:
            dep = f'{package}/msg/{base}'
        if dep not in out:
            out.append(dep)
    return out


def full_msgdef(type_name: str) -> str:
    """The complete `ros2msg` definition of a message type, as rosbag2 writes it in MCAP
    schemas: the type's own `.msg` text, then every dependency (depth first, each once)
    after a line of 80 '=' and a line `MSG: pkg/msg/Type`."""
    pkg, kind, name = _split(type_name)
    root = f'{pkg}/{kind}/{name}'
    texts: dict[str, str] = {}
    order: list[str] = []

    def visit(t: str) -> None:
        if t in texts:
            return
        text = msg_file(t).read_text()
        texts[t] = text
        if t != root:
            order.append(t)
        for dep in field_types(text, t.split('/')[0]):
            visit(dep)

    visit(root)
    out = texts[root].rstrip('\n')
    for dep in order:
        out += f'\n{MSGDEF_SEPARATOR}\nMSG: {dep}\n{texts[dep].rstrip(chr(10))}'
    return out + '\n'


# --- graph helpers (the node is passed in) ---------------------------------------------------
def topic_type(node, topic: str) -> str | None:
    """The (first) type of `topic` in the graph now, or None."""
    for name, types in node.get_topic_names_and_types():
        if name == topic and types:
            return types[0]
    return None


def adapted_qos(node, topic: str, depth: int = 10):
    """A subscription QoS that matches every current publisher of `topic` and receives
    latched history when all of them are transient local (as rosbag2 adapts its QoS)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    infos = node.get_publishers_info_by_topic(topic)
    reliable = bool(infos) and all(
        i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
    latched = bool(infos) and all(
        i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class RateStats:
    """Receive-rate statistics over a sliding window of arrival times (s), as
    `ros2 topic hz` reports them: average rate, min / max / std of the intervals."""

    def __init__(self, window: int = 10000):
        if window < 2:
            raise ValueError(f'RateStats: window must be >= 2, got {window}')
        self.window = window
        self._times: list[float] = []
        self.count = 0

    def add(self, t: float) -> None:
        self._times.append(t)
        self.count += 1
        if len(self._times) > self.window + 1:
            del self._times[:len(self._times) - self.window - 1]

    def stats(self) -> dict | None:
        """{'rate_hz', 'min_s', 'max_s', 'std_s', 'window'} or None before 2 arrivals."""
        if len(self._times) < 2:
            return None
        dt = np.diff(np.asarray(self._times))
        mean = float(dt.mean())
        return {'rate_hz': 1.0 / mean if mean > 0 else float('inf'),
                'min_s': float(dt.min()), 'max_s': float(dt.max()),
                'std_s': float(dt.std()), 'window': int(dt.size)}
