"""One selected grasp executed in a pick scene (scene.py): approach, close, lift, hold.

The phases, with the wrist (mocap) moving the hand and the object resting on the table:
1. approach: the hand in the selected grasp's pre-grasp posture (the one the selection
   checked the approach with) from the pre-grasp pose, ``distance`` back along the approach axis,
   straight to the grasp pose (1 s for 0.1 m, a minimum-jerk profile as an arm's
   trajectory has: no jolt at start or stop); then the arm stops for 0.1 s.
2. close: the fingers driven from the pre-grasp to the grasp posture (20 x 10 steps), then
   to the list's squeeze posture (10 x 10 steps).
3. lift: the wrist rises 0.10 m along the support's normal in 1 s (minimum jerk).
4. hold: 2 s at the top.
The pick succeeds when the object rose with the hand by at least 0.08 m, slipped less
than 0.02 m and turned less than 15 degrees relative to the palm from the closed,
squeezed grasp to the end of the hold (an object that turns in the hand while it is
lifted is not held as it was grasped; the hold alone is reported beside it), was
pushed less than 0.01 m before the fingers closed, and the hand never pressed into the
table deeper than 2 mm (a force-limited arm stops there), and, among neighbours
(clutter.py), left every one of them within 0.01 m of where it rested. The first
failing check names the phase: 'table' (the hand ran into the table), 'approach' (it
knocked the object), 'closing' (the closing fingers pushed it more than 0.02 m away),
'lift' (it stayed behind: the grip is too weak for its weight), 'slip' (it slipped or
turned in the hand while lifted or held) or 'neighbour' (a neighbour was moved). Poses
are world 4x4 matrices in metres.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from .scene import PickScene

APPROACH_SPEED = 0.10     # m/s
STOP_SECONDS = 0.1        # s: the arm at rest at the grasp pose before the fingers close
LIFT_HEIGHT = 0.10        # m
LIFT_SECONDS = 1.0
HOLD_SECONDS = 2.0
MAX_PUSH = 0.01           # m: object moved before the fingers closed
MAX_CLOSING_PUSH = 0.02   # m: object moved while they closed
MIN_RISE = 0.08           # m
MAX_SLIP = 0.02           # m, relative to the palm during the hold
MAX_TURN_DEG = 15.0
MAX_TABLE_DEPTH = 0.002   # m
MAX_NEIGHBOUR_SHIFT = 0.01  # m: how far a neighbour may be moved
PHASES = ('table', 'approach', 'closing', 'lift', 'slip', 'neighbour')
_CLOSE, _SQUEEZE, _STAGE_STEPS = 20, 10, 10

PhaseHook = Callable[[str, PickScene], None]  # called after each phase (e.g. a picture)


@dataclass(frozen=True)
class PickOutcome:
    """What happened to one executed grasp (module doc); lengths in m, turn in degrees."""

    success: bool
    failure: str          # '' on success, else one of PHASES
    pushed: float         # object moved by the approach
    closing_shift: float  # object moved while the fingers closed
    rise: float           # object's rise at the end of the hold
    slip: float           # object moved relative to the palm, closed grasp to end of hold
    turn_deg: float       # and turned (degrees)
    table_depth: float    # deepest hand-table contact before the lift
    neighbour_shift: float = 0.0  # farthest a neighbour moved (clutter)
    hold_slip: float = 0.0        # the same two during the hold alone
    hold_turn_deg: float = 0.0

    @property
    def held_in_hold_only(self) -> bool:
        """Whether a measure of the hold alone would have counted this a pick.

        True for a success and for a 'slip' that happened while the object was lifted.
        """
        return self.success or (self.failure == 'slip' and self.rise >= MIN_RISE
                                and self.hold_slip < MAX_SLIP
                                and self.hold_turn_deg < MAX_TURN_DEG)

    def to_dict(self) -> dict:
        """JSON-ready fields."""
        return {k: (round(v, 5) if isinstance(v, float) else v) for k, v in asdict(self).items()}


def _quat_wxyz(rotation: np.ndarray) -> np.ndarray:
    return Rotation.from_matrix(rotation).as_quat()[[3, 0, 1, 2]]


def set_state(scene: PickScene, object_pose: np.ndarray, palm: np.ndarray,
              q: np.ndarray) -> None:
    """Reset the scene: the object at rest at ``object_pose``, the hand at ``palm`` in ``q``."""
    m, d = scene.model, scene.data
    mujoco.mj_resetData(m, d)
    d.qpos[scene.object_q:scene.object_q + 3] = object_pose[:3, 3]
    d.qpos[scene.object_q + 3:scene.object_q + 7] = _quat_wxyz(object_pose[:3, :3])
    place_wrist(scene, palm)
    d.qpos[scene.root:scene.root + 3] = palm[:3, 3]
    d.qpos[scene.root + 3:scene.root + 7] = d.mocap_quat[0]
    d.qpos[scene.qadr] = q
    d.ctrl[:] = q[scene.act]
    for adr, pose in zip(scene.neighbour_q, scene.neighbour_rest or ()):
        d.qpos[adr:adr + 3] = pose[:3, 3]
        d.qpos[adr + 3:adr + 7] = _quat_wxyz(pose[:3, :3])
    mujoco.mj_forward(m, d)


def neighbour_shift(scene: PickScene) -> float:
    """How far (m) the farthest-moved neighbour is from its resting position now."""
    if not scene.neighbour_rest:
        return 0.0
    return max(float(np.linalg.norm(scene.data.xpos[b] - pose[:3, 3]))
               for b, pose in zip(scene.neighbour_bodies, scene.neighbour_rest))


def place_wrist(scene: PickScene, palm: np.ndarray) -> None:
    """Move the wrist (mocap) to the world pose ``palm``."""
    scene.data.mocap_pos[0] = palm[:3, 3]
    scene.data.mocap_quat[0] = _quat_wxyz(palm[:3, :3])


def body_pose(scene: PickScene, body: int) -> np.ndarray:
    """World pose (4x4) of a body's frame now."""
    pose = np.eye(4)
    pose[:3, :3] = scene.data.xmat[body].reshape(3, 3)
    pose[:3, 3] = scene.data.xpos[body]
    return pose


