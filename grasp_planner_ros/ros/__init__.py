"""Thin ROS 2 layer over the planner core: node, message conversions, MCAP recording."""
