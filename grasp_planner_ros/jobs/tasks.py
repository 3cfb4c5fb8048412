"""The jobs a worker process runs, and what each process keeps between jobs.

A job is a small picklable description (``PlanJob``, ``SelectJob``, ``WarmJob``); the
worker's ``WorkerState`` runs it with the models it built once (the hand, the arm, one
selector per list), so a selection costs its search only. Lists travel to a worker once
(``grasp_list`` is None when the worker holds the list of ``key`` already).
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..core.base.errors import PlannerInputError, StopCheck
from ..core.hand.model import load_hand
from ..core.lists.grasp_list import GraspList
from ..core.search.results import Progress
from ..core.search.planner import PlannerParams, hand_grasp_centre, plan
from ..core.selection.arm import ArmModel
from ..core.selection.environment import Environment, Obstacle
from ..core.selection.answers import Selection
from ..core.selection.selector import GraspSelector, list_object_mesh

if TYPE_CHECKING:
    from ..core.picking.pick_check import PickChecker


@dataclass(frozen=True)
class WorkerSetup:
    """What every worker process is started with: the node's hand, arm and cache folder.

    ``nice``: the niceness the worker takes (0-19), so that the host's serving threads
    run first when the cores are busy.
    """

    hand_description: str
    arm_description: str
    cache_dir: str
    nice: int = 10


@dataclass(frozen=True)
class PlanJob:
    """Compute (or load from the cache) the list of one object (core.planner.plan).

    ``deadline``: time.monotonic() seconds (one clock for every process of the machine)
    after which the computation stops (PlanningStopped); None: no limit.
    """

    mesh: str
    scale: float
    params: PlannerParams
    workers: int
    mesh_limits: tuple[int, int]
    deadline: float | None = None


@dataclass(frozen=True)
class SelectJob:
    """Select the valid grasps of a list for the object at ``object_pose`` (paper 3.7).

    ``object_pose``: 4x4 in the request frame (m); ``obstacles`` in that frame;
    ``bases``: arm base poses (4x4) when ``use_arm``; ``budget``: seconds of search,
    counted once the models are built. ``cloud``: a depth camera's points (N,3 float32,
    request frame) or None; ``cloud_clearance`` (m) the hand keeps from its obstacle
    points, ``cloud_margin`` (m) the distance to the object's mesh within which a point
    is the object's own (core/selection/scene_cloud.py). ``pick_checks``: with a support
    plane, up to this many valid grasps executed in a MuJoCo pick with the object alone
    before the answer, which keeps those that picked (core/picking/pick_check.py; 0: none).
    """

    key: str
    grasp_list: GraspList | None
    distance: float
    object_pose: np.ndarray
    obstacles: list[Obstacle]
    max_count: int
    use_arm: bool
    bases: list[np.ndarray] | None
    budget: float
    cloud: np.ndarray | None = None
    cloud_clearance: float = 0.005
    cloud_margin: float = 0.01
    pick_checks: int = 0


@dataclass(frozen=True)
class WarmJob:
    """Build the selector of a list (and the arm model) before the first selection."""

    key: str
    grasp_list: GraspList | None
    distance: float = 0.1


@dataclass
class SelectAnswer:
    """A selection and the arm's joint names (model order, without the universe joint)."""

    selection: Selection
    arm_joint_names: list[str]