def in_palm(scene: PickScene, body: int) -> np.ndarray:
    """Pose (4x4) of a body in the palm's frame now."""
    return np.linalg.inv(body_pose(scene, scene.palm_body)) @ body_pose(scene, body)


def moved(before: np.ndarray, after: np.ndarray) -> tuple[float, float]:
    """How far (m) and by how much (degrees) a pose in the palm frame moved."""
    turn = Rotation.from_matrix(before[:3, :3].T @ after[:3, :3]).as_rotvec()
    return (float(np.linalg.norm(after[:3, 3] - before[:3, 3])),
            math.degrees(float(np.linalg.norm(turn))))


def table_depth(scene: PickScene) -> float:
    """Deepest contact (m) between the hand and the table now (0 when none)."""
    d = scene.data
    if d.ncon == 0:
        return 0.0
    g1, g2 = d.contact.geom1[:d.ncon], d.contact.geom2[:d.ncon]
    table, hand = list(scene.table_geoms), list(scene.hand_geoms)
    mask = (np.isin(g1, table) & np.isin(g2, hand)) | (np.isin(g2, table) & np.isin(g1, hand))
    return float(max(0.0, -d.contact.dist[:d.ncon][mask].min())) if mask.any() else 0.0


def _steps(seconds: float, timestep: float) -> int:
    return max(1, round(seconds / timestep))


def minimum_jerk(t: float) -> float:
    """Return the share of a straight move done at time share ``t`` in [0, 1].

    The quintic minimum-jerk profile: no speed and no acceleration at either end.
    """
    return t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)


