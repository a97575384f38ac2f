# Parameters of the interaction_planner node (physint_ros/nodes/interaction_planner.py).
#   ros2 run physint_ros interaction_planner --ros-args --params-file config/params/interaction_planner.yaml
interaction_planner:
  ros__parameters:
    planner: full                 # full (001 §5.4) or barrett4 (000 §IV-B)
    hands_dir: ""                 # folder of hand configs; "": config/hands
    force_cap_N: 15.0             # cap on the force along the task direction (000 §VI)
    linear_speed: 0.03            # m/s, v* along a translational task DOF
    angular_speed: 0.3            # rad/s, v* about a rotational task DOF
    pregrasp_offset_m: 0.10       # pre-grasp back along the approach (000 §V-A)
    robot_base: [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]   # world pose of the arm base (m, rad)
    robot_joints: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]   # where the reach starts
    check_feasibility: true       # IK, joint margins, arm clearance over the whole task
    markers_rate_hz: 1.0          # physint/markers republish rate (Hz); 0: only on change
