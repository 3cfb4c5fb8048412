"""The offline pipeline of the paper's section 3, in one call: ``plan``.

hand + object -> grasp frames -> contacts (Algorithm 2) -> force-direction and
sharp-edge filters -> force closure -> ranking -> GraspList, cached by content.
The CLI and the ROS node both call ``plan``; nothing here imports rclpy.
"""
from __future__ import annotations

import dataclasses
import itertools
import logging
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..base.errors import PlannerInputError, PlanningStopped, StopCheck
from ..hand.model import HandModel, load_hand, resolve_hand_path
from ..lists.cache import GraspCache
from ..lists.grasp_list import GraspList
from ..objects.model import MAX_FACES, MAX_MESH_BYTES, ObjectModel, load_mesh
from ..objects.supports import plane_support, stable_supports
from ..quality import ranking
from ..quality.filters import CREASE_SHARE, clear_of_sharp_edges
from ..quality.stability import closes, lift_capacity, peak_force_of, primitive_wrenches
from .results import Candidate, Progress
from .models.collision import HandCollider
from .contact_search.contacts import ContactSearch, FrameGrasp
from .contact_search.link_contacts import SweepContacts
from .params import PlannerParams
from .plan_keys import (SUPPORT_CLEARANCE, every_closing, plan_key, power_grasps,
                        sweeping_fingers)
from .contact_search.pools import FramePools
from .list_documents import grasp_document, hand_document
from .models.sweeps import FingerSweep, build_palm_approach
from .sampling.frame_workers import run_frames
from .sampling.frames import GraspFrames
from .sampling.support_frames import has_frames, rolls, support_frames
from .models.workspace import FingerWorkspace, WorkspaceParams, grasp_centre, opposition_centre
from .models.workspace_cache import load_hand_models, load_sweeps

_log = logging.getLogger(__name__)
ListPass = Callable[[GraspList], None]  # a pass that adds to a computed list (plan)
PRESCREEN_MARGIN_DEG = 5.0  # slack of the search's force-direction pre-screen (seed axis)


