"""grasp_planner_ros: dense, quality-ranked grasp lists for multi-fingered hands.

``grasp_planner_ros.core`` is the ROS-free planner (Saut & Sidobre 2012);
``grasp_planner_ros.ros`` is the thin rclpy layer on top of it.
"""

__version__ = '0.1.0'
