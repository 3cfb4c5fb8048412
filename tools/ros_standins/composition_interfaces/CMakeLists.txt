# Stand-in for ROS 2's composition_interfaces (ros2/rcl_interfaces), which launch_ros
# imports and which neither the PyPI wheels nor ../shared/ros_sources carry. Built only
# by tools/install_ros_tools.sh for the tests; a full ROS 2 install has the real one.
cmake_minimum_required(VERSION 3.16)
project(composition_interfaces)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(rcl_interfaces REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME} "srv/ListNodes.srv" "srv/LoadNode.srv"
  "srv/UnloadNode.srv" DEPENDENCIES rcl_interfaces)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
