# Parameters of the object_model_server node (physint_ros/nodes/object_model_server.py).
#   ros2 run physint_ros object_model_server --ros-args --params-file config/params/object_model_server.yaml
object_model_server:
  ros__parameters:
    scenario: ""                  # scenario name (config/scenarios) or path; wins over objects
    objects: [office_door]        # object model names (config/objects) or paths
    poses: [0.0]                  # 6 numbers (x y z roll pitch yaw) per object; [0.0]: the models'
    rotation_error_deg: -1.0      # believed-pose rotation error bound (deg); < 0: the scenario's
    translation_error_m: -1.0     # believed-pose translation error bound (m); < 0: the scenario's
    seed: -1                      # seed of the error draw; < 0: the scenario's (0 without one)
    exact_error: false            # true: exactly the bounds (random axis, direction)
    pose_rate_hz: 10.0            # objects/<name>/pose rate (Hz)
    frame_id: world
