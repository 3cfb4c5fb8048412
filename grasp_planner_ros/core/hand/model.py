"""Hand model: URDF + hand description -> fingers, forward/inverse kinematics.

Kinematics come from pinocchio, built without mimic support so that the
configuration vector ``q`` holds every non-fixed URDF joint (the values the
grasp list reports); mimic joints (chains composed to their first non-mimic joint)
are kept consistent here, and folded into each finger's Jacobian through a
selection matrix. Each finger's tip frame is an added pinocchio frame at the centre
of its fingertip sphere (fingertip.py). All positions are in metres in the root
(palm) link frame: the URDF is cut at the described root link (urdf_source.py).
"""
from __future__ import annotations

import copy
import dataclasses
import hashlib
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..base.errors import PlannerInputError
from ..base.resources import SHIPPED_HANDS, resolve_shipped
from . import closing_signs
from .description import HandDescription, load_hand_description
from .finger import Finger
from .fingertip import tip_model
from .urdf import CollisionShape, UrdfInfo, read_urdf


IK_DAMPING = 1e-6 * np.eye(3)  # damped least squares (m^2): steps stay finite at singularities
IK_TOLERANCE = 5e-4  # m, largest tip-centre error of an IK solution
IK_STALL = 0.95 ** 2  # IK gives up when a step leaves more than 95 % of the error
IK_ITERATIONS = 12  # most damped least-squares steps of an IK call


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


