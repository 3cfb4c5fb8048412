"""Every parameter of a grasp-list computation, validated: PlannerParams.

Kept apart from the pipeline (planner.py) so that the CLI, the node's parameters and
the batch catalogue read and check them without the planner's models.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..base.errors import PlannerInputError
from ..base.options import (CONTACT_MODELS, CONTACT_SEARCHES, MAX_PICK_CHECKS,
                            MAX_SQUEEZE_FORCE, MAX_TABLE_PRESS, RANKINGS,
                            SQUEEZE_FORCE)
from ..objects.supports import check_count as check_support_count
from .models.workspace import WorkspaceParams


def _finite_numbers(value: object, count: int) -> bool:
    """Tell whether ``value`` is a tuple or list of ``count`` finite numbers."""
    return (isinstance(value, (tuple, list)) and len(value) == count
            and all(isinstance(v, (int, float)) and math.isfinite(v) for v in value))


@dataclass(frozen=True)
class PlannerParams:
    """Every parameter of a computation (lengths in metres, angles in degrees).

    ``sample_step`` and ``sharp_edge_distance`` default (None) to 0.3 x and 1 x the
    smallest fingertip radius; ``max_grasps`` (None: all) cuts the final list;
    ``contact_model`` is the finger workspace model of the contact search ('reach' or
    the paper's 'spheres', see contacts.py). ``joint_margin``: the fraction of each
    finger joint's range kept free at both ends (the paper reduces the ranges so that
    no finger ends stretched or fully curled; a joint at a limit can neither open for
    the pre-grasp nor press further for the squeeze): the reach map and the IK use
    the reduced ranges; 0 plans over the full URDF ranges; None (default) takes the hand
    description's ``joint_margin`` (the SAH and Allegro have 0.1; measured in MuJoCo,
    best 30 holding, SAH: horse 27 -> 30, mug 25 -> 29 at 0.1 against 0, for half the
    grasps; the tri_finger keeps 0: its grasps need the ends of its ranges).
    ``contacts``: where fingers touch (options.CONTACT_SEARCHES): 'auto' (default)
    sweeps the fingers with fewer than three actuated joints (link_contacts.py) and
    places the other tips by IK (the paper), 'tips' places every tip, 'links' sweeps
    every finger (contacts on any phalanx).
    ``physics_top``: how many of the best grasps to replay in MuJoCo (validation.py)
    before the list is returned and cached (0: none). ``ranking``: 'robust' (default:
    the paper's curvature quality weighted by the force needed to resist a 1 N load,
    ranking.py) or 'paper'. ``supports``: how many of the object's most probable resting
    poses on a table (objects/supports.py) to plan for as well: a frame whose grasp cuts
    one's table plane (raised by plan_keys.SUPPORT_CLEARANCE), or that has none after
    placing a thumb, is searched again with that table as an obstacle, and the grasp
    found joins the list (a pick from a table then finds grasps clear of it: picking/);
    0 (default): the paper's
    free-floating list alone. ``squeeze_force``: newtons per contact that each grasp's
    squeeze posture pushes with (hand/postures.py; default 5, the DexGraspBench-style
    replay's; the pick benchmark's 0.2 kg objects lift more often at 10).
    ``pick_checks``: with supports (or a table), per resting pose, the grasps are executed
    in a MuJoCo pick from a table until this many lift the object, and the list records which did
    (picking/support_picks.py, which runs that pass: ``plan`` needs it handed in);
    0 (default): none. ``viewpoint`` (m, object frame): the camera's position when the
    object is a solid built from one view (objects/cloud_solid.py): contacts only on the
    surface that faces it (``completed``: or directly away from it, the solid's back
    being a completion of the hidden side); None (default): anywhere on the outer
    surface. ``table`` (a, b, c, d: a x + b y + c z + d = 0 in the object frame, normal
    up): the one support the object is known to stand on (a cloud's table), planned
    for as ``supports`` plans for resting poses, instead of them; None (default).
    ``table_press`` (m, with supports or a table): how far below a table a fingertip
    (each finger's pad link and the links fixed to it, hand/model.fingertip_links; no
    other link) may be put in a grasp posture: the finger stops on the table and presses
    it, as the squeeze posture presses the object, so that a low object can be pinched at
    its sides from a fingertip resting on the table (the approach keeps every link above
    it until the grasp pose); 0 (default): every link clears the table by
    SUPPORT_CLEARANCE.
    """

    positions: int = 100
    orientations: int = 50
    friction: float = 0.5
    cone_edges: int = 8
    sample_step: float | None = None
    force_angle_deg: float = 60.0
    sharp_angle_deg: float = 80.0
    sharp_edge_distance: float | None = None
    max_candidates: int = 16
    contact_tolerance: float = 1e-3
    max_grasps: int | None = None
    contact_model: str = 'reach'
    contacts: str = 'auto'
    joint_margin: float | None = None
    physics_top: int = 0
    ranking: str = 'robust'
    supports: int = 0
    squeeze_force: float = SQUEEZE_FORCE
    pick_checks: int = 0
    viewpoint: tuple[float, float, float] | None = None
    completed: bool = False
    table: tuple[float, float, float, float] | None = None
    table_press: float = 0.0
    workspace: WorkspaceParams = field(default_factory=WorkspaceParams)

    def validate(self) -> None:
        """Raise PlannerInputError naming the first bad parameter."""
        for name in ('positions', 'orientations', 'cone_edges', 'max_candidates'):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value <= 0:
                raise PlannerInputError(name, f'must be a positive integer, got {value!r}')
        if not isinstance(self.physics_top, int) or isinstance(self.physics_top, bool) \
                or self.physics_top < 0:
            raise PlannerInputError('physics_top', f'must be an integer >= 0, got '
                                    f'{self.physics_top!r}')
        if self.max_grasps is not None and (not isinstance(self.max_grasps, int)
                                            or self.max_grasps <= 0):
            raise PlannerInputError('max_grasps', f'must be a positive integer, got '
                                    f'{self.max_grasps!r}')
        if not (isinstance(self.friction, (int, float)) and math.isfinite(self.friction)
                and 0 < self.friction <= 0.5):
            raise PlannerInputError('friction', f'must be in (0, 0.5], got {self.friction!r}')
        if not (isinstance(self.squeeze_force, (int, float)) and not isinstance(
                self.squeeze_force, bool) and math.isfinite(self.squeeze_force)
                and 0 < self.squeeze_force <= MAX_SQUEEZE_FORCE):
            raise PlannerInputError('squeeze_force', f'must be in (0, {MAX_SQUEEZE_FORCE:g}] N, '
                                    f'got {self.squeeze_force!r}')
        for name in ('force_angle_deg', 'sharp_angle_deg', 'contact_tolerance'):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise PlannerInputError(name, f'must be a positive number, got {value!r}')
        if self.joint_margin is not None and not (
                isinstance(self.joint_margin, (int, float)) and math.isfinite(self.joint_margin)
                and 0 <= self.joint_margin < 0.5):
            raise PlannerInputError('joint_margin', f'must be in [0, 0.5), got '
                                    f'{self.joint_margin!r}')
        check_support_count(self.supports)
        if not isinstance(self.pick_checks, int) or isinstance(self.pick_checks, bool) \
                or not 0 <= self.pick_checks <= MAX_PICK_CHECKS:
            raise PlannerInputError('pick_checks', f'must be an integer in 0..{MAX_PICK_CHECKS}'
                                    f', got {self.pick_checks!r}')
        if self.pick_checks and not (self.supports or self.table):
            raise PlannerInputError('pick_checks', 'needs supports or a table (the resting '
                                    'poses to try)')
        if self.ranking not in RANKINGS:
            raise PlannerInputError('ranking', f'must be one of {", ".join(RANKINGS)}, got '
                                    f'{self.ranking!r}')
        if self.contacts not in CONTACT_SEARCHES:
            raise PlannerInputError('contacts', f'must be one of {", ".join(CONTACT_SEARCHES)}'
                                    f', got {self.contacts!r}')
        if self.contact_model not in CONTACT_MODELS:
            raise PlannerInputError('contact_model', f'must be one of {", ".join(CONTACT_MODELS)}'
                                    f', got {self.contact_model!r}')
        if self.viewpoint is not None and not _finite_numbers(self.viewpoint, 3):
            raise PlannerInputError('viewpoint', f'must be 3 finite numbers (m), got '
                                    f'{self.viewpoint!r}')
        if not isinstance(self.completed, bool) or (self.completed and self.viewpoint is None):
            raise PlannerInputError('completed', f'must be a bool, true only with a viewpoint, '
                                    f'got {self.completed!r}')
        if self.table is not None and not (
                _finite_numbers(self.table, 4) and math.hypot(*self.table[:3]) > 1e-9
                and not self.supports):
            raise PlannerInputError('table', f'must be 4 finite numbers (a plane with a nonzero '
                                    f'normal), and not with supports, got {self.table!r}')
        if not (isinstance(self.table_press, (int, float)) and not isinstance(
                self.table_press, bool) and math.isfinite(self.table_press)
                and 0 <= self.table_press <= MAX_TABLE_PRESS):
            raise PlannerInputError('table_press', f'must be in [0, {MAX_TABLE_PRESS:g}] m, '
                                    f'got {self.table_press!r}')
        if self.table_press and not (self.supports or self.table):
            raise PlannerInputError('table_press', 'needs supports or a table (what the '
                                    'fingertips press)')
        for name in ('sample_step', 'sharp_edge_distance'):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0):
                raise PlannerInputError(name, f'must be a positive number, got {value!r}')
