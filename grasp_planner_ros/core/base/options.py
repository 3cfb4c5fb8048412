"""Names of the planner's choices: contact (workspace) models, contact searches, rankings.

Plain tuples in a module without numpy, so that the command line builds its parser (and
answers ``--help`` or an argument error) without loading the planner.
"""

CONTACT_MODELS = ('reach', 'spheres')  # the reach map (default) or the paper's spheres
# Where fingers touch: 'auto' (default) sweeps the fingers with fewer than three actuated
# joints and places the others' tips by IK; 'tips' places every tip (the paper); 'links'
# sweeps every finger (contacts on any phalanx: wrap grasps).
CONTACT_SEARCHES = ('auto', 'tips', 'links')
RANKINGS = ('robust', 'paper')  # curvature weighted by the peak force, or curvature only
