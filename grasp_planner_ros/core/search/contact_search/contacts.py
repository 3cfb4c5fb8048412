"""Contact search per grasp frame (paper 3.5, Algorithm 2).

Finger by finger, thumb first, each finger's candidates (candidates.py: the tree query,
the workspace model, the pre-screen) are ordered and tried, at most ``max_candidates``,
in a compiled loop (placer.cpp): IK from the seed, the tip model's cap (a contact where
the fitted sphere agrees with the real tip geometry, fingertip.py), the collision test
of the finger (object, palm, fingers already placed), then the exact force-direction
filter at the IK solution. The first that passes becomes the contact.
A finger without contact takes the first of the hand's free postures (rest, open,
then curling in, then opened wide: HandModel.free_postures) that hits nothing.
Frames whose pools already rule out three contacts are dropped before the palm test.
Fingers that sweep (link_contacts.py: one or two motors, or every finger with contacts
``links``) take instead the first contact of their closing motion, on any phalanx; the
thumb tries its columns (rotations) in the order they touch.
With a support set (use_support: a table the object rests on, objects/supports.py),
every collision test includes that table and samples less than half the smallest
fingertip radius above it are no candidates.
Frames with fewer than three contacts, or no thumb contact (no stable grasp without
it), are dropped, and so is a grasp with a finger link wholly inside a closed part of
the object (no surface crossed, its centre in the enclosed space): tested once for the
whole hand at the end, since a finger that touches the surface from outside with its
tip can hardly have a link inside without crossing it.
"""
from __future__ import annotations

import itertools
from collections import Counter
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np

from ...hand.model import IK_DAMPING, IK_ITERATIONS, IK_STALL, IK_TOLERANCE, HandModel
from ...objects.model import ObjectModel
from ...objects.supports import Support
from ...quality.filters import threshold_cos
from .candidates import CandidateFinder
from ..models.collision import HandCollider
from .link_contacts import SweepContacts, Touch
from ._placer import FingerPlacer
from .pools import FramePools, Pool
from ..models.workspace import FingerWorkspace


@dataclass
class FrameGrasp:
    """A grasp found for one frame.

    Palm pose (4x4, object frame, m), full joint vector ``q`` (rad), and contacts
    as (finger index, surface sample index; PALM for the palm's contact of a power
    grasp); every contact passed the filters. ``links``: the link touching at each.
    """

    frame: int
    palm_pose: np.ndarray
    q: np.ndarray
    contacts: list[tuple[int, int]]
    links: list[str] = field(default_factory=list)


@dataclass
class SearchStats:
    """Why frames were dropped, counted per reason (searches with a support apart)."""

    outcomes: Counter = field(default_factory=Counter)
    support_outcomes: Counter = field(default_factory=Counter)


PALM = -1  # the finger index of a palm contact (FrameGrasp.contacts)
TOUCH_COS = float(np.cos(np.radians(25.0)))  # low-DOF touch: sphere normal vs surface


def finger_placer(hand: HandModel, finger: int, collider: HandCollider,
                  workspace: FingerWorkspace, obj: ObjectModel, force_angle_deg: float,
                  max_candidates: int) -> FingerPlacer:
    """Build one finger's compiled candidate loop (placer.cpp) on the hand's own models.

    Its fingertip placements serve the fingers that do not sweep (link_contacts.py; with
    contacts 'tips' a finger with fewer than three joints too, whose tip touches
    tangentially), from the reach map's samples (joint values, tip centres and damped
    least-squares step matrices, cached with the map); its free postures every finger.
    """
    f = hand.fingers[finger]
    tip = f.tip
    assert tip is not None
    reach = workspace.reach
    steps = reach.steps
    return FingerPlacer(
        hand.model, collider.geometry, f.cols.astype(float), hand.mimic_table(), f.tip_frame,
        f.select, f.flex.astype(float), f.closing, f.lower, f.upper, tip_radius=f.tip_radius,
        whole_cap=tip.cap_deg >= 180.0, cap_axis=tip.axis, cos_cap=tip.cos_cap,
        force_cos=threshold_cos(force_angle_deg), tolerance=IK_TOLERANCE,
        iterations=IK_ITERATIONS, stall=IK_STALL, damping=float(IK_DAMPING[0, 0]),
        touch_cos=TOUCH_COS, seed_values=reach.configs, seed_points=reach.points,
        seed_steps=steps.reshape(len(steps), -1), normals=obj.samples.normals,
        max_candidates=max_candidates,
        free_postures=np.array([posture[f.cols] for posture in hand.free_postures]))


