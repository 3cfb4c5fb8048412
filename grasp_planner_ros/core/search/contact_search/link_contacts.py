"""Contacts where a closing finger first meets the object, on whichever phalanx meets it.

For the fingers that sweep (sweeps.py: those with fewer than three actuated joints, or
every finger with ``contacts: links``), a frame's object samples are looked up in each
column's first-touch map: the smallest step is where the finger, closing from its open
posture, first touches the object. That estimate (one step and one voxel coarse) is
made exact with the collision test the rest of the search uses (collision.py): close
on or back off until the finger goes from clear to hitting within one step, then bisect
until the closing motion left is 1/64 of a step. At the clear end the contact is the
surface sample nearest the finger's real geometry (its links' surface points, sweeps.py),
on the link it is nearest to, within ``reach`` (m; else the finger met the palm or
another finger first and has no contact on that column). It is kept when that sample
passes the sharp-edge filter and the force-direction filter holds there: the point's
velocity under the closing motion (the only way such a finger can push) within
``force_angle_deg`` of the inward normal.
Power grasps: when every finger sweeps, a frame may also start with the palm moved along
its approach axis (back or forth, up to 4 cm) until it touches the object (approach);
that touch is a contact too, on the palm link (the arm holds the palm: no force-direction
filter), and the fingers close from there. Lengths in metres, poses 4x4: the palm in
the object frame, points in the root frame unless named.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ...hand.model import HandModel
from ...objects.model import ObjectModel
from ...base.voxels import voxel_values
from ..models.collision import HandCollider
from ..models.sweeps import FingerSweep

_BISECTIONS = 6      # halvings of the last step: the motion left is 1/64 of a step
_BACK_OFF = 4        # steps the search steps back (or on) from the map's estimate
_MIN_SPEED = 1e-9


@dataclass
class Touch:
    """A sweep contact: joint vector (rad), surface sample, the link touching it."""

    q: np.ndarray
    sample: int
    link: str


class SweepContacts:
    """First-touch contacts of the sweeping fingers of one hand on one object."""

    def __init__(self, hand: HandModel, obj: ObjectModel, sweeps: dict[int, FingerSweep],
                 collider: HandCollider, smooth: np.ndarray, force_angle_deg: float,
                 reach: float = 1.5e-3, palm: FingerSweep | None = None,
                 axis: np.ndarray | None = None) -> None:
        """``palm``: the palm's approach along ``axis`` (root frame), for power grasps."""
        self.hand, self.obj, self.sweeps, self.collider = hand, obj, sweeps, collider
        self.smooth = smooth
        self.min_cos = float(np.cos(np.radians(force_angle_deg)))
        self.reach = reach
        self.palm = palm
        self.axis = None if axis is None else np.asarray(axis, float) / np.linalg.norm(axis)
        self._rest_poses = {k: v.copy() for k, v in hand.link_poses(hand.rest_q).items()}
        # Root-frame ball holding every sweep's box: one tree query per frame position.
        every = list(sweeps.values()) + ([palm] if palm is not None else [])
        corners = []
        for s in every:
            top = s.origin + np.array(s.first[0].shape) * s.voxel
            corners += [s.origin, top]
        box = np.array(corners)
        self.centre = 0.5 * (box.min(axis=0) + box.max(axis=0))
        self.radius = float(0.5 * np.linalg.norm(box.max(axis=0) - box.min(axis=0)))
        # Where any sweep ever reaches (one look-up a sample drops the rest at once): each
        # covered cell marks the union cells holding its corners (every union cell it
        # overlaps: the union's cells are no smaller), so no sample a sweep covers is lost.
        voxel = max(s.voxel for s in every)
        self._union_origin = box.min(axis=0) - voxel
        shape = tuple(np.ceil((box.max(axis=0) - self._union_origin) / voxel).astype(int) + 2)
        self._union = np.zeros(shape, dtype=bool)
        self._union_voxel = voxel
        for s in every:
            for first in s.first:
                cells = np.argwhere(first >= 0)
                for corner in np.array(np.meshgrid(*[[1e-3, 1 - 1e-3]] * 3)).reshape(3, -1).T:
                    points = s.origin + (cells + corner) * s.voxel
                    index = ((points - self._union_origin) / voxel).astype(np.intp)
                    self._union[tuple(index.T)] = True
        self._near_at: tuple[bytes, np.ndarray] | None = None
        # The last frame's samples: indices, root-frame points, steps per (finger, column).
        self._frame: tuple[np.ndarray, np.ndarray, dict[tuple[int, int], np.ndarray]] | None
        self._frame = None

    def _near(self, palm_pose: np.ndarray) -> np.ndarray:
        """Return the indices of the samples within the sweeps' ball about the frame."""
        centre = palm_pose[:3, :3] @ self.centre + palm_pose[:3, 3]
        key = np.round(centre, 9).tobytes()
        if self._near_at is None or self._near_at[0] != key:
            near = self.obj.tree(0.0).query_ball_point(centre, self.radius)
            self._near_at = (key, np.asarray(near, dtype=np.intp))
        return self._near_at[1]

    def first_touches(self, palm_pose: np.ndarray) -> dict[int, list[tuple[int, int]]]:
        """Per sweeping finger: (column, first step) of each column that meets the object.

        Sorted by step (the column that closes least before touching first).
        """
        near = self._near(palm_pose)
        rot, trans = palm_pose[:3, :3], palm_pose[:3, 3]
        local = (self.obj.samples.points[near] - trans) @ rot  # root frame
        reached = np.flatnonzero(voxel_values(self._union, self._union_origin,
                                              self._union_voxel, local))
        near, local = near[reached], local[reached]
        out: dict[int, list[tuple[int, int]]] = {}
        steps_of: dict[tuple[int, int], np.ndarray] = {}
        for fi, sweep in self.sweeps.items():
            found = []
            for column, steps in enumerate(sweep.first_touches(local)):
                steps_of[(fi, column)] = steps
                hit = steps[steps >= 0]
                if len(hit):
                    found.append((int(hit.min()), column))
            out[fi] = [(c, s) for s, c in sorted(found)]
        if self.palm is not None:
            steps_of[(-1, 0)] = self.palm.first_touch(0, local)
        self._frame = (near, local, steps_of)
        return out

    def touch(self, palm_pose: np.ndarray, q: np.ndarray, fi: int, column: int, step: int,
              placed: list[int]) -> Touch | None:
        """Close finger ``fi`` along ``column`` until it touches, from the map's ``step``.

        ``q``: the hand's joint vector so far (the ``placed`` fingers set); the frame's
        samples are those of the last first_touches call (this ``palm_pose``). None when
        the finger meets something else first, is blocked from the start, or the contact
        fails a filter (module doc).
        """
        sweep, hand, col = self.sweeps[fi], self.hand, self.collider
        finger = hand.fingers[fi]

        def at(t: float) -> np.ndarray:
            return hand.with_finger(q, finger, sweep.config(column, t))

        def hits(t: float) -> bool:
            return col.finger_collides(palm_pose, at(t), fi, placed, inside=False)

        found = _bracket(hits, step, len(sweep.configs[column]) - 1)
        if found is None:
            return None
        lo, hi = found
        trial = at(lo)
        assert self._frame is not None
        _, local, steps_of = self._frame
        nearest = self._nearest(sweep, steps_of[(fi, column)], local, hand.link_poses(trial), hi)
        if nearest is None:
            return None  # it met the palm or another finger first
        sample, link, point = nearest
        if not self.smooth[sample]:
            return None
        speed = hand.point_jacobian(trial, finger, link, point) @ sweep.direction[column]
        if not self._pushes(speed, sample, palm_pose):
            return None
        return Touch(trial, sample, link)

    def approach(self, palm_pose: np.ndarray) -> tuple[np.ndarray, Touch] | None:
        """Move the palm along its approach axis until it touches: (moved pose, palm contact).

        A power grasp's start: from ``PALM_REACH`` behind the frame forward (sweeps.
        build_palm_approach), the first touch refined with the palm collision test, the
        fingers open (rest posture). The contact, on the palm link nearest the object,
        must pass the sharp-edge filter; no force-direction filter: the arm holds the
        palm, which pushes back whichever way the object presses. The samples are those
        of the last first_touches call (this ``palm_pose``); None when the palm meets
        nothing within reach, is inside the object from the start, or the contact fails
        a filter.
        """
        palm, hand = self.palm, self.hand
        if palm is None or self._frame is None:
            return None
        _, local, steps_of = self._frame
        steps = steps_of[(-1, 0)]
        hit = steps[steps >= 0]
        if not len(hit):
            return None

        def moved(t: float) -> np.ndarray:
            pose = palm_pose.copy()
            pose[:3, 3] += palm_pose[:3, :3] @ (self.axis * float(palm.config(0, t)[0]))
            return pose

        found = _bracket(lambda t: self.collider.palm_collides(moved(t), hand.rest_q),
                         int(hit.min()), len(palm.configs[0]) - 1)
        if found is None:
            return None
        lo, hi = found
        shift = self.axis * float(palm.config(0, lo)[0])
        nearest = self._nearest(palm, steps, local - shift, self._rest_poses, hi)
        if nearest is None:
            return None
        sample, link, _ = nearest
        pose = moved(lo)
        if not self.smooth[sample]:
            return None
        return pose, Touch(hand.rest_q.copy(), sample, link)

    def _pushes(self, motion: np.ndarray, sample: int, palm_pose: np.ndarray) -> bool:
        """Whether ``motion`` (root frame) is within the force angle of the inward normal."""
        inward = -(self.obj.samples.normals[sample] @ palm_pose[:3, :3])  # root frame
        size = float(np.linalg.norm(motion))
        return size >= _MIN_SPEED and float(motion @ inward) >= self.min_cos * size

    def _nearest(self, sweep: FingerSweep, steps: np.ndarray, local: np.ndarray,
                 poses: dict[str, np.ndarray], t: float
                 ) -> tuple[int, str, np.ndarray] | None:
        """Return (sample, link, root-frame point) of the sample nearest the swept links.

        Within ``reach`` of their real geometry (links at ``poses``; ``local``: the
        frame's samples in the root frame), among the samples the map (``steps``) says
        they cover by step ``t`` + 1; None when there is none.
        """
        assert self._frame is not None
        near = self._frame[0]
        chosen = np.flatnonzero((steps >= 0) & (steps <= int(np.ceil(t)) + 1))
        if not len(chosen):
            return None
        points = local[chosen]
        best = (np.inf, -1, -1)
        for k, (name, tree) in enumerate(zip(sweep.links, sweep.trees)):
            pose = poses[name]
            dist, _ = tree.query((points - pose[:3, 3]) @ pose[:3, :3],
                                 distance_upper_bound=self.reach)
            i = int(np.argmin(dist))
            if dist[i] < best[0]:
                best = (float(dist[i]), i, k)
        if not best[0] <= self.reach:
            return None
        i, k = best[1], best[2]
        return int(near[chosen[i]]), sweep.links[k], points[i]


def _bracket(hits: Callable[[float], bool], step: int, last: int
             ) -> tuple[float, float] | None:
    """Clear and hitting steps 1/64 of a step apart about the first hit near ``step``.

    ``hits(t)``: whether the swept links collide at continuous step t in [0, last]. From
    the map's estimate, close on (at most _BACK_OFF steps) to a hit, back off to a clear
    step, then bisect. None when nothing is hit, or step 0 is not clear.
    """
    hi = float(step)
    if not hits(hi):  # the map's voxels are coarse: close on to the first hit
        for _ in range(_BACK_OFF):
            hi += 1.0
            if hi > last:
                return None
            if hits(hi):
                break
        else:
            return None
    lo = hi - 1.0
    while lo >= 0.0 and hits(lo):
        hi, lo = lo, lo - 1.0
        if hi <= step - _BACK_OFF:
            return None
    if lo < 0.0:
        return None  # blocked from the start
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if hits(mid):
            hi = mid
        else:
            lo = mid
    return lo, hi
