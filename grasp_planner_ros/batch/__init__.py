"""Grasp lists for a whole catalogue of hands and objects, on Ray (``grasp-planner batch``)."""
