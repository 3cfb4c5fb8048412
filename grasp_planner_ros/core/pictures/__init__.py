"""Grasps as pictures: PNG renders, glTF export, and the geometry both draw.

``scene`` (a grasp as placed shapes, contact dots and friction cones), ``render`` (PNGs
of grasps, curvature and workspaces). May import ``base``, ``lists``, ``hand``,
``objects`` and ``search`` (the workspaces it draws).
"""