class Planner:
    """A hand, an object and the parameters, with every model built once."""

    def __init__(self, hand: HandModel, obj: ObjectModel, params: PlannerParams,
                 workspaces: list[FingerWorkspace], centre: np.ndarray | None = None,
                 sweeps: dict[int, FingerSweep] | None = None) -> None:
        """Build the models.

        ``centre``: the hand's grasp centre (m, root frame) if known; ``sweeps``: the
        closing sweeps of the fingers that sweep (sweeping_fingers).
        """
        self.hand, self.obj, self.params, self.workspaces = hand, obj, params, workspaces
        self.centre = grasp_centre(workspaces) if centre is None else centre
        self.sweeping = set(sweeps or ())
        # The point of the hand the frames put on their positions: the grasp centre, or
        # for power grasps the point between the thumb and the fingers, where the object
        # sits (the paper's centre is where every fingertip reaches: for one-motor
        # fingers, near the fingers; the chain hand's test mug 53 -> 112 grasps).
        self.frame_centre = (opposition_centre(workspaces)
                             if power_grasps(hand, self.sweeping) else self.centre)
        lower, upper = obj.mesh.bounds
        self.frames = GraspFrames(lower, upper, params.positions, params.orientations,
                                  self.frame_centre)
        self.supports = ([plane_support(params.table)] if params.table is not None
                         else stable_supports(obj.mesh, params.supports))
        # The approach axis (unit, root frame): towards the grasp centre.
        self.axis = axis = self.centre / max(float(np.linalg.norm(self.centre)), 1e-12)
        roll_count = rolls(self.frames.grid_size)
        for s, support in enumerate(self.supports):
            if has_frames(obj.mesh.vertices, support):
                self.frames.add_support_frames(support_frames(
                    obj.mesh.vertices, support, axis, self.frame_centre, roll_count), s)
        self.collider = HandCollider(hand, obj.mesh, params.contact_tolerance,
                                     obj.interior, self.supports, SUPPORT_CLEARANCE,
                                     params.table_press)
        min_radius = min(f.tip_radius for f in hand.fingers)
        self.sharp_distance = (params.sharp_edge_distance if params.sharp_edge_distance
                               else min_radius)
        # Samples the sharp-edge filter keeps (filters.clear_of_sharp_edges).
        self.clear = clear_of_sharp_edges(obj.samples.sharp_distance,
                                          obj.flat_patches(self.sharp_distance),
                                          self.sharp_distance)
        self.every_closing = every_closing(self.sweeping)
        finder_smooth = self.clear & obj.samples.outer
        palm = None
        if power_grasps(hand, self.sweeping):  # the palm approaches
            palm = build_palm_approach(hand, self.collider.palm_links, axis)
        sweep_search = (SweepContacts(hand, obj, sweeps, self.collider, finder_smooth,
                                      params.force_angle_deg, palm=palm, axis=axis)
                        if sweeps else None)
        self.search = ContactSearch(hand, obj, workspaces, self.collider, params.max_candidates,
                                    params.force_angle_deg + PRESCREEN_MARGIN_DEG,
                                    self.clear, params.contact_model, self.frame_centre,
                                    params.force_angle_deg, sweep_search, self.supports)
        self.stages: Counter = Counter()
        # Primitive wrenches of every sample the search may choose (_wrenches).
        self._wrench_blocks: np.ndarray | None = None
        self._wrench_row = np.zeros(0, dtype=np.intp)

    def edge_report(self) -> dict:
        """Count the contact candidates the sharp-edge rule leaves among the outer samples.

        ``edge_distance`` (m) the rule's distance (``flat_edge_distance`` on flat faces),
        ``candidates`` the outer samples it keeps, ``flat_candidates`` those kept only
        because they lie on a flat face (filters.clear_of_sharp_edges).
        """
        s = self.obj.samples
        full = s.sharp_distance >= self.sharp_distance
        return {'edge_distance': float(self.sharp_distance),
                'flat_edge_distance': float(CREASE_SHARE * self.sharp_distance),
                'candidates': int(np.sum(self.clear & s.outer)),
                'flat_candidates': int(np.sum(self.clear & s.outer & ~full))}

    def _closing(self, frame: int, pose: np.ndarray, batch: FramePools, k: int
                 ) -> list[Candidate]:
        """Return the frame's grasps whose contacts close (with the current support's table).

        The first (the paper: one grasp per frame), or, when the thumb sweeps
        (every_closing), one per thumb column and palm pose (approach) that closes.
        """
        found = (self.evaluate(g) for g in self.search.grasps(frame, pose, batch, k))
        closing = (c for c in found if c is not None)
        return list(closing) if self.every_closing else list(itertools.islice(closing, 1))

    def _closing_on(self, support: int, frame: int, pose: np.ndarray, batch: FramePools,
                    k: int) -> list[Candidate]:
        """Return the frame's grasps that close with table ``support`` as an obstacle."""
        self.search.use_support(support)
        try:
            return self._closing(frame, pose, batch, k)
        finally:
            self.search.use_support(None)

    def _on_supports(self, frame: int, pose: np.ndarray, batch: FramePools, k: int,
                     found: list[Candidate]) -> list[Candidate]:
        """Return the frame's grasps for the tables that the grasps ``found`` so far cut."""
        out: list[Candidate] = []
        for s in range(len(self.supports)):
            if any(self.collider.clears_support(c.palm_pose, c.q, s) for c in found + out):
                continue
            cands = self._closing_on(s, frame, pose, batch, k)
            self.stages['support_grasps'] += len(cands)
            out += cands
        return out

    def evaluate(self, grasp: FrameGrasp) -> Candidate | None:
        """Force closure and the peak force of a grasp whose contacts passed the filters.

        The search applies the contact filters (force direction, sharp edges, paper
        3.6.1) to each placement, so every contact of ``grasp`` is kept.
        """
        s = self.obj.samples
        idx = [si for _, si in grasp.contacts]
        wrenches = self._wrenches(idx)
        if not closes(wrenches):
            return None
        if self.search.support is None:
            self.stages['force_closure'] += 1
        peak = float('inf')
        if self.params.ranking == 'robust':
            peak = peak_force_of(wrenches, len(idx), self.params.friction)
        return Candidate(grasp.frame, grasp.palm_pose, grasp.q, grasp.contacts,
                         [float(s.curvature_score[i]) for i in idx], peak, list(grasp.links))

    def _wrenches(self, samples: list[int]) -> np.ndarray:
        """Return the primitive wrenches (6 x contacts * cone edges) of contacts at samples.

        Computed once, for every sample the search may choose, when first asked.
        """
        if self._wrench_blocks is None:
            s, edges = self.obj.samples, self.params.cone_edges
            chosen = np.flatnonzero(self.search.finder.smooth)
            self._wrench_row = np.full(len(s.points), -1, dtype=np.intp)
            self._wrench_row[chosen] = np.arange(len(chosen))
            w = primitive_wrenches(s.points[chosen], s.normals[chosen], self.params.friction,
                                   self.obj.centre, self.obj.char_length, edges)
            self._wrench_blocks = w.reshape(6, len(chosen), edges).transpose(1, 0, 2)
        rows = self._wrench_row[samples]
        assert np.all(rows >= 0), 'a contact the search could not have chosen'
        blocks = self._wrench_blocks[rows]  # (contacts, 6, edges)
        return blocks.transpose(1, 0, 2).reshape(6, -1)

    def run(self, frames: range, progress: Progress | None = None,
            should_stop: StopCheck | None = None) -> list[Candidate]:
        """Algorithm 2 and the filters over ``frames`` (indices), in order.

        Consecutive frames at one position (the grid's orientations) share one batch
        of candidate pools (ContactSearch.frame_pools). A grid frame gives its grasps
        that close (_closing), then those found with each support's table that all of
        them cut (_on_supports); a frame without one is searched with the supports only
        if it got as far as placing a thumb (ContactSearch.use_support). A support's own
        frame (GraspFrames.support_of) is searched with its table only, and so is every
        frame of an object known to stand on one table (``params.table``: a grasp that
        cuts it is of no use, and one pass costs half of two).
        """
        out: list[Candidate] = []
        n = 0
        for _, group in itertools.groupby(frames, key=self.frames.group_of):
            indices = list(group)
            poses = [self.frames.palm_pose(i) for i in indices]
            batch = self.search.finder.frame_pools(poses)
            for k, (i, pose) in enumerate(zip(indices, poses)):
                if should_stop is not None and n % 25 == 0 and should_stop():
                    raise PlanningStopped(f'stopped after {n} of {len(frames)} frames')
                support = self.frames.support_of(i)
                if support is not None:
                    found = self._closing_on(support, i, pose, batch, k)
                    self.stages['support_frame_grasps'] += len(found)
                elif self.params.table is not None:  # its one table is always there
                    found = self._closing_on(0, i, pose, batch, k)
                    self.stages['support_grasps'] += len(found)
                else:
                    found = self._closing(i, pose, batch, k)
                    if self.supports and (found or self.search.placed_thumb):
                        found += self._on_supports(i, pose, batch, k, found)
                out += found
                n += 1
                if progress is not None and n % 100 == 0:
                    progress(n, len(frames), len(out))
        return out

    def counts(self) -> dict[str, int]:
        """Frames and grasps per stage so far (this process)."""
        out = dict(self.search.stats.outcomes)
        out.update({f'support_{k}': v for k, v in self.search.stats.support_outcomes.items()})
        out.update(self.stages)
        return out

    def reset_counts(self) -> None:
        """Forget the counts so far (a frame worker counts each chunk apart)."""
        self.search.stats.outcomes.clear()
        self.search.stats.support_outcomes.clear()
        self.stages.clear()

    def to_grasp_list(self, candidates: list[Candidate], stats: dict) -> GraspList:
        """Sort by the ranking key and convert to the file format.

        The grasps of the supports' own frames come after the others (each part in key
        order): their contacts on flat faces rank high, and without the pick checks most
        of them slipped when lifted off the table (the pick benchmark, `--supports 4`:
        the SAH's teapot 35 -> 5 of 40 first-try picks ranked among the others); the
        checks answer those that lifted first.
        """
        name = self.params.ranking
        grid = self.frames.grid_size
        ordered = sorted(candidates, key=lambda c: (c.frame >= grid, ranking.sort_key(
            c.scores, c.frame, c.quality(name))))
        if self.params.table is not None and name == 'robust':  # the best by lift capacity
            s = self.obj.samples
            head = [[si for _, si in c.contacts] for c in ordered[:ranking.LIFT_TOP]
                    if c.frame < grid]
            ordered = ranking.lift_first(ordered, [lift_capacity(
                s.points[i], s.normals[i], self.params.friction, self.obj.centre,
                self.params.table[:3], self.params.cone_edges) for i in head])
        if self.params.max_grasps is not None:
            ordered = ordered[:self.params.max_grasps]
        grasps = [grasp_document(rank, c, c.quality(name), self.hand, self.obj.samples,
                                 self.sweeping, self.axis, self.params.squeeze_force)
                  for rank, c in enumerate(ordered)]
        obj_doc = {'name': self.obj.name, 'mesh': str(self.obj.path), 'scale': self.obj.scale}
        return GraspList(hand_document(self.hand, self.sweeping), obj_doc,
                         float(self.params.friction), grasps, stats)