def execute(scene: PickScene, object_pose: np.ndarray, palm: np.ndarray,
            approach_axis: np.ndarray, distance: float, q_pre: np.ndarray,
            q_grasp: np.ndarray, q_squeeze: np.ndarray,
            on_phase: PhaseHook | None = None) -> PickOutcome:
    """Execute one grasp (module doc) on the object resting at ``object_pose``.

    ``palm``: the grasp's palm pose (world); ``approach_axis``: unit approach direction
    in the palm frame (the selection's); ``distance``: the pre-grasp retreat (m);
    joint vectors in the hand's configuration order (rad).
    """
    m, d = scene.model, scene.data
    dt = m.opt.timestep
    axis = np.asarray(approach_axis, float) / np.linalg.norm(approach_axis)
    start = palm.copy()
    start[:3, 3] = palm[:3, 3] - palm[:3, :3] @ axis * distance
    set_state(scene, object_pose, start, q_pre)
    body = scene.object_body
    com0 = d.xipos[body].copy()
    deepest = 0.0
    hook = on_phase or (lambda name, s: None)
    hook('pre-grasp', scene)

    def outcome(failure: str, **values: float) -> PickOutcome:
        fields = {'pushed': 0.0, 'closing_shift': 0.0, 'rise': 0.0, 'slip': 0.0,
                  'turn_deg': 0.0, **values, 'table_depth': deepest,
                  'neighbour_shift': neighbour_shift(scene)}
        if not failure and fields['neighbour_shift'] > MAX_NEIGHBOUR_SHIFT:
            failure = 'neighbour'
        return PickOutcome(not failure, failure, **fields)

    n = _steps(distance / APPROACH_SPEED, dt)
    waypoint = start.copy()
    for k in range(1, n + 1):
        waypoint[:3, 3] = start[:3, 3] + (palm[:3, 3] - start[:3, 3]) * minimum_jerk(k / n)
        place_wrist(scene, waypoint)
        mujoco.mj_step(m, d)
        if k % 5 == 0:
            deepest = max(deepest, table_depth(scene))
    mujoco.mj_step(m, d, nstep=_steps(STOP_SECONDS, dt))
    deepest = max(deepest, table_depth(scene))
    hook('approach', scene)
    pushed = float(np.linalg.norm(d.xipos[body] - com0))
    if deepest > MAX_TABLE_DEPTH:
        return outcome('table', pushed=pushed)
    if pushed > MAX_PUSH:
        return outcome('approach', pushed=pushed)
    com1 = d.xipos[body].copy()
    for begin, end, stages in ((q_pre, q_grasp, _CLOSE), (q_grasp, q_squeeze, _SQUEEZE)):
        for k in range(1, stages + 1):
            d.ctrl[:] = (begin + (end - begin) * k / stages)[scene.act]
            mujoco.mj_step(m, d, nstep=_STAGE_STEPS)
            deepest = max(deepest, table_depth(scene))
    hook('close', scene)
    closed = in_palm(scene, body)
    shift = float(np.linalg.norm(d.xipos[body] - com1))
    if deepest > MAX_TABLE_DEPTH:
        return outcome('table', pushed=pushed, closing_shift=shift)
    if shift > MAX_CLOSING_PUSH:
        return outcome('closing', pushed=pushed, closing_shift=shift)
    up = np.asarray(scene.support.params[:3], float)
    up /= np.linalg.norm(up)
    base = palm.copy()
    n = _steps(LIFT_SECONDS, dt)
    for k in range(1, n + 1):
        base[:3, 3] = palm[:3, 3] + up * LIFT_HEIGHT * minimum_jerk(k / n)
        place_wrist(scene, base)
        mujoco.mj_step(m, d)
    hook('lift', scene)
    rise = float((d.xipos[body] - com0) @ up)
    if rise < MIN_RISE:
        return outcome('lift', pushed=pushed, closing_shift=shift, rise=rise)
    lifted = in_palm(scene, body)
    mujoco.mj_step(m, d, nstep=_steps(HOLD_SECONDS, dt))
    hook('hold', scene)
    held = in_palm(scene, body)
    rise = float((d.xipos[body] - com0) @ up)
    slip, turn = moved(closed, held)
    hold_slip, hold_turn = moved(lifted, held)
    values = {'pushed': pushed, 'closing_shift': shift, 'rise': rise, 'slip': slip,
              'turn_deg': turn, 'hold_slip': hold_slip, 'hold_turn_deg': hold_turn}
    if rise < MIN_RISE or slip >= MAX_SLIP or turn >= MAX_TURN_DEG:
        return outcome('slip', **values)
    return outcome('', **values)
