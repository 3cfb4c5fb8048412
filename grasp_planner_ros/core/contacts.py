"""Contact search per grasp frame (paper 3.5, Algorithm 2).

Finger by finger, thumb first. The tree of fingertip-centre candidates (object
samples pushed out by the tip radius) is queried once per frame position with a ball
holding every finger's reach in any orientation, and the candidates are moved to the
hand frames of all the orientations at that position at once (frame_pools); each
finger keeps the candidates its workspace model holds:
- ``reach`` (default): voxels of the reach map (workspace.py), i.e. everything the
  fingertip reaches over its full joint ranges;
- ``spheres``: the paper's sphere set (Algorithm 1) only. It holds about half of the
  reachable space, and on the horse benchmark finds about 40 % fewer grasps than a
  brute-force search over every sample; the reach map comes within 10 %.
Candidates that the contact filters (filters.py) would remove are skipped before the
IK: those near a sharp edge, and those whose inverted normal is further than
``max_axis_angle_deg`` from the force axis at the reach-map seed (an estimate, hence
a margin over the filter's own threshold; the placement checks it exactly). The
rest are tried best-aligned first (the thumb also opposing the other fingers' push,
the fingers opposing the thumb's contact; in the sphere model ties go to the bigger
sphere), at most ``max_candidates``: IK from the seed, the tip model's cap (a contact
where the fitted sphere agrees with the real tip geometry, fingertip.py), the
collision test of the finger (object, palm, fingers already placed), then the exact
force-direction filter at the IK solution. The first that passes becomes the contact.
A finger without contact takes the first of the hand's free postures (rest, open,
then curling in, then opened wide: HandModel.free_postures) that hits nothing.
Frames whose pools already rule out three contacts are dropped before the palm test.
Frames with fewer than three contacts, or no thumb contact (no stable grasp without
it), are dropped, and so is a grasp with a finger link wholly inside a closed part of
the object (no surface crossed, its centre in the enclosed space): tested once for the
whole hand at the end, since a finger that touches the surface from outside with its
tip can hardly have a link inside without crossing it.
"""
from __future__ import annotations

import itertools
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from .batch_kinematics import FingerBatch
from .collision import HandCollider
from .filters import force_axis, force_direction_ok
from .hand import IK_TOLERANCE, Finger, HandModel
from .object_model import ObjectModel
from .pools import FramePools, Near, Pool
from .voxels import CoveringGrid
from .workspace import FingerWorkspace, reach_union


@dataclass
class FrameGrasp:
    """A grasp found for one frame.

    Palm pose (4x4, object frame, m), full joint vector ``q`` (rad), and contacts
    as (finger index, surface sample index); every contact passed the filters.
    """

    frame: int
    palm_pose: np.ndarray
    q: np.ndarray
    contacts: list[tuple[int, int]]


_BATCH_POINTS = 1 << 21  # candidate points moved to the hand frames per numpy pass


@dataclass
class SearchStats:
    """Why frames were dropped, counted per reason."""

    outcomes: Counter = field(default_factory=Counter)


CONTACT_MODELS = ('reach', 'spheres')
TOUCH_COS = float(np.cos(np.radians(25.0)))  # low-DOF touch: sphere normal vs surface


