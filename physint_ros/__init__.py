"""physint: task-oriented grasping and compliant physical interaction for ROS 2 Jazzy.

Layers (each importable without the one above it):
  physint_ros.core  pure Python + numpy + pinocchio (no rclpy, no MuJoCo)
  physint_ros.sim   MuJoCo emulation of the arm, hand, sensors and objects
  physint_ros.nodes thin rclpy nodes, one per executable
"""

# Registers URDF (.urdf) and MJCF (.xml) object models with core.object_model's loader
# (MuJoCo is imported only when such a file is converted).
from physint_ros import importers  # noqa: E402,F401
