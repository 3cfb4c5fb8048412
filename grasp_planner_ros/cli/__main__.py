"""``python -m grasp_planner_ros.cli``: the same as the ``grasp-planner`` command."""
from . import run

run()
