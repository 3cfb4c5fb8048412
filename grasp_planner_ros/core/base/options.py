"""Names of the planner's choices: contact (workspace) models and rankings.

Plain tuples in a module without numpy, so that the command line builds its parser (and
answers ``--help`` or an argument error) without loading the planner.
"""

CONTACT_MODELS = ('reach', 'spheres')  # the reach map (default) or the paper's spheres
RANKINGS = ('robust', 'paper')  # curvature weighted by the peak force, or curvature only
