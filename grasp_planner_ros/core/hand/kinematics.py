"""Forward kinematics and tip Jacobians of one finger for many configurations at once.

pinocchio evaluates one configuration per call; building a workspace model
(Algorithm 1, the reach map) needs hundreds of thousands, so the finger's joint
chain is read once from the pinocchio model (joint placements, axes found by
evaluating the model itself) and composed with numpy over a batch. Positions are
metres in the hand root frame; the other joints stay at the rest configuration,
mimic joints follow. test_batch_kinematics checks every value against pinocchio.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .finger import Finger
from .model import IK_DAMPING, HandModel


@dataclass(frozen=True)
class _Joint:
    """One joint of the chain: placement in its parent (R, p), unit axis, q index."""

    rotation: np.ndarray
    translation: np.ndarray
    axis: np.ndarray
    index: int
    revolute: bool


def _times(rot: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Each of the (N,3,3) ``rot`` times one matrix (3,3) or vector (3,), as one product."""
    return (rot.reshape(-1, 3) @ m).reshape(len(rot), 3, *m.shape[1:])


def _turned(rot: np.ndarray, axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """``rot[n]`` times the rotation about unit ``axis`` by ``angles[n]`` (Rodrigues).

    rot R(a) = rot + sin(a) rot K + (1 - cos(a)) rot K^2, K the axis' cross matrix.
    """
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                  [-axis[1], axis[0], 0.0]])
    s, c = np.sin(angles)[:, None, None], np.cos(angles)[:, None, None]
    return rot + s * _times(rot, k) + (1.0 - c) * _times(rot, k @ k)


def _joint_axis(hand: HandModel, joint: int) -> tuple[np.ndarray, bool]:
    """Return the unit axis of a joint in its own frame, and whether it is revolute.

    Read off pinocchio: the joint frame's motion for a 0.5 rad (or m) step.
    """
    model, data = hand.model, hand.data
    q = hand.rest_q.copy()
    pin.forwardKinematics(model, data, q)
    before = pin.SE3(data.oMi[joint])
    q[model.joints[joint].idx_q] += 0.5
    pin.forwardKinematics(model, data, q)
    step = before.actInv(data.oMi[joint])
    turn = pin.log3(step.rotation)
    if np.linalg.norm(turn) > 1e-9:
        return turn / np.linalg.norm(turn), True
    return step.translation / np.linalg.norm(step.translation), False


def _inverses(m: np.ndarray) -> np.ndarray:
    """Inverses of (N,3,3) matrices by their adjugates (np.linalg.inv: 10 x slower here)."""
    a, b, c = m[:, 0, 0], m[:, 0, 1], m[:, 0, 2]
    d, e, f = m[:, 1, 0], m[:, 1, 1], m[:, 1, 2]
    g, h, i = m[:, 2, 0], m[:, 2, 1], m[:, 2, 2]
    adj = np.stack([e * i - f * h, c * h - b * i, b * f - c * e,
                    f * g - d * i, a * i - c * g, c * d - a * f,
                    d * h - e * g, b * g - a * h, a * e - b * d], axis=1).reshape(-1, 3, 3)
    det = a * adj[:, 0, 0] + b * adj[:, 1, 0] + c * adj[:, 2, 0]
    return adj / det[:, None, None]


class FingerBatch:
    """Batch forward kinematics and Jacobian of one finger's tip centre."""

    def __init__(self, hand: HandModel, finger: Finger) -> None:
        self.hand, self.finger = hand, finger
        model = hand.model
        frame = model.frames[finger.tip_frame]
        chain = []
        joint = frame.parentJoint
        while joint > 0:
            chain.append(joint)
            joint = model.parents[joint]
        self.joints: list[_Joint] = []
        for j in reversed(chain):
            axis, revolute = _joint_axis(hand, j)
            placement = model.jointPlacements[j]
            self.joints.append(_Joint(placement.rotation.copy(), placement.translation.copy(),
                                      axis, model.joints[j].idx_q, revolute))
        self.tip_offset = frame.placement.translation.copy()

    def displacement_bounds(self) -> np.ndarray:
        """Upper bound (k,) of the tip's motion per unit of each actuated joint (m/rad, m/m).

        The lever of a revolute joint is at most the summed link lengths from it to the
        tip; mimic joints add their multiplier times their own lever.
        """
        lengths = [float(np.linalg.norm(j.translation)) for j in self.joints[1:]]
        lengths.append(float(np.linalg.norm(self.tip_offset)))
        lever = {j.index: (float(np.sum(lengths[i:])) if j.revolute else 1.0)
                 for i, j in enumerate(self.joints)}
        bound = np.zeros(len(self.finger.cols))
        for index, value in lever.items():
            bound += np.abs(self.finger.select[index]) * value
        return bound

    def configurations(self, values: np.ndarray) -> np.ndarray:
        """Full joint vectors (N, nq): rest, with the finger's actuated joints at ``values``."""
        q = np.tile(self.hand.rest_q, (len(values), 1))
        q[:, self.finger.cols] = values
        self.hand.apply_mimic(q)
        return q

    def _forward(self, values: np.ndarray, with_jacobian: bool
                 ) -> tuple[np.ndarray, np.ndarray | None]:
        q = self.configurations(np.asarray(values, dtype=float).reshape(len(values), -1))
        n = len(q)
        rot = np.tile(np.eye(3), (n, 1, 1))
        pos = np.zeros((n, 3))
        origins, axes = [], []
        for j in self.joints:
            pos = pos + _times(rot, j.translation)
            rot = _times(rot, j.rotation)
            if j.revolute:
                rot = _turned(rot, j.axis, q[:, j.index])
            else:
                pos = pos + _times(rot, j.axis) * q[:, j.index, None]
            if with_jacobian:
                origins.append(pos)
                axes.append(_times(rot, j.axis))
        tip = pos + _times(rot, self.tip_offset)
        if not with_jacobian:
            return tip, None
        full = np.zeros((n, 3, self.hand.model.nq))
        for j, origin, axis in zip(self.joints, origins, axes):
            full[:, :, j.index] = np.cross(axis, tip - origin) if j.revolute else axis
        return tip, full @ self.finger.select

    def tip_positions(self, values: np.ndarray) -> np.ndarray:
        """Tip centres (N,3; m, root frame) for actuated joint values (N,k; rad or m)."""
        return self._forward(values, False)[0]

    def tip_jacobians(self, values: np.ndarray) -> np.ndarray:
        """Tip Jacobians (N,3,k; root frame) w.r.t. the actuated joints, mimics folded in."""
        jac = self._forward(values, True)[1]
        assert jac is not None
        return jac

    def step_matrices(self, jacobians: np.ndarray) -> np.ndarray:
        """Damped least-squares step matrices J^T (J J^T + damping)^-1 (N,k,3), Jacobians (N,3,k).

        A step from a configuration with Jacobian J towards a tip displacement d (m) is
        this matrix times d; the contact search keeps one per reach-map sample and steps
        from there to each candidate, within the joint limits (placer.cpp).
        """
        jac_t = jacobians.transpose(0, 2, 1)
        return jac_t @ _inverses(jacobians @ jac_t + IK_DAMPING)
