#!/usr/bin/env bash
# Install the real ROS 2 tools from upstream sources into a venv (the test set-up):
#   tools/install_ros_tools.sh SOURCES VENV
# SOURCES is ../shared/ros_sources (git archive tarballs, see its README): ros2cli's
# verbs, launch, launch_ros and rosidl_runtime_py by pip (pure Python), then moveit_msgs
# with octomap_msgs and object_recognition_msgs, and composition_interfaces (which
# launch_ros imports), by colcon into the venv prefix, their CMakeLists unedited
# (wheel_includes.cmake mends the wheels' include path), and sensor_msgs_py (PointCloud2
# <-> numpy, the reference the cloud conversion is tested against) by pip. A user with a
# full ROS 2 install has all of these already.
set -euo pipefail
here=$(dirname "$(realpath "$0")")
src=$(realpath "$1")
venv=$(realpath "$2")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for t in ros2cli-jazzy launch-jazzy launch_ros-jazzy rosidl_runtime_py-jazzy \
         moveit_msgs-ros2 octomap_msgs-ros2 object_recognition_msgs-ros2 \
         composition_interfaces-jazzy sensor_msgs_py-jazzy; do
  mkdir -p "$work/$t"
  tar xzf "$src/$t.tar.gz" -C "$work/$t"
done
"$venv/bin/python" -m pip install --quiet -r "$here/../requirements-tools.txt"
cli="$work/ros2cli-jazzy/ros2cli"
"$venv/bin/python" -m pip install --quiet --no-deps --no-build-isolation \
  "$work/rosidl_runtime_py-jazzy/rosidl_runtime_py" \
  "$cli/ros2cli" "$cli/ros2topic" "$cli/ros2service" "$cli/ros2node" "$cli/ros2param" \
  "$cli/ros2action" "$cli/ros2interface" "$cli/ros2lifecycle" "$cli/ros2pkg" "$cli/ros2run" \
  "$work/launch-jazzy/launch/launch" "$work/launch-jazzy/launch/launch_xml" \
  "$work/launch-jazzy/launch/launch_yaml" \
  "$work/launch_ros-jazzy/launch_ros/launch_ros" "$work/launch_ros-jazzy/launch_ros/ros2launch" \
  "$work/sensor_msgs_py-jazzy/sensor_msgs_py"
AMENT_PREFIX_PATH="$venv" CMAKE_PREFIX_PATH="$venv" PATH="$venv/bin:$PATH" \
  MAKEFLAGS=-j2 "$venv/bin/colcon" --log-base "$work/log" build --merge-install \
  --base-paths "$work/octomap_msgs-ros2" "$work/object_recognition_msgs-ros2" \
  "$work/moveit_msgs-ros2" "$work/composition_interfaces-jazzy" \
  --install-base "$venv" --build-base "$work/build" \
  --event-handlers console_direct- \
  --cmake-args -DPython3_EXECUTABLE="$venv/bin/python" -DBUILD_TESTING=OFF \
  "-DCMAKE_PROJECT_INCLUDE=$src/wheel_includes.cmake"
