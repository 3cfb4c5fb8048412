"""Pick trials: place the object, let it settle, select, execute the first grasps.

Per trial (seeded): the object is put at the given pose turned by a random yaw about
the support's normal, lifted until its lowest point is 2 mm above the table, and let
fall and settle (at most 3 s, until it moves less than 5 mm/s and 0.05 rad/s); its
resting pose is what the selection is asked about (GraspSelector.select, the code the
node's select_grasps runs, with the support plane, the obstacles and the object's
mesh). The first
selected grasp is executed (execution.py); on failure the next, up to ``tries``, each
from the same resting state. Reported per trial: the resting pose, the ranks tried,
each outcome; overall: successes at the first try and within ``tries``, failures of
the first try by phase. Poses are world 4x4 matrices in metres.
"""
from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from ..hand.model import HandModel
from ..lists.grasp_list import Grasp
from ..selection.environment import Environment
from ..selection.selector import GraspSelector
from .execution import PickOutcome, PhaseHook, body_pose, execute, set_state
from .scene import PickScene, plane_frame

DROP_GAP = 0.002          # m above the table before it settles
SETTLE_SECONDS = 3.0
SETTLE_MIN_SECONDS = 0.3
SETTLE_SPEED = 0.005      # m/s
SETTLE_SPIN = 0.05        # rad/s
PARKED = 2.0              # m: the hand's height above the table while the object settles


@dataclass
class Trial:
    """One placement: its yaw (rad), resting pose, the grasps tried and their outcomes."""

    yaw: float
    rest_pose: np.ndarray
    settled: bool
    ranks: list[int] = field(default_factory=list)
    outcomes: list[PickOutcome] = field(default_factory=list)
    rejected: dict = field(default_factory=dict)

    @property
    def first_try(self) -> bool:
        """The first selected grasp picked the object."""
        return bool(self.outcomes) and self.outcomes[0].success

    @property
    def picked(self) -> bool:
        """One of the grasps tried picked it."""
        return any(o.success for o in self.outcomes)

    @property
    def first_failure(self) -> str:
        """'' on a first-try success, 'no grasp' when none was selected, else the phase."""
        return self.outcomes[0].failure if self.outcomes else 'no grasp'

    def to_dict(self) -> dict:
        """JSON-ready fields (the resting pose as position and x, y, z, w quaternion)."""
        return {'yaw': round(self.yaw, 5), 'settled': self.settled,
                'rest_position': [round(float(v), 5) for v in self.rest_pose[:3, 3]],
                'rest_orientation': [round(float(v), 6) for v in
                                     Rotation.from_matrix(self.rest_pose[:3, :3]).as_quat()],
                'ranks': self.ranks, 'outcomes': [o.to_dict() for o in self.outcomes],
                'rejected': dict(self.rejected), 'first_try': self.first_try,
                'picked': self.picked}


@dataclass
class PickReport:
    """The trials of one list in one scene, and their summary."""

    trials: list[Trial]
    tries: int

    def summary(self) -> dict:
        """Count trials, first-try and within-``tries`` picks, first failures by phase.

        ``first_try_slipped_while_lifted``: first tries that failed only because the
        object moved in the hand while it was lifted (a measure of the hold alone, as
        before, counted them picks).
        """
        n = len(self.trials)
        first = sum(t.first_try for t in self.trials)
        within = sum(t.picked for t in self.trials)
        failures = Counter(t.first_failure for t in self.trials if not t.first_try)
        # First tries that turned or slipped in the hand while lifted, held in the hold.
        lifted = sum(not t.first_try and t.outcomes[0].held_in_hold_only
                     for t in self.trials if t.outcomes)
        return {'trials': n, 'first_try': first, 'within_tries': within, 'tries': self.tries,
                'first_try_slipped_while_lifted': lifted,
                'first_try_rate': round(first / n, 4) if n else 0.0,
                'within_tries_rate': round(within / n, 4) if n else 0.0,
                'first_failures': dict(sorted(failures.items()))}


