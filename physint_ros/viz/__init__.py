"""Visualisation and diagnostics as plain data (no rclpy): the nodes turn these records
into visualization_msgs / diagnostic_msgs, the snapshot CLI into MuJoCo scene geoms."""