class ContactSearch:
    """Algorithm 2 for one hand and one object."""

    def __init__(self, hand: HandModel, obj: ObjectModel, workspaces: list[FingerWorkspace],
                 collider: HandCollider, max_candidates: int = 8,
                 max_axis_angle_deg: float = 80.0, clear: np.ndarray | None = None,
                 model: str = 'reach', centre: np.ndarray | None = None,
                 force_angle_deg: float = 180.0) -> None:
        if model not in CONTACT_MODELS:
            raise ValueError(f'contact model {model!r}: expected one of {CONTACT_MODELS}')
        self.hand, self.obj, self.ws, self.collider = hand, obj, workspaces, collider
        self.model = model
        self.max_candidates = max_candidates
        self.min_cos = float(np.cos(np.radians(max_axis_angle_deg)))
        self.force_angle_deg = force_angle_deg
        # Candidates: outer-surface samples the sharp-edge filter keeps (``clear``, N bool).
        self.smooth = obj.samples.outer if clear is None else clear & obj.samples.outer
        self.radius_of = [f.tip_radius for f in hand.fingers]
        self.trees = {r: obj.tree(r) for r in set(self.radius_of)}
        # Ball about ``centre`` (root frame; the frames' grasp centre) holding every
        # finger's reach in any orientation: frames that share a position (the frame
        # grid's consecutive orientations) share one tree query.
        reach = np.vstack([w.reach.points for w in workspaces])
        self.centre = np.zeros(3) if centre is None else np.asarray(centre, dtype=float)
        self.reach_radius = float(np.max(np.linalg.norm(reach - self.centre, axis=1)))
        self.reach_radius += max(w.reach.voxel for w in workspaces)
        self._near_at: tuple[np.ndarray, dict[float, Near]] | None = None
        # One lookup per frame drops the near samples no finger reaches (reach model).
        # Grown to hold the reach ball (CoveringGrid), and each finger's map to hold the
        # union's box: the look-ups need no clamping.
        self.union: CoveringGrid | None = None
        self._seeds: list[CoveringGrid] | None = None
        if model == 'reach':
            grid, origin, voxel = reach_union([w.reach for w in workspaces])
            self.union = CoveringGrid(grid, origin, voxel, self.centre - self.reach_radius,
                                      self.centre + self.reach_radius, False)
            top = origin + np.array(grid.shape) * voxel
            self._seeds = [CoveringGrid(w.reach.grid, w.reach.origin, w.reach.voxel, origin,
                                        top, -1) for w in workspaces]
        self.batches = [FingerBatch(hand, f) for f in hand.fingers]
        self._axes = [np.vstack([w.reach.axes, np.zeros(3)]) for w in workspaces]
        self._step_matrices = [b.step_matrices(w.reach.jacobians)
                               for b, w in zip(self.batches, workspaces)]
        self.stats = SearchStats()
        # Mean push direction (root frame) of the fingers other than the thumb, taken at
        # their reach sample nearest the middle of their biggest spheres: the thumb
        # should oppose it.
        centre = np.mean([w.centres[0] for w in workspaces], axis=0)
        axes = [w.reach.axes[w.reach.nearest(centre)] for w in workspaces[1:]]
        self.fingers_push = np.mean(axes, axis=0)
        self.fingers_push /= max(np.linalg.norm(self.fingers_push), 1e-12)

    def near_samples(self, rot: np.ndarray, trans: np.ndarray) -> dict[float, Near]:
        """Smooth samples the hand may reach in one frame, per tip radius (near_batch)."""
        return self.near_batch(rot[None], trans[None])

    def near_batch(self, rots: np.ndarray, trans: np.ndarray) -> dict[float, Near]:
        """Smooth samples the hand may reach in frames at one position, per tip radius.

        ``rots`` (M,3,3) and ``trans`` (M,3): the frames' palm poses, all with the grasp
        centre at the same point. Each entry is a Near: the paper's tree query, once for
        all fingers of that radius and all the frames (and reused by the next batch at
        the same position), the samples moved to each frame's hand frame and, in the
        reach model, those no finger reaches dropped; in frame order.
        """
        point = rots[0] @ self.centre + trans[0]
        last = self._near_at
        if last is None or float((point - last[0]) @ (point - last[0])) > 1e-18:
            found = {}
            for r, tree in self.trees.items():
                near = np.asarray(tree.query_ball_point(point, self.reach_radius), dtype=np.intp)
                near = near[self.smooth[near]]
                both = np.stack([tree.data[near], self.obj.samples.normals[near]], axis=1)
                lifted = np.vstack([both[:, 0].T, np.ones(len(near))])  # (4, n): [c; 1]
                found[r] = (near, both, lifted)
            self._near_at = (point, found)
        out = {}
        for r, (near, both, lifted) in self._near_at[1].items():
            parts = []
            n = len(near)
            step = max(1, _BATCH_POINTS // max(n, 1))
            for lo in range(0, len(rots), step):
                rot = rots[lo:lo + step]
                m = len(rot)
                shift = np.einsum('mk,mkj->mj', trans[lo:lo + step], rot)  # t R per frame
                if self.union is None:
                    keep = np.arange(m * n)
                else:
                    # Union-grid coordinates ((c R - t R) - origin) / voxel of every frame
                    # and sample, as one (3m, 4) x (4, n) product laid out frame-major.
                    g = self.union
                    to_grid = np.empty((3, m, 4))
                    to_grid[:, :, :3] = rot.transpose(2, 0, 1) * (1.0 / g.voxel)
                    to_grid[:, :, 3] = ((-shift - g.origin) * (1.0 / g.voxel)).T
                    coords = (to_grid.reshape(3 * m, 4) @ lifted).reshape(3, m, n)
                    keep = np.flatnonzero(g.at_coordinates(*coords))
                frame, j = np.divmod(keep, n)
                # Centres and normals to the hand frame, one product per frame.
                moved = both[j]
                bounds = np.searchsorted(frame, np.arange(m + 1))
                for f in np.flatnonzero(np.diff(bounds)).tolist():
                    a, b = bounds[f], bounds[f + 1]
                    moved[a:b] = (moved[a:b].reshape(-1, 3) @ rot[f]).reshape(-1, 2, 3)
                parts.append((near[j], moved[:, 0] - shift[frame], -moved[:, 1], frame + lo))
            out[r] = tuple(np.concatenate(a) for a in zip(*parts)) if len(parts) > 1 \
                else parts[0]
        return out

    def frame_pools(self, poses: list[np.ndarray]) -> FramePools:
        """Every finger's candidate contacts for frames at one position (palm ``poses``)."""
        poses = np.asarray(poses)
        near = self.near_batch(poses[:, :3, :3], poses[:, :3, 3])
        pools, frame_of = [], []
        for fi in range(len(self.hand.fingers)):
            entry = near[self.radius_of[fi]]
            keep, pool = self.eligible(fi, entry)
            pools.append(pool)
            frame_of.append(entry[3][keep])
        return FramePools(pools, frame_of, len(poses))

    def eligible(self, finger: int, near: Near) -> tuple[np.ndarray, Pool]:
        """Return the entries of ``near`` the finger may contact, and their Pool (module doc).

        ``near``: a near_batch entry for the finger's tip radius. Independent of the
        other fingers, so a frame is dropped before any IK when fewer than three
        fingers have candidates.
        """
        ws = self.ws[finger]
        idx, local, inverted, _ = near
        seed = (self._seeds[finger].at(local).astype(np.intp) if self._seeds is not None
                else ws.reach.lookup(local))
        if self.model == 'spheres':
            sphere = ws.sphere_of(local)
            inside = np.flatnonzero(sphere >= 0)
            hole = inside[seed[inside] < 0]
            if len(hole):
                seed[hole] = ws.reach.nearest(local[hole])
            cos = np.einsum('ij,ij->i', ws.reach.axes[seed[inside]], inverted[inside])
            good = cos >= self.min_cos
            keep, cos = inside[good], cos[good]
        else:
            # Every entry at once: a seed of -1 (no voxel) reads the zero row at the end.
            cos = np.einsum('ij,ij->i', self._axes[finger][seed], inverted)
            keep = np.flatnonzero((cos >= self.min_cos) & (seed >= 0))
            cos = cos[keep]
        if self.hand.fingers[finger].low_dof:
            # Only where the tip sphere passes near the sample (the seed is the map's
            # sample nearest the voxel: within a voxel and a half of the curve's point).
            r = self.radius_of[finger]
            gap = np.linalg.norm(ws.reach.points[seed[keep]] - local[keep]
                                 - r * inverted[keep], axis=1) - r
            near_enough = np.abs(gap) < 1.5 * ws.reach.voxel
            keep, cos = keep[near_enough], cos[near_enough]
        return keep, Pool(idx[keep], local[keep], seed[keep], inverted[keep], cos,
                          sphere[keep] if self.model == 'spheres' else None)

    def ordered(self, pool: Pool, thumb_push: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Order a pool (see the module doc) and keep at most max_candidates.

        Returns sample indices (n,), target tip centres (n,3; root frame, m) and
        reach-map seed indices (n,), in the order to try them.
        """
        score = pool.cos if thumb_push is None else pool.cos - pool.inverted @ thumb_push
        if pool.sphere is not None:
            order = np.lexsort((pool.sphere, -score))
        else:
            order = np.argsort(-score, kind='stable')
        chosen = order[:self.max_candidates]
        return pool.samples[chosen], pool.targets[chosen], pool.seeds[chosen]

    def candidates(self, finger: int, near: Near, thumb_push: np.ndarray | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """List the finger's candidate contacts for one frame, in order (``ordered``)."""
        return self.ordered(self.eligible(finger, near)[1], thumb_push)

    def placements(self, finger: int, q: np.ndarray, targets: np.ndarray, seeds: np.ndarray,
                   samples: np.ndarray, rot: np.ndarray) -> Iterator[np.ndarray | None]:
        """Yield, per target, the configuration placing the tip there, on its pad.

        None where the IK fails or the contact at ``samples`` (the targets' surface
        samples; ``rot`` the palm rotation) is outside the tip model's cap (fingertip.py).
        One linearised step from every reach-map seed at once; the tip's forward
        kinematics checks it, and a target the step misses gets the iterative IK from
        there, only when the caller gets that far (most callers stop at the first).
        """
        if not len(targets):
            return
        m, hand = self.ws[finger].reach, self.hand
        f = hand.fingers[finger]
        tip = f.tip
        assert tip is not None
        steps = self.batches[finger].step_to(targets, m.configs[seeds], m.points[seeds],
                                             self._step_matrices[finger][seeds])
        inverted = -(self.obj.samples.normals[samples] @ rot)  # root frame, (n,3)
        tol2 = IK_TOLERANCE ** 2
        for i, (values, target) in enumerate(zip(steps, targets)):
            trial = hand.with_finger(q, f, values)
            centre, rotation = hand.tip_pose(trial, f)
            miss = centre - target
            if f.low_dof:
                if miss @ miss >= tol2:  # the nearest reachable centre instead
                    trial = hand.with_finger(q, f, hand.finger_ik(q, f, target, values,
                                                                  closest=True))
                    centre, rotation = hand.tip_pose(trial, f)
                yield self._touching(trial, f, centre, rotation, target, inverted[i])
                continue
            if miss @ miss >= tol2:
                values = hand.finger_ik(q, f, target, values)
                if values is None:
                    yield None
                    continue
                trial = hand.with_finger(q, f, values)
                rotation = hand.tip_pose(trial, f)[1]
            yield trial if tip.contact_ok(rotation.T @ inverted[i]) else None

    def _touching(self, trial: np.ndarray, f: Finger, centre: np.ndarray,
                  rotation: np.ndarray, target: np.ndarray, inverted: np.ndarray
                  ) -> np.ndarray | None:
        """Return ``trial`` if its tip sphere touches the sample, else None (low-DOF fingers).

        Such a finger's tip centre cannot be put on ``target`` (the sample pushed out by
        the tip radius) in general: ``trial`` has the reachable centre nearest it
        (``centre``, tip link ``rotation``; root frame), and the contact counts when the
        sample lies on that sphere within the IK tolerance, on the cap, with the sphere's
        normal there within 25 degrees of the surface's (``inverted``: the inward unit
        normal): a tangent touch.
        """
        towards = target + f.tip_radius * inverted - centre  # centre -> the sample
        dist = float(np.sqrt(towards @ towards))
        if abs(dist - f.tip_radius) >= IK_TOLERANCE or towards @ inverted < TOUCH_COS * dist:
            return None
        return trial if f.tip.contact_ok(rotation.T @ (towards / dist)) else None

    def _can_stay_free(self, palm_pose: np.ndarray, finger: int) -> bool:
        """Whether the finger in one of its free postures misses the object, palm and itself."""
        f = self.hand.fingers[finger]
        return any(not self.collider.finger_collides(
            palm_pose, self.hand.with_finger(self.hand.rest_q, f, fallback[f.cols]), finger, [],
            inside=False) for fallback in self.hand.free_postures)

    def search(self, frame: int, palm_pose: np.ndarray, batch: FramePools | None = None,
               k: int = 0) -> FrameGrasp | None:
        """Run Algorithm 2 for one frame; None when the frame gives no grasp.

        ``batch``: the pools of a batch of frames at this position (frame_pools), this
        frame being its ``k``-th; computed for this frame alone when None.
        """
        hand, col = self.hand, self.collider
        outcomes = self.stats.outcomes
        if batch is None:
            batch, k = self.frame_pools([palm_pose]), 0
        # The candidate counts first: they cost nothing, the palm test a C++ call.
        counts = [batch.count(k, fi) for fi in range(len(hand.fingers))]
        if not counts[0]:
            outcomes['no_thumb_contact'] += 1
            return None
        # Fingers that can still make a contact, from each finger on.
        possible = list(itertools.accumulate(c > 0 for c in reversed(counts)))[::-1]
        if possible[0] < 3:
            outcomes['fewer_than_3_contacts'] += 1
            return None
        pools = [batch.pool(k, fi) for fi in range(len(hand.fingers))]
        if col.palm_collides(palm_pose, hand.rest_q):
            outcomes['palm_collision'] += 1
            return None
        for fi, pool in enumerate(pools):
            # A finger without candidates must take a free posture clear of object and palm
            # (the placed fingers can only add hits): else the frame fails, known now.
            if not len(pool.samples) and not self._can_stay_free(palm_pose, fi):
                outcomes['free_finger_collides'] += 1
                return None
        thumb = next(self._contacts(0, palm_pose, hand.rest_q, pools[0], self.fingers_push, []),
                     None)
        if thumb is None:
            outcomes['no_thumb_contact'] += 1
            return None
        q, contacts, reason = self._complete(palm_pose, thumb, pools, possible)
        if contacts is None:
            outcomes[reason] += 1
            return None
        if col.fingers_inside(palm_pose, q):  # a link wholly inside a closed part
            outcomes['finger_inside_object'] += 1
            return None
        outcomes['contacts_found'] += 1
        return FrameGrasp(frame, palm_pose, q, contacts)

    def _contacts(self, fi: int, palm_pose: np.ndarray, q: np.ndarray, pool: Pool,
                  push: np.ndarray | None, placed: list[int]
                  ) -> Iterator[tuple[np.ndarray, int]]:
        """Yield the finger's contact placements (joint vector, sample), best first.

        A placement passes the IK, the tip's cap, the exact force-direction filter and
        the collision test against the object, the palm and the ``placed`` fingers.
        """
        rot = palm_pose[:3, :3]
        finger = self.hand.fingers[fi]
        normals = self.obj.samples.normals
        samples, targets, seeds = self.ordered(pool, push)
        for s, trial in zip(samples.tolist(),
                            self.placements(fi, q, targets, seeds, samples, rot)):
            # The collision test first: it rejects more candidates than the filter does.
            if trial is None or self.collider.finger_collides(palm_pose, trial, fi, placed,
                                                              inside=False):
                continue
            if force_direction_ok(rot @ force_axis(self.hand, trial, finger), normals[s],
                                  self.force_angle_deg):
                yield trial, s

    def _complete(self, palm_pose: np.ndarray, thumb: tuple[np.ndarray, int],
                  pools: list[Pool], possible: list[int]
                  ) -> tuple[np.ndarray, list[tuple[int, int]] | None, str]:
        """Place the other fingers after the thumb's contact: (q, contacts or None, why not).

        Each finger takes its first placement opposing the thumb's push, else the first
        free posture that hits nothing.
        """
        hand, rot = self.hand, palm_pose[:3, :3]
        q, sample = thumb
        contacts = [(0, sample)]
        placed = [0]
        push = -(self.obj.samples.normals[sample] @ rot)
        for fi in range(1, len(hand.fingers)):
            finger = hand.fingers[fi]
            if len(contacts) + possible[fi] < 3:
                return q, None, 'fewer_than_3_contacts'
            found = next(self._contacts(fi, palm_pose, q, pools[fi], push, placed), None)
            if found is not None:
                q = found[0]
                contacts.append((fi, found[1]))
            else:
                for fallback in hand.free_postures:
                    trial = hand.with_finger(q, finger, fallback[finger.cols])
                    if not self.collider.finger_collides(palm_pose, trial, fi, placed,
                                                         inside=False):
                        q = trial
                        break
                else:
                    return q, None, 'free_finger_collides'
            placed.append(fi)
        if len(contacts) < 3:
            return q, None, 'fewer_than_3_contacts'
        return q, contacts, ''
