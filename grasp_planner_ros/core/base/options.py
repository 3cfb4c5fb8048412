"""The planner's choices and bounds: contact models, contact searches, rankings, forces.

Plain tuples in a module without numpy, so that the command line builds its parser (and
answers ``--help`` or an argument error) without loading the planner.
"""

CONTACT_MODELS = ('reach', 'spheres')  # the reach map (default) or the paper's spheres
# Where fingers touch: 'auto' (default) sweeps the fingers with fewer than three actuated
# joints and places the others' tips by IK; 'tips' places every tip (the paper); 'links'
# sweeps every finger (contacts on any phalanx: wrap grasps).
CONTACT_SEARCHES = ('auto', 'tips', 'links')
# What is assumed of a one-view object's hidden back (objects/cloud_solid.object_solid).
COMPLETIONS = ('none', 'mirror')
RANKINGS = ('robust', 'paper')  # curvature weighted by the peak force, or curvature only
SQUEEZE_FORCE = 5.0        # N per contact the squeeze posture pushes with, by default
MAX_SQUEEZE_FORCE = 100.0  # N per contact: PlannerParams.squeeze_force's bound
MAX_SUPPORTS = 20  # resting poses: more than any object needs; bounds the extra passes
MAX_PICK_CHECKS = 20  # picks per resting pose tried in physics (picking/support_picks.py)
MAX_TABLE_PRESS = 0.02  # m: PlannerParams.table_press's bound (under a fingertip's diameter)
PICK_REVISION = 3  # bump when that pass records other picks for the same list
# The physics replay's revision (physics/protocol.py), part of the key of a list planned
# with its validation: 2 brings a power grasp's wrist in from 1 cm back.
REPLAY_REVISION = 2
