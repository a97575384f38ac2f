"""physint_ros.viz records as ROS messages: MarkerSpec -> visualization_msgs/Marker(Array),
Status -> diagnostic_msgs/DiagnosticStatus(Array), and the publishers of both topics.

`physint/markers` (MarkerArray, frame `world`): latched (transient local, reliable,
depth 1), the same profile for every publisher of the topic (the planner and the task
controller) so one subscription hears them all. `/diagnostics` (DiagnosticArray): the
standard absolute topic, reliable, a short queue.
"""
from __future__ import annotations

from typing import Iterable

from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from physint_ros.nodes.common import QOS_LATCHED, topic
from physint_ros.viz.diagnostics import Status
from physint_ros.viz.markers import ARROW, CUBE, DELETE, MarkerSpec

MARKERS_TOPIC = 'markers'
DIAGNOSTICS_TOPIC = '/diagnostics'
QOS_MARKERS = QOS_LATCHED
QOS_DIAGNOSTICS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)
_KIND = {CUBE: Marker.CUBE, ARROW: Marker.ARROW}


def marker_msg(spec: MarkerSpec, stamp: Time) -> Marker:
    msg = Marker()
    msg.header.frame_id = spec.frame_id
    msg.header.stamp = stamp
    msg.ns, msg.id = spec.ns, int(spec.id)
    if spec.kind == DELETE:
        msg.action = Marker.DELETE
        return msg
    msg.type, msg.action = _KIND[spec.kind], Marker.ADD
    p, q = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z = spec.position
    q.x, q.y, q.z, q.w = spec.orientation
    msg.scale.x, msg.scale.y, msg.scale.z = spec.scale
    msg.color = ColorRGBA(r=spec.color[0], g=spec.color[1], b=spec.color[2], a=spec.color[3])
    msg.points = [Point(x=v[0], y=v[1], z=v[2]) for v in spec.points]
    msg.lifetime = Duration()            # forever: replaced by (ns, id)
    msg.frame_locked = False
    return msg


def marker_array_msg(specs: Iterable[MarkerSpec], stamp: Time) -> MarkerArray:
    return MarkerArray(markers=[marker_msg(s, stamp) for s in specs])


def diagnostic_array_msg(statuses: Iterable[Status], stamp: Time) -> DiagnosticArray:
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    msg.status = [DiagnosticStatus(level=bytes([s.level]), name=s.name, message=s.message,
                                   hardware_id=s.hardware_id,
                                   values=[KeyValue(key=k, value=v) for k, v in s.values.items()])
                  for s in statuses]
    return msg


def marker_publisher(node: Node):
    return node.create_publisher(MarkerArray, topic(MARKERS_TOPIC), QOS_MARKERS)


def diagnostics_publisher(node: Node):
    return node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, QOS_DIAGNOSTICS)
