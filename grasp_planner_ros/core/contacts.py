"""Contact search per grasp frame (paper 3.5, Algorithm 2).

Finger by finger, thumb first: the finger's workspace spheres, moved to the frame,
are intersected with the tree of fingertip-centre candidates, biggest sphere first
(within a sphere, nearest its centre first); the first candidate whose finger IK
succeeds and whose finger is collision-free (object, palm, fingers already placed)
becomes the contact. Candidates that the contact filters (filters.py) would
remove are skipped before the IK: those near a sharp edge, and those whose inverted
normal is further than ``max_axis_angle_deg`` from the force axis of the nearest
workspace-grid configuration (an estimate, hence a margin over the filter's own
threshold; the filter stage re-checks exactly). The pool of candidates comes from
the biggest spheres first; within it, the best-aligned candidates are tried first.
A finger without contact stays at rest (or open, if rest collides). Frames with
fewer than three contacts, or no thumb contact (no stable grasp without it), are
dropped.
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from .collision import HandCollider
from .hand import HandModel
from .object_model import ObjectModel
from .workspace import FingerWorkspace


@dataclass
class FrameGrasp:
    """A grasp found for one frame.

    Palm pose (4x4, object frame, m), full joint vector ``q`` (rad), and contacts
    as (finger index, surface sample index).
    """

    frame: int
    palm_pose: np.ndarray
    q: np.ndarray
    contacts: list[tuple[int, int]]


@dataclass
class SearchStats:
    """Why frames were dropped, counted per reason."""

    outcomes: Counter = field(default_factory=Counter)


class ContactSearch:
    """Algorithm 2 for one hand and one object."""

    def __init__(self, hand: HandModel, obj: ObjectModel, workspaces: list[FingerWorkspace],
                 collider: HandCollider, max_candidates: int = 8,
                 max_axis_angle_deg: float = 80.0, min_sharp_distance: float = 0.0) -> None:
        self.hand, self.obj, self.ws, self.collider = hand, obj, workspaces, collider
        self.max_candidates = max_candidates
        self.min_cos = float(np.cos(np.radians(max_axis_angle_deg)))
        self.smooth = obj.samples.sharp_distance >= min_sharp_distance
        self.trees = [obj.tree(f.tip_radius) for f in hand.fingers]
        self.offsets = [t.data for t in self.trees]
        self.rest_poses = hand.link_poses(hand.rest_q)
        self.stats = SearchStats()
        # Mean push direction (root frame) of the fingers other than the thumb, taken at
        # their grid configuration nearest the grasp centre: the thumb should oppose it.
        centre = np.mean([w.centres[0] for w in workspaces], axis=0)
        axes = [w.grid_axes[w.grid_tree.query(centre)[1]] for w in workspaces[1:]]
        self.fingers_push = np.mean(axes, axis=0)
        self.fingers_push /= max(np.linalg.norm(self.fingers_push), 1e-12)

    def candidates(self, finger: int, rot: np.ndarray, trans: np.ndarray,
                   thumb_push: np.ndarray | None = None
                   ) -> list[tuple[int, np.ndarray, np.ndarray]]:
        """List the finger's candidate contacts for a frame.

        Each is (sample, target in the root frame, IK seed): reachable samples,
        biggest sphere first, pre-screened (see module doc), at most max_candidates.
        """
        ws = self.ws[finger]
        near = self.trees[finger].query_ball_point(ws.bound_centre @ rot.T + trans,
                                                   ws.bound_radius)
        if not near:
            return []
        idx = np.asarray(near)
        idx = idx[self.smooth[idx]]
        local = (self.offsets[finger][idx] - trans) @ rot
        sphere = ws.sphere_of(local)
        hit = sphere >= 0
        idx, local, sphere = idx[hit], local[hit], sphere[hit]
        diff = local - ws.centres[sphere]
        pool = idx[np.lexsort((np.einsum('ij,ij->i', diff, diff), sphere))].tolist()
        if not pool:
            return []
        targets = (self.offsets[finger][pool] - trans) @ rot
        seeds = ws.grid_tree.query(targets)[1]
        inverted = -(self.obj.samples.normals[pool] @ rot)
        cos = np.einsum('ij,ij->i', ws.grid_axes[seeds], inverted)
        score = cos if thumb_push is None else cos - inverted @ thumb_push
        order = [i for i in np.argsort(-score, kind='stable') if cos[i] >= self.min_cos]
        return [(pool[i], targets[i], ws.grid_configs[seeds[i]])
                for i in order[:self.max_candidates]]

    def search(self, frame: int, palm_pose: np.ndarray) -> FrameGrasp | None:
        """Run Algorithm 2 for one frame; None when the frame gives no grasp."""
        hand, col = self.hand, self.collider
        outcomes = self.stats.outcomes
        rot, trans = palm_pose[:3, :3], palm_pose[:3, 3]
        if col.palm_collides(palm_pose, self.rest_poses):
            outcomes['palm_collision'] += 1
            return None
        q = hand.rest_q.copy()
        contacts: list[tuple[int, int]] = []
        placed: list[int] = []
        n_fingers = len(hand.fingers)
        for fi, finger in enumerate(hand.fingers):
            if len(contacts) + (n_fingers - fi) < 3:
                outcomes['fewer_than_3_contacts'] += 1
                return None
            found = False
            # Opposition: the thumb opposes the fingers' push, the fingers the thumb's.
            thumb_push = self.fingers_push if fi == 0 else None
            if contacts and contacts[0][0] == 0:
                thumb_push = -(self.obj.samples.normals[contacts[0][1]] @ rot)
            for s, target, seed in self.candidates(fi, rot, trans, thumb_push):
                sol = hand.finger_ik(q, finger, target, seed)
                if sol is None:
                    continue
                trial = hand.with_finger(q, finger, sol)
                if not col.finger_collides(palm_pose, hand.finger_link_poses(trial, finger),
                                           fi, placed):
                    q, found = trial, True
                    contacts.append((fi, s))
                    break
            if not found:
                if fi == 0:
                    outcomes['no_thumb_contact'] += 1
                    return None
                for fallback in (hand.rest_q, hand.open_q):
                    trial = hand.with_finger(q, finger, fallback[finger.cols])
                    if not col.finger_collides(palm_pose, hand.finger_link_poses(trial, finger),
                                               fi, placed):
                        q, found = trial, True
                        break
                if not found:
                    outcomes['free_finger_collides'] += 1
                    return None
            placed.append(fi)
        if len(contacts) < 3:
            outcomes['fewer_than_3_contacts'] += 1
            return None
        outcomes['contacts_found'] += 1
        return FrameGrasp(frame, palm_pose, q, contacts)
