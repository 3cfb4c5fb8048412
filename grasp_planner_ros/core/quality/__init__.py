"""Judging a grasp (paper 3.6): contact filters, force closure, the ranking.

``filters`` (force direction, sharp edges), ``lp`` (the linear programs), ``stability``
(friction cones, force closure, the peak force to resist a load), ``ranking`` (the
paper's curvature quality and the robust variant). May import ``base`` and ``hand``.
"""
