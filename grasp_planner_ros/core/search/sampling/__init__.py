"""Grasp frames (paper 3.4): where the palm goes, and the frames run over processes.

``so3_grid`` (the incremental SO(3) grid), ``frames`` (positions in the object's box
times that grid, hand frames of the grasp centre), ``frame_workers`` (the planner's
frames over forked processes, in frame order). May import the search's ``results``.
"""
