"""Postures that make a grasp executable: pre-grasp (fingers opened) and squeeze.

A position-controlled hand (gain ``kp`` per joint) presses on the object when its joint
targets lie past the contact posture. The squeeze posture is the grasp posture plus, for
every finger with a contact, dq = J^T (-n) F / kp: the joint offset whose servo torque
makes the fingertip push with ``force`` newtons along the inverted contact normal n (J
the tip Jacobian of the finger's actuated joints, root frame; n turned into the root
frame by the palm rotation). A contact on another phalanx (a closing sweep's) uses the
Jacobian of its point on that link instead. Measured on the SAH and the mug, this equal push per
contact holds more grasps than contact forces balanced by an LP (21 vs 19 of 30).
The pre-grasp is the mirror image of the nominal squeeze (SQUEEZE_FORCE), ``2 * grasp -
squeeze`` (DexGraspBench's relation between the three), clipped to the joint limits: the
fingers open by that offset, away from the object, as far as their limits let them (a
straight finger cannot open further, but still squeezes). A harder squeeze (``force``)
does not open them further: opened by a 10 N offset, the fingers of grasps under a low
object reach into the table (pick benchmark, SAH, the bottle lying: 3 placements without
a grasp clear of it at 5 N, 10 at 10 N). Fingers without contact keep the grasp posture. Joint
values in radians (metres for prismatic joints), in the hand's configuration order;
mimic joints follow their leaders.
"""
from __future__ import annotations

import numpy as np

from ..base.options import SQUEEZE_FORCE
from .model import HandModel

SERVO_GAIN = 5.0     # N m / rad: the validation's position gain (DexGraspBench)
APPROACH_DISTANCE = 0.10     # m: the palm's straight approach, as the online selection checks
APPROACH_MIN_DISTANCE = 0.05  # m


def squeeze_and_pre_grasp(hand: HandModel, q: np.ndarray, palm_rotation: np.ndarray,
                          contacts: list[tuple],
                          force: float = SQUEEZE_FORCE, gain: float = SERVO_GAIN
                          ) -> tuple[np.ndarray, np.ndarray]:
    """(squeeze, pre-grasp) configurations of grasp ``q`` (module doc).

    ``force``: newtons per contact the squeeze pushes with (the pre-grasp opens by the
    SQUEEZE_FORCE offset whatever it is); ``gain``: the servo gain (N m / rad).

    ``contacts``: (finger name, unit push direction in the object frame: the inverted
    outward normal) per fingertip contact, (name, push, link, point (root frame, m)) per
    contact elsewhere; ``palm_rotation``: the palm's 3x3 rotation in the object frame.
    """
    pre, tight = q.copy(), q.copy()
    by_name = {f.name: f for f in hand.fingers}
    for name, push_obj, *where in contacts:
        f = by_name[name]
        push = palm_rotation.T @ np.asarray(push_obj, float)  # root frame
        jac = hand.point_jacobian(q, f, *where) if where else hand.tip_jacobian(q, f)
        lever = jac.T @ push
        tight[f.cols] = q[f.cols] + lever * (force / gain)
        pre[f.cols] = np.clip(q[f.cols] - lever * (SQUEEZE_FORCE / gain), f.lower, f.upper)
    hand.apply_mimic(pre)
    hand.apply_mimic(tight)
    return tight, pre
