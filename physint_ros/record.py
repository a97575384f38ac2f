"""MCAP recording of every topic of the graph (physint-run --record), readable by
Foxglove and by `ros2 bag` with the MCAP storage plugin.

Messages are taken serialized (rclpy `raw=True` subscriptions: the CDR bytes with their
encapsulation header, exactly what rosbag2 stores) and written through mcap-ros2-support's
Writer, whose schemas are the full `ros2msg` definitions built from the installed `.msg`
files (physint_ros.introspection.full_msgdef). New topics are picked up while recording;
each subscription's QoS is adapted to its publishers (latched topics are received with
their history), as rosbag2 does.
"""
from __future__ import annotations

from pathlib import Path
import time

from mcap_ros2.writer import Writer as McapRos2Writer

from physint_ros.introspection import adapted_qos, full_msgdef, get_message


class _Writer(McapRos2Writer):
    """mcap-ros2-support's writer plus already-serialized messages (no decode/encode)."""

    def write_serialized(self, topic: str, schema, data: bytes, log_time: int,
                         sequence: int) -> None:
        channel_id = self._channel_ids.get(topic)
        if channel_id is None:
            channel_id = self._writer.register_channel(topic=topic, message_encoding='cdr',
                                                       schema_id=schema.id)
            self._channel_ids[topic] = channel_id
        self._writer.add_message(channel_id=channel_id, log_time=log_time,
                                 publish_time=log_time, sequence=sequence, data=data)


class Recorder:
    """Subscribe to every topic (`exclude` names left out) and write an MCAP file.

    Call `discover()` now and then (the orchestrator does every 0.5 s) to pick up new
    topics; `close()` finishes the file. The node is passed in (its executor spins).
    """

    def __init__(self, node, path: str | Path, exclude: tuple[str, ...] = ()):
        self.node = node
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, 'wb')
        self._writer = _Writer(self._file)
        self._writer.add_metadata('physint', {'recorder': 'physint-run',
                                              'started_ns': str(time.time_ns())})
        self._schemas: dict[str, object] = {}
        self._subs: dict[str, object] = {}
        self._seq: dict[str, int] = {}
        self.exclude = set(exclude)
        self.counts: dict[str, int] = {}
        self.skipped: dict[str, str] = {}
        self._closed = False

    def discover(self) -> None:
        if self._closed:
            return
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self._subs or topic in self.skipped or topic in self.exclude or \
                    not types:
                continue
            if not self.node.get_publishers_info_by_topic(topic):
                continue
            type_name = types[0]
            try:
                msg_class = get_message(type_name)
                schema = self._schemas.get(type_name)
                if schema is None:
                    schema = self._writer.register_msgdef(type_name, full_msgdef(type_name))
                    self._schemas[type_name] = schema
            except (ValueError, FileNotFoundError) as err:
                self.skipped[topic] = str(err)
                self.node.get_logger().warning(f'not recording {topic}: {err}')
                continue
            self._seq[topic] = 0
            self.counts[topic] = 0
            self._subs[topic] = self.node.create_subscription(
                msg_class, topic, lambda data, t=topic, s=schema: self._on_message(t, s, data),
                adapted_qos(self.node, topic, depth=100), raw=True)

    def _on_message(self, topic: str, schema, data: bytes) -> None:
        if self._closed:
            return
        seq = self._seq[topic] = self._seq[topic] + 1
        self._writer.write_serialized(topic, schema, bytes(data), time.time_ns(), seq)
        self.counts[topic] += 1

    def close(self) -> dict[str, int]:
        """Stop recording and finish the file; returns the message count per topic."""
        if not self._closed:
            self._closed = True
            for sub in self._subs.values():
                self.node.destroy_subscription(sub)
            self._writer.finish()
            self._file.close()
        return dict(self.counts)
