"""What a grasp list is made of, for its cache key: plan_key and the rules it follows.

The key of a computation holds every input file, the parameters and the rules of the
search that change a list (the support tables' clearance, a sweeping thumb's every
closing grasp, the physics replay's revision), so that a list changes key when the
search that made it changes. The planner (planner.py) follows the same rules from here.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Collection
from pathlib import Path

from ..base.options import PICK_REVISION, REPLAY_REVISION, SQUEEZE_FORCE
from ..hand.model import HandModel
from ..lists.cache import cache_key
from ..objects.model import FACING_DEG
from ..quality.ranking import LIFT_TOP
from .params import PlannerParams

# What the hand keeps above a support's table (PlannerParams.supports). Raised by what a
# 1 degree tilt lifts across the object (an object settles up to about that far off its
# quasi-static pose), the pick benchmark's SAH lifted the lying bottle less often
# (bottle 37 -> 32 of 40), for no teapot pose gained.
SUPPORT_CLEARANCE = 0.003  # m
# The frames drawn for each support (sampling/support_frames.py), and the supports
# merged when their planes are nearly one (objects/supports.py).
SUPPORT_FRAMES = ('a cross over the footprint at two heights, three tilts, rolls by the '
                  'grid, ranked after the others; merged supports')


def sweeping_fingers(hand: HandModel, contacts: str) -> list[int]:
    """Return the fingers (indices) whose contacts the closing sweep finds (``contacts``)."""
    if contacts == 'tips':
        return []
    return [i for i, f in enumerate(hand.fingers) if contacts == 'links' or f.low_dof]


def every_closing(sweeping: Collection[int]) -> bool:
    """Whether a frame gives every grasp that closes, with these fingers sweeping.

    When the thumb (finger 0) sweeps, its columns (its rotation motor's values) are
    distinct postures, as the frame grid's orientations are: every one whose contacts
    close is a grasp. A thumb placed by IK gives the paper's one grasp per frame.
    """
    return 0 in sweeping


def power_grasps(hand: HandModel, sweeping: Collection[int]) -> bool:
    """Whether the palm approaches too (power grasps): when every finger sweeps.

    Then the frames centre the point between the thumb and the fingers
    (workspace.opposition_centre), not the paper's grasp centre, on their positions.
    """
    return len(set(sweeping)) == len(hand.fingers)


def plan_key(hand: HandModel, mesh: str | Path, scale: float, params: PlannerParams) -> str:
    """Cache key of a computation (all inputs and parameters)."""
    fields = dataclasses.asdict(params)
    # Options at their defaults leave the keys of lists planned before they existed.
    if not params.supports:
        del fields['supports']
    if params.table is None:
        del fields['table']
    if params.supports or params.table is not None:
        # how the support grasps are found is part of what a list is
        fields['support_clearance'] = SUPPORT_CLEARANCE
        fields['support_frames'] = SUPPORT_FRAMES
    if params.table is not None and params.ranking == 'robust':
        fields['lift_top'] = LIFT_TOP  # its best grasps by lift capacity off its table
    if not params.table_press:
        del fields['table_press']
    if params.squeeze_force == SQUEEZE_FORCE:
        del fields['squeeze_force']
    if not params.pick_checks:
        del fields['pick_checks']
    else:  # the physics pass's records follow its revision
        fields['pick_revision'] = PICK_REVISION
    if params.viewpoint is None:
        del fields['viewpoint'], fields['completed']
    else:  # which samples count as seen
        fields['facing_deg'] = FACING_DEG
    sweeping = sweeping_fingers(hand, params.contacts)
    if every_closing(sweeping):
        fields['frame_grasps'] = 'every closing thumb column'
    if power_grasps(hand, sweeping):
        fields['frame_centre'] = 'between the thumb and the fingers'
    if params.physics_top:  # the stored physics results follow the replay
        fields['replay_revision'] = REPLAY_REVISION
    return cache_key(hand.source_files() + [Path(mesh)],
                     {'scale': float(scale), 'params': fields,
                      'hand_model': hand.fingerprint()})
