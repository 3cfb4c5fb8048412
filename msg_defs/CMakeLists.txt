cmake_minimum_required(VERSION 3.16)
project(grasp_planner_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter Development)

# Trap 1 of shared/ROS_TOOLCHAIN.md: the PyPI wheels export include directories from the
# machine they were built on (/opt/python/...). Replace them with this Python's headers.
# On a regular ROS install no such entries exist and this loop changes nothing.
set(_dep_packages builtin_interfaces std_msgs geometry_msgs sensor_msgs shape_msgs
  trajectory_msgs service_msgs action_msgs unique_identifier_msgs)
foreach(_pkg ${_dep_packages})
  find_package(${_pkg} REQUIRED)
  set(_target ${_pkg}::${_pkg}__rosidl_generator_py)
  if(TARGET ${_target})
    get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
    if(_dirs)
      list(FILTER _dirs EXCLUDE REGEX "^/opt/python")
      list(APPEND _dirs ${Python3_INCLUDE_DIRS})
      set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_dirs}")
    endif()
  endif()
endforeach()

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Contact.msg"
  "msg/Grasp.msg"
  "msg/GraspListInfo.msg"
  "msg/GripperTranslation.msg"
  "msg/PackedGrasps.msg"
  "msg/PhysicsResult.msg"
  "msg/RecordedAnswer.msg"
  "srv/GetGrasps.srv"
  "srv/SelectGrasps.srv"
  "action/ComputeGrasps.action"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs sensor_msgs shape_msgs trajectory_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
