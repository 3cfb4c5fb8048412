"""ROS-free grasp planner core: never imports rclpy."""
