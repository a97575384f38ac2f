"""One thin rclpy node per executable: parameters, QoS, conversions; no math."""
