"""Start the grasp planner node with a params file, in a namespace.

    ros2 launch grasp_planner_ros grasp_planner.launch.py \
        params_file:=/path/to/params.yaml namespace:=left_hand lifecycle:=false

The params file is keyed ``/**:`` (as config/default.yaml), so it applies under any
namespace and node name. ``lifecycle:=true`` starts the managed variant, which waits
unconfigured for a lifecycle manager (configure, then activate).
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode, Node


def generate_launch_description() -> LaunchDescription:
    """Return the launch description: arguments, then the node (plain or lifecycle)."""
    default_params = os.path.join(get_package_share_directory('grasp_planner_ros'), 'config',
                                  'default.yaml')
    params = LaunchConfiguration('params_file')
    namespace = LaunchConfiguration('namespace')
    lifecycle = LaunchConfiguration('lifecycle')
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=default_params,
                              description='node parameters (YAML keyed /**:)'),
        DeclareLaunchArgument('namespace', default_value='',
                              description='namespace of the node, e.g. left_hand'),
        DeclareLaunchArgument('lifecycle', default_value='false',
                              description='start the lifecycle (managed) node'),
        Node(package='grasp_planner_ros', executable='grasp_planner_node',
             name='grasp_planner', namespace=namespace, parameters=[params],
             output='screen', emulate_tty=True, condition=UnlessCondition(lifecycle)),
        LifecycleNode(package='grasp_planner_ros', executable='grasp_planner_lifecycle_node',
                      name='grasp_planner', namespace=namespace, parameters=[params],
                      output='screen', emulate_tty=True, condition=IfCondition(lifecycle)),
    ])
