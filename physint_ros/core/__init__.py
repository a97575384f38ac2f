"""Pure-Python core: no rclpy and no MuJoCo import anywhere below this package."""
