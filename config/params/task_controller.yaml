# Parameters of the task_controller node (physint_ros/nodes/task_controller.py).
#   ros2 run physint_ros task_controller --ros-args --params-file config/params/task_controller.yaml
# The core's gains keep their defaults (physint_ros/core/control/task_controller.py
# DEFAULTS); override one with `task.<key>`, e.g. `task.lateral_gain: 0.006`.
task_controller:
  ros__parameters:
    rate_hz: 500.0                # control rate (Hz)
    control_trigger: timer        # timer: every 1/rate_hz (as lockstep); wrench: on each sample
    wrench_timeout_s: 0.05        # stale after (s): the core gets None, holds still
    pose_timeout_s: 0.05          # ee_pose stale after (s): zero twist
    grasp_link_timeout_s: 0.1
    grasp_status_timeout_s: 1.0   # grasp/status stale after (s): zero twist
    input_loss_timeout_s: 1.0     # a required input stale this long fails the plan, naming it
    status_rate_hz: 10.0          # task/status republish rate; phase changes at once
    hands_dir: ""                 # folder of hand configs ("": config/hands), as the planner's
    hand: barrett                 # F/T sensor pose when the plan's hand is `ideal`
    diagnostics_rate_hz: 1.0      # /diagnostics rate (Hz): control rate, inputs, drops, link
    markers_rate_hz: 10.0         # physint/markers: live hand frame and force arrows (Hz)
    force_marker_scale: 0.01      # force arrow length per newton (m/N)
