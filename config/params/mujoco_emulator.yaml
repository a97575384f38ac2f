# Parameters of the mujoco_emulator node (physint_ros/nodes/mujoco_emulator.py).
#   ros2 run physint_ros mujoco_emulator --ros-args --params-file config/params/mujoco_emulator.yaml
mujoco_emulator:
  ros__parameters:
    # scene: a scenario (name in config/scenarios/ or a path) wins over the object list
    scenario: ""
    objects: [office_door]            # names in config/objects/ or paths
    object_poses: [0.0]               # 6 numbers (x y z roll pitch yaw) per object; [0.0]: the models'
    robot_base: [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]     # x y z (m) roll pitch yaw (rad) in world
    initial_joints: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]   # rad, Panda ready pose
    initial_posture: ""               # a posture of config/hands/<hand>.yaml; "": fingers straight
    hand: barrett
    finger_speed: 1.5                 # rad/s, finger servo references toward hand/command
    # physics and control: the control period must be a whole multiple of the timestep
    timestep: 0.001                   # s
    control_period: 0.002             # s (IK and commands at 500 Hz)
    real_time_factor: 1.0             # sim s per wall s; 0.5 on a slow machine; <= 0: flat out
    sim_time: false                   # true: publish /clock and stamp with simulation time
    # publish rates (Hz of simulation time), at most the control rate
    rate_joint_states: 100.0
    rate_ee_pose: 100.0
    rate_wrench: 250.0
    rate_tactile: 50.0
    rate_object_joints: 50.0
    rate_clock: 100.0
    rate_status: 2.0
    diagnostics_rate_hz: 1.0          # /diagnostics (wall clock): rates, watchdogs, safety, drops
    # twist watchdogs (s): a channel silent for longer contributes zero
    watchdog_grasp: 0.05
    watchdog_task: 0.05
    # safety: external wrench on the hand beyond these stops the arm (status says why)
    safety_force_cap: 80.0            # N
    safety_torque_cap: 12.0           # N m
    max_twist_linear: 1.7             # m/s: a faster twist command is dropped (Panda limit)
    max_twist_angular: 2.5            # rad/s: likewise
    # contact force on the arm links (link1-link7, unseen by the wrist F/T) from anything
    # else, summed over contacts, beyond which the arm stops (every scenario's normal run
    # in lockstep, and +-5 deg / 2 cm draws of four: 0 N, no arm link ever touches)
    arm_contact_cap_N: 25.0           # N
    # sensor noise (white, seeded numpy Generator)
    ft_force_noise: 0.05              # N std
    ft_torque_noise: 0.002            # N m std
    tactile_noise: 0.0                # kPa std
    seed: 0
    # fault injection (settable at run time): streams not published while named here
    fault_mute: [""]                  # e.g. [wrench]: the F/T cable pulled out