def planning_hand(hand: str | Path | HandModel, params: PlannerParams) -> HandModel:
    """Return the hand as the planner uses it: joint ranges narrowed by the joint margin.

    Its hand models (workspace_cache.load_hand_models) are the ones the planner caches.
    """
    hand_model = hand if isinstance(hand, HandModel) else load_hand(hand)
    return hand_model.with_joint_margin(hand_model.desc.joint_margin
                                        if params.joint_margin is None
                                        else params.joint_margin)


def build_planner(hand: str | Path | HandModel, mesh: str | Path, scale: float,
                  params: PlannerParams, cache_dir: Path | None = None,
                  mesh_limits: tuple[int, int] = (MAX_FACES, MAX_MESH_BYTES),
                  should_stop: StopCheck | None = None) -> Planner:
    """Load hand and object and build every model for ``params``.

    ``mesh_limits``: (triangles, file bytes) a mesh may have (PlannerInputError beyond);
    ``should_stop`` is polled while the object model is built (PlanningStopped).
    """
    params.validate()
    hand_model = planning_hand(hand, params)
    min_radius = min(f.tip_radius for f in hand_model.fingers)
    step = params.sample_step or 0.3 * min_radius
    workspaces, centre = load_hand_models(hand_model, params.workspace, cache_dir)
    sweeping = sweeping_fingers(hand_model, params.contacts)
    sweeps = load_sweeps(hand_model, sweeping, cache_dir) if sweeping else None
    mesh_model = load_mesh(mesh, scale, *mesh_limits)
    allc = np.vstack([w.centres for w in workspaces])
    hand_span = float(np.max(allc.max(axis=0) - allc.min(axis=0))) + 0.05
    if float(max(mesh_model.extents)) > 20.0 * hand_span:
        _log.warning('%s: object is %.3g m across, far larger than the hand (%.2g m): is the '
                     'mesh in millimetres? Pass a scale (0.001).', mesh,
                     float(max(mesh_model.extents)), hand_span)
    sharp = params.sharp_edge_distance or min_radius  # the filter's distance (Planner)
    obj = ObjectModel(mesh_model, Path(mesh).stem, Path(mesh).resolve(), float(scale), step,
                      params.sharp_angle_deg, sharp_reach=2.0 * sharp, should_stop=should_stop,
                      visible_from=params.viewpoint, completed=params.completed)
    return Planner(hand_model, obj, params, workspaces, centre, sweeps)


