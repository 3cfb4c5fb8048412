"""What every other part stands on: errors, option names, shipped resources, voxel grids.

``errors`` (PlannerInputError names the bad input; PlanningStopped), ``options`` (the
names of the choices the CLI and the node offer, importable without numpy),
``resources`` (the shipped hands, arms and objects), ``voxels`` (the covering grids of
the object model and the reach maps). Imports nothing of the package.
"""