def settle(scene: PickScene, pose: np.ndarray, vertices: np.ndarray) -> tuple[np.ndarray, bool]:
    """Drop the object from ``pose`` (lowest point 2 mm above the table); its resting pose.

    ``vertices``: the object's points (object frame, m). Returns the pose and whether it
    came to rest within the time allowed.
    """
    up = np.asarray(scene.support.params[:3], float)
    up /= np.linalg.norm(up)
    top = plane_frame(scene.support)
    lowest = float(np.min((vertices @ pose[:3, :3].T + pose[:3, 3]) @ up))
    start = pose.copy()
    start[:3, 3] += up * (float(top[:3, 3] @ up) + DROP_GAP - lowest)
    parked = np.eye(4)
    parked[:3, 3] = start[:3, 3] + up * PARKED
    hand = scene.hand
    set_state(scene, start, parked, hand.open_q)
    m, d = scene.model, scene.data
    dofs = slice(m.jnt_dofadr[m.joint('object_root').id],
                 m.jnt_dofadr[m.joint('object_root').id] + 6)
    dt = m.opt.timestep
    for k in range(1, round(SETTLE_SECONDS / dt) + 1):
        mujoco.mj_step(m, d)
        if k * dt >= SETTLE_MIN_SECONDS and k % 10 == 0:
            v = d.qvel[dofs]
            if np.linalg.norm(v[:3]) < SETTLE_SPEED and np.linalg.norm(v[3:]) < SETTLE_SPIN:
                return body_pose(scene, scene.object_body), True
    return body_pose(scene, scene.object_body), False


def yawed(pose: np.ndarray, normal: np.ndarray, yaw: float) -> np.ndarray:
    """``pose`` turned by ``yaw`` (rad) about the axis ``normal`` through its origin."""
    out = pose.copy()
    out[:3, :3] = Rotation.from_rotvec(np.asarray(normal, float) / np.linalg.norm(normal)
                                       * yaw).as_matrix() @ pose[:3, :3]
    return out


Progress = Callable[[int, int, int], None]  # (trials done, total, first-try picks)


def run_trials(scene: PickScene, selector: GraspSelector, env: Environment,
               object_pose: np.ndarray, vertices: np.ndarray, trials: int, seed: int,
               tries: int = 3, progress: Progress | None = None,
               on_phase: PhaseHook | None = None) -> PickReport:
    """Run ``trials`` seeded placements of the object (module doc); the report.

    ``object_pose``: where the object is put (world) before yaw and settling;
    ``on_phase``: called after each phase of the first trial's first grasp (pictures).
    """
    rng = np.random.default_rng(seed)
    up = np.asarray(scene.support.params[:3], float)
    out = PickReport([], tries)
    if progress is not None:
        progress(0, trials, 0)
    for t in range(trials):
        yaw = float(rng.uniform(-np.pi, np.pi))
        rest, settled = settle(scene, yawed(object_pose, up, yaw), vertices)
        selection = selector.select(rest, env, tries)
        trial = Trial(yaw, rest, settled, rejected=dict(selection.rejected))
        for rank, outcome in try_grasps(scene, selector, selection.grasps, rest,
                                        on_phase if t == 0 else None):
            trial.ranks.append(rank)
            trial.outcomes.append(outcome)
        out.trials.append(trial)
        if progress is not None:
            progress(t + 1, trials, sum(x.first_try for x in out.trials))
    return out


def try_grasps(scene: PickScene, selector: GraspSelector, grasps: list, rest: np.ndarray,
               on_phase: PhaseHook | None = None) -> list[tuple[int, PickOutcome]]:
    """Execute selected grasps in order, each from the object at ``rest``, until one picks.

    ``grasps``: a selection's (world palm poses, the selector's approach); returns each
    tried grasp's rank and outcome. ``on_phase``: called after each phase of the first.
    """
    out = []
    for i, chosen in enumerate(grasps):
        q_grasp, q_pre, q_squeeze = grasp_postures(scene.hand, chosen.grasp)
        outcome = execute(scene, rest, chosen.palm_pose, selector.axis, selector.distance,
                          q_pre, q_grasp, q_squeeze, on_phase if i == 0 else None)
        out.append((chosen.rank, outcome))
        if outcome.success:
            break
    return out


def grasp_postures(hand: HandModel, grasp: Grasp) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(grasp, pre-grasp, squeeze) configurations of a grasp (rad, configuration order).

    The pre-grasp: the grasp's (a selected grasp carries the one its approach was checked
    with), else the hand's open posture; the squeeze: the list's, else the grasp posture
    (a version 1 list).
    """
    q = hand.configuration(grasp.joint_names, grasp.joint_positions)
    tight = (hand.configuration(grasp.joint_names, grasp.squeeze_positions)
             if grasp.squeeze_positions is not None else q)
    pre = (hand.configuration(grasp.joint_names, grasp.pre_grasp_positions)
           if grasp.pre_grasp_positions is not None else hand.open_q.copy())
    return q, pre, tight
