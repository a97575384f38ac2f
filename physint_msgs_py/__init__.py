"""physint message layer: typed, versioned records with strict JSON (de)serialisation
(`records`), and converters between numpy / pinocchio types and standard ROS messages
(`convert`, which imports message classes only, never rclpy).

Structured records travel as JSON in std_msgs/String so `ros2 topic echo` shows them.
"""
from physint_msgs_py.records import (Frame, GraspLinkEstimate, ObjectModels,
                                     PhysicalInteractionTask, TaskCancel, TaskRequest,
                                     TaskStatus)
from physint_msgs_py.strict import RecordError

__all__ = ['Frame', 'GraspLinkEstimate', 'ObjectModels', 'PhysicalInteractionTask',
           'RecordError', 'TaskCancel', 'TaskRequest', 'TaskStatus']
