<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>grasp_planner_ros</name>
  <version>0.1.0</version>
  <description>Computes, caches and serves dense, quality-ranked grasp lists for
    multi-fingered hands (Saut and Sidobre 2012).</description>
  <maintainer email="grasp-planner@example.com">grasp_planner_ros developers</maintainer>
  <license>Apache-2.0</license>

  <!-- the compiled candidate loop (contact_search/placer.cpp, built by setup.py) -->
  <build_depend>pinocchio</build_depend>
  <build_depend>eigen</build_depend>
  <build_depend>eigenpy</build_depend>

  <!-- ROS packages the node imports or starts -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>grasp_planner_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>shape_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosidl_parser</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <!-- planner libraries with rosdep keys (ROS packages or distribution Python packages) -->
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>xacro</exec_depend>
  <exec_depend>example-robot-data</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-rtree</exec_depend>
  <exec_depend>python3-networkx</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <!-- No rosdep key: install with pip (requirements-core.txt lists them with versions):
       trimesh, python-fcl, highspy, threadpoolctl, mcap, mcap-ros2-support, pycollada, mujoco, coacd, ray,
       pypcd4.
       `make setup` (or `pip install -r requirements-core.txt`) installs them. -->

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <!-- rosbags (pip): the third-party bag reader the recording tests read with -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
