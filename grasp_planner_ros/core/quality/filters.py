"""Contact filters (paper 3.6.1): force direction, then sharp edges.

A filtered contact is removed from the grasp; the finger keeps its configuration.

Force direction, the choice made here: with J the 3 x k Jacobian of the fingertip
centre w.r.t. the finger's flexion joints (abduction excluded, as in the paper;
mimic joints folded in) and J = U S V^T, the axis is u_1, the left singular vector
of the *largest* singular value -- the paper's literal "eigenvector of the Jacobian
with the biggest eigenvalue", the direction in which equal joint velocities move the
fingertip most, i.e. the closing motion the paper describes. It is signed to point
along the closing motion (u_1 . J c > 0, c the finger's closing signs: the joint
motion that closes it, which is negative for joints whose axis points the other way;
see closing_signs.py). A contact is kept when the angle between that axis and the inverted
outward normal (the direction the finger must push) is at most the threshold.

Sharp edges (clear_of_sharp_edges): the fingertip radius from an edge sharper than
80 degrees, half of it where the surface is flat up to the edge (a CAD part's crease).
"""
from __future__ import annotations

import functools
import math

import numpy as np

from ..hand.finger import Finger
from ..hand.model import HandModel


def force_axis(hand: HandModel, q: np.ndarray, finger: Finger) -> np.ndarray:
    """Return the unit force axis (root frame) of ``finger`` at ``q`` (module doc).

    One or two flexion joints (most fingers) in closed form: with two, u_1 is J v_1
    normalised, v_1 the eigenvector of the largest eigenvalue of the 2 x 2 J^T J. The
    search calls this once per collision-free placement; an SVD costs four times more.
    """
    full = hand.tip_jacobian(q, finger)
    jac = full[:, finger.flex]
    if jac.shape[1] > 2:
        return force_axes(full[None], finger)[0]
    if jac.shape[1] == 2:
        a, b, c = jac[:, 0] @ jac[:, 0], jac[:, 0] @ jac[:, 1], jac[:, 1] @ jac[:, 1]
        top = 0.5 * (a + c) + math.hypot(0.5 * (a - c), b)
        # Of the two forms of the eigenvector, the one away from 0 / 0.
        v = (top - c, b) if a >= c else (b, top - a)
        u = jac @ np.array(v) if v[0] or v[1] else jac[:, 0]
    else:
        u = jac[:, 0]
    norm = math.sqrt(u @ u)
    u = u / norm if norm > 0.0 else u
    return -u if u @ (jac @ finger.closing[finger.flex]) < 0 else u


def force_axes(jacobians: np.ndarray, finger: Finger) -> np.ndarray:
    """Return unit force axes (N,3) from tip Jacobians (N,3,k) w.r.t. the actuated joints.

    The axis is u_1 of the Jacobian of the finger's flexion joints, signed along its
    closing motion (module doc).
    """
    jac = jacobians[:, :, finger.flex]
    u = np.linalg.svd(jac, full_matrices=False)[0][:, :, 0]
    closing = jac @ finger.closing[finger.flex]
    sign = np.where(np.einsum('ni,ni->n', u, closing) < 0, -1.0, 1.0)
    return u * sign[:, None]


def force_direction_ok(axis_obj: np.ndarray, normal_obj: np.ndarray, max_angle_deg: float
                       ) -> bool:
    """Whether the angle between the axis and the inverted normal is <= the threshold."""
    return -float(axis_obj @ normal_obj) >= threshold_cos(max_angle_deg)


@functools.lru_cache(maxsize=None)
def threshold_cos(angle_deg: float) -> float:
    """Cosine of the force-direction threshold (degrees; -inf from 180 on: no filter)."""
    return math.cos(math.radians(angle_deg)) if angle_deg < 180.0 else -math.inf


CREASE_SHARE = 0.5  # share of the sharp-edge distance that applies on flat creases


def clear_of_sharp_edges(sharp_distance: np.ndarray, flat: np.ndarray, min_distance: float
                         ) -> np.ndarray:
    """Which contacts (N,) the sharp-edge filter keeps.

    ``sharp_distance`` (N,; m) to the nearest sharp edge, ``flat`` (N, bool) whether the
    surface around the contact is one plane up to the edge (ObjectModel.flat_patches).
    A contact is kept at ``min_distance`` from any sharp edge, or at ``CREASE_SHARE``
    of it on a flat patch: the paper's reason for the rule (3.6.1: the surface normal
    and curvature are poorly estimated near a non-differentiable point) does not hold
    there, where the face's normal is exact up to the crease; the margin left keeps the
    tip off the edge under a few millimetres of positioning error.
    """
    d, flat = np.asarray(sharp_distance), np.asarray(flat, dtype=bool)
    return (d >= min_distance) | (flat & (d >= CREASE_SHARE * min_distance))