class ContactSearch:
    """Algorithm 2 for one hand and one object."""

    def __init__(self, hand: HandModel, obj: ObjectModel, workspaces: list[FingerWorkspace],
                 collider: HandCollider, max_candidates: int = 8,
                 max_axis_angle_deg: float = 80.0, clear: np.ndarray | None = None,
                 model: str = 'reach', centre: np.ndarray | None = None,
                 force_angle_deg: float = 180.0, sweeps: SweepContacts | None = None,
                 supports: Sequence[Support] = ()) -> None:
        """Build the candidate finder and each finger's compiled loop (finger_placer).

        ``sweeps``: the first-touch search of the fingers that sweep (None: none do);
        ``supports``: the collider's tables (use_support).
        """
        self.hand, self.obj, self.ws, self.collider = hand, obj, workspaces, collider
        low = 0.5 * min(f.tip_radius for f in hand.fingers)
        self._low = [s.heights(obj.samples.points) < low for s in supports]
        self.support: int | None = None
        # The last batch searched with a table: (batch, support, its pools on that table).
        self._table_batch: tuple[FramePools, int, FramePools] | None = None
        # Whether the last grasps() call got past the frame's early checks to placing a
        # thumb: a frame that did not cannot succeed with a table either (use_support).
        self.placed_thumb = False
        self.sweeps = sweeps
        self.sweeping = set(sweeps.sweeps) if sweeps is not None else set()
        # Power grasps (palm approach, link_contacts.py) when every finger sweeps.
        self.power = (sweeps is not None and sweeps.palm is not None
                      and len(self.sweeping) == len(hand.fingers))
        self.finder = CandidateFinder(hand, obj, workspaces,
                                      max_axis_angle_deg, clear, model, centre)
        self._placers = [
            finger_placer(hand, fi, collider, ws, obj, force_angle_deg, max_candidates)
            for fi, ws in enumerate(workspaces)]
        self.stats = SearchStats()
        # Mean push direction (root frame) of the fingers other than the thumb, taken at
        # their reach sample nearest the middle of their biggest spheres: the thumb
        # should oppose it.
        centre = np.mean([w.centres[0] for w in workspaces], axis=0)
        axes = [w.reach.axes[w.reach.closest(centre)] for w in workspaces[1:]]
        self.fingers_push = np.mean(axes, axis=0)
        self.fingers_push /= max(np.linalg.norm(self.fingers_push), 1e-12)

    def use_support(self, support: int | None) -> None:
        """Search with table ``support`` (an index into the supports) from now on; None: none.

        A table only takes candidates away (the pools lose the samples near it, the
        sweeps' first touches stay) and adds an obstacle, so a frame that failed its
        early checks without it (no thumb candidate, fewer than three fingers with one,
        the palm in the object, a finger with no candidate and no clear free posture,
        no palm approach) fails them with it: ``placed_thumb`` tells the planner.
        """
        self.support = self.collider.support = support

    def _free_posture(self, palm_pose: np.ndarray, q: np.ndarray, finger: int,
                      placed: list[int]) -> np.ndarray | None:
        """Return ``q`` with the finger in its first free posture that hits nothing, or None.

        Free postures: HandModel.free_postures, in order; tested (placer.cpp) against the
        object, the palm, the ``placed`` fingers and the finger itself.
        """
        return self._placers[finger].free(
            q, self.collider.finger_query(palm_pose, finger, placed))

    def search(self, frame: int, palm_pose: np.ndarray, batch: FramePools | None = None,
               k: int = 0) -> FrameGrasp | None:
        """Run Algorithm 2 for one frame; None when the frame gives no grasp.

        ``batch``: the pools of a batch of frames at this position (frame_pools), this
        frame being its ``k``-th; computed for this frame alone when None.
        """
        return next(self.grasps(frame, palm_pose, batch, k), None)

    def grasps(self, frame: int, palm_pose: np.ndarray, batch: FramePools | None = None,
               k: int = 0) -> Iterator[FrameGrasp]:
        """Yield the frame's grasps, one per thumb contact tried (search).

        A thumb placed by IK gives at most one; a sweeping thumb one per column that
        touches: the planner takes the first whose contacts close, or every one that
        closes (Planner.every_closing).
        """
        hand = self.hand
        self.placed_thumb = False
        if batch is None:
            batch, k = self.finder.frame_pools([palm_pose]), 0
        if self.support is not None:
            batch = self._on_table(batch)
        # The candidate counts first: they cost nothing, the palm test a C++ call.
        counts = [batch.count(k, fi) for fi in range(len(hand.fingers))]
        touches: dict[int, list[tuple[int, int]]] = {}
        if self.sweeps is not None:
            touches = self.sweeps.first_touches(palm_pose)
            for fi, columns in touches.items():
                counts[fi] = len(columns)
        yield from self._frame_grasps(frame, palm_pose, batch, k, counts, touches, None)
        if self.power:
            assert self.sweeps is not None
            found = self.sweeps.approach(palm_pose)  # the frame's samples: first_touches above
            if found is not None:
                pose, palm = found
                touches = self.sweeps.first_touches(pose)
                counts = [len(touches[fi]) for fi in range(len(hand.fingers))]
                yield from self._frame_grasps(frame, pose, batch, k, counts, touches, palm)

    def _on_table(self, batch: FramePools) -> FramePools:
        """Return ``batch`` less the candidates too low over the current support's table.

        Made once per batch and support: the frames of a batch are searched one after
        the other with each table (Planner.run).
        """
        last = self._table_batch
        if last is None or last[0] is not batch or last[1] != self.support:
            assert self.support is not None
            last = self._table_batch = (batch, self.support,
                                        batch.without(self._low[self.support]))
        return last[2]

    def _frame_grasps(self, frame: int, palm_pose: np.ndarray, batch: FramePools, k: int,
                      counts: list[int], touches: dict[int, list[tuple[int, int]]],
                      palm: Touch | None) -> Iterator[FrameGrasp]:
        """Yield the grasps of one palm pose (grasps); ``palm``: its palm contact, if any."""
        hand, col = self.hand, self.collider
        outcomes = (self.stats.outcomes if self.support is None
                    else self.stats.support_outcomes)
        extra = int(palm is not None)
        if not counts[0]:
            outcomes['no_thumb_contact'] += 1
            return
        # Fingers that can still make a contact, from each finger on.
        possible = list(itertools.accumulate(c > 0 for c in reversed(counts)))[::-1]
        if possible[0] + extra < 3:
            outcomes['fewer_than_3_contacts'] += 1
            return
        pools = [batch.pool(k, fi) for fi in range(len(hand.fingers))]
        if palm is None and col.palm_collides(palm_pose, hand.rest_q):
            outcomes['palm_collision'] += 1
            return
        for fi in range(len(pools)):
            # A finger without candidates must take a free posture clear of object and palm
            # (the placed fingers can only add hits): else the frame fails, known now.
            if not counts[fi] and self._free_posture(palm_pose, hand.rest_q, fi, []) is None:
                outcomes['free_finger_collides'] += 1
                return
        self.placed_thumb = True
        thumbs = self._placements(0, palm_pose, hand.rest_q, pools[0], touches,
                                  self.fingers_push, [])
        if 0 not in self.sweeping:
            thumbs = itertools.islice(thumbs, 1)
        reason = 'no_thumb_contact'
        for thumb in thumbs:
            q, contacts, links, reason = self._complete(palm_pose, thumb, pools, touches,
                                                        possible, extra)
            if contacts is None:
                continue
            if palm is not None:
                contacts.append((PALM, palm.sample))
                links.append(palm.link)
            if col.fingers_inside(palm_pose, q):  # a link wholly inside a closed part
                reason = 'finger_inside_object'
                continue
            outcomes['contacts_found'] += 1
            yield FrameGrasp(frame, palm_pose, q, contacts, links)
            reason = ''
        if reason:
            outcomes[reason] += 1

    def _placements(self, fi: int, palm_pose: np.ndarray, q: np.ndarray, pool: Pool,
                    touches: dict[int, list[tuple[int, int]]], push: np.ndarray | None,
                    placed: list[int]) -> Iterator[tuple[np.ndarray, int, str]]:
        """Yield the finger's contacts (joint vector, sample, link), best first.

        A sweeping finger's come from its columns in the order they touch; the others'
        one from the fingertip search (_first_contact).
        """
        if fi in self.sweeping:
            assert self.sweeps is not None
            for column, step in touches[fi]:
                touch = self.sweeps.touch(palm_pose, q, fi, column, step, placed)
                if touch is not None:
                    yield touch.q, touch.sample, touch.link
            return
        found = self._first_contact(fi, palm_pose, q, pool, push, placed)
        if found is not None:
            yield found[0], found[1], self.hand.fingers[fi].pad_link

    def _first_contact(self, fi: int, palm_pose: np.ndarray, q: np.ndarray, pool: Pool,
                       push: np.ndarray | None, placed: list[int]
                       ) -> tuple[np.ndarray, int] | None:
        """Return the finger's first contact placement (joint vector, sample), or None.

        In the compiled loop (placer.cpp): the pool ordered (candidates.py's module doc),
        then, at most max_candidates, each set to one damped least-squares step from its
        reach-map seed, the iterative IK where the step missed, the tip's cap
        (fingertip.py; a finger with fewer than three joints: its tip sphere touching the
        sample, tangent within 25 degrees, at the reachable centre nearest the target),
        the collision test against the object, the palm and the ``placed`` fingers, the
        exact force-direction filter.
        """
        if not len(pool.samples):
            return None
        sample, trial = self._placers[fi].first(
            q, self.collider.finger_query(palm_pose, fi, placed), pool.samples, pool.targets,
            pool.seeds, pool.inverted, pool.cos, push, pool.sphere, palm_pose[:3, :3])
        return None if sample < 0 else (trial, sample)

    def _complete(self, palm_pose: np.ndarray, thumb: tuple[np.ndarray, int, str],
                  pools: list[Pool], touches: dict[int, list[tuple[int, int]]],
                  possible: list[int], extra: int = 0
                  ) -> tuple[np.ndarray, list[tuple[int, int]] | None, list[str], str]:
        """Place the other fingers after the thumb's: (q, contacts or None, links, why not).

        Each finger takes its first placement opposing the thumb's push, else the first
        free posture that hits nothing. ``extra``: contacts the grasp has besides the
        fingers' (the palm's).
        """
        hand, rot = self.hand, palm_pose[:3, :3]
        q, sample, link = thumb
        contacts = [(0, sample)]
        links = [link]
        placed = [0]
        push = -(self.obj.samples.normals[sample] @ rot)
        for fi in range(1, len(hand.fingers)):
            if len(contacts) + extra + possible[fi] < 3:
                return q, None, links, 'fewer_than_3_contacts'
            found = next(self._placements(fi, palm_pose, q, pools[fi], touches, push, placed),
                         None)
            if found is not None:
                q = found[0]
                contacts.append((fi, found[1]))
                links.append(found[2])
            else:
                free = self._free_posture(palm_pose, q, fi, placed)
                if free is None:
                    return q, None, links, 'free_finger_collides'
                q = free
            placed.append(fi)
        if len(contacts) + extra < 3:
            return q, None, links, 'fewer_than_3_contacts'
        return q, contacts, links, ''
