"""Which way each flexion joint closes its finger, and the pad direction of each tip.

Published URDFs use axes such as ``0 0 -1``: closing may be a negative joint motion.
A joint's closing sign is read from the description (``closing``) or inferred:
1. from its limits: flexion joints bend far one way and little or not at all the
   other (SAH: -4..75 degrees, Allegro: -0.2..1.6 rad); a range that reaches at least
   twice as far to one side of zero (and over 0.2 rad or 5 mm) closes that way;
2. otherwise from the kinematics: the joint closes the way its tip motion agrees
   with the closing motion of the finger's joints decided by 1 (or of every other
   finger's, when none is), at mid-range; a cosine under 0.3 either way cannot be
   decided and is a PlannerInputError naming the joint.
The abduction joint gets no sign (0).
"""
from __future__ import annotations

from typing import Any, Protocol

import numpy as np
import pinocchio as pin

from ..base.errors import PlannerInputError
from .finger import Finger
from .urdf import CollisionShape, UrdfInfo


class KinematicHand(Protocol):
    """What these rules read of a hand (HandModel, model.py, which calls them as it builds)."""

    model: Any  # pinocchio.Model
    rest_q: np.ndarray
    fingers: list[Finger]
    desc: Any  # HandDescription: its ``closing`` signs
    urdf: UrdfInfo

    def apply_mimic(self, q: np.ndarray) -> None:
        """Set the mimic joints of ``q`` (in place) from their leaders."""

    def with_finger(self, q: np.ndarray, finger: Finger, values: np.ndarray) -> np.ndarray:
        """Return ``q`` with the finger's actuated joints set to ``values``."""


_DOMINANCE = 2.0  # one side of the range must reach this many times further
_MIN_REACH = {'revolute': 0.2, 'prismatic': 0.005}  # rad, m
_MIN_COSINE = 0.3


def mid_configuration(hand: KinematicHand) -> np.ndarray:
    """Rest configuration with every finger's actuated joints at mid-range."""
    q = hand.rest_q.copy()
    for f in hand.fingers:
        q[f.cols] = 0.5 * (f.lower + f.upper)
    hand.apply_mimic(q)
    return q


def sign_from_limits(lower: float, upper: float, joint_type: str) -> int:
    """+1 or -1 when the range is lopsided (module doc, rule 1), else 0."""
    below, above = max(-lower, 0.0), max(upper, 0.0)
    reach = _MIN_REACH.get(joint_type, 0.2)
    if above >= _DOMINANCE * below and above > reach:
        return 1
    if below >= _DOMINANCE * above and below > reach:
        return -1
    return 0


def _tip_motions(hand: KinematicHand, finger: Finger, q: np.ndarray) -> np.ndarray:
    """Tip velocity (k,3; root frame) per unit motion of each actuated joint, at ``q``."""
    data = hand.model.createData()
    fid = hand.model.getFrameId(finger.tip_link)
    jac = pin.computeFrameJacobian(hand.model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
    return (jac @ finger.select).T


def infer(hand: KinematicHand, where: str) -> None:
    """Set ``closing`` of every finger of ``hand`` (module doc)."""
    for name in hand.desc.closing:
        if not any(name in f.joints for f in hand.fingers):
            raise PlannerInputError(where, f'closing names {name!r}, which is no finger joint')
    undecided = []
    for f in hand.fingers:
        for i in f.flex:
            joint = f.joints[i]
            sign = hand.desc.closing.get(joint) or sign_from_limits(
                float(f.lower[i]), float(f.upper[i]), hand.urdf.joint_type[joint])
            f.closing[i] = sign
            if not sign:
                undecided.append((f, i))
    mid = mid_configuration(hand)
    motions = {f.name: _tip_motions(hand, f, mid) for f in hand.fingers}
    for f, i in undecided:
        joint = f.joints[i]
        reference = f.closing @ motions[f.name]
        if not np.any(reference):
            reference = np.sum([g.closing @ motions[g.name] for g in hand.fingers[1:]
                                if g is not f], axis=0)
        move = motions[f.name][i]
        cos = float(move @ reference) / max(np.linalg.norm(move) * np.linalg.norm(reference),
                                            1e-12)
        if abs(cos) < _MIN_COSINE:
            raise PlannerInputError(where, f'cannot decide which way joint {joint!r} (finger '
                                    f'{f.name!r}) closes: its range [{f.lower[i]:.3g}, '
                                    f'{f.upper[i]:.3g}] is not lopsided and its tip motion is '
                                    f'at {np.degrees(np.arccos(cos)):.0f} degrees to the '
                                    f'closing motion; set closing: {{{joint}: 1}} or -1 in the '
                                    'description')
        f.closing[i] = 1.0 if cos > 0 else -1.0


def tip_axes(hand: KinematicHand, finger: Finger, shapes: list[CollisionShape]
             ) -> tuple[np.ndarray, np.ndarray]:
    """(pad axis, distal axis) of a finger's tip, unit vectors in the tip link frame.

    ``shapes``: the tip geometry in the tip link frame. The pad axis is the motion of
    its centre when the flexion joints close together (at mid-range); the distal axis
    points from the finger's last actuated joint to that centre.
    """
    data = hand.model.createData()
    mid = mid_configuration(hand)
    local = np.mean([s.origin[:3, 3] if s.kind != 'mesh' else
                     s.origin[:3, :3] @ s.vertices.mean(axis=0) + s.origin[:3, 3]
                     for s in shapes], axis=0) if shapes else np.zeros(3)
    fid = hand.model.getFrameId(finger.tip_link)

    def point(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pin.framesForwardKinematics(hand.model, data, q)
        pose = data.oMf[fid]
        return pose.rotation @ local + pose.translation, pose.rotation.copy()

    values = mid[finger.cols].copy()
    here, rot = point(mid)
    step = 1e-3 * finger.closing
    there, _ = point(hand.with_finger(mid, finger, values + step))
    axis = rot.T @ (there - here)
    last = hand.model.getJointId(finger.joints[max(finger.flex)])
    pin.forwardKinematics(hand.model, data, mid)
    distal = rot.T @ (here - data.oMi[last].translation)
    return axis / np.linalg.norm(axis), distal / max(np.linalg.norm(distal), 1e-12)
