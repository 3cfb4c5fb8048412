"""What a planned list's file holds for a grasp and for the hand (the GraspList format).

A Candidate (palm pose in the object frame, joint angles, contacts by sample index)
becomes a Grasp: the palm pose as position (m) and quaternion (x, y, z, w) in the object
frame, the contacts' points and outward normals (object frame), the squeeze and pre-grasp
postures (rad) and the approach (direction in the object frame, distances in m).
"""
from __future__ import annotations

import math

import numpy as np

from ..base.lazy import lazy_module
from ..hand.model import HandModel
from ..hand.postures import APPROACH_DISTANCE, APPROACH_MIN_DISTANCE, squeeze_and_pre_grasp
from ..lists.grasp_list import PALM_FINGER, Contact, Grasp
from ..objects.model import SurfaceSamples
from .contact_search.contacts import PALM
from .results import Candidate

spatial = lazy_module('scipy.spatial')


def grasp_document(rank: int, c: Candidate, quality: float, hand: HandModel,
                   samples: SurfaceSamples, sweeping: frozenset[int] | set[int],
                   axis: np.ndarray, squeeze_force: float) -> Grasp:
    """Return the list's Grasp of a candidate at ``rank``.

    ``sweeping``: the fingers whose contacts are sweep contacts (a point on a link, not
    the tip); ``axis``: the approach axis (palm frame); ``squeeze_force`` (N): what the
    squeeze posture presses each contact with.
    """
    s = samples
    rot = c.palm_pose[:3, :3]
    links = c.links or [hand.fingers[fi].pad_link for fi, _ in c.contacts]
    contacts = [Contact(PALM_FINGER if fi == PALM else hand.fingers[fi].name,
                        s.points[si].tolist(), s.normals[si].tolist(),
                        float(s.curvature_score[si]), link)
                for (fi, si), link in zip(c.contacts, links)]
    # A fingertip contact pushes with the tip centre's motion, a sweep contact with its
    # point's on its link (root frame); the palm has no joints.
    pushes = [(hand.fingers[fi].name, -s.normals[si]) if fi not in sweeping else
              (hand.fingers[fi].name, -s.normals[si], link,
               rot.T @ (s.points[si] - c.palm_pose[:3, 3]))
              for (fi, si), link in zip(c.contacts, links) if fi != PALM]
    tight, pre = squeeze_and_pre_grasp(hand, c.q, rot, pushes, squeeze_force)
    quat = spatial.transform.Rotation.from_matrix(rot).as_quat()  # x, y, z, w
    return Grasp(rank, {'position': c.palm_pose[:3, 3].tolist(),
                        'orientation': quat.tolist()},
                 list(hand.joint_names), c.q.tolist(), contacts, quality, None,
                 pre.tolist(), tight.tolist(),
                 {'direction': (rot @ axis).tolist(), 'distance': APPROACH_DISTANCE,
                  'min_distance': APPROACH_MIN_DISTANCE},
                 None if math.isinf(c.peak_force) else c.peak_force)


def hand_document(hand: HandModel, sweeping: frozenset[int] | set[int]) -> dict:
    """Return the list's hand entry: its files, root link, mimic joints and fingers."""
    return {'name': hand.name, 'urdf': str(hand.urdf_path),
            'description': str(hand.desc.path), 'root_link': hand.desc.root_link,
            'urdf_args': dict(hand.desc.urdf_args),
            'mimic': {k: list(v) for k, v in hand.desc.mimic.items()},
            'fingers': [{'name': f.name, 'tip_link': f.tip_link,
                         'tip_radius': f.tip_radius, 'tip_centre': f.tip.centre.tolist(),
                         'tip_source': f.tip.source,
                         'contacts': 'sweep' if i in sweeping else 'tip'}
                        for i, f in enumerate(hand.fingers)]}
