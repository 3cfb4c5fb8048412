"""Picks tried in physics per resting pose: which listed grasps lift the object off a table.

A list planned for supports (PlannerParams.supports) holds grasps clear of each resting
pose's table, ranked by the paper's contact quality: a rank that knows nothing of
gravity. Whether a grasp carries the object's weight when lifted off the table (the
fingertips stay where they closed, the object does not slide out of them) is what the
pick simulation measures (execution.py), so this optional pass runs it once per list:
for each support of the list, the object is put on a table in that pose and settled
(trials.settle: the pose it really rests in), the selection finds the grasps clear of
the table as it would online (GraspSelector on the bare table), and they are executed
in the order of their lift capacity in that pose (quality/stability.lift_capacity: how
much of their contacts' force can carry the weight up; the selection's order among
equals) until ``count`` have picked or ``TRIES_PER_PICK x count`` were tried. In the
selection's own order, the best-ranked grasps of a low lump (the generated test shapes)
pinch its upper slopes and stay behind when lifted: ordered by lift capacity, the
Allegro's first 12 tries on one such pose picked 8 times, in rank order 0 of 16. The list's
``stats['support_picks']`` then records per resting pose the ranks that picked and
those that dropped; the selection answers, for an object resting in one of these poses
on a table, the ranks that picked first and leaves out those that dropped
(selector.py). On a bare table the answer does not depend on the object's yaw (table
and selection turn with it), so one trial per pose stands for all. Object frame,
metres; the object weighs PICK_MASS kg as in the pick benchmark.

``plan_with_picks`` is ``plan`` with this pass (PlannerParams.pick_checks), its lists
cached by the planner's key, which holds the count and PICK_REVISION; ``pick_pass`` is the
pass alone, for a plan of a solid built from one view (search/cloud_plans.py), which is
tried on its table standing as seen, its convex parts coarser (COARSE: the solid is a
guess of the object; CoACD's default parts took a minute and a half per solid).
"""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from ..hand.model import HandModel, load_hand, resolve_hand_path
from ..lists.grasp_list import GraspList
from ..objects.model import load_mesh
from ..objects.supports import centre_of_mass
from ..physics.convex import HAND_SETTINGS, HAND_THRESHOLD, convex_parts
from ..quality.stability import lift_capacity
from ..search.params import PlannerParams
from ..search.planner import ListPass, hand_grasp_centre, plan
from ..selection.answers import SelectedGrasp
from ..selection.environment import Environment, Obstacle
from ..selection.selector import GraspSelector
from .execution import execute
from .scene import build_scene
from .trials import grasp_postures, settle

# Grasps executed at most per pick wanted. The SAH on the generated tuning shapes: a
# rounded low one found a pick in 4 of its 8 resting poses after 3 per pick, in 7 after 8.
TRIES_PER_PICK = 8
TABLE = Obstacle('plane', (0.0, 0.0, 1.0, 0.0))
COARSE = (HAND_THRESHOLD, HAND_SETTINGS)  # CoACD for a solid from one view (module doc)

Progress = Callable[[int, int], None]  # (supports done, supports)


def support_picks(grasp_list: GraspList, hand: HandModel, mesh: trimesh.Trimesh, count: int,
                  cache_dir: Path | None = None, progress: Progress | None = None,
                  coarse: bool = False) -> list[dict]:
    """Execute the list's grasps per resting pose (module doc); one record per support.

    Each record: ``up`` (the table's normal in the object frame as it came to rest),
    ``picked`` and ``dropped`` (ranks, in the order tried), ``settled``. ``coarse``:
    the object's convex parts with COARSE settings (a solid from one view).
    """
    supports = grasp_list.stats.get('supports') or []
    env = Environment([TABLE])
    parts = convex_parts(mesh, cache_dir, *COARSE) if coarse else convex_parts(mesh, cache_dir)
    scene = build_scene(hand, parts, env, cache_dir=cache_dir)
    selector = GraspSelector(hand, grasp_list, hand_grasp_centre(hand, cache_dir),
                             object_mesh=mesh)
    z = np.array([0.0, 0.0, 1.0])
    centre = centre_of_mass(mesh)
    out = []
    for k, support in enumerate(supports):
        pose = np.eye(4)
        pose[:3, :3] = Rotation.align_vectors([z], [support['up']])[0].as_matrix()
        rest, settled = settle(scene, pose, mesh.vertices)
        picked, dropped = [], []
        up = rest[:3, :3].T @ z
        for chosen in by_lift(selector.select(rest, env).grasps, up, centre,
                              grasp_list.friction_coefficient)[:TRIES_PER_PICK * count]:
            q, q_pre, q_squeeze = grasp_postures(hand, chosen.grasp)
            outcome = execute(scene, rest, chosen.palm_pose, selector.axis,
                              selector.distance, q_pre, q, q_squeeze)
            (picked if outcome.success else dropped).append(chosen.rank)
            if len(picked) >= count:
                break
        out.append({'up': [round(float(v), 6) for v in up], 'picked': picked,
                    'dropped': dropped, 'settled': bool(settled)})
        if progress is not None:
            progress(k + 1, len(supports))
    return out


def by_lift(grasps: list[SelectedGrasp], up: np.ndarray, centre: np.ndarray,
            friction: float) -> list[SelectedGrasp]:
    """Return ``grasps`` by lift capacity, largest first (stable: ties keep their order).

    ``up``: the table's normal in the object frame; ``centre``: the object's centre of
    mass (m, object frame); ``friction``: the list's coefficient.
    """
    capacity = [lift_capacity(np.array([c.position for c in s.grasp.contacts]),
                              np.array([c.normal for c in s.grasp.contacts]), friction,
                              centre, up) for s in grasps]
    return [grasps[i] for i in sorted(range(len(grasps)), key=lambda i: -capacity[i])]


def pick_pass(hand: str | Path | HandModel, count: int, cache_dir: str | Path | None = None,
              progress: Progress | None = None, coarse: bool = False) -> ListPass:
    """Return the pass that records ``count`` picks per resting pose in a planned list.

    The object is the list's own mesh (``object['mesh']``, ``object['scale']``);
    ``coarse``: a solid from one view (support_picks).
    """
    def run(grasp_list: GraspList) -> None:
        hand_model = hand if isinstance(hand, HandModel) else load_hand(resolve_hand_path(hand))
        mesh = load_mesh(grasp_list.object['mesh'], grasp_list.object['scale'])
        grasp_list.stats['support_picks'] = support_picks(
            grasp_list, hand_model, mesh, count, Path(cache_dir) if cache_dir else None,
            progress, coarse)
        grasp_list.stats['pick_checks'] = count
    return run


def plan_with_picks(hand: str | Path | HandModel, mesh: str | Path, scale: float = 1.0,
                    params: PlannerParams | None = None, *,
                    pick_progress: Progress | None = None, **options: Any) -> GraspList:
    """``plan`` with its pick pass: ``params.pick_checks`` picks per resting pose.

    ``options``: ``plan``'s keyword arguments (workers, cache_dir, progress, ...). The
    records are part of the list the planner caches (its key holds the count and
    PICK_REVISION); with no checks asked for, the planner's list as it is. A solid from
    one view (``params.viewpoint``) gets coarse convex parts.
    """
    params = params or PlannerParams()
    return plan(hand, mesh, scale, params, pick_pass=pick_pass(
        hand, params.pick_checks, options.get('cache_dir'), pick_progress,
        coarse=params.viewpoint is not None), **options)
