"""The ROS-free grasp planner: the paper's offline pipeline and its online selection.

Subpackages, bottom up (each imports only those before it that its docstring names; test/
test_lint.py checks it): ``base`` (errors, options, resource paths, voxel grids),
``lists`` (the grasp-list format and the caches), ``hand`` (URDF to kinematic hand
model), ``objects`` (mesh to sampled surface), ``quality`` (contact filters, force
closure, ranking), ``physics`` (MuJoCo validation), ``search`` (grasp frames, finger
workspaces, the contact search and the planner), ``selection`` (the online choice in a
scene, with an arm) and ``pictures`` (renders and glTF). Nothing here imports rclpy.
"""