class WorkerState:
    """The models one worker process keeps: the hand, the arm, the lists and selectors."""

    def __init__(self, setup: WorkerSetup) -> None:
        self.setup = setup
        self.hand = load_hand(setup.hand_description)
        self.cache_dir = Path(setup.cache_dir) if setup.cache_dir else None
        self.lists: dict[str, GraspList] = {}
        self.selectors: dict[str, GraspSelector] = {}
        self.checkers: dict[tuple[str, float], PickChecker] = {}  # per list and distance
        self._arm: ArmModel | None = None
        self._centre: np.ndarray | None = None

    def run(self, job: object, progress: Progress, should_stop: StopCheck) -> object:
        """Run one job; ``should_stop`` is the host's cancel (a computation polls it)."""
        if isinstance(job, PlanJob):
            return self._plan(job, progress, should_stop)
        if isinstance(job, SelectJob):
            return self._select(job)
        if isinstance(job, WarmJob):
            return self._warm(job)
        raise TypeError(f'unknown job {type(job).__name__}')

    def _plan(self, job: PlanJob, progress: Progress, should_stop: StopCheck) -> GraspList:
        def stop() -> bool:
            return should_stop() or (job.deadline is not None and
                                     time.monotonic() > job.deadline)
        planning = plan
        if job.params.pick_checks:  # MuJoCo: imported for lists that try picks only
            from ..core.picking.support_picks import plan_with_picks
            planning = plan_with_picks
        return planning(self.hand, job.mesh, job.scale, job.params, workers=job.workers,
                        cache_dir=self.cache_dir, progress=progress, should_stop=stop,
                        mesh_limits=job.mesh_limits)

    def arm(self) -> ArmModel:
        """Return the arm model (built on first use; PlannerInputError for a bad one)."""
        if self._arm is None:
            self._arm = ArmModel(self.setup.arm_description)
        return self._arm

    def selector(self, key: str, grasp_list: GraspList | None, distance: float
                 ) -> GraspSelector:
        """Return the selector of the list ``key`` for an approach distance (m), made once."""
        if grasp_list is not None:
            self.lists[key] = grasp_list
        if key not in self.lists:
            raise KeyError(f'list {key} was never sent to this worker')
        selector = self.selectors.get(key)
        if selector is None or selector.distance != distance:
            if self._centre is None:
                self._centre = hand_grasp_centre(self.hand, self.cache_dir)
            selector = GraspSelector(self.hand, self.lists[key], self._centre, distance,
                                     object_mesh=list_object_mesh(self.lists[key]))
            self.selectors[key] = selector
        return selector

    def checker(self, key: str, selector: GraspSelector) -> PickChecker:
        """Return the pick check of the list ``key`` (its MuJoCo scene built once)."""
        from ..core.picking.pick_check import PickChecker  # MuJoCo: only when asked for
        if (key, selector.distance) not in self.checkers:
            self.checkers[key, selector.distance] = PickChecker(
                self.hand, list_object_mesh(self.lists[key]), selector.axis, selector.distance,
                self.cache_dir)
        return self.checkers[key, selector.distance]

    def _select(self, job: SelectJob) -> SelectAnswer:
        selector = self.selector(job.key, job.grasp_list, job.distance)
        arm = self.arm() if job.use_arm else None
        env = Environment(job.obstacles)
        unchecked = ''
        if job.pick_checks:  # MuJoCo: imported for selections that check picks only
            from ..core.picking.pick_check import unchecked_reason
            unchecked = unchecked_reason(env)
        checker = self.checker(job.key, selector) if job.pick_checks and not unchecked \
            else None
        # The budget is the search's: models made once per list (selector, arm) are not in
        # it; the cloud's obstacle points, made per request, are.
        deadline = time.monotonic() + job.budget
        if job.cloud is not None:
            env.cloud = selector.scene_cloud(job.cloud, job.cloud_clearance, job.object_pose,
                                             env, job.cloud_margin, whole=job.use_arm)
        if checker is None:
            selection = selector.select(job.object_pose, env, job.max_count, arm, job.bases,
                                        deadline)
            selection.note = unchecked
        else:
            selection, _ = checker.check(
                selector.select(job.object_pose, env, max(job.pick_checks, job.max_count), arm,
                                job.bases, deadline), job.object_pose, env, job.max_count,
                deadline)
        names = list(arm.model.names)[1:] if arm is not None else []
        return SelectAnswer(selection, names)

    def _warm(self, job: WarmJob) -> str:
        """Build the models; returns '' or why the arm cannot be used (a warning)."""
        self.selector(job.key, job.grasp_list, job.distance)
        try:
            self.arm()
        except PlannerInputError as exc:
            return str(exc)
        return ''
