"""Physics validation of grasps in MuJoCo, with the DexGraspBench protocol.

shared/SIM_PROTOCOL.md: per grasp and per load direction (-x, +x, -y, +y, -z, +z, in
that order, stopping at the first failure): reset to the pre-grasp (hand at the palm
pose, fingers opened: the list's pre-grasp posture, postures.py), drive the position
actuators to the grasp posture in 10 increments of 10 steps, then to the list's squeeze
posture the same way (a stated force per contact), then push the object with 10 x its
mass in newtons along the direction for 10 x 50 steps. A power grasp (the palm is one
of its contacts) starts with the palm ``PALM_BACK_OFF`` back along the grasp's approach
and the wrist comes in with the fingers during the first stage: DexGraspBench's
pre-grasp is a whole configuration, wrist included, and the opened fingers clear the
object where the palm, which touches at the grasp pose, would not (the simulated object,
its convex parts, is about 1.6 mm fatter than the mesh the planner touches, so a palm
held there from the start pushes the free object off before the fingers close); it stays
at the grasp pose where the hand would sit deeper in the object backed off. The grasp
holds in that direction when the object's centre of mass moved less than 5 cm and it
turned less than 15 degrees. A grasp succeeds when it holds in all six. A grasp whose
hand penetrates the object by more than 1 cm at the grasp posture fails outright.
Also measured: how many of the listed contacts have a MuJoCo contact between the link
the contact names (the finger's tip for a version 2 list) and the object within 5 mm of
the listed point after the squeeze. The
simulator never sees the planner's contact model: hand from the URDF's collision
geometry, object from its convex decomposition (mjcf.py, convex.py). A change to the
replay bumps base/options.REPLAY_REVISION (validated lists are cached by it).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import mujoco
import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from ..hand.model import HandModel
from ..hand.postures import squeeze_and_pre_grasp
from ..lists.grasp_list import Grasp
from .mjcf import OBJECT_MASS, SimModel, validation_model

DIRECTIONS = ((-1, 0, 0), (1, 0, 0), (0, -1, 0), (0, 1, 0), (0, 0, -1), (0, 0, 1))
LOAD_PER_KG = 10.0        # N per kg of object mass
MAX_SHIFT = 0.05          # m
MAX_TURN_DEG = 15.0
MAX_PENETRATION = 0.01    # m
TOUCH_DISTANCE = 0.005    # m, a listed contact counts as touched within this distance
PALM_BACK_OFF = 0.01      # m, a power grasp's pre-grasp palm behind its grasp pose
_STAGE, _STEPS, _LOAD_STEPS = 10, 10, 500


@dataclass(frozen=True)
class GraspOutcome:
    """Result of one grasp replayed in MuJoCo.

    Success, directions held (0..6), worst shift (m) and turn (deg), deepest
    penetration at the grasp posture (m), listed contacts touched and listed.
    """

    success: bool
    directions_held: int
    max_shift: float
    max_turn_deg: float
    penetration: float
    tips_touching: int
    contacts: int

    def to_dict(self) -> dict:
        """JSON-ready fields (the grasp list's ``physics`` entry)."""
        return {k: (round(v, 6) if isinstance(v, float) else v) for k, v in asdict(self).items()}


def pre_grasp_pose(grasp: Grasp, palm: np.ndarray) -> np.ndarray:
    """Return the wrist's pose at the pre-grasp (4x4, object frame, m): ``palm`` (the grasp's).

    A power grasp's is ``PALM_BACK_OFF`` back along its approach (module doc), a new
    matrix; a list without approaches (version 1) keeps the palm pose.
    """
    if not grasp.palm_touches or grasp.approach is None:
        return palm
    start = palm.copy()
    start[:3, 3] -= PALM_BACK_OFF * np.asarray(grasp.approach['direction'], float)
    return start


class PhysicsValidator:
    """One MuJoCo model of a hand and an object; replays grasps of a list (module doc)."""

    def __init__(self, hand: HandModel, parts: list[trimesh.Trimesh],
                 mass: float = OBJECT_MASS, cache_dir: Path | None = None) -> None:
        self.hand, self.mass = hand, mass
        self._load(validation_model(hand, parts, mass, cache_dir), len(parts))

    def _load(self, sim: SimModel, n_parts: int) -> None:
        """Compile ``sim`` and index its joints, bodies and geoms."""
        hand = self.hand
        self.model = mujoco.MjModel.from_xml_string(sim.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in hand.joint_names])
        self._root = m.jnt_qposadr[m.joint('hand_root').id]
        self._obj_q = m.jnt_qposadr[m.joint('object_root').id]
        self._obj = m.body('object').id
        self._act = np.array([hand.joint_names.index(n) for n in sim.actuated])
        self._object_geoms = {m.geom(f'object__{i}').id for i in range(n_parts)}
        self._tip_geoms = {f: {m.geom(g).id for g in names}
                           for f, names in sim.finger_geoms.items()}
        self._link_geoms = {link: {m.geom(g).id for g in names}
                            for link, names in sim.link_geoms.items()}
        self._hand_geoms = set(range(m.ngeom)) - self._object_geoms

    def _reset(self, q: np.ndarray, palm: np.ndarray) -> None:
        d = self.data
        mujoco.mj_resetData(self.model, d)
        quat = Rotation.from_matrix(palm[:3, :3]).as_quat()[[3, 0, 1, 2]]
        d.qpos[self._root:self._root + 3] = palm[:3, 3]
        d.qpos[self._root + 3:self._root + 7] = quat
        d.mocap_pos[0], d.mocap_quat[0] = palm[:3, 3], quat
        d.qpos[self._obj_q:self._obj_q + 7] = (0, 0, 0, 1, 0, 0, 0)
        d.qpos[self._qadr] = q
        d.ctrl[:] = q[self._act]
        mujoco.mj_forward(self.model, d)

    def _drive(self, start: np.ndarray, end: np.ndarray,
               wrist: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        """Drive the actuators from ``start`` to ``end``; ``wrist``: the mocap's (from, to)."""
        d = self.data
        for k in range(1, _STAGE + 1):
            d.ctrl[:] = (start + (end - start) * k / _STAGE)[self._act]
            if wrist is not None:
                d.mocap_pos[0] = wrist[0] + (wrist[1] - wrist[0]) * k / _STAGE
            mujoco.mj_step(self.model, d, nstep=_STEPS)

    def _penetration(self) -> float:
        d, deepest = self.data, 0.0
        for c in d.contact[:d.ncon]:
            pair = {int(c.geom1), int(c.geom2)}
            if pair & self._object_geoms and pair & self._hand_geoms:
                deepest = max(deepest, -float(c.dist))
        return deepest

    def _touching(self, grasp: Grasp) -> int:
        d = self.data
        pose = np.eye(4)
        pose[:3, :3] = d.xmat[self._obj].reshape(3, 3)
        pose[:3, 3] = d.xpos[self._obj]
        found = 0
        for contact in grasp.contacts:
            listed = pose[:3, :3] @ np.asarray(contact.position) + pose[:3, 3]
            tips = (self._link_geoms.get(contact.link, set()) if contact.link else
                    self._tip_geoms.get(contact.finger, set()))  # a version 2 list: tips
            for c in d.contact[:d.ncon]:
                pair = {int(c.geom1), int(c.geom2)}
                if pair & tips and pair & self._object_geoms and \
                        np.linalg.norm(c.pos - listed) <= TOUCH_DISTANCE:
                    found += 1
                    break
        return found

    def _start(self, grasp: Grasp, pre: np.ndarray, palm: np.ndarray
               ) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray] | None]:
        """Return the wrist's pre-grasp pose and its path to the grasp's (None: it stays).

        pre_grasp_pose's, where the hand at the pre-grasp posture sits less deep in the
        object there than at the grasp pose (an opened finger that the back-off pushes
        into the object would fling it as the palm would have).
        """
        start = pre_grasp_pose(grasp, palm)
        if start is palm:
            return palm, None
        self._reset(pre, start)
        backed_off = self._penetration()
        self._reset(pre, palm)
        if backed_off >= self._penetration():
            return palm, None
        return start, (start[:3, 3], palm[:3, 3])

    def validate(self, grasp: Grasp) -> GraspOutcome:
        """Replay one grasp of a list (object frame) with the protocol of the module doc."""
        hand = self.hand
        q = hand.configuration(grasp.joint_names, grasp.joint_positions)
        palm = np.eye(4)
        palm[:3, :3] = Rotation.from_quat(grasp.palm_pose['orientation']).as_matrix()
        palm[:3, 3] = grasp.palm_pose['position']
        if grasp.pre_grasp_positions is not None and grasp.squeeze_positions is not None:
            pre = hand.configuration(grasp.joint_names, grasp.pre_grasp_positions)
            tight = hand.configuration(grasp.joint_names, grasp.squeeze_positions)
        else:  # a version 1 list: the postures as the planner makes them
            tight, pre = squeeze_and_pre_grasp(hand, q, palm[:3, :3],
                                               [(c.finger, -np.asarray(c.normal))
                                                for c in grasp.contacts])
        start, wrist = self._start(grasp, pre, palm)
        self._reset(q, palm)
        depth = self._penetration()
        if depth > MAX_PENETRATION:
            return GraspOutcome(False, 0, 0.0, 0.0, depth, 0, len(grasp.contacts))
        held, worst_shift, worst_turn, touching = 0, 0.0, 0.0, 0
        force = LOAD_PER_KG * self.mass
        for k, direction in enumerate(DIRECTIONS):
            self._reset(pre, start)
            self._drive(pre, q, wrist)
            self._drive(q, tight)
            if k == 0:
                touching = self._touching(grasp)
            com0 = self.data.xipos[self._obj].copy()
            rot0 = self.data.xmat[self._obj].reshape(3, 3).copy()
            self.data.xfrc_applied[self._obj, :3] = force * np.asarray(direction, float)
            mujoco.mj_step(self.model, self.data, nstep=_LOAD_STEPS)
            self.data.xfrc_applied[self._obj, :3] = 0.0
            shift = float(np.linalg.norm(self.data.xipos[self._obj] - com0))
            turn_rot = rot0.T @ self.data.xmat[self._obj].reshape(3, 3)
            turn = math.degrees(float(np.linalg.norm(Rotation.from_matrix(turn_rot).as_rotvec())))
            worst_shift, worst_turn = max(worst_shift, shift), max(worst_turn, turn)
            if not (shift < MAX_SHIFT and turn < MAX_TURN_DEG):
                break
            held += 1
        return GraspOutcome(held == len(DIRECTIONS), held, worst_shift, worst_turn, depth,
                            touching, len(grasp.contacts))
