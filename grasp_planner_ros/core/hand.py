"""Hand model: URDF + hand description -> fingers, forward/inverse kinematics.

Kinematics come from pinocchio, built without mimic support so that the
configuration vector ``q`` holds every non-fixed URDF joint (the values the
grasp list reports); mimic joints are kept consistent here, and folded into each
finger's Jacobian through a selection matrix. All positions are in metres in the
root (palm) link frame.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import PlannerInputError
from .hand_description import HandDescription, load_hand_description
from .resources import SHIPPED_HANDS, resolve_shipped
from .urdf import UrdfInfo, read_urdf


IK_DAMPING = 1e-6 * np.eye(3)  # damped least squares (m^2): steps stay finite at singularities
IK_TOLERANCE = 5e-4  # m, largest tip-centre error of an IK solution
_STALL = 0.95 ** 2  # IK gives up when a step leaves more than 95 % of the error


def _solve3(gram: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve (gram + IK_DAMPING) x = rhs for a 3 x 3 gram, by Cramer's rule.

    numpy's solve costs ~14 us a call in overhead; this is the IK's inner loop.
    """
    (a, b, c), (d, e, f), (g, h, i) = gram.tolist()
    damp = float(IK_DAMPING[0, 0])
    a, e, i = a + damp, e + damp, i + damp
    x, y, z = rhs.tolist()
    c1, c2, c3 = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * c1 + b * c2 + c * c3
    return np.array(((x * c1 + y * (c * h - b * i) + z * (b * f - c * e)) / det,
                     (x * c2 + y * (a * i - c * g) + z * (c * d - a * f)) / det,
                     (x * c3 + y * (b * g - a * h) + z * (a * e - b * d)) / det))


@dataclass
class Finger:
    """A finger as the planner uses it.

    ``cols``: indices in ``q`` of its actuated joints; ``select``: nq x k matrix
    mapping actuated velocities to all joint velocities (mimics included);
    ``flex``: indices (into the actuated joints) of the flexion joints, i.e. all
    but the abduction joint; ``lower``/``upper``: actuated joint limits (rad).
    """

    name: str
    joints: tuple[str, ...]
    cols: np.ndarray
    select: np.ndarray
    flex: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    tip_frame: int
    tip_link: str
    tip_radius: float
    links: tuple[str, ...]
    link_frames: tuple[int, ...]


