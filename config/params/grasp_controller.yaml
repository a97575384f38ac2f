# Parameters of the grasp_controller node (physint_ros/nodes/grasp_controller.py).
#   ros2 run physint_ros grasp_controller --ros-args --params-file config/params/grasp_controller.yaml
# The core's gains keep their defaults (physint_ros/core/control/grasp_controller.py and
# core/estimation/grasp_link.py DEFAULTS); override one with `grasp.<key>` or
# `estimator.<key>`, e.g. `grasp.gain: 2.0` (applies from the next plan).
grasp_controller:
  ros__parameters:
    rate_hz: 500.0                # control rate (Hz)
    control_trigger: timer        # timer: every 1/rate_hz (as lockstep); wrench: on each sample
    sensor_set: ft_tactile        # ft | ft_tactile
    hands_dir: ""                 # folder of hand configs ("": config/hands), as the planner's
    hand: barrett                 # F/T compensation before a plan names the hand
    ft_cutoff_hz: 30.0            # low-pass of ft/wrench_compensated (Hz)
    tare_samples: 50
    tare_on_plan: true            # tare again when a new plan arrives (hand free)
    wrench_timeout_s: 0.05        # stale after (s): the core gets None, holds still
    pose_timeout_s: 0.05          # ee_pose stale after (s): zero twist
    tactile_timeout_s: 0.1
    object_pose_timeout_s: 1.0    # believed object pose stale after (s): zero twist
    status_timeout_s: 1.0         # task/status stale after (s) while interacting: zero twist
    input_loss_timeout_s: 1.0     # a required input stale this long fails the plan, naming it
    status_rate_hz: 10.0          # grasp/status republish rate; phase changes at once
    hand_command_rate_hz: 10.0    # hand/command republish rate; changes at once
    estimate_rate_hz: 100.0       # grasp_link and grasp_link/estimate rate (the lock at once)
    robot_base: [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]   # the reach follows the plan's reach_path
    diagnostics_rate_hz: 1.0      # /diagnostics rate (Hz): control rate, inputs, drops, link
