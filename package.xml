<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>physint_ros</name>
  <version>0.1.0</version>
  <description>
    Planning and compliant execution of physical interaction with articulated objects
    (door handles, drawers, sliding doors, buttons, knobs, sliders, books, pick and place):
    task-oriented hand preshapes, task frame formalism, online grasp-link estimation from
    F/T and tactile feedback, and a MuJoCo emulation of the hardware.
  </description>
  <maintainer email="dev@physint.invalid">physint developers</maintainer>
  <license>Apache-2.0</license>

  <!-- Every module the code imports has a dependency here (test/test_package_deps.py maps
       each third-party top-level import to its key). -->
  <!-- ROS client library, interfaces and the ament index -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- kinematics and collision (pinocchio with its coal collision library) -->
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>coal</exec_depend>
  <!-- Python libraries with system packages -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-trimesh</exec_depend>
  <!-- MuJoCo from pip (the usual pip rosdep key; on Noble run rosdep with
       PIP_BREAK_SYSTEM_PACKAGES=1) -->
  <exec_depend>python3-mujoco-pip</exec_depend>
  <!-- pip-only, no rosdep key (requirements.txt installs them): mcap-ros2-support (module
       mcap_ros2: physint-run/bench recording), ray (physint-bench cluster runs) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
