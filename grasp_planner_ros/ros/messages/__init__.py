"""Grasp lists and requests as ROS messages, and back.

``conversions`` (lists to Grasp/PoseArray/JointState, select requests to obstacles),
``executable`` (postures, approach and physics as messages), ``packed`` (the flat
PackedGrasps form), ``markers`` (RViz markers), ``moveit`` (moveit_msgs/Grasp). May import
the core.
"""