def hand_grasp_centre(hand: HandModel, cache_dir: str | Path | None = None,
                      params: WorkspaceParams | None = None) -> np.ndarray:
    """Return the hand grasp centre (m, root frame): the direction of the approach axis.

    Grasp frames are centred there too, except for power grasps (every finger sweeping:
    workspace.opposition_centre).

    The planner's (the hand with its description's joint margin, planning_hand): the
    same hand models a plan with the defaults cached, so the online selection's approach
    axis is the one the planner's postures used, and no second set of models is built.
    """
    return load_hand_models(planning_hand(hand, PlannerParams()), params or WorkspaceParams(),
                            Path(cache_dir) if cache_dir else None)[1]


def load_cached(hand: HandModel, mesh: str | Path, scale: float, params: PlannerParams,
                cache_dir: str | Path) -> GraspList | None:
    """Return the cached list of a computation, or None (nothing is computed)."""
    cached = GraspCache(cache_dir).load(plan_key(hand, mesh, scale, params))
    if cached is not None:
        cached.stats['cached'] = True
    return cached


def plan(hand: str | Path, mesh: str | Path, scale: float = 1.0,
         params: PlannerParams | None = None, *, workers: int = 1,
         cache_dir: str | Path | None = None, progress: Progress | None = None,
         should_stop: StopCheck | None = None,
         mesh_limits: tuple[int, int] = (MAX_FACES, MAX_MESH_BYTES),
         cache_lists: bool = True, pick_pass: ListPass | None = None) -> GraspList:
    """Compute (or load from the cache) the sorted grasp list of a hand and an object.

    ``hand``: a hand description YAML or a shipped hand's name; ``mesh``: any mesh
    trimesh reads; ``scale``: factor to metres; ``mesh_limits``: (triangles, file
    bytes) the mesh may have; ``cache_dir``: the hand models' cache and, unless
    ``cache_lists`` is False (the batch keeps its lists itself), the lists'.
    ``pick_pass``: what runs ``params.pick_checks`` on the list (the list without them,
    cached on its own) before it is cached (picking/support_picks.plan_with_picks: a
    layer above this one). Raises
    PlannerInputError on bad input and PlanningStopped when ``should_stop`` returns
    True (and then writes nothing).
    """
    params = params or PlannerParams()
    params.validate()
    if params.pick_checks and pick_pass is None:
        raise PlannerInputError('pick_checks', 'the picks are tried by '
                                'core/picking/support_picks.plan_with_picks, not plan alone')
    if not isinstance(workers, int) or workers <= 0:
        raise PlannerInputError('workers', f'must be a positive integer, got {workers!r}')
    cache = GraspCache(cache_dir) if cache_dir and cache_lists else None
    hand_model = load_hand(resolve_hand_path(hand)) if not isinstance(hand, HandModel) else hand
    if not Path(mesh).is_file():
        raise PlannerInputError(str(mesh), 'mesh file not found')
    key = plan_key(hand_model, mesh, scale, params)
    if cache is not None:
        cached = cache.load(key)
        if cached is not None:
            cached.stats['cached'] = True
            return cached
    if params.pick_checks:  # the list without them (cached on its own), then the pass
        assert pick_pass is not None
        result = plan(hand_model, mesh, scale, dataclasses.replace(params, pick_checks=0),
                      workers=workers, cache_dir=cache_dir, progress=progress,
                      should_stop=should_stop, mesh_limits=mesh_limits,
                      cache_lists=cache_lists)
        pick_pass(result)
        result.stats.update({'cache_key': key, 'cached': False})
        if cache is not None:
            cache.store(key, result)
        return result
    start = time.perf_counter()
    planner = build_planner(hand_model, mesh, scale, params,
                            Path(cache_dir) if cache_dir else None, mesh_limits, should_stop)
    found, counts = run_frames(planner, workers, progress, should_stop)
    stats = {'frames': len(planner.frames), 'positions': len(planner.frames.positions),
             'support_frames': len(planner.frames) - planner.frames.grid_size,
             'orientations': len(planner.frames.quaternions), 'stages': counts,
             'seconds': round(time.perf_counter() - start, 3), 'workers': workers,
             'ranking': params.ranking, 'cache_key': key, 'cached': False,
             'object': {**planner.obj.report, **planner.edge_report()}}
    if planner.supports:
        stats['supports'] = [s.to_dict() for s in planner.supports]
        stats['support_clearance'] = SUPPORT_CLEARANCE
        stats['table_press'] = params.table_press
    result = planner.to_grasp_list(found, stats)
    stats['grasps'] = len(result.grasps)
    if params.physics_top:
        from ..physics.validation import validate_list  # MuJoCo: imported only when asked for
        validate_list(result, params.physics_top, Path(cache_dir) if cache_dir else None)
    if cache is not None:
        cache.store(key, result)
    return result