class HandModel:
    """Kinematic model of a hand from its description (see hand_description)."""

    def __init__(self, desc: HandDescription) -> None:
        self.desc = desc
        self.name = desc.name
        self.urdf_path = desc.urdf
        self.urdf: UrdfInfo = read_urdf(desc.urdf)
        try:
            self.model = pin.buildModelFromXML(desc.urdf.read_text())
        except (RuntimeError, ValueError) as exc:
            raise PlannerInputError(str(desc.urdf), f'pinocchio cannot build the model: {exc}')
        self.data = self.model.createData()
        where = str(desc.path)
        if desc.root_link not in self.urdf.links:
            raise PlannerInputError(where, f'root_link {desc.root_link!r} is not a link of '
                                    f'{desc.urdf.name}')
        if self.urdf.parent_joint_of(desc.root_link) is not None:
            raise PlannerInputError(where, f'root_link {desc.root_link!r} is not the URDF root')
        self.joint_names: list[str] = list(self.model.names)[1:]
        for name in self.joint_names:
            jtype = self.urdf.joint_type.get(name)
            if jtype not in ('revolute', 'prismatic'):
                raise PlannerInputError(str(desc.urdf), f'joint {name!r} has type {jtype!r}; '
                                        'only revolute and prismatic joints are supported')
        self._index = {n: self.model.joints[self.model.getJointId(n)].idx_q
                       for n in self.joint_names}
        self.lower = np.array([self.urdf.limits[n][0] for n in self.joint_names])
        self.upper = np.array([self.urdf.limits[n][1] for n in self.joint_names])
        self.fingers: list[Finger] = [self._finger(f) for f in desc.fingers]
        thumb_first = sorted(self.fingers, key=lambda f: f.name != desc.thumb)
        self.fingers = thumb_first
        self._check_joint_roles(where)
        mimics = list(self.urdf.mimic.items())
        for name, mim in mimics:
            if mim.joint not in self._index or name not in self._index:
                raise PlannerInputError(str(desc.urdf), f'mimic joint {name!r} follows '
                                        f'{mim.joint!r}, which is not a movable joint')
        self._mimic_dst = np.array([self._index[n] for n, _ in mimics], dtype=int)
        self._mimic_src = np.array([self._index[m.joint] for _, m in mimics], dtype=int)
        self._mimic_mul = np.array([m.multiplier for _, m in mimics])
        self._mimic_off = np.array([m.offset for _, m in mimics])
        self._link_frames = [(n, self.model.getFrameId(n)) for n in self.urdf.links]
        self.rest_q = self._configuration(desc.rest, 'rest')
        self.open_q = self._configuration(desc.open, 'open')

    # -- construction helpers -------------------------------------------------
    def _joint(self, name: str, where: str) -> int:
        if name not in self._index:
            raise PlannerInputError(where, f'joint {name!r} is not a movable joint of '
                                    f'{self.urdf_path.name}')
        return self._index[name]

    def _finger(self, fd) -> Finger:
        where = f'{self.desc.path}: finger {fd.name!r}'
        cols = np.array([self._joint(j, where) for j in fd.joints], dtype=int)
        for j in fd.joints:
            if j in self.urdf.mimic:
                raise PlannerInputError(where, f'joint {j!r} is a mimic joint; list the joint '
                                        'it follows instead')
        if fd.tip_link not in self.urdf.links:
            raise PlannerInputError(where, f'tip_link {fd.tip_link!r} is not a link of '
                                    f'{self.urdf_path.name}')
        select = np.zeros((self.model.nq, len(cols)))
        select[cols, np.arange(len(cols))] = 1.0
        for mim_name, mim in self.urdf.mimic.items():
            if mim.joint in fd.joints:
                select[self._index[mim_name], fd.joints.index(mim.joint)] = mim.multiplier
        flex = np.array([i for i, j in enumerate(fd.joints) if j != fd.abduction_joint], int)
        links = self._chain_links(fd.tip_link, set(fd.joints), where)
        return Finger(fd.name, fd.joints, cols, select, flex, self.lower[cols], self.upper[cols],
                      self.model.getFrameId(fd.tip_link), fd.tip_link, fd.tip_radius, links,
                      tuple(self.model.getFrameId(n) for n in links))

    def _chain_links(self, tip: str, joints: set[str], where: str) -> tuple[str, ...]:
        """Links moved by the finger's joints: from its first actuated joint down to any leaf."""
        link, first = tip, None
        while (joint := self.urdf.parent_joint_of(link)) is not None:
            if joint in joints:
                first = joint
            link = self.urdf.joint_parent[joint]
        if first is None:
            raise PlannerInputError(where, f'tip_link {tip!r} is not moved by the finger joints')
        return tuple(sorted(self.urdf.descendants({self.urdf.joint_child[first]})))

    def _check_joint_roles(self, where: str) -> None:
        for name in self.desc.fixed_joints:
            self._joint(name, where)
        owned = {j for f in self.fingers for j in f.joints}
        for name in self.joint_names:
            if name not in owned and name not in self.urdf.mimic \
                    and name not in self.desc.fixed_joints:
                raise PlannerInputError(where, f'joint {name!r} belongs to no finger and is not '
                                        'in fixed_joints')

    def _configuration(self, values: dict[str, float], label: str) -> np.ndarray:
        q = np.clip(np.zeros(self.model.nq), self.lower, self.upper)
        for name, value in {**values, **self.desc.fixed_joints}.items():
            q[self._joint(name, f'{self.desc.path}: {label}')] = value
        self.apply_mimic(q)
        if np.any(q < self.lower - 1e-9) or np.any(q > self.upper + 1e-9):
            bad = [n for n, v, lo, hi in zip(self.joint_names, q, self.lower, self.upper)
                   if not lo - 1e-9 <= v <= hi + 1e-9]
            raise PlannerInputError(str(self.desc.path), f'{label} configuration is outside the '
                                    f'URDF limits for {bad}')
        return q

    # -- configurations ---------------------------------------------------------
    def apply_mimic(self, q: np.ndarray) -> None:
        """Set every mimic joint of ``q`` (a vector or rows of them, in place) from its leader."""
        if len(self._mimic_dst):
            q[..., self._mimic_dst] = self._mimic_mul * q[..., self._mimic_src] + self._mimic_off

    def configuration(self, names: list[str], values: list[float]) -> np.ndarray:
        """Rest configuration with the named joints set to ``values`` (rad); others ignored.

        Used for the joint state of a grasp: every non-fixed joint, mimic joints included.
        """
        q = self.rest_q.copy()
        for name, value in zip(names, values):
            if name in self._index:
                q[self._index[name]] = value
        return q

    def with_finger(self, q: np.ndarray, finger: Finger, values: np.ndarray) -> np.ndarray:
        """Copy of ``q`` with the finger's actuated joints set to ``values`` (mimics follow)."""
        out = q.copy()
        out[finger.cols] = values
        self.apply_mimic(out)
        return out

    # -- kinematics ---------------------------------------------------------------
    def tip_position(self, q: np.ndarray, finger: Finger) -> np.ndarray:
        """Fingertip sphere centre (m, root frame) at configuration ``q``."""
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacement(self.model, self.data, finger.tip_frame)
        return self.data.oMf[finger.tip_frame].translation.copy()

    def tip_jacobian(self, q: np.ndarray, finger: Finger) -> np.ndarray:
        """3 x k Jacobian of the tip centre (root frame) w.r.t. the finger's actuated joints."""
        jac = pin.computeFrameJacobian(self.model, self.data, q, finger.tip_frame,
                                       pin.LOCAL_WORLD_ALIGNED)[:3]
        return jac @ finger.select

    def finger_ik(self, q: np.ndarray, finger: Finger, target: np.ndarray,
                  seed: np.ndarray, tol: float = IK_TOLERANCE, iterations: int = 12
                  ) -> np.ndarray | None:
        """Actuated joint values placing the tip centre at ``target`` (m, root frame).

        Damped least squares from ``seed`` within the joint limits; returns None when
        the residual stays above ``tol`` (m), or stops shrinking by 5 % a step (a
        target beyond the limits: the clipped steps stall there).
        """
        values = seed.copy()
        full = q.copy()
        model, data, fid = self.model, self.data, finger.tip_frame
        lower, upper = finger.lower, finger.upper
        last = np.inf
        for _ in range(iterations):
            full[finger.cols] = values
            self.apply_mimic(full)
            jac = pin.computeFrameJacobian(model, data, full, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
            err = target - data.oMf[fid].translation
            size = err @ err
            if size < tol * tol:
                return values
            if size > _STALL * last:
                return None
            last = size
            jac = jac @ finger.select
            step = jac.T @ _solve3(jac @ jac.T, err)
            values = np.minimum(np.maximum(values + step, lower), upper)
        full[finger.cols] = values
        self.apply_mimic(full)
        err = target - self.tip_position(full, finger)
        return values if err @ err < tol * tol else None

    def finger_link_poses(self, q: np.ndarray, finger: Finger) -> dict[str, np.ndarray]:
        """4x4 pose (root frame, m) of the links the finger moves, at configuration ``q``."""
        pin.forwardKinematics(self.model, self.data, q)
        out = {}
        for name, fid in zip(finger.links, finger.link_frames):
            pin.updateFramePlacement(self.model, self.data, fid)
            out[name] = self.data.oMf[fid].homogeneous
        return out

    def link_poses(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """4x4 pose (root frame, m) of every link at configuration ``q``."""
        pin.framesForwardKinematics(self.model, self.data, q)
        oMf = self.data.oMf
        return {name: oMf[fid].homogeneous for name, fid in self._link_frames}


def load_hand(path: str | Path) -> HandModel:
    """Load a hand from its description YAML (a path or a shipped hand's name)."""
    return HandModel(load_hand_description(resolve_hand_path(path)))


def resolve_hand_path(path: str | Path) -> Path:
    """Resolve a shipped hand's name ('sah_right', 'tri_finger') or a description path."""
    return resolve_shipped(SHIPPED_HANDS, path)