class HandModel:
    """Kinematic model of a hand from its description (description.py)."""

    def __init__(self, desc: HandDescription) -> None:
        self.desc = desc
        self.name = desc.name
        self.urdf_path = desc.urdf
        where = str(desc.path)
        self.urdf: UrdfInfo = read_urdf(desc.urdf, desc.urdf_args, desc.root_link, where,
                                        desc.mimic)
        try:
            self.model = pin.buildModelFromXML(self.urdf.text)
        except (RuntimeError, ValueError) as exc:
            raise PlannerInputError(str(desc.urdf), f'pinocchio cannot build the model: {exc}')
        self.data = self.model.createData()
        self.joint_names: list[str] = list(self.model.names)[1:]
        for name in self.joint_names:
            jtype = self.urdf.joint_type.get(name)
            if jtype not in ('revolute', 'prismatic'):
                raise PlannerInputError(str(desc.urdf), f'joint {name!r} has type {jtype!r}; '
                                        'only revolute, continuous and prismatic joints are '
                                        'supported')
        self._index = {n: self.model.joints[self.model.getJointId(n)].idx_q
                       for n in self.joint_names}
        self.lower = np.array([self.urdf.limits[n][0] for n in self.joint_names])
        self.upper = np.array([self.urdf.limits[n][1] for n in self.joint_names])
        self.mimic = self.urdf.resolved_mimic(str(desc.urdf))
        for name, mim in self.mimic.items():
            if mim.joint not in self._index or name not in self._index:
                raise PlannerInputError(str(desc.urdf), f'mimic joint {name!r} follows '
                                        f'{mim.joint!r}, which is not a movable joint')
        mimics = list(self.mimic.items())
        self._mimic_dst = np.array([self._index[n] for n, _ in mimics], dtype=int)
        self._mimic_src = np.array([self._index[m.joint] for _, m in mimics], dtype=int)
        self._mimic_mul = np.array([m.multiplier for _, m in mimics])
        self._mimic_off = np.array([m.offset for _, m in mimics])
        self._mimics = list(zip(self._mimic_dst.tolist(), self._mimic_src.tolist(),
                                self._mimic_mul.tolist(), self._mimic_off.tolist()))
        self.fixed_joints = self._angles(desc.fixed_joints, 'fixed_joints')
        fingers = [self._finger(f) for f in desc.fingers]
        self.fingers: list[Finger] = sorted(fingers, key=lambda f: f.name != desc.thumb)
        self._check_joint_roles(where)
        self._check_couplings(where)
        self._link_frames = [(n, self.model.getFrameId(n)) for n in self.urdf.links]
        self._frame_of = dict(self._link_frames)
        self.rest_q = self._configuration(self._angles(desc.rest, 'rest'), 'rest')
        self.open_q = self._configuration(self._angles(desc.open, 'open'), 'open')
        closing_signs.infer(self, where)
        self.free_postures = self._free_postures()
        for finger, fd in ((f, next(d for d in desc.fingers if d.name == f.name))
                           for f in self.fingers):
            self._add_tip(finger, fd, f'{where}: finger {finger.name!r}')
        self.data = self.model.createData()

    # -- construction helpers -------------------------------------------------
    def _joint(self, name: str, where: str) -> int:
        if name not in self._index:
            raise PlannerInputError(where, f'joint {name!r} is not a movable joint of '
                                    f'{self.urdf_path.name}')
        return self._index[name]

    def _angles(self, values: dict[str, float], label: str) -> dict[str, float]:
        """Convert description values to URDF units: the angle unit applies to revolute joints."""
        out = {}
        for name, value in values.items():
            self._joint(name, f'{self.desc.path}: {label}')  # a movable joint, or an error
            revolute = self.urdf.joint_type[name] == 'revolute'
            out[name] = value * (self.desc.angle_scale if revolute else 1.0)
        return out

    def _finger(self, fd) -> Finger:
        where = f'{self.desc.path}: finger {fd.name!r}'
        cols = np.array([self._joint(j, where) for j in fd.joints], dtype=int)
        for j in fd.joints:
            if j in self.mimic:
                raise PlannerInputError(where, f'joint {j!r} is a mimic joint of '
                                        f'{self.mimic[j].joint!r}; list that joint instead')
        if fd.tip_link not in self.urdf.links:
            raise PlannerInputError(where, f'tip_link {fd.tip_link!r} is not a link of '
                                    f'{self.urdf_path.name} below the root link')
        select = np.zeros((self.model.nq, len(cols)))
        select[cols, np.arange(len(cols))] = 1.0
        for mim_name, mim in self.mimic.items():
            if mim.joint in fd.joints:
                select[self._index[mim_name], fd.joints.index(mim.joint)] = mim.multiplier
        flex = np.array([i for i, j in enumerate(fd.joints) if j != fd.abduction_joint], int)
        links = self._chain_links(fd.tip_link, set(fd.joints), where)
        return Finger(fd.name, fd.joints, cols, select, flex, np.zeros(len(cols)),
                      self.lower[cols], self.upper[cols], fd.tip_link, links)

    def _add_tip(self, finger: Finger, fd, where: str) -> None:
        """Derive the finger's tip model and add a pinocchio frame at its centre."""
        finger.pad_link, shapes = self._pad_geometry(finger.tip_link)
        axis, distal = closing_signs.tip_axes(self, finger, shapes)
        finger.tip = tip_model(shapes, axis, distal, fd.tip_radius, fd.tip_centre, where)
        link = self.model.getFrameId(finger.tip_link)
        frame = self.model.frames[link]
        placement = frame.placement * pin.SE3(np.eye(3), finger.tip.centre)
        finger.tip_frame = self.model.addFrame(pin.Frame(
            f'{finger.name}_tip_centre', frame.parentJoint, link, placement,
            pin.FrameType.OP_FRAME))

    def _pad_geometry(self, tip: str) -> tuple[str, list[CollisionShape]]:
        """(pad link, its collision shapes in the ``tip`` link frame); see Finger."""
        link = tip
        while not self.urdf.shapes.get(link):
            joint = self.urdf.parent_joint_of(link)
            if joint is None or self.urdf.joint_type[joint] != 'fixed':
                return tip, []
            link = self.urdf.joint_parent[joint]
        if link == tip:
            return tip, list(self.urdf.shapes[tip])
        data = self.model.createData()  # frames are being added: self.data is too small
        pin.framesForwardKinematics(self.model, data, self.rest_q)
        oMf = data.oMf
        to_tip = (oMf[self.model.getFrameId(tip)].inverse()
                  * oMf[self.model.getFrameId(link)]).homogeneous
        return link, [dataclasses.replace(s, origin=to_tip @ s.origin)
                      for s in self.urdf.shapes[link]]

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
        owned = {j for f in self.fingers for j in f.joints}
        for name in self.joint_names:
            if name not in owned and name not in self.mimic \
                    and name not in self.fixed_joints:
                raise PlannerInputError(where, f'joint {name!r} belongs to no finger and is not '
                                        'in fixed_joints')
        for name in owned & set(self.fixed_joints):
            raise PlannerInputError(where, f'joint {name!r} is both a finger joint and in '
                                    'fixed_joints')

    def _check_couplings(self, where: str) -> None:
        """Refuse a finger joint that also moves another finger (directly or by a mimic).

        Such a joint (a spread joint driving several fingers, the opposition joint of a
        palm segment carrying fingers) cannot be placed one finger at a time; held in
        fixed_joints, it is supported.
        """
        tips = {f.tip_link: f.name for f in self.fingers}
        for f in self.fingers:
            for j in f.joints:
                driven = [j] + [m for m, mim in self.mimic.items() if mim.joint == j]
                for d in driven:
                    for tip in self.urdf.descendants({self.urdf.joint_child[d]}) & set(tips):
                        if tips[tip] == f.name:
                            continue
                        how = '' if d == j else f' through its mimic joint {d!r}'
                        raise PlannerInputError(where, f'joint {j!r} of finger {f.name!r} '
                                                f'also moves finger {tips[tip]!r}{how}; a joint '
                                                'that moves several fingers is not supported '
                                                'as a finger joint: put it in fixed_joints')

    def _configuration(self, values: dict[str, float], label: str) -> np.ndarray:
        q = np.clip(np.zeros(self.model.nq), self.lower, self.upper)
        for name, value in {**values, **self.fixed_joints}.items():
            q[self._joint(name, f'{self.desc.path}: {label}')] = value
        self.apply_mimic(q)
        if np.any(q < self.lower - 1e-9) or np.any(q > self.upper + 1e-9):
            bad = [n for n, v, lo, hi in zip(self.joint_names, q, self.lower, self.upper)
                   if not lo - 1e-9 <= v <= hi + 1e-9]
            raise PlannerInputError(str(self.desc.path), f'{label} configuration is outside the '
                                    f'URDF limits for {bad}')
        return q

    def _free_postures(self) -> list[np.ndarray]:
        """Joint vectors a finger without contact may take, in order of preference.

        The description's rest and open postures, then from open toward curled in (a
        quarter, half, three quarters of the way), curled in (every flexion joint at its
        closing-side limit) and opened as far as the limits go; abduction joints at rest.
        A finger takes the first one in which it hits nothing: fingers that are not
        needed for the grasp fold away instead of failing the frame.
        """
        limit = {}
        for side in (1, -1):
            q = self.rest_q.copy()
            for f in self.fingers:
                c = f.closing * side
                q[f.cols] = np.where(c > 0, f.upper, np.where(c < 0, f.lower, q[f.cols]))
            limit[side] = q
        out = [self.rest_q, self.open_q]
        out += [self.open_q + t * (limit[1] - self.open_q) for t in (0.25, 0.5, 0.75)]
        out += [limit[1], limit[-1]]
        for q in out[2:]:
            self.apply_mimic(q)
            np.clip(q, self.lower, self.upper, out=q)
        return out

    def with_joint_margin(self, margin: float) -> HandModel:
        """Return a copy whose fingers plan within ranges cut by ``margin`` x range at each end.

        The kinematic model is shared; only the fingers' ``lower``/``upper`` (used by the
        IK and the reach map) change. ``margin`` 0 returns this model itself.
        """
        if margin <= 0:
            return self
        out = copy.copy(self)
        out.fingers = [dataclasses.replace(f, lower=f.lower + margin * (f.upper - f.lower),
                                           upper=f.upper - margin * (f.upper - f.lower))
                       for f in self.fingers]
        return out

    def source_files(self) -> list[Path]:
        """List the files the model is built from: URDF, description and collision meshes."""
        return [self.urdf_path, self.desc.path] + self.urdf.mesh_files()

    def fingerprint(self) -> str:
        """SHA-256 of what the files alone do not say: the expanded URDF and the tip models."""
        digest = hashlib.sha256(self.urdf.text.encode())
        for f in self.fingers:
            assert f.tip is not None
            digest.update(repr((f.name, f.tip.centre.tolist(), f.tip.radius, f.tip.cap_deg,
                                f.closing.tolist(), f.lower.tolist(), f.upper.tolist())
                               ).encode())
        return digest.hexdigest()

    # -- configurations ---------------------------------------------------------
    def apply_mimic(self, q: np.ndarray) -> None:
        """Set every mimic joint of ``q`` (a vector or rows of them, in place) from its leader."""
        if q.ndim == 1:  # one configuration (the search's many calls): no array temporaries
            for dst, src, mul, off in self._mimics:
                q[dst] = mul * q[src] + off
        elif len(self._mimic_dst):
            q[..., self._mimic_dst] = self._mimic_mul * q[..., self._mimic_src] + self._mimic_off

    def mimic_table(self) -> np.ndarray:
        """Mimic joints as rows (q index, leader's q index, multiplier, offset rad), in order.

        apply_mimic's steps, for the compiled candidate loop (contact_search/placer.cpp).
        """
        return np.array(self._mimics, dtype=float).reshape(-1, 4)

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
                  seed: np.ndarray, tol: float = IK_TOLERANCE, iterations: int = IK_ITERATIONS,
                  closest: bool = False) -> np.ndarray | None:
        """Actuated joint values placing the tip centre at ``target`` (m, root frame).

        Damped least squares from ``seed`` within the joint limits; returns None when
        the residual stays above ``tol`` (m), or stops shrinking by 5 % a step (a
        target beyond the limits: the clipped steps stall there). ``closest``: return
        the values where it stopped instead (the tip centre nearest the target, for a
        finger with fewer than three joints: the caller judges the result).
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
            if size > IK_STALL * last:
                return values if closest else None
            last = size
            jac = jac @ finger.select
            step = jac.T @ _solve3(jac @ jac.T, err)
            values = np.minimum(np.maximum(values + step, lower), upper)
        full[finger.cols] = values
        self.apply_mimic(full)
        err = target - self.tip_position(full, finger)
        return values if closest or err @ err < tol * tol else None

    def point_jacobian(self, q: np.ndarray, finger: Finger, link: str, point: np.ndarray
                       ) -> np.ndarray:
        """3 x k Jacobian of a point fixed to ``link`` (root frame, m) w.r.t. the finger's joints.

        ``point`` is where it is at ``q``: a contact on a phalanx moves with that link,
        v = v_origin + omega x (point - origin), mimic joints folded in (finger.select).
        """
        fid = self._frame_of[link]
        jac = pin.computeFrameJacobian(self.model, self.data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        r = np.asarray(point, dtype=float) - self.data.oMf[fid].translation
        cross = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
        return (jac[:3] - cross @ jac[3:]) @ finger.select

    def link_poses(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """4x4 pose (root frame, m) of every link at configuration ``q``."""
        pin.framesForwardKinematics(self.model, self.data, q)
        oMf = self.data.oMf
        return {name: oMf[fid].homogeneous for name, fid in self._link_frames}


def fingertip_links(hand: HandModel) -> set[str]:
    """Return each finger's pad link and the links fixed to it (URDF fixed joints).

    The rigid fingertip that rests on a table when a finger presses it
    (PlannerParams.table_press): the SAH's and the Allegro's pad links are fixed to
    their distal phalanges.
    """
    urdf = hand.urdf
    fixed = [(urdf.joint_parent[j], urdf.joint_child[j]) for j in urdf.joint_child
             if urdf.joint_type.get(j) == 'fixed']
    out = {f.pad_link for f in hand.fingers}
    grown = True
    while grown:
        joined = {b for a, b in fixed if a in out} | {a for a, b in fixed if b in out}
        grown = not joined <= out
        out |= joined
    return out


def load_hand(path: str | Path) -> HandModel:
    """Load a hand from its description YAML (a path or a shipped hand's name)."""
    return HandModel(load_hand_description(resolve_hand_path(path)))


def resolve_hand_path(path: str | Path) -> Path:
    """Resolve a shipped hand's name ('sah_right', 'tri_finger') or a description path."""
    return resolve_shipped(SHIPPED_HANDS, path)
