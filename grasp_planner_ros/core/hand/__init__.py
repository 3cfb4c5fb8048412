"""The hand model (paper 3.2): URDF and hand description to fingers and their kinematics.

``urdf_source`` (xacro, package:// URIs, the cut at the root link), ``urdf`` (joints,
links, collision shapes), ``description`` (the hand description YAML), ``finger``
(one finger's joints, limits and tip), ``fingertip`` (the tip sphere fitted to the real
pad geometry), ``closing_signs`` (which way each joint closes), ``model`` (HandModel:
pinocchio kinematics, mimic joints, IK), ``kinematics`` (the same forward kinematics
batched in numpy), ``postures`` (pre-grasp and squeeze postures), ``report`` (what was
understood of a hand). May import ``base``.
"""
